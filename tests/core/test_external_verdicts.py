"""The verdict of every real file in ../shared/data/external (issue 14: "no real file takes
more than 5 s to analyze"). Speeding the analysis up must not change what it says: each
file's classification and degrees of freedom are pinned here, as `analyze FILE --json`
(the same reading and the same call) gives them. No time is asserted.

The table was recorded on the code before the analysis was sped up (cached orderings of the
folding corrector, a folding simulation stopped as soon as it shows a jump).

Three entries changed on purpose (branch tess2): BoxPleatPyramid, BoxPleatTessellation and
waterbomb were `infinitesimal 0` because the jump test misfired on motions with many degrees
of freedom (the folding simulation reached every target with round-off residuals, but its
least-speed tangent turned away from the first step's direction, so the displacement from the
start stalled). Following the straightest path they fold; waterbomb's folded state is checked
independently in test_analysis_multidof.py (bar-and-joint: 55 flexes, no self-stress)."""
import warnings
from pathlib import Path

import pytest

from freecad_origami import io
from freecad_origami.core.analysis import analyze_file_report

ROOT = Path(__file__).resolve().parents[2]
EXTERNAL = ROOT.parent / "shared" / "data" / "external"

#: file (relative to ../shared/data/external) → (classification, dof)
VERDICTS = {
    "fold-spec/box.fold": ("finite", 12),
    "fold-spec/diagonal-cp.fold": ("finite", 1),
    "fold-spec/diagonal-folded.fold": ("finite", 1),
    "fold-spec/simple.fold": ("finite", 3),
    "fold-spec/squaretwist.fold": ("finite", 1),
    "origami-simulator/BoxPleatPyramid.fold": ("finite", 50),
    "origami-simulator/BoxPleatTessellation.fold": ("finite", 74),
    "origami-simulator/MoosersTrainRigid-Gardner.svg": ("finite", 144),
    "origami-simulator/cubeunwrapping.svg": ("finite", 5),
    "origami-simulator/huffmanWaterbomb.svg": ("infinitesimal", 0),
    "origami-simulator/hypar.svg": ("infinitesimal", 0),
    "origami-simulator/mapfold.svg": ("finite", 3),
    "origami-simulator/miura-ori.svg": ("finite", 1),
    "origami-simulator/miura_sharpangle.svg": ("infinitesimal", 0),
    "origami-simulator/reschTriTessellation.svg": ("finite", 55),
    "origami-simulator/simpleVertex.svg": ("finite", 1),
    "origami-simulator/singlesquaretwist.svg": ("finite", 1),
    "origami-simulator/waterbomb.svg": ("finite", 55),
}

need_data = pytest.mark.skipif(not EXTERNAL.is_dir(), reason=f"{EXTERNAL} missing")


@need_data
def test_the_table_covers_every_external_file():
    files = {str(p.relative_to(EXTERNAL)) for p in EXTERNAL.rglob("*")
             if p.suffix in (".fold", ".svg", ".obj")}
    assert files == set(VERDICTS)


@need_data
@pytest.mark.parametrize("rel", sorted(VERDICTS))
def test_external_file_verdict(rel):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rep = analyze_file_report(io.read(EXTERNAL / rel), max_seconds=60)
    assert (rep["classification"], rep["dof"]) == VERDICTS[rel], rep["reason"]
    assert rep["success"]
    # the evidence behind a verdict from a folding simulation names how it ended
    cont = rep.get("continuation") or {}
    if "stopped_because" in cont and cont["stopped_because"] == "stopped":
        assert cont["jump"] and rep["classification"] != "finite"
    # what the evidence confirmed of the dof: one motion (≥ 1); above the folded states'
    # first-order modes, or with them not counted, a dof above 1 is said to be unconfirmed
    if rep["classification"] == "finite":
        low, high = rep["dof_bounds"]
        assert low == 1 and rep["dof_evidence"].startswith(f"dof {rep['dof']}:")
        unconfirmed = rep["dof"] > 1 and (high is None or high < rep["dof"])
        assert unconfirmed == any(w.startswith(f"dof {rep['dof']} is not confirmed")
                                  for w in rep["warnings"])
