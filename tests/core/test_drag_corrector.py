"""The drag step's chord corrector (core/drag.py ``_newton``): its Anderson mixing and the
step's deadline. The corrector is compared with the plain chord iteration (no mixing, the
same factor, the same start): the same end point, fewer solves on the drag panel's moves."""
import time

import numpy as np
import pytest

from freecad_origami.core import drag as dg
from freecad_origami.core import fitting
from freecad_origami.core.design import DesignState
from freecad_origami.core.generators import miura
from freecad_origami.core.solver import drag_step, initial_solution, translation

TOL = 1e-10
#: the task panel's largest step (DragSession.max_step_rel), in mean edge lengths
PANEL_STEP = 0.25


def _solved():
    """A fresh solved 11 × 11 Miura (its own shared model: no factor of another test)."""
    res = initial_solution(DesignState(miura(11, 11, H=0.5)))
    assert res.success, res.message
    return res.state


def _direction():
    d = np.array([0.6, -0.7, 0.4])
    return d / np.linalg.norm(d)


def _panel_drag(st, steps, v):
    """``steps`` quarter-edge steps of vertex v along one line, as the panel makes them while
    the pointer runs ahead (its chord limit); (states, results)."""
    from freecad_origami import tolerances as tol
    states, results = [st], []
    for _ in range(steps):
        r = drag_step(st, translation(st, PANEL_STEP * st.ref_length * _direction(), {v: 1.0}),
                      max_chord_iterations=tol.DRAG_PANEL_CHORD_ITERATIONS)
        assert r.success, r.message
        assert r.residual <= TOL and r.state.max_residual() <= TOL
        st = r.state
        states.append(st)
        results.append(r)
    return states, results


def test_mixing_cuts_the_solves_of_panel_sized_moves(monkeypatch):
    """Twelve quarter-edge steps of one vertex with the cached factor: the plain chord
    iteration (Anderson depth 0) against the corrector as it is. The factor ages along the
    drag (its state falls behind), the plain contraction slows to ≈ 0.3 per solve and the
    steps take 5–8 solves; the mixing, whose differences carry over from step to step,
    takes at least a fifth fewer in all."""
    st0 = _solved()
    v = st0.n_vertices // 2 + 3
    monkeypatch.setattr(dg, "_ANDERSON_DEPTH", 0)
    plain_states, plain = _panel_drag(st0, 12, v)
    monkeypatch.undo()
    st1 = _solved()
    mixed_states, mixed = _panel_drag(st1, 12, v)
    n_plain = sum(r.nit for r in plain)
    n_mixed = sum(r.nit for r in mixed)
    assert max(r.nit for r in plain) >= 5          # the slow case this is about
    assert n_mixed <= 0.8 * n_plain, (n_mixed, n_plain, [r.nit for r in plain],
                                      [r.nit for r in mixed])
    assert sum(r.refactorized for r in mixed) <= sum(r.refactorized for r in plain)
    # both drags follow the pointer as far (a step's end depends on the factor it was
    # corrected with, so the two paths differ within the mechanism's freedom)
    for states in (plain_states, mixed_states):
        assert np.linalg.norm(states[-1].X[v] - states[0].X[v]) > 0.3 * st0.ref_length


def test_mixing_ends_at_the_plain_chords_point():
    """From one start, with the factor of a state two edges back: the mixed corrector and
    the plain one converge to the same point (every correction lies in the range of C_fᵀ),
    the mixed one in fewer solves."""
    st0 = _solved()
    v = st0.n_vertices // 2 + 3
    states, _ = _panel_drag(st0, 8, v)
    st = states[-1]
    mn = [val for k, val in st._model.items()
          if isinstance(k, tuple) and k[0] == "drag solver"][0]
    D = st.variable_scale
    fun = lambda q: dg._stacked_residual(st.constraints, q * D)
    delta0 = np.zeros(len(st.z))
    d = PANEL_STEP * st.ref_length * _direction()
    delta0[3 * v:3 * v + 3] = d / st.ref_length
    start = st.z / D + mn.project(delta0, refine=1)
    a = dg._newton(fun, start, mn, tol_r=1e-12, max_iter=40)
    b = dg._newton(fun, start, mn, tol_r=1e-12, max_iter=40, memory=dg._AndersonHistory())
    assert a.converged and b.converged and not a.timed_out and not b.timed_out
    assert b.iterations < a.iterations, (a.iterations, b.iterations)
    assert np.abs(a.zeta - b.zeta).max() <= 1e-8
    assert np.abs(fun(b.zeta)).max() == pytest.approx(b.residual) and b.residual <= 1e-12


class FakeClock:
    """A clock that reads ``start`` for its first ``calls`` readings, then ``later``."""

    def __init__(self, calls, start=0.0, later=10.0):
        self.calls, self.start, self.later, self.readings = calls, start, later, 0

    def __call__(self):
        self.readings += 1
        return self.start if self.readings <= self.calls else self.later


@pytest.mark.parametrize("calls", [0, 1, 3])
def test_a_step_past_its_deadline_is_refused_and_changes_nothing(calls):
    """The deadline passes before the step (0 readings in time), after its first correction
    or a few later: the step is refused with ``timed_out``, its state is the input state with
    X and W as they were, and the same step without a deadline afterwards succeeds."""
    st0 = _solved()
    v = st0.n_vertices // 2 + 3
    st = _panel_drag(st0, 3, v)[0][-1]
    X, W = st.X.copy(), st.W.copy()
    d = translation(st, PANEL_STEP * st.ref_length * _direction(), {v: 1.0})
    clock = FakeClock(calls)
    r = drag_step(st, d, deadline=5.0, clock=clock, max_chord_iterations=10)
    assert not r.success and r.timed_out and r.state is st
    assert "deadline" in r.message and "unchanged" in r.message
    assert r.nit == max(0, calls - 1) and clock.readings == calls + 1
    assert np.array_equal(st.X, X) and np.array_equal(st.W, W)
    assert np.array_equal(r.displacement, np.zeros_like(X))
    ok = drag_step(st, d, max_chord_iterations=10)
    assert ok.success and not ok.timed_out and ok.residual <= TOL
    # a deadline far ahead changes nothing either
    late = drag_step(st, d, deadline=time.monotonic() + 3600, max_chord_iterations=10)
    assert late.success and not late.timed_out


def test_a_refactorisation_is_not_started_after_the_deadline():
    """With no cached factor the step would factorise K: past its deadline it does not."""
    st = _solved()
    st._model.clear()
    r = drag_step(st, translation(st, 0.01 * st.ref_length * _direction(), {3: 1.0}),
                  deadline=-1.0, clock=time.monotonic)
    assert r.timed_out and not r.success and not r.refactorized
    assert not any(isinstance(k, tuple) and k[0] == "drag solver" for k in st._model)


def test_the_fit_passes_its_cpu_deadline_to_the_drag_step(monkeypatch):
    """fit_to_target hands each drag step its CPU deadline (time.process_time); a step
    refused for it ends the fit with the time budget as the reason, instead of being
    retried at half the motion (the fit used to overrun its budget by whole steps)."""
    from freecad_origami.core.targets import SphereTarget
    s = miura(6, 6, H=0.5)
    lo, hi = s.vertices.min(0), s.vertices.max(0)
    sphere = SphereTarget(0.1 * float(np.linalg.norm(hi - lo)), center=(lo + hi) / 2)
    calls = []
    real = fitting.drag_step

    def spy(state, d, **kw):
        calls.append(kw)
        if len(calls) == 3:                 # the third step runs out of time
            kw = dict(kw, deadline=-1.0)
        return real(state, d, **kw)

    monkeypatch.setattr(fitting, "drag_step", spy)
    t0 = time.process_time()
    r = fitting.fit_to_target(s, sphere, max_seconds=600, align=False)
    steps = [c for c in calls if "deadline" in c]
    assert len(steps) == 3                   # none after the refused one
    for c in steps:
        assert c["clock"] is time.process_time
        assert t0 < c["deadline"] <= time.process_time() + 600
    assert "time budget of 600 CPU s" in r.stopped_because and "drag steps" in r.stopped_because
    assert r.success and r.residual <= TOL
