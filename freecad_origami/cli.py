"""Command line: ``python -m freecad_origami <command> …`` (also the ``freecad-origami`` script).

Commands
--------
info FILE [--json] [--frame K]             topology of a FOLD, OBJ or SVG file
convert IN OUT [--frame K]                 FOLD/OBJ/SVG in, FOLD/OBJ out
design (--example NAME | --from FILE) --out OUT.fold [--reciprocal R.obj] [--tensegrity T.json]
       [--target FACE.step [--target-face N]]
                                           a first-order flexible form (paper §3), optionally
                                           fitted to a CAD face
analyze FILE [--json] [--snap] [--max-seconds S]  modes, self-stresses, classification
fold FILE --to DEG --frames N [--out OUT.fold] [--gif M.gif] [--snap]  rigid folding, GIF
pattern KIND [--PARAM VALUE …] --out F.fold    a parametric pattern; pattern --list: the kinds
render FILE --out PIC.png                  a picture with M/V colours (+ reciprocal figure)
       [--target FACE.step [--target-face N]]
export FILE [--dxf D] [--svg S] [--step P] [--fit MM] [--thickness T] …  crease patterns, solids
demo [--out DIR]                           the main job: every built-in example and shared file

Every error the package raises on purpose (:class:`~freecad_origami.errors.OrigamiError`) is
printed as one line ``error: …`` and gives exit status 2; nothing is left half-written.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import sys
import warnings

from .cli_words import (EXIT_BROKEN_PIPE, _dump, broken_pipe, cli_words, exact_hint,
                        fold_hint, modes_note, refuse_null_fold)
# the export family (crease patterns, solids, kits), re-exported: every name stays importable
from .cli_export import (MAX_DASHES, _check_export_options, _check_export_values,  # noqa: F401
                         _cmd_export, _cmd_materials, _export_kit, _export_scale,
                         _export_step, _flat_pattern, _fold_range_hint, _kit_text,
                         _validate_kit_args)
from .errors import OrigamiError, OrigamiWarning, SolverError

#: exit status of ``analyze`` when the classification is undetermined (a bounded search or the
#: time limit gave up); 2 stays for bad input
EXIT_UNDETERMINED = 3


def _cmd_info(args):
    from . import io
    surface = io.read(args.file, frame=args.frame, snap=args.snap)
    info = surface.topology_summary()
    info["file"] = args.file
    if args.json:
        print(json.dumps(info))
    else:
        for k, v in info.items():
            print(f"{k:>22}: {v}")
    return 0


def _cmd_convert(args):
    from . import io
    from .io.registry import path_and_extension
    out, ext = path_and_extension(args.output)
    if ext not in io.WRITE_EXTENSIONS:        # convert writes surface files only
        raise OrigamiError(f"{out}: cannot write {ext or 'files without an extension'!r}; "
                           f"writable: {', '.join(io.WRITE_EXTENSIONS)} (crease-pattern "
                           f"SVG/DXF: use export)")
    from .io.fold_write import letter_rewrites
    surface = io.read(args.input, frame=args.frame, snap=args.snap)
    io.write(surface, args.output)
    print(f"wrote {args.output} ({surface.n_vertices} vertices, {surface.n_panels} panels)")
    n, why = letter_rewrites(surface)        # the writers' letters are the geometry's
    if n:
        print(f"warning: {why}")
    return 0


def _cmd_design(args):
    from . import io
    from .core import recipes
    from .io.design_files import write_design
    options = {}
    if args.flat:
        options["flat"] = True
    if args.developable:
        options["developable"] = None if args.developable == "none" else "all"
    if args.flat_foldable:
        options["flat_foldable"] = None if args.flat_foldable == "none" else "all"
    if args.target is not None or args.target_face is not None:
        return _design_fitted(args, options)
    if args.example:
        if options:
            from .core.generators import make_example
            d = recipes.design_surface(make_example(args.example), name=args.example,
                                       preset=args.example, options=options)
        else:
            d = recipes.design_example(args.example)
    else:
        src = io.read(args.source, frame=args.frame, snap=args.snap)
        d = recipes.design_surface(src, options=options or None)
    summary = write_design(d, args.out, reciprocal=args.reciprocal,
                           tensegrity=args.tensegrity)
    summary["out"] = args.out
    if args.json:
        _dump(summary)
    else:
        print(f"designed {summary['name']}: Eq. 11/10 residual {summary['equilibrium_residual']:.2e}, "
              f"{summary['first_order_modes']} first-order mode(s), "
              f"{summary['iterations']} iterations in {summary['seconds']:.2f} s -> {args.out}")
    return 0


def _design_fitted(args, options):
    """``design … --target FACE.step``: fit the (folded) design to a CAD face (issue #17)."""
    from . import io
    from .core import recipes
    from .core.fitting import design_for_fitting, fit_to_target, fitted_design
    from .io.design_files import write_design
    from .io.target import read_target
    if args.target is None:
        raise OrigamiError("--target-face needs --target FACE.step")
    if options:
        raise OrigamiError("--target keeps the design's own constraints (a folded "
                           "quadrivalent mesh: Eq. 11, planarity, developability, "
                           "flat-foldability); --flat/--developable/--flat-foldable do not "
                           "apply")
    from .errors import FlatFitError
    target = read_target(args.target, face=args.target_face)     # bad target: nothing done
    try:
        if args.example:
            design = recipes.design_example(args.example)
        else:
            src = io.read(args.source, frame=args.frame, snap=args.snap)
            design = design_for_fitting(src)
        fit = fit_to_target(design, target)
    except FlatFitError as exc:              # the library's words, the commands that fold
        raise FlatFitError(f"{exc.problem}; fold it first (`pattern KIND --fold F`, or "
                           f"`fold FILE --to DEG --out F.fold` and `--frame K` of a folded "
                           f"frame)", problem=exc.problem) from None
    if not fit.success:
        raise SolverError(f"fitting to {args.target}: {fit.message}")
    summary = write_design(fitted_design(design, fit), args.out, reciprocal=args.reciprocal,
                           tensegrity=args.tensegrity, fit=fit)
    summary["out"] = args.out
    if args.json:
        _dump(summary)
    else:
        for w in fit.warnings:
            print(f"warning: {w}", file=sys.stderr)
        print(f"fitted {summary['name']} to {target.name} ({fit.points}): max distance "
              f"{fit.max_distance:.4g} ({fit.relative_max_distance:.3%} of the target's size "
              f"{fit.target_size:.4g}), RMS {fit.rms_distance:.4g}, constraint residual "
              f"{fit.residual:.2e}, {summary['first_order_modes']} first-order mode(s), "
              f"rigidly moved {fit.alignment_distance:.4g} and turned "
              f"{fit.alignment_rotation:.3g}°, design/target size {fit.size_ratio:.3g}, "
              f"{fit.accepted} drag steps in {fit.time:.2f} s -> {args.out}")
    return 0


def _cmd_analyze(args):
    from . import io
    from .core.analysis import INPUT_CHECK, analyze_file_report
    from .core.patterns import claim_verdict, pattern_info
    from .errors import AnalysisGaveUp
    surface = io.read(args.file, frame=args.frame, snap=args.snap)
    try:
        rep = exact_hint(analyze_file_report(surface, max_seconds=args.max_seconds), args.file)
    except AnalysisGaveUp as exc:
        # not bad input: the analysis decided nothing within its time limit; --json still
        # gets its record, so a script reading stdout sees the verdict
        if args.json:
            _dump({"file": args.file, "classification": "undetermined", "success": False,
                   "undetermined_step": exc.step, "message": str(exc),
                   "max_seconds": args.max_seconds})
        print(f"undetermined: {args.file}: {exc}", file=sys.stderr)
        return EXIT_UNDETERMINED
    # the report carries the analysis' warnings (printed below, or in the JSON) and its
    # reason: main does not repeat them on stderr
    args.reported.update(str(w) for w in rep.get("warnings") or [])
    args.reported.update(str(rep[k]) for k in ("reason", "message") if rep.get(k))
    rep["file"] = args.file
    record = pattern_info(surface)
    if record is not None:                   # a pattern file: its claim beside the verdict
        agrees, text = claim_verdict(record, rep.get("classification"), rep.get("dof", 0),
                                     flat=bool(rep.get("flat")))
        rep["pattern"] = {"kind": record.get("kind"), "parameters": record.get("parameters"),
                          "claim": record.get("claim"), "claim_text": text,
                          "claim_agrees": agrees}
    if args.json:
        _dump(rep)
    else:
        for k in ("classification", "dof", "first_order_modes", "self_stresses", "flat"):
            if k in rep:
                print(f"{k:>18}: {rep[k]}{modes_note(rep) if k == 'first_order_modes' else ''}")
        if "pattern" in rep:
            p = rep["pattern"]
            word = {True: "agrees with the verdict", False: "DISAGREES with the verdict",
                    None: ("not decided (the verdict is undetermined)"
                           if rep.get("classification") == "undetermined" else
                           "not decided here: the claim is about the letters of a flat "
                           "pattern, which this analysis does not read (fold shows the "
                           "motion)")}[p["claim_agrees"]]
            print(f"{'claim':>18}: {p['claim_text']}")
            print(f"{'claim check':>18}: {word}")
        print(f"{'reason':>18}: {rep.get('reason', '')}")
        tols = rep.get("tolerances") or {}
        print(f"{'tolerances':>18}: " + ", ".join(
            f"{k} {v:.3g}" for k, v in tols.items() if isinstance(v, (int, float))))
        for w in rep.get("warnings") or []:
            print(f"warning: {w}")
    if not rep.get("success", True):
        why = rep.get('message') or rep.get('reason')
        if rep.get("classification") == "undetermined" and \
                rep.get("undetermined_step") != INPUT_CHECK:
            print(f"undetermined: {args.file}: {why}", file=sys.stderr)
            return EXIT_UNDETERMINED
        raise OrigamiError(f"analyze: {args.file}: {why}")
    return 0


def _cmd_fold(args):
    from . import io
    from .io import fold as fold_io
    from .core.folding import simulate_folding
    if not (args.out or args.gif):
        raise OrigamiError("fold: the following arguments are required: --out FILE.fold "
                          "(or --gif FILE.gif, or both)")
    surface = io.read(args.file, frame=args.frame, snap=args.snap)
    refuse_null_fold(surface, args)
    res = simulate_folding(surface, to_degrees=args.to, frames=args.frames)
    # the simulation's own warnings and its stop are shown below (or named by the error):
    # main shows every other warning raised meanwhile, once
    args.reported.update(str(t) for t in [*res.warnings, res.message] if t)
    res.warnings = [cli_words(w) for w in res.warnings]
    res.message = cli_words(res.message)
    if len(res.frames) <= 1:
        # not one step away from the start: a rigid input (or one that cannot start) is an
        # error, not a one-frame "motion"
        raise SolverError(f"fold: {args.file} does not fold: no motion from its start state "
                          f"({res.message or res.stopped_because}){fold_hint(args)}")
    if not res.success and not args.partial:
        # stopped part-way: the motion asked for was not computed, so nothing is written
        a = res.to_dict().get("driver_angles") or []
        where = f" at driver angle {a[-1]:.6g}°" if a else ""
        raise SolverError(f"fold: {args.file}: the motion stopped{where} after "
                          f"{len(res.frames)} frames ({res.stopped_because}: {res.message}); "
                          f"nothing written (--partial writes the frames computed so far)")
    if args.out:
        fold_io.write_fold(surface.with_vertices(res.frames[0]), args.out,
                           frames=res.surfaces()[1:],
                           extra={"file_origami:folding": res.to_dict()})
    if args.gif:
        _write_motion_gif(surface, res, args.gif)
    info = res.to_dict()
    info["out"] = args.out
    info["gif"] = args.gif
    if args.json:
        _dump(info)
    else:
        a = info["driver_angles"]
        print(f"folded {len(res.frames)} frames, driver {a[0]:.1f}° -> {a[-1]:.1f}°, "
              f"stopped: {res.stopped_because}; max residual {info['max_residual']:.2e} -> "
              f"{', '.join(p for p in (args.out, args.gif) if p)}")
        if res.stopped_because == "flat":
            print(f"note: {res.message}")
        for w in res.warnings:
            print(f"warning: {w}")
        if not res.success and res.message not in res.warnings:
            print(f"warning: the motion stopped before its target: {res.message}")
    return 0


def _cmd_check(args):
    from .io.check import main_check
    return main_check(args.file, as_json=args.json)


def _cmd_demo(args):
    from .demo import run_demo
    return run_demo(args.out, shared=args.shared)


SNAP_HELP = ("SVG: make nearly flat-foldable vertices exactly flat-foldable (drawings carry "
             "few digits)")
#: help texts shared by several commands
FRAME_HELP = "FOLD frame index to read (0 = top level; default 0)"
JSON_HELP = "print one JSON object on stdout instead of the text"
SURFACE_HELP = "the surface file (FOLD, OBJ or SVG crease pattern)"


# ------------------------------------------------------------- argument validation
#: most frames ``fold`` writes (each holds every vertex)
MAX_FRAMES = 10_000


class _Parser(argparse.ArgumentParser):
    """argparse with its errors as one line ``error: …`` and exit status 2."""

    def error(self, message):
        self.exit(2, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


def _number_check(name, value, *, positive=False, nonnegative=False, lo=None, hi=None):
    import math
    if value is None:
        return
    g = (lambda v: str(v)) if isinstance(value, int) else (lambda v: f"{v:g}")
    if not math.isfinite(value):
        raise OrigamiError(f"{name} must be a finite number, got {value}")
    if positive and not value > 0:
        raise OrigamiError(f"{name} must be positive, got {g(value)}")
    if nonnegative and value < 0:
        raise OrigamiError(f"{name} must be 0 or more, got {g(value)}")
    if lo is not None and value < lo or hi is not None and value > hi:
        if lo is None:
            raise OrigamiError(f"{name} must be at most {g(hi)}, got {g(value)}")
        raise OrigamiError(f"{name} must be between {g(lo)} and {g(hi)}, got {g(value)}")


#: per command: (option, attribute, check keywords)
_NUMBERS = {
    "analyze": [("--max-seconds", "max_seconds", {"positive": True})],
    "fold": [("--to", "to", {"lo": -180.0, "hi": 180.0}),
             ("--frames", "frames", {"lo": 1, "hi": MAX_FRAMES})],
    "export": [("--kerf", "kerf", {"nonnegative": True}),
               ("--scale", "scale", {"positive": True}),
               ("--fit", "fit", {"positive": True}),
               ("--thickness", "thickness", {"positive": True}),
               ("--rho-max", "rho_max", {"positive": True, "hi": 180.0}),
               ("--hinge-gap", "hinge_gap", {"nonnegative": True})],
}
#: per command: (option label, attribute, allowed extensions or None) of every output
_OUTPUTS = {
    "convert": [("output", "output", None)],
    "design": [("--out", "out", (".fold",)), ("--reciprocal", "reciprocal", (".obj",)),
               ("--tensegrity", "tensegrity", (".json", ".csv"))],
    "fold": [("--out", "out", (".fold",)), ("--gif", "gif", (".gif",))],
    "export": [("--dxf", "dxf", (".dxf",)), ("--svg", "svg", (".svg",)),
               ("--step", "step", (".step", ".stp"))],
}
_INPUTS = {"info": "file", "convert": "input", "design": "source", "analyze": "file",
           "fold": "file", "export": "file"}


def _validate_args(args):
    """Refuse bad values and output paths before any work is done (one clear error)."""
    import os
    cmd = args.command
    if getattr(args, "frame", None) is not None and args.frame < 0:
        raise OrigamiError(f"--frame must be 0 or more, got {args.frame}")
    for opt, attr, kw in _NUMBERS.get(cmd, ()):
        _number_check(opt, getattr(args, attr, None), **kw)
    if cmd == "export":
        if args.fit is not None and args.scale is not None:
            raise OrigamiError("export: give --scale or --fit, not both (a scale or a sheet "
                               "size)")
        _validate_kit_args(args)
    src = getattr(args, _INPUTS.get(cmd, ""), None)
    seen = {}
    for label, attr, exts in _OUTPUTS.get(cmd, ()):
        out = getattr(args, attr, None)
        if out is None:
            continue
        if not out:
            raise OrigamiError(f"{label}: the output file name is empty")
        if exts and not out.lower().endswith(exts):
            raise OrigamiError(f"{label} {out}: the file name must end with "
                               f"{' or '.join(exts)}")
        real = os.path.realpath(out)
        if src and os.path.exists(src) and os.path.exists(out) and os.path.samefile(src, out) \
                or src and real == os.path.realpath(src):
            raise OrigamiError(f"{label} {out}: is the input file; write to another file")
        if real in seen:
            raise OrigamiError(f"{label} {out}: the same file is also given as {seen[real]}")
        seen[real] = label
        folder = os.path.dirname(os.path.abspath(out))
        if not os.path.isdir(folder):
            raise OrigamiError(f"{label} {out}: the folder {folder} does not exist")
        if os.path.isdir(out):
            raise OrigamiError(f"{label} {out}: is a folder, not a file")


def build_parser(pattern_parameters=True):
    """The argument parser. ``pattern_parameters=False`` leaves out the ``pattern`` command's
    parameter options (``--rows``, ``--angle``, …), which need the pattern catalogue
    (:mod:`.core.patterns` and the examples, a sixth of the start-up of ``info``): ``main``
    builds them only when the command line may be a ``pattern`` command."""
    p = _Parser(
        prog="freecad-origami",
        description="Design flexible origami with reciprocal figures (Tachi's method).")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("info", help="print the topology of a surface file")
    s.add_argument("file", help=SURFACE_HELP)
    s.add_argument("--json", action="store_true", help=JSON_HELP)
    s.add_argument("--frame", type=int, default=None, help=FRAME_HELP)
    s.add_argument("--snap", action="store_true", help=SNAP_HELP)
    s.set_defaults(func=_cmd_info)

    s = sub.add_parser("convert", help="convert between FOLD, OBJ and SVG (SVG read only)")
    s.add_argument("input", help="the surface file to read (FOLD, OBJ or SVG)")
    s.add_argument("output", help="the file to write (.fold or .obj)")
    s.add_argument("--frame", type=int, default=None, help=FRAME_HELP)
    s.add_argument("--snap", action="store_true", help=SNAP_HELP)
    s.set_defaults(func=_cmd_convert)

    s = sub.add_parser("design", help="design a first-order flexible form (paper §3), or fit "
                       "one to a CAD face (--target)",
                       description="Design a first-order flexible form of an example or a "
                       "file (Tachi, Eq. 11; --flat: Eq. 10), or fit the folded design to the "
                       "face(s) of a STEP/BREP file with --target.")
    g = s.add_mutually_exclusive_group(required=True)
    g.add_argument("--example", help="a built-in example (snub-dodecahedron, tower, tube, miura, curved, …)")
    g.add_argument("--from", dest="source", help="a surface file (FOLD/OBJ/SVG) with its assignments")
    s.add_argument("--out", required=True, help="the designed surface as FOLD")
    s.add_argument("--frame", type=int, default=None, help=FRAME_HELP)
    s.add_argument("--snap", action="store_true", help=SNAP_HELP)
    s.add_argument("--flat", action="store_true", help="keep it flat: use Eq. 10 (second order)")
    s.add_argument("--developable", choices=["all", "none"], default=None,
                   help="keep every interior vertex developable (its sector angles sum to "
                        "360°), or none (default: the example's or file's own choice)")
    s.add_argument("--flat-foldable", dest="flat_foldable", choices=["all", "none"], default=None,
                   help="keep every interior vertex flat-foldable (Kawasaki), or none "
                        "(default: the example's or file's own choice)")
    s.add_argument("--reciprocal", help="write the reciprocal figure as OBJ line segments")
    s.add_argument("--tensegrity", help="write the cable/strut members and forces (.json or .csv)")
    s.add_argument("--target", default=None,
                   help="fit the folded design to the face(s) of a STEP or BREP file, keeping "
                        "its constraints (prints the distances and the residual)")
    s.add_argument("--target-face", dest="target_face", type=int, default=None, metavar="N",
                   help="with --target: only face N (0-based) of the file")
    s.add_argument("--json", action="store_true", help=JSON_HELP)
    s.set_defaults(func=_cmd_design)

    s = sub.add_parser(
        "analyze", help="first-order modes, self-stresses and classification",
        description="Classify the flexibility of FILE: rigid, infinitesimal or finite.",
        epilog="exit status: 0 when a classification is given; 3 when it is undetermined "
               "(a bounded search or the time limit gave up: the message names the step and "
               "why); 2 for bad input (unreadable file, a panel that is not planar, a "
               "zero-length foldline) with one 'error:' line.")
    s.add_argument("file", help=SURFACE_HELP)
    s.add_argument("--frame", type=int, default=None, help=FRAME_HELP)
    s.add_argument("--snap", action="store_true", help=SNAP_HELP)
    s.add_argument("--max-seconds", dest="max_seconds", type=float, default=60.0,
                   help="time limit: past it the analysis stops and names the step it gave "
                        "up on (default 60; the searches are bounded by their own budgets)")
    s.add_argument("--json", action="store_true", help=JSON_HELP)
    s.set_defaults(func=_cmd_analyze)

    s = sub.add_parser("fold", help="simulate rigid folding; frames written as FOLD file_frames")
    s.add_argument("file", help=SURFACE_HELP)
    s.add_argument("--to", type=float, default=None, help="target fold angle of the driving crease (degrees)")
    s.add_argument("--frames", type=int, default=20,
                   help="number of frames of the motion written (default 20)")
    s.add_argument("--out", help="the motion as FOLD file_frames")
    s.add_argument("--gif", help="the motion as an animated GIF")
    s.add_argument("--snap", action="store_true", help=SNAP_HELP)
    s.add_argument("--partial", action="store_true",
                   help="when the motion stops before the target (bifurcation, "
                        "interpenetration, corrector failure), write the frames computed so "
                        "far instead of failing (the stop is printed as a warning)")
    s.add_argument("--frame", type=int, default=None, help=FRAME_HELP)
    s.add_argument("--json", action="store_true", help=JSON_HELP)
    s.set_defaults(func=_cmd_fold)

    s = sub.add_parser("export", help="crease-pattern DXF/SVG, thick-panel STEP and laser-cut "
                       "kits (--kit)",
                       description="Write the flat crease pattern (or net) of FILE as DXF/SVG, "
                       "its thick panels as STEP, or a laser-cut kit (--kit DIR: sheets, cut "
                       "list, overview, assembly steps) in a --material on --sheet.")
    s.add_argument("file", help=SURFACE_HELP)
    s.add_argument("--frame", type=int, default=None, help=FRAME_HELP)
    s.add_argument("--dxf", metavar="FILE",
                   help="the flat crease pattern (or net) as DXF, in mm after --fit/--scale")
    s.add_argument("--svg", metavar="FILE",
                   help="the flat crease pattern (or net) as SVG, in mm after --fit/--scale")
    s.add_argument("--step", help="STEP of thick panels (cadquery: pip install '.[step]')")
    s.add_argument("--profile", choices=["plain", "laser", "oripa"], default=None,
                   help="the --dxf line style (default plain)")
    s.add_argument("--kerf", type=float, default=0.0, metavar="MM",
                   help="laser cut width in mm after --fit/--scale: the --profile laser DXF "
                        "outlines and the --step panels are offset by half of it (default 0; "
                        "a --kit takes its --material's)")
    s.add_argument("--scale", type=float, default=None,
                   help="multiply the model by this factor first (output units are mm; "
                        "thickness, kerf and hinge gap are given in output units)")
    s.add_argument("--fit", type=float, default=None, metavar="MM",
                   help="scale so that the longest side of the flat pattern is MM")
    s.add_argument("--net", action="store_true", help="a net (cut edges) for non-developable surfaces")
    s.add_argument("--tabs", action="store_true", help="glue tabs on the net's cut edges")
    s.add_argument("--thickness", type=float, default=None,
                   help="--step panel thickness per side (default 1)")
    s.add_argument("--method", choices=["tapered", "offset"], default=None,
                   help="how the --step panels are thickened (default tapered)")
    s.add_argument("--side", choices=["top", "bottom"], default=None,
                   help="where the material is: the panels' normal side (top) or the other "
                        "(bottom); default: both sides (tapered) or, per panel, away from "
                        "its folds (offset)")
    s.add_argument("--rho-max", dest="rho_max", type=float, default=None,
                   help="largest fold angle (degrees) the panels must allow (with --kit: "
                        "the fold every crease of the kit is made for)")
    s.add_argument("--hinge-gap", dest="hinge_gap", type=float, default=None,
                   help="clear gap at each crease, mm (default 5 %% of the thickness)")
    s.add_argument("--allow-overlap", dest="allow_overlap", action="store_true",
                   help="write the STEP even when panels touch or overlap (e.g. folded "
                        "flat onto each other; a warning names the first pair)")
    s.add_argument("--json", action="store_true", help=JSON_HELP)
    s.add_argument("--kit", metavar="DIR", help="a laser-cut kit: front/back sheets (DXF, SVG), "
                   "cut list, overview (see `materials`)")
    s.add_argument("--material", default=None, help="kit material (default cardstock)")
    s.add_argument("--sheet", default=None, metavar="WxH", help="kit sheet size in mm "
                   "(default 600x400)")
    s.add_argument("--materials", default=None, metavar="FILE",
                   help="a JSON materials file overriding the presets")
    s.set_defaults(func=_cmd_export)

    s = sub.add_parser("materials", help="the laser-kit material presets (and a user file's)")
    s.add_argument("--file", default=None, help="a JSON materials file (default "
                   "$ORIGAMI_MATERIALS)")
    s.add_argument("--json", action="store_true", help=JSON_HELP)
    s.set_defaults(func=_cmd_materials)

    s = sub.add_parser("check", help="validate a FOLD/OBJ/SVG/DXF file: structure and meaning "
                       "(exit 0 clean, 1 problems found, 2 unreadable)")
    s.add_argument("file", help="the file to check (FOLD, OBJ, SVG or DXF)")
    s.add_argument("--json", action="store_true", help=JSON_HELP)
    s.set_defaults(func=_cmd_check)

    s = sub.add_parser("demo", help="run the demo pipeline on the built-in examples")
    s.add_argument("--out", default="out/demo", help="output folder (created)")
    s.add_argument("--shared", default=None,
                   help="the shared data folder (default: $ORIGAMI_SHARED or ../shared)")
    s.set_defaults(func=_cmd_demo)
    _add_pattern_parser(sub, pattern_parameters)
    _add_render_parser(sub)
    return p


# ------------------------------------------------------------------ pattern (issue #17)
def _pattern_param_names():
    from .core.patterns import PATTERNS
    names = []
    for kind in PATTERNS.values():
        for prm in kind.params:
            if prm.name not in names:
                names.append(prm.name)
    return names


def _cmd_pattern(args):
    from . import io
    from .core.patterns import PATTERNS, make_pattern, parse_parameters, pattern_kind
    if args.list:
        for name in PATTERNS:
            print(name)
        return 0
    if not args.kind:
        raise OrigamiError("pattern: give a KIND (see `pattern --list`) or --list")
    kind = pattern_kind(args.kind)
    given = [(n, getattr(args, "p_" + n)) for n in _pattern_param_names()
             if getattr(args, "p_" + n, None) is not None]
    if args.describe:
        print(f"{kind.name}: {kind.title} — {kind.claim().sentence()}")
        for prm in kind.params:
            print("  --" + prm.describe().replace(prm.name, prm.name.replace("_", "-"), 1))
        return 0
    if not args.out:
        raise OrigamiError("pattern: --out FILE (.fold or .obj) is required")
    values = parse_parameters(kind.name, given)
    surface = make_pattern(kind.name, **values)
    io.write(surface, args.out)
    info = {"kind": kind.name, "out": args.out, "vertices": surface.n_vertices,
            "panels": surface.n_panels, "claim": kind.claim(values).to_dict(),
            "parameters": surface.metadata["pattern"]["parameters"]}
    if args.json:
        _dump(info)
    else:
        print(f"{kind.name}: {surface.n_vertices} vertices, {surface.n_panels} panels; "
              f"{kind.claim(values).sentence()} -> {args.out}")
    return 0


def _add_pattern_parser(sub, parameters=True):
    s = sub.add_parser("pattern", help="build a parametric pattern (Miura, Kresling, …) as FOLD/OBJ")
    s.add_argument("kind", nargs="?", help="the pattern kind (`--list` prints them)")
    s.add_argument("--list", action="store_true", help="print the kinds, one a line")
    s.add_argument("--describe", action="store_true",
                   help="print the kind's parameters and what it can do")
    s.add_argument("--out", help="the pattern as .fold or .obj")
    s.add_argument("--json", action="store_true", help=JSON_HELP)
    for name in (_pattern_param_names() if parameters else ()):
        s.add_argument("--" + name.replace("_", "-"), dest="p_" + name, default=None,
                       metavar="VALUE", help=argparse.SUPPRESS)
    s.set_defaults(func=_cmd_pattern)
    _OUTPUTS["pattern"] = [("--out", "out", (".fold", ".obj"))]


# --------------------------------------------------------- pictures (issue #17)
def _cmd_render(args):
    from .io.render import render_file
    target = None
    if args.target is None and args.target_face is not None:
        raise OrigamiError("--target-face needs --target FACE.step")
    if args.target is not None:
        from .io.target import read_target
        target = read_target(args.target, face=args.target_face)   # bad target: no picture
    render_file(args.file, args.out, frame=args.frame,
                target=None if target is None else (target.vertices, target.triangles))
    print(f"rendered {args.file}" + (f" with {target.name}" if target is not None else "")
          + f" -> {args.out}")
    return 0


def _add_render_parser(sub):
    s = sub.add_parser("render", help="a PNG of a surface: 3D view with M/V colours (and the "
                       "reciprocal figure beside it when the FOLD file has one)")
    s.add_argument("file", help=SURFACE_HELP)
    s.add_argument("--out", required=True, help="the picture (.png)")
    s.add_argument("--frame", type=int, default=None, help=FRAME_HELP)
    s.add_argument("--target", default=None,
                   help="draw the face(s) of a STEP or BREP file faintly behind the surface "
                        "(the target of a fit: design --target)")
    s.add_argument("--target-face", dest="target_face", type=int, default=None, metavar="N",
                   help="with --target: only face N (0-based) of the file")
    s.set_defaults(func=_cmd_render)
    _OUTPUTS["render"] = [("--out", "out", (".png",))]
    _INPUTS["render"] = "file"


def _write_motion_gif(surface, res, path):
    """The GIF of a folding result's frames (``fold --gif``)."""
    from .io.render import motion_gif
    motion_gif(surface, res.frames, path, angles=[a[res.driver] for a in res.fold_angles])


class _Unsuccessful(Exception):
    """A command returned a non-zero status: its staged outputs are dropped."""

    def __init__(self, rc):
        super().__init__(rc)
        self.rc = rc


def _print_warnings(caught, reported=()):
    """The library's warnings of a command as ``warning: …`` lines on stderr, like the
    ``error:`` line (Python's own format shows a source file and a code line), each once, and
    none that only repeats a text already ``reported`` (the error the command ends with, the
    warnings and reason of a report the command printed)."""
    seen = set()
    for w in caught:
        text = str(w.message)
        if not issubclass(w.category, OrigamiWarning):
            sys.stderr.write(warnings.formatwarning(w.message, w.category, w.filename, w.lineno))
        elif text not in seen and not any(text in r for r in reported):
            print(f"warning: {text}", file=sys.stderr)
        seen.add(text)


def main(argv=None):
    from .io.atomic import transaction
    words = sys.argv[1:] if argv is None else list(argv)
    args = build_parser(pattern_parameters="pattern" in words).parse_args(words)
    caught = []
    # texts the command itself showed (a report's warning lines): not repeated on stderr
    args.reported = reported = set()
    try:
        _validate_args(args)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            # the package's warnings each time, whatever an earlier call left in the
            # warning registry (_print_warnings shows each text once)
            warnings.simplefilter("always", OrigamiWarning)
            # every output of the command appears, or none; the demo is a pipeline of
            # independent stages that keeps what each finished stage wrote
            with transaction() if args.command != "demo" else contextlib.nullcontext():
                rc = args.func(args)
                if rc and args.command != "demo":
                    raise _Unsuccessful(rc)      # a command that does not succeed writes nothing
                sys.stdout.flush()               # a closed pipe shows here, not at exit
        _print_warnings(caught, reported)
        return rc
    except BrokenPipeError:
        return broken_pipe()
    except _Unsuccessful as exc:
        _print_warnings(caught, reported)
        return exc.rc
    except (OrigamiError, OSError) as exc:
        _print_warnings(caught, reported | {str(exc)})
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
