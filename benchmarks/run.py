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

Layout: this file is the driver (plan, workers, ratios, table, command line); the measures
are in ``measures.py`` (their interface), ``drag_measures.py`` (solve and drag) and
``model_measures.py`` (analysis, folding, fabrication); the loads in ``loads.py``, the
product rows in ``product.py``.
"""
from __future__ import annotations

import argparse
import json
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

from drag_measures import (DragFirst, DragPath, DragStep, InitialSolution,  # noqa: E402
                           ModeCount, pinv_solver)  # noqa: F401 (run.pinv_solver)
from model_measures import (Analysis, AnalysisCPU, AnalysisModes, DxfExport,  # noqa: E402
                            Fit, FoldingStep, KitNesting, Rigidity, ThickPanels)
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


def sparse_backend():
    """The sparse SPD back end the library uses ("cholmod" or "superlu"):
    ``sparse_spd.backend()`` where the library has it, otherwise SuperLU (its only back end
    before that function existed)."""
    from freecad_origami.core import sparse_spd
    return getattr(sparse_spd, "backend", lambda: "superlu")()


def _maxrss_mib():
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 1024.0 if sys.platform != "darwin" else r / MIB  # KiB on Linux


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
    rec["sparse_backend"] = sparse_backend()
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
                        "scipy": scipy.__version__, "sparse_backend": sparse_backend(),
                        "platform": platform.platform(),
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


def environment_line(machine):
    """One line above the table: the versions and the sparse back end the run used (older
    results files, without ``sparse_backend``, say so)."""
    return (f"numpy {machine.get('numpy', '?')}, scipy {machine.get('scipy', '?')}, sparse "
            f"back end {machine.get('sparse_backend', 'not recorded')}, BLAS threads per "
            f"worker {machine.get('blas_threads_per_worker', '?')}")


def table(records, growth, machine=None):
    head = ("| measure | load | V | seconds | ms | dense s | speed-up | peak MiB | tracemalloc MiB "
            "| ΔRSS MiB | notes |")
    lines = ([environment_line(machine), ""] if machine else []) + [head, "|" + "---|" * 11]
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
        machine = next((o["machine"] for o in objs if "machine" in o), None)
        print(table(recs, growth, machine))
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

    machine = machine_info()
    emit(machine)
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
    tab = table(records, growth, machine["machine"])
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
