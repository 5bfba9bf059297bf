"""Origami Simulator's own importer (its js/importer.js and js/pattern.js under jsdom, through
../shared/tools/origami-simulator/os_import.cjs) on every SVG and flat FOLD crease pattern we
write: it must see the edges we drew with the letters we gave them, lose no vertex in its merge,
and drive every mountain and valley to a non-zero target of the right sign (mountain −)."""
import json
import math

import numpy as np
import pytest

import interop_support as S
from interop_support import DEMO_SVG, EXPORT_SVG, FLAT_FOLDABLE

SVGS = ["demo/" + f for f in DEMO_SVG] + EXPORT_SVG
NETS = {"demo/fabrication/snub-dodecahedron-net.svg", "export/snub-net.svg"}
# crease patterns drawn from a flat-foldable design: Origami Simulator should fold them flat
FLAT_FOLDABLE_SVG = {"demo/fabrication/miura.svg": "demo/designs/miura.fold",
                     "demo/fabrication/curved.svg": "demo/designs/curved.fold",
                     "export/miura.svg": "export/miura.fold", "export/curved.svg": "export/curved.fold"}


def _num(t):
    """A target as Origami Simulator computed it (os_import.cjs encodes -0, NaN, undefined)."""
    if isinstance(t, (int, float)):
        return float(t)
    return {"-0": -0.0, "NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}.get(t, None)


def _imported(res):
    assert not res["errors"], f"importer errors: {res['errors'][:3]}"
    assert not res["warnings"], f"Origami Simulator warned: {res['warnings']}"
    assert "raw" in res and "model" in res, "nothing was imported"
    # its console: no vertex it had to take out again (a line split by a false crossing)
    redundant = [c for c in res.get("console", []) if "redundant vertices" in c]
    assert not redundant, redundant
    return res["raw"], res["model"]


def _bad_targets(model, limit=None):
    """Mountain/valley creases whose target is not a non-zero finite angle of the right sign."""
    bad = []
    for c in model["creases"]:
        s = S.sign_of(c["assignment"])
        if not s:
            continue
        t = _num(c["target"])
        if t is None or not math.isfinite(t) or t == 0 or math.copysign(1, t) != s or abs(t) > 180:
            bad.append((c["edge"], c["assignment"], c["target"]))
    return bad


@pytest.mark.parametrize("name", SVGS)
def test_svg_imports_with_the_edges_and_letters_we_drew(name, outputs, os_results):
    raw, model = _imported(os_results[name])
    V, E, diag, others = S.drawn_graph(outputs / name)
    assert not others, f"drawing elements the test does not read: {sorted(set(others))}"
    their = np.array(raw["vertices_coords"], float)[:, [0, 2]]   # (x, 0, y) → (x, y)
    # no vertex lost in the importer's merge (3 user units), none added
    assert len(their) == len(V), f"Origami Simulator has {len(their)} vertices, the drawing {len(V)}"
    to_ours = S.match_points(V, their, 1e-6 * diag)
    assert None not in to_ours, f"{to_ours.count(None)} imported vertices are not drawn vertices"
    assert len(set(to_ours)) == len(V), f"{len(V) - len(set(to_ours))} drawn vertices were merged"
    # no extra and no lost edges; each with the letter of its colour
    drawn = {}
    for i, j, letter, _ in E:
        drawn.setdefault(frozenset((i, j)), []).append(letter)
    assert len(raw["edges_vertices"]) == len(E), \
        f"Origami Simulator has {len(raw['edges_vertices'])} edges, the drawing {len(E)} lines"
    wrong = []
    for k, ((a, b), letter) in enumerate(zip(raw["edges_vertices"], raw["edges_assignment"])):
        key = frozenset((to_ours[a], to_ours[b]))
        if key not in drawn:
            wrong.append((k, "not drawn"))
        elif drawn[key] != [letter]:
            wrong.append((k, f"drawn {drawn[key]}, imported {letter}"))
    assert not wrong, f"{len(wrong)} edges differ: {wrong[:10]}"


@pytest.mark.parametrize("name", SVGS)
def test_svg_creases_have_nonzero_targets_of_the_right_sign(name, outputs, os_results):
    raw, model = _imported(os_results[name])
    _, E, _, _ = S.drawn_graph(outputs / name)
    drawn_mv = sum(1 for e in E if e[2] in ("M", "V"))
    assert drawn_mv > 0
    model_mv = sum(1 for c in model["creases"] if c["assignment"] in ("M", "V"))
    assert model_mv == drawn_mv, f"{drawn_mv} mountains/valleys drawn, {model_mv} driven in the model"
    bad = _bad_targets(model)
    assert not bad, f"{len(bad)} of {model_mv} creases without a usable target, e.g. {bad[:6]}"


@pytest.mark.parametrize("name", sorted(set(SVGS) - NETS))
def test_svg_model_keeps_every_vertex(name, os_results):
    raw, model = _imported(os_results[name])
    assert model["vertices"] == len(raw["vertices_coords"])


@pytest.mark.parametrize("name", sorted(FLAT_FOLDABLE_SVG))
def test_svg_of_a_flat_foldable_design_matches_it(name, outputs, os_results):
    """The drawing is the design's crease pattern: as many vertices, mountains, valleys and
    boundary edges as the design's FOLD (issue 11: the motion's mirrored letters reached the SVG)."""
    raw, model = _imported(os_results[name])
    design = json.loads((outputs / FLAT_FOLDABLE_SVG[name]).read_text())
    ours = {k: design["edges_assignment"].count(k) for k in "MVB"}
    theirs = {k: raw["edges_assignment"].count(k) for k in "MVB"}
    assert len(raw["vertices_coords"]) == len(design["vertices_coords"])
    assert theirs == ours


@pytest.mark.parametrize("name", sorted(FLAT_FOLDABLE_SVG))
def test_svg_letters_per_edge_equal_the_design(name, outputs, os_results):
    """Each imported edge, found by its end points (the drawing is the design's crease pattern
    moved, scaled and maybe mirrored: aligned by centroid, size and principal axes), has the
    letter the design's FOLD file gives it."""
    raw, _ = _imported(os_results[name])
    fold = json.loads((outputs / FLAT_FOLDABLE_SVG[name]).read_text())
    Y = np.array(raw["vertices_coords"], float)[:, [0, 2]]
    assert len(Y) == len(fold["vertices_coords"]), \
        f"{len(Y)} vertices imported, the design has {len(fold['vertices_coords'])}"
    to_ours = S.align_similar(fold["vertices_coords"], Y)
    assert None not in to_ours, f"{to_ours.count(None)} imported vertices are not the design's"
    letters = {frozenset(e): a for e, a in zip(fold["edges_vertices"], fold["edges_assignment"])}
    wrong = [(k, letters.get(frozenset((to_ours[a], to_ours[b]))), got)
             for k, ((a, b), got) in enumerate(zip(raw["edges_vertices"], raw["edges_assignment"]))
             if letters.get(frozenset((to_ours[a], to_ours[b]))) != got]
    assert not wrong, f"{len(wrong)} of {len(raw['edges_vertices'])} edges with another letter " \
                      f"(edge, design, imported): {wrong[:8]}"


@pytest.mark.parametrize("name", ["demo/fabrication/miura.svg", "export/miura.svg"])
def test_flat_foldable_miura_svg_targets_are_180(name, os_results):
    """The Miura is flat-foldable: its creases' targets are ±180° (opacity 1)."""
    _, model = _imported(os_results[name])
    t = [abs(_num(c["target"]) or 0.0) for c in model["creases"] if c["assignment"] in ("M", "V")]
    assert t and min(t) > 179.5, f"targets between {min(t):.3g} and {max(t):.3g}°"


# --- FOLD crease patterns ----------------------------------------------------------------------
def _fold_problems(outputs, name, res):
    out = []
    if res["errors"] or res["warnings"] or "raw" not in res:
        return [f"not imported: {res['errors'][:2] or res['warnings'][:2]}"]
    raw, model = res["raw"], res["model"]
    data = json.loads((outputs / name).read_text())
    if len(raw["vertices_coords"]) != len(data["vertices_coords"]):
        out.append(f"{len(raw['vertices_coords'])} vertices imported of {len(data['vertices_coords'])}")
    if raw["edges_vertices"] != data["edges_vertices"]:
        out.append(f"edges differ ({len(raw['edges_vertices'])} imported of {len(data['edges_vertices'])})")
    if raw["edges_assignment"] != data["edges_assignment"]:
        out.append("letters differ")
    mv = sum(1 for a in data["edges_assignment"] if a in ("M", "V"))
    driven = sum(1 for c in model["creases"] if c["assignment"] in ("M", "V"))
    if driven != mv:
        out.append(f"{driven} of {mv} mountains/valleys driven")
    bad = _bad_targets(model)
    if bad:
        out.append(f"{len(bad)} of {mv} creases without a usable target, e.g. {bad[:4]}")
    return out


@pytest.mark.parametrize("name", FLAT_FOLDABLE)
def test_fold_crease_pattern_imports_with_targets(name, outputs, os_results):
    """A FOLD crease pattern as Origami Simulator opens it (its import dialog for files without
    edges_foldAngle answered with its default, "use current angles as targets")."""
    assert name in os_results, f"{name} is not a flat FOLD crease pattern with faces"
    problems = _fold_problems(outputs, name, os_results[name])
    assert not problems, "; ".join(problems)


def test_every_other_fold_crease_pattern_imports_with_targets(outputs, os_results, cp_fold_files):
    """Examples and re-written external files: the same checks, over every flat FOLD file."""
    names = [f for f in cp_fold_files if f not in FLAT_FOLDABLE]
    assert len(names) >= 10
    problems = {n: p for n in names if (p := _fold_problems(outputs, n, os_results[n]))}
    assert not problems, f"{len(problems)} of {len(names)} files: " + \
        "; ".join(f"{n}: {', '.join(p)}" for n, p in sorted(problems.items()))
