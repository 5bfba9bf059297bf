"""The main job (``make demo`` / ``python -m freecad_origami demo``).

Runs the pipeline on every built-in example and every file in the shared data folder and
writes all outputs into one folder, with ``summary.json`` and a short table on stdout.
Each stage that lands in the project adds its step here.
"""
from __future__ import annotations

import json
import os
import time
import traceback
from pathlib import Path

from . import ROOT_DIR
from .errors import OrigamiError

DATA_SUFFIXES = (".fold", ".obj", ".svg")


def shared_dir(explicit=None):
    """The shared data folder: explicit argument, $ORIGAMI_SHARED, or ../shared beside the checkout."""
    for cand in (explicit, os.environ.get("ORIGAMI_SHARED"),
                 os.path.join(os.path.dirname(ROOT_DIR), "shared")):
        if cand and os.path.isdir(cand):
            return Path(cand)
    return None


def external_files(shared=None):
    """Every FOLD/OBJ/SVG file under shared/data/external, sorted."""
    root = shared_dir(shared)
    if root is None:
        return []
    ext = root / "data" / "external"
    return sorted(p for p in ext.rglob("*") if p.suffix.lower() in DATA_SUFFIXES)


def _examples():
    try:
        from .core.generators import EXAMPLES
    except ImportError:
        return {}
    return EXAMPLES


def run_demo(out, shared=None):
    """Run the demo into folder ``out``; returns the process exit status (0 when all went well)."""
    from . import io
    out = Path(out)
    (out / "examples").mkdir(parents=True, exist_ok=True)
    (out / "external").mkdir(parents=True, exist_ok=True)
    rows, failures = [], []

    def record(source, name, fn):
        t0 = time.perf_counter()
        try:
            surface, extra = fn()
            info = surface.topology_summary()
            info.update(extra)
            info["source"] = source
            info["seconds"] = round(time.perf_counter() - t0, 4)
            rows.append(info)
        except (OrigamiError, OSError, ValueError) as exc:  # report, keep going
            failures.append({"source": source, "name": name, "error": str(exc),
                             "trace": traceback.format_exc()})

    for name, make in sorted(_examples().items()):
        def fn(name=name, make=make):
            s = make()
            io.write(s, out / "examples" / f"{name}.fold")
            io.write(s, out / "examples" / f"{name}.obj")
            return s, {"name": name, "outputs": [f"examples/{name}.fold", f"examples/{name}.obj"]}
        record("example", name, fn)

    for path in external_files(shared):
        def fn(path=path):
            s = io.read(path)
            stem = f"{path.parent.name}-{path.stem}"
            io.write(s, out / "external" / f"{stem}.fold")
            io.write(s, out / "external" / f"{stem}.obj")
            return s, {"name": path.name,
                       "outputs": [f"external/{stem}.fold", f"external/{stem}.obj"]}
        record("external", path.name, fn)

    summary = {"outputs": str(out), "surfaces": rows, "failures": failures}
    with open(out / "summary.json", "w") as fh:
        json.dump(summary, fh, indent=1, default=str)

    print(f"freecad-origami demo -> {out}/")
    hdr = f"{'source':<9} {'name':<30} {'kind':<16} {'V':>6} {'panels':>6} {'folds':>6} {'int.V':>6} {'holes':>5}"
    print(hdr)
    print("-" * len(hdr))
    for r in rows:
        print(f"{r['source']:<9} {r['name'][:30]:<30} {r['kind']:<16} {r['vertices']:>6} "
              f"{r['faces']:>6} {r['foldlines']:>6} {r['interior_vertices']:>6} {r['holes']:>5}")
    for f in failures:
        print(f"FAILED {f['source']} {f['name']}: {f['error']}")
    print(f"{len(rows)} surfaces written, {len(failures)} failures; details in {out}/summary.json")
    return 1 if failures else 0
