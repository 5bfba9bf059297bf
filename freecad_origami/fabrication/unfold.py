"""Isometric unfolding of a developable surface into its 2D crease pattern.

A folded state of a developable disk (every interior vertex has sector-angle sum 2π)
is unfolded by walking a breadth-first spanning tree of the dual graph (panels joined
across foldlines): the root panel is placed in the plane, and each further panel is
placed from its *own* planar shape (its 3D corner positions expressed in an orthonormal
frame of its plane, so its edge lengths and angles are exactly those of 3D) by the rigid
motion that maps its shared foldline onto the parent's copy of that foldline. This is
rotating the panel about the foldline into the plane, without accumulating 3D rotations.
Breadth-first order keeps the chain of placements short, so rounding error stays small.

Every vertex gets one 2D position from each panel around it; the largest distance
between those positions, divided by the model scale, is the *closure error*. It is
~1e-15 … 1e-12 for a developable disk and of the order of the angle defect otherwise
(a non-developable vertex, or a developable surface that is not a disk, e.g. a
cylinder, which needs a cut).

Decision on non-developable input: by default (``strict=True``) :func:`unfold` raises
:class:`NotDevelopableError` (an :class:`~freecad_origami.errors.InvalidSurfaceError`)
naming the worst vertex and its angle defect, or the closure error; with
``strict=False`` it returns the pattern anyway with ``developable = False`` and the
measured ``closure_error`` / ``angle_defects`` so the caller can decide (use
:func:`freecad_origami.fabrication.nets.net` for closed or curved surfaces).

The result is viewed from the side the panel normals point to (+z of the 2D plane),
the FOLD convention: a valley (+) folds towards the viewer.

The module also defines :class:`LineDrawing`, the plain 2D line data the writers
(:mod:`freecad_origami.io.dxf`, :mod:`freecad_origami.io.svg_write`) consume; both
:class:`CreasePattern2D` and :class:`~freecad_origami.fabrication.nets.Net` provide
``drawing()``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.sparse.csgraph import breadth_first_order

from ..errors import InvalidSurfaceError, NotDevelopableError  # noqa: F401 (re-exported)
from .. import tolerances as tol
from .polygon import signed_area

__all__ = ["CreasePattern2D", "LineDrawing", "NotDevelopableError", "unfold", "as_drawing",
           "panel_frames", "place_on_edge", "CLOSURE_REL", "DEFECT_ABS", "PLANAR_REL"]

#: Fabrication tolerances (named, with their reasons, in :mod:`freecad_origami.tolerances`):
#: closure error above which a pattern is not developable, largest angle defect of a
#: developable vertex, largest panel out-of-plane deviation accepted for unfolding
CLOSURE_REL = tol.FABRICATION_CLOSURE_REL
DEFECT_ABS = tol.FABRICATION_DEFECT_ABS
PLANAR_REL = tol.FABRICATION_PLANAR_REL

#: letters a LineDrawing may carry: FOLD assignments plus T (outline of a glue tab)
DRAWING_KINDS = ("B", "M", "V", "F", "U", "C", "J", "T")


# --------------------------------------------------------------------------- drawing
@dataclass
class LineDrawing:
    """2D line data for the writers.

    Attributes
    ----------
    segments : (S, 2, 2) float
        Segment end points.
    kinds : (S,) str
        One letter per segment: B boundary, M mountain, V valley, F flat/facet, U unassigned
        (undriven hinge), C cut, J join, T glue-tab outline (a cut).
    fold_angle : (S,) float
        Target fold angle in degrees (valley +), NaN when unknown.
    outlines : list of (k, 2) float arrays
        Closed cut outlines with the material on the left (outer loops counter-clockwise,
        holes clockwise); segments of kinds B, C and T that lie on an outline are listed in
        ``segments`` too.
    on_outline : (S,) bool
        True for the segments that are part of an outline (a laser profile cuts the
        outline instead of these).
    """
    segments: np.ndarray
    kinds: np.ndarray
    fold_angle: np.ndarray
    outlines: list = field(default_factory=list)
    on_outline: np.ndarray = None

    def __post_init__(self):
        self.segments = np.asarray(self.segments, dtype=float).reshape(-1, 2, 2)
        self.kinds = np.asarray(self.kinds, dtype="<U1").reshape(-1)
        self.fold_angle = np.asarray(self.fold_angle, dtype=float).reshape(-1)
        if self.on_outline is None:
            self.on_outline = np.zeros(len(self.segments), dtype=bool)
        self.on_outline = np.asarray(self.on_outline, dtype=bool).reshape(-1)
        n = len(self.segments)
        if not (len(self.kinds) == len(self.fold_angle) == len(self.on_outline) == n):
            raise ValueError("LineDrawing: segments, kinds, fold_angle, on_outline differ in length")
        self.outlines = [np.asarray(o, dtype=float).reshape(-1, 2) for o in self.outlines]

    @property
    def scale(self):
        """Mean segment length (1 for an empty drawing)."""
        if len(self.segments) == 0:
            return 1.0
        d = np.linalg.norm(self.segments[:, 1] - self.segments[:, 0], axis=1)
        m = float(d.mean())
        return m if m > 0 else 1.0

    def scaled(self, k):
        """The same drawing with every length multiplied by ``k`` (> 0): what a writer in
        millimetres needs, without computing the pattern again at the new size."""
        k = float(k)
        if not (np.isfinite(k) and k > 0):
            raise InvalidSurfaceError(f"LineDrawing.scaled: the factor must be a positive "
                                      f"number, got {k}")
        return LineDrawing(segments=self.segments * k, kinds=self.kinds.copy(),
                           fold_angle=self.fold_angle.copy(),
                           outlines=[o * k for o in self.outlines],
                           on_outline=self.on_outline.copy())

    def bounds(self):
        """(xmin, ymin, xmax, ymax) of all segments and outlines."""
        pts = [self.segments.reshape(-1, 2)] + list(self.outlines)
        P = np.vstack([p for p in pts if len(p)]) if any(len(p) for p in pts) \
            else np.zeros((1, 2))
        return (float(P[:, 0].min()), float(P[:, 1].min()),
                float(P[:, 0].max()), float(P[:, 1].max()))


def sheet_scale(extent, fit=None, scale=None):
    """The factor from model units to the sheet's millimetres: ``scale`` as given, or ``fit``
    mm for the longest side ``extent`` (model units: of a drawing, ``max`` of its bounds'
    sides, or of a solid's box); 1 when neither is given. Raises
    :class:`~freecad_origami.errors.ParameterError` for both, or a factor that is not a
    positive number."""
    from ..errors import ParameterError
    if fit is not None and scale is not None:
        raise ParameterError("give a scale factor or a size to fit, not both")
    if scale is not None:
        k = float(scale)
    elif fit is not None:
        extent = float(extent)
        k = float(fit) / extent if extent > 0 else float("nan")
    else:
        return 1.0
    if not (np.isfinite(k) and k > 0):
        raise ParameterError(f"the scale factor must be a positive number (got {k:g}): the "
                             f"size to fit and the extent it is measured on must be > 0")
    return k


def drawing_extent(drawing):
    """The longest side of a drawing's bounding box."""
    x0, y0, x1, y1 = drawing.bounds()
    return max(x1 - x0, y1 - y0)


def as_drawing(obj):
    """A :class:`LineDrawing` from a drawing, a CreasePattern2D, a Net, or a flat/
    developable :class:`~freecad_origami.core.surface.Surface` (unfolded first)."""
    if isinstance(obj, LineDrawing):
        return obj
    if hasattr(obj, "drawing"):
        return obj.drawing()
    if hasattr(obj, "panels") and hasattr(obj, "vertices") and hasattr(obj, "edges"):
        return unfold(obj).drawing()
    raise TypeError(f"cannot draw a {type(obj).__name__}: expected a CreasePattern2D, a Net, "
                    f"a LineDrawing or a Surface")


# --------------------------------------------------------------------------- pattern
@dataclass
class CreasePattern2D:
    """A crease pattern: the isometric 2D image of a developable surface.

    Attributes
    ----------
    points2d : (V, 2) float
        Vertex positions in the plane (vertex indices as in the surface).
    panels : tuple of int arrays
        Panels, counter-clockwise in the plane (as in the surface).
    edges : (E, 2) int
        Edges ``u < v`` as in the surface.
    assignment : (E,) str
        FOLD letters; ``U`` foldlines of a folded input get M/V from the fold sign.
    fold_angle : (E,) float
        Fold angle in degrees (valley +): the surface's target where known, else the
        dihedral of the (folded) input; NaN when unknown (flat input without targets).
    closure_error : float
        Largest distance between the 2D positions a vertex gets from its different panels,
        divided by the model scale.
    developable : bool
        ``closure_error <= closure_tol`` and every interior |angle defect| <= ``angle_tol``.
    angle_defects : (V,) float
        2π − sector-angle sum at interior vertices (0 elsewhere), radians.
    root : int
        The panel placed first.
    boundary_loops : list of int arrays
        The surface's boundary loops (material on the left in 2D).
    name : str
    scale : float
        The surface's scale (mean edge length) the closure error is relative to.
    """
    points2d: np.ndarray
    panels: tuple
    edges: np.ndarray
    assignment: np.ndarray
    fold_angle: np.ndarray
    closure_error: float
    developable: bool
    angle_defects: np.ndarray
    root: int
    boundary_loops: list
    name: str = ""
    scale: float = 1.0

    @property
    def n_vertices(self):
        return len(self.points2d)

    def edge_lengths(self):
        """(E,) 2D edge lengths."""
        d = self.points2d[self.edges[:, 1]] - self.points2d[self.edges[:, 0]]
        return np.sqrt(np.einsum("ij,ij->i", d, d))

    def signed_areas(self):
        """(F,) signed panel areas in the plane (positive: counter-clockwise)."""
        out = np.empty(len(self.panels))
        for i, p in enumerate(self.panels):
            out[i] = signed_area(self.points2d[p])
        return out

    def drawing(self):
        """The pattern as a :class:`LineDrawing` (one segment per edge; the boundary loops
        as cut outlines)."""
        P = self.points2d
        segs = np.stack([P[self.edges[:, 0]], P[self.edges[:, 1]]], axis=1)
        bnd = np.zeros(len(self.edges), dtype=bool)
        outlines = []
        key = {(int(u), int(v)): i for i, (u, v) in enumerate(self.edges)}
        for loop in self.boundary_loops:
            outlines.append(P[loop])
            for a, b in zip(loop, np.roll(loop, -1)):
                a, b = int(a), int(b)
                bnd[key[(a, b) if a < b else (b, a)]] = True
        return LineDrawing(segs, self.assignment.copy(), self.fold_angle.copy(),
                           outlines=outlines, on_outline=bnd)

    def to_surface(self):
        """A flat :class:`~freecad_origami.core.surface.Surface` (z = 0) carrying the
        assignment and fold angles (for the FOLD/SVG writers)."""
        from ..core.surface import Surface
        return Surface(self.points2d, [p.tolist() for p in self.panels],
                       assignment=self.assignment, fold_angle=self.fold_angle,
                       name=self.name, metadata={"unfolded": True})


# --------------------------------------------------------------------------- helpers
def panel_frames(surface):
    """Each panel's own planar shape: a list of (k, 2) arrays, the panel's corners in an
    orthonormal frame of its plane (origin at its first corner, x along its first edge,
    y = normal × x), so lengths and angles are those of 3D and the polygon is
    counter-clockwise. Raises :class:`InvalidSurfaceError` for a degenerate panel."""
    X = surface.vertices
    N = surface.panel_normals
    out = []
    for f, p in enumerate(surface.panels):
        Q = X[p]
        n = N[f]
        e1 = Q[1] - Q[0]
        e1 = e1 - np.dot(e1, n) * n
        L = np.linalg.norm(e1)
        if L == 0 or not np.isfinite(L) or np.linalg.norm(n) == 0:
            raise InvalidSurfaceError(f"panel {f} is degenerate (zero first edge or normal)")
        e1 /= L
        e2 = np.cross(n, e1)
        D = Q - Q[0]
        out.append(np.column_stack([D @ e1, D @ e2]))
    return out


def place_on_edge(local, i, j, Pi, Pj):
    """Rigid motion (rotation + translation, no reflection) of the polygon ``local`` that
    maps its corner ``i`` to ``Pi`` and the direction of corner ``j`` to that of ``Pj``;
    corners i and j are then set exactly to Pi, Pj (so shared edges coincide bit for bit)."""
    a = local[j] - local[i]
    b = np.asarray(Pj, float) - np.asarray(Pi, float)
    na, nb = np.hypot(*a), np.hypot(*b)
    a, b = a / na, b / nb
    c = a[0] * b[0] + a[1] * b[1]
    s = a[0] * b[1] - a[1] * b[0]
    R = np.array([[c, -s], [s, c]])
    out = (local - local[i]) @ R.T + Pi
    out[i] = Pi
    out[j] = Pj
    return out


def _root_placement(surface, f, local):
    """Place the root panel so the pattern overlays the surface seen from +z: x along the
    projection of the global x-axis onto the panel plane, centroid at the 3D centroid's (x, y).
    For a flat input in the xy-plane this is the identity (up to rounding)."""
    X = surface.vertices
    p = surface.panels[f]
    n = surface.panel_normals[f]
    ex = np.array([1.0, 0.0, 0.0]) - n[0] * n
    if np.linalg.norm(ex) < 1e-6:
        ex = np.array([0.0, 1.0, 0.0]) - n[1] * n
    ex /= np.linalg.norm(ex)
    ey = np.cross(n, ex)
    Q = X[p]
    c = Q.mean(axis=0)
    D = Q - c
    P = np.column_stack([D @ ex, D @ ey]) + c[:2]
    # keep the panel's own shape exactly: map the local polygon onto this placement
    return place_on_edge(local, 0, 1, P[0], P[1])


def _central_panel(surface):
    """A panel near the centre of the dual graph (double-sweep BFS), to keep chains short."""
    A = surface.dual_adjacency
    if surface.n_panels <= 2:
        return 0
    order, pred = breadth_first_order(A, 0, directed=False, return_predecessors=True)
    a = int(order[-1])
    order, pred = breadth_first_order(A, a, directed=False, return_predecessors=True)
    b = int(order[-1])
    path = [b]
    while path[-1] != a:
        path.append(int(pred[path[-1]]))
    return path[len(path) // 2]


def _tree_edges(surface):
    """dict {(f, g): edge index} for panels adjacent across a foldline (both orders)."""
    fp = surface.foldline_panels
    out = {}
    for e, (f, g) in zip(surface.foldlines, fp):
        out.setdefault((int(f), int(g)), int(e))
        out.setdefault((int(g), int(f)), int(e))
    return out


def pattern_edge_data(surface, *, angle_tol=None):
    """(assignment, fold_angle_deg) for a pattern of ``surface``.

    fold angle: the surface's target where finite, else the current dihedral (degrees) where
    the surface is folded (|dihedral| above ``angle_tol``), else NaN. Boundary edges keep
    their target (NaN usually). Assignment: the surface's letters; a ``U`` foldline whose
    (target or current) angle is non-zero becomes V (positive) or M (negative)."""
    if angle_tol is None:
        angle_tol = 1e3 * tol.ANGLE_ABS
    assign = np.array(surface.assignment, dtype="<U1").copy()
    target = np.array(surface.fold_angle, dtype=float).copy()
    dihedral = np.degrees(surface.fold_angles)
    interior = ~surface.is_boundary_edge
    folded = interior & (np.abs(np.radians(dihedral)) > angle_tol)
    use = ~np.isfinite(target) & folded
    target[use] = dihedral[use]
    u = (assign == "U") & interior & np.isfinite(target) & (np.abs(target) > 0)
    assign[u & (target > 0)] = "V"
    assign[u & (target < 0)] = "M"
    return assign, target


# --------------------------------------------------------------------------- unfold
def unfold(surface, *, root=None, strict=True, angle_tol=DEFECT_ABS, closure_tol=CLOSURE_REL,
           planar_tol=PLANAR_REL):
    """Unfold a developable surface isometrically into the plane.

    Parameters
    ----------
    surface : Surface
        A developable disk (every interior vertex angle sum 2π), folded or flat, with
        planar panels.
    root : int, optional
        The panel placed first (default: a panel near the centre of the dual graph). Its
        placement overlays the surface seen from +z (identity for a flat xy-input).
    strict : bool
        Raise :class:`NotDevelopableError` if an interior |angle defect| exceeds
        ``angle_tol`` (radians) or the closure error exceeds ``closure_tol`` (relative to
        the scale), and :class:`InvalidSurfaceError` for a panel deviating from its plane by
        more than ``planar_tol`` × scale. With ``False`` the result is returned with
        ``developable = False``.
    angle_tol, closure_tol, planar_tol : float
        Defaults :data:`DEFECT_ABS`, :data:`CLOSURE_REL`, :data:`PLANAR_REL`.

    Returns
    -------
    CreasePattern2D
    """
    F = surface.n_panels
    if F == 0:
        raise InvalidSurfaceError("unfold: the surface has no panels")
    scale = float(surface.scale)
    if strict:
        pe = surface.planarity_error
        bad = np.flatnonzero(pe > planar_tol * scale)
        if len(bad):
            f = int(bad[np.argmax(pe[bad])])
            raise InvalidSurfaceError(
                f"unfold: panel {f} is not planar (deviation {pe[f]:.3g}, scale {scale:.3g}); "
                f"an isometric unfolding needs planar panels")
    defects = np.zeros(surface.n_vertices)
    iv = surface.interior_vertices
    defects[iv] = surface.angle_defects[iv]
    if root is None:
        root = _central_panel(surface)
    root = int(root)
    if not 0 <= root < F:
        raise InvalidSurfaceError(f"unfold: root panel {root} out of range 0..{F - 1}")

    local = panel_frames(surface)
    order, pred = breadth_first_order(surface.dual_adjacency, root, directed=False,
                                      return_predecessors=True)
    if len(order) != F:
        raise InvalidSurfaceError("unfold: the panels are not connected across foldlines")
    shared = _tree_edges(surface)
    E = surface.edges
    placed = [None] * F
    V = surface.n_vertices
    pts = np.full((V, 2), np.nan)
    for f in order:
        f = int(f)
        p = surface.panels[f]
        if f == root:
            P = _root_placement(surface, f, local[f])
        else:
            g = int(pred[f])
            u, v = E[shared[(f, g)]]
            pos = {int(w): k for k, w in enumerate(p)}
            gp = {int(w): k for k, w in enumerate(surface.panels[g])}
            Pg = placed[g]
            P = place_on_edge(local[f], pos[int(u)], pos[int(v)], Pg[gp[int(u)]], Pg[gp[int(v)]])
        placed[f] = P
        new = np.isnan(pts[p, 0])
        pts[p[new]] = P[new]

    corners = np.vstack(placed)
    cv = surface.halfedges[:, 0]
    err = np.sqrt(((corners - pts[cv]) ** 2).sum(axis=1))
    closure = float(err.max() / scale) if len(err) else 0.0
    max_defect = float(np.abs(defects).max()) if len(defects) else 0.0
    developable = bool(closure <= closure_tol and max_defect <= angle_tol)
    if strict and not developable:
        if max_defect > angle_tol:
            w = int(np.argmax(np.abs(defects)))
            finding = (f"interior vertex {w} has sector-angle sum "
                       f"{np.degrees(2 * np.pi - defects[w]):.6f}° (defect "
                       f"{np.degrees(defects[w]):.3g}°, closure error {closure:.3g})")
            raise NotDevelopableError(
                f"unfold: the surface is not developable: {finding}; it unfolds only as a "
                f"net with cuts", finding=finding)
        w = int(cv[np.argmax(err)])
        finding = (f"the unfolding does not close (closure error {closure:.3g} of the scale "
                   f"at vertex {w}) although every vertex is developable: the surface is not "
                   f"a disk (kind {surface.kind!r})")
        raise NotDevelopableError(f"unfold: {finding}; it unfolds only as a net with cuts",
                                  finding=finding)
    assign, angle = pattern_edge_data(surface)
    return CreasePattern2D(
        points2d=pts, panels=tuple(np.array(p) for p in surface.panels), edges=E.copy(),
        assignment=assign, fold_angle=angle, closure_error=closure, developable=developable,
        angle_defects=defects, root=root,
        boundary_loops=[np.array(l) for l in surface.boundary_loops],
        name=surface.name, scale=scale)
