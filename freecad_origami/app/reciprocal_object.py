"""The ``OrigamiReciprocalFigure`` document object: the reciprocal figure (paper §2) of a
solved ``OrigamiDesign`` (or of an ``OrigamiFit``: the fitted design) as a Part compound of
line edges, placed beside the design.

Properties: ``Source`` (PropertyLink to an OrigamiDesign or an OrigamiFit); read-only
``Segments`` (number of line edges = foldlines), ``ClosureError`` (absolute closure error of
the figure, in the figure's own units: fold rates), ``RelativeClosureError`` (divided by the
largest segment vector); hidden ``SchemaVersion``. Stateless proxy (``dumps`` returns None).

The design's own view provider keeps drawing its overlay; this object is the exportable,
selectable version of the figure.
"""
from __future__ import annotations

import math

import numpy as np

import FreeCAD

from ..errors import OrigamiError, InvalidSurfaceError
from .. import tolerances as tol
from .feature import Feature, Prop, output_prop

SCHEMA_VERSION = 1
TYPE = "OrigamiReciprocalFigure"

_PROPERTIES = (
    Prop("App::PropertyLink", "Source", "Reciprocal",
         "The solved OrigamiDesign (or an OrigamiFit of one)"),
    output_prop("App::PropertyInteger", "Segments", "Result",
                "Number of line segments (foldlines)"),
    output_prop("App::PropertyPrecision", "ClosureError", "Result",
                "Closure error of the figure (figure units: fold rates)"),
    output_prop("App::PropertyPrecision", "RelativeClosureError", "Result",
                "Closure error divided by the largest segment"),
)


class OrigamiReciprocalFigure(Feature):
    """Stateless proxy of a ``Part::FeaturePython`` (see the module docstring)."""

    Type = TYPE
    SCHEMA_VERSION = SCHEMA_VERSION
    PROPERTIES = _PROPERTIES

    def _compute(self, obj):
        return compute(obj)

    def _write(self, obj, out):
        for k, v in out.items():
            setattr(obj, k, v)


migrate = OrigamiReciprocalFigure.migrate
is_reciprocal_object = OrigamiReciprocalFigure.is_instance
set_view_provider_factory = OrigamiReciprocalFigure.set_view_provider_factory


def figure_of(design):
    """The :class:`~freecad_origami.core.reciprocal.ReciprocalFigure` of a solved design, or
    of an ``OrigamiFit`` (its fitted vertices and weights W: the fit keeps Eq. 11)."""
    from . import design_object as do
    from ..core.reciprocal import reciprocal_figure
    from .fit_object import fitted_state, is_fit_object
    if is_fit_object(design):
        return reciprocal_figure(fitted_state(design))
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
    rf = OrigamiReciprocalFigure.read_source(obj, figure_of,
                                             "a solved OrigamiDesign or an OrigamiFit")
    seg = np.asarray(rf.placed_segments(), float)
    size = float(np.ptp(seg.reshape(-1, 3), axis=0).max()) if len(seg) else 1.0
    edges = []
    for a, b in seg:
        pa = FreeCAD.Vector(*(float(c) for c in a))
        pb = FreeCAD.Vector(*(float(c) for c in b))
        if (pa - pb).Length <= tol.POINT_SEGMENT_REL * max(size, 1.0):
            edges.append(Part.Vertex(pa))  # a zero-rate foldline: a point of the figure
        else:
            edges.append(Part.LineSegment(pa, pb).toShape())
    c = rf.closure_error
    rc = rf.relative_closure_error
    return {"Shape": Part.Compound(edges), "Segments": int(len(seg)),
            "ClosureError": float(c) if math.isfinite(c) else math.inf,
            "RelativeClosureError": float(rc) if math.isfinite(rc) else math.inf}


def make_reciprocal_object(doc, design, name="ReciprocalFigure", label=None):
    """Add an ``OrigamiReciprocalFigure`` of ``design`` to ``doc``, recompute, return it.
    On failure nothing is left in the document."""
    figure_of(design)  # a clear error before anything is added
    with OrigamiReciprocalFigure.new_object(doc, name) as obj:
        obj.Label = label or f"{design.Label} reciprocal figure"
        obj.Source = design
    return obj
