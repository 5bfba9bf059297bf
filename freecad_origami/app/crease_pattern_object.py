"""The ``OrigamiCreasePattern`` document object: the 2D crease pattern (or net) of a surface.

A ``Part::FeaturePython`` whose ``Shape`` is a compound of straight edges in a plane
parallel to XY, placed beside its source (to the right of its bounding box, at its lowest
z), so pattern and surface are both visible. It follows its ``Source`` (an
``OrigamiSurface`` or any object with the same surface properties, e.g. an
``OrigamiDesign``) through the link.

Modes
-----
``unfold``
    :func:`freecad_origami.fabrication.unfold.unfold`: the isometric crease pattern of a
    developable disk (folded or flat), in one piece.
``net``
    :func:`freecad_origami.fabrication.nets.net`: non-overlapping islands with cut pairs and
    (``Tabs``) glue tabs, for closed or non-developable surfaces.

Properties (group "Crease pattern"): ``Source``, ``Mode``, ``Tabs``, ``TabWidth`` (0 =
automatic). Group "Summary" (read-only): ``NumSegments``, ``NumIslands``, ``NumCutPairs``,
``ClosureError`` (unfold: relative closure error; net: 0), ``Offset`` (where the pattern's
own origin was placed). Group "Drawing" (hidden, for the view provider): ``Segments`` (two
points per segment, as placed), ``Kinds`` (one letter per segment: B M V F U C J, T for tab
outlines), ``PanelPoints`` / ``PanelSizes`` (the panel polygons, as placed). Hidden:
``SchemaVersion``.

:func:`export` writes the pattern (in its own coordinates, not the display offset) as DXF
(profiles plain / laser / oripa) or SVG through :func:`freecad_origami.io.write`, chosen by
the file extension.

This module imports FreeCAD and Part but nothing from the GUI.
"""
from __future__ import annotations

import numpy as np

import FreeCAD

from ..errors import OrigamiError, FileFormatError
from .feature import (AUTO_MM, HIDDEN, LENGTH, Feature, Prop, check_domains, check_number,
                      output_prop)

SCHEMA_VERSION = 1
TYPE = "OrigamiCreasePattern"
MODES = ["unfold", "net"]
DXF_PROFILES = ("plain", "laser", "oripa")     # checked by io.dxf.write_crease_dxf
EXPORT_EXTENSIONS = (".dxf", ".svg")

_GROUP = "Crease pattern"
#: the properties (Feature appends the hidden SchemaVersion)
_PROPERTIES = (
    Prop("App::PropertyLink", "Source", _GROUP,
         "The origami surface (or design) to unfold; the pattern follows its changes"),
    Prop("App::PropertyEnumeration", "Mode", _GROUP,
         "unfold: isometric crease pattern of a developable disk; net: islands with cuts "
         "(any surface)", items=MODES, default="unfold"),
    Prop("App::PropertyBool", "Tabs", _GROUP, "Net mode: add glue tabs on the cut pairs"),
    Prop(LENGTH, "TabWidth", _GROUP, "Height of the glue tabs; 0 = automatic", domain=AUTO_MM),
    output_prop("App::PropertyInteger", "NumSegments", "Summary", "Number of line segments"),
    output_prop("App::PropertyInteger", "NumIslands", "Summary", "Number of separate pieces"),
    output_prop("App::PropertyInteger", "NumCutPairs", "Summary",
                "Number of cut pairs (net mode)"),
    output_prop("App::PropertyPrecision", "ClosureError", "Summary",
                "Unfold mode: largest disagreement of a vertex's 2D positions, relative to the "
                "mean edge length (developable: about 1e-12)"),
    output_prop("App::PropertyVector", "Offset", "Summary",
                "Where the pattern's own origin is drawn (beside the source)"),
    output_prop("App::PropertyVectorList", "Segments", "Drawing",
                "Segment end points, two per segment, as drawn", HIDDEN),
    output_prop("App::PropertyString", "Kinds", "Drawing",
                "One letter per segment: B boundary, M mountain, V valley, F flat, "
                "U unassigned, C cut, J join, T tab outline", HIDDEN),
    output_prop("App::PropertyVectorList", "PanelPoints", "Drawing",
                "Panel corners, as drawn", HIDDEN),
    output_prop("App::PropertyIntegerList", "PanelSizes", "Drawing", "Corners per panel",
                HIDDEN),
)


class OrigamiCreasePattern(Feature):
    """Proxy of a ``Part::FeaturePython`` holding a crease pattern (stateless).

    Module path and class name are stored in .FCStd files: keep an alias if they move."""

    Type = TYPE
    SCHEMA_VERSION = SCHEMA_VERSION
    PROPERTIES = _PROPERTIES

    def _compute(self, obj):
        return build(obj)

    def _write(self, obj, result):
        shape, values = result
        for k, v in values.items():
            setattr(obj, k, v)
        obj.Shape = shape  # last: the view provider redraws on "Shape" from the data above


#: bring a restored object to :data:`SCHEMA_VERSION` (idempotent)
migrate = OrigamiCreasePattern.migrate
is_crease_pattern_object = OrigamiCreasePattern.is_instance
#: register ``factory(view_object)`` that attaches the GUI view provider
set_view_provider_factory = OrigamiCreasePattern.set_view_provider_factory
_where = OrigamiCreasePattern.where


# -------------------------------------------------------------------- pattern
def pattern_of(obj, surface=None):
    """The numpy pattern of ``obj``: a CreasePattern2D (unfold) or a Net (net)."""
    from .thick_object import surface_of
    if surface is None:
        surface = OrigamiCreasePattern.read_source(obj, surface_of)
    mode = str(obj.Mode)
    try:
        if mode == "unfold":
            from ..fabrication.unfold import unfold
            return unfold(surface)
        if mode == "net":
            from ..fabrication.nets import net
            check_domains(obj, _PROPERTIES, ("TabWidth",), _where(obj))
            w = float(obj.TabWidth.Value)
            return net(surface, tabs=bool(obj.Tabs), tab_width=(w if w > 0 else None))
    except OrigamiError as exc:
        hint = " (Mode 'net' unfolds any surface with cuts)" if mode == "unfold" else ""
        raise type(exc)(f"{_where(obj)}: {exc}{hint}") from None
    raise OrigamiError(f"{_where(obj)}: unknown Mode {mode!r} ({', '.join(MODES)})")


def _polygons(pattern):
    if hasattr(pattern, "points2d"):
        return [pattern.points2d[np.asarray(p)] for p in pattern.panels]
    return [np.asarray(p, float) for p in pattern.polygons]


def _placement_offset(obj, drawing):
    """Where to draw the pattern's origin: right of the source's bounding box."""
    x0, y0, x1, y1 = drawing.bounds()
    src = obj.Source
    bb = None
    shape = getattr(src, "Shape", None)
    if shape is not None and not shape.isNull():
        bb = shape.BoundBox
    if bb is not None and bb.isValid():
        sx1, sy0, sz0 = bb.XMax, bb.YMin, bb.ZMin
        size = max(bb.XLength, bb.YLength, x1 - x0, y1 - y0)
    else:
        X = np.array([(v.x, v.y, v.z) for v in src.Vertices], float).reshape(-1, 3)
        sx1, sy0, sz0 = X[:, 0].max(), X[:, 1].min(), X[:, 2].min()
        size = max(float(np.ptp(X[:, 0])), float(np.ptp(X[:, 1])), x1 - x0, y1 - y0)
    gap = 0.15 * size if size > 0 else 1.0
    return FreeCAD.Vector(float(sx1 + gap - x0), float(sy0 - y0), float(sz0))


def build(obj):
    """``(shape, property values)`` of ``obj``, computed without changing it."""
    import Part

    pattern = pattern_of(obj)
    dr = pattern.drawing()
    off = _placement_offset(obj, dr)
    ox, oy, oz = off.x, off.y, off.z
    segs, kinds, edges = [], [], []
    for (a, b), k in zip(dr.segments, dr.kinds):
        p = FreeCAD.Vector(float(a[0]) + ox, float(a[1]) + oy, oz)
        q = FreeCAD.Vector(float(b[0]) + ox, float(b[1]) + oy, oz)
        if (p - q).Length <= 0:
            continue
        segs += [p, q]
        kinds.append(str(k))
        edges.append(Part.LineSegment(p, q).toShape())
    if not edges:
        raise OrigamiError(f"{_where(obj)}: the pattern has no segments")
    polys = _polygons(pattern)
    pts = [FreeCAD.Vector(float(x) + ox, float(y) + oy, oz) for P in polys for x, y in P]
    islands = int(getattr(pattern, "n_islands", 1))
    values = {
        "NumSegments": len(kinds),
        "NumIslands": islands,
        "NumCutPairs": int(getattr(pattern, "n_cut_pairs", 0)),
        "ClosureError": float(getattr(pattern, "closure_error", 0.0)),
        "Offset": off,
        "Segments": segs,
        "Kinds": "".join(kinds),
        "PanelPoints": pts,
        "PanelSizes": [len(P) for P in polys],
    }
    return Part.makeCompound(edges), values


# --------------------------------------------------------------------- export
def export(obj, path, profile="plain", **kw):
    """Write the crease pattern of ``obj`` to ``path`` through :func:`freecad_origami.io.write`:
    ``.dxf`` (``profile`` plain, laser or oripa; further keywords go to ``write_crease_dxf``,
    e.g. ``kerf``, ``scale_mm``) or ``.svg`` (keywords go to ``write_crease_svg``; unit mm and
    the object's label as title by default). Returns the writer's summary dict."""
    from ..io.registry import path_and_extension, write
    p, ext = path_and_extension(path)
    if ext not in EXPORT_EXTENSIONS:
        raise FileFormatError(f"{p}: a crease pattern exports to "
                              f"{', '.join(EXPORT_EXTENSIONS)}, not {ext or '(none)'!r}")
    if ext == ".dxf":
        kw["profile"] = profile
    else:
        kw.setdefault("unit", "mm")
        kw.setdefault("title", obj.Label)
    return write(pattern_of(obj), p, **kw)


# -------------------------------------------------------------------- factory
def choose_mode(surface):
    """``(mode, reason)`` for a surface when no mode is given: ``("unfold", "")`` when it
    unfolds isometrically in one piece, else ``("net", why)`` — a closed polyhedron, a tube
    or a surface with angle defects (it does not develop) gets its net. Errors other than
    "does not develop" (e.g. a non-planar panel) are raised."""
    from ..fabrication.unfold import unfold, NotDevelopableError
    try:
        unfold(surface)
    except NotDevelopableError as exc:
        kind = getattr(surface, "kind", "")
        what = {"closed": "a closed surface", "disk with holes": "a surface with holes"}.get(
            kind, "a surface that does not develop")
        return "net", f"{what}, which does not develop into one piece ({exc.finding})"
    return "unfold", ""


def make_crease_pattern(doc, source, mode=None, tabs=False, tab_width=0.0,
                        name="CreasePattern", label=None):
    """Add an ``OrigamiCreasePattern`` of ``source`` to ``doc``, recompute it, return it.

    ``mode`` None (the default): ``"unfold"`` when the surface develops into one piece, else
    ``"net"`` (closed or non-developable surfaces: the net is what one cuts out), with a
    message on FreeCAD's console saying so. ``"unfold"`` asked of a surface that does not
    develop is an error. The pattern is computed before the object is kept; on any failure
    the object is removed again and the error raised."""
    from .thick_object import surface_of
    surface = surface_of(source)
    tab_width = check_number(tab_width, "tab_width", AUTO_MM)
    if mode is None:
        mode, why = choose_mode(surface)
        if why:
            FreeCAD.Console.PrintMessage(
                f"Origami: '{source.Label}' is {why}: making its net instead of a one-piece "
                f"crease pattern (Mode 'net')\n")
    if mode not in MODES:
        raise OrigamiError(f"unknown crease-pattern mode {mode!r} ({', '.join(MODES)})")
    # build() first: a clear error now, not a recompute traceback
    with OrigamiCreasePattern.new_object(doc, name, check=build) as obj:
        obj.Label = label or f"{source.Label} {'net' if mode == 'net' else 'crease pattern'}"
        obj.Source = source
        obj.Mode = mode
        obj.Tabs = bool(tabs)
        obj.TabWidth = float(tab_width)
    return obj
