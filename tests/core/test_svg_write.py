"""Origami Simulator SVG writer (io/svg_write.py): palette, opacity, y flip, round trip."""
import os
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from freecad_origami.fabrication.nets import net
from freecad_origami.fabrication.unfold import unfold
from freecad_origami.io.svg_write import write_crease_svg

from test_nets import cube
from test_unfold import folded_miura

NS = "{http://www.w3.org/2000/svg}"
#: SVG user units per model unit (one user unit is 0.01 mm by default)
UU = 100.0
COLOUR = {"M": "#ff0000", "V": "#0000ff", "B": "#000000", "C": "#00ff00", "F": "#ffff00",
          "U": "#ff00ff"}


def _lines(path):
    root = ET.parse(path).getroot()
    assert root.tag == NS + "svg"
    out = []
    for el in root.iter(NS + "line"):
        a = (float(el.get("x1")), float(el.get("y1")))
        b = (float(el.get("x2")), float(el.get("y2")))
        out.append((a, b, el.get("stroke"), float(el.get("opacity", "1"))))
    return root, out


def _key(a, b, nd=4):
    """A line's ends as a key: rounded far above the writer's grid (2^-26 of the extent, see
    test_coordinates_on_an_exact_grid), far below any edge length of the tests' patterns."""
    ka, kb = tuple(np.round(a, nd)), tuple(np.round(b, nd))
    return (ka, kb) if ka <= kb else (kb, ka)


def test_palette_opacity_and_y_flip(tmp_path):
    cp = unfold(folded_miura(ni=3, nj=4))
    path = tmp_path / "miura.svg"
    info = write_crease_svg(cp, path)
    root, lines = _lines(path)
    assert len(lines) == len(cp.edges)
    assert sorted(os.listdir(tmp_path)) == ["miura.svg"]
    P = cp.points2d
    by_key = {_key(a, b): (c, o) for a, b, c, o in lines}
    for e, (u, v) in enumerate(cp.edges):
        pu = (UU * P[u, 0], -UU * P[u, 1])            # SVG y = −y, in 0.01 mm
        pv = (UU * P[v, 0], -UU * P[v, 1])
        colour, op = by_key[_key(pu, pv)]
        k = cp.assignment[e]
        assert colour == COLOUR[k]
        if k in "MV":
            assert op == pytest.approx(abs(cp.fold_angle[e]) / 180.0, abs=1e-15)
        else:
            assert op == 1.0
    # every line inside the viewBox
    x0, y0, w, h = map(float, root.get("viewBox").split())
    for a, b, _, _ in lines:
        for x, y in (a, b):
            assert x0 < x < x0 + w and y0 < y < y0 + h
    assert info["counts"]["M"] + info["counts"]["V"] == len(cp.edges) - len(
        cp.boundary_loops[0])


def test_unknown_angle_is_opacity_one(tmp_path):
    flat = folded_miura(ni=2, nj=2, H=0.0)
    a = np.array(flat.assignment)
    a[flat.foldlines] = "V"
    cp = unfold(flat.with_edge_data(a, np.full(len(a), np.nan)))
    _, lines = _lines(write_crease_svg(cp, tmp_path / "v.svg")["path"])
    ops = [o for _, _, c, o in lines if c == COLOUR["V"]]
    assert len(ops) == len(flat.foldlines) and all(o == 1.0 for o in ops)


def test_net_outline_is_black(tmp_path):
    """Issue 11 item 6: the net's outline (cut copies and tab outlines) is drawn as boundary,
    so Origami Simulator does not read it as slits."""
    nt = net(cube(), tabs=True)
    _, lines = _lines(write_crease_svg(nt, tmp_path / "cube.svg")["path"])
    green = sum(c == COLOUR["C"] for _, _, c, _ in lines)
    black = sum(c == COLOUR["B"] for _, _, c, _ in lines)
    red = sum(c == COLOUR["M"] for _, _, c, _ in lines)
    assert green == 0
    assert black == 2 * nt.n_cut_pairs - len(nt.tabs) + 3 * len(nt.tabs)
    assert red == 5 + len(nt.tabs)       # 5 folds of the tree + one hinge per tab
    assert all(o == pytest.approx(0.5) for _, _, c, o in lines if c == COLOUR["M"])


def test_round_trip_through_reader(tmp_path):
    svg = pytest.importorskip("freecad_origami.io.svg")
    cp = unfold(folded_miura(ni=4, nj=3))
    path = tmp_path / "rt.svg"
    write_crease_svg(cp, path)
    s = svg.read_svg(path)
    # same number of mountains and valleys
    for k in "MV":
        assert (s.assignment == k).sum() == (cp.assignment == k).sum()
    # the same vertices, not mirrored (the reader flips y back), in user units
    s = s.with_vertices(s.vertices / UU)
    # within the writer's grid: 2^-26 of the extent, half of it at most per coordinate
    step = 2.0 ** -26 * np.ptp(cp.points2d, axis=0).max() * 2
    A = np.array(sorted(map(tuple, np.round(s.vertices[:, :2], 5))))
    B = np.array(sorted(map(tuple, np.round(cp.points2d, 5))))
    assert A.shape == B.shape
    np.testing.assert_allclose(A, B, atol=step)
    # panels counter-clockwise: the mean normal is +z
    assert s.panel_normals[:, 2].min() > 0.999
    # fold angles come back from the opacity
    idx = {tuple(np.round(p, 5)): i for i, p in enumerate(cp.points2d)}
    m = np.array([idx[tuple(np.round(p, 5))] for p in s.vertices[:, :2]])
    for e, (u, v) in enumerate(s.edges):
        if s.assignment[e] in "MV":
            ce = cp.edges.tolist().index(sorted([int(m[u]), int(m[v])]))
            assert s.assignment[e] == cp.assignment[ce]
            assert s.fold_angle[e] == pytest.approx(cp.fold_angle[ce], abs=1e-9)


@pytest.mark.parametrize("name", ["miura-ori.svg", "huffmanWaterbomb.svg"])
def test_real_origami_simulator_file_round_trip(tmp_path, name):
    """A real Origami Simulator pattern: read → unfold (identity) → write → read gives the
    same assignments, fold angles and vertices."""
    import warnings
    src = os.path.join(os.path.join(os.path.join(os.environ.get("ORIGAMI_SHARED", os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared")), "data", "external"), "origami-simulator"), name)
    if not os.path.exists(src):
        pytest.skip("external data not available")
    svg = pytest.importorskip("freecad_origami.io.svg")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = svg.read_svg(src)
        cp = unfold(s)
        np.testing.assert_allclose(cp.points2d, s.vertices[:, :2], atol=1e-12 * s.scale)
        write_crease_svg(cp, tmp_path / name)
        s2 = svg.read_svg(tmp_path / name)
    s2 = s2.with_vertices(s2.vertices / UU)
    for k in "MVBFUC":
        assert (s2.assignment == k).sum() == (s.assignment == k).sum()
    np.testing.assert_allclose(np.sort(np.nan_to_num(s2.fold_angle, nan=999.0)),
                               np.sort(np.nan_to_num(s.fold_angle, nan=999.0)), atol=1e-9)
    A = np.array(sorted(map(tuple, np.round(s2.vertices[:, :2], 7))))
    B = np.array(sorted(map(tuple, np.round(s.vertices[:, :2], 7))))
    np.testing.assert_allclose(A, B, atol=1e-6 * s.scale)


def _os_line_intersect(v1, v2, v3, v4):
    """Origami Simulator's line_intersect (its js/pattern.js, after paulbourke.net), in the
    same IEEE double arithmetic: (t1, t2) along the two lines, or None when parallel."""
    (x1, y1), (x2, y2), (x3, y3), (x4, y4) = v1, v2, v3, v4
    denom = (y4 - y3) * (x2 - x1) - (x4 - x3) * (y2 - y1)
    if denom == 0:
        return None
    return (((x4 - x3) * (y1 - y3) - (y4 - y3) * (x1 - x3)) / denom,
            ((x2 - x1) * (y1 - y3) - (y2 - y1) * (x1 - x3)) / denom)


@pytest.mark.parametrize("kind, fit", [("waterbomb", 200.0), ("miura", 300.0),
                                       ("square-twist", 200.0)])
def test_coordinates_on_an_exact_grid(tmp_path, kind, fit):
    """Origami Simulator's importer intersects every pair of lines: two collinear creases
    meeting at a vertex, written with their 17-digit round-off, gave a "crossing" inside both
    and a new vertex it then removed again ("1 redundant vertices found", the waterbomb at
    --fit 200). On the writer's grid the arithmetic is exact: two lines that share an end
    meet there (t = 0 or 1 exactly) or are parallel."""
    from freecad_origami.core.patterns import make_pattern
    s = make_pattern(kind)
    k = fit * 100.0 / np.ptp(s.vertices[:, :2], axis=0).max()     # 0.01 mm user units
    write_crease_svg(s, tmp_path / "p.svg", scale=k / 100.0)
    _, lines = _lines(tmp_path / "p.svg")
    P = np.array([p for a, b, _, _ in lines for p in (a, b)])
    extent = np.ptp(P, axis=0).max()
    grid = 2.0 ** (26 - np.frexp(extent)[1])
    assert np.array_equal(np.round(P * grid), P * grid)          # every coordinate on the grid
    ends = {}
    for i, (a, b, _, _) in enumerate(lines):
        for p in (a, b):
            ends.setdefault(p, []).append(i)
    inside = []
    for p, at in ends.items():
        for i in at:
            for j in at:
                if i >= j:
                    continue
                (a, b), (c, d) = lines[i][:2], lines[j][:2]
                t = _os_line_intersect(a, b, c, d)
                if t is not None and not (t[0] in (0.0, 1.0) and t[1] in (0.0, 1.0)):
                    inside.append((p, t))
    assert not inside, inside[:3]
