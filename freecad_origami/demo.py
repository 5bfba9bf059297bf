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

#: longest side (mm) of the demo's cut sheets (crease patterns and the net)
SHEET_MM = 200.0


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


DESIGNS = ("snub-dodecahedron", "tower", "tube", "square-tube", "miura", "curved")


def _pipeline(out, failures):
    """Design → reciprocal figure / tensegrity → analysis → folding → fabrication files."""
    from .core import recipes
    from . import io
    from .io.design_files import write_design
    stages = []

    def stage(kind, name, fn):
        t0 = time.perf_counter()
        try:
            result = fn()
            stages.append({"stage": kind, "name": name, "result": result,
                           "seconds": round(time.perf_counter() - t0, 3)})
            return True
        except Exception as exc:  # a stage failing is reported, the demo goes on
            failures.append({"source": kind, "name": name, "error": f"{type(exc).__name__}: {exc}",
                             "trace": traceback.format_exc()})
            return False

    d_out = out / "designs"
    d_out.mkdir(parents=True, exist_ok=True)
    designs = {}
    for name in DESIGNS + ("snub-dodecahedron-freeform",):
        def fn(name=name):
            if name.endswith("-freeform"):
                d = recipes.freeform_variation(designs["snub-dodecahedron"])
            else:
                d = recipes.design_example(name)
            designs[name] = d
            closed = d.surface.kind == "closed"
            write_design(d, d_out / f"{name}.fold", reciprocal=d_out / f"{name}-reciprocal.obj",
                         tensegrity=(d_out / f"{name}-tensegrity.json") if closed else None)
            sm = d.summary()
            return (f"residual {sm['equilibrium_residual']:.1e}, {sm['first_order_modes']} mode(s), "
                    f"{sm['seconds']:.2f} s")
        stage("design", name, fn)

    # analysis: the designs, judged independently of the solver's own matrices
    try:
        from .core.analysis import analyze
    except ImportError:
        analyze = None
    analysis = {}
    if analyze is not None:
        for name, d in designs.items():
            def fn(name=name, d=d):
                rep = analyze(d.surface).to_dict()
                analysis[name] = rep
                return f"{rep['classification']}, dof {rep['dof']}, {rep['first_order_modes']} first-order mode(s)"
            stage("analyze", name, fn)
        with open(out / "analysis.json", "w") as fh:
            json.dump(analysis, fh, indent=1, default=str)

    # folding: the finitely foldable crease patterns
    m_out = out / "motions"
    m_out.mkdir(exist_ok=True)
    motions = {}
    try:
        from .core.folding import simulate_folding
    except ImportError:
        simulate_folding = None
    if simulate_folding is not None:
        for name in ("miura", "curved"):
            if name not in designs:
                continue
            def fn(name=name):
                s = designs[name].surface
                res = simulate_folding(s, to_degrees=150.0, frames=12)
                if not res.frames:
                    raise RuntimeError(res.message or res.stopped_because)
                motions[name] = res
                # the key frame: the flat pattern with its targets; every frame its own letters
                io.write(cut_sheet_pattern(s, res), m_out / f"{name}-motion.fold",
                         frames=res.surfaces()[1:])
                a = res.to_dict()["driver_angles"]
                return (f"{len(res.frames)} frames to {a[-1]:.0f}°"
                        f"{' (mirror image of the assignment)' if res.mirrored else ''}, "
                        f"stopped: {res.stopped_because}, max residual {max(res.residuals):.1e}")
            stage("fold", name, fn)

    _pictures(out, d_out, designs, motions, stage)
    _fits(out, stage)

    # fabrication: crease patterns (DXF laser/oripa, SVG), a net, thick panels and STEP
    f_out = out / "fabrication"
    f_out.mkdir(exist_ok=True)
    from .fabrication.unfold import as_drawing, drawing_extent, sheet_scale as to_sheet, unfold
    sheet_scale = {}

    def on_sheet(pattern):
        """The pattern's drawing scaled so that its longest side is SHEET_MM millimetres (a
        sheet to cut), and the factor: the pattern is computed once, the drawing scaled."""
        drawing = as_drawing(pattern)
        k = to_sheet(drawing_extent(drawing), fit=SHEET_MM)
        return drawing.scaled(k), k

    for name in ("miura", "curved"):
        if name not in designs:
            continue
        def fn(name=name):
            s = cut_sheet_pattern(designs[name].surface, motions.get(name))
            cp = unfold(s)
            x0, y0, x1, y1 = as_drawing(cp).bounds()
            drawing, k = on_sheet(cp)
            sheet_scale[name] = k
            io.write(drawing, f_out / f"{name}-laser.dxf", profile="laser", kerf=0.0)
            io.write(drawing, f_out / f"{name}-oripa.dxf", profile="oripa")
            io.write(drawing, f_out / f"{name}.svg")
            return (f"crease pattern {x1 - x0:.3g} × {y1 - y0:.3g} → {k * (x1 - x0):.0f} × "
                    f"{k * (y1 - y0):.0f} mm, closure {k * cp.closure_error:.1e} mm: "
                    f"laser/oripa DXF, SVG")
        stage("export", name, fn)
    if "snub-dodecahedron" in designs:
        def fn():
            from .fabrication.nets import net
            n = net(designs["snub-dodecahedron"].surface, tabs=True)
            drawing, _k = on_sheet(n)
            io.write(drawing, f_out / "snub-dodecahedron-net.dxf", profile="laser")
            io.write(drawing, f_out / "snub-dodecahedron-net.svg")
            return (f"net: {n.n_islands} island(s), {n.n_cut_pairs} cut pairs, "
                    f"overlap-free {n.overlap_free}")
        stage("export", "snub-dodecahedron-net", fn)
    if "miura" in motions:
        def fn():
            from .fabrication.thick import thick_panels, interference
            res = motions["miura"]
            # at the cut sheet's scale (millimetres), with the product's default hinge gap
            k = sheet_scale.get("miura", 1.0)
            surfaces = [S.with_vertices(S.vertices * k) for S in res.surfaces()]
            folded = surfaces[len(surfaces) // 2]
            t = 0.02 * folded.scale
            tp = thick_panels(folded, t, frames=surfaces, hinge_gap=None)
            msg = (f"{len(tp.solids)} solids, {t:.2g} mm per side, hinge gap "
                   f"{tp.params['hinge_gap']:.2g} mm, volume {tp.total_volume:.4g} mm³")
            rep = interference(surfaces[::3],
                               lambda S: thick_panels(S, t, frames=surfaces, hinge_gap=None))
            msg += f", worst clearance {rep.min_clearance:.2g} over {len(surfaces[::3])} states"
            import importlib.util
            if importlib.util.find_spec("cadquery") is not None:
                io.write(tp, f_out / "miura-thick.step")
                msg += ", STEP written"
            else:
                msg += ", STEP skipped (cadquery not installed: pip install '.[step]')"
            return msg
        stage("thick", "miura", fn)
    # a FreeCAD document made through the workbench's document objects (headless freecadcmd)
    import shutil
    import subprocess
    fc = shutil.which("freecadcmd")
    script = os.path.join(ROOT_DIR, "scripts", "demo_freecad.py")
    if fc and os.path.exists(script):
        def fn():
            env = dict(os.environ, ORIGAMI_ROOT=ROOT_DIR, ORIGAMI_DEMO_OUT=str(out.resolve()))
            p = subprocess.run([fc, script], capture_output=True, text=True, env=env,
                               timeout=600)
            text = p.stdout + p.stderr
            line = next((l for l in text.splitlines() if l.startswith("ORIGAMI_DEMO ")), None)
            if "Traceback" in text or line is None:
                raise RuntimeError("freecadcmd failed:\n" + text[-2000:])
            info = json.loads(line[len("ORIGAMI_DEMO "):])
            if "error" in info or info.get("invalid"):
                raise RuntimeError(f"FreeCAD document: {info}")
            return (f"origami-demo.FCStd: {len(info['objects'])} objects, design residual "
                    f"{info['design_residual']:.1e}, {info['thick_solids']} thick-panel solids")
        stage("freecad", "document", fn)
    return stages


def _pictures(out, d_out, designs, motions, stage):
    """The parametric patterns as FOLD files, one PNG per design and pattern (with the
    reciprocal figure beside a design) and one GIF per motion, in ``patterns/`` and
    ``pictures/``."""
    try:
        from .io import render
    except ImportError:
        return
    from . import io
    from .core.patterns import PATTERNS, make_pattern
    p_out, pic = out / "patterns", out / "pictures"
    p_out.mkdir(exist_ok=True)
    pic.mkdir(exist_ok=True)
    for kind in PATTERNS:
        def fn(kind=kind):
            s = make_pattern(kind)
            io.write(s, p_out / f"{kind}.fold")
            render.render_surface(s, pic / f"pattern-{kind}.png", title=PATTERNS[kind].title)
            return f"{s.n_vertices} vertices, {PATTERNS[kind].claim().sentence().split(' — ')[0]}"
        stage("pattern", kind, fn)
    for name in designs:
        def fn(name=name):
            render.render_file(d_out / f"{name}.fold", pic / f"{name}.png", title=name)
            return f"pictures/{name}.png"
        stage("picture", name, fn)
    for name, res in motions.items():
        def fn(name=name, res=res):
            s = designs[name].surface
            render.motion_gif(s, res.frames, pic / f"{name}-motion.gif", title=f"{name} folding",
                              angles=[a[res.driver] for a in res.fold_angles])
            return f"pictures/{name}-motion.gif, {len(res.frames)} frames"
        stage("picture", f"{name}-motion", fn)


#: the fit of issue #17: the folded 10 × 10 Miura-ori and the patches it is fitted to
FIT_PATTERN = {"rows": 10, "columns": 10, "fold": 0.5}


def _fits(out, stage):
    """The folded 10 × 10 Miura-ori fitted to a cylinder patch and to a saddle (the fit of
    ``design --from F.fold --target FACE``, here on the patches' triangle meshes): the fitted
    design as FOLD in ``fits/`` (with the fit's distances in its summary) and a PNG with the
    target drawn faintly behind the sheet in ``pictures/``."""
    from .core.fitting import design_for_fitting, fit_to_target, fitted_design
    from .core.patterns import make_pattern
    from .core.targets import cylinder_over, saddle_over
    from .io.design_files import write_design
    try:
        from .io import render
    except ImportError:
        render = None
    f_out, pic = out / "fits", out / "pictures"
    f_out.mkdir(exist_ok=True)
    pic.mkdir(exist_ok=True)
    surface = make_pattern("miura", **FIT_PATTERN)
    design = {}
    for name, over in (("cylinder", cylinder_over), ("saddle", saddle_over)):
        def fn(name=name, over=over):
            if "design" not in design:
                design["design"] = design_for_fitting(surface, name="miura-10x10")
            d = design["design"]
            target = over(surface).mesh()
            fit = fit_to_target(d, target)
            if not fit.success:
                raise RuntimeError(fit.message)
            fitted = fitted_design(d, fit)
            write_design(fitted, f_out / f"miura-on-{name}.fold", fit=fit)
            if render is not None:
                render.render_surface(fitted.surface, pic / f"fit-miura-on-{name}.png",
                                      target=(target.vertices, target.triangles),
                                      title=f"10 × 10 Miura-ori fitted to a {name}")
            short = "" if fit.reached_tol else f" (stopped short: {'; '.join(fit.warnings)})"
            return (f"max distance {fit.relative_max_distance:.2%} of the {name}'s size, "
                    f"RMS {fit.relative_rms_distance:.2%}, residual {fit.residual:.1e}, "
                    f"{fit.accepted} steps, {fit.time:.1f} CPU s{short}")
        stage("fit", f"miura-on-{name}", fn)


def cut_sheet_pattern(surface, motion=None):
    """The flat design with the targets its crease pattern carries (FOLD, SVG, DXF): ±180°
    where it folds flat (Kawasaki and Maekawa), else the angles of the motion's last state
    (the design's target state)."""
    import numpy as np
    from .io.fold import meaningful_edge_data
    a, ang = meaningful_edge_data(surface)
    if motion is not None and motion.fold_angles:
        last = np.asarray(motion.fold_angles[-1], float)
        gap = np.isin(a, ("M", "V")) & ~np.isfinite(ang)
        ang = np.where(gap, last, ang)
    return surface.with_edge_data(a, ang)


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

    stages = _pipeline(out, failures)

    summary = {"outputs": str(out), "surfaces": rows, "stages": stages, "failures": failures}
    with open(out / "summary.json", "w") as fh:
        json.dump(summary, fh, indent=1, default=str)

    print(f"freecad-origami demo -> {out}/")
    hdr = f"{'source':<9} {'name':<30} {'kind':<16} {'V':>6} {'panels':>6} {'folds':>6} {'int.V':>6} {'holes':>5}"
    print(hdr)
    print("-" * len(hdr))
    for r in rows:
        print(f"{r['source']:<9} {r['name'][:30]:<30} {r['kind']:<16} {r['vertices']:>6} "
              f"{r['faces']:>6} {r['foldlines']:>6} {r['interior_vertices']:>6} {r['holes']:>5}")
    print()
    for st in stages:
        print(f"{st['stage']:<9} {st['name']:<30} {st['result']}")
    for f in failures:
        print(f"FAILED {f['source']} {f['name']}: {f['error']}")
    print(f"{len(rows)} surfaces written, {len(failures)} failures; details in {out}/summary.json")
    return 1 if failures else 0
