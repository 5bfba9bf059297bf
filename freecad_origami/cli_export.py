"""The command line's ``export`` and ``materials`` commands (:mod:`freecad_origami.cli`):
crease patterns, thick-panel solids and laser-cut kits, with the checks made before anything
is cut or written."""
from __future__ import annotations

from .cli_words import _dump
from .errors import OrigamiError
from .results import jsonable

#: most crease dashes the laser profile may draw
MAX_DASHES = 1_000_000


def _export_scale(surface, args, drawing):
    """The factor from model units to output units (mm) and what it was measured on:
    ``--scale``, or ``--fit`` — the longest side of the flat pattern's drawing whenever the
    surface has one (whatever outputs are asked for), else of the surface's box."""
    import numpy as np
    from .fabrication.unfold import drawing_extent, sheet_scale
    if drawing is not None:
        extent, basis = drawing_extent(drawing), "the flat pattern's longest side"
    else:
        extent, basis = float(np.ptp(surface.vertices, axis=0).max()), "the model's box"
    k = sheet_scale(extent, fit=args.fit, scale=args.scale)
    if args.fit is None:
        return k, "--scale"
    return k, f"--fit {args.fit:g} mm on {basis}, {extent:.6g} model units"


def _flat_pattern(surface, args, needed):
    """The drawing of the flat pattern (the net's with ``--net``), or None when it is not
    ``needed`` and the surface has none (``--fit`` with ``--step`` alone on a surface that
    does not unfold measures the model's box)."""
    from .errors import InvalidSurfaceError, NotDevelopableError
    from .fabrication.unfold import as_drawing
    try:
        if args.net:
            from .fabrication.nets import net
            return as_drawing(net(surface, tabs=args.tabs))
        return as_drawing(surface)
    except NotDevelopableError as exc:
        if needed:      # the library's words, the command's option
            raise NotDevelopableError(f"export: {exc}: give --net (and --tabs for glue "
                                      f"tabs)") from None
        return None
    except InvalidSurfaceError:
        if needed:
            raise
        return None


#: the export options that shape only some outputs: (attribute, option, outputs it acts on,
#: what it does); given without any of those outputs an option changes nothing and is
#: refused. "fit": ``--fit`` measures the flat pattern (the net's, with its tabs) whatever
#: the outputs. --kerf and --hinge-gap are checked after their widths (a width that would
#: remove a panel is the larger mistake)
EXPORT_OPTION_USES = (
    ("profile", "--profile", ("dxf",), "sets the line style of the --dxf crease pattern"),
    ("net", "--net", ("dxf", "svg", "kit", "fit"),
     "cuts the --dxf/--svg drawing or the --kit into a net (and is what --fit measures)"),
    ("tabs", "--tabs", ("dxf", "svg", "fit"),
     "glues tabs on the --dxf/--svg net's cut edges (a --kit has its tabs always)"),
    ("thickness", "--thickness", ("step",),
     "sets the thickness of the --step panels (a --kit's is its --material's)"),
    ("method", "--method", ("step",), "chooses how the --step panels are thickened"),
    ("side", "--side", ("step",), "sets the side of the --step panels the material is on"),
    ("rho_max", "--rho-max", ("step", "kit"),
     "sets the largest fold the --step panels or the --kit creases are made for"),
    ("allow_overlap", "--allow-overlap", ("step",), "writes a --step of touching panels"),
    ("kerf", "--kerf", ("step", "laser"),
     "offsets the cut outlines of --profile laser DXF and the panels of --step"),
    ("hinge_gap", "--hinge-gap", ("step",),
     "sets the gap at each crease of the --step panels (a --kit's is its --material's)"),
)
#: what each output of EXPORT_OPTION_USES is, for the refusal
_OUTPUT_WORDS = {"dxf": "--dxf FILE", "svg": "--svg FILE", "step": "--step FILE",
                 "kit": "--kit DIR", "fit": "--fit MM", "laser": "--dxf FILE --profile laser"}
#: checked once the widths are (see EXPORT_OPTION_USES)
_AFTER_WIDTHS = ("kerf", "hinge_gap")


def _export_outputs(args):
    """The outputs (EXPORT_OPTION_USES' words) an export command line asks for."""
    given = {"dxf": args.dxf, "svg": args.svg, "step": args.step, "kit": args.kit,
             "fit": args.fit is not None,
             "laser": args.dxf and (args.profile or "plain") == "laser"}
    return {k for k, v in given.items() if v}


def _check_export_options(args, kerf=False):
    """Options that would change nothing are refused (one error, nothing written): each of
    :data:`EXPORT_OPTION_USES` before the file is read (``kerf=False``), --kerf and
    --hinge-gap after their widths are checked against the panels (``kerf=True``)."""
    if not kerf and args.tabs and not args.net:
        raise OrigamiError("export: --tabs needs --net (the tabs are glued on the net's cut "
                           "edges; a --kit has its tabs always)")
    outputs = _export_outputs(args)
    for attr, option, uses, what in EXPORT_OPTION_USES:
        value = getattr(args, attr, None)
        if (attr in _AFTER_WIDTHS) != kerf or value in (None, False, 0) or \
                outputs.intersection(uses):
            continue
        shown = option if value is True else f"{option} {value:g}" if isinstance(
            value, float) else f"{option} {value}"
        why = ""
        if attr == "kerf":
            why = (f" (the {args.profile or 'plain'} DXF profile draws lines, not cuts)"
                   if args.dxf else " (SVG and --kit drawings have no kerf)")
        raise OrigamiError(f"export: {shown} changes nothing here: it {what}{why}; give "
                           f"{' or '.join(_OUTPUT_WORDS[u] for u in uses)}, or leave it out")


def _export_defaults(args):
    """The defaults of the options EXPORT_OPTION_USES checks (None on the command line, so
    that an option given can be told from one left out)."""
    for attr, default in (("profile", "plain"), ("thickness", 1.0), ("method", "tapered")):
        if getattr(args, attr) is None:
            setattr(args, attr, default)


def _cmd_export(args):
    from . import io
    if not (args.dxf or args.svg or args.step or args.kit):
        raise OrigamiError("export: nothing to do (give --dxf, --svg, --step and/or --kit)")
    _check_export_options(args)
    _export_defaults(args)
    surface = io.read(args.file, frame=args.frame)
    done = {}
    drawing = None
    needed = bool(args.dxf or args.svg)
    if needed or args.fit is not None:           # the flat pattern, once
        drawing = _flat_pattern(surface, args, needed)
    k, basis = _export_scale(surface, args, drawing)
    if k != 1.0:
        surface = surface.with_vertices(surface.vertices * k)
        drawing = drawing.scaled(k) if drawing is not None else None
        done["scale"] = k
        done["scale_basis"] = basis
    _check_export_values(surface, args)
    _check_export_options(args, kerf=True)
    # the STEP first: when its panels touch it is refused before any file is written
    step = _export_step(surface, args) if args.step else None
    if args.dxf:
        done["dxf"] = io.write(drawing, args.dxf, profile=args.profile, kerf=args.kerf)
    if args.svg:
        done["svg"] = io.write(drawing, args.svg)
    if step is not None:
        done["step"] = step
    if args.kit:
        done["kit"] = _export_kit(surface, args, k)
    if args.json:
        _dump(jsonable(done))
    else:
        for key in done:
            if key == "scale":
                print(f"scaled by {done[key]:.6g} (model units → mm; {done['scale_basis']})")
            elif key == "scale_basis":
                continue
            elif key == "kit":
                print(_kit_text(done[key]))
            else:
                print(f"wrote {getattr(args, key)}")
    return 0


def _export_step(surface, args):
    """``export --step``: the thick panels, refused (OverlappingSolidsError, no file) when two
    of them touch or overlap, the test of ``check`` on a STEP file; ``--allow-overlap``
    writes them with a warning."""
    import warnings
    from . import io
    from .errors import FoldRangeError, OverlappingSolidsError
    from .fabrication.thick import thick_panels
    try:
        tp = thick_panels(surface, args.thickness, method=args.method, rho_max=args.rho_max,
                          hinge_gap=args.hinge_gap, kerf=args.kerf, side=args.side)
    except FoldRangeError as exc:        # the problem, and the command's own hint
        raise FoldRangeError(f"export --step: {exc.problem}; {_fold_range_hint(surface, args)}",
                             max_fold_degrees=exc.max_fold_degrees,
                             problem=exc.problem) from None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            io.write(tp, args.step, overlap="warn" if args.allow_overlap else "refuse")
        except OverlappingSolidsError as exc:
            raise OverlappingSolidsError(
                f"export --step: {exc}: a printer or CNC fuses them -- in a less folded "
                f"state (--frame), with a fold limit (--rho-max), another --method or "
                f"--side, or a thinner --thickness the panels stay apart (`check` the "
                f"file); --allow-overlap writes it anyway", pairs=exc.pairs) from None
    out = {"solids": len(tp.solids), "volume": float(tp.total_volume),
           "warnings": [str(w.message) for w in caught]}
    for w in out["warnings"]:
        if not args.json:
            print(f"warning: {w}")
    return out


def _export_kit(surface, args, k=1.0):
    """``export --kit DIR``: a laser-cut kit (fabrication.kit) written by io.kit."""
    from .errors import FoldRangeError, KitScaleError, SheetFitError
    from .fabrication.kit import get_material, make_kit
    from .io.kit import write_kit
    # without --fit/--scale: a folding sheet's largest part fills the sheet; stiff panels keep
    # the model's millimetres
    fit = args.fit is None and args.scale is None and \
        get_material(args.material, args.materials).crease != "separate"
    try:
        kit = make_kit(surface, args.material, args.sheet, fit_sheet=fit,
                       net=True if args.net else None, tabs=True, rho=args.rho_max,
                       materials_file=args.materials)
    except KitScaleError as exc:            # too small for the material: the options that fix it
        import math
        if exc.min_sheet is not None:
            hint = (f"give a --sheet of at least {exc.min_sheet[0]}x{exc.min_sheet[1]} (or a "
                    f"--fit/--scale)")
        elif args.fit is not None:
            hint = f"give --fit {math.ceil(args.fit * exc.factor):g} or more"
        else:
            hint = f"give --scale {k * exc.factor:.4g} or more"
        raise KitScaleError(f"export --kit: {exc.problem}: {hint}", problem=exc.problem,
                            factor=exc.factor, min_scale=exc.min_scale,
                            min_sheet=exc.min_sheet) from None
    except SheetFitError as exc:            # the library's words, the command's options
        raise SheetFitError(f"export --kit: {exc.problem}: give a larger --sheet or a "
                            f"smaller --fit/--scale", problem=exc.problem) from None
    except FoldRangeError as exc:
        if exc.max_fold_degrees is None:     # the hinge gaps leave nothing of a panel
            raise FoldRangeError(f"export --kit: {exc.problem}: give a smaller --rho-max or "
                                 f"a larger --fit/--scale", max_fold_degrees=None,
                                 problem=exc.problem) from None
        if args.rho_max is not None:
            raise
        raise FoldRangeError(f"export --kit: {exc}; --rho-max DEG below "
                             f"{exc.max_fold_degrees:g} makes every crease for that fold",
                             max_fold_degrees=exc.max_fold_degrees) from None
    kit.scale *= k          # mm per model unit of the file read
    out = write_kit(kit, args.kit)
    out["warnings"] = list(kit.warnings)
    return out


def _kit_text(res):
    s = res["summary"]
    lines = [f"wrote {len(res['files'])} files to {res['directory']}: {s['parts']} part(s) on "
             f"{s['sheets']} sheet(s) of {s['sheet_mm'][0]:g} × {s['sheet_mm'][1]:g} mm "
             f"({s['material']}, scale {s['scale']:.6g} mm per model unit), material used "
             f"{100 * s['utilisation']:.0f} %, cut {s['cut_length_mm'] / 1000:.2f} m, "
             + (f"score {s['score_length_mm'] / 1000:.2f} m, " if s["mode"] != "panels" else "")
             + f"about {s['cut_time_s'] / 60:.1f} min, {s['assembly_steps']} assembly steps "
             f"(overview.svg)"]
    if res.get("removed"):
        lines.append(f"removed {len(res['removed'])} sheet file(s) of the earlier kit there: "
                     f"{', '.join(res['removed'])}")
    lines += [f"warning: {w}" for w in res.get("warnings", [])]
    return "\n".join(lines)


def _validate_kit_args(args):
    """--kit DIR, --material, --sheet, --materials: checked before any work."""
    import os
    from .fabrication.kit import get_material, parse_sheet
    if not args.kit:
        if args.material or args.sheet or args.materials:
            raise OrigamiError("--material, --sheet and --materials need --kit DIR")
        return
    args.material = args.material or "cardstock"
    try:
        args.sheet = parse_sheet(args.sheet or "600x400")
    except OrigamiError as exc:         # the library's words, the command's option
        raise OrigamiError(f"--sheet: {exc}") from None
    get_material(args.material, args.materials)
    out = os.path.abspath(args.kit)
    if os.path.exists(out) and not os.path.isdir(out):
        raise OrigamiError(f"--kit {args.kit}: is a file, not a folder")
    if not os.path.isdir(os.path.dirname(out)):
        raise OrigamiError(f"--kit {args.kit}: the folder {os.path.dirname(out)} does not exist")


def _cmd_materials(args):
    from .fabrication.kit import load_materials, materials_table
    if args.json:
        _dump({k: m.to_dict() for k, m in load_materials(args.file).items()})
    else:
        print(materials_table(args.file))
    return 0


def _fold_range_hint(surface, args):
    """Which export options reach the fold angles a FoldRangeError refused (each tried with
    :func:`~freecad_origami.fabrication.thick.check_fold_range`, which builds no solid), and
    --rho-max below 180°."""
    from .errors import FoldRangeError
    from .fabrication.thick import check_fold_range
    ok = []
    for method in ("offset", "tapered"):
        for side in ("top", "bottom"):
            if (method, side) == (args.method, args.side):
                continue
            try:
                check_fold_range(surface, args.thickness, method=method,
                                 rho_max=args.rho_max, side=side)
            except FoldRangeError:
                continue
            ok.append(f"--method {method} --side {side}")
    if ok:
        return f"{' or '.join(ok)} reaches it, or --rho-max below 180"
    return ("no --method/--side reaches it (its creases fold 180° both ways): give "
            "--rho-max below 180, e.g. --rho-max 170")


def _check_export_values(surface, args):
    """After scaling: a kerf as wide as the narrowest panel, or a laser profile with more
    dashes than :data:`MAX_DASHES`, is refused before anything is cut or written."""
    import numpy as np
    if args.kerf or args.hinge_gap:
        from .fabrication.thick import narrowest_panel
        i, width = narrowest_panel(surface)
        for name, value in (("--kerf", args.kerf), ("--hinge-gap", args.hinge_gap)):
            if value and value >= width:
                raise OrigamiError(
                    f"export: {name} {value:g} mm is not smaller than the narrowest panel "
                    f"(panel {i}, about {width:.3g} mm across): the cut would remove it")
    if args.dxf and args.profile == "laser":
        import inspect
        from .io.dxf import write_crease_dxf
        par = inspect.signature(write_crease_dxf).parameters
        period = float(par["dash"].default) + float(par["gap"].default)
        n = float(surface.edge_lengths.sum()) / period + len(surface.edges)
        if n > MAX_DASHES:
            size = float(np.ptp(surface.vertices, axis=0).max())
            raise OrigamiError(
                f"export: the laser profile would draw about {n:.3g} crease dashes (more "
                f"than {MAX_DASHES:,}); the model is {size:.3g} mm long — give a smaller "
                f"--fit or --scale")
