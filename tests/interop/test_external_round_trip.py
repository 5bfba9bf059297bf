"""A designer's own drawings through this program and back, judged by Origami Simulator.

Origami Simulator's sample crease patterns (../shared/data/external/origami-simulator) are read
by `export FILE --svg OUT` and written again; Origami Simulator's importer (os_import.cjs) then
reads the original and our file in one run. Where our reading of the drawing is the same as
Origami Simulator's (every file below: the same vertices, edges and faces), the file we write
must mean the same to it: the same numbers of vertices, edges and faces, the same creases with
the same target angles, and the vertices where the original has them (up to the mm scaling: not turned, not
mirrored).

Not in the list, with the reason (session 6, branch eyes): MoosersTrainRigid-Gardner.svg (we
keep 63 vertices of degree 2 where a straight crease changes opacity, which Origami Simulator
removes, and 4 pairs of vertices 0.6–3 units apart that its 3-unit merge joins),
huffmanWaterbomb.svg (8 end points 0.59 units apart on the outline, the same), hypar.svg (one
undriven line ends 2.95 units short of its vertex: Origami Simulator joins it, our reader
leaves it out with a warning).
"""
import collections
import math
import subprocess
import sys

import numpy as np
import pytest

import interop_support as S

SAME_READING = ["miura-ori.svg", "miura_sharpangle.svg", "mapfold.svg", "simpleVertex.svg",
                "singlesquaretwist.svg", "waterbomb.svg", "reschTriTessellation.svg",
                "cubeunwrapping.svg"]
SRC = S.SHARED / "data" / "external" / "origami-simulator"


def _target(t):
    if isinstance(t, (int, float)):
        return float(t)
    return {"-0": -0.0, "NaN": math.nan}.get(t)


@pytest.fixture(scope="module")
def round_trip(consumers, work):
    """{name: (Origami Simulator's reading of the original, of ours)}."""
    if not SRC.is_dir():
        pytest.skip(f"{SRC} is missing")
    out = work / "external-round-trip"
    out.mkdir(exist_ok=True)
    for name in SAME_READING:
        p = subprocess.run([sys.executable, "-m", "freecad_origami", "export", str(SRC / name),
                            "--fit", "400", "--svg", str(out / name)], cwd=S.ROOT,
                           capture_output=True, text=True, timeout=900)
        assert p.returncode == 0, f"export {name}: {p.stderr[-2000:]}"
    jobs = [{"file": str(SRC / n), "vertTol": 3} for n in SAME_READING] + \
           [{"file": str(out / n), "vertTol": 3} for n in SAME_READING]
    res = S.run_node(S.OS_TOOLS / "os_import.cjs", jobs, work, "external_round_trip")
    k = len(SAME_READING)
    return {n: (res[i], res[k + i]) for i, n in enumerate(SAME_READING)}


def _counts(r):
    assert not r["errors"], r["errors"][:3]
    raw, model = r["raw"], r["model"]
    creases = collections.Counter((c["assignment"], round(_target(c["target"]), 6))
                                  for c in model["creases"])
    return (len(raw["vertices_coords"]), len(raw["edges_vertices"]), raw["faces"]), creases


@pytest.mark.parametrize("name", SAME_READING)
def test_origami_simulator_reads_our_copy_as_the_original(name, round_trip):
    theirs, ours = round_trip[name]
    (n0, c0), (n1, c1) = _counts(theirs), _counts(ours)
    assert n1 == n0, f"vertices, edges, faces: original {n0}, ours {n1}"
    assert c1 == c0, f"creases (letter, target) differ: only in the original " \
                     f"{dict(c0 - c1)}, only in ours {dict(c1 - c0)}"
    assert sum(v for (a, _), v in c0.items() if a in "MV") > 0
    assert not ours["warnings"], ours["warnings"]
    # no vertex it had to take out again of ours (a line split by a false crossing)
    redundant = [c for c in ours.get("console", []) if "redundant vertices" in c]
    assert not redundant, redundant
    # the vertices where the original has them: our file is the drawing scaled to mm, neither
    # turned nor mirrored (a mirrored pattern folds the mirror image), so the map is a scale
    # and a shift, found from the two bounding boxes
    A = np.array(theirs["raw"]["vertices_coords"], float)[:, [0, 2]]
    B = np.array(ours["raw"]["vertices_coords"], float)[:, [0, 2]]
    k = np.ptp(B, axis=0).max() / np.ptp(A, axis=0).max()
    mapped = k * (A - A.min(axis=0)) + B.min(axis=0)
    match = S.match_points(B, mapped, 1e-4 * np.ptp(B, axis=0).max())
    assert None not in match, f"{match.count(None)} of the original's vertices have none of ours there"
    assert len(set(match)) == len(B)
