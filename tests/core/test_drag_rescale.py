"""A drag step whose corrector stops just under the residual tolerance, after which the Eq. 12
rescaling of W (the hard rows are homogeneous in W, so the equilibrium residual grows with the
factor k) ends just over it: the step is corrected again with the cached factor instead of
rejected (core/drag.py ``_correct_after_rescale``). Before, the step was rejected, the state
stayed where it was, and every later step of the drag was rejected the same way (a 1,024-vertex
path drag stuck from its 11th step on)."""
import numpy as np
import pytest

from freecad_origami import tolerances as tol
from freecad_origami.core import drag as dg
from freecad_origami.core.design import DesignState
from freecad_origami.core.generators import miura
from freecad_origami.core.solver import drag_step, initial_solution


def _solved_miura(n):
    """The n × n folded Miura (H = 0.5) on its constraint set."""
    res = initial_solution(DesignState(miura(n, n, H=0.5)))
    assert res.success, res.message
    return res.state


@pytest.fixture(scope="module")
def solved():
    return _solved_miura(9)


def _drag(st):
    """10 % of a mean edge on one vertex (a step whose margin rescaling is k ≈ 1.01)."""
    rng = np.random.default_rng(1)
    v = int(rng.integers(st.n_vertices))
    d = np.zeros((st.n_vertices, 3))
    d[v] = 0.1 * st.ref_length * rng.standard_normal(3)
    return d


def _tight_tolerance(st, d, monkeypatch):
    """A tolerance between the step's residual before and after its margin rescaling (both
    measured here on the step's own corrected point): the corrector stops at the same iterate
    as with the default tolerance, and the rescaling takes it over the tolerance."""
    seen = []
    factor = dg._margin_factor

    def record(state, W):
        out = factor(state, W)
        seen.append((W.copy(), W * out[0] if out[0] > 1.0 else W.copy()))
        return out

    monkeypatch.setattr(dg, "_margin_factor", record)
    ref = drag_step(st, d, reuse=False)           # a fresh factor: no cache in the iterates
    monkeypatch.setattr(dg, "_margin_factor", factor)
    assert ref.success, ref.message
    W_in, W_out = seen[-1]
    nz = W_in != 0
    k = W_out[nz] / W_in[nz]
    assert np.allclose(k, k[0], rtol=0, atol=1e-12) and k[0] > 1.001    # one factor k > 1
    assert np.array_equal(W_out, ref.state.W)
    r_pre = st.with_z(np.concatenate([ref.state.X.ravel(), W_in])).max_residual()
    r_post = ref.state.max_residual()
    assert r_post > (1 + 1e-3) * r_pre and r_post <= tol.RESIDUAL_REL
    return float(np.sqrt(r_pre * r_post))


def test_steps_ending_over_the_tolerance_after_the_rescale_are_corrected(solved, monkeypatch):
    st = solved
    d = _drag(st)
    tight = _tight_tolerance(st, d, monkeypatch)
    st_k = st
    moved = []
    for k in range(6):
        r = drag_step(st_k, d, reuse=False, tol_residual=tight)
        assert r.success, (k, r.message)
        assert r.residual <= tight and r.state.max_residual() <= tight
        assert r.state.margin_ok()
        assert np.array_equal(np.sign(r.state.W), np.sign(st.W))
        moved.append(np.abs(r.displacement).max())
        st_k = r.state
    assert min(moved) > 0.01 * np.abs(d).max()             # every step moved the design


def test_a_correction_that_fails_leaves_the_state(solved, monkeypatch):
    """When the correction after the rescale cannot reach its target (here 0) the step is
    rejected with the state unchanged and a message naming the rescaling."""
    st = solved
    d = _drag(st)
    tight = _tight_tolerance(st, d, monkeypatch)
    monkeypatch.setattr(tol, "DRAG_RESCALE_TARGET", 0.0)
    z0 = st.z.copy()
    r = drag_step(st, d, reuse=False, tol_residual=tight)
    assert not r.success and "after the margin rescaling" in r.message
    assert r.state is st and np.array_equal(st.z, z0)
    assert not np.abs(r.displacement).any()


def test_path_drag_is_not_stuck_after_the_rescale():
    """The default tolerance, a path drag (the cached factor and the secant predictor) of one
    vertex of a 144-vertex Miura by 10 % of a mean edge per step: before, steps 8–10 (and on)
    were rejected with "residual 1e-10 after the margin rescaling"; now every step is made."""
    st = _solved_miura(11)
    rng = np.random.default_rng(9)
    v = int(rng.integers(st.n_vertices))
    d = np.zeros((st.n_vertices, 3))
    d[v] = 0.1 * st.ref_length * rng.standard_normal(3)
    signs = np.sign(st.W)
    for k in range(14):
        r = drag_step(st, d)
        assert r.success, (k, r.message)
        assert r.residual <= tol.RESIDUAL_REL and r.state.max_residual() <= tol.RESIDUAL_REL
        assert r.state.margin_ok() and np.array_equal(np.sign(r.state.W), signs)
        st = r.state
