"""DXF writer/reader for crease patterns and nets (io/dxf.py), checked by reading back with ezdxf."""
import math
import os

import numpy as np
import pytest

ezdxf = pytest.importorskip("ezdxf")

from freecad_origami.errors import FileFormatError
from freecad_origami.fabrication.nets import net
from freecad_origami.fabrication.unfold import LineDrawing, unfold
from freecad_origami.io.dxf import (dash_segments, offset_polygon, read_crease_dxf,
                                    write_crease_dxf)

from test_nets import icosahedron
from test_unfold import folded_miura

COLOURS = {"BOUNDARY": 7, "CUT": 3, "MOUNTAIN": 1, "VALLEY": 5, "FACET": 2, "HINGE": 6}
LAYER_OF = {"M": "MOUNTAIN", "V": "VALLEY", "B": "BOUNDARY", "C": "CUT", "F": "FACET",
            "U": "HINGE"}


def _area(P):
    return 0.5 * float(np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1]))


def _perimeter(P):
    return float(np.linalg.norm(np.roll(P, -1, axis=0) - P, axis=1).sum())


def _seg_key(a, b, nd=6):
    ka, kb = tuple(np.round(a, nd)), tuple(np.round(b, nd))
    return (ka, kb) if ka <= kb else (kb, ka)


def _check_no_zero_or_duplicate(lines):
    keys = [_seg_key(l["start"], l["end"]) for l in lines]
    assert len(keys) == len(set(keys)), "duplicate segment"
    for l in lines:
        assert math.dist(l["start"], l["end"]) > 1e-9


def _dist_point_segment(p, a, b):
    p, a, b = map(np.asarray, (p, a, b))
    t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0, 1)
    return float(np.linalg.norm(p - (a + t * (b - a))))


@pytest.fixture
def miura_cp():
    return unfold(folded_miura(ni=4, nj=4))


def test_plain_every_edge_on_its_layer(tmp_path, miura_cp):
    cp = miura_cp
    path = tmp_path / "miura.dxf"
    info = write_crease_dxf(cp, path, profile="plain", scale_mm=10.0)
    assert info["dxfversion"] == "AC1024"
    r = read_crease_dxf(path)
    assert r["insunits"] == 4
    assert set(r["types"]) == {"LINE"}
    assert len(r["lines"]) == len(cp.edges)
    _check_no_zero_or_duplicate(r["lines"])
    for name, c in COLOURS.items():
        assert r["layers"][name] == c
    by_key = {_seg_key(l["start"], l["end"]): l for l in r["lines"]}
    P = cp.points2d * 10.0
    for e, (u, v) in enumerate(cp.edges):
        l = by_key[_seg_key(P[u], P[v])]
        assert l["layer"] == LAYER_OF[cp.assignment[e]]
        assert l["color"] == COLOURS[l["layer"]]
    # the file really is mm: ezdxf agrees
    assert ezdxf.readfile(str(path)).units == ezdxf.units.MM


def test_laser_outline_dashes_and_kerf(tmp_path, miura_cp):
    cp = miura_cp
    scale = 20.0
    skip, dash, gap = 1.5, 4.0, 2.0
    p0 = tmp_path / "l0.dxf"
    write_crease_dxf(cp, p0, profile="laser", scale_mm=scale, dash=dash, gap=gap,
                     corner_skip=skip)
    r0 = read_crease_dxf(p0)
    assert r0["insunits"] == 4
    polys = r0["polylines"]
    assert len(polys) == 1 and polys[0]["closed"] and polys[0]["layer"] == "CUT"
    assert polys[0]["color"] == 3
    outline = polys[0]["points"]
    area0 = _area(outline)
    assert area0 == pytest.approx(cp.signed_areas().sum() * scale ** 2, rel=1e-9)
    # no boundary LINEs: the outline replaces them
    assert all(l["layer"] in ("MOUNTAIN", "VALLEY") for l in r0["lines"])
    _check_no_zero_or_duplicate(r0["lines"])
    # every dash lies on a foldline of its assignment and keeps `skip` from its ends
    P = cp.points2d * scale
    fl = [e for e in range(len(cp.edges)) if cp.assignment[e] in "MV"]
    verts = P[np.unique(cp.edges[fl])]
    n_dash = {e: 0 for e in fl}
    for l in r0["lines"]:
        a, b = np.array(l["start"]), np.array(l["end"])
        hosts = [e for e in fl if _dist_point_segment(a, *P[cp.edges[e]]) < 1e-9 and
                 _dist_point_segment(b, *P[cp.edges[e]]) < 1e-9]
        assert len(hosts) == 1
        e = hosts[0]
        n_dash[e] += 1
        assert l["layer"] == LAYER_OF[cp.assignment[e]] and l["color"] == COLOURS[l["layer"]]
        assert np.linalg.norm(b - a) <= dash + 1e-9
        for q in (a, b):
            assert np.min(np.linalg.norm(verts - q, axis=1)) >= skip - 1e-9
    # real dashes: a crease of length L carries floor((L - 2 skip + gap)/(dash + gap)) dashes
    for e in fl:
        L = np.linalg.norm(P[cp.edges[e, 1]] - P[cp.edges[e, 0]])
        assert n_dash[e] == max(1, int((L - 2 * skip + gap) // (dash + gap)))
    # kerf: the outline grows by about perimeter * kerf / 2
    kerf = 0.2
    p1 = tmp_path / "l1.dxf"
    write_crease_dxf(cp, p1, profile="laser", scale_mm=scale, kerf=kerf)
    out1 = read_crease_dxf(p1)["polylines"][0]["points"]
    grow = _area(out1) - area0
    assert grow == pytest.approx(_perimeter(outline) * kerf / 2, rel=0.01)
    # and every point of the new outline is kerf/2 away from the old one (outside it)
    for q in out1:
        d = min(_dist_point_segment(q, outline[i], outline[i - 1]) for i in range(len(outline)))
        assert d >= kerf / 2 - 1e-9


def test_oripa_profile(tmp_path, miura_cp):
    cp = miura_cp
    path = tmp_path / "oripa.dxf"
    info = write_crease_dxf(cp, path, profile="oripa")
    r = read_crease_dxf(path)
    assert r["dxfversion"] == "AC1009" and info["dxfversion"] == "AC1009"
    assert set(r["types"]) == {"LINE"}
    assert {l["color"] for l in r["lines"]} <= {1, 5, 3}
    want = {"M": ("MountainLine", 1), "V": ("ValleyLine", 5), "B": ("CutLine", 3)}
    by_key = {_seg_key(l["start"], l["end"]): l for l in r["lines"]}
    assert len(r["lines"]) == len(cp.edges)
    # ORIPA draws y downwards: the profile writes (x, -y) so ORIPA shows it unmirrored
    P = cp.points2d * np.array([1.0, -1.0])
    for e, (u, v) in enumerate(cp.edges):
        l = by_key[_seg_key(P[u], P[v])]
        assert (l["layer"], l["color"]) == want[cp.assignment[e]]
    _check_no_zero_or_duplicate(r["lines"])


@pytest.mark.parametrize("profile", ["plain", "laser", "oripa"])
def test_header_extents_bound_the_drawing(tmp_path, miura_cp, profile):
    """Issue 11 item 8: $EXTMIN/$EXTMAX were left at +-1e20."""
    import ezdxf
    from freecad_origami.io.check import check
    path = tmp_path / f"{profile}.dxf"
    write_crease_dxf(miura_cp, path, profile=profile, kerf=0.2 if profile == "laser" else 0)
    doc = ezdxf.readfile(path)
    lo, hi = doc.header["$EXTMIN"], doc.header["$EXTMAX"]
    r = read_crease_dxf(path)
    pts = [l["start"] for l in r["lines"]] + [l["end"] for l in r["lines"]]
    pts += [p for pl in r["polylines"] for p in pl["points"]]
    P = np.array(pts, float)
    assert np.all(P.min(axis=0) >= np.array(lo[:2]) - 1e-9)
    assert np.all(P.max(axis=0) <= np.array(hi[:2]) + 1e-9)
    assert np.all(np.array(hi[:2]) - np.array(lo[:2]) <= np.ptp(P, axis=0) + 0.41)
    assert check(path).ok


def test_oripa_skips_unassigned(tmp_path):
    flat = folded_miura(ni=2, nj=2, H=0.0)
    cp = unfold(flat)  # U foldlines (no targets)
    info = write_crease_dxf(cp, tmp_path / "u.dxf", profile="oripa")
    assert info["skipped"].get("U", 0) == len(flat.foldlines)
    r = read_crease_dxf(tmp_path / "u.dxf")
    assert len(r["lines"]) == len(flat.boundary_edges)
    # plain puts them on HINGE (6)
    write_crease_dxf(cp, tmp_path / "p.dxf")
    r = read_crease_dxf(tmp_path / "p.dxf")
    assert sum(l["layer"] == "HINGE" and l["color"] == 6 for l in r["lines"]) == \
        len(flat.foldlines)


def test_no_duplicates_or_zero_length(tmp_path):
    segs = [[[0, 0], [1, 0]], [[1, 0], [0, 0]], [[0, 0], [0, 0]], [[0, 0], [0, 1]],
            [[0, 0], [1e-15, 1]]]
    d = LineDrawing(segs, ["M", "M", "V", "V", "V"], [np.nan] * 5)
    info = write_crease_dxf(d, tmp_path / "d.dxf")
    r = read_crease_dxf(tmp_path / "d.dxf")
    assert len(r["lines"]) == 2 and info["skipped"]["duplicate"] == 3
    _check_no_zero_or_duplicate(r["lines"])


def test_net_laser_outline_per_island(tmp_path):
    nt = net(icosahedron(), tabs=True)
    path = tmp_path / "ico.dxf"
    write_crease_dxf(nt, path, profile="laser", scale_mm=30.0, kerf=0.15)
    r = read_crease_dxf(path)
    assert len(r["polylines"]) == nt.n_islands
    assert all(p["closed"] and p["layer"] == "CUT" for p in r["polylines"])
    # outline area = panels + tabs (+ kerf growth)
    want = (sum(_area(P) for P in nt.polygons) + sum(_area(t.polygon) for t in nt.tabs)) * 900
    got = sum(_area(p["points"]) for p in r["polylines"])
    assert got > want
    per = sum(_perimeter(p["points"]) for p in r["polylines"])
    assert got - want == pytest.approx(per * 0.075, rel=0.05)
    # folds: the 19 island folds plus the tab hinges, all mountains on a convex solid
    assert {l["layer"] for l in r["lines"]} == {"MOUNTAIN"}
    # plain: both copies of each cut pair on CUT
    write_crease_dxf(nt, tmp_path / "ico_plain.dxf", profile="plain")
    r = read_crease_dxf(tmp_path / "ico_plain.dxf")
    n_cut = sum(l["layer"] == "CUT" for l in r["lines"])
    assert n_cut == 2 * nt.n_cut_pairs - len(nt.tabs) + 3 * len(nt.tabs)
    _check_no_zero_or_duplicate(r["lines"])


def test_atomic_write_leaves_no_temp_files(tmp_path, miura_cp):
    path = tmp_path / "a.dxf"
    path.write_text("old")
    write_crease_dxf(miura_cp, path)
    assert sorted(os.listdir(tmp_path)) == ["a.dxf"]
    assert read_crease_dxf(path)["lines"]
    with pytest.raises(FileFormatError, match="cannot write"):
        write_crease_dxf(miura_cp, tmp_path / "missing" / "x.dxf")
    with pytest.raises(ValueError):
        write_crease_dxf(miura_cp, path, profile="cnc")


def test_read_rejects_non_dxf(tmp_path):
    p = tmp_path / "bad.dxf"
    p.write_text("this is not a dxf file\n")
    with pytest.raises(FileFormatError):
        read_crease_dxf(p)


def test_offset_polygon_square_and_notch():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    o = offset_polygon(sq, 0.1)
    assert _area(o) == pytest.approx(1.2 ** 2)
    hole = sq[::-1]   # a hole (clockwise): offset into the hole, it shrinks
    assert _area(offset_polygon(hole, 0.1)) == pytest.approx(-(0.8 ** 2))
    L = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], float)
    oL = offset_polygon(L, 0.1)
    assert len(oL) == 6
    assert _area(oL) == pytest.approx(3 + _perimeter(L) * 0.1 + 0.1 ** 2 * 4, rel=1e-12)
    # sharp spike: squared off at miter_limit, never closer than the offset to the part
    tri = np.array([[0, 0], [10, 0.5], [0, 1]], float)
    ot = offset_polygon(tri, 0.1, miter_limit=4.0)
    assert len(ot) == 4
    for q in ot:
        d = min(_dist_point_segment(q, tri[i], tri[i - 1]) for i in range(3))
        assert d >= 0.1 - 1e-12
    # the cap is perpendicular to the bisector (+x here) at miter_limit * offset = 0.4
    cap = ot[np.argsort(-ot[:, 0])[:2]]
    np.testing.assert_allclose(cap[:, 0] - tri[1, 0], 0.4, atol=1e-12)


def test_dash_segments():
    d = dash_segments((0, 0), (20, 0), 4.0, 2.0, 1.0)
    assert len(d) == 3
    assert d[0][0][0] == pytest.approx(1.0 + (18 - 16) / 2)
    assert d[-1][1][0] == pytest.approx(19.0 - 1.0)
    # a crease shorter than the corner allowance keeps one piece, a tenth free at each end
    (a, b), = dash_segments((0, 0), (1.5, 0), 4.0, 2.0, 1.0)
    assert a[0] == pytest.approx(0.15) and b[0] == pytest.approx(1.35)
    (a, b), = dash_segments((0, 0), (10, 0), None, None, 1.0)
    assert a[0] == pytest.approx(1) and b[0] == pytest.approx(9)


def test_laser_pattern_with_a_hole(tmp_path):
    from freecad_origami.core.surface import Surface
    X = [(0, 0), (3, 0), (3, 3), (0, 3), (1, 1), (2, 1), (2, 2), (1, 2)]
    P = [[0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]
    cp = unfold(Surface(X, P))
    assert len(cp.boundary_loops) == 2
    p = tmp_path / "frame.dxf"
    info = write_crease_dxf(cp, p, profile="laser", kerf=0.2, dash=None, corner_skip=0.1)
    assert info["outlines"] == 2
    polys = read_crease_dxf(p)["polylines"]
    assert all(q["closed"] and q["layer"] == "CUT" for q in polys)
    areas = sorted(abs(_area(q["points"])) for q in polys)
    # kerf compensation enlarges the material: the outline grows, the hole shrinks
    assert areas[1] == pytest.approx(3.2 ** 2)
    assert areas[0] == pytest.approx(0.8 ** 2)
    # U foldlines (flat input, no targets) go to HINGE as one solid piece each, corners kept
    lines = read_crease_dxf(p)["lines"]
    assert len(lines) == 4 and all(l["layer"] == "HINGE" for l in lines)
    for l in lines:
        assert math.dist(l["start"], l["end"]) == pytest.approx(math.sqrt(2) - 0.2)
