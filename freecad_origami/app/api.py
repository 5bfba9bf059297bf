"""A small scripting API over the Origami document objects (FreeCAD macros, the Python
console, tests)::

    from freecad_origami.app import api
    design = api.make_design(doc, "snub-dodecahedron")       # surface + solved design
    fig = api.make_reciprocal_figure(design)
    thick = api.make_thick_panels(design, thickness=1.0)
    cp = api.make_crease_pattern(design)                # closed: its net (a message says so)
    state = api.make_fold_state(surface_or_design, fold_angle=-120)
    report = api.analyze(design)                        # modes and classification
    api.export(cp, "pattern.dxf", profile="laser", fit=300)   # also .svg, .fold, .obj, .step
    fit = api.fit_to_face(design, (cylinder, "Face1"))  # OrigamiFit: follows the face

Every function taking ``doc`` accepts ``doc=None`` (the source object's document, else the
active one, else a new one). Errors are :class:`~freecad_origami.errors.OrigamiError`.
"""
from __future__ import annotations

import dataclasses
import math
import os
from typing import Optional

import FreeCAD

from ..errors import OrigamiError, FileFormatError, OverlappingSolidsError
from ..results import Result

__all__ = ["make_surface", "make_design", "make_reciprocal_figure", "make_thick_panels",
           "make_crease_pattern", "make_fold_state", "export", "export_kit", "make_pattern"]


def _doc(doc, obj=None):
    if doc is not None:
        return doc
    if obj is not None and getattr(obj, "Document", None) is not None:
        return obj.Document
    return FreeCAD.ActiveDocument or FreeCAD.newDocument("Origami")


def _surface_from(source):
    """(Surface, source file) of a path, an example name or a Surface."""
    from ..core.surface import Surface
    if isinstance(source, Surface):
        return source, ""
    if isinstance(source, (str, os.PathLike)):
        path = os.fspath(source)
        if os.path.exists(path):
            from .. import io
            s = io.read(path)
            if not s.name:
                s.name = os.path.splitext(os.path.basename(path))[0]
            return s, path
        from ..core.generators import make_example, example_names
        if path in example_names():
            s = make_example(path)
            if not s.name:
                s.name = path
            return s, ""
        raise OrigamiError(f"{path!r} is neither an existing file nor an example name "
                           f"({', '.join(example_names())})")
    raise OrigamiError(f"cannot make a surface from a {type(source).__name__} (give a file "
                       f"path, an example name, a Surface or an OrigamiSurface)")


@dataclasses.dataclass
class ObjectAnalysis(Result):
    """What :func:`analyze` found for one surface or design; ``message`` is the report text.

    ``first_order_modes`` counts the fold-rate weight vectors at the fixed shape (the null
    space of Tachi's Eq. 11 with the hole rows, in W), ``gap`` the singular-value gap of that
    decision. ``classification`` ('rigid', 'infinitesimal' or 'finite'), ``dof``,
    ``self_stresses`` and ``reason`` come from the flexibility classifier
    (:func:`freecad_origami.core.analysis.analyze`); when it refuses the surface they are None
    and ``warnings`` says why. ``residual``: a design's largest constraint residual.
    """

    label: str = ""
    kind: str = ""
    vertices: int = 0
    panels: int = 0
    foldlines: int = 0
    first_order_modes: int = 0
    gap: float = math.nan
    residual: Optional[float] = None
    classification: Optional[str] = None
    dof: Optional[int] = None
    self_stresses: Optional[int] = None
    reason: str = ""


def analyze(obj):
    """First-order modes and the flexibility classification of an ``OrigamiSurface`` or an
    ``OrigamiDesign`` (in its current shape); returns an :class:`ObjectAnalysis` whose
    ``message`` is a few lines for the report view (also printed there)."""
    import numpy as np
    from . import design_object as do
    from .surface_object import is_surface_object, surface_from_object
    from ..core.analysis import analyze as classify
    from ..core.design import DesignState
    from ..core.weight_nullity import weight_nullity
    label = getattr(obj, "Label", type(obj).__name__)
    residual = None
    if do.is_design_object(obj):
        state = do.design_state_from_object(obj)
        surface = state.current_surface()
        residual = float(state.max_residual())
    elif is_surface_object(obj):
        surface = surface_from_object(obj)
        state = DesignState(surface)
    else:
        raise OrigamiError(f"'{label}' is neither an Origami surface nor a design")
    k, gap = weight_nullity(state)
    out = ObjectAnalysis(label=label, kind=str(surface.kind), vertices=int(surface.n_vertices),
                         panels=int(surface.n_panels), foldlines=len(surface.foldlines),
                         first_order_modes=int(k), gap=float(gap), residual=residual)
    lines = [f"{label}: {out.vertices} vertices, {out.panels} panels, {out.foldlines} "
             f"foldlines ({out.kind})",
             f"first-order modes (weights at fixed shape): {k}"
             + (f" (singular-value gap {gap:.2g})" if k and np.isfinite(gap) else "")]
    if residual is not None:
        lines.append(f"design residual: {residual:.2e}")
    try:
        rep = classify(surface)
    except OrigamiError as exc:
        out.warnings.append(f"classification not available: {exc}")
        lines.append(out.warnings[-1])
    else:
        out.classification = str(rep.classification)
        out.dof, out.self_stresses = int(rep.dof), int(rep.self_stresses)
        out.reason = str(getattr(rep, "reason", "") or "")
        exact_by = (rep.continuation.details.get("exact_by")
                    if rep.continuation is not None else None)
        if out.reason and exact_by:          # FreeCAD's way to make the drawing exact
            # the core's reason already says what designing does; name FreeCAD's command,
            # as the command line names its own (cli_words.EXACT_BY)
            out.reason += ("; Origami → Solve design on the surface does that"
                           if exact_by == "design" else
                           "; Origami → Solve design on the surface makes such a drawing exact")
        lines.append(f"classification: {rep.classification} (dof {rep.dof}, "
                     f"{rep.first_order_modes} first-order modes, "
                     f"{rep.self_stresses} self-stresses)")
        if out.reason:
            lines.append(f"reason: {out.reason}")
    out.message = "\n".join(lines)
    FreeCAD.Console.PrintMessage(f"Origami analysis: {out.message}\n")
    return out


__all__ += ["analyze", "ObjectAnalysis"]


def make_surface(doc, source, name="Surface"):
    """An ``OrigamiSurface`` from a file path (FOLD/OBJ/SVG), an example name or a Surface;
    an existing ``OrigamiSurface`` is returned as it is."""
    from .surface_object import make_surface_object, is_surface_object
    if is_surface_object(source):
        return source
    surface, path = _surface_from(source)
    return make_surface_object(_doc(doc), surface, name=name, source_file=path)


def make_design(doc, source, solve=True, **solver_options):
    """An ``OrigamiSurface`` (unless ``source`` already is one) and an ``OrigamiDesign`` of it,
    solved with :func:`design_object.solve` when ``solve`` (a failing solve raises
    :class:`SolverError` and leaves the unsolved design). Returns the design."""
    from . import design_object as do
    from .surface_object import is_surface_object
    doc = _doc(doc, source if is_surface_object(source) else None)
    base = make_surface(doc, source)
    design = do.make_design_object(doc, base=base)
    if solve:
        do.solve(design, **solver_options)
    return design


def make_reciprocal_figure(design, doc=None, **kw):
    """An ``OrigamiReciprocalFigure`` of a solved ``OrigamiDesign`` or of an ``OrigamiFit``
    (the fitted design: its vertices and weights)."""
    from .reciprocal_object import make_reciprocal_object
    return make_reciprocal_object(_doc(doc, design), design, **kw)


def make_thick_panels(design, thickness=None, doc=None, **kw):
    """An ``OrigamiThickPanels`` of a design or surface (``app.thick_object``; keywords:
    method, rho_max, hinge_gap, kerf, hinges, hinge_size, name, label)."""
    from .thick_object import make_thick_panels as _make
    return _make(_doc(doc, design), design, thickness=thickness, **kw)


def make_crease_pattern(design, doc=None, **kw):
    """An ``OrigamiCreasePattern`` of a design or surface (``app.crease_pattern_object``;
    keywords: mode "unfold"/"net", tabs, tab_width, name, label). Without ``mode`` a surface
    that develops is unfolded in one piece and any other (a closed polyhedron such as the snub
    dodecahedron, a tube, a curved surface) gets its net, with a console message saying so."""
    from .crease_pattern_object import make_crease_pattern as _make
    return _make(_doc(doc, design), design, **kw)


def make_fold_state(design_or_surface, fold_angle=None, doc=None, **kw):
    """An ``OrigamiFoldState`` of a design or surface at driver angle ``fold_angle`` (degrees;
    None: the source's own state)."""
    from .fold_state_object import make_fold_state as _make
    obj = _make(_doc(doc, design_or_surface), design_or_surface, fold_angle=fold_angle, **kw)
    if FreeCAD.GuiUp and getattr(design_or_surface, "ViewObject", None) is not None:
        design_or_surface.ViewObject.Visibility = False  # shown instead of its source
    return obj


def export_kit(obj, directory, material="cardstock", sheet=(600.0, 400.0), **kw):
    """Write a laser-cut kit of a surface-like object (an ``OrigamiSurface``, an
    ``OrigamiDesign``, a fold state) or a Surface into ``directory`` (front/back DXF+SVG per
    sheet, cut list, overview: :func:`freecad_origami.io.kit.write_kit`). Keywords go to
    :func:`freecad_origami.fabrication.kit.make_kit` (scale, fit_sheet, net, tabs, rho,
    materials_file). Returns the :class:`~freecad_origami.fabrication.kit.Kit`, with what
    was written: ``kit.files`` (the names written) and ``kit.removed`` (the sheet files of
    an earlier, bigger kit in ``directory`` removed with it, as ``write_kit`` reports)."""
    from ..core.surface import Surface
    from ..fabrication.kit import make_kit
    from ..io.kit import write_kit
    if isinstance(obj, Surface):
        surface = obj
    else:
        from .topology import surface_of
        surface = surface_of(obj)
    kit = make_kit(surface, material, sheet, **kw)
    written = write_kit(kit, directory)
    kit.files = list(written["files"])
    kit.removed = list(written["removed"])
    return kit


def make_pattern(doc, kind, **parameters):
    """An ``OrigamiPattern`` (``app.pattern_object``) of ``kind`` ("miura", "kresling", …,
    :func:`freecad_origami.core.patterns.pattern_names`) with typed ``parameters``
    (``rows=6, angle=55.0``; ``scale=`` the model length of one unit, default 10 mm). It is an
    origami surface: designs, thick panels, crease patterns and fold states take it and
    follow it when a parameter changes."""
    from .pattern_object import make_pattern_object
    scale = parameters.pop("scale", None)
    name = parameters.pop("name", "Pattern")
    label = parameters.pop("label", None)
    return make_pattern_object(_doc(doc), kind, name=name, label=label, scale=scale,
                               **parameters)


# ---------------------------------------------------------------------- export
def export(obj, path, profile="plain", frames=None, fit=None, scale=None, **options):
    """Write a document object (or a plain library object) to ``path``, chosen by the
    extension, through the one export registry (:func:`freecad_origami.io.write`); returns a
    summary dict (``path``, ``format`` and what was written).

    * ``.dxf`` (``profile`` plain / laser / oripa) and ``.svg``: the pattern of an
      ``OrigamiCreasePattern``, or the unfolded crease pattern of a surface or design, in mm:
      ``fit`` scales it so that its longest side is ``fit`` mm, ``scale`` multiplies by a
      factor; neither: 1 model unit = 1 mm.
    * ``.fold`` / ``.obj``: a surface or design (``frames``: an optional motion written as
      FOLD ``file_frames``), or the flat pattern of an unfold-mode crease pattern.
    * ``.step`` / ``.stp``: the shape of any object that has one (thick panels with their
      hinges, surfaces, patterns), through FreeCAD's Part, atomically. Thick panels that
      touch or overlap (folded onto each other) are refused, as by ``export --step``:
      :class:`~freecad_origami.errors.OverlappingSolidsError` naming the first pair, no
      file; ``overlap="warn"`` writes them with a warning (``--allow-overlap``),
      ``"allow"`` without one. Hinge pieces are not checked.

    Further keywords go to the writer. Errors are :class:`OrigamiError` (an object that
    cannot be written to that extension: :class:`~freecad_origami.errors.FileFormatError`
    naming what it can be written to).
    """
    from .. import io
    from ..io.registry import path_and_extension
    from . import part_step
    part_step.register()               # FreeCAD's STEP writer (never cadquery inside FreeCAD)
    from . import crease_pattern_object as cpo
    from .thick_object import surface_of, is_surface_like
    if obj is None:
        raise OrigamiError("nothing to export: select an object")
    p, ext = path_and_extension(path)
    doc_object = hasattr(obj, "PropertiesList")
    label = getattr(obj, "Label", type(obj).__name__)
    if not doc_object:                                      # a Surface, ThickPanels, …
        return {"path": p, "format": ext[1:], "result": io.write(obj, p, **options)}
    is_pattern = cpo.is_crease_pattern_object(obj)
    if ext in (".dxf", ".svg"):
        from ..fabrication.unfold import as_drawing
        if is_pattern:
            drawing = as_drawing(cpo.pattern_of(obj))
        elif is_surface_like(obj):
            drawing = as_drawing(surface_of(obj))
        else:
            raise OrigamiError(f"'{label}' has no crease pattern to write as {ext} "
                               f"(select a surface or a crease pattern)")
        k = _sheet_scale(drawing, fit, scale)
        if ext == ".dxf":
            options["profile"] = profile
        else:
            options.setdefault("unit", "mm")
            options.setdefault("title", label)
        res = io.write(drawing.scaled(k) if k != 1.0 else drawing, p, **options)
        return {"path": p, "format": ext[1:], "profile": profile if ext == ".dxf" else None,
                "scale": k, "result": res}
    if ext in (".fold", ".obj"):
        if is_surface_like(obj):
            surface = surface_of(obj)
        elif is_pattern and str(obj.Mode) == "unfold":
            surface = cpo.pattern_of(obj).to_surface()
        else:
            raise OrigamiError(f"'{label}' cannot be written as {ext} (select a surface, a "
                               f"design or an unfold-mode crease pattern)")
        if frames is not None:
            if ext != ".fold":
                raise OrigamiError(f"{p}: a motion (frames) can only be written as .fold")
            options["frames"] = frames
        io.write(surface, p, **options)
        return {"path": p, "format": ext[1:], "vertices": int(surface.n_vertices),
                "panels": int(surface.n_panels)}
    if ext in (".step", ".stp"):
        shape = getattr(obj, "Shape", None)
        if shape is None or shape.isNull():
            raise OrigamiError(f"'{label}' has no shape to write as STEP")
        from .thick_object import is_thick_object
        thick = bool(is_thick_object(obj))
        k = 1.0
        if fit is not None or scale is not None:
            if not thick:
                raise OrigamiError(f"'{label}': fit/scale of a STEP file apply to thick "
                                   f"panels (their source's crease pattern sets the scale)")
            k = _sheet_scale(_source_drawing(obj.Source), fit, scale)
        if k != 1.0:       # the panels of the DXF's scale, Thickness/HingeGap/Kerf in mm
            from .thick_object import scaled_build
            shape, tp = scaled_build(obj, k)
            options = dict(options, **_overlap_options(tp, options))
        elif thick:
            options = dict(options, **_panel_overlap_options(obj, options))
        try:
            n = io.write(shape, p, **options)
        except OverlappingSolidsError as exc:
            raise OverlappingSolidsError(
                f"'{label}': {exc}: a printer or CNC fuses them -- in a less folded state "
                f"of the source, with a fold limit (RhoMax), another Method or a thinner "
                f"Thickness the panels stay apart; export(..., overlap=\"warn\") (in the "
                f"Export command: Yes to \"write anyway?\") writes it anyway",
                pairs=exc.pairs) from None
        return {"path": p, "format": "step", "solids": int(n), "thick": thick, "scale": k}
    raise FileFormatError(f"{p}: unknown export extension {ext or '(none)'!r} "
                          f"(.dxf, .svg, .fold, .obj, .step)")


# ------------------------------------------------------------------------ fit to a face
def fit_to_face(design, face, doc=None, tolerance=None, max_seconds=None, **kw):
    """An ``OrigamiFit`` (``app.fit_object``): the solved ``OrigamiDesign`` ``design`` fitted
    to a face of the model, keeping the design's constraints (the drag solver's closeness,
    Tachi Eq. 13–16). ``face``: ``(object, "FaceN")``, or an object whose shape has exactly
    one face. The fit links both and re-fits when either changes; ``MaxDistance``,
    ``RMSDistance``, ``Residual`` and ``Status`` report how it went. ``tolerance``: the chord
    tolerance of the face's mesh (None/0: automatic); keywords ``name``, ``label``.
    Errors are :class:`~freecad_origami.errors.OrigamiError`; nothing is added on failure."""
    from .fit_object import make_fit_object
    from ..errors import InvalidSurfaceError
    if isinstance(face, (tuple, list)) and len(face) == 2:
        target, sub = face
        if isinstance(sub, (tuple, list)):
            if len(sub) != 1:
                raise InvalidSurfaceError(f"fit to face: name one face of "
                                          f"'{getattr(target, 'Label', target)}', got {sub!r}")
            sub = sub[0]
    else:
        target, sub = face, None
        shape = getattr(target, "Shape", None)
        if shape is None:
            raise InvalidSurfaceError(f"fit to face: {getattr(target, 'Label', target)!r} is "
                                      f"not an object with a shape (give (object, 'FaceN'))")
        if len(shape.Faces) != 1:
            raise InvalidSurfaceError(f"fit to face: '{target.Label}' has {len(shape.Faces)} "
                                      f"faces: give (object, 'FaceN')")
        sub = "Face1"
    obj = make_fit_object(_doc(doc, design), design, target, str(sub), tolerance=tolerance,
                          max_seconds=max_seconds, **kw)
    if FreeCAD.GuiUp and getattr(design, "ViewObject", None) is not None:
        design.ViewObject.Visibility = False  # the fit is shown instead of its design
    return obj


__all__ += ["fit_to_face"]


def _sheet_scale(drawing, fit, scale):
    """mm per model unit of an export: ``fit`` mm on the longest side of ``drawing``, or
    ``scale``, or 1 (the rule of ``export --fit/--scale``)."""
    from ..fabrication.unfold import drawing_extent, sheet_scale
    return sheet_scale(drawing_extent(drawing), fit=fit, scale=scale)


def _source_drawing(source):
    """The crease pattern the DXF/SVG export of ``source`` draws (its one-piece unfolding),
    or, for a surface that does not develop, its net as the Crease pattern command makes it
    (no tabs): what a thick-panel STEP export measures, so that both come out the same size."""
    from ..fabrication.nets import net
    from ..fabrication.unfold import NotDevelopableError, as_drawing
    from .thick_object import surface_of
    surface = surface_of(source)
    try:
        return as_drawing(surface)
    except NotDevelopableError:
        return as_drawing(net(surface))


def _overlap_options(tp, options):
    """The overlap test (``write_shape_step`` options) of the panels ``tp`` written first in
    a shape, as :func:`_panel_overlap_options` words it for an object's own shape."""
    overlap = options.get("overlap", "refuse")
    if overlap == "allow":
        return {"overlap": overlap}
    return {"overlap": overlap, "groups": list(tp.panel_of), "checked": len(tp.solids),
            "labels": [P.name or f"solid {k}" for k, P in enumerate(tp.solids)]}


def _panel_overlap_options(obj, options):
    """The overlap test of a thick-panel object's STEP export (``write_shape_step``
    options): refused by default, on the panel solids only (the first ``NumPanelSolids`` of
    its shape), the convex pieces of one panel never paired, each solid named as in the
    library ("panel 3", "panel 5 piece 1")."""
    from .thick_object import thick_panels_of
    overlap = options.get("overlap", "refuse")
    if overlap == "allow":
        return {"overlap": overlap}
    tp = thick_panels_of(obj)
    n = int(obj.NumPanelSolids)
    if len(tp.solids) != n or "Touched" in obj.State:
        raise OrigamiError(f"'{obj.Label}' is not up to date ({n} panel solids in its "
                           f"shape, {len(tp.solids)} from its properties): recompute it, "
                           f"then export")
    return _overlap_options(tp, options)
