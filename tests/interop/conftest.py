"""The interop tier: the files the demo and `export` write, opened by the programs people use.

Once per session: `python -m freecad_origami demo --out TMP/demo`, a few `design` / `fold` /
`export` commands into TMP/export, then one node run of Origami Simulator's importer over every
SVG and flat FOLD crease pattern and one of tests/interop/js/fold_consumers.cjs (the FOLD library
and Rabbit Ear) over every FOLD file. The tests only read those results.

Consumers: node, the npm packages scripts/setup.sh installs into its cache, and
../shared/tools/origami-simulator. Missing ones skip the tier, or fail it with CI=true.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import interop_support as S

from interop_support import (DEMO_SVG, DEMO_DXF, DEMO_STEP, FLAT_FOLDABLE, LAYER_SOLVED,  # noqa: F401
                              EXPORT_SVG, EXPORT_DXF, EXPORT_STEP)


@pytest.fixture(scope="session")
def consumers():
    why = S.missing_consumers()
    if why:
        if S.CI:
            pytest.fail(f"interop tier: CI=true and a consumer is missing: {why}", pytrace=False)
        pytest.skip(f"interop consumers missing: {why}")
    return S.npm_modules()


@pytest.fixture(scope="session")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("interop")


def _cli(*args, cwd=None, timeout=900):
    p = subprocess.run([sys.executable, "-m", "freecad_origami", *map(str, args)], cwd=cwd or S.ROOT,
                       capture_output=True, text=True, timeout=timeout,
                       env=dict(os.environ, ORIGAMI_SHARED=str(S.SHARED)))
    assert p.returncode == 0, f"freecad_origami {' '.join(map(str, args))} exited {p.returncode}:\n" \
                              f"{(p.stdout + p.stderr)[-3000:]}"
    return p


@pytest.fixture(scope="session")
def outputs(work):
    """TMP/files with demo/ (what `demo` writes) and export/ (what the CLI commands below write).

    ORIGAMI_INTEROP_OUTPUTS=DIR reuses a DIR an earlier session left (for working on the tests;
    ignored with CI=true)."""
    reuse = os.environ.get("ORIGAMI_INTEROP_OUTPUTS")
    if reuse and not S.CI:
        return Path(reuse)
    files = work / "files"   # only what our commands write: the tests glob it
    demo = files / "demo"
    _cli("demo", "--out", demo)
    ex = files / "export"
    ex.mkdir()
    _cli("design", "--example", "miura", "--out", ex / "miura.fold")
    _cli("export", ex / "miura.fold", "--fit", 150, "--svg", ex / "miura.svg",
         "--dxf", ex / "miura-laser.dxf", "--profile", "laser", "--kerf", 0.1)
    _cli("export", ex / "miura.fold", "--fit", 150, "--dxf", ex / "miura-oripa.dxf", "--profile", "oripa")
    _cli("fold", ex / "miura.fold", "--to", 120, "--frames", 6, "--out", ex / "miura-motion.fold")
    p = _cli("export", ex / "miura-motion.fold", "--frame", 3, "--fit", 200, "--thickness", 1.5,
             "--step", ex / "miura-thick.step", "--json")
    (ex / "miura-thick.json").write_text(p.stdout.strip().splitlines()[-1])
    _cli("design", "--example", "curved", "--out", ex / "curved.fold")
    _cli("export", ex / "curved.fold", "--fit", 100, "--svg", ex / "curved.svg",
         "--dxf", ex / "curved-plain.dxf")
    _cli("export", demo / "designs" / "snub-dodecahedron.fold", "--net", "--tabs", "--fit", 200,
         "--svg", ex / "snub-net.svg", "--dxf", ex / "snub-net.dxf", "--profile", "laser")
    return files


def _rel(work, p):
    return str(Path(p).relative_to(work))


@pytest.fixture(scope="session")
def fold_files(outputs):
    return sorted(_rel(outputs, p) for p in outputs.rglob("*.fold"))


@pytest.fixture(scope="session")
def svg_files(outputs):
    return sorted(_rel(outputs, p) for p in outputs.rglob("*.svg"))


def _flat_top(path):
    data = json.loads(Path(path).read_text())
    return S.is_flat(data) and bool(data.get("faces_vertices"))


@pytest.fixture(scope="session")
def cp_fold_files(outputs, fold_files):
    """FOLD files whose top level is a flat crease pattern with faces (what Origami Simulator opens)."""
    return [f for f in fold_files if _flat_top(outputs / f)]


@pytest.fixture(scope="session")
def os_results(consumers, outputs, svg_files, cp_fold_files, work):
    """Origami Simulator's import of every SVG and flat FOLD crease pattern, by relative path."""
    files = svg_files + cp_fold_files
    jobs = [{"file": str(outputs / f), "vertTol": 3} for f in files]
    out = S.run_node(S.OS_TOOLS / "os_import.cjs", jobs, work, "os_import")
    return dict(zip(files, out))


@pytest.fixture(scope="session")
def fold_results(consumers, outputs, fold_files, work):
    """The FOLD library's and Rabbit Ear's facts on every FOLD file, by relative path."""
    jobs = [{"file": str(outputs / f), "layers": f in LAYER_SOLVED, "fold_frames": True}
            for f in fold_files]
    out = S.run_node(S.JS / "fold_consumers.cjs", jobs, work, "fold_consumers")
    res = dict(zip(fold_files, out))
    bad = {f: r["error"] for f, r in res.items() if r.get("error")}
    assert not bad, f"fold_consumers.cjs could not read: {bad}"
    return res
