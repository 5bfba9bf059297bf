"""A drag along a path (the task panel's mouse drag): the projection block and the secant
predictor of core/drag.py (``_DragPath``) — exact projections, the same end points, one solve
per step, and a fallback when the prediction is bad."""
import numpy as np
import pytest

from freecad_origami.core import drag as dg
from freecad_origami.core.design import DesignState
from freecad_origami.core.generators import miura
from freecad_origami.core.solver import drag_step, initial_solution, translation

TOL = 1e-10


@pytest.fixture(scope="module")
def solved():
    res = initial_solution(DesignState(miura(11, 11, H=0.5)))
    assert res.success, res.message
    return res.state


def _cached(st):
    return [v for k, v in st._model.items() if isinstance(k, tuple) and k[0] == "drag solver"][0]


def _delta0(st, d):
    out = np.zeros(len(st.z))
    out[:3 * st.n_vertices] = d.ravel() / st.ref_length
    return out


def test_extrapolation_weights():
    # equal steps: the usual polynomial extrapolation; one step: the squared step ratio
    assert np.allclose(dg._extrapolation_weights([(2, 1), (1, 1), (0, 1)], 3, 1), [3, -3, 1])
    assert np.allclose(dg._extrapolation_weights([(1, 1), (0, 1)], 2, 1), [2, -1])
    assert np.allclose(dg._extrapolation_weights([(0, 1)], 1, 2), [4])
    # c = s·p(t) is reproduced exactly for p of degree ≤ n − 1 on unequal steps
    nodes = [(1.7, 0.9), (0.6, 1.1), (0.0, 0.6)]
    p = lambda t: 0.3 - 1.2 * t + 0.5 * t * t
    lam = dg._extrapolation_weights(nodes, 2.6, 1.3)
    assert abs(sum(l * s * p(t) for l, (t, s) in zip(lam, nodes)) - 1.3 * p(2.6)) < 1e-12
    # nodes nearly on top of each other: fewer of them
    assert len(dg._extrapolation_weights([(1.0, 1.0), (1.0 - 1e-9, 1.0)], 2.0, 1.0)) == 1


def test_translation_pattern():
    d = np.zeros((6, 3))
    assert dg._translation_pattern(d) is None
    d[2] = [0.1, -0.2, 0.3]
    d[4] = 0.5 * d[2]
    key, w, v = dg._translation_pattern(d)
    assert np.allclose(w, [0, 0, 1, 0, 0.5, 0]) and np.allclose(v, d[2])
    d[5] = [1e-3, 0, 0]                       # not a multiple of one vector
    assert dg._translation_pattern(d) is None


@pytest.mark.parametrize("weighted", [False, True])
def test_projection_block_equals_the_solve(solved, weighted):
    st = solved
    drag_step(st, np.zeros((st.n_vertices, 3)))          # a cached factor at st
    mn = _cached(st)
    v = st.n_vertices // 2 + 3
    weights = {v: 1.0, v + 1: 0.5, v - 1: 0.25} if weighted else {v: 1.0}
    rng = np.random.default_rng(0)
    for k in range(4):
        d = translation(st, 0.01 * st.ref_length * rng.standard_normal(3), weights)
        pattern = dg._translation_pattern(d)
        step, _ = mn.drag_path.predict(mn, _delta0(st, d), pattern, st.ref_length)
        ref = mn.project(_delta0(st, d), refine=1)
        assert np.abs(step - ref).max() <= 1e-12 * np.abs(ref).max()
        # from the second step with these weights on, the block is there
        assert (pattern[0] in mn.drag_path.blocks) == (k >= 1)


def test_path_drag_one_solve_per_step(solved):
    """Equal steps of one vertex: from the fourth on, the corrector starts at the secant
    prediction and needs at most one solve; the projection needs none. (Before: 2–4 solves after
    a projection solve.) Every state on the constraint set, the vertex follows the drag."""
    st = solved
    v = st.n_vertices // 2 + 3
    d = np.zeros((st.n_vertices, 3))
    d[v] = 0.01 * st.ref_length * np.array([0.4, -0.7, 0.9])
    x0 = st.X[v].copy()
    nits = []
    for _ in range(20):
        r = drag_step(st, d)
        assert r.success, r.message
        assert r.residual <= TOL and r.state.max_residual() <= TOL
        # the reported residual (after the Eq. 12 rescaling: scaled by k^d, not evaluated)
        # is the new state's own
        assert abs(r.residual - r.state.max_residual()) <= 1e-14
        assert not r.refactorized
        nits.append(r.nit)
        st = r.state
    assert all(n <= 1 for n in nits[3:]), nits
    moved = st.X[v] - x0
    # the projected motion follows the request to first order: mostly along d[v]
    assert moved @ d[v] > 0.5 * np.linalg.norm(moved) * np.linalg.norm(d[v])
    assert np.linalg.norm(moved) > 2 * np.linalg.norm(d[v])    # more than one request


def test_secant_start_reaches_the_plain_starts_point(solved):
    """The secant correction lies in the range of Cᵀ: both starts lie in the same affine
    subspace and the chord iteration ends at the same point of the constraint set."""
    st = solved
    v = st.n_vertices // 2 - 4
    d = np.zeros((st.n_vertices, 3))
    d[v] = 0.01 * st.ref_length * np.array([-0.5, 0.3, 0.8])
    for _ in range(5):
        st = drag_step(st, d).state
    mn = _cached(st)
    D = st.variable_scale
    fun = lambda q: dg._stacked_residual(st.constraints, q * D)
    zeta0 = st.z / D
    plain, secant = mn.drag_path.predict(mn, _delta0(st, d), dg._translation_pattern(d),
                                         st.ref_length)
    assert secant is not None
    r_plain, r_sec = np.abs(fun(zeta0 + plain)).max(), np.abs(fun(zeta0 + secant)).max()
    assert r_sec < 1e-2 * r_plain                  # the prediction is much better
    a = dg._newton(fun, zeta0 + plain, mn, tol_r=1e-13, max_iter=20)
    b = dg._newton(fun, zeta0 + secant, mn, tol_r=1e-13, max_iter=20)
    assert a.converged and b.converged and b.iterations < a.iterations
    assert np.abs(a.zeta - b.zeta).max() <= 1e-9


def test_bad_prediction_falls_back(solved):
    """A direction change turns the predictor off; a poisoned prediction is tried, found
    worse than the projected start, and the step is made from the projected start."""
    st = solved
    v = st.n_vertices // 2 + 7
    d = np.zeros((st.n_vertices, 3))
    d[v] = 0.01 * st.ref_length * np.array([0.2, 0.9, -0.4])
    for _ in range(4):
        st = drag_step(st, d).state
    mn = _cached(st)
    d2 = np.zeros_like(d)
    d2[v] = 0.01 * st.ref_length * np.array([0.9, -0.2, 0.4])    # another direction
    _, secant = mn.drag_path.predict(mn, _delta0(st, d2), dg._translation_pattern(d2),
                                     st.ref_length)
    assert secant is None
    for _ in range(3):
        st = drag_step(st, d).state
    key, v_prev, t_next, hist = mn.drag_path.secant
    mn.drag_path.secant = (key, v_prev, t_next, [(t, s, c + 1e-2) for t, s, c in hist])
    r = drag_step(st, d)
    assert r.success and r.residual <= TOL and not r.refactorized
    assert 2 <= r.nit <= 4                         # the projected start's usual count


def test_min_edge_guard_by_bounds_agrees_with_measuring(solved):
    """The edge guard of a drag step skips measuring the edges while the last measured
    lengths widened by twice the largest vertex motion since pass (core/drag.py
    ``_min_edge_guard``): along a chain of random motions, small and large, its verdict is
    that of measuring every edge, and its bounds bracket the true shortest and mean edge."""
    class Stand:                                  # (X and surface: what the guard reads)
        def __init__(self, X, surface):
            self.X, self.surface = X, surface

    st = solved
    E = st.surface.edges
    rng = np.random.default_rng(4)
    cur = Stand(st.X.copy(), st.surface)
    measured = skipped = 0
    for k in range(60):
        amp = (0.003 if k % 7 else 0.4) * st.ref_length
        X = cur.X + amp * rng.standard_normal(cur.X.shape)
        for rel in (0.3, 0.01):                 # (the bounds kept: 0.01's, the default)
            ok, _, (lo, hi) = dg._min_edge_guard(cur, X, rel)
            assert ok == dg._min_edge_check(cur, X, rel).ok, (k, rel)
        L = np.linalg.norm(X[E[:, 1]] - X[E[:, 0]], axis=1)
        assert lo <= L.min() + 1e-12 and hi >= L.mean() - 1e-12
        exact = abs(lo - L.min()) <= 1e-12
        measured += exact
        skipped += not exact
        nxt = Stand(X, st.surface)
        setattr(nxt, dg._EDGE_BOUNDS, (lo, hi))
        cur = nxt
    assert skipped > 10 and measured > 3, (skipped, measured)
