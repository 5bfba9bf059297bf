"""The ``OrigamiDesign`` document object: a design state of paper §3 (vertex coordinates X,
foldline weights W, the active constraint set) stored in a FreeCAD document.

The proxy is stateless: every piece of data lives in a typed property (``dumps`` returns None).

Properties
----------
Group "Design" (inputs)
    ``Base`` (PropertyLink) — the ``OrigamiSurface`` the design was made from (informative: the
    design holds its own copy of the topology, so it keeps working if the base is edited or
    deleted; :func:`reset_from_base` copies it again). A parametric pattern
    (``OrigamiPattern``) as Base is followed: when its parameters change the surface, the
    recompute copies it again and, if the design was solved, solves the new one (the hidden
    ``BaseSignature`` fingerprints the copied surface).
    ``Vertices`` (PropertyVectorList) — X, the designed vertex coordinates.
    ``Weights`` (PropertyFloatList) — W, one w_e = Δρ_e/ℓ_e per foldline (``Surface.foldlines``
    order of the stored topology); empty before the first solve.
    ``PanelSizes``, ``PanelIndices``, ``EdgeVertices``, ``Assignment`` — the topology, stored
    like in ``OrigamiSurface`` (CSR panels, edges as flattened pairs, one FOLD letter per edge).
Group "Constraints" (switches)
    ``Planarity`` (panels with ≥ 4 vertices stay planar, default True), ``Developability``
    (Σθ = 2π at every interior vertex), ``FlatFoldability`` (Kawasaki at every interior vertex),
    ``HoleClosure`` (True: the hole closure rows when the surface has holes — "auto"; False:
    never), ``FlatSecondOrder`` (Eq. 10 instead of Eq. 11, for flat crease patterns; the
    pattern then stays in its plane), ``FixedVertices`` (PropertyIntegerList, pinned at their
    current position), ``Rate`` (reference fold rate c, α = c / ℓ_ref).
Group "Result" (read-only; written by :func:`solve` and the drag)
    ``Residual`` (max |hard residual|, dimensionless, relative to the model size), ``U``
    (objective of §3), ``FirstOrderModes`` (nullity of ∂F/∂W at the current X), ``Rank``
    (numerical rank of the constraint Jacobian C), ``Status`` (one line: "solved: …",
    "failed: …", "not solved"), ``SolveTime`` (seconds), ``ReciprocalSegments``
    (PropertyVectorList, 2 points per foldline, the reciprocal figure, in figure units:
    recomputed by ``execute``), ``ReciprocalClosure`` (relative closure error of the figure).
Hidden
    ``SchemaVersion``; ``Reference`` (PropertyFloatList, saved exactly) — the reference
    quantities of the DesignState: length ℓ_ref, origin (3), plane frame (3 × 3), fixed by the
    solve so that later drag steps see the same constraints (:func:`ref_length`);
    ``BaseSignature`` (a fingerprint of the pattern surface copied from ``Base``).

``execute`` rebuilds ``Shape`` (a compound of the planar panels, like ``OrigamiSurface``) and the
reciprocal figure from ``Vertices`` and ``Weights``. :func:`solve` runs the two-step initial
solution and writes the result in ONE transaction; on failure it writes nothing but ``Status``
(outside any transaction) and raises :class:`~freecad_origami.errors.SolverError`.
:class:`DragSession` is the GUI-free core of the interactive drag (paper §3): picked vertices,
constrained steps, commit as one transaction, cancel.

This module imports FreeCAD (and Part lazily) but nothing from the GUI.
"""
from __future__ import annotations

import math
import time

import numpy as np

import FreeCAD

from ..errors import InvalidSurfaceError, OrigamiError, SolverError
from ..core.recipes import recipe_options
from ..core.surface import Surface
from .. import tolerances as tol
from .feature import Domain, Feature, Prop, output_prop, vec, READ_ONLY, HIDDEN
from .feature import transaction as _transaction, STATUS_MAX
from .topology import panels_of, write_topology as _write_topology

SCHEMA_VERSION = 1
TYPE = "OrigamiDesign"

#: the properties (Feature appends the hidden SchemaVersion)
_PROPERTIES = (
    Prop("App::PropertyLink", "Base", "Design", "The OrigamiSurface this design was made from"),
    Prop("App::PropertyVectorList", "Vertices", "Design", "Designed vertex coordinates X"),
    Prop("App::PropertyFloatList", "Weights", "Design",
         "Foldline weights W (w = fold rate / length), one per foldline; empty before solving"),
    Prop("App::PropertyIntegerList", "PanelSizes", "Topology", "Number of vertices of each panel",
         READ_ONLY),
    Prop("App::PropertyIntegerList", "PanelIndices", "Topology",
         "Vertex indices of all panels, concatenated, counter-clockwise", READ_ONLY),
    Prop("App::PropertyIntegerList", "EdgeVertices", "Topology",
         "Edges as flattened vertex pairs (u < v), aligned with Assignment", READ_ONLY),
    Prop("App::PropertyString", "Assignment", "Topology",
         "One FOLD letter per edge of EdgeVertices (M mountain, V valley, B boundary, ...)"),
    Prop("App::PropertyBool", "Planarity", "Constraints", "Keep panels with 4+ vertices planar",
         default=True),
    Prop("App::PropertyBool", "Developability", "Constraints",
         "Sector angles sum to 360 degrees at every interior vertex"),
    Prop("App::PropertyBool", "FlatFoldability", "Constraints",
         "Kawasaki condition at every interior vertex"),
    Prop("App::PropertyBool", "HoleClosure", "Constraints",
         "Hole closure conditions when the surface has holes (automatic); off: never",
         default=True),
    Prop("App::PropertyBool", "FlatSecondOrder", "Constraints",
         "Flat crease pattern: use the flat-state condition (Eq. 10) and keep the pattern flat"),
    Prop("App::PropertyIntegerList", "FixedVertices", "Constraints",
         "Vertices pinned at their current position"),
    Prop("App::PropertyFloat", "Rate", "Constraints",
         "Reference fold rate c; the weight margin is alpha = c / mean edge length",
         default=1.0, domain=Domain(0.0, above=True, note="the reference fold rate c")),
    output_prop("App::PropertyPrecision", "Residual", "Result",
                "Largest constraint residual (dimensionless, relative to the model size)"),
    output_prop("App::PropertyPrecision", "U", "Result", "Objective U of the initial solution"),
    output_prop("App::PropertyInteger", "FirstOrderModes", "Result",
                "Number of first-order folding modes (weight null space at the current shape)"),
    output_prop("App::PropertyInteger", "Rank", "Result",
                "Numerical rank of the constraint Jacobian"),
    Prop("App::PropertyString", "Status", "Result", "Outcome of the last solve or drag",
         READ_ONLY, output=True, default="not solved"),
    output_prop("App::PropertyFloat", "SolveTime", "Result",
                "Duration of the last solve in seconds"),
    output_prop("App::PropertyVectorList", "ReciprocalSegments", "Result",
                "Reciprocal figure: two points per foldline (figure units: fold rates)"),
    output_prop("App::PropertyPrecision", "ReciprocalClosure", "Result",
                "Relative closure error of the reciprocal figure"),
    Prop("App::PropertyFloatList", "Reference", "Reference",
         "Reference quantities of the design state: length, origin (3), plane frame e1, e2, n "
         "(9); a float list because it is saved exactly", HIDDEN),
    Prop("App::PropertyString", "BaseSignature", "Reference",
         "Fingerprint of the parametric pattern (Base) the topology was copied from", HIDDEN),
)
RESULT_PROPERTIES = ("Residual", "U", "FirstOrderModes", "Rank", "Status", "SolveTime")


class OrigamiDesign(Feature):
    """Proxy of a ``Part::FeaturePython`` holding a design state (see the module docstring).

    Stateless. The module path ``freecad_origami.app.design_object`` and the class name are
    stored in .FCStd files: keep an alias here if either ever moves.
    """

    Type = TYPE
    SCHEMA_VERSION = SCHEMA_VERSION
    PROPERTIES = _PROPERTIES
    Error = InvalidSurfaceError

    def surface(self, obj):
        """The design's Surface (:func:`~freecad_origami.app.topology.surface_of` asks)."""
        return surface_from_design(obj)

    def _compute(self, obj):
        from .surface_object import surface_to_shape
        follow = _pattern_change(obj)
        if follow is not None:
            return follow
        surface = surface_from_design(obj)
        return surface_to_shape(surface), _reciprocal(obj, surface)

    def _write(self, obj, result):
        if result[0] == "follow":
            _follow_pattern(obj, *result[1:])
            return self._write(obj, self._compute(obj))
        shape, (segs, closure) = result
        obj.Shape = shape
        if len(obj.ReciprocalSegments) != len(segs) or _changed(obj.ReciprocalSegments, segs):
            obj.ReciprocalSegments = segs
        if obj.ReciprocalClosure != closure:
            obj.ReciprocalClosure = closure


def _changed(old, new):
    return any((a.x, a.y, a.z) != (b.x, b.y, b.z) for a, b in zip(old, new))


#: bring a restored object to :data:`SCHEMA_VERSION` (idempotent): add missing properties
#: (with their defaults) and reset the editor modes
migrate = OrigamiDesign.migrate
is_design_object = OrigamiDesign.is_instance
set_view_provider_factory = OrigamiDesign.set_view_provider_factory
_where = OrigamiDesign.where


# ---------------------------------------------------------------- conversions
def vertices_array(obj):
    return np.array([(v.x, v.y, v.z) for v in obj.Vertices], dtype=float).reshape(-1, 3)


def surface_from_design(obj, X=None):
    """The :class:`Surface` of the design's stored topology with vertices ``X`` (default:
    ``Vertices``). Raises :class:`InvalidSurfaceError` naming the object and property."""
    where = _where(obj)
    X = vertices_array(obj) if X is None else np.asarray(X, dtype=float)
    panels = panels_of(obj, where, n_vertices=len(X))
    ev = list(obj.EdgeVertices)
    letters = obj.Assignment or ""
    if len(ev) % 2 or (letters and len(letters) != len(ev) // 2):
        raise InvalidSurfaceError(f"{where}: Assignment has {len(letters)} letters for "
                                  f"{len(ev) // 2} EdgeVertices pairs")
    assignment = {(min(ev[2 * i], ev[2 * i + 1]), max(ev[2 * i], ev[2 * i + 1])): c
                  for i, c in enumerate(letters)}
    try:
        return Surface(X, panels, assignment=assignment, orient=False, name=obj.Label)
    except (InvalidSurfaceError, KeyError, ValueError) as exc:
        raise InvalidSurfaceError(f"{where}: {exc}") from None


def write_topology(obj, surface):
    """Copy ``surface`` (topology, assignment and vertices) into the design; clears W."""
    obj.Vertices = [vec(p) for p in surface.vertices]
    _write_topology(obj, surface)
    obj.Weights = []
    obj.Reference = []


def ref_length(obj):
    """The design's reference length ℓ_ref (0 before the first solve)."""
    ref = list(obj.Reference)
    return float(ref[0]) if len(ref) == 13 else 0.0


def design_state_from_object(obj, X=None, W=None, *, fixed=None, developable=None,
                             flat_foldable=None, planarity=None, fresh=False):
    """The :class:`~freecad_origami.core.design.DesignState` stored in ``obj``.

    ``X``/``W`` override the stored coordinates / weights; the other keywords override the
    constraint switches (``fixed``: a list of vertices pinned at their position in X).
    ``fresh=True`` ignores the stored weights and reference quantities (a new solve).
    """
    from ..core.design import DesignState
    surface = surface_from_design(obj, X)
    X = surface.vertices
    Wl = list(obj.Weights) if W is None else list(np.asarray(W, float))
    nf = len(surface.foldlines)
    if fresh or len(Wl) != nf:
        Wl = None
    ref = {}
    rv = np.asarray(list(obj.Reference), dtype=float)
    if not fresh and len(rv) == 13 and rv[0] > 0:
        ref = dict(ref_length=float(rv[0]), origin=rv[1:4].copy(),
                   frame=rv[4:13].reshape(3, 3).copy())
    if not (math.isfinite(obj.Rate) and obj.Rate > 0):
        raise SolverError(f"{_where(obj)}: Rate must be > 0 (the margin alpha = Rate / mean "
                          f"edge length keeps every fold's sign), got {obj.Rate:g}")
    fixed = list(obj.FixedVertices) if fixed is None else list(fixed)
    bad = [v for v in fixed if not 0 <= int(v) < len(X)]
    if bad:
        raise InvalidSurfaceError(f"{_where(obj)}: FixedVertices contains {bad[0]} "
                                  f"(there are {len(X)} vertices)")
    dev = obj.Developability if developable is None else developable
    ff = obj.FlatFoldability if flat_foldable is None else flat_foldable
    pl = obj.Planarity if planarity is None else planarity
    interior = len(surface.interior_vertices) > 0
    try:
        return DesignState(
            surface, X, None if Wl is None else np.asarray(Wl, float),
            holes="auto" if obj.HoleClosure else False, flat=bool(obj.FlatSecondOrder),
            planarity=bool(pl), developable="all" if (dev and interior) else None,
            flat_foldable="all" if (ff and interior) else None,
            fixed={int(v): X[int(v)].copy() for v in fixed} or None,
            rate=float(obj.Rate), **ref)
    except OrigamiError as exc:
        raise SolverError(f"{_where(obj)}: {exc}") from None


def _results(state, rank=None):
    # the count of weight_modes (Tachi, Eq. 10/11 at fixed X) without its dense SVD: 0.03 s
    # against 20 s at 1,024 vertices
    from ..core.weight_nullity import weight_nullity
    try:
        k = int(weight_nullity(state)[0])
    except (OrigamiError, np.linalg.LinAlgError):
        k = -1
    return {"Residual": float(state.max_residual()), "U": float(state.U()),
            "FirstOrderModes": k, "Rank": int(rank) if rank is not None else -1}


def write_design_state(obj, state, *, results=None, status=None):
    """Write X, W and the reference quantities of ``state`` (and result values) into ``obj``
    (no transaction, no recompute)."""
    if state.n_vertices != len(obj.Vertices):
        raise InvalidSurfaceError(f"{_where(obj)}: the state has {state.n_vertices} vertices, "
                                  f"the object {len(obj.Vertices)}")
    obj.Vertices = [vec(p) for p in state.X]
    obj.Weights = [float(w) for w in state.W]
    obj.Reference = ([float(state.ref["length"])]
                     + [float(v) for v in np.asarray(state.ref["origin"]).ravel()]
                     + [float(v) for v in np.asarray(state.ref["frame"]).ravel()])
    for k, v in (results or {}).items():
        setattr(obj, k, v)
    if status is not None:
        obj.Status = status


def _reciprocal(obj, surface):
    """(segment points, relative closure error) of the stored W; empty without weights."""
    W = list(obj.Weights)
    if len(W) != len(surface.foldlines) or not len(W):
        return [], 0.0
    from ..core.reciprocal import reciprocal_figure
    try:
        rf = reciprocal_figure(surface, np.asarray(W, float))
    except OrigamiError:
        return [], 0.0
    pts = [vec(p) for p in rf.segments.reshape(-1, 3)]
    c = rf.relative_closure_error
    return pts, float(c) if math.isfinite(c) else math.inf


# ------------------------------------------------------------------- creation
def make_design_object(doc, base=None, surface=None, name="Design", label=None):
    """Add an ``OrigamiDesign`` to ``doc`` from an ``OrigamiSurface`` ``base`` (linked, its
    surface copied) or from a :class:`Surface`; recompute it and return it (not solved).

    No transaction is opened here (callers do). On failure the object is removed again.
    """
    from .surface_object import surface_from_object, is_surface_object
    if base is not None:
        if not is_surface_object(base):
            raise InvalidSurfaceError(f"'{getattr(base, 'Label', base)}' is not an Origami "
                                      f"surface")
        surface = surface_from_object(base)
    if not isinstance(surface, Surface):
        raise TypeError("make_design_object needs an OrigamiSurface object or a Surface")
    with OrigamiDesign.new_object(doc, name) as obj:
        obj.Label = label or (f"{base.Label} design" if base is not None
                              else f"{surface.name or 'Origami'} design")
        if base is not None:
            obj.Base = base
        write_topology(obj, surface)
        _record_signature(obj, surface)
        obj.FlatSecondOrder = bool(surface.is_flat and len(surface.interior_vertices))
        # the constraints the CLI's ``design --from`` chooses for this surface (one rule,
        # core.recipes.recipe_options): a flat crease pattern stays developable and
        # flat-foldable (Kawasaki) while it is solved and dragged
        opts = recipe_options(surface)
        obj.Developability = opts.get("developable") == "all"
        obj.FlatFoldability = opts.get("flat_foldable") == "all"
    return obj


def _signature(surface):
    """Fingerprint of a surface's vertices, panels and letters (hex digest)."""
    import hashlib
    h = hashlib.sha1(np.ascontiguousarray(surface.vertices, dtype=float).tobytes())
    for panel in surface.panels:
        h.update(np.asarray(panel, dtype=np.int64).tobytes() + b";")
    h.update(np.asarray(surface.edges, dtype=np.int64).tobytes())
    h.update("".join(surface.assignment).encode())
    return h.hexdigest()


def _pattern_change(obj):
    """``("follow", surface, signature)`` when the design's Base is a parametric pattern
    (``OrigamiPattern``) whose surface is no longer the one the design was copied from; else
    None. A design saved before the fingerprint existed records it without a reset."""
    from .pattern_object import is_pattern_object
    from .surface_object import surface_from_object
    base = getattr(obj, "Base", None)
    if base is None or not is_pattern_object(base) or "BaseSignature" not in obj.PropertiesList:
        return None
    surface = surface_from_object(base)
    sig = _signature(surface)
    if sig == obj.BaseSignature:
        return None
    return "follow", (surface if obj.BaseSignature else None), sig


def _follow_pattern(obj, surface, sig):
    """The pattern changed: copy its surface again and, when the design was solved, solve
    the new one (Status says how it went; a failed solve leaves the unsolved copy)."""
    obj.BaseSignature = sig
    if surface is None:                     # first recompute of an older design: record only
        return
    was_solved = str(obj.Status).startswith("solved")
    if len(obj.FixedVertices):
        obj.FixedVertices = []
    write_topology(obj, surface)
    obj.FlatSecondOrder = bool(surface.is_flat and len(surface.interior_vertices))
    obj.Status = "not solved (its pattern changed)"
    if not was_solved:
        return
    from ..core.solver import initial_solution
    t0 = time.perf_counter()
    try:
        res = initial_solution(design_state_from_object(obj, fresh=True))
        if not res.success:
            raise SolverError(res.message)
        results = _results(res.state, res.rank)
    except OrigamiError as exc:
        _set_status(obj, f"not solved (its pattern changed; the solve failed: {exc})")
        return
    results["SolveTime"] = float(time.perf_counter() - t0)
    status = (f"solved after its pattern changed: residual {results['Residual']:.2e}, "
              f"{results['FirstOrderModes']} first-order mode(s)")
    write_design_state(obj, res.state, results=results, status=status)
    FreeCAD.Console.PrintMessage(f"Origami: {obj.Label}: {status}\n")


def reset_from_base(obj):
    """Copy the base surface into the design again (clears W; no transaction)."""
    from .surface_object import surface_from_object
    if obj.Base is None:
        raise InvalidSurfaceError(f"{_where(obj)}: has no Base surface")
    surface = surface_from_object(obj.Base)
    write_topology(obj, surface)
    _record_signature(obj, surface)
    obj.Status = "not solved"


def _record_signature(obj, surface):
    from .pattern_object import is_pattern_object
    base = getattr(obj, "Base", None)
    if base is not None and is_pattern_object(base):
        obj.BaseSignature = _signature(surface)


# ---------------------------------------------------------------------- solve
def solve(obj, *, transaction=True, **solver_options):
    """Run the two-step initial solution (paper §3) on the design and write the result.

    Success: X, W, reference quantities and results are written and the object recomputed in
    ONE transaction ("Solve <label>"); returns the :class:`SolveResult`. Failure (the solver
    does not converge, or the data are inconsistent): nothing but ``Status`` ("failed: …",
    written outside any transaction) changes, the reason goes to the report view and
    :class:`SolverError` is raised.
    """
    from ..core.solver import initial_solution
    doc = obj.Document
    t0 = time.perf_counter()
    try:
        state = design_state_from_object(obj, fresh=True)
        res = initial_solution(state, **solver_options)
        if not res.success:
            raise SolverError(f"{_where(obj)}: {res.message}")
        results = _results(res.state, res.rank)
        if results["FirstOrderModes"] == 0:
            raise SolverError(f"{_where(obj)}: no flexible form found (0 first-order modes)")
    except OrigamiError as exc:
        msg = str(exc)
        FreeCAD.Console.PrintError(f"Origami: solve failed: {msg}\n")
        _set_status(obj, f"failed: {msg}")
        raise SolverError(msg) from None
    dt = time.perf_counter() - t0
    results["SolveTime"] = float(dt)
    status = (f"solved: residual {results['Residual']:.2e}, "
              f"{results['FirstOrderModes']} first-order mode(s), {res.iterations} iterations "
              f"({res.steps} step{'s' if res.steps > 1 else ''}), {dt:.2f} s")
    with _transaction(doc, f"Solve {obj.Label}", enabled=transaction):
        write_design_state(obj, res.state, results=results, status=status)
        obj.touch()
        doc.recompute()
        if not obj.isValid():
            raise SolverError(f"{_where(obj)}: recompute after the solve failed")
    FreeCAD.Console.PrintMessage(f"Origami: {obj.Label}: {status}\n")
    return res


def _set_status(obj, text):
    try:
        obj.Status = text[:STATUS_MAX]
    except Exception:  # a read-only document etc.: the report view has the message
        pass


# ------------------------------------------------------------------ dragging
def neighbourhood_weights(X, picked, radius, fixed=()):
    """(V,) weights of a weighted point-set translation: 1 at the ``picked`` vertices, a
    smooth fall-off (1 − (d/r)²)² with the distance d to the nearest picked vertex inside
    ``radius``, 0 beyond and at ``fixed`` vertices."""
    X = np.asarray(X, dtype=float)
    picked = [int(v) for v in picked]
    w = np.zeros(len(X))
    if radius and radius > 0 and picked:
        d = np.sqrt(((X[:, None, :] - X[picked][None, :, :]) ** 2).sum(axis=2)).min(axis=1)
        t = np.clip(d / radius, 0.0, 1.0)
        w = (1.0 - t * t) ** 2
    w[picked] = 1.0
    if len(fixed):
        w[np.asarray(list(fixed), dtype=np.int64)] = 0.0
    return w


class DragSession:
    """The GUI-free part of the interactive drag (paper §3) on an ``OrigamiDesign``.

    ``begin(picked)`` snapshots the state; each ``step(target)`` runs ONE constrained
    :func:`~freecad_origami.core.solver.drag_step` that moves the primary picked vertex
    towards ``target`` (the other picked vertices translate with it, the neighbourhood with
    the fall-off weights); nothing is written to the document during the drag.
    ``commit()`` writes the state in ONE transaction and recomputes; ``cancel()`` drops it.

    Options (attributes): ``radius`` (neighbourhood radius, model units; 0: only the picked
    vertices), ``fixed`` (vertices pinned), ``developable``, ``flat_foldable``,
    ``planarity`` (None: the object's switches), ``max_step_rel`` (largest displacement per
    step in mean edge lengths; a longer request is clamped, the next step continues),
    ``retries`` (a rejected step is retried with 1/2, 1/4, … of the motion this many times),
    ``max_chord_iterations`` (Newton iterations a step may take with the cached factor of K
    before it refactorises, see :func:`~freecad_origami.core.solver.drag_step`).
    """

    #: a state whose ``max_residual()`` is at most this satisfies its constraints (the
    #: solver's own target)
    residual_threshold = tol.RESIDUAL_REL

    def __init__(self, obj):
        self.obj = obj
        self.radius = 0.0
        self.weights = None  # the neighbourhood fall-off of the drag in progress (begin)
        self.fixed = list(obj.FixedVertices)
        self.developable = None
        self.flat_foldable = None
        self.planarity = None
        self.max_step_rel = 0.25
        self.max_chord_iterations = tol.DRAG_PANEL_CHORD_ITERATIONS
        self.retries = 3
        self.state0 = None
        self.state = None
        self.picked = []
        self.last = None
        self.steps_ok = 0
        self.steps_rejected = 0
        self.limited = False

    # the constraint set may change between drags (panel options): rebuild the state then
    def make_state(self, X=None, W=None):
        obj = self.obj
        return design_state_from_object(
            obj, X, W, fixed=[v for v in self.fixed if v not in self.picked],
            developable=self.developable, flat_foldable=self.flat_foldable,
            planarity=self.planarity)

    def satisfied(self, state):
        """True when ``state`` meets its constraints to :attr:`residual_threshold`."""
        return float(state.max_residual()) <= self.residual_threshold

    @staticmethod
    def reciprocal(state):
        """The reciprocal figure of ``state`` (Tachi, Theorem 1): one node per panel, one
        segment per foldline (panels ``surface.foldline_panels``). Its dual spanning tree
        is made once per surface, so a live display redraws it at every step for little."""
        from ..core.reciprocal import reciprocal_figure
        return reciprocal_figure(state)

    @staticmethod
    def reciprocal_segments(state):
        """The reciprocal figure of ``state`` as segment end points (2E, 3)."""
        return np.asarray(DragSession.reciprocal(state).segments,
                          dtype=float).reshape(-1, 3)

    @property
    def active(self):
        return self.state is not None

    def begin(self, picked):
        picked = [int(v) for v in picked]
        if not picked:
            raise OrigamiError("no vertex picked")
        self.picked = picked
        self.state0 = self.make_state()
        self.state = self.state0
        self.last = None
        self.steps_ok = self.steps_rejected = 0
        self.weights = neighbourhood_weights(self.state.X, picked, self.radius,
                                             [v for v in self.fixed if v not in picked])
        return self.state0

    def step(self, target):
        """One constrained step moving the primary picked vertex towards ``target`` (3,)."""
        from ..core.solver import drag_step, translation
        if self.state is None:
            raise OrigamiError("no drag in progress")
        st = self.state
        d = np.asarray(target, dtype=float).reshape(3) - st.X[self.picked[0]]
        n = float(np.linalg.norm(d))
        lim = self.max_step_rel * st.ref_length
        self.limited = n > lim  # the GUI says so: the vertex lags behind the cursor
        if n > lim:
            d *= lim / n
        if n == 0.0:
            return None
        chords = self.max_chord_iterations
        res = drag_step(st, translation(st, d, self.weights), max_chord_iterations=chords)
        for k in range(self.retries):  # shorter steps where the solution set turns sharply
            if res.success:
                break
            res2 = drag_step(st, translation(st, d * 0.5 ** (k + 1), self.weights),
                             max_chord_iterations=chords)
            if res2.success or k == self.retries - 1:
                res = res2 if res2.success else res
        if res.success:
            self.state = res.state
            self.steps_ok += 1
        else:
            self.steps_rejected += 1
        self.last = res
        return res

    @property
    def moved(self):
        return self.state is not None and self.state is not self.state0

    def commit(self, title="Drag vertices"):
        """Write the dragged state in ONE transaction and recompute; return True if anything
        was written."""
        if not self.moved:
            self.state = self.state0 = None
            return False
        obj, st = self.obj, self.state
        doc = obj.Document
        rank = self.last.rank if self.last is not None else None
        results = _results(st, rank)
        status = (f"dragged: residual {results['Residual']:.2e}, "
                  f"{results['FirstOrderModes']} first-order mode(s)")
        with _transaction(doc, title):
            write_design_state(obj, st, results=results, status=status)
            obj.touch()
            doc.recompute()
        self.state = self.state0 = None
        return True

    def cancel(self):
        """Forget the drag (the document was never touched); return the state before it."""
        st = self.state0
        self.state = self.state0 = None
        return st

