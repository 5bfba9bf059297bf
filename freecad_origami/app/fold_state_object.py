"""The ``OrigamiFoldState`` document object: one state of the rigid folding motion of a
surface or design, chosen by the driving fold angle.

The proxy is stateless; all data live in typed properties (``dumps`` returns None).

Properties
----------
Group "FoldState" (inputs)
    ``Source`` (PropertyLink) — an ``OrigamiSurface`` or ``OrigamiDesign``.
    ``FoldAngle`` (PropertyAngle) — the driving foldline's fold angle (degrees, valley +).
Group "Result" (read-only)
    ``Frames`` — number of cached motion frames; ``Residual`` — the largest relative change of
    a distance inside a panel in the shown state (0 = panels exactly congruent to the
    source's); ``MinAngle`` / ``MaxAngle`` — the range of the cached motion; ``DriverEdge`` —
    edge index of the driving foldline; ``Status``.
Group "Shown" (read-only, for the view provider): ``Vertices``, ``PanelSizes``,
    ``PanelIndices``, ``EdgeVertices``, ``Assignment`` of the shown state (the same layout as
    ``OrigamiSurface``, so the surface view provider draws it).
Hidden
    ``SchemaVersion``; ``SourceHash`` (hash of the source's vertices and panels);
    ``MotionVertices`` (PropertyVectorList: all frames' vertices, frame after frame) and
    ``MotionAngles`` (PropertyFloatList: the driver angle of each frame, increasing).

``execute`` re-simulates (``core.folding.simulate_folding``, both directions from the source
state) only when the source's hash changed, then interpolates linearly between the two
frames bracketing ``FoldAngle`` and corrects the result onto the rigid-folding constraints
with a few Newton steps (so ``Residual`` is at round-off level); the ``Shape`` is a compound
of the panels in that state. FoldAngle outside the cached range is clamped (a warning).

This module imports FreeCAD (and Part lazily) but nothing from the GUI.
"""
from __future__ import annotations

import hashlib
import math

import numpy as np

import FreeCAD

from ..errors import FoldingSimulationError, OrigamiError, InvalidSurfaceError
from .. import tolerances as tol
from .feature import HIDDEN, Feature, Prop, output_prop, surface_outputs, vec
from .topology import SourceView, read_surface, surface_of, topology_values

SCHEMA_VERSION = 1
TYPE = "OrigamiFoldState"

#: the properties (Feature appends the hidden SchemaVersion)
_PROPERTIES = (
    Prop("App::PropertyLink", "Source", "FoldState", "The OrigamiSurface or OrigamiDesign to fold"),
    Prop("App::PropertyAngle", "FoldAngle", "FoldState",
         "Fold angle of the driving foldline (degrees, valley +, mountain -)"),
    output_prop("App::PropertyInteger", "Frames", "Result",
                "Number of cached frames of the motion"),
    output_prop("App::PropertyPrecision", "Residual", "Result",
                "Largest relative change of a distance inside a panel in the shown state"),
    output_prop("App::PropertyAngle", "MinAngle", "Result", "Smallest driver angle of the motion"),
    output_prop("App::PropertyAngle", "MaxAngle", "Result", "Largest driver angle of the motion"),
    output_prop("App::PropertyInteger", "DriverEdge", "Result",
                "Edge index of the driving foldline"),
    output_prop("App::PropertyString", "Status", "Result", "Outcome of the last simulation"),
    *surface_outputs("Shown", "Vertices of the shown state"),
    output_prop("App::PropertyString", "SourceHash", "Cache",
                "Hash of the source the motion was simulated from", HIDDEN),
    output_prop("App::PropertyVectorList", "MotionVertices", "Cache",
                "Vertices of every cached frame, frame after frame", HIDDEN),
    output_prop("App::PropertyFloatList", "MotionAngles", "Cache",
                "Driver fold angle (degrees) of every cached frame, increasing", HIDDEN),
)

#: frames per direction of the cached motion
FRAMES_PER_SIDE = 24


class OrigamiFoldState(Feature):
    """Proxy of a ``Part::FeaturePython`` showing one folding state (module docstring).

    Stateless; the module path ``freecad_origami.app.fold_state_object`` and the class name
    are stored in .FCStd files."""

    Type = TYPE
    SCHEMA_VERSION = SCHEMA_VERSION
    PROPERTIES = _PROPERTIES
    Error = InvalidSurfaceError

    def surface(self, obj):
        """The Surface of the shown state (:func:`~freecad_origami.app.topology.surface_of`
        asks: a fold state can be the source of thick panels or a crease pattern)."""
        return read_surface(SourceView(obj), _where(obj))

    def _compute(self, obj):
        return compute(obj)

    CHECKS = {"FoldAngle": lambda o: fold_angle_problem(o, _value(o.FoldAngle))}

    def _write(self, obj, out):
        shape = out.pop("Shape")
        shown = out.pop("FoldAngle", None)
        for k, v in out.items():
            setattr(obj, k, v)
        if shown is not None:  # FoldAngle says what the view shows, never something else
            obj.FoldAngle = shown
        obj.Shape = shape  # last: the view provider redraws on Shape


#: bring a restored object to :data:`SCHEMA_VERSION` (idempotent): add missing properties,
#: reset editor modes
migrate = OrigamiFoldState.migrate
is_fold_state_object = OrigamiFoldState.is_instance
set_view_provider_factory = OrigamiFoldState.set_view_provider_factory
_where = OrigamiFoldState.where


def _value(q):
    return float(getattr(q, "Value", q))


def _range_text(lo, hi):
    return f"[{_deg(lo)}, {_deg(hi)}]"


def _deg(a):
    a = 0.0 if abs(a) < tol.ANGLE_SHOWN_ZERO_DEG else a  # never "-0.0°"
    return f"{a:.6g}°"


def fold_angle_problem(obj, angle, lo=None, hi=None):
    """Why driver angle ``angle`` (degrees) cannot be shown (None if it can): not finite, or
    outside the simulated motion [MinAngle, MaxAngle] (checked once a motion is cached)."""
    if not math.isfinite(angle):
        return f"FoldAngle must be a finite angle, got {angle}"
    if lo is None:
        if not int(getattr(obj, "Frames", 0) or 0):
            return None
        lo, hi = _value(obj.MinAngle), _value(obj.MaxAngle)
    near = tol.FOLD_RANGE_REL * max(1.0, abs(lo), abs(hi))
    if lo - near <= angle <= hi + near:
        return None
    hint = ""
    # (a motion folded back to flat ends at 0 up to round-off, of either sign)
    if lo < 0 and hi <= near and angle > 0 or lo >= -near and hi > 0 and angle < 0:
        hint = (" (the driving fold is a " + ("mountain: its angles are negative"
                if hi <= near else "valley: its angles are positive")
                + "; FOLD convention valley +, mountain -)")
    return (f"FoldAngle must be in the motion {_range_text(lo, hi)}, got "
            f"{_deg(angle)}{hint}")


def surface_hash(surface):
    """A hash of the vertices, panels and assignment of ``surface``."""
    h = hashlib.sha1()
    h.update(np.ascontiguousarray(np.asarray(surface.vertices, dtype=np.float64)).tobytes())
    for p in surface.panels:
        h.update(np.asarray(p, dtype=np.int64).tobytes())
        h.update(b"|")
    h.update("".join(str(a) for a in surface.assignment).encode())
    return h.hexdigest()


def source_surface(obj):
    return OrigamiFoldState.read_source(obj, surface_of, "an origami surface or design")


def simulate_motion(surface, frames=FRAMES_PER_SIDE):
    """Simulate the motion both ways from ``surface``: returns (frames (N, V, 3), driver
    angles (N,) increasing, driver edge, status text)."""
    import warnings
    from ..core.folding import simulate_folding
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fwd = simulate_folding(surface, frames=frames)
        if fwd.n_frames < 2 and not fwd.success:
            raise FoldingSimulationError(f"folding simulation failed: {fwd.message}")
        d = fwd.driver
        start = float(fwd.fold_angles[0][d])
        Xs = list(fwd.frames)
        As = [float(a[d]) for a in fwd.fold_angles]
        status = f"forward: {fwd.stopped_because}"
        if abs(start) > 2.0:  # a folded start: also unfold back to the flat state
            try:
                bwd = simulate_folding(surface, frames=frames, driver=d, to_degrees=0.0)
                if bwd.n_frames > 1:
                    Xs = list(reversed(bwd.frames[1:])) + Xs
                    As = [float(a[d]) for a in reversed(bwd.fold_angles[1:])] + As
                    if bwd.stopped_because == "flat":
                        As[0] = 0.0      # the flat state (its fold angles are round-off)
                    status += f", backward: {bwd.stopped_because}"
            except OrigamiError as exc:
                status += f", backward: failed ({exc})"
    A = np.asarray(As, float)
    X = np.asarray(Xs, float)
    if len(A) > 1 and A[-1] < A[0]:
        A, X = A[::-1].copy(), X[::-1].copy()
    keep = np.concatenate([[True], np.diff(A) > tol.MOTION_ANGLE_STEP_DEG])  # strictly increasing
    return X[keep], A[keep], int(d), status


def state_at(surface, frames, angles, driver_edge, angle_deg):
    """Vertices at driver angle ``angle_deg`` (clamped to the motion): linear interpolation
    of the bracketing frames, corrected by Newton steps. Returns (X, clamped angle)."""
    from ..core.folding import RigidPanelModel, _newton
    a = float(np.clip(angle_deg, angles[0], angles[-1]))
    if len(angles) == 1:
        return frames[0].copy(), a
    i = int(np.clip(np.searchsorted(angles, a) - 1, 0, len(angles) - 2))
    t = (a - angles[i]) / (angles[i + 1] - angles[i])
    X = (1.0 - t) * frames[i] + t * frames[i + 1]
    if t in (0.0, 1.0):
        return X, a
    model = RigidPanelModel(surface)
    k = int(np.flatnonzero(surface.foldlines == driver_edge)[0])
    s = model.scale
    tol_abs = max(tol.FOLD_STATE_RESIDUAL_REL * s, 100.0 * tol.EPS * float(np.max(np.abs(X))))
    Xn, ok, _it, _hist = _newton(model, X, k, math.radians(a), tol_abs, max_iter=12)
    return (Xn if ok else X), a


def compute(obj):
    """All output property values of the fold state (nothing is written)."""
    from ..core.folding import panel_distance_error
    from .surface_object import surface_to_shape
    surface = source_surface(obj)
    V = surface.n_vertices
    h = surface_hash(surface)
    out = {}
    cached = list(obj.MotionAngles)
    mv = obj.MotionVertices
    if obj.SourceHash == h and cached and len(mv) == V * len(cached):
        angles = np.asarray(cached, float)
        frames = np.array([(v.x, v.y, v.z) for v in mv], float).reshape(len(angles), V, 3)
        driver = int(obj.DriverEdge)
        status = obj.Status
    else:
        frames, angles, driver, status = simulate_motion(surface)
        out.update(SourceHash=h, MotionAngles=[float(a) for a in angles],
                   MotionVertices=[vec(p) for p in frames.reshape(-1, 3)],
                   Frames=int(len(angles)), DriverEdge=driver,
                   MinAngle=float(angles[0]), MaxAngle=float(angles[-1]), Status=status)
    want = _value(obj.FoldAngle)
    if not math.isfinite(want):
        raise OrigamiError(f"{_where(obj)}: FoldAngle must be a finite angle, got {want}")
    X, a = state_at(surface, frames, angles, driver, want)
    if abs(a - want) > tol.FOLD_CLAMP_DEG:
        # the motion changed under it (a new source): show the nearest end and say so
        FreeCAD.Console.PrintWarning(
            f"Origami: {_where(obj)}: FoldAngle {_deg(want)} is outside the motion "
            f"{_range_text(angles[0], angles[-1])}; FoldAngle set to {_deg(a)}, the "
            f"state shown\n")
        out["FoldAngle"] = float(a)
    shown = surface.with_vertices(X)
    out["Shape"] = surface_to_shape(shown)
    out["Residual"] = float(panel_distance_error(surface, X))
    out.update(Vertices=[vec(p) for p in X], **topology_values(surface))
    return out


def make_fold_state(doc, source, fold_angle=None, name="FoldState", label=None):
    """Add an ``OrigamiFoldState`` of ``source`` (surface or design) to ``doc``, recompute it
    and return it. ``fold_angle`` None: the source's own driver angle. On failure the object
    is removed again and the error raised."""
    from .feature import check_number
    surface_of(source)  # a clear error before anything is added
    if fold_angle is not None:
        fold_angle = check_number(fold_angle, "fold_angle", unit="deg")
    with OrigamiFoldState.new_object(doc, name) as obj:
        obj.Label = label or f"{source.Label} folded"
        obj.Source = source
        surface = source_surface(obj)
        frames, angles, driver, status = simulate_motion(surface)
        obj.SourceHash = surface_hash(surface)
        obj.MotionAngles = [float(a) for a in angles]
        obj.MotionVertices = [vec(p) for p in frames.reshape(-1, 3)]
        obj.Frames = int(len(angles))
        obj.DriverEdge = driver
        obj.MinAngle, obj.MaxAngle = float(angles[0]), float(angles[-1])
        obj.Status = status
        if fold_angle is None:
            d0 = np.abs(frames - np.asarray(surface.vertices)[None]).reshape(len(angles), -1)
            fold_angle = float(angles[int(np.argmin(d0.max(axis=1)))])
        problem = fold_angle_problem(obj, fold_angle, float(angles[0]), float(angles[-1]))
        if problem:
            raise OrigamiError(f"{_where(obj)}: {problem}")
        obj.FoldAngle = float(fold_angle)
    return obj
