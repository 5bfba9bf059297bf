"""The ``OrigamiThickPanels`` document object: thick-panel solids of an origami surface.

A ``Part::FeaturePython`` whose ``Shape`` is a compound of closed ``Part`` solids, one per
panel (a non-convex panel gives several touching convex pieces), built by
:func:`freecad_origami.fabrication.thick.thick_panels` from the surface in its current,
possibly folded, state, plus optional hinge pieces (:mod:`freecad_origami.fabrication.hinges`).
The numpy polyhedra become ``Part`` solids through
:func:`freecad_origami.app.part_step.polyhedra_to_part_shapes` (each checked: closed, valid, same
volume as the polyhedron).

``Source`` is a link to an ``OrigamiSurface``, an ``OrigamiDesign`` or any object carrying
the same ``Vertices``/``PanelSizes``/``PanelIndices``/``EdgeVertices``/``Assignment``
properties (``FoldAngles`` optional): the link makes FreeCAD recompute the thick panels
whenever the source changes, so they follow the design. The shape takes the source's
``Placement``.

Properties (group "Thick panels")
---------------------------------
``Source`` (PropertyLink), ``Thickness`` (PropertyLength: the *total* panel thickness; the
tapered method puts half of it on each side of the ideal surface, the offset method all of
it on one side), ``Method`` (tapered / offset), ``RhoMax`` (PropertyAngle: largest fold
angle the bevels allow; 0 = the design's own fold range, i.e. the current fold angles and
the target ``FoldAngles``), ``HingeGap`` and ``Kerf`` (PropertyLength), ``Hinges`` (none /
knuckle / membrane), ``HingeSize`` (PropertyLength: knuckle radius or membrane width,
0 = automatic from the thickness).

Group "Summary" (read-only, written by ``execute``): ``NumSolids`` (all solids of the
compound, hinge pieces included), ``NumPanelSolids``, ``Volume`` (all solids),
``MinClearance`` (signed: the smallest clearance between two panel solids that share no
vertex of the surface in its current state; negative = they interpenetrate by that depth;
panels sharing a crease or a vertex touch by construction and are not counted), ``Status``
(what was built and the fold limit used: for ``RhoMax`` 0 "auto" with the largest fold of the
design's range).
Hidden: ``SchemaVersion``.

Bad parameters (no source, thickness ≤ 0, a fold range a tapered bevel cannot reach, ...)
raise :class:`~freecad_origami.errors.OrigamiError` naming the object and the property:
FreeCAD marks the object invalid, keeps the previous shape and reports the message.

This module imports FreeCAD and Part but nothing from the GUI.
"""
from __future__ import annotations

import math

import numpy as np

import FreeCAD

from ..errors import OrigamiError, InvalidSurfaceError, FoldRangeError
from .. import tolerances as tol
from .feature import (AUTO_MM, LENGTH, NON_NEGATIVE_MM, POSITIVE_MM, Domain, Feature, Prop,
                      check_domains, output_prop)
from .feature import check_number  # noqa: F401  (its old home: callers import it from here)
# the surface of any origami object: moved to app/topology.py, re-exported for old callers
from .topology import SOURCE_PROPERTIES, is_surface_like, surface_of  # noqa: F401
from .topology import SourceView as _SourceView  # noqa: F401

#: current layout of the properties; bump it and extend :meth:`Feature._upgrade` when it changes
SCHEMA_VERSION = 1
#: the object's type name (proxy ``Type``)
TYPE = "OrigamiThickPanels"

METHODS = ["tapered", "offset"]
HINGES = ["none", "knuckle", "membrane"]

_GROUP = "Thick panels"
#: the fold limit of the bevels: 0 = the design's own fold range
RHO_MAX = Domain(0.0, 180.0, below=True, unit="°", note="0: the design's fold range")
#: the properties (Feature appends the hidden SchemaVersion)
_PROPERTIES = (
    Prop("App::PropertyLink", "Source", _GROUP,
         "The origami surface (or design) the panels are built on; they follow its changes"),
    Prop(LENGTH, "Thickness", _GROUP,
         "Total panel thickness (tapered: half on each side of the ideal surface; "
         "offset: all on one side)", domain=POSITIVE_MM),
    Prop("App::PropertyEnumeration", "Method", _GROUP,
         "tapered: bevelled slab centred on the surface; offset: one-sided slab on the side "
         "away from which the panel folds", items=METHODS, default="tapered"),
    Prop("App::PropertyAngle", "RhoMax", _GROUP,
         "Largest fold angle the bevels must allow (below 180 deg); 0 = auto: the design's own "
         "fold range (current fold angles and target FoldAngles), the limit used is given in "
         "Status", domain=RHO_MAX),
    Prop(LENGTH, "HingeGap", _GROUP,
         "Clear gap between the side faces of neighbouring panels at each crease",
         domain=NON_NEGATIVE_MM),
    Prop(LENGTH, "Kerf", _GROUP,
         "Material removed by the cutter: every panel edge is pulled in by Kerf/2",
         domain=NON_NEGATIVE_MM),
    Prop("App::PropertyEnumeration", "Hinges", _GROUP,
         "Hinge pieces added as separate solids: none, knuckle (barrel with pin) or membrane "
         "(strip across each crease)", items=HINGES, default="none"),
    Prop(LENGTH, "HingeSize", _GROUP,
         "Knuckle radius or membrane width; 0 = automatic from the thickness",
         domain=AUTO_MM),
    output_prop("App::PropertyInteger", "NumSolids", "Summary",
                "Number of solids in the shape (panel solids and hinge pieces)"),
    output_prop("App::PropertyInteger", "NumPanelSolids", "Summary",
                "Number of panel solids (one per convex panel, several for a non-convex panel)"),
    output_prop("App::PropertyVolume", "Volume", "Summary", "Total volume of all solids"),
    output_prop("App::PropertyDistance", "MinClearance", "Summary",
                "Smallest signed clearance between panel solids that share no vertex, in the "
                "current state (negative: interpenetration depth)"),
    output_prop("App::PropertyString", "Status", "Summary",
                "What was built, with the fold limit used (RhoMax 0: auto, the design's fold "
                "range, and the largest fold it allows)"),
)


class OrigamiThickPanels(Feature):
    """Proxy of a ``Part::FeaturePython`` holding thick panels (stateless).

    The module path ``freecad_origami.app.thick_object`` and the class name are stored in
    .FCStd files: keep an alias here if either ever moves.
    """

    Type = TYPE
    SCHEMA_VERSION = SCHEMA_VERSION
    PROPERTIES = _PROPERTIES

    def _compute(self, obj):
        return build(obj)

    @classmethod
    def checks(cls):
        """The domains, then a HingeGap or Kerf that would cut away the narrowest panel is
        refused when typed (:func:`cut_problem`), naming the largest value it allows."""
        cached = cls.__dict__.get("_checks")
        if cached is None:
            cached = super().checks()
            for name in ("HingeGap", "Kerf"):
                in_domain = cached[name]
                cached[name] = (lambda obj, n=name, d=in_domain: d(obj) or cut_problem(obj, n))
            cls._checks = cached
        return cached

    def _write(self, obj, result):
        shape, summary, placement = result
        if placement is not None and not _same_placement(obj.Placement, placement):
            obj.Placement = placement
        obj.Shape = shape
        for k, v in summary.items():
            cur = getattr(obj, k)
            cur = getattr(cur, "Value", cur)
            if cur != v:
                setattr(obj, k, v)


#: bring a restored object to :data:`SCHEMA_VERSION` (idempotent): missing properties are
#: added with their defaults, enumerations and editor modes reset
migrate = OrigamiThickPanels.migrate
#: True for an ``OrigamiThickPanels`` document object
is_thick_object = OrigamiThickPanels.is_instance
#: register ``factory(view_object)`` that attaches the GUI view provider to new objects
set_view_provider_factory = OrigamiThickPanels.set_view_provider_factory
_where = OrigamiThickPanels.where


def _same_placement(a, b):
    ma, mb = a.toMatrix(), b.toMatrix()
    return all(abs(x - y) <= tol.PLACEMENT_ABS for x, y in zip(ma.A, mb.A))


# ---------------------------------------------------------------- the source
def source_surface(obj):
    """The surface of ``obj.Source`` (raises a clear error when the link is empty/wrong)."""
    return OrigamiThickPanels.read_source(obj, surface_of)


# -------------------------------------------------------------------- build
def parameters(obj):
    """The keyword arguments of :func:`thick_panels` this object stands for, checked:
    ``(thickness, dict(method=, rho_max=, hinge_gap=, kerf=, side=))``."""
    check_domains(obj, _PROPERTIES, ("Thickness", "RhoMax", "HingeGap", "Kerf", "HingeSize"),
                  _where(obj))
    where = _where(obj)
    T = float(obj.Thickness.Value)
    rho = float(obj.RhoMax.Value)
    gap, kerf = float(obj.HingeGap.Value), float(obj.Kerf.Value)
    method = str(obj.Method)
    if method not in METHODS:
        raise OrigamiError(f"{where}: unknown Method {method!r}")
    if method == "tapered":
        t, side = 0.5 * T, "both"
    else:
        t, side = T, "auto"
    return t, dict(method=method, rho_max=(rho if rho > 0 else None), hinge_gap=gap,
                   kerf=kerf, side=side)


def cut_problem(obj, name="HingeGap", surface=None):
    """The refusal of a ``HingeGap`` plus ``Kerf`` at least as wide as the narrowest panel of
    the source (:func:`~freecad_origami.fabrication.thick.narrowest_panel`, the rule of the
    CLI's ``export --hinge-gap``): it names ``name`` (HingeGap or Kerf), the value and the
    largest value these panels allow; None when the cuts leave material (or the source
    cannot be read: the recompute says why)."""
    from ..fabrication.thick import narrowest_panel
    gap, kerf = float(obj.HingeGap.Value), float(obj.Kerf.Value)
    if not (gap > 0 or kerf > 0):
        return None
    if surface is None:
        try:
            surface = source_surface(obj)
        except OrigamiError:
            return None
    i, width = narrowest_panel(surface)
    if gap + kerf < width:
        return None
    other, value = ("Kerf", kerf) if name == "HingeGap" else ("HingeGap", gap)
    own = gap if name == "HingeGap" else kerf
    less = f" less {other} {value:g} mm" if value > 0 else ""
    return (f"{name} must be below {max(width - value, 0.0):.3g} mm (the narrowest panel, "
            f"panel {i}, is about {width:.3g} mm across{less}), got {own:g} mm")


def thick_panels_of(obj, surface=None):
    """The numpy :class:`~freecad_origami.fabrication.thick.ThickPanels` of ``obj`` (from its
    source in the source's current state, or from ``surface``)."""
    from ..fabrication.thick import thick_panels
    if surface is None:
        surface = source_surface(obj)
    t, kw = parameters(obj)
    msg = cut_problem(obj, "HingeGap" if kw["hinge_gap"] > 0 else "Kerf", surface)
    if msg:         # one line naming the property, not every panel's empty solid
        raise OrigamiError(f"{_where(obj)}: {msg}")
    try:
        return thick_panels(surface, t, **kw)
    except OrigamiError as exc:
        extra = ""
        if kw["rho_max"] is None and isinstance(exc, FoldRangeError):
            extra = (" -- the design's fold range reaches 180 deg (flat-folded targets): "
                     "set RhoMax below 180 deg, e.g. 150")
        if isinstance(exc, FoldRangeError):
            raise FoldRangeError(f"{_where(obj)}: {exc}{extra}",
                                 max_fold_degrees=exc.max_fold_degrees) from None
        raise type(exc)(f"{_where(obj)}: {exc}{extra}") from None


def hinge_pieces_of(obj, surface):
    """The hinge pieces (list of :class:`~freecad_origami.fabrication.hinges.HingePiece`)."""
    from ..fabrication import hinges
    kind = str(obj.Hinges)
    if kind == "none" or len(surface.foldlines) == 0:
        return []
    T = float(obj.Thickness.Value)
    size = float(obj.HingeSize.Value)
    try:
        if kind == "knuckle":
            r = size if size > 0 else 0.5 * T
            return hinges.knuckle_hinges(surface, r, pin_radius=0.4 * r, segments=3,
                                         clearance=0.05 * r)
        width = size if size > 0 else 3.0 * T
        return hinges.membrane_hinges(surface, width, 0.1 * T, end_margin=0.5 * T)
    except OrigamiError as exc:
        raise type(exc)(f"{_where(obj)}: Hinges {kind}: {exc}") from None


def min_clearance(tp, surface):
    """Smallest signed clearance between panel solids of panels sharing no vertex (inf if
    there is no such pair). Pairs are visited by increasing bounding-box gap and the search
    stops once that lower bound exceeds the best clearance found."""
    from ..fabrication.polyhedron import ConvexPart, convex_clearance, aabb_gap
    parts = [[ConvexPart(s) for s in ss] for ss in tp.panel_solids]
    F = len(parts)
    if F < 2:
        return math.inf
    lo = np.array([np.min([p.lo for p in ps], axis=0) for ps in parts])
    hi = np.array([np.max([p.hi for p in ps], axis=0) for ps in parts])
    f, g = np.triu_indices(F, 1)
    gap = np.linalg.norm(np.maximum(np.maximum(lo[f] - hi[g], lo[g] - hi[f]), 0.0), axis=1)
    # panels sharing a vertex touch by construction
    verts = [set(int(v) for v in p) for p in surface.panels]
    order = np.argsort(gap, kind="stable")
    best = math.inf
    for k in order:
        if gap[k] > best:
            break
        a, b = int(f[k]), int(g[k])
        if verts[a] & verts[b]:
            continue
        for A in parts[a]:
            for B in parts[b]:
                c = aabb_gap(A, B)
                if c <= 0:
                    c = convex_clearance(A, B)[0]
                best = min(best, c)
    return best


def build(obj):
    """Compute ``(shape, summary, placement)`` for ``obj`` without changing it."""
    import Part
    from .part_step import polyhedra_to_part_shapes

    surface = source_surface(obj)
    tp = thick_panels_of(obj, surface)
    problems = tp.check()
    if problems:
        raise OrigamiError(f"{_where(obj)}: invalid panel solid: {problems[0]}")
    pieces = hinge_pieces_of(obj, surface)
    try:
        solids = polyhedra_to_part_shapes(tp.solids)
        hinge_solids = polyhedra_to_part_shapes([p.solid for p in pieces]) if pieces else []
    except OrigamiError as exc:
        raise OrigamiError(f"{_where(obj)}: {exc}") from None
    shape = Part.makeCompound(solids + hinge_solids)
    clearance = min_clearance(tp, surface)
    summary = {
        "Status": status_text(obj, tp, len(solids), len(hinge_solids)),
        "NumSolids": len(solids) + len(hinge_solids),
        "NumPanelSolids": len(solids),
        "Volume": float(sum(s.Volume for s in solids + hinge_solids)),
        "MinClearance": float(clearance) if math.isfinite(clearance) else 0.0,
    }
    src = obj.Source
    placement = getattr(src, "Placement", None)
    placement = FreeCAD.Placement(placement) if placement is not None else None
    return shape, summary, placement


def scaled_build(obj, k):
    """``(shape, tp)``: the solids of ``obj`` made from its source scaled by ``k`` (mm per
    model unit, the scale its crease pattern is exported at) with the same Thickness,
    HingeGap, Kerf and hinges in mm, as ``export --fit/--scale --step`` makes them: the parts
    of a STEP that match a DXF cut at that scale. Placed as the object is, its offset scaled."""
    import Part
    from .part_step import polyhedra_to_part_shapes
    s = source_surface(obj)
    surface = s.with_vertices(s.vertices * float(k))
    tp = thick_panels_of(obj, surface)
    pieces = hinge_pieces_of(obj, surface)
    try:
        solids = polyhedra_to_part_shapes(tp.solids)
        solids += polyhedra_to_part_shapes([p.solid for p in pieces]) if pieces else []
    except OrigamiError as exc:
        raise OrigamiError(f"{_where(obj)}: {exc}") from None
    shape = Part.makeCompound(solids)
    pl = FreeCAD.Placement(obj.Placement)
    shape.Placement = FreeCAD.Placement(pl.Base * float(k), pl.Rotation)
    return shape, tp


def status_text(obj, tp, n_panels, n_hinges):
    """"16 panel solids, fold limit 150°" or, for RhoMax 0, "…, fold limit auto (the
    design's fold range: up to 120°)" — the largest fold the bevels allow."""
    rho = np.asarray(tp.rho_max, dtype=float)
    used = float(np.degrees(np.nanmax(rho))) if np.isfinite(rho).any() else 0.0
    if float(obj.RhoMax.Value) > 0:
        limit = f"fold limit {float(obj.RhoMax.Value):g}°"
    else:
        limit = f"fold limit auto (the design's fold range: up to {used:.4g}°)"
    hinges = f", {n_hinges} hinge pieces" if n_hinges else ""
    return f"{n_panels} panel solids{hinges}, {limit}"


# ------------------------------------------------------------------- factory
def default_thickness(surface):
    """A sensible total thickness: 8 % of the mean edge length, rounded to 2 digits."""
    t = 0.08 * float(surface.scale)
    if t <= 0:
        return 1.0
    e = math.floor(math.log10(t)) - 1
    return round(t, -e)


def make_thick_panels(doc, source, thickness=None, method="tapered", rho_max=0.0,
                      hinge_gap=None, kerf=0.0, hinges="none", hinge_size=0.0,
                      name="ThickPanels", label=None):
    """Add an ``OrigamiThickPanels`` on ``source`` to ``doc``, recompute it, return it.

    ``thickness`` None: :func:`default_thickness` of the source. ``rho_max`` in degrees
    (0 = the design's fold range). ``hinge_gap`` None: 5 % of the thickness
    (``fabrication.thick.DEFAULT_GAP_REL``), so panels never touch along their hinges (0 makes
    them touch, which FreeCAD's shape check reports as a self-intersecting compound). On a
    failure the object is removed again and the error raised, so the document is never left
    half-changed.
    """
    surface = surface_of(source)  # a clear error before anything is added
    if thickness is not None:
        thickness = check_number(thickness, "thickness", POSITIVE_MM)
    rho_max = check_number(rho_max or 0.0, "rho_max", RHO_MAX)
    if hinge_gap is not None:
        hinge_gap = check_number(hinge_gap, "hinge_gap", NON_NEGATIVE_MM)
    kerf = check_number(kerf, "kerf", NON_NEGATIVE_MM)
    hinge_size = check_number(hinge_size, "hinge_size", AUTO_MM)
    if method not in METHODS:
        raise OrigamiError(f"unknown thick-panel method {method!r} ({', '.join(METHODS)})")
    if hinges not in HINGES:
        raise OrigamiError(f"unknown hinge kind {hinges!r} ({', '.join(HINGES)})")
    # build() checks first (a failing recompute would print FreeCAD's traceback)
    with OrigamiThickPanels.new_object(doc, name, check=build) as obj:
        obj.Label = label or f"{source.Label} thick"
        obj.Source = source
        obj.Thickness = float(default_thickness(surface) if thickness is None else thickness)
        obj.Method = method
        obj.RhoMax = float(rho_max or 0.0)
        if hinge_gap is None:
            from ..fabrication.thick import DEFAULT_GAP_REL
            hinge_gap = DEFAULT_GAP_REL * float(obj.Thickness.Value)
        obj.HingeGap = float(hinge_gap)
        obj.Kerf = float(kerf)
        obj.Hinges = hinges
        obj.HingeSize = float(hinge_size)
    return obj
