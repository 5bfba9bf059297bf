"""A laser kit at a maker's boundaries: a scale the material cannot make is refused with the
sheet or scale that works; a sandwich material's two copies of every panel are all on the
sheets (DXF, cut list, overview and kit.json agree); the assembly steps follow the net."""
import json
import os

import numpy as np
import pytest

from freecad_origami.cli import main
from freecad_origami.errors import KitScaleError
from freecad_origami.fabrication.kit import PRESETS, get_material, make_kit
from freecad_origami.fabrication.nets import net
from freecad_origami.io.kit import write_kit


@pytest.fixture(scope="module")
def snub():
    from freecad_origami.core import recipes
    return recipes.design_example("snub-dodecahedron").surface


@pytest.fixture(scope="module")
def miura():
    from freecad_origami.core.patterns import make_pattern
    s = make_pattern("miura", fold=0.5)
    lo, hi = s.vertices.min(axis=0), s.vertices.max(axis=0)
    return s.with_vertices(s.vertices * (150.0 / float(np.max(hi - lo))))


def _cut_loops(path):
    from ezdxf import recover
    doc, auditor = recover.readfile(str(path))
    assert not auditor.has_errors
    return [np.array([(p[0], p[1]) for p in e.get_points("xy")])
            for e in doc.modelspace().query("LWPOLYLINE") if e.closed and e.dxf.layer == "CUT"]


def _perimeter(P):
    return float(np.sum(np.hypot(*(np.roll(P, -1, axis=0) - P).T)))


# ------------------------------------------------------------------ F3: too small to make
def test_min_side_rule_of_the_presets():
    card = PRESETS["cardstock"]       # 2 × clearance 0.6 + max(min feature 1.5, cut 1.5)
    assert card.min_side() == pytest.approx(2 * 0.6 + 1.5)
    paper = PRESETS["paper"]          # scored: 2 × 0.3 + min feature 1.0
    assert paper.min_side() == pytest.approx(2 * 0.3 + 1.0)


def test_min_feature_comes_from_the_materials_file(tmp_path):
    f = tmp_path / "m.json"
    f.write_text(json.dumps({"materials": {"cardstock": {"min_feature": 3.0}}}))
    assert get_material("cardstock", str(f)).min_side() == pytest.approx(2 * 0.6 + 3.0)


def test_a_kit_too_small_for_its_material_is_refused_with_the_sheet_that_works(snub):
    with pytest.raises(KitScaleError) as e:
        make_kit(snub, "cardstock", (30, 20), fit_sheet=True, net=True)
    exc = e.value
    shortest = float(np.min(snub.edge_lengths))
    need = PRESETS["cardstock"].min_side()
    assert "shortest panel side" in str(exc) and f"{need:.3g} mm" in str(exc)
    assert exc.factor > 1 and exc.min_scale == pytest.approx(need / shortest)
    W, H = exc.min_sheet
    assert W > 30 and H > 20
    kit = make_kit(snub, "cardstock", (W, H), fit_sheet=True, net=True)
    # independent of the check: the net's edges are the surface's, times the kit's scale
    assert shortest * kit.scale >= need


def test_a_given_scale_below_the_material_is_refused(miura):
    short = float(np.min(miura.edge_lengths))
    need = PRESETS["cardstock"].min_side()
    k = 0.5 * need / short
    with pytest.raises(KitScaleError) as e:
        make_kit(miura, "cardstock", (600, 400), scale=k)
    assert e.value.min_sheet is None
    assert e.value.min_scale == pytest.approx(need / short)
    kit = make_kit(miura, "cardstock", (600, 400), scale=e.value.min_scale * 1.001)
    assert short * kit.scale >= need


def test_cli_refuses_the_unbuildable_kit_and_writes_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)          # restored after the test: later tests run from the checkout
    assert main(["design", "--example", "snub-dodecahedron", "--out", "snub.fold"]) == 0
    capsys.readouterr()
    assert main(["export", "snub.fold", "--net", "--kit", "kitE", "--material", "cardstock",
                 "--sheet", "30x20"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: export --kit: the shortest panel side")
    assert "--sheet of at least" in err[0]
    assert not (tmp_path / "kitE").exists() or not os.listdir(tmp_path / "kitE")
    assert main(["export", "snub.fold", "--net", "--kit", "kitF", "--material", "cardstock",
                 "--scale", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "give --scale" in err[0]


# ------------------------------------------------------------------ F4: both copies
@pytest.fixture(scope="module")
def sandwich(miura, tmp_path_factory):
    kit = make_kit(miura, "plywood-sandwich", (300, 200))
    out = tmp_path_factory.mktemp("sw")
    write_kit(kit, out)
    return kit, out


def test_sandwich_nests_every_copy(sandwich, miura):
    kit, out = sandwich
    F = miura.n_panels
    assert kit.n_copies == 2 and len(kit.parts) == 2 * F
    loops = [L for s in kit.sheets for L in _cut_loops(out / f"sheet-{s.index + 1}-front.dxf")]
    assert len(loops) == F * kit.n_copies          # one outline per panel copy, all cut
    names = sorted(p.name for p in kit.parts)
    assert names == sorted([f"P{f}{c}" for f in range(F) for c in "ab"])
    # the cut length is what the DXF files draw, each copy once
    assert sum(_perimeter(L) for L in loops) == pytest.approx(kit.cut_length, rel=1e-6)
    s = kit.summary()
    assert s["parts"] == 2 * F and s["panels"] == F
    area = sum(abs(0.5 * np.sum(L[:, 0] * np.roll(L[:, 1], -1) - np.roll(L[:, 0], -1) * L[:, 1]))
               for L in loops)
    assert s["utilisation"] == pytest.approx(area / (len(kit.sheets) * 300 * 200), rel=0.02)


def test_sandwich_cut_list_overview_and_json_agree(sandwich, miura):
    kit, out = sandwich
    rows = (out / "cutlist.csv").read_text().strip().splitlines()
    body = [r for r in rows[1:] if not r.startswith("TOTAL")]
    assert len(body) == 2 * miura.n_panels and all(r.split(",")[2] == "1" for r in body)
    text = (out / "overview.svg").read_text()
    assert f"{miura.n_panels} panels × 2 copies" in text
    assert "score" not in text                    # no scores for a material without them
    data = json.loads((out / "kit.json").read_text())
    assert data["summary"]["parts"] == 2 * miura.n_panels
    assert len(data["parts"]) == 2 * miura.n_panels


def test_one_copy_materials_keep_one_copy(miura):
    kit = make_kit(miura, "plywood", (600, 400))
    assert kit.n_copies == 1 and len(kit.parts) == miura.n_panels
    assert all(p.copy == 0 for p in kit.parts)


# ------------------------------------------------------------------ F5: assembly
def test_net_assembly_joins_every_cut_edge_once_in_tree_order(snub, tmp_path):
    kit = make_kit(snub, "cardstock", (600, 400), fit_sheet=True, net=True)
    n = net(snub, tabs=True)            # the same net, built again independently of the kit
    assert kit.mode == "net" and not any(p.split_hinges for p in kit.parts)
    steps = kit.assembly
    assert steps[0]["action"] == "fold"
    joins = steps[1:]
    assert [s["step"] for s in steps] == list(range(1, len(steps) + 1))
    # the cut edges: interior edges neither in the tree nor glued back
    tree = {int(n.parent_edge[f]) for f in range(snub.n_panels) if n.parent[f] >= 0}
    tree |= {int(e) for e in n.rejoined}
    interior = [e for e in range(len(snub.edges))
                if int(np.sum([sorted(map(int, snub.edges[e])) == sorted(
                    (int(a), int(b))) for p in snub.panels
                    for a, b in zip(p, list(p[1:]) + list(p[:1]))])) == 2]
    cut = {tuple(sorted(map(int, snub.edges[e]))) for e in interior if e not in tree}
    assert len(cut) == len(interior) - (snub.n_panels - n.n_islands) - len(n.rejoined)
    got = [tuple(s["edge"]) for s in joins]
    assert len(got) == len(set(got)) and set(got) == cut
    # every tab once, on its own panel
    tabs = {tuple(sorted(map(int, snub.edges[int(n.segment_edge[t.segment])]))): int(t.panel)
            for t in n.tabs}
    glued = {tuple(s["edge"]): s["panels"][0] for s in joins if s["action"] == "glue"}
    assert glued == tabs
    # the order: a join comes once both its panels are placed in the tree walk
    rank = {int(f): i for i, f in enumerate(int(f) for isl in n.islands for f in isl)}
    key = [max(rank[a], rank[b]) for a, b in (s["panels"] for s in joins)]
    assert key == sorted(key)
    # written: kit.json has the steps, the overview shows each one
    write_kit(kit, tmp_path)
    data = json.loads((tmp_path / "kit.json").read_text())
    assert data["assembly"] == json.loads(json.dumps(steps))
    svg = (tmp_path / "overview.svg").read_text()
    from xml.sax.saxutils import escape
    assert all(escape(f"{s['step']}. {s['text']}") in svg for s in steps)


def test_panel_assembly_hinges_every_crease_once_growing_a_tree(miura):
    kit = make_kit(miura, "plywood", (600, 400))
    hinges = [s for s in kit.assembly if s["action"] == "hinge"]
    creases = {tuple(sorted(map(int, miura.edges[e]))) for e in miura.foldlines}
    assert len(hinges) == len(creases) and {tuple(s["edge"]) for s in hinges} == creases
    placed = {0}
    for s in hinges[:miura.n_panels - 1]:           # the tree: each step places a new panel
        g, f = s["panels"]
        assert f in placed and g not in placed
        placed.add(g)
    assert placed == set(range(miura.n_panels))
    faces = {p.panels[0]: p.hinge_face for p in kit.parts}
    assert all(f"{faces[s['panels'][0]]} face" in s["text"] for s in hinges)


def test_sandwich_assembly_laminates_the_copies(sandwich):
    kit, _ = sandwich
    acts = [s["action"] for s in kit.assembly]
    assert acts[0] == "laminate" and acts[-1] == "laminate"
    assert "second copy" in kit.assembly[-1]["text"]


def test_tabs_lower_than_the_minimum_feature_are_named(snub):
    kit = make_kit(snub, "cardstock", (300, 200), fit_sheet=True, net=True)
    n = net(snub, tabs=True)

    def height(T):                      # distance of the top corners from the base line
        a, b = T[1], T[0]
        d = (b - a) / np.hypot(*(b - a))
        return min(abs(d[0] * (c - a)[1] - d[1] * (c - a)[0]) for c in (T[2], T[3]))
    low = [height(t.polygon) * kit.scale for t in n.tabs]
    n_low = sum(h < PRESETS["cardstock"].min_feature for h in low)
    said = [w for w in kit.warnings if "glue tab(s) lower than" in w]
    if n_low:
        assert len(said) == 1 and said[0].startswith(f"{n_low} glue tab(s)")
    else:
        assert said == []
