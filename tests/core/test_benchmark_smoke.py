"""Smoke test of benchmarks/run.py: the JSON-lines format, not the timings."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
RUN = REPO / "benchmarks" / "run.py"


def _run(*args, timeout=240):
    p = subprocess.run([sys.executable, str(RUN), *args], capture_output=True, text=True,
                       cwd=str(REPO), timeout=timeout)
    assert p.returncode == 0, p.stderr[-2000:]
    lines = [ln for ln in p.stdout.splitlines() if ln.strip()]
    return [json.loads(ln) for ln in lines], p.stderr


@pytest.mark.skipif(not RUN.is_file(), reason="benchmarks/run.py missing")
def test_quick_drag_step_json_lines():
    objs, err = _run("--quick", "--only", "drag_step", "--sizes", "100")
    assert "machine" in objs[0] and objs[0]["machine"]["cores"] >= 1
    recs = [o for o in objs if "seconds" in o and "measure" in o]
    assert len(recs) == 1
    r = recs[0]
    for key in ("measure", "vertices", "seconds", "dense_seconds", "peak_mib"):
        assert key in r, key
    assert r["measure"] == "drag_step" and r["load"] == "miura-folded"
    assert r["vertices"] == 100 and r["foldlines"] == 144   # 9 x 9 Miura-ori
    assert r["seconds"] > 0 and r["repeats"] == 8
    assert r["peak_mib"] >= 0 and r["tracemalloc_mib"] >= 0
    # the measured steps were real, successful drag steps
    assert r["info"]["successful"] == r["info"]["steps"] >= r["repeats"]
    # dense reference ran at this size (or says why not)
    assert r["dense_seconds"] is None or r["dense_seconds"] > 0
    assert r["dense_seconds"] is not None or r.get("dense_note")
    # the floor of a drag step, measured in the same worker: one solve with its factor
    assert r["floor_seconds"] > 0 and r["info"]["max_residual"] <= 1e-10
    assert r["floor_ratio"] == pytest.approx(r["seconds"] / r["floor_seconds"])
    # and in CPU time (time.process_time), step and floor alike
    inf = r["info"]
    assert inf["cpu_seconds"] > 0 and inf["floor_cpu_seconds"] > 0
    assert inf["cpu_floor_ratio"] == pytest.approx(inf["cpu_seconds"] / inf["floor_cpu_seconds"])
    growth = [o for o in objs if "growth_exponent" in o]
    assert [g["measure"] for g in growth] == ["drag_step"]
    assert growth[0]["growth_exponent"] is None            # one size: no fit
    assert "| drag_step | miura-folded | 100 |" in err      # the table on stderr


@pytest.mark.skipif(not RUN.is_file(), reason="benchmarks/run.py missing")
def test_growth_exponent_fit():
    sys.path.insert(0, str(RUN.parent))
    try:
        import run
    finally:
        sys.path.remove(str(RUN.parent))
    ns = [100, 300, 1000, 3000]
    assert run.growth_exponent(ns, [1e-3 * (n / 100) ** 1.25 for n in ns]) == \
        pytest.approx(1.25, abs=1e-9)
    assert run.growth_exponent(ns, [None, None, 1.0, None]) is None


def test_unknown_measure_is_an_error():
    p = subprocess.run([sys.executable, str(RUN), "--only", "nonsense"], capture_output=True,
                       text=True, cwd=str(REPO), timeout=60)
    assert p.returncode != 0 and "unknown measure" in p.stderr


def test_references_are_options_not_patches():
    """The dense reference is the library's documented linear_solver option: the benchmark
    assigns nothing into the library's modules (issue 15, W8)."""
    import re
    src = "".join(p.read_text() for p in sorted(RUN.parent.glob("*.py")))   # run.py's measures too
    assert "install_dense" not in src
    assert not re.search(r"\b(solver|folding|analysis|sparse_spd)\.[A-Za-z_]+\s*=[^=]", src)
    assert 'linear_solver=_linear_solver(ctx["impl"])' in src
