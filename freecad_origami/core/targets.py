"""Target surfaces for fitting a design (:mod:`freecad_origami.core.fitting`).

A *target* is any object with

* ``closest_points(P) -> (Q, N)``: for (k, 3) points P, the closest points Q (k, 3) on the
  target and the unit normals N (k, 3) there;
* ``size``: a length, the diagonal of the target's bounding box (distances are reported
  relative to it).

:class:`MeshTarget` is a triangulated face (a CAD face's tessellation: :mod:`freecad_origami.io.target`
reads STEP/BREP files into one, the workbench builds one from a FreeCAD face).
:class:`CylinderTarget`, :class:`SaddleTarget` and :class:`SphereTarget` are analytic surfaces with exact closest points,
used to measure a fit independently of any tessellation; their ``mesh()`` gives the
triangulated patch.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .. import tolerances as tol
from ..errors import InvalidSurfaceError

__all__ = ["MeshTarget", "CylinderTarget", "SaddleTarget", "SphereTarget", "check_target",
           "cylinder_over", "saddle_over"]


def check_target(target):
    """``target`` if it has ``closest_points`` and a positive finite ``size``, else an
    :class:`~freecad_origami.errors.InvalidSurfaceError` naming what is missing."""
    if not callable(getattr(target, "closest_points", None)):
        raise InvalidSurfaceError(f"a fitting target needs closest_points(P); "
                                  f"{type(target).__name__} has none")
    try:
        size = float(target.size)
    except (AttributeError, TypeError, ValueError):
        raise InvalidSurfaceError(f"a fitting target needs a numeric size; "
                                  f"{type(target).__name__} has none") from None
    if not (np.isfinite(size) and size > 0):
        raise InvalidSurfaceError(f"the fitting target's size must be positive, got {size!r}")
    return target


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def _closest_on_triangles(P, A, B, C):
    """Closest points on triangles (A, B, C) to points P (all (n, 3), paired row by row) and
    their barycentric coordinates (n, 3) (the region test of Ericson, *Real-Time Collision
    Detection* §5.1.5, vectorised)."""
    ab, ac, ap = B - A, C - A, P - A
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    bp = P - B
    d3 = np.einsum("ij,ij->i", ab, bp)
    d4 = np.einsum("ij,ij->i", ac, bp)
    cp = P - C
    d5 = np.einsum("ij,ij->i", ab, cp)
    d6 = np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    n = len(P)
    bary = np.zeros((n, 3))
    done = np.zeros(n, dtype=bool)

    def put(mask, u, v, w):
        m = mask & ~done
        bary[m, 0], bary[m, 1], bary[m, 2] = u[m], v[m], w[m]
        done[m] = True

    one, zero = np.ones(n), np.zeros(n)
    with np.errstate(divide="ignore", invalid="ignore"):
        put((d1 <= 0) & (d2 <= 0), one, zero, zero)                    # vertex A
        put((d3 >= 0) & (d4 <= d3), zero, one, zero)                   # vertex B
        put((d6 >= 0) & (d5 <= d6), zero, zero, one)                   # vertex C
        t = d1 / (d1 - d3)
        put((vc <= 0) & (d1 >= 0) & (d3 <= 0), 1 - t, t, zero)        # edge AB
        t = d2 / (d2 - d6)
        put((vb <= 0) & (d2 >= 0) & (d6 <= 0), 1 - t, zero, t)        # edge AC
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        put((va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0), zero, 1 - t, t)  # edge BC
        s = va + vb + vc
        s = np.where(s != 0, s, 1.0)
        put(np.ones(n, dtype=bool), va / s, vb / s, vc / s)            # inside
    Q = bary[:, :1] * A + bary[:, 1:2] * B + bary[:, 2:] * C
    return Q, bary


class MeshTarget:
    """A triangulated target surface: ``vertices`` (n, 3), ``triangles`` (m, 3) indices.

    Normals are the area-weighted vertex normals interpolated over each triangle (so they
    turn smoothly across the tessellation), oriented like the triangles' winding.
    ``closest_points`` is exact on the triangles: candidates come from a k-d tree of sample
    points on the triangles (:meth:`_build_samples`), searched out to the best distance so
    far + the samples' spacing, which cannot miss a closer triangle."""

    def __init__(self, vertices, triangles, name=""):
        V = np.asarray(vertices, dtype=float)
        T = np.asarray(triangles)
        if V.ndim != 2 or V.shape[1] != 3 or len(V) < 3:
            raise InvalidSurfaceError(f"a mesh target needs (n ≥ 3, 3) vertices, got "
                                      f"shape {V.shape}")
        if not np.isfinite(V).all():
            raise InvalidSurfaceError("a mesh target's vertices must be finite")
        if T.ndim != 2 or T.shape[1] != 3 or len(T) == 0:
            raise InvalidSurfaceError(f"a mesh target needs (m ≥ 1, 3) triangles, got "
                                      f"shape {T.shape}")
        if not np.issubdtype(T.dtype, np.integer):
            if not np.all(np.asarray(T, float) == np.round(np.asarray(T, float))):
                raise InvalidSurfaceError("a mesh target's triangles must be vertex indices")
        T = T.astype(np.int64)
        if T.min() < 0 or T.max() >= len(V):
            raise InvalidSurfaceError(f"a mesh target's triangle refers to vertex "
                                      f"{int(T.max()) if T.max() >= len(V) else int(T.min())}, "
                                      f"outside 0..{len(V) - 1}")
        A, B, C = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
        fn = np.cross(B - A, C - A)
        area2 = np.linalg.norm(fn, axis=1)
        self.size = float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))
        if self.size <= 0:
            raise InvalidSurfaceError("a mesh target's vertices all coincide")
        keep = area2 > tol.TARGET_SLIVER_REL * self.size ** 2
        if not keep.any():
            raise InvalidSurfaceError("every triangle of the mesh target has zero area")
        T, fn = T[keep], fn[keep]
        self.vertices = V
        self.triangles = T
        self.name = name
        vn = np.zeros_like(V)
        for k in range(3):
            np.add.at(vn, T[:, k], fn)                 # area-weighted (|fn| = 2 × area)
        self.vertex_normals = _unit(vn)
        self.face_normals = _unit(fn)
        self._A, self._B, self._C = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
        # each triangle's bounding sphere (centroid, farthest corner): a lower bound of the
        # distance to it, |p − centroid| − reach
        self._centroid = (self._A + self._B + self._C) / 3.0
        self._reach = np.max(np.stack([np.linalg.norm(X - self._centroid, axis=1)
                                       for X in (self._A, self._B, self._C)]), axis=0)
        # and its plane's distance |n · p − offset|, another lower bound
        self._offset = np.einsum("ij,ij->i", self.face_normals, self._A)
        self._build_samples()

    def _build_samples(self):
        """A k-d tree of sample points on the triangles, every point of a triangle within
        ``self._spacing`` of one of its samples: a triangle whose longest edge is L gets the
        barycentric grid of level n = ⌈L / spacing⌉ (spacing: the median longest edge, at most
        1 % of the size, so a tessellation's long slivers are subdivided instead of widening
        every search)."""
        A, B, C = self._A, self._B, self._C
        longest = np.max(np.stack([np.linalg.norm(B - A, axis=1), np.linalg.norm(C - B, axis=1),
                                   np.linalg.norm(A - C, axis=1)]), axis=0)
        spacing = min(float(np.median(longest)), self.size * tol.TARGET_SAMPLE_SPACING_REL)
        levels = np.maximum(1, np.ceil(longest / spacing).astype(np.int64))
        while int(((levels + 1) * (levels + 2) // 2).sum()) > tol.TARGET_MAX_SAMPLES:
            spacing *= 2.0
            levels = np.maximum(1, np.ceil(longest / spacing).astype(np.int64))
        pts, owner = [], []
        for n in np.unique(levels):
            idx = np.flatnonzero(levels == n)
            i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
            keep = (i + j) <= n
            u, v = i[keep] / n, j[keep] / n                      # weights of B and C
            P = (A[idx, None, :] * (1 - u - v)[None, :, None] + B[idx, None, :] * u[None, :, None]
                 + C[idx, None, :] * v[None, :, None])
            pts.append(P.reshape(-1, 3))
            owner.append(np.repeat(idx, len(u)))
        self._samples = np.concatenate(pts)
        self._owner = np.concatenate(owner)
        # any point of a triangle is within (its longest edge / level) ≤ spacing of a sample
        self._spacing = float((longest / levels).max())
        self._tree = cKDTree(self._samples)

    @property
    def n_triangles(self):
        return len(self.triangles)

    @property
    def area(self):
        return float(0.5 * np.linalg.norm(np.cross(self._B - self._A, self._C - self._A),
                                          axis=1).sum())

    def closest_points(self, P):
        """(Q, N): the closest points on the triangles to P (k, 3) and the unit normals.

        A first guess from the 8 nearest samples bounds each point's distance by d0; every
        triangle that may be closer has a sample within d0 + spacing. A point far inside a
        closed target (near a sphere's centre) has most samples in that ball: for it, and
        whenever the ball holds more samples than there are triangles, the candidates are the
        triangles whose bounding sphere and plane both come within d0 + spacing instead. The pairs are processed in
        chunks of at most ``tolerances.TARGET_PAIRS_CHUNK`` (bounded memory)."""
        P = np.asarray(P, dtype=float).reshape(-1, 3)
        k = len(P)
        if k == 0:
            return np.zeros((0, 3)), np.zeros((0, 3))
        m = self.n_triangles
        nn = min(8, len(self._samples))
        _, first = self._tree.query(P, k=nn)
        first = self._owner[np.asarray(first).reshape(k, nn)]
        pi = np.repeat(np.arange(k), nn)
        ti = first.ravel()
        Q0, _ = _closest_on_triangles(P[pi], self._A[ti], self._B[ti], self._C[ti])
        d0 = np.linalg.norm(Q0 - P[pi], axis=1).reshape(k, nn).min(axis=1)
        radius = d0 + self._spacing
        counts = np.asarray(self._tree.query_ball_point(P, radius, return_length=True))
        heavy = counts > m
        Qb, bb, tb = np.zeros((k, 3)), np.zeros((k, 3)), np.zeros(k, dtype=np.int64)
        light = np.flatnonzero(~heavy)
        start = 0
        while start < len(light):            # chunks of at most TARGET_PAIRS_CHUNK samples
            total = np.cumsum(counts[light[start:]])
            stop = start + max(1, int(np.searchsorted(total, tol.TARGET_PAIRS_CHUNK, "right")))
            idx = light[start:stop]
            near = self._tree.query_ball_point(P[idx], radius[idx])
            pi = np.concatenate([np.full(len(c), i) for i, c in zip(idx, near)]).astype(np.int64)
            ti = self._owner[np.concatenate([np.asarray(c, dtype=np.int64) for c in near])]
            self._nearest(P, pi, ti, Qb, bb, tb)
            start = stop
        heavy = np.flatnonzero(heavy)
        step = max(1, tol.TARGET_PAIRS_CHUNK // m)
        for s in range(0, len(heavy), step):
            idx = heavy[s:s + step]
            lower = np.maximum(np.linalg.norm(P[idx, None, :] - self._centroid[None], axis=2)
                               - self._reach[None],
                               np.abs(P[idx] @ self.face_normals.T - self._offset[None]))
            pi, ti = np.nonzero(lower <= radius[idx, None])
            self._nearest(P, idx[pi], ti, Qb, bb, tb)
        T = self.triangles[tb]
        N = (bb[:, :1] * self.vertex_normals[T[:, 0]] + bb[:, 1:2] * self.vertex_normals[T[:, 1]]
             + bb[:, 2:] * self.vertex_normals[T[:, 2]])
        bad = np.linalg.norm(N, axis=1) < tol.TARGET_SLIVER_REL
        N[bad] = self.face_normals[tb[bad]]
        return Qb, _unit(N)

    def _nearest(self, P, pi, ti, Qb, bb, tb):
        """For the candidate pairs (point pi, triangle ti), write the closest point of each
        point's nearest candidate into Qb, its barycentric coordinates into bb and the
        triangle into tb."""
        pair = np.unique(pi * self.n_triangles + ti)
        pi, ti = pair // self.n_triangles, pair % self.n_triangles
        Q, bary = _closest_on_triangles(P[pi], self._A[ti], self._B[ti], self._C[ti])
        d = np.linalg.norm(Q - P[pi], axis=1)
        order = np.lexsort((d, pi))                 # by point, then distance
        best = order[np.flatnonzero(np.r_[True, pi[order][1:] != pi[order][:-1]])]
        p = pi[best]
        Qb[p], bb[p], tb[p] = Q[best], bary[best], ti[best]

    def distances(self, P):
        Q, _ = self.closest_points(P)
        return np.linalg.norm(np.asarray(P, float).reshape(-1, 3) - Q, axis=1)

    def __repr__(self):
        return (f"<MeshTarget {self.name!r} {len(self.vertices)} vertices "
                f"{self.n_triangles} triangles size {self.size:.4g}>")


def _frame(axis):
    a = _unit(np.asarray(axis, dtype=float).reshape(3))
    if not np.linalg.norm(a) > 0:
        raise InvalidSurfaceError("the target's axis must be a non-zero vector")
    # e1: the x axis (else the y axis) made orthogonal to the axis; (e1, e2, axis) right-handed
    helper = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = _unit(helper - (helper @ a) * a)
    return e1, np.cross(a, e1), a


class CylinderTarget:
    """The patch of the cylinder of ``radius`` about the line through ``center`` along
    ``axis``, between the heights ``height`` = (h0, h1) along the axis and the angles
    ``angles`` = (φ0, φ1) (degrees, from the axis frame's first direction). Closest points
    are taken on the whole cylinder (a fit stays inside the patch); ``size`` is the patch's
    bounding-box diagonal. Normals point away from the axis."""

    def __init__(self, radius, axis=(0.0, 0.0, 1.0), center=(0.0, 0.0, 0.0), *,
                 height=(-1.0, 1.0), angles=(-30.0, 30.0)):
        self.radius = float(radius)
        if not (np.isfinite(self.radius) and self.radius > 0):
            raise InvalidSurfaceError(f"cylinder radius must be positive, got {radius!r}")
        self.e1, self.e2, self.axis = _frame(axis)
        self.center = np.asarray(center, dtype=float).reshape(3)
        self.height = (float(height[0]), float(height[1]))
        self.angles = (float(angles[0]), float(angles[1]))
        if not (self.height[1] > self.height[0] and self.angles[1] > self.angles[0]):
            raise InvalidSurfaceError("cylinder patch: height and angles must be increasing "
                                      "(low, high) pairs")
        pts = self.mesh(24, 24).vertices
        self.size = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))

    def point(self, phi_degrees, h):
        phi = np.radians(np.asarray(phi_degrees, dtype=float))
        h = np.asarray(h, dtype=float)
        return (self.center + h[..., None] * self.axis
                + self.radius * (np.cos(phi)[..., None] * self.e1
                                 + np.sin(phi)[..., None] * self.e2))

    def closest_points(self, P):
        P = np.asarray(P, dtype=float).reshape(-1, 3)
        Y = P - self.center
        h = Y @ self.axis
        radial = Y - h[:, None] * self.axis
        N = _unit(radial)
        zero = np.linalg.norm(radial, axis=1) == 0
        N[zero] = self.e1                      # on the axis: every direction is closest
        return self.center + h[:, None] * self.axis + self.radius * N, N

    def distances(self, P):
        Q, _ = self.closest_points(P)
        return np.linalg.norm(np.asarray(P, float).reshape(-1, 3) - Q, axis=1)

    def mesh(self, n_angle=48, n_height=24):
        """The patch as a :class:`MeshTarget` (a grid of (n_angle + 1) × (n_height + 1))."""
        phi, h = np.meshgrid(np.linspace(*self.angles, n_angle + 1),
                             np.linspace(*self.height, n_height + 1), indexing="ij")
        return MeshTarget(self.point(phi, h).reshape(-1, 3), _grid_triangles(n_angle, n_height),
                          name="cylinder")


class SaddleTarget:
    """The hyperbolic paraboloid z = k·x·y over the square |x|, |y| ≤ ``half`` in the frame
    (``center``, axes ``e1``, ``e2``, ``n`` = e1 × e2 from ``axis`` = n). ``curvature`` k; the
    surface is doubly ruled (its patch is the ruled surface between two skew edges). Closest
    points on the whole graph (Newton on the foot-point equations); ``size`` is the patch's
    bounding-box diagonal; normals point along +n at the centre."""

    def __init__(self, curvature, half=1.0, axis=(0.0, 0.0, 1.0), center=(0.0, 0.0, 0.0)):
        self.k = float(curvature)
        self.half = float(half)
        if not (np.isfinite(self.k) and np.isfinite(self.half) and self.half > 0):
            raise InvalidSurfaceError("saddle: curvature must be finite and half positive")
        self.e1, self.e2, self.axis = _frame(axis)
        self.center = np.asarray(center, dtype=float).reshape(3)
        pts = self.mesh(24).vertices
        self.size = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))

    def point(self, u, v):
        u, v = np.asarray(u, dtype=float), np.asarray(v, dtype=float)
        return (self.center + u[..., None] * self.e1 + v[..., None] * self.e2
                + (self.k * u * v)[..., None] * self.axis)

    def closest_points(self, P):
        P = np.asarray(P, dtype=float).reshape(-1, 3)
        Y = P - self.center
        px, py, pz = Y @ self.e1, Y @ self.e2, Y @ self.axis
        k = self.k
        u, v = px.copy(), py.copy()
        # minimise |(u, v, k u v) − p|²: gradient g and Hessian H of half the squared distance
        for _ in range(tol.SADDLE_NEWTON_ITERATIONS):
            r = k * u * v - pz
            gu = (u - px) + r * k * v
            gv = (v - py) + r * k * u
            huu = 1 + (k * v) ** 2
            hvv = 1 + (k * u) ** 2
            huv = k * k * u * v + r * k
            det = huu * hvv - huv * huv
            det = np.where(np.abs(det) > tol.TINY, det, tol.TINY)
            du = (hvv * gu - huv * gv) / det
            dv = (huu * gv - huv * gu) / det
            u, v = u - du, v - dv
            if max(np.abs(du).max(), np.abs(dv).max()) <= tol.SADDLE_FOOT_REL * self.size:
                break
        Q = self.point(u, v)
        N = _unit((-k * v)[:, None] * self.e1 + (-k * u)[:, None] * self.e2 + self.axis)
        return Q, N

    def distances(self, P):
        Q, _ = self.closest_points(P)
        return np.linalg.norm(np.asarray(P, float).reshape(-1, 3) - Q, axis=1)

    def mesh(self, n=32):
        """The patch as a :class:`MeshTarget` ((n + 1)² grid)."""
        u, v = np.meshgrid(np.linspace(-self.half, self.half, n + 1),
                           np.linspace(-self.half, self.half, n + 1), indexing="ij")
        return MeshTarget(self.point(u, v).reshape(-1, 3), _grid_triangles(n, n),
                          name="saddle")


class SphereTarget:
    """The sphere of ``radius`` about ``center`` (a Part sphere's face). Exact closest points
    (the centre itself is as close to every point: it gets the axis frame's +z);
    ``size`` is the bounding box's diagonal 2√3 r; normals point outwards."""

    def __init__(self, radius, center=(0.0, 0.0, 0.0)):
        self.radius = float(radius)
        if not (np.isfinite(self.radius) and self.radius > 0):
            raise InvalidSurfaceError(f"sphere radius must be positive, got {radius!r}")
        self.center = np.asarray(center, dtype=float).reshape(3)
        if not np.isfinite(self.center).all():
            raise InvalidSurfaceError("the sphere's centre must be finite")
        self.size = float(2.0 * np.sqrt(3.0) * self.radius)

    def closest_points(self, P):
        P = np.asarray(P, dtype=float).reshape(-1, 3)
        Y = P - self.center
        N = _unit(Y)
        N[np.linalg.norm(Y, axis=1) == 0] = (0.0, 0.0, 1.0)
        return self.center + self.radius * N, N

    def distances(self, P):
        Q, _ = self.closest_points(P)
        return np.linalg.norm(np.asarray(P, float).reshape(-1, 3) - Q, axis=1)

    def mesh(self, n_longitude=96, n_latitude=48):
        """The sphere as a :class:`MeshTarget` tessellated like a CAD kernel's UV sphere:
        a longitude × latitude grid whose rows at the poles are slivers (dropped)."""
        lon, lat = np.meshgrid(np.linspace(0.0, 2 * np.pi, n_longitude + 1),
                               np.linspace(-np.pi / 2, np.pi / 2, n_latitude + 1),
                               indexing="ij")
        X = self.center + self.radius * np.stack([np.cos(lat) * np.cos(lon),
                                                  np.cos(lat) * np.sin(lon), np.sin(lat)], -1)
        return MeshTarget(X.reshape(-1, 3), _grid_triangles(n_longitude, n_latitude),
                          name="sphere")


def _box(surface):
    X = np.asarray(getattr(surface, "vertices", surface), dtype=float).reshape(-1, 3)
    lo, hi = X.min(axis=0), X.max(axis=0)
    return lo, hi, (lo + hi) / 2


def cylinder_over(surface, radius=None):
    """The cylinder patch a sheet lying along the x-y plane bends onto across x: axis along y
    through (centre x, ·, centre z − radius), so the patch's crest touches the box's centre;
    ``radius`` default: the box's x width; the patch spans 1.15 × that width of arc and the
    box's y extent + 5 % at each end."""
    lo, hi, c = _box(surface)
    width = float(hi[0] - lo[0])
    R = width if radius is None else float(radius)
    span = np.degrees(width / R) * TARGET_PATCH_OVERLAP
    margin = TARGET_PATCH_MARGIN * float(hi[1] - lo[1])
    # axis y: the frame's e1 is x and e2 = y × x = −z, so the crest (+z) is at −90°
    return CylinderTarget(R, axis=(0.0, 1.0, 0.0), center=(c[0], 0.0, c[2] - R),
                          height=(lo[1] - margin, hi[1] + margin),
                          angles=(-90.0 - span / 2, -90.0 + span / 2))


def saddle_over(surface, curvature=None):
    """The hyperbolic paraboloid z − z_c = k (x − x_c)(y − y_c) over a sheet's box (centre c),
    on a square of half side 0.55 × the box's x width; ``curvature`` k default: 1 / the box's
    x-y diagonal."""
    lo, hi, c = _box(surface)
    k = 1.0 / float(np.linalg.norm((hi - lo)[:2])) if curvature is None else float(curvature)
    return SaddleTarget(k, half=TARGET_PATCH_OVERLAP / 2 * float(hi[0] - lo[0]), center=c)


#: the patches of :func:`cylinder_over` and :func:`saddle_over` overlap the sheet's box by
#: this factor across x (the bent sheet stays inside), and by this fraction of y at each end
TARGET_PATCH_OVERLAP = 1.1
TARGET_PATCH_MARGIN = 0.05


def _grid_triangles(n, m):
    """Two triangles per cell of an (n + 1) × (m + 1) grid indexed i·(m + 1) + j."""
    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    a = (i * (m + 1) + j).ravel()
    b, c, d = a + (m + 1), a + (m + 1) + 1, a + 1
    return np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
