"""The ``OrigamiFit`` document object: an ``OrigamiDesign`` fitted to a face of the model.

The fit links the design (``Design``, PropertyLinkGlobal) and one face of another object
(``Target``, PropertyLinkSubGlobal, e.g. ``(cylinder, ["Face1"])``; global links, since the
design and the face may lie in different App::Part containers). Its recompute turns the face
into a triangle mesh (``face.tessellate``) and runs
:func:`freecad_origami.core.fitting.fit_to_target` on the design's state: the drag solver's
closeness pulls the vertices onto the face while the design's constraints (Tachi, Eq. 10/11
with the design's switches: developability, flat-foldability, planarity) stay satisfied.
Because both links are dependencies, moving or resizing the face (its Placement, a Radius) or
changing the design re-fits on the next recompute. The fit always starts from the design's own
state, so the result depends on the design and the face only, never on an earlier fit.

Why a separate object and not a target link on the design: the design stays what it was
(solved, draggable, the base of other objects), one design can be fitted to several faces,
and deleting the fit gives the design back untouched.

The fit carries the surface properties of every origami object (``Vertices``, ``PanelSizes``,
``PanelIndices``, ``EdgeVertices``, ``Assignment``, read-only results here), so thick panels,
crease patterns and fold states take it as their ``Source`` like a design
(:func:`~freecad_origami.app.topology.surface_of` asks the proxy's :meth:`OrigamiFit.surface`).
The fitted vertices are in the design's coordinates; the fit's ``Placement`` puts them where
the design is in the document (its global placement, so a design or a face inside a moved
App::Part is fitted where it is shown; the face is brought into the design's coordinates
before fitting). Moving a container of the face or of the design touches the fit (a document
observer, :class:`_ContainerObserver`: the fit links the face and the design, not their
containers), so the next recompute fits again. A recompute whose inputs are those of the last
fit (the design's state, the face's mesh in the design's coordinates, the parameters: a
fingerprint in the hidden ``InputHash``) reuses the last fit and only places it anew.

Properties
----------
Group "Fit" (inputs)
    ``Design``, ``Target``; ``Tolerance`` (length: the tessellation's chord tolerance; 0 =
    auto, :data:`~freecad_origami.tolerances.TARGET_TESSELLATION_REL` of the face's size,
    which is also the finest used; the value used named in ``Status``);
    ``MaxSeconds`` (CPU time limit of one fit); ``Points`` (what is pulled onto the face:
    ``panels`` — the panel centroids, the mid-surface of a corrugated sheet such as a folded
    Miura-ori, whose two layers of vertices cannot both lie on one surface —, ``vertices``, or
    ``auto``: panels for a quadrilateral mesh); ``RigidFoldable`` (for a quadrilateral mesh
    also keep developability and flat-foldability, so that the fitted mesh still folds rigidly,
    Tachi §5).
Group "Result" (read-only)
    ``MaxDistance``, ``RMSDistance`` (distances of the fitted points to the face's mesh),
    ``FittedPoints`` (``panels`` or ``vertices``: whose distances), ``TargetSize``
    (bounding-box diagonal of the face), ``RelativeMaxDistance`` (MaxDistance / TargetSize),
    ``Residual`` (largest constraint residual of the fitted state, dimensionless),
    ``Iterations``, ``FitTime`` (seconds), ``Triangles`` (of the face's mesh), ``Status``.
Group "Surface" (read-only)
    the fitted surface, and ``Weights`` (the fitted fold-rate weights W).

A fit that fails (an empty or wrong link, a design that is not solved, the solver giving up)
prints one line ``Origami: …`` in the report view, keeps the last good fitted shape and says
so in ``Status``. This module imports FreeCAD (and Part lazily) but nothing from the GUI.
"""
from __future__ import annotations

import hashlib
import time

import numpy as np

import FreeCAD

from .. import tolerances as tol
from ..errors import FlatFitError, InvalidSurfaceError, OrigamiError
from ..core.fitting import is_quad_mesh
from .feature import (AUTO_MM, HIDDEN, LENGTH, POSITIVE_S, READ_ONLY, STATUS_MAX, Feature,
                      Prop, check_domains, check_number, output_prop, surface_outputs, vec)
from .topology import SourceView, read_surface, topology_values

SCHEMA_VERSION = 1
TYPE = "OrigamiFit"
#: default time limit of one fit (CPU seconds), the fit's own default
MAX_SECONDS = tol.FIT_MAX_SECONDS

_SURFACE = "Surface"
_PROPERTIES = (
    # global links: the design and the face may lie in different containers (App::Part)
    Prop("App::PropertyLinkGlobal", "Design", "Fit", "The OrigamiDesign that is fitted"),
    Prop("App::PropertyLinkSubGlobal", "Target", "Fit",
         "The face the design is fitted to (an object and one of its faces, e.g. Face1)"),
    Prop(LENGTH, "Tolerance", "Fit",
         f"Chord tolerance of the face's triangle mesh; 0 = auto: "
         f"{tol.TARGET_TESSELLATION_REL:g} × the face's size (bounding-box diagonal), the "
         f"value used is given in Status", default=0.0, domain=AUTO_MM),
    Prop("App::PropertyFloat", "MaxSeconds", "Fit", "Time limit of one fit (CPU seconds)",
         default=MAX_SECONDS, domain=POSITIVE_S),
    Prop("App::PropertyEnumeration", "Points", "Fit",
         "What is pulled onto the face: the panel centroids (the mid-surface of a corrugated "
         "sheet such as a folded Miura-ori, which keeps its fold), the vertices, or auto "
         "(panels for a quadrilateral mesh)", items=("auto", "panels", "vertices"),
         default="auto"),
    Prop("App::PropertyBool", "RigidFoldable", "Fit",
         "For a quadrilateral mesh also keep developability and flat-foldability at every "
         "interior vertex (then the fitted mesh folds rigidly, Tachi §5); the design's own "
         "constraints are always kept", default=True),
    output_prop("App::PropertyLength", "MaxDistance", "Result",
                "Largest distance of a fitted point (see FittedPoints) to the face"),
    output_prop("App::PropertyLength", "RMSDistance", "Result",
                "Root mean square distance of the fitted points to the face"),
    output_prop("App::PropertyString", "FittedPoints", "Result",
                "The points whose distances are reported: panels (their centroids) or "
                "vertices"),
    output_prop("App::PropertyLength", "TargetSize", "Result",
                "Size of the face (bounding-box diagonal of its mesh)"),
    output_prop("App::PropertyPrecision", "RelativeMaxDistance", "Result",
                "MaxDistance / TargetSize"),
    output_prop("App::PropertyPrecision", "Residual", "Result",
                "Largest constraint residual of the fitted state (dimensionless)"),
    output_prop("App::PropertyInteger", "Iterations", "Result", "Iterations of the fit"),
    output_prop("App::PropertyInteger", "Triangles", "Result",
                "Triangles of the face's mesh the fit measured against"),
    output_prop("App::PropertyFloat", "FitTime", "Result",
                "Duration of the last fit in seconds (wall clock)"),
    Prop("App::PropertyString", "Status", "Result", "Outcome of the last fit", READ_ONLY,
         output=True, default="not fitted"),
    *surface_outputs(_SURFACE, "Fitted vertex coordinates (in the design's coordinates)"),
    output_prop("App::PropertyFloatList", "Weights", _SURFACE,
                "Fitted foldline weights W (fold rate / length), one per foldline"),
    output_prop("App::PropertyString", "InputHash", "Result",
                "Fingerprint of the inputs of the last fit (design, face mesh in the design's "
                "coordinates, parameters): a recompute with the same inputs reuses the fit",
                HIDDEN),
)


class OrigamiFit(Feature):
    """Proxy of a design fitted to a face (see the module docstring). Stateless; the module
    path and class name are stored in .FCStd files."""

    Type = TYPE
    SCHEMA_VERSION = SCHEMA_VERSION
    PROPERTIES = _PROPERTIES
    Error = InvalidSurfaceError

    def __init__(self, obj):
        super().__init__(obj)
        watch_containers()

    def onDocumentRestored(self, obj):
        super().onDocumentRestored(obj)
        watch_containers()

    def surface(self, obj):
        """The fitted Surface (:func:`~freecad_origami.app.topology.surface_of` asks)."""
        if not len(obj.Vertices):
            raise InvalidSurfaceError(f"{self.where(obj)}: not fitted yet (Status: "
                                      f"{obj.Status})")
        return read_surface(SourceView(obj), self.where(obj))

    def _compute(self, obj):
        return compute(obj)

    def _write(self, obj, out):
        shape = out.pop("Shape")
        placement = out.pop("Placement")
        for k, v in out.items():
            setattr(obj, k, v)
        obj.Placement = placement
        obj.Shape = shape  # last: the view provider redraws on Shape

    def _failed(self, obj, exc):
        self.__dict__["last_error"] = exc  # make_fit_object raises it, not a generic one
        kept = ("; the last good fit is kept" if len(obj.Vertices)
                else "; nothing fitted yet")
        try:
            obj.Status = f"fit failed: {exc}{kept}"[:STATUS_MAX]
        except Exception:  # a read-only document: the report view has the message
            pass


migrate = OrigamiFit.migrate
is_fit_object = OrigamiFit.is_instance
set_view_provider_factory = OrigamiFit.set_view_provider_factory
_where = OrigamiFit.where


# ---------------------------------------------------------------- the target face
def _placement_matrix(placement):
    """(4, 4) numpy matrix of a ``FreeCAD.Placement``."""
    m = placement.toMatrix()
    return np.array([[m.A11, m.A12, m.A13, m.A14], [m.A21, m.A22, m.A23, m.A24],
                     [m.A31, m.A32, m.A33, m.A34], [0.0, 0.0, 0.0, 1.0]], dtype=float)


def global_placement(obj):
    """``obj``'s placement in the document's coordinates: its own Placement composed with
    those of the containers (App::Part) it lies in (``getGlobalPlacement``, in FreeCAD 0.20
    and 1.0; the own Placement for an object without it)."""
    get = getattr(obj, "getGlobalPlacement", None)
    return get() if get is not None else obj.Placement


def container_placement(obj):
    """The placement of the containers ``obj`` lies in (identity at the document's root):
    ``obj.Shape`` is in the container's coordinates, this brings it into the document's."""
    return global_placement(obj).multiply(obj.Placement.inverse())


def target_face(obj):
    """The linked face (a ``Part.Face`` in the coordinates of its object's container)."""
    link = obj.Target
    if not link or link[0] is None:
        raise InvalidSurfaceError(f"{_where(obj)}: Target is empty (link a face: an object "
                                  f"and one of its faces, e.g. Face1)")
    src, subs = link[0], [s for s in (link[1] or []) if s]
    if len(subs) != 1:
        raise InvalidSurfaceError(
            f"{_where(obj)}: Target must name exactly one face of '{src.Label}', it names "
            f"{len(subs)} ({', '.join(subs) or 'none'})")
    return face_of(src, subs[0], f"{_where(obj)}: Target")


def face_of(src, sub, where):
    """The face ``sub`` ("FaceN") of ``src`` (placed by ``src``'s Placement, in the coordinates
    of ``src``'s container, see :func:`container_placement`), with a clear error."""
    name = f"'{getattr(src, 'Label', src)}' {sub}"
    if not str(sub).startswith("Face"):
        raise InvalidSurfaceError(f"{where}: {name} is not a face")
    shape = getattr(src, "Shape", None)
    if shape is None or shape.isNull():
        raise InvalidSurfaceError(f"{where}: '{getattr(src, 'Label', src)}' has no shape")
    for get in (src.getSubObject, shape.getElement):
        try:
            face = get(sub)
            # 1.0 gives a null shape for a face that does not exist (ShapeType then raises)
            if face is not None and not face.isNull() and face.ShapeType == "Face":
                return face
        except Exception:
            pass
    raise InvalidSurfaceError(f"{where}: '{src.Label}' has no {sub} (it has "
                              f"{len(shape.Faces)} faces)")


def mesh_tolerance(face, tolerance=0.0):
    """The chord tolerance a face is meshed with: ``tolerance``, or for 0 (auto)
    :data:`~freecad_origami.tolerances.TARGET_TESSELLATION_REL` of the face's bounding-box
    diagonal; a ``tolerance`` finer than auto is raised to it (OpenCASCADE's mesher does not
    finish on a sphere face asked for 1e-5 of its size)."""
    size = float(face.BoundBox.DiagonalLength)
    if not size > 0:
        raise InvalidSurfaceError("the target face has zero size")
    return max(float(tolerance) if tolerance and tolerance > 0 else 0.0,
               tol.TARGET_TESSELLATION_REL * size)


def tolerance_text(obj, used):
    """How Status names the mesh tolerance: "mesh tolerance 0.5 mm", or for 0
    "mesh tolerance auto (0.0347 mm)"."""
    asked = float(obj.Tolerance.Value)
    if asked > 0 and used > asked:
        return f"mesh tolerance {used:.3g} mm (raised from {asked:.3g} mm: the finest is auto)"
    if asked > 0:
        return f"mesh tolerance {used:.3g} mm"
    return f"mesh tolerance auto ({used:.3g} mm)"


def face_mesh(face, tolerance=0.0):
    """``(vertices (n, 3), triangles (m, 3))`` of ``face.tessellate`` (global coordinates)
    with the chord tolerance :func:`mesh_tolerance`. The face is meshed scaled to a diagonal
    of :data:`~freecad_origami.tolerances.TARGET_MESH_SCALE` (the mesher is not scale
    invariant: a 0.01 mm sphere face meshed at its own size does not finish); a face needing
    more than :data:`~freecad_origami.tolerances.TARGET_MAX_TRIANGLES` triangles is refused."""
    used = mesh_tolerance(face, tolerance)
    k = tol.TARGET_MESH_SCALE / float(face.BoundBox.DiagonalLength)
    scaled = face.copy()
    scaled.scale(k)
    points, triangles = scaled.tessellate(used * k)
    V = np.array([(p.x, p.y, p.z) for p in points], dtype=float).reshape(-1, 3) / k
    T = np.array(triangles, dtype=np.int64).reshape(-1, 3)
    if not len(T):
        raise InvalidSurfaceError("the target face gives no triangles (tessellate)")
    if len(T) > tol.TARGET_MAX_TRIANGLES:
        raise InvalidSurfaceError(
            f"the target face is too finely curved for a mesh of at most "
            f"{tol.TARGET_MAX_TRIANGLES:,} triangles at a mesh tolerance of {used:.3g} mm "
            f"({len(T):,}); raise Tolerance")
    return V, T


def target_in(obj, design):
    """``(target, tolerance)``: the linked face as a
    :class:`~freecad_origami.core.targets.MeshTarget` in the design's coordinates, and the
    chord tolerance it was meshed with (mm)."""
    from ..core.targets import MeshTarget
    face = target_face(obj)
    try:
        V, T = face_mesh(face, float(obj.Tolerance.Value))
        used = mesh_tolerance(face, float(obj.Tolerance.Value))
    except InvalidSurfaceError as exc:
        raise InvalidSurfaceError(f"{_where(obj)}: Target: {exc}") from None
    # the face's shape is in its container's coordinates; the design's vertices in its own
    M = np.linalg.inv(_placement_matrix(global_placement(design))) @ _placement_matrix(
        container_placement(obj.Target[0]))
    V = V @ M[:3, :3].T + M[:3, 3]
    return MeshTarget(V, T), used


# ------------------------------------------------------------------------ the fit
def design_state(obj):
    """The linked design's state, checked to be solved."""
    from . import design_object as do
    design = obj.Design
    if design is None:
        raise InvalidSurfaceError(f"{_where(obj)}: Design is empty (link an Origami design)")
    if not do.is_design_object(design):
        raise InvalidSurfaceError(f"{_where(obj)}: Design '{design.Label}' is not an Origami "
                                  f"design")
    state = do.design_state_from_object(design)
    residual = float(state.max_residual())
    if not len(design.Weights) or not residual <= tol.RESIDUAL_REL:
        raise InvalidSurfaceError(
            f"{_where(obj)}: design '{design.Label}' is not solved (residual {residual:.2e}, "
            f"Status: {design.Status}); solve it first")
    if obj.RigidFoldable and is_quad_mesh(state.surface):
        keep = do.design_state_from_object(design, developable=True, flat_foldable=True)
        if float(keep.max_residual()) <= tol.RESIDUAL_REL:
            return design, keep
        FreeCAD.Console.PrintWarning(
            f"Origami: {_where(obj)}: design '{design.Label}' is not developable and "
            f"flat-foldable (residual {float(keep.max_residual()):.2e}): fitted with its own "
            f"constraints only\n")
    return design, state


def compute(obj):
    """Everything ``execute`` writes (the fit is run here; nothing is written)."""
    from ..core.fitting import fit_to_target
    from .surface_object import surface_to_shape
    try:
        check_domains(obj, _PROPERTIES, ("Tolerance", "MaxSeconds"), _where(obj))
    except OrigamiError as exc:
        raise InvalidSurfaceError(str(exc)) from None
    design, state = design_state(obj)
    target, used = target_in(obj, design)
    key = input_hash(obj, design, target)
    # where the design is in the document, wherever the fit itself lies
    placement = container_placement(obj).inverse().multiply(global_placement(design))
    if key == obj.InputHash and len(obj.Vertices) and not obj.Status.startswith("fit failed"):
        return _reused(obj, placement)
    t0 = time.perf_counter()
    FITS_RUN[0] += 1
    try:
        res = fit_to_target(state, target, max_seconds=float(obj.MaxSeconds),
                            points=str(obj.Points))
    except FlatFitError as exc:     # the library's words, FreeCAD's way of folding it
        raise FlatFitError(f"{_where(obj)}: {exc.problem}; fold it first: give its pattern a "
                           f"Fold above 0 (or import a folded surface), solve the design "
                           f"and fit that", problem=exc.problem) from None
    except OrigamiError as exc:
        raise type(exc)(f"{_where(obj)}: {exc}") from None
    if not float(res.residual) <= tol.RESIDUAL_REL or not np.isfinite(res.max_distance):
        raise OrigamiError(f"{_where(obj)}: the fit broke the design's constraints "
                           f"(residual {res.residual:.2e}): {res.message}")
    fitted = res.state         # polished by the fit to FIT_POLISH_RESIDUAL
    dt = time.perf_counter() - t0
    surface = fitted.current_surface()
    size = float(res.target_size)
    rel = float(res.max_distance) / size if size > 0 else float("nan")
    # a fit that keeps the constraints but stops short of the target is shown, and says so
    # (res.success only says the constraints hold; reached_tol says the distance goal was met)
    if res.reached_tol:      # the warnings of a small cover or a far move (core/fitting.py)
        head = "fitted" + (f" ({'; '.join(res.warnings)})" if res.warnings else "")
    else:
        why = "; ".join(res.warnings) or res.stopped_because
        head = f"fitted, stopped short of the face ({why})"
    which = str(getattr(res, "points", "vertices"))
    residual = float(fitted.max_residual())
    status = (f"{head}: max distance {res.max_distance:.3g} mm ({100 * rel:.2g} % of the face) "
              f"of the {'panel centroids' if which == 'panels' else 'vertices'}, "
              f"RMS {res.rms_distance:.3g} mm, residual {residual:.2e}, "
              f"{res.iterations} iterations, {dt:.2f} s, rigidly moved "
              f"{res.alignment_distance:.3g} mm and turned "
              f"{res.alignment_rotation:.3g}°, design/face size {res.size_ratio:.3g}, "
              f"{tolerance_text(obj, used)}")
    if not res.reached_tol or res.warnings:       # one warning line in the report view, the numbers with it
        FreeCAD.Console.PrintWarning(f"Origami: {_where(obj)}: {status}\n")
    out = {"Vertices": [vec(p) for p in surface.vertices],
           "Weights": [float(w) for w in np.asarray(fitted.W).ravel()],
           "MaxDistance": float(res.max_distance), "RMSDistance": float(res.rms_distance),
           "FittedPoints": which,
           "TargetSize": size, "RelativeMaxDistance": rel, "Residual": residual,
           "Iterations": int(res.iterations), "Triangles": int(len(target.triangles)),
           "FitTime": float(dt), "Status": status[:STATUS_MAX],
           "Shape": surface_to_shape(surface), "Placement": placement, "InputHash": key}
    out.update(topology_values(surface))
    return out


def input_hash(obj, design, target):
    """Fingerprint of everything a fit depends on: the design's stored state and constraint
    switches, the face's mesh in the design's coordinates (its geometry, its placement and
    its containers', relative to the design) and the fit's parameters."""
    h = hashlib.sha256()
    for name in _DESIGN_INPUTS:
        if name in design.PropertiesList:
            v = getattr(design, name)
            if name == "Vertices":
                v = [(p.x, p.y, p.z) for p in v]
            h.update(f"{name}={list(v) if isinstance(v, (list, tuple)) else v!r};".encode())
    for a in (target.vertices, target.triangles):
        a = np.ascontiguousarray(a)
        h.update(repr((a.shape, a.dtype.str)).encode())
        h.update(a.tobytes())
    h.update(repr((float(obj.Tolerance.Value), float(obj.MaxSeconds), str(obj.Points),
                   bool(obj.RigidFoldable))).encode())
    return h.hexdigest()


#: the design's properties a fit depends on (see :func:`input_hash`)
_DESIGN_INPUTS = ("Vertices", "PanelSizes", "PanelIndices", "EdgeVertices", "Assignment",
                  "FoldAngles", "Weights", "FixedVertices", "Rate", "Reference",
                  "HoleClosure", "FlatSecondOrder", "Planarity", "Developability",
                  "FlatFoldability")


def _reused(obj, placement):
    """What ``execute`` writes when the inputs are those of the last fit: the stored fit,
    placed where the design now is (nothing is fitted again)."""
    from .surface_object import surface_to_shape
    surface = read_surface(SourceView(obj), _where(obj))
    return {"Shape": surface_to_shape(surface), "Placement": placement}


#: fits that run (not reused): a counter the tests read
FITS_RUN = [0]


# ------------------------------------------------------------------ containers
class _ContainerObserver:
    """Touches the fits whose face or design lies in a container (App::Part) whose
    Placement changed: the fit links the face and the design, not their containers, so
    FreeCAD alone would not recompute it (and linking the container could make a cycle
    when the fit lies in it)."""

    def slotChangedObject(self, obj, prop):
        if prop != "Placement" or not hasattr(obj, "Group"):
            return
        doc = getattr(obj, "Document", None)
        if doc is None or getattr(doc, "Restoring", False):
            return
        try:
            fits = [o for o in doc.Objects if is_fit_object(o)]
        except Exception:
            return
        for fit in fits:
            linked = [fit.Design] + ([fit.Target[0]] if fit.Target else [])
            if any(x is not None and _inside(x, obj) for x in linked):
                fit.touch()


def _inside(x, container):
    """True when ``x`` lies (at any depth) in the container ``container``."""
    seen = set()
    parent = x.getParentGeoFeatureGroup() if hasattr(x, "getParentGeoFeatureGroup") else None
    while parent is not None and parent.Name not in seen:
        if parent == container:
            return True
        seen.add(parent.Name)
        parent = (parent.getParentGeoFeatureGroup()
                  if hasattr(parent, "getParentGeoFeatureGroup") else None)
    return False


_OBSERVER = []


def watch_containers():
    """Register the container observer once (a fit is made or restored)."""
    if not _OBSERVER:
        _OBSERVER.append(_ContainerObserver())
        FreeCAD.addDocumentObserver(_OBSERVER[0])


def fitted_state(obj):
    """The :class:`~freecad_origami.core.design.DesignState` of the fitted design: the
    design's own constraints with the fit's vertices and weights W (the reciprocal figure of
    a fit is drawn from it)."""
    from . import design_object as do
    design = obj.Design
    if not len(obj.Vertices) or not len(obj.Weights) or not do.is_design_object(design):
        raise InvalidSurfaceError(f"{_where(obj)}: not fitted (Status: {obj.Status})")
    X = np.array([(v.x, v.y, v.z) for v in obj.Vertices], dtype=float)
    return do.design_state_from_object(design, X=X, W=list(obj.Weights))


# ------------------------------------------------------------------------ creation
def _check_links(obj):
    """The cheap checks of a new fit, before its first (expensive) recompute."""
    design_state(obj)
    target_face(obj)


def make_fit_object(doc, design, target, sub=None, name="Fit", label=None, tolerance=None,
                    max_seconds=None):
    """Add an ``OrigamiFit`` of ``design`` to the face ``sub`` of ``target``, fit it and
    return it. The links are checked first (a clear error, nothing added); a fit that
    fails removes the object again and raises."""
    from . import design_object as do
    where = "fit to face"
    if not do.is_design_object(design):
        raise InvalidSurfaceError(f"{where}: '{getattr(design, 'Label', design)}' is not an "
                                  f"Origami design")
    face_of(target, sub, where)
    try:
        if max_seconds is not None:
            max_seconds = check_number(max_seconds, "max_seconds", POSITIVE_S)
        if tolerance is not None:
            tolerance = check_number(tolerance, "tolerance", AUTO_MM)
    except OrigamiError as exc:
        raise InvalidSurfaceError(f"{where}: {exc}") from None
    proxy = None
    try:
        with OrigamiFit.new_object(doc, name, check=_check_links) as obj:
            proxy = obj.Proxy
            obj.Label = label or f"{design.Label} fitted to {target.Label}"
            obj.Design = design
            obj.Target = (target, [sub])
            if tolerance is not None:
                obj.Tolerance = float(tolerance)
            if max_seconds is not None:
                obj.MaxSeconds = float(max_seconds)
    except InvalidSurfaceError:
        exc = getattr(proxy, "__dict__", {}).get("last_error")
        if exc is None:
            raise
        raise exc.with_traceback(None) from None
    if obj.Status.startswith("fitted:"):       # a fit that stopped short has warned already
        FreeCAD.Console.PrintMessage(f"Origami: {obj.Label}: {obj.Status}\n")
    return obj
