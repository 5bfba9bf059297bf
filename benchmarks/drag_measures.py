"""Drag and solve measures of ``run.py``: the initial solution, the first-order mode count,
the first drag step, subsequent drag steps and a drag path (a mouse drag), with the
references they are compared with (the library's dense option, a numpy SVD pseudo-inverse)
and the yardsticks measured in the same worker (one solve with the step's own factor, one
factorisation of K)."""
from __future__ import annotations

import time

from measures import Measure, _design, _linear_solver, _rng, _solved


# ============================================================================ references
def pinv_solver(C, rank_rel=None, refine=2):
    """A dense SVD pseudo-inverse of C with the sparse solver's interface and spectral filter
    φ(σ) = 1 − (ε²/(σ² + ε²))^refine, handed to ``drag_step(solver=...)``: no patching of
    the library (the ``dense`` reference is the library's own ``linear_solver="dense"``)."""
    import numpy as np
    import scipy.sparse as sp
    from freecad_origami import tolerances as tol

    class PinvMinNormSolver:
        def __init__(self, C, rank_rel, refine):
            self.C = sp.csr_matrix(C)
            self.refine = int(refine)
            self.m = m = self.C.shape[0]
            A = self.C.toarray()
            rn2 = (A * A).sum(axis=1)
            big = float(rn2.max()) if m else 0.0
            self.eps2 = (rank_rel ** 2) * big if big > 0 else tol.TINY
            self._U, self._s, self._Vt = np.linalg.svd(A, full_matrices=False)
            s2 = np.concatenate([self._s ** 2, np.zeros(max(0, m - len(self._s)))])
            self.rank = int((s2 + self.eps2 > tol.RANK_CUT_REL * self.eps2).sum())

        def solve(self, b, refine=None):
            k = max(1, self.refine if refine is None else int(refine))
            s2 = self._s ** 2
            phi = 1.0 - (self.eps2 / (s2 + self.eps2)) ** k
            with np.errstate(divide="ignore", invalid="ignore"):
                g = np.where(self._s > 0, phi / self._s, 0.0)
            return self._Vt.T @ (g * (self._U.T @ np.asarray(b, float)))

        def project(self, d, refine=None):
            return d - self.solve(self.C @ d, refine=refine)

    from freecad_origami import tolerances as _t
    return PinvMinNormSolver(C, _t.DRAG_RANK_REL if rank_rel is None else rank_rel, refine)


def _scaled_constraint_jacobian(state):
    """C = ∂(hard rows)/∂ζ in the solver's normalised variables (public DesignState API)."""
    import scipy.sparse as sp
    return state.jacobian() @ sp.diags(state.variable_scale)


def _drop_drag_factors(state):
    for k in [k for k in state._model if isinstance(k, tuple) and k[0] == "drag solver"]:
        del state._model[k]



# ============================================================================ measures
class ModeCount(Measure):
    """The first-order mode count a design's Solve and every drag commit store
    (``FirstOrderModes``): ``core/weight_nullity.py`` (sparse, with a dense path for small
    models) at a solved state; the dense reference is ``solver.weight_modes`` (a dense SVD of
    the normalised ∂F/∂W). The record carries both counts' agreement through ``modes``."""

    def setup(self, surface, load, impl):
        return {"state": _solved(surface, load), "impl": impl}

    def run(self, ctx):
        t = time.perf_counter()
        if ctx["impl"] == "dense":
            from freecad_origami.core.solver import weight_modes
            k = int(weight_modes(ctx["state"], dense_limit=10 ** 9)[0])
        else:
            from freecad_origami.core.weight_nullity import weight_nullity
            k = int(weight_nullity(ctx["state"])[0])
        dt = time.perf_counter() - t
        ctx["modes"] = k
        return dt

    def info(self, ctx):
        return {"modes": ctx.get("modes")}


class InitialSolution(Measure):
    def setup(self, surface, load, impl):
        return {"surface": surface, "load": load, "impl": impl}

    def run(self, ctx):
        from freecad_origami.core.solver import initial_solution
        st = _design(ctx["surface"], ctx["load"])
        t = time.perf_counter()
        r = initial_solution(st, linear_solver=_linear_solver(ctx["impl"]))
        dt = time.perf_counter() - t
        ctx["result"] = r
        return dt

    def info(self, ctx):
        r = ctx.get("result")
        return {} if r is None else {"success": bool(r.success), "steps": int(r.steps),
                                     "iterations": int(r.nit),
                                     "residual": float(r.residual)}


def _drag_displacement(st, rng, amp=0.01):
    import numpy as np
    d = np.zeros((st.n_vertices, 3))
    d[rng.integers(st.n_vertices)] = amp * st.ref_length * rng.standard_normal(3)
    return d


class DragFirst(Measure):
    """A drag step from a freshly solved state with the cached factorisation dropped: the
    cost of the first step of a drag session (factorisation + projection + corrector)."""

    def setup(self, surface, load, impl):
        st = _solved(surface, load)          # always with the default solver (not measured)
        _drop_drag_factors(st)
        rng = _rng(1)
        return {"state": st, "d": _drag_displacement(st, rng), "impl": impl}

    def _step(self, ctx, st, d):
        from freecad_origami.core import solver
        if ctx["impl"] == "pinv":            # the factorisation (an SVD) is part of the step
            return solver.drag_step(st, d, solver=pinv_solver(_scaled_constraint_jacobian(st)))
        return solver.drag_step(st, d, linear_solver=_linear_solver(ctx["impl"]))

    def run(self, ctx):
        st = ctx["state"]
        _drop_drag_factors(st)
        t = time.perf_counter()
        r = self._step(ctx, st, ctx["d"])
        dt = time.perf_counter() - t
        ctx["result"] = r
        if ctx["impl"] == "sparse":
            ctx["factor_seconds"] = _factor_seconds(st)
        return dt

    def info(self, ctx):
        r = ctx.get("result")
        out = {} if r is None else {"success": bool(r.success), "rank": r.rank,
                                    "newton_iterations": int(r.nit),
                                    "refactorized": bool(r.refactorized)}
        if ctx.get("factor_seconds"):
            out["factor_seconds"] = ctx["factor_seconds"]
        return out


class DragStep(DragFirst):
    """Subsequent drag steps: a sequence of random single-vertex drags, each reusing the
    previous factorisation (chord method); median over the sequence after one warm-up."""

    def setup(self, surface, load, impl):
        ctx = super().setup(surface, load, impl)
        ctx["rng"] = _rng(2)
        ctx["path"] = _drag_displacement(ctx["state"], _rng(3))   # (drag_path's vector)
        # warm-up: establishes the cached factorisation at a solved state
        r = self._step(ctx, ctx["state"], self._displacement(ctx, ctx["state"]))
        if r.success:
            ctx["state"] = r.state
        ctx["n_ok"] = ctx["n"] = ctx["n_refact"] = 0
        ctx["floor"] = []
        ctx["cpu"], ctx["floor_cpu"] = [], []
        ctx["max_residual"] = 0.0
        return ctx

    def _displacement(self, ctx, st):
        return _drag_displacement(st, ctx["rng"])

    def run(self, ctx):
        st = ctx["state"]
        d = self._displacement(ctx, st)
        t, c = time.perf_counter(), time.process_time()
        r = self._step(ctx, st, d)
        dt = time.perf_counter() - t
        ctx["cpu"].append(time.process_time() - c)
        ctx.setdefault("nits", []).append(int(r.nit))
        ctx["floor"].append(_floor_seconds(r.state, ctx["impl"]))
        ctx["floor_cpu"].append(_floor_seconds(r.state, ctx["impl"], clock=time.process_time))
        ctx["max_residual"] = max(ctx["max_residual"], float(r.residual))
        ctx["n"] += 1
        ctx["n_refact"] += int(bool(r.refactorized))
        if r.success:
            ctx["n_ok"] += 1
            ctx["state"] = r.state
        ctx["result"] = r
        return dt

    def info(self, ctx):
        import numpy as np
        out = {"steps": ctx["n"], "successful": ctx["n_ok"], "refactorized": ctx["n_refact"],
               "max_residual": ctx["max_residual"]}
        fl = [f for f in ctx.get("floor", []) if f]
        if fl:
            out["floor_seconds"] = float(np.median(fl))
        # CPU time (time.process_time) of the step and of its floor: what a loaded machine
        # does not inflate by pre-empting a 5 ms step more often than a 1 ms solve
        fc = [f for f in ctx.get("floor_cpu", []) if f]
        if ctx.get("cpu") and fc:
            out["cpu_seconds"] = float(np.median(ctx["cpu"]))
            out["floor_cpu_seconds"] = float(np.median(fc))
            out["cpu_floor_ratio"] = out["cpu_seconds"] / out["floor_cpu_seconds"]
        if ctx.get("nits"):
            # solves with the cached factor after the projection, per measured step
            out["newton_iterations"] = {str(k): int(c) for k, c in
                                        enumerate(np.bincount(ctx["nits"])) if c}
        return out


class DragPath(DragStep):
    """One vertex dragged along a straight line in equal steps of 1 % of the mean edge
    (times a standard normal vector, as ``drag_step``'s), the pattern of a mouse drag in
    the task panel: every step drags the same vertex by the same vector from the state the
    last one reached, reusing the cached factorisation, and with it the projection block
    and the secant predictor of ``core/drag.py`` (``_DragPath``) where the library has them.
    Median over the path after one warm-up step."""

    def _displacement(self, ctx, st):
        return ctx["path"]


def _cached_factor(state, impl="sparse"):
    ls = _linear_solver(impl)
    for k, v in state._model.items():
        if isinstance(k, tuple) and k[0] == "drag solver" and k[-1] == ls:
            return v
    return None


def _floor_seconds(state, impl="sparse", clock=time.perf_counter, repeats=3):
    """The physical floor of a drag step: one forward + back solve with the factor the step
    used (the cached K = C Cᵀ + ε² I), median of ``repeats``, measured right after the step
    (wall time, or CPU time with ``clock=time.process_time``, then median of 5: the CPU
    clock's resolution is coarser)."""
    import numpy as np
    mn = _cached_factor(state, impl)
    if mn is None or getattr(mn, "factor", None) is None:
        return None
    b = _rng(5).standard_normal(mn.m)
    ts = []
    for _ in range(repeats if clock is time.perf_counter else max(repeats, 5)):
        t = clock()
        mn.factor.solve(b)
        ts.append(clock() - t)
    return float(np.median(ts))


def _factor_seconds(state):
    """One factorisation of K at this state (SPDFactor, as the first step makes it), timed
    once: the yardstick of the first-drag-step target."""
    from freecad_origami.core import sparse_spd
    mn = _cached_factor(state)
    if mn is None or getattr(mn, "K", None) is None:
        return None
    # the ordering the step's own factorisations use (SuperLU's COLAMD before round 2)
    kw = {"small_ordering": getattr(sparse_spd, "SOLVE_ORDERING", "COLAMD")}
    t = time.perf_counter()
    sparse_spd.SPDFactor(mn.K, **kw)
    return time.perf_counter() - t

