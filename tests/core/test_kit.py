"""Laser-cut kits (fabrication.kit, io.kit, `export --kit`): geometry checked part by part.

The checks here are computed independently of the kit code where it matters: perforation
lengths from the material table by hand, the back pass mirrored back by the test, overlaps by
nets.find_overlaps (not the nesting), labels inside their panels by a ray-casting test written
here, hinge gaps from t·tan(ρ/2) with ρ the surface's own dihedral.
"""
import csv
import json
import math
import os

import numpy as np
import pytest

from freecad_origami.cli import main
from freecad_origami.errors import FileFormatError, FoldRangeError, OrigamiError
from freecad_origami.fabrication.kit import (PRESETS, get_material, load_materials, make_kit,
                                             materials_table, parse_sheet)
from freecad_origami.fabrication.kit.perforation import crease_pieces
from freecad_origami.fabrication.nets import find_overlaps
from freecad_origami.io.check import check
from freecad_origami.io.kit import kit_files, write_kit

ezdxf = pytest.importorskip("ezdxf")


# ------------------------------------------------------------------ independent helpers
def inside(pt, P):
    """Ray casting, written here (not the kit's routine)."""
    x, y = pt
    c = False
    n = len(P)
    for i in range(n):
        (x1, y1), (x2, y2) = P[i], P[(i + 1) % n]
        if (y1 > y) != (y2 > y) and x < x1 + (x2 - x1) * (y - y1) / (y2 - y1):
            c = not c
    return c


def shoelace(P):
    P = np.asarray(P)
    return 0.5 * float(np.dot(P[:, 0], np.roll(P[:, 1], -1)) - np.dot(np.roll(P[:, 0], -1), P[:, 1]))


def read_dxf(path):
    from ezdxf import recover
    doc, auditor = recover.readfile(str(path))
    assert not auditor.has_errors, [e.message for e in auditor.errors][:3]
    out = {"loops": [], "lines": [], "circles": [], "texts": [], "strokes": []}
    for e in doc.modelspace():
        t = e.dxftype()
        if t == "LWPOLYLINE":
            P = np.array([(p[0], p[1]) for p in e.get_points("xy")])
            if e.closed:
                out["loops"].append((e.dxf.layer, P))
            else:                        # an engraved stroke, its label's text in XDATA
                text = [v for code, v in e.get_xdata("FREECAD_ORIGAMI") if code == 1000]
                out["strokes"].append((e.dxf.layer, text[0], P))
        elif t == "LINE":
            out["lines"].append((e.dxf.layer, np.array([(e.dxf.start.x, e.dxf.start.y),
                                                        (e.dxf.end.x, e.dxf.end.y)])))
        elif t == "CIRCLE":
            out["circles"].append((e.dxf.layer, float(e.dxf.center[0]), float(e.dxf.center[1]),
                                   float(e.dxf.radius)))
        elif t == "TEXT":
            out["texts"].append((e.dxf.layer, e.dxf.text,
                                 np.array((e.dxf.align_point.x, e.dxf.align_point.y)),
                                 float(e.dxf.height)))
    return doc, out


def seg_key(S):
    a, b = np.round(np.asarray(S), 6)
    return tuple(sorted([tuple(a), tuple(b)]))


# ------------------------------------------------------------------ materials
def test_presets_cover_the_issue():
    want = {"paper": 0.2, "cardstock": 0.5, "polypropylene": 0.5, "plywood": 3.0,
            "mdf": 3.0, "acrylic": 3.0}
    for name, t in want.items():
        assert PRESETS[name].thickness == t
    assert PRESETS["acrylic"].panel_rule == "offset"
    assert PRESETS["plywood-sandwich"].panel_rule == "tapered"
    assert PRESETS["cardstock"].crease == "perforate" and PRESETS["paper"].crease == "score"
    text = materials_table()
    assert all(f"{n}:" in text for n in want)


def test_perforation_and_clearance_follow_the_fold_angle():
    m = PRESETS["cardstock"]
    assert m.perforation(0) == pytest.approx((1.5, 2.5))
    assert m.perforation(180) == pytest.approx((4.0, 1.0))
    assert m.perforation(90) == pytest.approx((2.75, 1.75))
    assert m.perforation(-90) == m.perforation(90)
    assert m.clearance(0) == pytest.approx(0.6) and m.clearance(180) == pytest.approx(1.8)


@pytest.mark.parametrize("rho", [30.0, 90.0, 150.0])
def test_hinge_gap_rules(rho):
    r = math.radians(rho)
    taper = PRESETS["plywood-sandwich"]
    assert taper.hinge_gap(rho) == pytest.approx(1.5 * math.tan(r / 2) + 0.3)
    face = PRESETS["plywood"]
    assert face.hinge_gap(rho, True, True) == pytest.approx(3 * math.tan(r / 2) + 0.3)
    assert face.hinge_gap(rho, True, False) == pytest.approx(
        3 * math.tan(max(0.0, r - math.pi / 2)) + 0.3)
    assert face.hinge_gap(rho, False, True) == pytest.approx(0.3)


def test_a_fold_past_the_material_is_a_fold_range_error():
    with pytest.raises(FoldRangeError) as e:
        PRESETS["plywood"].hinge_gap(178.0)
    assert e.value.max_fold_degrees == 175.0
    with pytest.raises(FoldRangeError):
        PRESETS["acrylic"].hinge_gap(180.0, True, True)
    assert PRESETS["acrylic"].hinge_gap(180.0, False, False) == pytest.approx(0.2)


def test_user_file_overrides_and_adds(tmp_path):
    f = tmp_path / "m.json"
    f.write_text(json.dumps({"materials": {
        "cardstock": {"kerf": 0.3, "perf_cut": [1, 2]},
        "kraft": {"base": "paper", "thickness": 0.3, "layers": {"CUT": [7, "#000000"]}}}}))
    table = load_materials(str(f))
    assert table["cardstock"].kerf == 0.3 and table["cardstock"].perf_cut == (1, 2)
    assert table["cardstock"].perf_skip == PRESETS["cardstock"].perf_skip
    assert table["kraft"].crease == "score" and table["kraft"].thickness == 0.3
    assert table["kraft"].layers["CUT"] == (7, "#000000")
    assert get_material("kraft", str(f)).name == "kraft"
    assert PRESETS["cardstock"].kerf == 0.12          # the presets themselves unchanged


@pytest.mark.parametrize("entry, words", [
    ({"cardstock": {"kerf": -1}}, "kerf"),
    ({"cardstock": {"speed": 3}}, "unknown field"),
    ({"x": {"base": "nothing"}}, "unknown base"),
    ({"cardstock": {"perf_cut": [1]}}, "perf_cut"),
    ({"cardstock": {"crease": "melt"}}, "crease"),
])
def test_bad_user_file_is_named(tmp_path, entry, words):
    f = tmp_path / "m.json"
    f.write_text(json.dumps({"materials": entry}))
    with pytest.raises(FileFormatError, match=words):
        load_materials(str(f))


def test_parse_sheet():
    assert parse_sheet("600x400") == (600.0, 400.0)
    assert parse_sheet("300×200") == (300.0, 200.0)
    for bad in ("600", "ax3", "0x5", "-3x4", "nanx4", "1e9x3"):
        with pytest.raises(OrigamiError):
            parse_sheet(bad)


# ------------------------------------------------------------------ perforation
@pytest.mark.parametrize("L, rho", [(40.0, 90.0), (40.0, 170.0), (13.3, 30.0), (3.0, 90.0)])
def test_perforation_pieces_measured(L, rho):
    m = PRESETS["cardstock"]
    a, b = np.array([10.0, 5.0]), np.array([10.0, 5.0]) + L * np.array([0.6, 0.8])
    pcs = crease_pieces(a, b, rho, m)
    cut, skip = m.perforation(rho)
    c = min(m.clearance(rho), 0.25 * L)
    t = (b - a) / L
    s = [float(np.dot(p[0] - a, t)) for p in pcs]
    e = [float(np.dot(p[1] - a, t)) for p in pcs]
    for p in pcs:                                   # on the crease line
        for q in p:
            d = q - a
            assert abs(d[0] * t[1] - d[1] * t[0]) < 1e-9
    assert s[0] == pytest.approx(L - e[-1], abs=1e-9)      # centred
    assert s[0] >= c - 1e-9
    if cut < L - 2 * c:
        assert all(x - y == pytest.approx(cut) for x, y in zip(e, s))
        assert all(s[i + 1] - e[i] == pytest.approx(skip) for i in range(len(s) - 1))
        # as many as fit: one more would not
        assert len(pcs) * cut + (len(pcs) - 1) * skip <= L - 2 * c + 1e-9
        assert (len(pcs) + 1) * cut + len(pcs) * skip > L - 2 * c
    else:
        assert len(pcs) == 1 and e[0] - s[0] == pytest.approx(L - 2 * c)


def test_score_is_one_piece_short_of_the_corners():
    m = PRESETS["paper"]
    pcs = crease_pieces([0, 0], [20, 0], 120.0, m)
    assert len(pcs) == 1
    assert pcs[0][0][0] == pytest.approx(m.clearance(120))
    assert pcs[0][1][0] == pytest.approx(20 - m.clearance(120))


# ------------------------------------------------------------------ the snub kit (done-when)
@pytest.fixture(scope="module")
def snub_cli(tmp_path_factory):
    """`export designs/snub.fold --net --kit out/ --material cardstock --sheet 300x200`."""
    root = tmp_path_factory.mktemp("snubkit")
    (root / "designs").mkdir()
    cwd = os.getcwd()
    os.chdir(root)
    try:
        assert main(["design", "--example", "snub-dodecahedron", "--out",
                     "designs/snub.fold"]) == 0
        assert main(["export", "designs/snub.fold", "--net", "--kit", "out/", "--material",
                     "cardstock", "--sheet", "300x200"]) == 0
    finally:
        os.chdir(cwd)
    from freecad_origami import io
    surface = io.read(str(root / "designs" / "snub.fold"))
    kit = make_kit(surface, "cardstock", (300, 200), fit_sheet=True, net=True)
    return root / "out", kit, surface


def test_snub_kit_files_complete_and_checked(snub_cli):
    out, kit, _ = snub_cli
    names = sorted(os.listdir(out))
    assert names == sorted(kit_files(kit))
    assert {"sheet-1-front.dxf", "sheet-1-back.dxf", "sheet-1-front.svg", "sheet-1-back.svg",
            "cutlist.csv", "overview.svg", "kit.json"} <= set(names)
    for n in names:
        if n.endswith((".dxf", ".svg")):
            rep = check(str(out / n))
            assert rep.ok, (n, rep.text())


def test_snub_kit_part_by_part(snub_cli):
    out, kit, surface = snub_cli
    m = kit.material
    assert kit.double_sided and len(kit.sheets) == 1
    # every panel in exactly one part, every part's panels labelled inside, neighbours named
    seen = sorted(f for p in kit.parts for f in p.panels)
    assert seen == list(range(surface.n_panels))
    _doc, front = read_dxf(out / "sheet-1-front.dxf")
    _doc, back = read_dxf(out / "sheet-1-back.dxf")
    W, H = kit.sheet_size
    cut_loops = [L for layer, L in front["loops"] if layer == "CUT"]
    assert len(cut_loops) == sum(len(p.cut_loops) for p in kit.parts)
    # labels are engraved paths, not TEXT entities: every stroke of the file is a stroke
    # of a label (or of the FRONT mark in the border), on ENGRAVE
    assert front["texts"] == [] and back["texts"] == []
    strokes = front["strokes"]
    assert {layer for layer, _t, _S in strokes} == {"ENGRAVE"}
    file_strokes = {}
    for _layer, text, S in strokes:
        file_strokes.setdefault(text, []).append(S)
    mark = [t for t in file_strokes if t.startswith("FRONT 1/1")]
    assert len(mark) == 1
    for S in file_strokes[mark[0]]:                 # the mark stays in the bottom border
        assert S[:, 1].min() >= 0 and S[:, 1].max() <= 8 and S[:, 0].min() >= 8 - 1e-9
    n_label_strokes = sum(len(lab.strokes()) for p in kit.parts for lab in p.labels)
    assert len(strokes) - len(file_strokes[mark[0]]) == n_label_strokes > 0
    for p in kit.parts:
        assert not p.missed_labels
        for f in p.panels:
            P = p.panel_polygons[f]
            mine = [lab for lab in p.labels if lab.panel == f]
            assert [lab.text for lab in mine if lab.kind == "panel"] == [str(f)]
            nb = {int(g) for g in range(surface.n_panels) if g != f and
                  set(surface.panels[g]) & set(surface.panels[f]) and
                  len(set(surface.panels[g]) & set(surface.panels[f])) == 2}
            assert {lab.neighbour for lab in mine if lab.kind == "side"} == nb
            for lab in mine:
                assert all(inside(q, P) for q in lab.box), (f, lab.text)
                # its strokes are in the file under its text, every point inside its panel
                mine_s = lab.strokes()
                assert mine_s
                for S in mine_s:
                    assert any(len(T) == len(S) and np.allclose(T, S, atol=1e-9)
                               for T in file_strokes[lab.text])
                    assert all(inside(q, P) for q in S), (f, lab.text)
                assert any(inside(lab.position, L) for L in cut_loops)
    # valleys on the front, mountains on the back; perforation lengths from the material
    fr = {seg_key(S) for layer, S in front["lines"] if layer == "SCORE"}
    bk = {seg_key(S) for layer, S in back["lines"] if layer == "SCORE"}
    n_front = n_back = 0
    for p in kit.parts:
        for c in p.creases:
            assert c.side == ("back" if c.kind == "M" else "front")
            cut, skip = m.perforation(c.rho)
            L = float(np.hypot(*(c.segment[1] - c.segment[0])))
            for q in c.pieces:
                length = float(np.hypot(*(q[1] - q[0])))
                assert length == pytest.approx(cut) or (
                    len(c.pieces) == 1 and length < cut + 1e-9 and
                    length == pytest.approx(L - 2 * min(m.clearance(c.rho), 0.25 * L)))
                if c.side == "front":
                    assert seg_key(q) in fr
                    n_front += 1
                else:                      # the back pass mirrored back onto the front
                    Q = np.array(q)
                    assert seg_key(np.column_stack([W - Q[:, 0], Q[:, 1]])) in bk
                    n_back += 1
    assert n_front == len(fr) and n_back == len(bk) and n_front > 0 and n_back > 0
    # mirror alignment to 1e-6 mm: every back line mirrored lies on a mountain crease
    mountains = [c.segment for p in kit.parts for c in p.creases if c.kind == "M"]
    for layer, S in back["lines"]:
        Q = np.column_stack([W - S[:, 0], S[:, 1]])
        best = min(max(_dist_to_segment(q, a, b) for q in Q) for a, b in mountains)
        assert best < 1e-6
    # registration holes: cut on the front, marked at the mirror on the back, and the set is
    # the same after the flip (pins through them fit both passes)
    hf = sorted((round(x, 9), round(y, 9)) for layer, x, y, r in front["circles"] if layer == "CUT")
    hb = sorted((round(W - x, 9), round(y, 9)) for layer, x, y, r in back["circles"]
                if layer == "ALIGN")
    assert len(hf) == 3 and hf == hb
    assert sorted((round(W - x, 9), y) for x, y in hf) == hf
    # parts inside the sheet's border, away from the holes
    for L in cut_loops:
        assert L[:, 0].min() >= 8 - 1e-6 and L[:, 0].max() <= W - 8 + 1e-6
        assert L[:, 1].min() >= 8 - 1e-6 and L[:, 1].max() <= H - 8 + 1e-6


def _dist_to_segment(q, a, b):
    a, b, q = map(np.asarray, (a, b, q))
    t = np.clip(np.dot(q - a, b - a) / np.dot(b - a, b - a), 0, 1)
    return float(np.hypot(*(q - (a + t * (b - a)))))


def test_snub_kit_kerf_and_cut_list(snub_cli):
    out, kit, _ = snub_cli
    m = kit.material
    for p in kit.parts:
        outer, cut = p.loops[0], p.cut_loops[0]
        # the laser path runs outside the material, the kerf/2 away (a mitre reaching at most
        # 4 × that at a sharp corner; a slit narrower than the kerf is followed to its tip, so
        # no corner of the part is left uncut)
        for q in outer:
            d = min(_dist_to_segment(q, cut[j], cut[(j + 1) % len(cut)]) for j in range(len(cut)))
            assert d <= 4 * m.kerf / 2 + 1e-9
        assert shoelace(cut) > shoelace(outer) > 0
        for q in cut:        # never further into the part than kerf/2 (at slit tips: on it)
            if inside(q, outer):
                d = min(_dist_to_segment(q, outer[j], outer[(j + 1) % len(outer)])
                        for j in range(len(outer)))
                assert d <= m.kerf / 2 + 1e-9
    rows = list(csv.DictReader(open(out / "cutlist.csv")))
    assert [r["part"] for r in rows] == [p.name for p in kit.parts] + ["TOTAL"]
    total = rows[-1]
    assert float(total["cut_mm"]) == pytest.approx(kit.cut_length, abs=0.1)
    assert float(total["score_front_mm"]) + float(total["score_back_mm"]) == pytest.approx(
        kit.score_length(), abs=0.2)
    cut_parts = sum(float(r["cut_mm"]) for r in rows[:-1])
    holes = 3 * 2 * math.pi * 1.5
    assert cut_parts + holes == pytest.approx(kit.cut_length, abs=0.1 * len(rows))
    s = kit.summary()
    t = (s["cut_length_mm"] / m.cut_speed + s["score_length_mm"] / m.score_speed
         + s["engrave_length_mm"] / m.engrave_speed + kit.n_pierces * m.pierce_time)
    assert s["cut_time_s"] == pytest.approx(t)
    data = json.loads((out / "kit.json").read_text())
    assert data["summary"]["parts"] == len(kit.parts)
    assert "1 sheet(s) of 300 × 200 mm" in (out / "overview.svg").read_text()


# ------------------------------------------------------------------ plywood Miura
@pytest.fixture(scope="module")
def folded_miura():
    from freecad_origami.core import recipes
    from freecad_origami.core.folding import simulate_folding
    from freecad_origami.fabrication.unfold import unfold
    s = recipes.design_example("miura").surface
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_folding(s, to_degrees=150.0, frames=12)
    surfs = res.surfaces()
    x0, y0, x1, y1 = unfold(s).drawing().bounds()
    k = 200.0 / max(x1 - x0, y1 - y0)
    f = surfs[len(surfs) // 2]
    return f.with_vertices(f.vertices * k)


def test_plywood_miura_kit_has_the_hinge_gaps(folded_miura, tmp_path):
    from freecad_origami.fabrication.unfold import panel_frames
    s = folded_miura
    kit = make_kit(s, "plywood", (300, 200))
    m = kit.material
    assert kit.mode == "panels" and len(kit.parts) == s.n_panels and not kit.double_sided
    rho = np.degrees(s.fold_angles)          # the surface's own dihedral, valley +
    faces = {p.hinge_face for p in kit.parts}
    assert len(faces) == 1                   # one face hinge for the whole sheet
    sigma = 1.0 if faces == {"back"} else -1.0
    local = panel_frames(s)
    checked = 0
    for p in kit.parts:
        f = p.panels[0]
        P = local[f]
        Q = p.loops[0]
        assert len(Q) == len(P) == 4
        pan = [int(v) for v in s.panels[f]]
        exp = []
        for a, b in zip(pan, pan[1:] + pan[:1]):
            e = s.edge_index(a, b)
            if s.is_boundary_edge[e]:
                exp.append(0.0)
                continue
            r = rho[e]
            towards = (1.0 if r > 0 else -1.0) == sigma    # both panels: the same face
            t = m.thickness
            exp.append((t * math.tan(math.radians(abs(r)) / 2) if towards else 0.0)
                       + m.hinge_clearance)
        assert p.gaps == pytest.approx(exp, abs=1e-9)
        # measured: distance between opposite sides of the parallelogram shrinks by the gaps
        for i in (0, 1):
            j = i + 2

            def width(R):
                a, b = R[i], R[(i + 1) % 4]
                n = np.array([-(b - a)[1], (b - a)[0]]) / np.hypot(*(b - a))
                return abs(float(np.dot(R[j] - a, n)))
            assert width(P) - width(Q) == pytest.approx(exp[i] + exp[j], abs=1e-6)
            checked += 1
    assert checked == 2 * s.n_panels
    assert max(max(p.gaps) for p in kit.parts) > 1.0      # real gaps, not only the clearance
    res = write_kit(kit, tmp_path / "ply")
    assert "sheet-1-back.dxf" not in res["files"]
    for n in res["files"]:
        if n.endswith((".dxf", ".svg")):
            assert check(str(tmp_path / "ply" / n)).ok
    rows = list(csv.DictReader(open(tmp_path / "ply" / "cutlist.csv")))
    assert {r["hinge_face"] for r in rows[:-1]} == faces


def test_several_sheets_never_overlap(folded_miura, tmp_path):
    kit = make_kit(folded_miura, "acrylic", (160, 100))
    assert len(kit.sheets) >= 3
    W, H = kit.sheet_size
    area = 0.0
    for s in kit.sheets:
        loops = [kit.parts[i].cut_loops[0] for i in s.parts]
        assert find_overlaps(loops, 0.0) == []
        # spacing kept: grow each loop's bbox by half the spacing — still disjoint
        for L in loops:
            assert L.min() >= 5 - 1e-6 and L[:, 0].max() <= W - 5 + 1e-6
            assert L[:, 1].max() <= H - 5 + 1e-6
        area += sum(shoelace(kit.parts[i].loops[0]) for i in s.parts)
    assert kit.utilisation == pytest.approx(area / (len(kit.sheets) * W * H))
    assert sorted(i for s in kit.sheets for i in s.parts) == list(range(len(kit.parts)))
    # the files say the same: read each sheet's DXF back and test its outlines
    write_kit(kit, tmp_path / "acr")
    for s in kit.sheets:
        _doc, ent = read_dxf(tmp_path / "acr" / f"sheet-{s.index + 1}-front.dxf")
        loops = [L for layer, L in ent["loops"] if layer == "CUT"]
        assert len(loops) == len(s.parts)
        assert find_overlaps([L if shoelace(L) > 0 else L[::-1] for L in loops], 0.0) == []


def _outline_distance(A, B):
    """Smallest distance between two disjoint polygons' outlines (vertex to side, both ways)."""
    d = math.inf
    for P, Q in ((A, B), (B, A)):
        for q in P:
            for j in range(len(Q)):
                a, b = Q[j], Q[(j + 1) % len(Q)]
                t = np.clip(np.dot(q - a, b - a) / np.dot(b - a, b - a), 0, 1)
                d = min(d, float(np.hypot(*(q - (a + t * (b - a))))))
    return d


@pytest.mark.parametrize("sheet, top_max, first_min, n_sheets", [((300, 200), 155.0, 16, 1),
                                                                 ((200, 150), 145.0, 8, 2)])
def test_plywood_miura_parts_pack_at_the_spacing(folded_miura, sheet, top_max, first_min,
                                                 n_sheets):
    # the 16 panels are two mirror-image parallelograms (no rotation makes one the other);
    # round 1's raster fill reached 156.2 mm up the 300 × 200 sheet, each part 3.6–4.1 mm
    # from its nearest neighbour, and boxes took 3 sheets of 200 × 150. How many panels the
    # greedy fill puts on the first 200 × 150 sheet depends on the order of equal-area
    # panels (8–10 over orders); that order is now the parts' own (see the next test)
    kit = make_kit(folded_miura, "plywood", sheet)
    sp = kit.material.spacing
    first = [kit.parts[i].cut_loops[0] for i in kit.sheets[0].parts]
    assert len(kit.sheets) == n_sheets
    assert len(first) >= first_min
    assert max(float(L[:, 1].max()) for L in first) <= top_max
    for s in kit.sheets:
        loops = [kit.parts[i].cut_loops[0] for i in s.parts]
        assert find_overlaps(loops, 0.0) == []
        near = [min(_outline_distance(A, B) for j, B in enumerate(loops) if j != i)
                for i, A in enumerate(loops)]
        assert min(near) >= sp - 1e-6
        # slid to contact: most parts end exactly the spacing from a neighbour
        assert sum(abs(d - sp) < 1e-4 for d in near) >= 0.75 * len(loops)



def test_the_layout_does_not_depend_on_rounding_noise(folded_miura):
    """A change of 4e-14 mm in the folded Miura (a different but equivalent order of floating
    operations in the second-order search) had swapped two mirror-image panels of equal area
    in the largest-first order and put 9 instead of 10 panels on the first sheet."""
    rng = np.random.default_rng(3)
    X = folded_miura.vertices
    noisy = folded_miura.with_vertices(X + rng.uniform(-1, 1, X.shape) * 1e-12 * np.abs(X).max())
    a = make_kit(folded_miura, "plywood", (200, 150))
    b = make_kit(noisy, "plywood", (200, 150))
    assert [list(s.parts) for s in a.sheets] == [list(s.parts) for s in b.sheets]
    for pa, pb in zip(a.parts, b.parts):
        assert np.abs(pa.cut_loops[0] - pb.cut_loops[0]).max() < 1e-6

def test_offset_acrylic_panels_pick_their_side(folded_miura):
    kit = make_kit(folded_miura, "acrylic", (300, 200))
    faces = [p.hinge_face for p in kit.parts]
    assert set(faces) <= {"front", "back"}
    # the offset rule: a crease folding away from both panels' material needs no more than
    # the clearance, so the total gap is below the single-face plywood rule's
    ply = make_kit(folded_miura, "plywood", (300, 200))
    assert sum(sum(p.gaps) for p in kit.parts) < sum(sum(p.gaps) for p in ply.parts)


def test_fold_too_far_for_the_panels_is_an_error(folded_miura):
    with pytest.raises(FoldRangeError):
        make_kit(folded_miura, "plywood", (300, 200), rho=179.0)
    with pytest.raises(FoldRangeError, match="leave nothing"):
        make_kit(folded_miura, "plywood", (300, 200), rho=174.0)


# ------------------------------------------------------------------ command line
def test_materials_command(capsys):
    assert main(["materials"]) == 0
    out = capsys.readouterr().out
    assert "cardstock:" in out and "acrylic:" in out
    assert main(["materials", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["plywood"]["thickness"] == 3.0


@pytest.mark.parametrize("extra, words", [
    (["--kit", "k", "--material", "wood"], "unknown material 'wood'"),
    (["--kit", "k", "--sheet", "3x"], "--sheet"),
    (["--kit", "nofolder/k"], "does not exist"),
    (["--kit", "snub.fold"], "is a file"),
    (["--material", "paper"], "need --kit"),
    (["--kit", "k", "--sheet", "30x20", "--fit", "400"], "does not fit"),
])
def test_kit_bad_options(tmp_path, monkeypatch, capsys, snub_cli, extra, words):
    import shutil
    shutil.copy(snub_cli[0].parent / "designs" / "snub.fold", tmp_path / "snub.fold")
    monkeypatch.chdir(tmp_path)
    before = sorted(os.listdir(tmp_path))
    rc = main(["export", "snub.fold", "--net", *extra])
    err = capsys.readouterr().err
    assert rc == 2
    lines = [x for x in err.splitlines() if x.startswith("error:")]
    assert len(lines) == 1 and words in lines[0], err
    assert "Traceback" not in err
    assert sorted(os.listdir(tmp_path)) == before


def test_materials_file_must_be_a_regular_file(tmp_path):
    with pytest.raises(FileFormatError, match="regular"):
        load_materials(str(tmp_path))
    with pytest.raises(FileFormatError, match="cannot read"):
        load_materials(str(tmp_path / "missing.json"))
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(FileFormatError, match="not a readable JSON"):
        load_materials(str(tmp_path / "bad.json"))


def test_plywood_miura_kit_from_the_command_line(folded_miura, tmp_path, monkeypatch, capsys):
    from freecad_origami import io
    monkeypatch.chdir(tmp_path)
    io.write(folded_miura, "miura-folded.fold")
    assert main(["export", "miura-folded.fold", "--kit", "ply", "--material", "plywood",
                 "--sheet", "300x200"]) == 0
    assert "16 part(s) on 1 sheet(s)" in capsys.readouterr().out
    rows = list(csv.DictReader(open(tmp_path / "ply" / "cutlist.csv")))
    assert len(rows) == 17 and rows[-1]["part"] == "TOTAL"
    gaps = [float(r["max_gap_mm"]) for r in rows[:-1]]
    kit = make_kit(folded_miura, "plywood", (300, 200))
    assert gaps == pytest.approx([round(max(p.gaps), 3) for p in kit.parts])
    assert max(gaps) > 1.0 and not (tmp_path / "ply" / "sheet-1-back.dxf").exists()
    assert json.loads((tmp_path / "ply" / "kit.json").read_text())["summary"]["scale"] == 1.0


def test_single_sided_mode_puts_every_crease_on_the_front(tmp_path):
    from freecad_origami.core.generators import make_example
    f = tmp_path / "m.json"
    f.write_text(json.dumps({"materials": {"card1": {"base": "cardstock",
                                                     "double_sided": False}}}))
    s = make_example("snub-dodecahedron")
    kit = make_kit(s, "card1", (300, 200), fit_sheet=True, net=True, materials_file=str(f))
    assert not kit.double_sided and all(sh.holes == [] for sh in kit.sheets)
    kinds = {c.kind for p in kit.parts for c in p.creases}
    assert "M" in kinds and {c.side for p in kit.parts for c in p.creases} == {"front"}
    res = write_kit(kit, tmp_path / "k")
    assert not any("back" in n for n in res["files"])
    _doc, ent = read_dxf(tmp_path / "k" / "sheet-1-front.dxf")
    n = sum(len(c.pieces) for p in kit.parts for c in p.creases)
    assert sum(1 for layer, _ in ent["lines"] if layer == "SCORE") == n


def test_fit_sheet_with_stiff_panels_from_model_units(folded_miura):
    s = folded_miura.with_vertices(folded_miura.vertices / 100.0)    # panels < 1 unit
    kit = make_kit(s, "plywood", (300, 200), fit_sheet=True)
    assert len(kit.sheets) == len(kit.parts)                       # each fills a sheet
    from freecad_origami.fabrication.kit.nesting import min_area_angle, transform
    longest = max(max(np.ptp(transform(p.cut_loops[0], min_area_angle(p.cut_loops[0]), (0, 0)),
                             axis=0)) for p in kit.parts)
    assert 0.98 * 290 < longest <= 290 + 1e-6


def test_kit_to_dict_has_the_files_written_and_removed(folded_miura, tmp_path):
    from freecad_origami.io.kit import kit_files
    big = make_kit(folded_miura, "acrylic", (160, 100))
    assert big.to_dict()["files"] == [] and big.to_dict()["removed"] == []
    write_kit(big, tmp_path / "k")
    d = big.to_dict()
    assert d["files"] == kit_files(big) and d["removed"] == []
    assert all((tmp_path / "k" / n).exists() for n in d["files"])
    small = make_kit(folded_miura, "acrylic", (300, 200))
    assert len(small.sheets) < len(big.sheets)
    write_kit(small, tmp_path / "k")
    d = small.to_dict()
    gone = sorted(set(kit_files(big)) - set(kit_files(small)))
    assert gone and sorted(d["removed"]) == gone
    assert not any((tmp_path / "k" / n).exists() for n in gone)
    assert json.loads(json.dumps(d))["files"] == kit_files(small)
