"""What every Origami document object shares: the base class of the FeaturePython proxies.

A proxy class lists its properties in ONE table of :class:`Prop` rows and derives from
:class:`Feature`, which provides

* adding the missing properties with their defaults, enumeration items and editor modes
  (idempotent; a hidden ``SchemaVersion`` property is appended to every table),
* ``onDocumentRestored`` → :meth:`Feature.migrate` (add what is missing, reset enumerations,
  the :meth:`Feature._upgrade` hook for older layouts, then the current schema version),
* ``execute`` → ``_compute`` (may raise :class:`~freecad_origami.errors.OrigamiError`: one line
  ``Origami: <message>`` in the report view, no traceback, the reason in ``Status`` when the
  object has one; FreeCAD marks the object invalid and keeps the previous shape) then
  ``_write``,
* stateless serialization (``dumps``/``loads`` return None),
* :func:`transaction`, the one open / commit / abort of an undoable step,
* the type check :meth:`Feature.is_instance`, the GUI's view-provider factory, and
  :meth:`Feature.new_object`, which adds an object and recomputes it or removes it again, so a
  failure never leaves a half-made object in the document.

The subclass keeps its own module and class name: those are what FreeCAD stores in .FCStd
files. This module imports FreeCAD but nothing from the GUI.
"""
from __future__ import annotations

import contextlib
import math
import sys
from typing import NamedTuple

import numpy as np

import FreeCAD

from ..errors import OrigamiError, RecomputeError

#: editor modes (``obj.setEditorMode``)
NORMAL, READ_ONLY, HIDDEN = 0, 1, 2
#: Prop_Output: writing such a property in execute() does not touch the object again
PROP_OUTPUT = 8


class Domain(NamedTuple):
    """The values a number accepts: finite, at least / above ``minimum``, at most / below
    ``maximum`` (None: no bound). The ONE place a numeric property's or an API argument's
    range is stated: :meth:`problem` gives the refusal, naming the property and the value."""

    minimum: float = None
    maximum: float = None
    #: the minimum itself is refused (> minimum)
    above: bool = False
    #: the maximum itself is refused (< maximum)
    below: bool = False
    #: shown with the bounds and the value ("mm", "°", "s", "")
    unit: str = ""
    #: what a special value means, shown in the message ("0: automatic")
    note: str = ""

    def shown(self, v):
        """``v`` with the unit, as messages show it."""
        if self.unit in ("", "°"):
            return f"{v:g}{self.unit}"
        return f"{v:g} {self.unit}"

    def range_text(self):
        """"> 0 mm", ">= 0 mm", "in [0°, 180°)", …"""
        lo, hi = self.minimum, self.maximum
        if lo is not None and hi is not None:
            return (f"in {'(' if self.above else '['}{self.shown(lo)}, {self.shown(hi)}"
                    f"{')' if self.below else ']'}")
        if lo is not None:
            return f"{'>' if self.above else '>='} {self.shown(lo)}"
        if hi is not None:
            return f"{'<' if self.below else '<='} {self.shown(hi)}"
        return "finite"

    def contains(self, v):
        if not math.isfinite(v):
            return False
        lo, hi = self.minimum, self.maximum
        if lo is not None and (v <= lo if self.above else v < lo):
            return False
        if hi is not None and (v >= hi if self.below else v > hi):
            return False
        return True

    def problem(self, name, value):
        """The refusal of ``value`` for ``name`` ("Kerf must be >= 0 mm, got -1 mm"), or
        None when it is in the domain."""
        v = float(getattr(value, "Value", value))
        if self.contains(v):
            return None
        note = f" ({self.note})" if self.note else ""
        if not math.isfinite(v):
            return f"{name} must be finite{note}, got {v}"
        return f"{name} must be {self.range_text()}{note}, got {self.shown(v)}"


def check_number(value, name, domain=None, *, positive=False, minimum=None, maximum=None,
                 unit="mm"):
    """``float(value)`` of an argument of the Python API, checked against ``domain`` (or a
    :class:`Domain` made of ``positive`` (> 0), ``minimum`` (>=) and ``maximum`` (<)): a
    clear :class:`~freecad_origami.errors.OrigamiError` naming ``name`` for the wrong type,
    NaN, inf or a value outside it."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise OrigamiError(f"{name} must be a number, got {type(value).__name__} {value!r}")
    if domain is None:
        if positive:
            minimum = 0.0
        domain = Domain(minimum, maximum, above=positive, below=maximum is not None,
                        unit=unit)
    msg = domain.problem(name, value)
    if msg:
        raise OrigamiError(msg)
    return float(value)


#: the property type of an input length: App::PropertyDistance keeps the sign of what is
#: typed, so a negative value reaches the property's :class:`Domain` and is refused with a
#: message (App::PropertyLength turns it into 0 without a word)
LENGTH = "App::PropertyDistance"
#: the domains the objects' tables share
POSITIVE_MM = Domain(0.0, above=True, unit="mm")
NON_NEGATIVE_MM = Domain(0.0, unit="mm")
AUTO_MM = Domain(0.0, unit="mm", note="0: automatic")
POSITIVE_S = Domain(0.0, above=True, unit="s")


class Prop(NamedTuple):
    """One property of a proxy's table."""

    type: str
    name: str
    group: str
    tooltip: str
    mode: int = NORMAL
    #: a result (Prop_Output), written by ``execute``
    output: bool = False
    #: value set when the property is added (None: FreeCAD's default); for an enumeration,
    #: the selected item
    default: object = None
    #: the items of an ``App::PropertyEnumeration``
    items: tuple = ()
    #: the values a number property accepts (:class:`Domain`): a value outside is refused
    #: in the property editor (see :meth:`Feature.refuse_bad_value`)
    domain: Domain = None


def output_prop(type, name, group, tooltip, mode=READ_ONLY):
    """A result property (Prop_Output, read-only unless ``mode`` says otherwise)."""
    return Prop(type, name, group, tooltip, mode, output=True)


def surface_outputs(group, vertices_tooltip, mode=READ_ONLY):
    """The surface properties as results of ``group`` (Vertices, PanelSizes, PanelIndices,
    EdgeVertices, Assignment; :data:`~freecad_origami.app.topology.SOURCE_PROPERTIES`): what
    an object carries to be the ``Source`` of thick panels, crease patterns and fold states.
    One table for every object that computes a surface (the fit, the fold state)."""
    return (
        output_prop("App::PropertyVectorList", "Vertices", group, vertices_tooltip, mode),
        output_prop("App::PropertyIntegerList", "PanelSizes", group,
                    "Number of vertices of each panel", mode),
        output_prop("App::PropertyIntegerList", "PanelIndices", group,
                    "Vertex indices of all panels, concatenated, counter-clockwise", mode),
        output_prop("App::PropertyIntegerList", "EdgeVertices", group,
                    "Edges as flattened vertex pairs (u < v), aligned with Assignment", mode),
        output_prop("App::PropertyString", "Assignment", group,
                    "One FOLD letter per edge of EdgeVertices", mode),
    )


def check_domains(obj, table, names, where):
    """Raise :class:`~freecad_origami.errors.OrigamiError` ("<where>: Kerf must be >= 0 mm,
    got -1 mm") for the first property of ``names`` whose value is outside its domain in
    ``table`` (a recompute's check of the same rules the property editor applies)."""
    rows = {p.name: p for p in table}
    for name in names:
        msg = rows[name].domain.problem(name, getattr(obj, name))
        if msg:
            raise OrigamiError(f"{where}: {msg}")


def domain_checks(table):
    """{name: check(obj)} of the rows of ``table`` with a :class:`Domain`: the check gives
    the refusal naming the property and the value (None when the value is in the domain)."""
    def check(p):
        return lambda obj: p.domain.problem(p.name, getattr(obj, p.name))
    return {p.name: check(p) for p in table if p.domain is not None}


SCHEMA_PROPERTY = Prop("App::PropertyInteger", "SchemaVersion", "Base",
                       "Layout version of this object's properties (for migrations)", HIDDEN)


def add_properties(obj, table):
    """Add the properties of ``table`` that ``obj`` lacks (with their enumeration items and
    defaults) and set every editor mode (idempotent)."""
    have = set(obj.PropertiesList)
    for p in table:
        if p.name not in have:
            obj.addProperty(p.type, p.name, p.group, p.tooltip, PROP_OUTPUT if p.output else 0)
            if p.items:
                setattr(obj, p.name, list(p.items))
            if p.default is not None:
                setattr(obj, p.name, p.default)
        obj.setEditorMode(p.name, p.mode)


#: property types holding one float (their value converts between them)
_NUMBER_TYPES = {"App::PropertyFloat", "App::PropertyPrecision", "App::PropertyAngle",
                 "App::PropertyLength", "App::PropertyDistance", "App::PropertyVolume"}


def retype_numbers(obj, table):
    """A number property saved with another number type than ``table`` now gives (e.g. a
    float that became an angle with its unit) is added again with the new type, value kept."""
    for p in table:
        if p.name not in obj.PropertiesList or p.type not in _NUMBER_TYPES:
            continue
        old = obj.getTypeIdOfProperty(p.name)
        if old == p.type or old not in _NUMBER_TYPES:
            continue
        value = getattr(obj, p.name)
        value = float(getattr(value, "Value", value))
        obj.removeProperty(p.name)
        obj.addProperty(p.type, p.name, p.group, p.tooltip, PROP_OUTPUT if p.output else 0)
        setattr(obj, p.name, value)


def reset_enumerations(obj, table):
    """Give every enumeration of ``table`` its current items, keeping the selected one when it
    is still an item (else the first)."""
    for p in table:
        items = list(p.items)
        if items and list(obj.getEnumerationsOfProperty(p.name)) != items:
            cur = getattr(obj, p.name)
            setattr(obj, p.name, items)
            setattr(obj, p.name, cur if cur in items else items[0])


def vec(p):
    """A ``FreeCAD.Vector`` of a 3-sequence."""
    return FreeCAD.Vector(float(p[0]), float(p[1]), float(p[2]))


def _shown(value):
    """A property value as the property editor shows it (a Quantity with its unit)."""
    q = getattr(value, "UserString", None)
    return q if q is not None else repr(value)


@contextlib.contextmanager
def transaction(doc, title, commit_on=(), enabled=True):
    """``with transaction(doc, "Title"):`` one undoable step of ``doc``.

    Commits when the block ends normally and aborts (the document as before) when it raises,
    except for the exception types in ``commit_on``: those commit what the block did, then
    propagate (``make_and_solve`` keeps the unsolved design when the solve raises
    :class:`~freecad_origami.errors.SolverError`). ``enabled=False`` runs the block inside a
    transaction the caller already holds open. Yields ``doc``.
    """
    if not enabled:
        yield doc
        return
    doc.openTransaction(title)
    try:
        yield doc
    except BaseException as exc:
        if commit_on and isinstance(exc, commit_on):
            doc.commitTransaction()
        else:
            doc.abortTransaction()
        raise
    doc.commitTransaction()


#: longest ``Status`` text written (the property editor shows one line)
STATUS_MAX = 2000

# ---- a failed recompute: one line, no traceback
# FreeCAD prints an exception raised out of a proxy's execute() with its Python traceback
# (0.20; 1.0 adds its own "<Label>: <message>" log line), formatted by the traceback module,
# which honours sys.tracebacklimit (both versions, tested in tests/app). For an
# expected error (RecomputeError) execute() sets the limit to 0 just before raising, with a
# profile hook that puts the old limit (and the old hook) back at the first Python call that
# is not FreeCAD formatting this error: a real bug anywhere afterwards keeps its traceback.
_NO_LIMIT = object()
_quiet = []  # [(old limit, old profile hook)] while a quiet error is on its way out
#: the code that formats the error (its calls keep the limit at 0): the traceback module, and
#: the import that fetches it, which in the GUI goes through PySide's ``__import__`` hook
#: (shibokensupport, 0.20.2 and 1.0) -- without these the GUI printed the traceback
_FORMATTING = ("traceback.py", "linecache.py", "errors.py")
_FORMATTING_IN = ("shibokensupport", "<frozen importlib")


def quiet_traceback():
    """Print the next exception out of execute() without its traceback (see above)."""
    if not _quiet:
        _quiet.append((getattr(sys, "tracebacklimit", _NO_LIMIT), sys.getprofile()))
        sys.setprofile(_until_next_call)
    sys.tracebacklimit = 0


def restore_tracebacks():
    """Undo :func:`quiet_traceback` (idempotent)."""
    if not _quiet:
        return
    old, hook = _quiet.pop()
    sys.setprofile(hook)
    if old is _NO_LIMIT:
        if hasattr(sys, "tracebacklimit"):
            del sys.tracebacklimit
    else:
        sys.tracebacklimit = old


def _until_next_call(frame, event, arg):
    if event != "call":
        return
    name = frame.f_code.co_filename
    if not (name.endswith(_FORMATTING) or any(part in name for part in _FORMATTING_IN)):
        restore_tracebacks()


#: proxy Type → factory(view_object), registered by the GUI (app/ never imports it)
_VIEW_PROVIDER_FACTORIES = {}

#: where a refused value's report line goes (:meth:`Feature.refuse_bad_value`): empty, it is
#: printed at once (freecadcmd, macros). The GUI registers one object with ``report(key,
#: text)`` and ``accepted(key)``: FreeCAD's property editor commits a quantity at every
#: keystroke ("5", "50", "500", "500 m", "500 mm"), so the GUI prints only the refusal still
#: standing when the typing has stopped (``key``: document, object and property names).
_REFUSAL_SINK = []


def set_refusal_sink(sink):
    """Register (or, with None, remove) the GUI's sink of refusal lines (see above)."""
    _REFUSAL_SINK[:] = [] if sink is None else [sink]


def print_refusal(text):
    """The one report-view line of a refused value."""
    FreeCAD.Console.PrintError(f"Origami: {text}\n")


class Stateless:
    """Nothing of the proxy is saved: ``dumps``/``loads`` return None (for document objects
    and view providers alike; all data lives in typed properties)."""

    def dumps(self):
        return None

    def loads(self, state):
        return None

    # 0.20.2 calls __getstate__/__setstate__, 1.x prefers dumps/loads
    __getstate__ = dumps
    __setstate__ = loads


class Feature(Stateless):
    """Stateless proxy base of a ``Part::FeaturePython`` (see the module docstring).

    Subclasses set ``Type``, ``PROPERTIES`` (a tuple of :class:`Prop`), ``SCHEMA_VERSION``,
    ``Error`` (raised when the recompute of a new object fails) and define
    ``_compute(obj)`` / ``_write(obj, result)``.
    """

    Type = None
    SCHEMA_VERSION = 1
    PROPERTIES = ()
    Error = OrigamiError

    def __init__(self, obj):
        add_properties(obj, self.properties())
        obj.SchemaVersion = self.SCHEMA_VERSION
        obj.Proxy = self

    @classmethod
    def properties(cls):
        return tuple(cls.PROPERTIES) + (SCHEMA_PROPERTY,)

    # ------------------------------------------------------------ lifecycle
    def onDocumentRestored(self, obj):
        self.migrate(obj)

    def execute(self, obj):
        # compute everything first, then write: a failure leaves the object unchanged
        restore_tracebacks()
        self.__dict__.pop("_printed", None)
        try:
            result = self._compute(obj)
        except OrigamiError as exc:
            self._failed(obj, exc)
            # raising makes FreeCAD mark the object invalid and keep the previous Shape; it
            # prints "Origami: <message>" (RecomputeError) as the one line, no traceback
            quiet_traceback()
            raise RecomputeError(str(exc), cause=exc) from None
        self._write(obj, result)

    def _failed(self, obj, exc):
        """Say why the recompute failed in the object's ``Status`` (when it has one)."""
        if "Status" in obj.PropertiesList:
            try:
                obj.Status = f"recompute failed: {exc}"[:STATUS_MAX]
            except Exception:  # a read-only document: the report view has the message
                pass

    def _compute(self, obj):
        raise NotImplementedError

    def _write(self, obj, result):
        raise NotImplementedError

    # ------------------------------------------------------ refused inputs
    #: property name → ``check(obj) -> message or None`` for the inputs a user edits in the
    #: property editor whose rule is more than a range (the ranges are the ``domain`` of the
    #: properties' :class:`Prop` rows); a value a check refuses is put back (see
    #: :meth:`onChanged`)
    CHECKS = {}

    @classmethod
    def checks(cls):
        """{property: check(obj)}: one per property with a :class:`Domain` in the table,
        then :attr:`CHECKS` (which may add to or replace them)."""
        cached = cls.__dict__.get("_checks")
        if cached is None:
            cached = domain_checks(cls.properties())
            cached.update(cls.CHECKS)
            cls._checks = cached
        return cached

    def onBeforeChange(self, obj, prop):
        if prop in self.checks():
            try:
                old = getattr(obj, prop)
            except Exception:
                return
            self.__dict__.setdefault("_before", {})[prop] = old

    def onChanged(self, obj, prop):
        if prop in self.checks():
            self.refuse_bad_value(obj, prop)

    def refuse_bad_value(self, obj, prop):
        """A value of ``prop`` that its check refuses is put back to the value before the
        change, with ONE line in the report view (no traceback, no failed recompute): the
        property editor then shows what the object really uses. Returns the message or None.

        The property editor commits a typed value more than once (on the change, again on
        Return or when it closes): the same refusal again, with nothing accepted in between,
        is not printed again. Nothing is checked while the document is restoring or undoing,
        nor when the previous value was refused too (a property being filled in for the
        first time)."""
        before = self.__dict__.get("_before", {})
        if prop not in before:
            return None
        old = before.pop(prop)
        doc = getattr(obj, "Document", None)
        if doc is None or getattr(doc, "Restoring", False) or getattr(doc, "Transacting", False):
            return None
        if getattr(self, "_refusing", False):
            return None
        check = self.checks()[prop]
        msg = check(obj)
        key = (getattr(doc, "Name", ""), getattr(obj, "Name", ""), prop)
        if not msg:
            self.__dict__.pop("_printed", None)   # accepted: a later refusal is news
            for sink in _REFUSAL_SINK:
                sink.accepted(key)                # a refusal typed on the way is not
            return None
        self._refusing = True
        try:
            new = getattr(obj, prop)
            setattr(obj, prop, old)
            if check(obj):  # the old value was not valid either: keep the new one
                setattr(obj, prop, new)
                return None
        except Exception:
            return None
        finally:
            self._refusing = False
        text = f"{self.where(obj)}: {msg}; {prop} stays {_shown(getattr(obj, prop))}"
        if self.__dict__.get("_printed") != text:
            if _REFUSAL_SINK:
                _REFUSAL_SINK[0].report(key, text)
            else:
                print_refusal(text)
            self.__dict__["_printed"] = text
        self.__dict__["last_refusal"] = text
        return text

    # ------------------------------------------------------------ migration
    @classmethod
    def migrate(cls, obj):
        """Bring an object restored from an older file to ``SCHEMA_VERSION`` (idempotent):
        add the missing properties (with their defaults), reset enumerations and editor
        modes, run :meth:`_upgrade`."""
        had = set(obj.PropertiesList)
        version = obj.SchemaVersion if "SchemaVersion" in had else 0
        table = cls.properties()
        retype_numbers(obj, table)
        add_properties(obj, table)
        reset_enumerations(obj, table)
        cls._upgrade(obj, version, had)
        if obj.SchemaVersion != cls.SCHEMA_VERSION:
            obj.SchemaVersion = cls.SCHEMA_VERSION

    @classmethod
    def _upgrade(cls, obj, version, had):
        """Convert the data of a file of schema ``version`` (``had``: its property names)."""

    # ------------------------------------------------------------- helpers
    @classmethod
    def is_instance(cls, obj):
        """True for a document object with this proxy type."""
        return getattr(getattr(obj, "Proxy", None), "Type", None) == cls.Type

    @classmethod
    def where(cls, obj):
        """How messages name the object: ``Type 'Label'``."""
        return f"{cls.Type} '{obj.Label}'"

    @classmethod
    def read_source(cls, obj, read, link="an origami surface"):
        """``read(obj.Source)``, its error prefixed with the object and "Source:"; an empty
        link raises :class:`OrigamiError` saying what to link (``link``)."""
        if obj.Source is None:
            raise OrigamiError(f"{cls.where(obj)}: Source is empty (link {link})")
        try:
            return read(obj.Source)
        except OrigamiError as exc:
            raise type(exc)(f"{cls.where(obj)}: Source: {exc}") from None

    @classmethod
    def set_view_provider_factory(cls, factory):
        """Register ``factory(view_object)`` that attaches the GUI view provider to new
        objects of this type."""
        _VIEW_PROVIDER_FACTORIES[cls.Type] = factory

    @classmethod
    @contextlib.contextmanager
    def new_object(cls, doc, name, check=None):
        """``with Proxy.new_object(doc, name) as obj:`` fill in ``obj``'s properties.

        Adds a ``Part::FeaturePython`` with this proxy; after the block attaches the view
        provider (GUI up and registered), runs ``check(obj)`` (a clear error instead of a
        recompute traceback), recomputes the object and raises ``Error`` if it is not
        valid. On any exception, in the block or after it, the object is removed again.
        """
        obj = doc.addObject("Part::FeaturePython", name)
        try:
            cls(obj)
            yield obj
            factory = _VIEW_PROVIDER_FACTORIES.get(cls.Type)
            if FreeCAD.GuiUp and factory is not None:
                factory(obj.ViewObject)
            if check is not None:
                check(obj)
            doc.recompute([obj])
            if not obj.isValid():
                raise cls.Error(f"{cls.where(obj)}: recompute failed")
        except Exception:
            doc.removeObject(obj.Name)
            raise
