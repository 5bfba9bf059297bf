"""The ``OrigamiPattern`` document object: a parametric pattern (Miura-ori, Kresling tube, …,
see :mod:`freecad_origami.core.patterns`) whose typed properties recompute the surface.

An ``OrigamiPattern`` *is* an origami surface: its proxy derives from
:class:`~freecad_origami.app.surface_object.OrigamiSurface` and keeps that proxy ``Type``, so
everything that takes a surface (designs, thick panels, crease patterns, fold states, the
view provider, the API) takes a pattern as it is, and follows it when a parameter changes.
The surface properties (``Vertices``, ``PanelSizes``, …) are results here: ``execute``
rebuilds them from the parameters (read-only in the property editor).

Properties
----------
``PatternKind`` (enumeration, group "Pattern")
    One of :func:`~freecad_origami.core.patterns.pattern_names`.
one property per parameter of the kind (group "Pattern")
    ``Rows``, ``Columns`` (integers), ``Angle`` (degrees), ``Fold`` (fold state), lengths …;
    list parameters are float lists (empty: the default). Changing the kind adds the new
    kind's parameters (with their defaults) and hides the others.
``Scale`` (length)
    Model size of one pattern unit (the generators' unit lengths), default 10 mm.
``FlatFoldable``, ``RigidFoldable``, ``BendingOnly``, ``DegreesOfFreedom``, ``Claim``
    (group "Claim", read-only) What the pattern can do (:class:`~.core.patterns.Claim`;
    ``DegreesOfFreedom`` −1 when only a lower bound is known, given in ``Claim``).

A bad parameter value is refused in the property editor with one line in the report view
(the previous value stays); a recompute that fails leaves the object as it was.
This module imports FreeCAD but nothing from the GUI.
"""
from __future__ import annotations

import math

import FreeCAD

from ..core import patterns as P
from ..errors import InvalidSurfaceError, OrigamiError
from .feature import (LENGTH, READ_ONLY, Domain, Prop, add_properties, output_prop,
                      retype_numbers)
from .surface_object import _PROPERTIES as _SURFACE_PROPERTIES
from .surface_object import OrigamiSurface, surface_to_shape, write_surface

__all__ = ["OrigamiPattern", "make_pattern_object", "is_pattern_object", "parameter_property",
           "pattern_values"]

_TYPES = {"int": "App::PropertyInteger", "float": "App::PropertyFloat",
          "floats": "App::PropertyFloatList"}
ANGLE = "App::PropertyAngle"

#: the surface's data, written by execute (Prop_Output, read-only)
_RESULTS = tuple(p._replace(output=True, mode=READ_ONLY) if p.group == "Origami" else p
                 for p in _SURFACE_PROPERTIES if p.name != "SourceFile")

_PROPERTIES = (
    Prop("App::PropertyEnumeration", "PatternKind", "Pattern", "The kind of pattern",
         items=tuple(P.pattern_names()), default="miura"),
    Prop(LENGTH, "Scale", "Pattern",
         "Model length of one pattern unit (the lengths below are in these units)",
         default=10.0),
    output_prop("App::PropertyBool", "FlatFoldable", "Claim",
                "The crease pattern folds flat (developable and Kawasaki at every vertex)"),
    output_prop("App::PropertyBool", "RigidFoldable", "Claim",
                "Folds with rigid panels (checked by the bar-and-joint analysis)"),
    output_prop("App::PropertyBool", "BendingOnly", "Claim",
                "Folding needs the panels to bend"),
    output_prop("App::PropertyInteger", "DegreesOfFreedom", "Claim",
                "Degrees of freedom of the rigid folding motion (-1: see Claim)"),
    output_prop("App::PropertyString", "Claim", "Claim", "What the pattern can do, in words"),
) + _RESULTS


def parameter_property(name):
    """Property name of a pattern parameter: ``angle_start`` → ``AngleStart``."""
    return "".join(part[:1].upper() + part[1:] for part in name.split("_"))


def _is_degrees(param):
    return param.kind == "float" and "(degrees" in param.doc


#: parameter properties that are an angle in degrees for every kind that has them: typed
#: App::PropertyAngle (the editor shows °). ``Fold`` is not among them: a fraction of the
#: fold for the Miura-ori and the tube, degrees for others. Lengths (``A``, ``B``, …) are in
#: pattern units (multiples of ``Scale``), not mm: plain numbers.
_ANGLE_PROPERTIES = frozenset(
    name for name in {parameter_property(p.name) for k in P.pattern_names()
                      for p in P.pattern_kind(k).params}
    if all(_is_degrees(p) for k in P.pattern_names() for p in P.pattern_kind(k).params
           if parameter_property(p.name) == name))


def _param_type(param):
    prop = parameter_property(param.name)
    return ANGLE if prop in _ANGLE_PROPERTIES else _TYPES[param.kind]


def _param_props(kind):
    return [Prop(_param_type(p), parameter_property(p.name), "Pattern", p.doc,
                 default=list(p.default) if p.kind == "floats" else p.default)
            for p in P.pattern_kind(kind).params]


def _number(v):
    """A property's value as the generators take it (a Quantity's number)."""
    return float(v.Value) if hasattr(v, "Value") else v


_ALL_PARAMETER_PROPERTIES = tuple(dict.fromkeys(
    [parameter_property(p.name) for k in P.pattern_names() for p in P.pattern_kind(k).params]
    + ["Scale"]))


def _parameter_problem(param, prop, value):
    """The refusal of ``value`` for the parameter property ``prop`` in the words of every
    property refusal ("Rows must be an integer in [1, 200], got 0"), or None when the
    parameter's range takes it (its type and combinations are the pattern's to check)."""
    lo = param.lo if math.isfinite(param.lo) else None
    hi = param.hi if math.isfinite(param.hi) else None
    unit = "°" if parameter_property(param.name) in _ANGLE_PROPERTIES else ""
    domain = Domain(lo, hi, above=param.open_lo, below=param.open_hi, unit=unit)
    items = list(enumerate(value)) if param.kind == "floats" else [(None, value)]
    for i, v in items:
        try:
            v = float(v)
        except (TypeError, ValueError):
            return None
        if math.isfinite(v) and not domain.contains(v):
            name = prop if i is None else f"{prop}[{i}]"
            kind = "an integer " if param.kind == "int" else ""
            return f"{name} must be {kind}{domain.range_text()}, got {domain.shown(v)}"
    return None


def pattern_values(obj):
    """The checked parameter values of the object's current kind (InvalidSurfaceError)."""
    kind = P.pattern_kind(obj.PatternKind)
    given = {}
    for p in kind.params:
        prop = parameter_property(p.name)
        if prop in obj.PropertiesList:
            v = getattr(obj, prop)
            given[p.name] = tuple(v) if p.kind == "floats" else _number(v)
            problem = _parameter_problem(p, prop, given[p.name])
            if problem:
                raise InvalidSurfaceError(f"{OrigamiPattern.where(obj)}: {problem}")
    try:
        return kind.values(given)
    except InvalidSurfaceError as exc:
        raise InvalidSurfaceError(f"{OrigamiPattern.where(obj)}: {exc}") from None


def _build(obj):
    values = pattern_values(obj)
    try:
        surface = P.make_pattern(obj.PatternKind, **values)
    except OrigamiError as exc:
        raise type(exc)(f"{OrigamiPattern.where(obj)}: {exc}") from None
    scale = float(obj.Scale.Value)
    if not scale > 0:
        raise InvalidSurfaceError(f"{OrigamiPattern.where(obj)}: Scale must be > 0, "
                                  f"got {scale:g} mm")
    return surface.with_vertices(surface.vertices * scale), values


def _check_parameters(obj):
    try:
        _build(obj)
    except OrigamiError as exc:
        return str(exc).split(": ", 1)[-1]
    return None


class OrigamiPattern(OrigamiSurface):
    """Proxy of a parametric pattern (see the module docstring). ``Type`` stays
    ``OrigamiSurface`` on purpose; tell patterns apart with :func:`is_pattern_object`.
    The module path and class name are stored in .FCStd files."""

    PROPERTIES = _PROPERTIES
    SCHEMA_VERSION = 1
    Error = InvalidSurfaceError
    Kind = "OrigamiPattern"
    #: every parameter property (of any kind) and Scale: a value that makes the current
    #: kind's pattern invalid is put back, with one line in the report view
    CHECKS = {name: _check_parameters for name in _ALL_PARAMETER_PROPERTIES}

    def __init__(self, obj, kind="miura"):
        super().__init__(obj)
        obj.PatternKind = kind
        self.sync_parameters(obj)

    @classmethod
    def where(cls, obj):
        return f"OrigamiPattern '{obj.Label}'"

    def onChanged(self, obj, prop):
        if prop == "PatternKind":
            doc = getattr(obj, "Document", None)
            if not getattr(doc, "Restoring", False):
                self.sync_parameters(obj)
        else:
            super().onChanged(obj, prop)

    def onDocumentRestored(self, obj):
        super().onDocumentRestored(obj)
        self.sync_parameters(obj)

    @staticmethod
    def sync_parameters(obj):
        """Add the current kind's parameter properties (defaults), show them, hide the rest."""
        kind = obj.PatternKind
        mine = _param_props(kind)
        retype_numbers(obj, mine)     # a file of an older layout: Angle was a float
        add_properties(obj, mine)
        # a value kept from another kind that this kind refuses (e.g. Fold, a fraction for
        # the Miura-ori, degrees for the waterbomb) goes back to this kind's default
        for p, prop in zip(P.pattern_kind(kind).params, mine):
            value = _number(getattr(obj, prop.name))
            try:
                p.check(tuple(value) if p.kind == "floats" else value)
            except InvalidSurfaceError:
                setattr(obj, prop.name, prop.default)
        names = {p.name for p in mine}
        for name in set(_ALL_PARAMETER_PROPERTIES) - names - {"Scale"}:
            if name in obj.PropertiesList:
                obj.setEditorMode(name, 2)

    def _compute(self, obj):
        surface, values = _build(obj)
        return surface, surface_to_shape(surface), P.pattern_kind(obj.PatternKind).claim(values)

    def _write(self, obj, result):
        surface, shape, claim = result
        write_surface(obj, surface)
        super()._write(obj, (surface, shape))
        out = {"FlatFoldable": bool(claim.flat_foldable),
               "RigidFoldable": bool(claim.rigid_foldable),
               "BendingOnly": bool(claim.bending_only),
               "DegreesOfFreedom": int(claim.dof) if claim.dof is not None else -1,
               "Claim": claim.sentence()}
        for k, v in out.items():
            if getattr(obj, k) != v:
                setattr(obj, k, v)


def is_pattern_object(obj):
    """True for an ``OrigamiPattern`` document object."""
    return isinstance(getattr(obj, "Proxy", None), OrigamiPattern)


def make_pattern_object(doc, kind, name="Pattern", label=None, scale=None, **parameters):
    """Add an ``OrigamiPattern`` of ``kind`` with ``parameters`` (names as in
    :mod:`freecad_origami.core.patterns`, e.g. ``rows=6``), recompute it and return it.

    The parameters are checked before anything is added (one clear
    :class:`~freecad_origami.errors.InvalidSurfaceError`); a failing recompute removes the
    object again."""
    k = P.pattern_kind(kind)
    values = k.values(parameters)
    P.make_pattern(kind, **values)                  # refuse bad combinations up front
    if scale is not None and not float(scale) > 0:
        raise InvalidSurfaceError(f"make_pattern: scale must be > 0, got {scale!r}")
    with OrigamiPattern.new_object(doc, name) as obj:
        obj.Proxy._refusing = True                # checked together above, not one by one
        try:
            obj.PatternKind = k.name              # adds the kind's parameter properties
            obj.Label = label or k.name
            if scale is not None:
                obj.Scale = float(scale)
            for p in k.params:
                v = values[p.name]
                setattr(obj, parameter_property(p.name), list(v) if p.kind == "floats" else v)
        finally:
            obj.Proxy._refusing = False
    return obj
