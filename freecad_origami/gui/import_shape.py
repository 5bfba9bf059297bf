"""Import a FreeCAD Mesh or Part shape as an Origami surface (command ``Origami_ImportShape``).

The conversion is split in two layers so the app tier can test it without a GUI:

* :func:`polygons_to_surface` (arrays in, Surface out; pure numpy): merges vertices closer
  than ``merge_rel`` × the model size, drops repeated vertices inside a polygon and builds the
  :class:`~freecad_origami.core.surface.Surface` (which checks it).
* :func:`merge_coplanar_triangles` (pure numpy): joins edge-adjacent coplanar triangles into
  planar panels (a group whose boundary is not a single loop stays as triangles).
* :func:`mesh_to_surface` (a ``Mesh.Mesh``), :func:`shape_to_surface` (a ``Part.Shape``: the
  outer wires of its planar faces; curved faces, curved edges and faces with holes raise an
  :class:`~freecad_origami.errors.InvalidSurfaceError` naming the face),
  :func:`object_to_surface` (a ``Mesh::Feature`` or ``Part::Feature``, Placement applied).
* :func:`import_object` adds the ``OrigamiSurface`` in one transaction; errors leave the
  document unchanged.

Only the command class needs FreeCADGui; it is imported inside it.
"""
from __future__ import annotations

import numpy as np

from ..errors import InvalidSurfaceError, OrigamiError
from .. import tolerances as tol

#: vertices closer than this × the bounding-box diagonal are one vertex
MERGE_REL = 1e-7
#: triangles whose normals differ by less than this angle (radians) and whose planes are
#: closer than PLANE_REL × size are coplanar
COPLANAR_ANGLE = 1e-6
PLANE_REL = 1e-7


def _size(X):
    X = np.asarray(X, float).reshape(-1, 3)
    if not len(X):
        return 1.0
    d = float(np.linalg.norm(X.max(axis=0) - X.min(axis=0)))
    return d if d > 0 else 1.0


def merge_points(points, merge_rel=MERGE_REL):
    """(unique points (n, 3), index map (N,)) merging points within merge_rel × size."""
    P = np.asarray(points, float).reshape(-1, 3)
    if not len(P):
        return P, np.zeros(0, dtype=np.int64)
    eps = merge_rel * _size(P)
    keys = np.round(P / eps).astype(np.int64)
    # exact grid cells first, then neighbouring cells (points on a cell border)
    remap = np.arange(len(P))
    cell = {}
    for i, k in enumerate(map(tuple, keys)):
        found = -1
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    j = cell.get((k[0] + dx, k[1] + dy, k[2] + dz))
                    if j is not None and np.linalg.norm(P[j] - P[i]) <= eps:
                        found = j
                        break
                if found >= 0:
                    break
            if found >= 0:
                break
        if found >= 0:
            remap[i] = found
        else:
            cell[k] = i
    uniq, inv = np.unique(remap, return_inverse=True)
    return P[uniq], inv.astype(np.int64)


def polygons_to_surface(points, polygons, name="", merge_rel=MERGE_REL):
    """A Surface from ``points`` (N, 3) and ``polygons`` (lists of indices into points).

    Points closer than ``merge_rel`` × the size are merged; consecutive repeated vertices of
    a polygon are dropped. Raises InvalidSurfaceError naming the polygon."""
    from ..core.surface import Surface
    X, inv = merge_points(points, merge_rel)
    panels = []
    for f, poly in enumerate(polygons):
        q = [int(inv[int(i)]) for i in poly]
        out = []
        for v in q:
            if not out or out[-1] != v:
                out.append(v)
        while len(out) > 1 and out[0] == out[-1]:
            out.pop()
        if len(out) < 3 or len(set(out)) != len(out):
            raise InvalidSurfaceError(f"polygon {f} has {len(set(out))} distinct vertices "
                                      f"after merging (needs 3 or more, without repeats)")
        panels.append(out)
    if not panels:
        raise InvalidSurfaceError("the shape has no polygons")
    used = np.unique(np.concatenate([np.asarray(p) for p in panels]))
    new = -np.ones(len(X), dtype=np.int64)
    new[used] = np.arange(len(used))
    panels = [[int(new[v]) for v in p] for p in panels]
    return Surface(X[used], panels, name=name)


def merge_coplanar_triangles(points, triangles, angle=COPLANAR_ANGLE, plane_rel=PLANE_REL):
    """Polygons made by joining edge-adjacent coplanar triangles (indices into ``points``,
    which should already be merged). A group whose boundary is not one simple loop keeps
    its triangles."""
    P = np.asarray(points, float).reshape(-1, 3)
    T = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    n = np.cross(P[T[:, 1]] - P[T[:, 0]], P[T[:, 2]] - P[T[:, 0]])
    ln = np.linalg.norm(n, axis=1)
    ok = ln > 0
    n[ok] /= ln[ok, None]
    d = np.einsum("ij,ij->i", n, P[T[:, 0]])
    size = _size(P)
    parent = list(range(len(T)))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    half = {}
    for t, tri in enumerate(T):
        for k in range(3):
            half[(int(tri[k]), int(tri[(k + 1) % 3]))] = t
    cos_tol = np.cos(angle)
    for (u, v), t in half.items():
        s = half.get((v, u))
        if s is None or s == t or not (ok[t] and ok[s]):
            continue
        if n[t] @ n[s] >= cos_tol and abs(d[t] - d[s]) <= plane_rel * size:
            a, b = find(t), find(s)
            if a != b:
                parent[a] = b
    groups = {}
    for t in range(len(T)):
        groups.setdefault(find(t), []).append(t)
    polys = []
    for tris in groups.values():
        if len(tris) == 1:
            polys.append([int(x) for x in T[tris[0]]])
            continue
        inside = set(tris)
        nxt = {}
        simple = True
        for t in tris:
            for k in range(3):
                u, v = int(T[t, k]), int(T[t, (k + 1) % 3])
                if half.get((v, u)) in inside:
                    continue
                if u in nxt:
                    simple = False
                nxt[u] = v
        loop = []
        if simple and nxt:
            start = next(iter(nxt))
            v = start
            while True:
                loop.append(v)
                v = nxt.get(v)
                if v is None or v == start or len(loop) > len(nxt):
                    break
            simple = v == start and len(loop) == len(nxt)
        if simple and len(loop) >= 3:
            polys.append(loop)
        else:
            polys.extend([int(x) for x in T[t]] for t in tris)
    return polys


def mesh_arrays_to_surface(points, triangles, merge_coplanar=True, name=""):
    """A Surface from triangle-mesh arrays; coplanar neighbours joined when asked."""
    X, inv = merge_points(points)
    T = inv[np.asarray(triangles, dtype=np.int64).reshape(-1, 3)]
    bad = np.flatnonzero((T[:, 0] == T[:, 1]) | (T[:, 1] == T[:, 2]) | (T[:, 0] == T[:, 2]))
    if len(bad):
        T = np.delete(T, bad, axis=0)  # degenerate facets (merged corners)
    if not len(T):
        raise InvalidSurfaceError("the mesh has no non-degenerate facets")
    polys = merge_coplanar_triangles(X, T) if merge_coplanar else T.tolist()
    return polygons_to_surface(X, polys, name=name)


def mesh_to_surface(mesh, merge_coplanar=True, name=""):
    """A Surface from a ``Mesh.Mesh``."""
    pts, facets = mesh.Topology
    P = np.array([(p.x, p.y, p.z) for p in pts], float).reshape(-1, 3)
    return mesh_arrays_to_surface(P, np.asarray(facets, dtype=np.int64).reshape(-1, 3),
                                  merge_coplanar=merge_coplanar, name=name)


def _is_plane(face):
    """True for a face on a plane (a Part.Plane, or any surface whose normals agree)."""
    import Part
    surf = face.Surface
    if isinstance(surf, Part.Plane):
        return True
    try:
        u0, u1, v0, v1 = face.ParameterRange
        ns = []
        for a in (0.1, 0.5, 0.9):
            for b in (0.1, 0.5, 0.9):
                n = face.normalAt(u0 + a * (u1 - u0), v0 + b * (v1 - v0))
                ns.append((n.x, n.y, n.z))
        N = np.asarray(ns, float)
        return bool(np.all(np.abs(N @ N[0]) >= 1.0 - 1e-9))
    except Exception:
        return False


def shape_polygons(shape, label="shape"):
    """(points (N, 3), polygons) of the outer wires of a shape's faces, or a clear error."""
    import Part
    faces = shape.Faces
    if not faces:
        raise InvalidSurfaceError(f"{label} has no faces")
    pts, polys = [], []
    for i, face in enumerate(faces):
        fname = f"{label}: Face{i + 1}"
        if not _is_plane(face):
            raise InvalidSurfaceError(f"{fname} is curved ({type(face.Surface).__name__}); "
                                      f"only planar faces can be origami panels")
        if len(face.Wires) > 1:
            raise InvalidSurfaceError(f"{fname} has a hole (inner wires); split it into "
                                      f"panels without holes")
        wire = face.OuterWire
        for e in wire.Edges:
            if not isinstance(e.Curve, (Part.Line, Part.LineSegment)):
                raise InvalidSurfaceError(f"{fname} has a curved edge "
                                          f"({type(e.Curve).__name__})")
        verts = wire.OrderedVertexes
        if len(verts) < 3:
            raise InvalidSurfaceError(f"{fname} has fewer than 3 corners")
        P = np.array([(v.X, v.Y, v.Z) for v in verts], float)
        # orient the loop with the face's outward normal
        c = P.mean(axis=0)
        nl = np.cross(P - c, np.roll(P, -1, axis=0) - c).sum(axis=0)
        try:
            u0, u1, v0, v1 = face.ParameterRange
            fn = face.normalAt(0.5 * (u0 + u1), 0.5 * (v0 + v1))
            if nl @ np.array([fn.x, fn.y, fn.z]) < 0:
                P = P[::-1]
        except Exception:
            pass
        k = len(pts)
        pts.extend(P.tolist())
        polys.append(list(range(k, k + len(P))))
    return np.asarray(pts, float), polys


def shape_to_surface(shape, name=""):
    """A Surface from a ``Part.Shape`` made of planar faces."""
    P, polys = shape_polygons(shape, label=f"'{name}'" if name else "the shape")
    return polygons_to_surface(P, polys, name=name)


def object_to_surface(obj, merge_coplanar=True):
    """A Surface from a ``Mesh::Feature`` or ``Part::Feature`` (global placement applied)."""
    name = getattr(obj, "Label", "") or ""
    if obj.isDerivedFrom("Mesh::Feature"):
        mesh = obj.Mesh.copy()
        if hasattr(mesh, "Placement") and hasattr(obj, "Placement"):
            mesh.Placement = obj.Placement
        try:
            return mesh_to_surface(mesh, merge_coplanar=merge_coplanar, name=name)
        except InvalidSurfaceError as exc:
            raise InvalidSurfaceError(f"'{name}': {exc}") from None
    if obj.isDerivedFrom("Part::Feature"):
        shape = obj.Shape.copy()
        try:
            return shape_to_surface(shape, name=name)
        except InvalidSurfaceError as exc:
            if str(exc).startswith(f"'{name}'"):
                raise
            raise InvalidSurfaceError(f"'{name}': {exc}") from None
    raise OrigamiError(f"'{name}' is neither a Mesh nor a Part object")


def import_object(obj, doc=None, merge_coplanar=True):
    """Add an ``OrigamiSurface`` made from ``obj`` (Mesh or Part) in one transaction; return it.
    The conversion runs first, so an error leaves the document unchanged."""
    from ..app.surface_object import make_surface_object
    doc = doc or obj.Document
    surface = object_to_surface(obj, merge_coplanar=merge_coplanar)
    doc.openTransaction(f"Import {obj.Label} as origami surface")
    try:
        new = make_surface_object(doc, surface, name="Surface", label=f"{obj.Label} origami")
    except Exception:
        doc.abortTransaction()
        raise
    doc.commitTransaction()
    return new


def _selected_shapes():
    import FreeCADGui
    from ..app.surface_object import is_surface_object
    out = []
    for o in FreeCADGui.Selection.getSelection():
        if is_surface_object(o) or getattr(getattr(o, "Proxy", None), "Type", "").startswith(
                "Origami"):
            continue
        if o.isDerivedFrom("Mesh::Feature") or o.isDerivedFrom("Part::Feature"):
            out.append(o)
    return out


def _selected_origami(types):
    import FreeCADGui
    return [o for o in FreeCADGui.Selection.getSelection()
            if getattr(getattr(o, "Proxy", None), "Type", None) in types]


def command_classes():
    """The command classes of this module and of the API objects: ``Origami_ImportShape``,
    ``Origami_FoldState`` and ``Origami_ReciprocalFigure`` (built on commands._Command)."""
    from . import commands

    class ImportShapeCommand(commands._Command):
        name = "Origami_ImportShape"
        icon = "Origami_ImportShape.svg"
        menu = "Import &shape as surface"
        tooltip = ("Make an Origami surface from the selected Mesh or Part object: mesh "
                   "facets (coplanar neighbours merged into panels) or the planar faces of "
                   "a shape")

        def IsActive(self):
            import FreeCAD
            return FreeCAD.ActiveDocument is not None and bool(_selected_shapes())

        def run(self):
            sel = _selected_shapes()
            if not sel:
                raise OrigamiError("select a Mesh or Part object")
            for o in sel:
                import_object(o)

    class FoldStateCommand(commands._Command):
        name = "Origami_FoldState"
        icon = "Origami_FoldState.svg"
        menu = "Fold &state"
        tooltip = ("Add a fold state of the selected Origami surface or design: its rigid "
                   "folding motion is simulated once, the FoldAngle property picks the state")

        def IsActive(self):
            return bool(_selected_origami(("OrigamiSurface", "OrigamiDesign")))

        def run(self):
            from ..app.fold_state_object import make_fold_state
            for o in _selected_origami(("OrigamiSurface", "OrigamiDesign")):
                doc = o.Document
                doc.openTransaction(f"Fold state of {o.Label}")
                try:
                    make_fold_state(doc, o)
                    o.ViewObject.Visibility = False  # the state replaces its source on screen
                except Exception:
                    doc.abortTransaction()
                    raise
                doc.commitTransaction()

    class ReciprocalFigureCommand(commands._Command):
        name = "Origami_ReciprocalFigure"
        icon = "Origami_ReciprocalFigure.svg"
        menu = "&Reciprocal figure"
        tooltip = ("Add the reciprocal figure of the selected solved Origami design as line "
                   "geometry beside it (exportable; ClosureError checks Eq. 11)")

        def IsActive(self):
            return bool(_selected_origami(("OrigamiDesign",)))

        def run(self):
            from ..app.reciprocal_object import make_reciprocal_object
            for o in _selected_origami(("OrigamiDesign",)):
                doc = o.Document
                doc.openTransaction(f"Reciprocal figure of {o.Label}")
                try:
                    make_reciprocal_object(doc, o)
                except Exception:
                    doc.abortTransaction()
                    raise
                doc.commitTransaction()

    return ImportShapeCommand, FoldStateCommand, ReciprocalFigureCommand


#: command names, in toolbar order
COMMAND_NAMES = ("Origami_ImportShape", "Origami_FoldState", "Origami_ReciprocalFigure")


def register():
    """Register the commands and the view providers of the API objects (idempotent)."""
    import FreeCADGui
    from ..app import fold_state_object, reciprocal_object
    from . import fold_state_viewprovider, reciprocal_viewprovider
    fold_state_object.set_view_provider_factory(fold_state_viewprovider.attach_view_provider)
    reciprocal_object.set_view_provider_factory(reciprocal_viewprovider.attach_view_provider)
    for cls in command_classes():
        FreeCADGui.addCommand(cls.name, cls())
