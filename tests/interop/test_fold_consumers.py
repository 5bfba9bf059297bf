"""The FOLD library (npm `fold` 0.12, and its `fold-convert --flat-fold`) and Rabbit Ear (npm
`rabbit-ear` 0.9.32) on every FOLD file we write (tests/interop/js/fold_consumers.cjs gathers
what they say), and the fold angles of every frame against the frame's own geometry."""
import json
import math
import re

import numpy as np
import pytest

import interop_support as S
from interop_support import FLAT_FOLDABLE, LAYER_SOLVED

OURS = ["demo/designs/" + n + ".fold" for n in
        ("snub-dodecahedron", "snub-dodecahedron-freeform", "tower", "tube", "square-tube", "miura",
         "curved")] + ["demo/motions/miura-motion.fold", "demo/motions/curved-motion.fold",
                       "export/miura.fold", "export/miura-motion.fold", "export/curved.fold"]


def _frames(outputs, name):
    return S.fold_frames(json.loads((outputs / name).read_text()))


def _is_cp(frame):
    return S.is_flat(frame) and not S.is_graph_frame(frame) and \
        "foldedForm" not in (frame.get("frame_classes") or []) and bool(frame.get("faces_vertices"))


def _structure_problems(outputs, name, res):
    out = []
    frames = _frames(outputs, name)
    assert len(frames) == len(res["frames"])
    for frame, r in zip(frames, res["frames"]):
        k = r["frame"]
        if r["ear_summary"] != "valid" or not r["ear_references"]:
            out.append(f"frame {k}: Rabbit Ear says {r['ear_summary']}")
        for key in ("ear_circular_edges", "ear_duplicate_edges", "ear_isolated_vertices",
                    "fold_loop_edges", "fold_duplicate_edges"):
            if r[key]:
                out.append(f"frame {k}: {key} {r[key]}")
        if _is_cp(frame):
            for key in ("ear_duplicate_vertices", "fold_merged_vertices", "fold_crossing_new_vertices",
                        "faces_clockwise"):
                if r.get(key):
                    out.append(f"frame {k}: {key} {r[key]}")
            if "fold_rebuilt_faces" in r:
                ours = {" ".join(map(str, sorted(f))) for f in frame["faces_vertices"]}
                theirs = set(r["fold_rebuilt_faces"])
                if ours != theirs:
                    out.append(f"frame {k}: the FOLD library's planar faces differ from faces_vertices "
                               f"({len(ours - theirs)} of ours not found, {len(theirs - ours)} extra)")
    return out


@pytest.mark.parametrize("name", OURS)
def test_fold_file_is_valid_for_rabbit_ear_and_the_fold_library(name, outputs, fold_results):
    """Rabbit Ear's validate (references, duplicates, isolated vertices), the FOLD library's
    filters (loop, duplicate and crossing edges, nearby vertices), counter-clockwise faces and the
    faces the FOLD library rebuilds from the crease pattern's edges, frame by frame."""
    problems = _structure_problems(outputs, name, fold_results[name])
    assert not problems, "; ".join(problems)


def test_every_fold_file_is_valid(outputs, fold_results, fold_files):
    assert len(fold_files) >= 30
    problems = {n: p for n in fold_files if (p := _structure_problems(outputs, n, fold_results[n]))}
    assert not problems, f"{len(problems)} of {len(fold_files)} files: " + \
        "; ".join(f"{n}: {', '.join(p)}" for n, p in sorted(problems.items()))


@pytest.mark.parametrize("name", FLAT_FOLDABLE)
def test_flat_foldable_pattern_passes_kawasaki_and_maekawa(name, outputs, fold_results):
    """Rabbit Ear's single-vertex checks on the crease pattern (frame 0) of our flat-foldable
    designs: every interior vertex satisfies Kawasaki (1e-6 rad) and Maekawa (|M − V| = 2)."""
    r = fold_results[name]["frames"][0]
    frame = _frames(outputs, name)[0]
    assert _is_cp(frame)
    assert sum(a in ("M", "V") for a in frame["edges_assignment"]) > 0
    assert r["ear_kawasaki_bad"] == [], f"Kawasaki fails at vertices {r['ear_kawasaki_bad']}"
    assert r["ear_maekawa_bad"] == [], f"Maekawa fails at vertices {r['ear_maekawa_bad']}"


@pytest.mark.parametrize("name", LAYER_SOLVED)
def test_rabbit_ear_layer_solver_finds_a_layer_order(name, outputs, fold_results):
    """Rabbit Ear folds the pattern flat by its letters and its layer solver finds a stacking of
    the faces without self-intersection (taco-taco, taco-tortilla, transitivity)."""
    r = fold_results[name]["frames"][0]
    assert "ear_layer_error" not in r, r.get("ear_layer_error")
    assert r.get("ear_layer_solved") is True, "no valid layer order"
    layer = r["ear_faces_layer"]
    nf = len(_frames(outputs, name)[0]["faces_vertices"])
    assert sorted(layer) == list(range(nf)), "the layer order is not a permutation of the faces"


def _flat_fold(outputs, name, work):
    src = outputs / name
    dst = work / ("flatfold-" + name.replace("/", "-"))
    p = S.fold_convert(src, dst)
    return p, dst


@pytest.mark.parametrize("name", FLAT_FOLDABLE)
def test_fold_convert_flat_folds_our_pattern(name, outputs, consumers, work, fold_results):
    """`fold-convert --flat-fold` (the FOLD library's command): runs, closes (error ≈ 0), and
    agrees with Rabbit Ear's flat folding where both fold from face 0."""
    p, dst = _flat_fold(outputs, name, work)
    text = p.stdout + p.stderr
    assert p.returncode == 0 and "Error" not in text, f"fold-convert failed:\n{text[-1500:]}"
    m = re.search(r"Flat folding error:\s*(\S+)", text)
    assert m, text
    top = _frames(outputs, name)[0]
    X = np.array(top["vertices_coords"], float)[:, :2]
    diag = float(np.linalg.norm(np.ptp(X, axis=0)))
    assert float(m.group(1)) < 1e-9 * diag
    folded = json.loads(dst.read_text())
    Y = np.array(folded["vertices_coords"], float)
    assert Y.shape[0] == X.shape[0]
    # folded flat: the folded form is smaller than the sheet
    assert np.ptp(Y[:, 0]) * np.ptp(Y[:, 1]) < 0.9 * np.ptp(X[:, 0]) * np.ptp(X[:, 1])
    ear = fold_results[name]["frames"][0].get("ear_flat_folded_coords")
    if ear is not None:
        E = np.array(ear, float)[:, :2]
        assert np.max(np.linalg.norm(E - Y[:, :2], axis=1)) < 1e-6 * diag


def test_fold_convert_runs_on_every_fold_file(outputs, consumers, work, fold_files):
    """fold-convert needs faces_edges / edges_faces or rebuilds them: it must not crash on any
    of our files (issue 11, item 10)."""
    crashed = {}
    for name in fold_files:
        data = json.loads((outputs / name).read_text())
        if not data.get("faces_vertices"):
            continue
        p, _ = _flat_fold(outputs, name, work)
        if p.returncode != 0 or "Error" in p.stderr:
            line = next((l for l in p.stderr.splitlines() if "Error" in l), p.stderr[-200:])
            crashed[name] = line.strip()
    assert not crashed, f"{len(crashed)} files: {crashed}"


# --- fold angles ------------------------------------------------------------------------------
def _angle_problems(outputs, name, res=None, tol_deg=1e-3):
    """FOLD's meaning of edges_foldAngle in every non-graph frame: no null, M < 0 < V (never 0),
    B/F/U/C/J 0; in folded (non-planar) frames equal to the geometric dihedral (tol_deg), and
    each letter of the dihedral's sign."""
    out = []
    frames = _frames(outputs, name)
    for k, frame in enumerate(frames):
        if S.is_graph_frame(frame):
            continue
        letters = frame.get("edges_assignment")
        angles = frame.get("edges_foldAngle")
        if letters is None:
            continue
        if angles is not None:
            nulls = [e for e, a in enumerate(angles) if a is None]
            if nulls:
                out.append(f"frame {k}: {len(nulls)} null angles (edges {nulls[:5]})")
            wrong = [(e, l, a) for e, (l, a) in enumerate(zip(letters, angles)) if a is not None and (
                (S.sign_of(l) and (a == 0 or math.copysign(1, a) != S.sign_of(l))) or
                (not S.sign_of(l) and l in "BFUCJ" and a != 0) or abs(a) > 180)]
            if wrong:
                out.append(f"frame {k}: {len(wrong)} angles contradict the letter, e.g. {wrong[:4]}")
        if S.is_planar(frame) or not frame.get("faces_vertices"):
            continue   # a crease pattern: its angles are targets, not its geometry
        geo = S.geometric_fold_angles(frame)
        if angles is not None:
            # ±180° are one fold seen from two sides: differences are taken modulo 360°
            wrap = lambda d: abs((d + 180.0) % 360.0 - 180.0)  # noqa: E731
            off = [(e, round(a, 3), round(g, 3)) for e, (a, g) in enumerate(zip(angles, geo))
                   if g is not None and a is not None and wrap(a - g) > tol_deg]
            if off:
                worst = max(wrap(a - g) for _, a, g in off)
                out.append(f"frame {k}: {len(off)} angles differ from the geometry (worst {worst:.3g}°, "
                           f"e.g. edge, file, geometry {off[:3]})")
        # a face folded flat onto its neighbour (±180°) has no sign in the geometry of the two
        # faces alone (it takes the layer order): such edges are not judged here
        contra = [(e, l, round(g, 2)) for e, (l, g) in enumerate(zip(letters, geo))
                  if g is not None and S.sign_of(l) and 1e-6 < abs(g) < 180.0 - 1e-6 and
                  math.copysign(1, g) != S.sign_of(l)]
        if contra:
            out.append(f"frame {k}: {len(contra)} letters contradict the geometry, e.g. {contra[:4]}")
    return out


@pytest.mark.parametrize("name", OURS)
def test_fold_angles_mean_what_fold_says(name, outputs):
    problems = _angle_problems(outputs, name)
    assert not problems, "; ".join(problems)


def test_fold_angles_of_every_other_file(outputs, fold_files):
    names = [n for n in fold_files if n not in OURS]
    problems = {n: p for n in names if (p := _angle_problems(outputs, n))}
    assert not problems, f"{len(problems)} of {len(names)} files: " + \
        "; ".join(f"{n}: {', '.join(p)}" for n, p in sorted(problems.items()))


def _motion_files(fold_files, outputs):
    out = []
    for n in fold_files:
        frames = _frames(outputs, n)
        if len(frames) > 1 and _is_cp(frames[0]) and any(
                f.get("edges_foldAngle") and not S.is_graph_frame(f) for f in frames[1:]):
            out.append(n)
    return out


def test_rabbit_ear_folds_each_motion_frame_from_its_angles(outputs, fold_results, fold_files):
    """Rabbit Ear folds the crease pattern (frame 0) by a frame's edges_foldAngle: the result is
    the frame's geometry up to a rigid motion. This is also what makes the sign convention of
    interop_support.geometric_fold_angles a consumer's, not this file's (see the next test)."""
    motions = _motion_files(fold_files, outputs)
    assert {"demo/motions/miura-motion.fold", "export/miura-motion.fold"} <= set(motions)
    bad = []
    for n in motions:
        frames = _frames(outputs, n)
        for r, frame in zip(fold_results[n]["frames"][1:], frames[1:]):
            if S.is_graph_frame(frame) or "ear_folded_coords" not in r:
                continue
            X = S.coords3(frame)
            diag = np.linalg.norm(np.ptp(X, axis=0))
            d = S.kabsch_residual(np.array(r["ear_folded_coords"], float), X)
            if d > 1e-6 * diag:
                bad.append((n, r["frame"], f"{d / diag:.2e} of the diagonal"))
    assert not bad, bad


def test_geometric_fold_angle_convention_is_rabbit_ears(outputs, fold_results, fold_files):
    """The dihedral computed here, on the coordinates Rabbit Ear folded from given angles,
    gives those angles back (valley +, mountain −) — whatever our own writers do."""
    checked = 0
    for n in _motion_files(fold_files, outputs):
        frames = _frames(outputs, n)
        top = frames[0]
        for r, frame in zip(fold_results[n]["frames"][1:], frames[1:]):
            if "ear_folded_coords" not in r:
                continue
            ear_frame = dict(top, vertices_coords=r["ear_folded_coords"])
            geo = S.geometric_fold_angles(ear_frame)
            for e, (a, g) in enumerate(zip(frame["edges_foldAngle"], geo)):
                if g is None or a is None:
                    continue
                assert abs(a - g) < 1e-6, (n, r["frame"], e, a, g)
                checked += abs(a) > 1
    assert checked > 100
