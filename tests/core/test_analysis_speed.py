"""The analysis's shortcuts (issue 14, "no real file takes more than 5 s"): a folding
simulation stops as soon as its frames show a jump (``frame_check``), and the folding
corrector of a large model orders its normal equations once. Each shortcut must leave the
evidence as it was; the verdicts of the real files are pinned in test_external_verdicts.py."""
import math

import numpy as np
import pytest

from freecad_origami.core import generators as G
from freecad_origami.core import folding as F
from freecad_origami.core.analysis import continuation as CT
from freecad_origami.core.folding import FoldingResult, simulate_folding
from freecad_origami import tolerances as tol

GAMMA = math.radians(60.0)


def test_frame_check_stops_the_motion_where_it_says():
    surf = G.miura(4, 4, gamma=GAMMA)
    seen = []

    def stop_at_two(res):
        seen.append(len(res.frames))
        return "enough" if len(res.frames) == 3 else None

    res = simulate_folding(surf, to_degrees=-60.0, frames=6, frame_check=stop_at_two)
    assert seen == [2, 3]                      # called after each output frame
    assert res.stopped_because == "stopped" and res.message == "enough"
    assert not res.success and len(res.frames) == 3
    assert "stopped" in F.STOP_REASONS
    # the frames it did make are the ones of the full run
    full = simulate_folding(surf, to_degrees=-60.0, frames=6)
    assert full.stopped_because == "target" and len(full.frames) == 7
    for a, b in zip(res.frames, full.frames[:3]):
        assert np.max(np.abs(a - b)) < 1e-9 * surf.scale


def test_a_real_motion_is_not_taken_for_a_jump():
    """A Miura folding from flat: its displacement grows with the fold at every frame, so
    the jump check never stops it, and the analysis's evidence says finite."""
    surf = G.miura(4, 4, gamma=GAMMA)
    res = simulate_folding(surf, to_degrees=-6.0, frames=4, frame_check=CT._jump_shown)
    assert res.stopped_because == "target" and len(res.frames) == 5
    d = CT._displacements(res)
    assert abs(d[2] / d[1] - 2.0) < 0.1 and abs(d[4] / d[2] - 2.0) < 0.1


def _fake(disps, its=1):
    """A result whose frames move one vertex by the given distances from the start."""
    X0 = np.zeros((3, 3))
    res = FoldingResult(surface=None)
    for dd in disps:
        X = X0.copy()
        X[1, 0] = dd
        res.frames.append(X)
        res.fold_angles.append(np.zeros(1))
        res.newton_iterations.append(its)
    res.driver = 0
    return res


def test_the_jump_check_fires_only_on_a_stalled_displacement():
    # stalled: frame 2 moved no farther than frame 1 (BoxPleatTessellation: 1.00004)
    assert "a jump" in CT._jump_shown(_fake([0.0, 1.0, 1.00004]))
    assert CT._jump_shown(_fake([0.0, 1.0, 1.0 + 0.5 * tol.JUMP_STALL]))
    # growing, even far from proportionally (box.fold near its flat-folded layers: 1.21)
    assert CT._jump_shown(_fake([0.0, 1.0, 1.21])) is None
    assert CT._jump_shown(_fake([0.0, 1.0, 2.0])) is None
    # too early to tell, or the corrector was slow (not quick: the full test decides)
    assert CT._jump_shown(_fake([0.0, 1.0])) is None
    assert CT._jump_shown(_fake([0.0, 1.0, 1.0], its=6)) is None


def test_large_models_order_their_normal_equations_once(monkeypatch):
    """From FOLD_ND_MIN free coordinates the corrector's factorisations share one
    nested-dissection ordering per model; the motion is the same as with SuperLU's."""
    surf = G.miura(6, 6, gamma=GAMMA)
    base = simulate_folding(surf, to_degrees=-40.0, frames=3)
    calls = []
    orig = F.ordering

    def counting(A, *a, **k):
        calls.append(A.shape[0])
        return orig(A, *a, **k)

    monkeypatch.setattr(F, "ordering", counting)
    monkeypatch.setattr(F, "FOLD_ND_MIN", 1)
    res = simulate_folding(surf, to_degrees=-40.0, frames=3)
    assert res.stopped_because == "target"
    assert len(calls) == 1                     # once per model, however many factorisations
    assert sum(1 for _ in res.newton_iterations) > 1
    for a, b in zip(res.frames, base.frames):
        assert np.max(np.abs(a - b)) < 1e-8 * surf.scale


@pytest.mark.parametrize("report_loose", [True, False])
def test_the_reported_only_loose_run_is_skipped_when_unreported(report_loose, monkeypatch):
    """Above LOOSE_PRECISION_MAX the looser run is only reported; try_branches keeps the
    first branch's report only, so later branches skip it (the verdict is the same)."""
    runs = []

    def fake_fold(surface, rates, n_frames, degrees, given, residual_tol, shared=None,
                  stage=None):
        runs.append(residual_tol)
        return False, {"finite": False, "reason": "corrector failed", "jump": False}

    monkeypatch.setattr(CT, "_fold_a_little", fake_fold)
    surf = G.miura(3, 3, gamma=GAMMA)
    ok, info = CT.singular_continuation(surf, np.ones(len(surf.foldlines)),
                                        precision=10 * tol.LOOSE_PRECISION_MAX,
                                        report_loose=report_loose)
    assert not ok
    assert len(runs) == (2 if report_loose else 1) and runs[0] is None
    assert ("at_precision" in info) == report_loose
