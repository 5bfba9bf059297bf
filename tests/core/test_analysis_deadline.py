"""Issue 16: ``analyze --max-seconds`` is honoured inside the long loops (the sparse first
order's block iterations, every frame of the folding runs), not only between the steps.

Under load a run went 13–22 s past its 60 s limit: the folding evidence and the sparse first
order had no check point inside them. These tests drive the limit with a clock that advances
one unit per check (no timing): with a limit that runs out inside a folding run, the analysis
gives up there (the old code finished that run and returned a verdict), naming the step and
what was done."""
import warnings

import pytest

from freecad_origami.core import generators as G
from freecad_origami.core.analysis import AnalysisGaveUp, Budget, analyze
from freecad_origami.core.analysis.continuation import FOLDING_STEP
from freecad_origami.core.kinematics import (auto_rank_tol, compatibility_matrix, first_order,
                                             locally_flat_vertices, surface_precision)
from freecad_origami.core.kinematics.hinge import FIRST_ORDER_STEP


class TickBudget(Budget):
    """A budget whose clock is the number of checks made so far (deterministic)."""

    def __init__(self, max_checks):
        super().__init__(max_seconds=max_checks)
        self.calls = []

    def elapsed(self):
        return float(len(self.calls))

    def check(self, step, done=""):
        self.calls.append((step, done))
        super().check(step, done)


def quiet(fn, *a, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*a, **kw)


def test_time_limit_is_checked_inside_the_folding_run():
    s = G.miura(4, 4, H=0.0)                # flat: the evidence is a folding run
    free = TickBudget(1e9)
    rep = quiet(analyze, s, budget=free)
    assert rep.classification == "finite"
    steps = [st for st, _ in free.calls]
    first = steps.index(FOLDING_STEP)       # the check before the folding run
    frames = [d for st, d in free.calls if st == FOLDING_STEP and "frame(s) folded" in d]
    assert len(frames) >= 3                 # one check per folded frame
    # a limit that runs out after the first folded frame: gives up there
    b = TickBudget(first + 2.5)
    with pytest.raises(AnalysisGaveUp) as ei:
        quiet(analyze, s, budget=b)
    assert ei.value.step == FOLDING_STEP
    msg = str(ei.value)
    assert f"gave up at step '{FOLDING_STEP}'" in msg
    assert "strict run: 1 of 4 frame(s) folded" in msg and "0 branch(es) tried" in msg


def test_time_limit_is_checked_inside_the_sparse_first_order():
    s = G.miura(8, 8, H=0.0)                # large enough for the block iteration
    C, _ = compatibility_matrix(s, flat=False)
    n_deg = len(locally_flat_vertices(s)[0])
    assert n_deg > 0                        # the block inverse iteration runs
    rank_tol = auto_rank_tol(surface_precision(s))
    free = TickBudget(1e9)
    fo = first_order(C, rank_tol, "sparse", degenerate_rows=n_deg, budget=free)
    assert fo.n_modes > 0 and len(free.calls) >= 2     # checked between the iterations
    with pytest.raises(AnalysisGaveUp) as ei:
        first_order(C, rank_tol, "sparse", degenerate_rows=n_deg, budget=TickBudget(1.5))
    assert ei.value.step == FIRST_ORDER_STEP
    assert "1 block inverse iteration(s)" in str(ei.value)


def test_time_limit_in_the_sparse_analysis_names_the_first_order():
    s = G.miura(8, 8, H=0.0)
    with pytest.raises(AnalysisGaveUp) as ei:
        quiet(analyze, s, budget=TickBudget(0.5), method="sparse")
    assert ei.value.step == FIRST_ORDER_STEP
    assert "0 block inverse iteration(s)" in str(ei.value)
