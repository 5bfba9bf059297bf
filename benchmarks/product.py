"""Benchmark rows of the product as users run it: whole commands in the default environment.

``cli_info`` — start-up, ``python -m freecad_origami info`` on a small file;
``cli_analyze`` — ``analyze BoxPleatPyramid.fold --json``, the default environment (so the
package's own thread policy, :mod:`freecad_origami.threads`) against
``OPENBLAS_NUM_THREADS=1``, quiet and beside one busy process. Used by ``run.py``.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")


def _product_env(threads):
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARS}
    env["PYTHONWARNINGS"] = "ignore"
    if threads != "default":
        env.update({k: str(threads) for k in THREAD_VARS})
    return env


def _time_command(cmd, env, timeout=300):
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout,
                       cwd=str(REPO))
    dt = time.perf_counter() - t
    if p.returncode != 0:
        raise RuntimeError((p.stderr.strip().splitlines() or ["failed"])[-1][:300])
    return dt, p.stdout


def product_analyze(a, repeats=2):
    """``python -m freecad_origami analyze BoxPleatPyramid.fold --json`` as users run it:
    the default environment (the package's own thread policy) against
    OPENBLAS_NUM_THREADS=1, quiet and beside one busy process (``python3 -c "while 1:
    pass"``), the configurations alternating."""
    import numpy as np
    import loads as L
    path = L.fold_path("BoxPleatPyramid")
    base = {"measure": "cli_analyze", "load": "BoxPleatPyramid", "vertices": 2704}
    if path is None:
        return [dict(base, seconds=None, error="BoxPleatPyramid.fold not found")]
    cmd = [sys.executable, "-m", "freecad_origami", "analyze", str(path), "--json"]
    out = []
    for competitor in (False, True):
        busy = (subprocess.Popen([sys.executable, "-c", "while 1: pass"])
                if competitor else None)
        try:
            times = {"default": [], "1": []}
            verdict = {}
            for _ in range(repeats):
                for threads in ("default", "1"):
                    try:
                        dt, so = _time_command(cmd, _product_env(threads))
                    except (RuntimeError, subprocess.TimeoutExpired) as exc:
                        times[threads].append(None)
                        verdict[threads] = f"error: {exc}"
                        continue
                    times[threads].append(round(dt, 3))
                    try:
                        verdict[threads] = json.loads(so).get("classification")
                    except ValueError:
                        verdict[threads] = None
            for threads, ts in times.items():
                ok = [t for t in ts if t is not None]
                out.append(dict(base, threads=threads, competitor=int(competitor),
                                seconds=float(np.median(ok)) if ok else None,
                                all_seconds=ts, loadavg=list(os.getloadavg()),
                                info={"classification": verdict.get(threads)}))
        finally:
            if busy is not None:
                busy.kill()
                busy.wait()
    return out


def _child_cpu():
    import resource
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def product_info(a, repeats=7):
    """Start-up: ``python -m freecad_origami info`` on a small file (the snub dodecahedron
    as FOLD, 60 vertices), default environment, median of 7, each run beside a bare
    ``python -c "import numpy"`` (the floor: reading a surface needs numpy) so that the ratio
    is measured in one run at one load; wall and CPU seconds (the CPU time of a child is what
    the load does not inflate).

    The modules' bytecode is cached in a private folder (``PYTHONPYCACHEPREFIX``) and a
    first, untimed run writes it, as an installed package has it: an environment with
    ``PYTHONDONTWRITEBYTECODE=1`` (this machine's sessions set it) would otherwise make
    every run compile the package's sources, ≈ 40 ms more (``first_seconds`` is that run)."""
    import shutil
    import tempfile
    import numpy as np
    from freecad_origami.core.generators import snub_dodecahedron
    from freecad_origami.io import write
    d = tempfile.mkdtemp(prefix="origami-bench-")
    path = os.path.join(d, "snub.fold")
    write(snub_dodecahedron(), path)
    env = _product_env("default")
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env["PYTHONPYCACHEPREFIX"] = os.path.join(d, "pycache")
    cmds = {"info": [sys.executable, "-m", "freecad_origami", "info", path],
            "numpy": [sys.executable, "-c", "import numpy"]}
    wall = {k: [] for k in cmds}
    cpu = {k: [] for k in cmds}
    try:
        first = round(_time_command(cmds["info"], env)[0], 3)
        for _ in range(repeats):
            for k, cmd in cmds.items():
                c0 = _child_cpu()
                wall[k].append(round(_time_command(cmd, env)[0], 3))
                cpu[k].append(round(_child_cpu() - c0, 3))
    finally:
        shutil.rmtree(d, ignore_errors=True)
    med = {k: float(np.median(v)) for k, v in wall.items()}
    cmed = {k: float(np.median(v)) for k, v in cpu.items()}
    return [{"measure": "cli_info", "load": "snub", "vertices": 60,
             "seconds": med["info"], "all_seconds": wall["info"], "first_seconds": first,
             "cpu_seconds": cmed["info"], "numpy_seconds": med["numpy"],
             "numpy_cpu_seconds": cmed["numpy"],
             "numpy_ratio": med["info"] / med["numpy"] if med["numpy"] else None,
             "numpy_cpu_ratio": cmed["info"] / cmed["numpy"] if cmed["numpy"] else None,
             "threads": "default", "competitor": 0, "loadavg": list(os.getloadavg())}]


