"""Islands larger than the sheet split along hinges (fabrication.kit.split via make_kit):
every piece fits, nothing overlaps, each cut hinge has matching labels on both pieces and a
glue tab (its fold scored) or a tape note. Checked here with independent polygon tests."""
import json

import numpy as np
import pytest

from freecad_origami.cli import main
from freecad_origami.core.generators import make_example
from freecad_origami.errors import OrigamiError
from freecad_origami.fabrication.kit import make_kit
from freecad_origami.fabrication.nets import find_overlaps


def shoelace(P):
    P = np.asarray(P)
    return 0.5 * float(np.dot(P[:, 0], np.roll(P[:, 1], -1)) - np.dot(np.roll(P[:, 0], -1), P[:, 1]))


def _dist_to_segment(q, a, b):
    t = np.clip(np.dot(q - a, b - a) / np.dot(b - a, b - a), 0, 1)
    return float(np.hypot(*(q - (a + t * (b - a)))))


@pytest.fixture(scope="module")
def snub_big():
    s = make_example("snub-dodecahedron")
    fit = make_kit(s, "cardstock", (300, 200), fit_sheet=True, net=True)
    kit = make_kit(s, "cardstock", (300, 200), scale=1.6 * fit.scale, net=True)
    return s, kit


def test_a_net_larger_than_the_sheet_is_split_to_fit(snub_big):
    s, kit = snub_big
    assert len(kit.parts) > 1 and len(kit.sheets) > 1
    assert sorted(f for p in kit.parts for f in p.panels) == list(range(s.n_panels))
    W, H = kit.sheet_size
    for sh in kit.sheets:
        loops = [kit.parts[i].cut_loops[0] for i in sh.parts]
        assert find_overlaps(loops, 0.0) == []
        for L in loops:
            assert L.min() >= 8 - 1e-6 and L[:, 0].max() <= W - 8 + 1e-6
            assert L[:, 1].max() <= H - 8 + 1e-6
    for p in kit.parts:
        # the outline holds its panels (and tabs): outer area ≥ the panels' area
        assert shoelace(p.loops[0]) >= sum(shoelace(P) for P in p.panel_polygons.values()) - 1e-6
    assert any("split along" in w for w in kit.warnings)


def test_each_cut_hinge_is_labelled_on_both_pieces_and_tabbed_or_taped(snub_big):
    s, kit = snub_big
    part_of = {f: p for p in kit.parts for f in p.panels}
    hinges = {h.edge: h for p in kit.parts for h in p.split_hinges}
    assert hinges
    for e, h in hinges.items():
        f, g = h.panels
        pf, pg = part_of[f], part_of[g]
        assert pf is not pg                      # the hinge really is cut
        assert h in pg.split_hinges and h in pf.split_hinges
        # matching labels: f names g along that side, and g names f
        assert any(lab.kind == "side" and lab.neighbour == g for lab in pf.labels if lab.panel == f)
        assert any(lab.kind == "side" and lab.neighbour == f for lab in pg.labels if lab.panel == g)
        # the shared side, as placed on each piece's sheet
        u, v = (int(x) for x in s.edges[e])
        assert h.join in ("tab", "tape")
        if h.join == "tab":
            tp = part_of[h.tab_panel]
            op_panel = g if h.tab_panel == f else f
            other = part_of[op_panel]
            # the tab's panel scores the hinge (it folds the tab), the other piece does not
            assert _creases_on(tp, s, h.tab_panel, u, v), e
            assert not _creases_on(other, s, op_panel, u, v), e
            # the outline runs out past that side: some outline corner is off the panels
            off = [q for q in tp.loops[0] if min(
                min(_dist_to_segment(q, P[i], P[(i + 1) % len(P)]) for i in range(len(P)))
                for P in tp.panel_polygons.values()) > 1e-6]
            assert off
        else:
            assert not _creases_on(pf, s, f, u, v) and not _creases_on(pg, s, g, u, v)


def _creases_on(part, s, f, u, v):
    """The part's creases lying on panel f's side u–v (as placed on the sheet)."""
    P = part.panel_polygons[f]
    ids = [int(w) for w in s.panels[f]]
    a, b = P[ids.index(u)], P[ids.index(v)]
    return [c for c in part.creases
            if min(np.hypot(*(c.segment[0] - a)) + np.hypot(*(c.segment[1] - b)),
                   np.hypot(*(c.segment[0] - b)) + np.hypot(*(c.segment[1] - a))) < 1e-6]


def test_a_panel_larger_than_the_sheet_is_still_refused():
    s = make_example("snub-dodecahedron")
    fit = make_kit(s, "cardstock", (300, 200), fit_sheet=True, net=True)
    with pytest.raises(OrigamiError, match="panel [0-9]+ .*does not fit on the sheet even alone"):
        make_kit(s, "cardstock", (60, 40), scale=fit.scale, net=True)


def test_split_kit_from_the_command_line(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["design", "--example", "snub-dodecahedron", "--out", "snub.fold"]) == 0
    capsys.readouterr()
    assert main(["export", "snub.fold", "--net", "--kit", "k", "--material", "cardstock",
                 "--sheet", "200x150", "--fit", "600"]) == 0
    data = json.loads((tmp_path / "k" / "kit.json").read_text())
    assert data["summary"]["parts"] > 1
    cut = [h for p in data["parts"] for h in p["split_hinges"]]
    assert cut and {h["join"] for h in cut} <= {"tab", "tape"}
    assert any("split along" in w for w in data["warnings"])


def test_a_taped_hinge_is_engraved_on_both_pieces(snub_big, tmp_path, monkeypatch):
    from freecad_origami.fabrication.kit import split
    from freecad_origami.fabrication.kit.nesting import point_in_polygon
    from freecad_origami.io.kit import write_kit
    s, big = snub_big
    # no tab size tried: every cut hinge has "no room for a glue tab" and is taped
    monkeypatch.setattr(split, "_TAB_TRIES", ())
    kit = make_kit(s, "cardstock", (300, 200), scale=big.scale, net=True)
    part_of = {f: p for p in kit.parts for f in p.panels}
    taped = {h.edge: h for p in kit.parts for h in p.split_hinges if h.join == "tape"}
    assert taped, "the split snub has hinges with no room for a tab"
    n_marks = 0
    for e, h in taped.items():
        u, v = (int(x) for x in s.edges[e])
        for f in h.panels:
            p = part_of[f]
            P = p.panel_polygons[f]
            ids = [int(w) for w in s.panels[f]]
            a, b = P[ids.index(u)], P[ids.index(v)]
            # marks of this hinge: every point inside panel f, within 2 mm of the side
            mine = [M for M in p.tape_marks
                    if max(_dist_to_segment(q, a, b) for q in M) <= 2.0]
            assert mine, (e, f)
            for M in mine:
                assert all(point_in_polygon(q, P) for q in M)
                # a bracket: legs towards the side (ends 0.3 mm in), its back deeper
                assert _dist_to_segment(M[0], a, b) == pytest.approx(0.3, abs=1e-6)
                assert _dist_to_segment(M[1], a, b) > _dist_to_segment(M[0], a, b) + 1.0
            n_marks += len(mine)
    assert n_marks == sum(len(p.tape_marks) for p in kit.parts)
    # the front files engrave them: SVG paths titled TAPE, on the ENGRAVE layer's colour
    res = write_kit(kit, tmp_path / "k")
    svg = "".join((tmp_path / "k" / n).read_text() for n in res["files"]
                  if n.endswith("-front.svg"))
    assert svg.count("<title>TAPE</title>") == n_marks
    data = json.loads((tmp_path / "k" / "kit.json").read_text())
    assert sum(len(p["tape_marks"]) for p in data["parts"]) == n_marks
