"""Analysis, folding and fabrication measures of ``run.py``: the classification
(``analyze``), the first-order rigidity test, one folding-simulation step, thick panels, the
DXF export, the fit to a target face and the nested laser kits."""
from __future__ import annotations

import math
import os
import time

from measures import Measure, _accepts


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

