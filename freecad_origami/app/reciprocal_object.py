"""The ``OrigamiReciprocalFigure`` document object: the reciprocal figure (paper §2) of a
solved ``OrigamiDesign`` as a Part compound of line edges, placed beside the design.

Properties: ``Source`` (PropertyLink to an OrigamiDesign); read-only ``Segments`` (number of
line edges = foldlines), ``ClosureError`` (absolute closure error of the figure, in the
figure's own units: fold rates), ``RelativeClosureError`` (divided by the largest segment
vector); hidden ``SchemaVersion``. Stateless proxy (``dumps`` returns None).

The design's own view provider keeps drawing its overlay; this object is the exportable,
selectable version of the figure.
"""
from __future__ import annotations

import math

import numpy as np

import FreeCAD

from ..errors import OrigamiError, InvalidSurfaceError

SCHEMA_VERSION = 1
TYPE = "OrigamiReciprocalFigure"
_PROP_OUTPUT = 8

_PROPERTIES = (
    ("App::PropertyLink", "Source", "Reciprocal", "The solved OrigamiDesign", 0, 0),
    ("App::PropertyInteger", "Segments", "Result", "Number of line segments (foldlines)", 1, 1),
    ("App::PropertyFloat", "ClosureError", "Result",
     "Closure error of the figure (figure units: fold rates)", 1, 1),
    ("App::PropertyFloat", "RelativeClosureError", "Result",
     "Closure error divided by the largest segment", 1, 1),
    ("App::PropertyInteger", "SchemaVersion", "Base",
     "Layout version of this object's properties (for migrations)", 2, 0),
)


def _add_properties(obj):
    have = set(obj.PropertiesList)
    for typ, name, group, tip, mode, out in _PROPERTIES:
        if name not in have:
            obj.addProperty(typ, name, group, tip, _PROP_OUTPUT if out else 0)
        obj.setEditorMode(name, mode)


class OrigamiReciprocalFigure:
    """Stateless proxy of a ``Part::FeaturePython`` (see the module docstring)."""

    Type = TYPE

    def __init__(self, obj):
        _add_properties(obj)
        obj.SchemaVersion = SCHEMA_VERSION
        obj.Proxy = self

    def onDocumentRestored(self, obj):
        migrate(obj)

    def execute(self, obj):
        try:
            out = compute(obj)
        except OrigamiError as exc:
            FreeCAD.Console.PrintError(f"Origami: {exc}\n")
            raise
        for k, v in out.items():
            setattr(obj, k, v)

    def onChanged(self, obj, prop):
        pass

    def dumps(self):
        return None

    def loads(self, state):
        return None

    __getstate__ = dumps
    __setstate__ = loads


def migrate(obj):
    _add_properties(obj)
    if obj.SchemaVersion != SCHEMA_VERSION:
        obj.SchemaVersion = SCHEMA_VERSION


def is_reciprocal_object(obj):
    return getattr(getattr(obj, "Proxy", None), "Type", None) == TYPE


def _where(obj):
    return f"{TYPE} '{obj.Label}'"


def figure_of(design):
    """The :class:`~freecad_origami.core.reciprocal.ReciprocalFigure` of a solved design."""
    from . import design_object as do
    from ..core.reciprocal import reciprocal_figure
    if not do.is_design_object(design):
        raise InvalidSurfaceError(f"'{getattr(design, 'Label', design)}' is not an Origami "
                                  f"design")
    surface = do.surface_from_design(design)
    if len(list(design.Weights)) != len(surface.foldlines) or not len(surface.foldlines):
        raise OrigamiError(f"OrigamiDesign '{design.Label}' is not solved (no foldline "
                           f"weights): solve it first")
    state = do.design_state_from_object(design)
    return reciprocal_figure(state)


def compute(obj):
    import Part
    if obj.Source is None:
        raise OrigamiError(f"{_where(obj)}: Source is empty (link a solved OrigamiDesign)")
    try:
        rf = figure_of(obj.Source)
    except OrigamiError as exc:
        raise type(exc)(f"{_where(obj)}: Source: {exc}") from None
    seg = np.asarray(rf.placed_segments(), float)
    size = float(np.ptp(seg.reshape(-1, 3), axis=0).max()) if len(seg) else 1.0
    edges = []
    for a, b in seg:
        pa = FreeCAD.Vector(*(float(c) for c in a))
        pb = FreeCAD.Vector(*(float(c) for c in b))
        if (pa - pb).Length <= 1e-12 * max(size, 1.0):
            edges.append(Part.Vertex(pa))  # a zero-rate foldline: a point of the figure
        else:
            edges.append(Part.LineSegment(pa, pb).toShape())
    c = rf.closure_error
    rc = rf.relative_closure_error
    return {"Shape": Part.Compound(edges), "Segments": int(len(seg)),
            "ClosureError": float(c) if math.isfinite(c) else -1.0,
            "RelativeClosureError": float(rc) if math.isfinite(rc) else -1.0}


def make_reciprocal_object(doc, design, name="ReciprocalFigure", label=None):
    """Add an ``OrigamiReciprocalFigure`` of ``design`` to ``doc``, recompute, return it.
    On failure nothing is left in the document."""
    figure_of(design)  # a clear error before anything is added
    obj = doc.addObject("Part::FeaturePython", name)
    try:
        OrigamiReciprocalFigure(obj)
        obj.Label = label or f"{design.Label} reciprocal figure"
        obj.Source = design
        if FreeCAD.GuiUp and _VIEW_PROVIDER_FACTORY is not None:
            _VIEW_PROVIDER_FACTORY(obj.ViewObject)
        doc.recompute([obj])
        if not obj.isValid():
            raise OrigamiError(f"{_where(obj)}: recompute failed")
    except Exception:
        doc.removeObject(obj.Name)
        raise
    return obj


_VIEW_PROVIDER_FACTORY = None


def set_view_provider_factory(factory):
    global _VIEW_PROVIDER_FACTORY
    _VIEW_PROVIDER_FACTORY = factory
