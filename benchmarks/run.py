#!/usr/bin/env python3
"""Performance benchmark of freecad-origami (sparse solvers vs dense references).

Usage::

    python benchmarks/run.py --quick                # < 1 min, sizes 100 and 300
    python benchmarks/run.py                        # full sweep up to 10,000 vertices
    python benchmarks/run.py --only drag_step,analysis --output results.jsonl --markdown t.md

Output: one JSON object per line on stdout (``measure``, ``load``, ``vertices``, ``seconds``,
``dense_seconds``, ``speedup``, ``peak_mib``, …), then one line per (measure, load family)
with ``growth_exponent``; a human-readable table goes to stderr.

Every (measure, load, size, implementation) runs in a fresh subprocess (``--worker``), so
that the memory numbers belong to that computation alone:

* ``seconds`` — median wall time of the measured call over the repeats (setup such as
  building the load or the initial solution before a drag step is not timed);
* ``tracemalloc_mib`` — peak of the Python-visible allocations (numpy arrays included) during
  one extra run of the call under :mod:`tracemalloc` (not timed);
* ``rss_delta_mib`` — growth of the process's maximum resident set size
  (``resource.getrusage(...).ru_maxrss``) across the timed repeats, relative to the peak
  reached by the imports, the load and the setup. This is what catches C-level allocations
  (SuperLU factors, LAPACK workspaces) which tracemalloc cannot see;
* ``peak_mib`` = max(tracemalloc_mib, rss_delta_mib): the memory the computation needs on
  top of the loaded model; ``rss_peak_mib`` is the absolute process peak.

Dense references run the *same algorithm* through the library's documented option
``linear_solver="dense"`` (``initial_solution``, ``drag_step``: a dense Cholesky of
K = C Cᵀ + ε² I and of the LM normal equations); nothing is patched. ``analysis`` and
``folding_step`` get a dense reference only when ``analyze`` / ``simulate_folding`` accept
``linear_solver`` (otherwise the record says so); rigidity uses ``method="dense"``. The
``pinv`` reference of ``drag_first`` hands ``drag_step(solver=...)`` a numpy SVD
pseudo-inverse of C with the same spectral filter. A dense run is skipped (``dense_seconds``
null) when the cubic/quadratic extrapolation from the previous size predicts more than
``--dense-max-seconds`` (20 s) or ``--dense-max-mib`` (4 GiB); ``dense_estimate_seconds`` then
holds that extrapolation.

Ratios measured in the same worker: ``drag_step`` and ``drag_path`` (one vertex dragged by
the same vector step after step, a mouse drag) records carry ``floor_seconds`` (one
forward + back solve with the factor the step used, median over the steps) and
``floor_ratio`` = seconds / floor_seconds; ``drag_first`` records carry ``factor_seconds``
(one factorisation of K at that state) and ``factor_ratio``.

The product as users run it (whole commands, the default environment, so the package's own
thread policy, :mod:`freecad_origami.threads`): ``cli_info`` (start-up: ``info`` on a small
file) and ``cli_analyze`` (``analyze BoxPleatPyramid.fold``, default threads against
``OPENBLAS_NUM_THREADS=1``, quiet and beside one busy process). They run in the full sweep and
with ``--only``; the workers of the other measures stay pinned to ``--threads`` (1).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

from product import product_analyze, product_info  # noqa: E402

SIZES = (100, 300, 1000, 2500, 10000)
QUICK_SIZES = (100, 300)

#: measure → (load families of the size sweep, extra fixed loads, has a dense reference)
PLAN = {
    "initial_solution": (["miura-folded"], ["snub", "sphere@100", "miura-flat@100"], True),
    "drag_first": (["miura-folded"], ["snub", "sphere@100"], True),
    "drag_step": (["miura-folded"], ["snub", "sphere@100"], True),
    "drag_path": (["miura-folded"], [], True),
    "mode_count": (["miura-folded"], ["snub"], True),
    "analysis_modes": (["miura-folded", "sphere"], ["snub"], True),
    "analysis": (["miura-folded", "sphere"], ["snub", "BoxPleatPyramid", "BoxPleatTessellation"],
                 True),
    "analysis_cpu": (["miura-folded"], ["BoxPleatPyramid", "BoxPleatTessellation"], False),
    "rigidity": (["miura-folded", "sphere"], [], True),
    "folding_step": (["miura-folded"], [], True),
    "thick_panels": (["miura-folded", "sphere"], [], False),
    "dxf_export": (["miura-folded", "miura-flat"], ["BoxPleatPyramid",
                                                    "BoxPleatTessellation"], False),
    "fit": ([], ["miura-folded@121"], False),
    "kit": ([], ["snub"], False),
}
QUICK_PLAN = {
    "initial_solution": ([], ["miura-folded@100", "snub"], True),
    "drag_first": (["miura-folded"], [], True),
    "drag_step": (["miura-folded"], [], True),
    "analysis_modes": ([], ["miura-folded@100"], True),
    "folding_step": ([], ["miura-folded@100"], False),
    "thick_panels": ([], ["miura-folded@100"], False),
    "dxf_export": ([], ["miura-folded@100"], False),
    "fit": ([], ["miura-folded@121"], False),
}

#: per-worker time limits of the full run (seconds); larger sizes of a (measure, family) are
#: skipped once one size timed out
TIMEOUTS = {"analysis": 45.0, "analysis_modes": 60.0, ("analysis", "BoxPleatPyramid"): 180.0,
            "analysis_cpu": 600.0}

#: largest sweep size of the default full run (keeps it near 15 minutes on the 2-core machine;
#: ``--sizes`` overrides): thick panels are linear, ~5 ms per panel
SIZE_CAPS = {"thick_panels": 2500}

#: vertex counts of the fixed loads (for records of runs that failed before building them)
KNOWN_VERTICES = {"snub": 60, "BoxPleatPyramid": 2704, "BoxPleatTessellation": 5776,
                  "sphere@100": 92, "miura-flat@100": 100, "miura-folded@100": 100,
                  "miura-folded@121": 121}

MIB = 1024.0 * 1024.0

#: BLAS threads of the workers (``--threads``; 0 = leave the environment alone). One thread by
#: default: on the shared 2-core machine a second OpenBLAS thread competing with other jobs made
#: small dense solves 10-100x slower (a 300 x 300 solve: 0.3-0.6 s with 2 threads, 6 ms with 1).
THREADS = 1

#: the untimed tracemalloc run is skipped (tracemalloc_mib null, peak_mib = rss_delta_mib) when
#: the median time exceeds this: tracemalloc slows Python-heavy code 2-5x
TRACEMALLOC_MAX_SECONDS = 5.0


def _maxrss_mib():
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 1024.0 if sys.platform != "darwin" else r / MIB  # KiB on Linux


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


def _linear_solver(impl):
    """The library's ``linear_solver`` for a benchmark implementation name."""
    return "dense" if impl == "dense" else "auto"


def _accepts(fn, name):
    import inspect
    try:
        return name in inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False


def _drop_drag_factors(state):
    for k in [k for k in state._model if isinstance(k, tuple) and k[0] == "drag solver"]:
        del state._model[k]


# ============================================================================ measures
def _rng(seed=0):
    import numpy as np
    return np.random.default_rng(seed)


def _design(surface, load):
    from freecad_origami.core.design import DesignState
    kw = {"flat": "auto"} if load.startswith("miura-flat") else {}
    return DesignState(surface, **kw)


class Measure:
    """setup(surface, load) → ctx; run(ctx) → seconds of the measured call."""
    dense_ok = True

    def setup(self, surface, load, impl):
        return {"surface": surface, "load": load}

    def run(self, ctx):  # pragma: no cover - abstract
        raise NotImplementedError

    def info(self, ctx):
        return {}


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


def _solved(surface, load):
    from freecad_origami.core.solver import initial_solution
    r = initial_solution(_design(surface, load))
    if not r.success:
        raise RuntimeError(f"initial solution failed: {r.message}")
    return r.state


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


class Analysis(Measure):
    """core.analysis.analyze: the classification (rigid / infinitesimal / finite, with the
    continuation evidence). Its dense reference is ``analyze(method="dense")`` (the first
    order's dense back end); without that parameter the reference is reported as unavailable
    (never patched in)."""
    continuation = True

    def setup(self, surface, load, impl):
        from freecad_origami.core.analysis import analyze
        kw = {}
        if impl == "dense":
            if _accepts(analyze, "linear_solver"):
                kw["linear_solver"] = "dense"
            elif _accepts(analyze, "method"):      # the first order's dense back end
                kw["method"] = "dense"
            else:
                raise RuntimeError("no dense reference: analyze() has no linear_solver option")
        return {"surface": surface, "load": load, "kw": kw}

    def run(self, ctx):
        import warnings
        from freecad_origami.core.analysis import analyze
        t = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rep = analyze(ctx["surface"], continuation=self.continuation, **ctx["kw"])
        dt = time.perf_counter() - t
        ctx["result"] = {"classification": rep.classification, "dof": int(rep.dof),
                         "first_order_modes": int(rep.first_order_modes)}
        return dt

    def info(self, ctx):
        return ctx.get("result", {})


class AnalysisModes(Analysis):
    """analyze(continuation=False): first-order mode count and the second-order test only."""
    continuation = False


class AnalysisCPU(Analysis):
    """analyze() timed in CPU seconds of this process (``time.process_time``) instead of
    wall-clock: on the shared, loaded machine the CPU time is the fair figure for comparing
    runs (issue 14's "no real file over 5 s", issue 16's "no cliff" ratio of 1,024 to 2,500
    Miura vertices). The threads are pinned to one (``--threads``), so CPU ≈ work."""
    dense_ok = False

    def run(self, ctx):
        import warnings
        from freecad_origami.core.analysis import analyze
        t = time.process_time()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rep = analyze(ctx["surface"], continuation=True)
        dt = time.process_time() - t
        ctx["result"] = {"classification": rep.classification, "dof": int(rep.dof),
                         "first_order_modes": int(rep.first_order_modes),
                         "clock": "process CPU seconds"}
        return dt


class Rigidity(Measure):
    def setup(self, surface, load, impl):
        return {"surface": surface, "load": load, "method": "dense" if impl == "dense" else "auto"}

    def run(self, ctx):
        from freecad_origami.core.rigidity import first_order_analysis
        t, c = time.perf_counter(), time.process_time()
        rep = first_order_analysis(ctx["surface"], method=ctx["method"], stresses=False)
        dt = time.perf_counter() - t
        ctx["result"] = {"first_order_modes": int(rep.first_order_modes),
                         "method_used": rep.method, "gap_ratio": float(rep.gap_ratio),
                         "cpu_seconds": round(time.process_time() - c, 3)}
        return dt

    def info(self, ctx):
        return ctx.get("result", {})


class FoldingStep(Measure):
    """One continuation step (tangent + Newton corrector) of the rigid folding simulator:
    simulate_folding to the driver's angle + 2° (one internal step), no rank/collision checks."""

    def setup(self, surface, load, impl):
        import numpy as np
        from freecad_origami.core import folding
        rho = surface.fold_angles[surface.foldlines]
        k = int(np.argmax(np.abs(rho)))
        to = math.degrees(rho[k]) + 2.0 * (1.0 if rho[k] >= 0 else -1.0)
        u, v = (int(x) for x in surface.edges[surface.foldlines[k]])
        kw = {}
        if impl == "dense":
            if not _accepts(folding.simulate_folding, "linear_solver"):
                raise RuntimeError("no dense reference: simulate_folding() has no "
                                   "linear_solver option")
            kw["linear_solver"] = "dense"
        return {"surface": surface, "load": load, "k": (u, v), "to": to, "kw": kw}

    def run(self, ctx):
        from freecad_origami.core.folding import simulate_folding
        t = time.perf_counter()
        res = simulate_folding(ctx["surface"], to_degrees=ctx["to"], frames=1, driver=ctx["k"],
                               step_degrees=2.0, check_rank=False, check_collisions=False,
                               **ctx["kw"])
        dt = time.perf_counter() - t
        ctx["result"] = {"success": bool(res.success),
                         "newton_iterations": [int(i) for i in res.newton_iterations]}
        return dt

    def info(self, ctx):
        return ctx.get("result", {})


class ThickPanels(Measure):
    dense_ok = False

    def run(self, ctx):
        from freecad_origami.fabrication.thick import thick_panels
        s = ctx["surface"]
        t = time.perf_counter()
        tp = thick_panels(s, 0.02 * s.scale)
        dt = time.perf_counter() - t
        ctx["result"] = {"solids": len(tp.solids)}
        return dt

    def info(self, ctx):
        return ctx.get("result", {})


class DxfExport(Measure):
    dense_ok = False

    def setup(self, surface, load, impl):
        import tempfile
        d = tempfile.mkdtemp(prefix="origami-bench-")
        return {"surface": surface, "load": load, "path": os.path.join(d, "crease.dxf")}

    def run(self, ctx):
        from freecad_origami.fabrication.unfold import unfold
        from freecad_origami.io.dxf import write_crease_dxf
        t = time.perf_counter()
        cp = unfold(ctx["surface"])
        out = write_crease_dxf(cp, ctx["path"])
        dt = time.perf_counter() - t
        ctx["result"] = {"entities": int(sum(out["entities"].values()))}
        return dt

    def info(self, ctx):
        try:
            os.remove(ctx["path"])
            os.rmdir(os.path.dirname(ctx["path"]))
        except OSError:
            pass
        return ctx.get("result", {})


class Fit(Measure):
    """Issue #17's fit to a target face: the folded 10 × 10 Miura (miura-folded@121) fitted,
    keeping Eq. 11 + planarity + developability + flat-foldability, to the cylinder patch of
    radius = its width and to the saddle z = x·y / diagonal (core.targets.cylinder_over,
    saddle_over; their triangulated patches, as a CAD face's tessellation gives them). The
    time is both fits' CPU seconds (the fit's own budget is CPU time); ``info`` has, per
    target, the distances relative to the target's size, the residual, the steps, and the
    independent check: bar-and-joint first-order flexes of the fitted surface."""
    dense_ok = False

    def setup(self, surface, load, impl):
        from freecad_origami.core.fitting import design_for_fitting
        from freecad_origami.core.targets import cylinder_over, saddle_over
        targets = {"cylinder": cylinder_over(surface).mesh(),
                   "saddle": saddle_over(surface).mesh()}
        return {"surface": surface, "load": load, "targets": targets,
                "design": design_for_fitting(surface)}

    def run(self, ctx):
        from freecad_origami.core.fitting import fit_to_target
        total = 0.0
        fits = {}
        for name, target in ctx["targets"].items():
            t = time.process_time()
            fits[name] = fit_to_target(ctx["design"], target)
            total += time.process_time() - t
        ctx.setdefault("fits", fits)          # info: the first (untraced) run's fits
        return total

    def info(self, ctx):
        from freecad_origami.core.rigidity import first_order_analysis
        out = {}
        for name, r in ctx.get("fits", {}).items():
            rep = first_order_analysis(r.surface)
            out[name] = {"max_distance_rel": r.relative_max_distance,
                         "rms_distance_rel": r.relative_rms_distance,
                         "initial_max_distance_rel": r.initial_max_distance / r.target_size,
                         "target_size": r.target_size, "residual": r.residual,
                         "steps": r.accepted, "cpu_seconds": r.time,
                         "bar_joint_flexes": int(rep.first_order_modes),
                         "success": bool(r.success)}
        return out


class KitNesting(Measure):
    """Issue #18's laser kits, nested (fabrication.kit.make_kit: parts, kerf, true-shape
    nesting with sliding to contact, labels): the folded 4 × 4 Miura's 16 panels in 3 mm
    plywood on 300 × 200 and on 200 × 150 sheets, and the designed snub dodecahedron's net
    in cardstock scaled to fill a 300 × 200 sheet (the load itself is not used). The time is
    the three kits' CPU seconds; ``info`` has each kit's sheets, parts, utilisation (part
    area over sheet area), how high the first sheet is filled (mm) and its own CPU time."""
    dense_ok = False

    def setup(self, surface, load, impl):
        import warnings
        from freecad_origami.core import recipes
        from freecad_origami.core.folding import simulate_folding
        from freecad_origami.core.generators import make_example
        from freecad_origami.fabrication.unfold import unfold
        s = recipes.design_example("miura").surface
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            frames = simulate_folding(s, to_degrees=150.0, frames=12).surfaces()
        x0, y0, x1, y1 = unfold(s).drawing().bounds()
        f = frames[len(frames) // 2]
        miura = f.with_vertices(f.vertices * (200.0 / max(x1 - x0, y1 - y0)))
        return {"kits": {"miura_plywood_300x200": (miura, "plywood", (300, 200), {}),
                         "miura_plywood_200x150": (miura, "plywood", (200, 150), {}),
                         "snub_cardstock_300x200": (make_example("snub-dodecahedron"),
                                                    "cardstock", (300, 200),
                                                    {"fit_sheet": True, "net": True})}}

    def run(self, ctx):
        from freecad_origami.fabrication.kit import make_kit
        total = 0.0
        out = {}
        for name, (surf, material, sheet, kw) in ctx["kits"].items():
            t = time.process_time()
            kit = make_kit(surf, material, sheet, **kw)
            dt = time.process_time() - t
            total += dt
            first = [kit.parts[i].cut_loops[0] for i in kit.sheets[0].parts]
            out[name] = {"sheets": len(kit.sheets), "parts": len(kit.parts),
                         "utilisation": kit.utilisation,
                         "first_sheet_parts": len(first),
                         "first_sheet_top_mm": max(float(L[:, 1].max()) for L in first),
                         "cpu_seconds": dt}
        ctx.setdefault("kits_info", out)
        return total

    def info(self, ctx):
        return ctx.get("kits_info", {})


MEASURES = {
    "initial_solution": InitialSolution(),
    "drag_first": DragFirst(),
    "drag_step": DragStep(),
    "drag_path": DragPath(),
    "mode_count": ModeCount(),
    "analysis": Analysis(),
    "analysis_modes": AnalysisModes(),
    "analysis_cpu": AnalysisCPU(),
    "rigidity": Rigidity(),
    "folding_step": FoldingStep(),
    "thick_panels": ThickPanels(),
    "dxf_export": DxfExport(),
    "fit": Fit(),
    "kit": KitNesting(),
}


# ============================================================================ worker
def worker(measure, load, size, impl, repeats, budget):
    import numpy as np
    import loads as L
    m = MEASURES[measure]
    fam, n = (load.split("@") + [None])[:2]
    n = int(n) if n else (int(size) if size else None)
    surface = L.make(fam, n)
    ctx = m.setup(surface, fam, impl)
    rss0 = _maxrss_mib()
    times = []
    t_all = time.perf_counter()
    for i in range(max(1, repeats)):
        times.append(m.run(ctx))
        if time.perf_counter() - t_all > budget:
            break
    rss1 = _maxrss_mib()
    tm_peak = None
    if float(np.median(times)) <= TRACEMALLOC_MAX_SECONDS:
        tracemalloc.start()
        m.run(ctx)
        tm_peak = tracemalloc.get_traced_memory()[1] / MIB
        tracemalloc.stop()
    info = m.info(ctx)
    rec = {"measure": measure, "load": fam, "vertices": int(surface.n_vertices),
           "foldlines": int(len(surface.foldlines)), "impl": impl,
           "seconds": float(np.median(times)), "min_seconds": float(np.min(times)),
           "first_seconds": float(times[0]), "repeats": len(times),
           "tracemalloc_mib": None if tm_peak is None else round(tm_peak, 2),
           "rss_delta_mib": round(rss1 - rss0, 2), "rss_peak_mib": round(_maxrss_mib(), 2)}
    rec["peak_mib"] = round(max(tm_peak or 0.0, rec["rss_delta_mib"]), 2)
    rec["info"] = info
    print(json.dumps(rec), flush=True)


def run_worker(measure, load, size, impl, repeats, budget, timeout):
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", measure, load,
           str(size or 0), impl, str(repeats), str(budget)]
    t0 = time.perf_counter()
    try:
        env = dict(os.environ, PYTHONWARNINGS="ignore")
        if THREADS:
            env.update({k: str(THREADS) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                                  "MKL_NUM_THREADS")})
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return {"error": f"timeout after {timeout:.0f} s"}, time.perf_counter() - t0
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
    if p.returncode != 0 or not lines:
        err = (p.stderr.strip().splitlines() or ["no output"])[-1]
        return {"error": err[:300]}, time.perf_counter() - t0
    return json.loads(lines[-1]), time.perf_counter() - t0


# ============================================================================ product rows
def _ratios(rec):
    """Top-level ``floor_seconds``/``floor_ratio`` (drag_step: the step against one solve
    with its own cached factor) and ``factor_seconds``/``factor_ratio`` (drag_first: the
    first step against one factorisation of K), from the worker's info."""
    inf = rec.get("info") or {}
    t = rec.get("seconds")
    for key, ratio in (("floor_seconds", "floor_ratio"), ("factor_seconds", "factor_ratio")):
        if t and inf.get(key):
            rec[key] = inf[key]
            rec[ratio] = t / inf[key]


#: measures of the product as users run it (whole commands, default environment; in
#: product.py), run by the driver itself in the full run or with --only
PRODUCT = {"cli_info": product_info, "cli_analyze": product_analyze}


# ============================================================================ driver
def growth_exponent(ns, ts):
    import numpy as np
    pts = [(n, t) for n, t in zip(ns, ts) if t is not None and t > 0]
    if len(pts) < 2:
        return None
    x = np.log([p[0] for p in pts])
    y = np.log([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


def machine_info():
    import numpy
    import scipy
    cpu = platform.processor()
    try:
        for ln in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
            if ln.startswith("Model name"):
                cpu = ln.split(":", 1)[1].strip()
    except OSError:
        pass
    mem = None
    try:
        with open("/proc/meminfo") as f:
            mem = round(int(f.readline().split()[1]) / MIB, 1)
    except OSError:
        pass
    return {"machine": {"cpu": cpu, "cores": os.cpu_count(), "mem_gib": mem,
                        "python": platform.python_version(), "numpy": numpy.__version__,
                        "scipy": scipy.__version__, "platform": platform.platform(),
                        "loadavg_start": list(os.getloadavg()),
                        "blas_threads_per_worker": THREADS or "inherited"}}


def tasks_for(plan, sizes, only, caps=None):
    out = []
    for measure, (fams, extra, dense) in plan.items():
        if only and measure not in only:
            continue
        for fam in fams:
            for n in sizes:
                if caps and n > caps.get(measure, n):
                    continue
                out.append((measure, fam, n, dense))
        for ld in extra:
            out.append((measure, ld, None, dense))
    return out


def fmt(x, unit="", nd=3):
    if x is None:
        return "–"
    if isinstance(x, float):
        if unit == "ms":
            return f"{1e3 * x:.1f}"
        return f"{x:.{nd}g}"
    return str(x)


def table(records, growth):
    head = ("| measure | load | V | seconds | ms | dense s | speed-up | peak MiB | tracemalloc MiB "
            "| ΔRSS MiB | notes |")
    lines = [head, "|" + "---|" * 11]
    for r in records:
        note = r.get("error") or ""
        inf = r.get("info") or {}
        if not note:
            keys = ("classification", "success", "successful", "refactorized", "steps",
                    "first_order_modes", "method_used", "cpu_seconds")
            note = ", ".join(f"{k}={inf[k]}" for k in keys if k in inf)
        if r.get("floor_ratio"):
            note += (f"; floor {1e3 * r['floor_seconds']:.2f} ms (one solve), "
                     f"ratio {r['floor_ratio']:.2f}")
        if inf.get("cpu_floor_ratio"):
            note += f"; CPU ratio {inf['cpu_floor_ratio']:.2f}"
        if r.get("factor_ratio"):
            note += (f"; one factorisation of K {1e3 * r['factor_seconds']:.1f} ms, "
                     f"ratio {r['factor_ratio']:.2f}")
        if "competitor" in r:
            note += (f"; BLAS threads: {r['threads']}, busy competitor: "
                     f"{'yes' if r['competitor'] else 'no'}, runs {r.get('all_seconds')}")
        if r.get("numpy_ratio"):
            note += (f"; bare `import numpy` {r['numpy_seconds']:.3g} s, ratio "
                     f"{r['numpy_ratio']:.2f} (CPU {r['cpu_seconds']:.3g} s against "
                     f"{r['numpy_cpu_seconds']:.3g} s, ratio {r['numpy_cpu_ratio']:.2f})")
        for k in ("dense_note", "pinv_note"):
            if r.get(k):
                note = (note + "; " if note else "") + r[k]
        if r.get("pinv_seconds"):
            note = (note + "; " if note else "") + (f"pinv {r['pinv_seconds']:.3g} s "
                                                    f"({r['pinv_speedup']:.3g}x)")
        if r.get("speedup_estimate"):
            note += f"; est. speed-up {r['speedup_estimate']:.3g}x"
        if r.get("pinv_speedup_estimate"):
            note += f"; est. pinv speed-up {r['pinv_speedup_estimate']:.3g}x"
        lines.append("| " + " | ".join([
            r["measure"], r["load"], str(r.get("vertices", "")), fmt(r.get("seconds")),
            fmt(r.get("seconds"), "ms"), fmt(r.get("dense_seconds")),
            fmt(r.get("speedup"), nd=3), fmt(r.get("peak_mib")), fmt(r.get("tracemalloc_mib")),
            fmt(r.get("rss_delta_mib")), note]) + " |")
    lines.append("")
    lines.append("| measure | load | growth exponent | vertices (fitted points) |")
    lines.append("|---|---|---|---|")
    for g in growth:
        lines.append(f"| {g['measure']} | {g['load']} | {fmt(g['growth_exponent'])} | "
                     f"{g['vertices_range']} ({g.get('points')}) |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="sizes 100 and 300, < 1 minute")
    ap.add_argument("--only", default="", help="comma-separated measures (%s)" %
                    ", ".join(list(MEASURES) + list(PRODUCT)))
    ap.add_argument("--sizes", default="", help="comma-separated vertex counts")
    ap.add_argument("--no-dense", action="store_true", help="skip the dense references")
    ap.add_argument("--no-pinv", action="store_true",
                    help="skip the numpy SVD pseudo-inverse reference of drag_first")
    ap.add_argument("--dense-max-seconds", type=float, default=20.0)
    ap.add_argument("--dense-max-mib", type=float, default=4096.0)
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--timeout", type=float, default=None, help="per worker, seconds")
    ap.add_argument("--output", default="", help="also write the JSON lines to this file")
    ap.add_argument("--markdown", default="", help="write the table (markdown) to this file")
    ap.add_argument("--table", action="store_true", help="print the table to stdout too")
    ap.add_argument("--threads", type=int, default=1,
                    help="BLAS threads per worker (default 1; 0 = inherit the environment)")
    ap.add_argument("--from-jsonl", default="", help="print the table of a saved results file")
    ap.add_argument("--worker", nargs=6, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.from_jsonl:
        objs = [json.loads(ln) for ln in open(a.from_jsonl) if ln.strip()]
        recs = [o for o in objs if "seconds" in o and "measure" in o]
        growth = [o for o in objs if "growth_exponent" in o]
        for g in growth:   # older files: range over the fitted points only
            fit = [r["vertices"] for r in recs if r["measure"] == g["measure"]
                   and r["load"] == g["load"] and r.get("vertices") and r.get("seconds")]
            g["vertices_range"] = [min(fit), max(fit)] if fit else None
            g["points"] = len(fit)
        print(table(recs, growth))
        return 0
    if a.worker:
        measure, load, size, impl, rep, budget = a.worker
        worker(measure, load, int(size) or None, impl, int(rep), float(budget))
        return 0
    global THREADS
    THREADS = a.threads
    only = [s.strip() for s in a.only.split(",") if s.strip()]
    bad = [s for s in only if s not in MEASURES and s not in PRODUCT]
    if bad:
        ap.error(f"unknown measure(s) {bad}; valid: {', '.join(list(MEASURES) + list(PRODUCT))}")
    plan = QUICK_PLAN if a.quick else PLAN
    sizes = tuple(int(s) for s in a.sizes.split(",") if s) or (QUICK_SIZES if a.quick else SIZES)
    timeout = a.timeout or (30.0 if a.quick else 120.0)
    budget = 2.0 if a.quick else 20.0
    out_f = open(a.output, "w") if a.output else None

    def emit(obj):
        s = json.dumps(obj)
        print(s, flush=True)
        if out_f:
            out_f.write(s + "\n")
            out_f.flush()

    emit(machine_info())
    records = []
    dense_hist = {}   # (measure, family) → (vertices, seconds, peak_mib) of the last dense run
    dense_failed = set()
    sparse_failed = set()
    t_start = time.perf_counter()
    caps = None if (a.sizes or a.quick) else SIZE_CAPS
    for measure, load, n, has_dense in tasks_for(plan, sizes, only, caps):
        rep = a.repeats or ((8 if a.quick else 20) if measure in ("drag_step", "drag_path")
                            else (2 if a.quick else 3))
        fam = load.split("@")[0]
        if (measure, fam) in sparse_failed and n is not None:
            rec, wall = {"error": "skipped (timed out or failed at a smaller size)"}, 0.0
        else:
            t_lim = timeout if a.quick or a.timeout else TIMEOUTS.get((measure, fam),
                                                                  TIMEOUTS.get(measure, timeout))
            rec, wall = run_worker(measure, load, n, "sparse", rep, budget, t_lim)
            if "error" in rec and n is not None:
                sparse_failed.add((measure, fam))
        if "error" in rec:
            rec = {"measure": measure, "load": fam,
                   "vertices": n or KNOWN_VERTICES.get(load), "seconds": None,
                   "error": rec["error"]}
        _ratios(rec)
        rec.update({"dense_seconds": None, "speedup": None})
        V = rec.get("vertices") or n or 0
        refs = []
        if has_dense and not a.no_dense and MEASURES[measure].dense_ok and rec["seconds"]:
            refs.append(("dense", "dense"))
            if measure == "drag_first" and not a.no_pinv:
                refs.append(("pinv", "pinv"))
        for impl, pre in refs:
            key = (measure, fam, impl)
            prev = dense_hist.get(key)
            if prev is None and n is None:   # a fixed load: extrapolate from the sweeps
                cands = sorted(v for k2, v in dense_hist.items()
                               if k2[0] == measure and k2[2] == impl and v[0] <= V)
                prev = cands[-1] if cands else None
            est_t = est_m = None
            if prev:
                f = V / prev[0]
                est_t, est_m = prev[1] * f ** 3, prev[2] * f ** 2
            first = [r for r in records if r["measure"] == "drag_first" and r["load"] == fam
                     and r.get("vertices") == rec.get("vertices")]
            if (measure in ("drag_step", "drag_path") and first
                    and first[0].get("dense_seconds") is None):
                rec[pre + "_note"] = (f"{impl} skipped (its setup, the dense first step, was "
                                      f"skipped at this size)")
            elif key in dense_failed:
                rec[pre + "_note"] = f"{impl} skipped (failed at a smaller size)"
            elif est_t is not None and (est_t > a.dense_max_seconds or est_m > a.dense_max_mib):
                rec[pre + "_note"] = (f"{impl} skipped (estimated {est_t:.3g} s, "
                                      f"{est_m:.0f} MiB)")
                rec[pre + "_estimate_seconds"] = est_t
                rec[("speedup" if pre == "dense" else pre + "_speedup") + "_estimate"] = \
                    est_t / rec["seconds"]
            else:
                drep = 3 if measure in ("drag_step", "drag_path") else 1
                d, _ = run_worker(measure, load, n, impl, drep, budget,
                                  min(timeout, 6 * a.dense_max_seconds))
                if "error" in d:
                    rec[pre + "_note"] = f"{impl} failed: " + d["error"]
                    dense_failed.add(key)
                else:
                    rec[pre + "_seconds"] = d["seconds"]
                    rec[pre + "_peak_mib"] = d["peak_mib"]
                    rec["speedup" if pre == "dense" else pre + "_speedup"] = (
                        d["seconds"] / rec["seconds"] if rec["seconds"] else None)
                    dense_hist[key] = (d["vertices"], d["seconds"], max(d["peak_mib"], 1.0))
        rec["wall_seconds"] = round(wall, 2)
        emit(rec)
        records.append(rec)
    for measure in PRODUCT:
        if (only and measure in only) or (not only and not a.quick):
            for rec in PRODUCT[measure](a):
                emit(rec)
                records.append(rec)
    growth = []
    for measure, (fams, _, _) in plan.items():
        if only and measure not in only:
            continue
        for fam in fams:
            rs = [r for r in records if r["measure"] == measure and r["load"] == fam]
            ns = [r.get("vertices") for r in rs]
            ts = [r.get("seconds") for r in rs]
            fit = [v for v, t in zip(ns, ts) if v and t]
            g = {"measure": measure, "load": fam,
                 "growth_exponent": growth_exponent(ns, ts),
                 "vertices_range": [min(fit), max(fit)] if fit else None,
                 "points": len(fit)}
            growth.append(g)
            emit(g)
    emit({"total_seconds": round(time.perf_counter() - t_start, 1),
          "loadavg_end": list(os.getloadavg())})
    tab = table(records, growth)
    print(tab, file=sys.stderr)
    if a.table:
        print(tab)
    if a.markdown:
        Path(a.markdown).write_text(tab + "\n")
    if out_f:
        out_f.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
