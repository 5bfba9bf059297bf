"""Flat states with many degrees of freedom: the analysis must not take a motion for a jump.

A flat pattern with a many-dimensional motion (the Resch triangle pattern: boundary
vertices − 3 flexes) was called ``infinitesimal``: the folding simulation reached every
target with tiny residuals, but its default tangent (least vertex speed, driver rate 1)
turns away from the direction the first step off flat took, so the displacement from the
start stopped growing after that step and the jump test fired. The analysis now follows
the straightest path (``follow_secant``: each predictor the last step's secant projected
on the tangent space), along which the displacement grows with the driver. The verdict is
checked independently: the state the analysis' motion reaches is a genuine configuration
(panels congruent, residual at round-off) where the bar-and-joint count
(core/rigidity.py) finds the claimed number of flexes and no self-stress."""
import math
import warnings

import numpy as np
import pytest

from freecad_origami.core import patterns as P
from freecad_origami.core.analysis import analyze
from freecad_origami.core.analysis.continuation import _displacements, _jump_shown
from freecad_origami.core.examples.patterns import miura
from freecad_origami.core.folding import simulate_folding
from freecad_origami.core.rigidity import first_order_analysis
from test_patterns import _congruence_error


def _flat_resch(columns, rows):
    s = P.make_pattern("resch-triangle", columns=columns, rows=rows, fold=0)
    assert s.is_flat
    return s


def _fold_along(s, branch, follow_secant, degrees=6.0, frames=4):
    rates = np.asarray(branch.rates, float)
    k = int(np.argmax(np.abs(rates)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate_folding(s, to_degrees=math.copysign(degrees, rates[k]), frames=frames,
                                driver=int(s.foldlines[k]), branch=branch,
                                check_collisions=False, stop_at_flat_folded=False,
                                follow_secant=follow_secant)


@pytest.mark.parametrize("columns,rows", [(3, 3), (2, 4)])
def test_flat_resch_pattern_is_finite_with_boundary_minus_3_dof(columns, rows):
    s = _flat_resch(columns, rows)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rep = analyze(s)
    claim = P.pattern_kind("resch-triangle").claim(dict(columns=columns, rows=rows)).dof
    n_boundary = len(np.unique(s.edges[s.is_boundary_edge]))
    assert (rep.classification, rep.dof) == ("finite", n_boundary - 3), rep.reason
    assert rep.dof == claim
    assert "jump" not in rep.reason


def test_the_flat_resch_motion_is_checked_independently():
    s = _flat_resch(3, 3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rep = analyze(s, continuation=False)
    branch = rep.second_order["branches"][0]
    res = _fold_along(s, branch, follow_secant=True, degrees=30.0, frames=5)
    assert res.stopped_because == "target", res.message
    assert max(res.residuals) <= 1e-10 * s.scale
    assert _congruence_error(s, res.frames) <= 1e-9
    disp = _displacements(res)
    # the straightest path: displacement in proportion to the driver (5 equal frames)
    assert disp[-1] / disp[1] == pytest.approx(5.0, rel=0.1)
    mid = s.with_vertices(res.frames[3])
    fo = first_order_analysis(mid)
    assert fo.first_order_modes == rep.first_order_modes == 19, fo.summary()
    assert fo.self_stresses == 0


def test_the_default_tangent_turns_and_looks_like_a_jump():
    """Why the verdict was wrong: along the same branch the least-speed tangent reaches the
    target with the same tiny residuals, yet the displacement stalls after the first step
    (what the jump test reads as a jump). The straight path does not stall."""
    s = _flat_resch(3, 3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rep = analyze(s, continuation=False)
    stalled = 0
    for branch in rep.second_order["branches"]:
        old = _fold_along(s, branch, follow_secant=False)
        new = _fold_along(s, branch, follow_secant=True)
        assert old.stopped_because == new.stopped_because == "target"
        assert max(old.residuals) <= 1e-10 * s.scale and max(new.residuals) <= 1e-10 * s.scale
        stalled += _jump_shown(_truncated(old, 3)) is not None
        assert _jump_shown(_truncated(new, 3)) is None
        d = _displacements(new)
        assert d[-1] / d[2] == pytest.approx(2.0, rel=0.1)
    assert stalled >= 1


def _truncated(res, n):
    """The result as :func:`_jump_shown` sees it after ``n`` frames."""
    import copy
    r = copy.copy(res)
    r.frames, r.fold_angles = res.frames[:n], res.fold_angles[:n]
    r.newton_iterations = res.newton_iterations[:max(1, len(res.newton_iterations))]
    return r


def test_one_degree_of_freedom_motion_is_the_same_path():
    """With one degree of freedom the tangent is unique: following the secant changes
    nothing but rounding (a flat Miura folded 40°)."""
    s = miura(3, 3)
    kw = dict(to_degrees=40.0, frames=4, check_collisions=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a = simulate_folding(s, **kw)
        b = simulate_folding(s, follow_secant=True, **kw)
    assert a.stopped_because == b.stopped_because == "target"
    assert len(a.frames) == len(b.frames) == 5
    assert max(np.max(np.abs(x - y)) for x, y in zip(a.frames, b.frames)) <= 1e-8 * s.scale


EXTERNAL = __import__("pathlib").Path(__file__).resolve().parents[2].parent / "shared" / \
    "data" / "external" / "origami-simulator"


@pytest.mark.skipif(not (EXTERNAL / "waterbomb.svg").is_file(), reason="external data missing")
def test_waterbomb_verdict_is_backed_by_the_bar_and_joint_count():
    """Origami Simulator's waterbomb.svg was pinned `infinitesimal` by the jump test's
    misfire; folded 6° along the analysis' branch it is a regular state where the
    independent bar-and-joint count finds exactly the verdict's 55 flexes, no self-stress."""
    from freecad_origami import io
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = io.read(EXTERNAL / "waterbomb.svg")
        full = analyze(s)
        rep = analyze(s, continuation=False)
    assert (full.classification, full.dof) == ("finite", 55), full.reason
    res = _fold_along(s, rep.second_order["branches"][0], follow_secant=True)
    assert res.stopped_because == "target" and max(res.residuals) <= 1e-10 * s.scale
    fo = first_order_analysis(s.with_vertices(res.frames[-1]))
    assert (fo.first_order_modes, fo.self_stresses) == (55, 0), fo.summary()


@pytest.mark.skipif(not (EXTERNAL / "reschTriTessellation.svg").is_file(),
                    reason="external data missing")
def test_resch_tessellation_verdict_does_not_depend_on_the_search_basis():
    """reschTriTessellation.svg's `finite 55` hung on which of its four second-order branches
    the search happened to return first (drawing the starts in rate space instead of the
    eigen-solver's basis gave four branches, none folding). Along the straightest path every
    branch folds, so neither the seed nor the basis of the starts decides the verdict."""
    from freecad_origami import io
    import freecad_origami.core.analysis.classify as CL
    import freecad_origami.core.kinematics.second_order as SO
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = io.read(EXTERNAL / "reschTriTessellation.svg")
        rep = analyze(s, continuation=False)
        for branch in rep.second_order["branches"]:
            res = _fold_along(s, branch, follow_secant=True)
            d = _displacements(res)
            assert res.stopped_because == "target", res.message
            assert d[-1] / d[2] == pytest.approx(2.0, rel=0.1)
        verdicts = {(r.classification, r.dof) for r in (analyze(s, seed=k) for k in range(3))}

        def rate_space(Q, N, **kw):          # random starts c = Nᵀ g, g random in rate space
            N = np.asarray(N, float)
            real = SO.np.random.default_rng

            class Rates:
                def __init__(self, seed):
                    self.g = real(seed)

                def standard_normal(self, m):
                    return N.T @ self.g.standard_normal(N.shape[0]) if m == N.shape[1] \
                        else self.g.standard_normal(m)
            SO.np.random.default_rng = Rates
            try:
                return SO.quadratic_cone_branches(Q, N, **kw)
            finally:
                SO.np.random.default_rng = real
        mp = pytest.MonkeyPatch()
        mp.setattr(CL, "quadratic_cone_branches", rate_space)
        try:
            verdicts |= {(r.classification, r.dof) for r in (analyze(s, seed=k)
                                                             for k in range(2))}
        finally:
            mp.undo()
    assert verdicts == {("finite", 55)}
