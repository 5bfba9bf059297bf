"""Closed polyhedra as plain numpy data, and a clearance test between convex ones.

A :class:`Polyhedron` holds vertices (n, 3) and planar polygonal faces (int arrays,
counter-clockwise seen from outside, i.e. outward orientation by the right-hand rule).
It is what the fabrication layer produces (thick panels, hinge pieces) and what the
writers consume (STEP through cadquery or FreeCAD's Part, OBJ).

A convex solid given by half-spaces (:func:`polyhedron_from_halfspaces`) gets its vertices
from plane triples; where planes meet at a fraction of a degree (a bevel close to 90° from
the panel normal beside the slab's faces) those faces may not agree along an edge, and the
solid is built again by :func:`clip_halfspaces` (a box cut by one plane after the other),
whose shell is closed by construction.

Clearance between two convex polyhedra (:func:`convex_clearance`) is a separating-axis
test over the face normals of both and the cross products of their edge directions:

* if some axis separates them the result is the largest separation found (> 0); this is
  a lower bound of the Euclidean distance, exact when the closest features are a face and
  a vertex or two edges; we add the axis between the closest vertex pair, which makes the
  vertex–vertex case exact too;
* otherwise they overlap and the result is minus the penetration depth (the smallest
  translation that separates them), which the candidate axes give exactly for polytopes.

Touching bodies (a shared hinge line, a shared vertex) give 0 up to rounding, so the sign
with a small relative tolerance separates "touching" from "interfering".
"""
from __future__ import annotations

import itertools

import numpy as np
from scipy.spatial import ConvexHull

from ..errors import OrigamiError
from ..tolerances import COINCIDENT_REL, DIVISION_GUARD, ROUNDOFF_REL


class Polyhedron:
    """A closed polyhedral solid: vertices (n, 3) and planar faces (outward, CCW).

    Parameters
    ----------
    vertices : array_like (n, 3)
    faces : sequence of sequences of int
    name : str
        A label (e.g. ``"panel 3"``) used in messages and as the STEP solid name.
    """

    def __init__(self, vertices, faces, name=""):
        X = np.array(vertices, dtype=float)
        if X.ndim != 2 or X.shape[1] != 3:
            raise OrigamiError(f"polyhedron {name!r}: vertices must be (n, 3), got {X.shape}")
        self.vertices = X
        self.faces = tuple(np.asarray(f, dtype=np.int64) for f in faces)
        self.name = name
        for i, f in enumerate(self.faces):
            if len(f) < 3 or f.min() < 0 or f.max() >= len(X):
                raise OrigamiError(f"polyhedron {name!r}: face {i} is invalid {f.tolist()}")

    def __repr__(self):
        return (f"<Polyhedron {self.name!r} V={len(self.vertices)} F={len(self.faces)} "
                f"volume={self.volume:.6g}>")

    # ---------------------------------------------------------------- measures
    @property
    def scale(self):
        """Bounding-box diagonal (the length scale for tolerances)."""
        if len(self.vertices) == 0:
            return 1.0
        s = float(np.linalg.norm(self.vertices.max(axis=0) - self.vertices.min(axis=0)))
        return s if s > 0 else 1.0

    def _halfedges(self):
        tails = np.concatenate(self.faces)
        heads = np.concatenate([np.roll(f, -1) for f in self.faces])
        owner = np.repeat(np.arange(len(self.faces)), [len(f) for f in self.faces])
        return tails, heads, owner

    def face_vector_areas(self):
        """(F, 3) Newell vectors: area times outward unit normal of each face."""
        X = self.vertices - self.vertices.mean(axis=0)
        a, b, owner = self._halfedges()
        out = np.zeros((len(self.faces), 3))
        np.add.at(out, owner, 0.5 * _cross3(X[a], X[b]))
        return out

    @property
    def face_normals(self):
        """(F, 3) outward unit normals (Newell)."""
        n = self.face_vector_areas()
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), DIVISION_GUARD)

    @property
    def area(self):
        return float(np.linalg.norm(self.face_vector_areas(), axis=1).sum())

    @property
    def volume(self):
        """Signed volume by the divergence theorem: V = (1/3) Σ_faces (x_f · A_f) with
        A_f the Newell vector area and x_f a point of the face (exact for planar faces;
        coordinates referred to the vertex centroid for accuracy)."""
        X = self.vertices - self.vertices.mean(axis=0)
        A = self.face_vector_areas()
        first = np.asarray([f[0] for f in self.faces])
        return float(np.einsum("ij,ij->", X[first], A) / 3.0)

    @property
    def edges(self):
        """(E, 2) undirected edges (u < v) used by the faces."""
        e = np.concatenate([np.column_stack([f, np.roll(f, -1)]) for f in self.faces])
        return np.unique(np.sort(e, axis=1), axis=0)

    # --------------------------------------------------------------- validity
    def check(self, rel_tol=COINCIDENT_REL):
        """A list of problems (empty if the solid is closed, manifold, outward oriented,
        with planar non-degenerate faces)."""
        problems = []
        X = self.vertices
        tol = rel_tol * self.scale
        if len(self.faces) < 4:
            problems.append(f"only {len(self.faces)} faces")
        directed = {}
        for i, f in enumerate(self.faces):
            for a, b in zip(f.tolist(), np.roll(f, -1).tolist()):
                if a == b:
                    problems.append(f"face {i} repeats vertex {a}")
                if (a, b) in directed:
                    problems.append(f"directed edge ({a}, {b}) used by faces "
                                    f"{directed[(a, b)]} and {i} (non-manifold or misoriented)")
                directed[(a, b)] = i
        for (a, b), i in directed.items():
            if (b, a) not in directed:
                problems.append(f"edge ({a}, {b}) of face {i} has no opposite face (open)")
        vec = self.face_vector_areas()
        for i, f in enumerate(self.faces):
            n = vec[i]
            area = float(np.linalg.norm(n))
            if area <= tol * tol:
                problems.append(f"face {i} is degenerate (area {area:.3g})")
                continue
            n = n / area
            d = (X[f] - X[f].mean(axis=0)) @ n
            if np.abs(d).max() > tol:
                problems.append(f"face {i} is not planar (deviation {np.abs(d).max():.3g})")
        used = np.zeros(len(X), dtype=bool)
        for f in self.faces:
            used[f] = True
        if not used.all():
            problems.append(f"{int((~used).sum())} unused vertices")
        if not problems and self.volume <= 0:
            problems.append(f"volume {self.volume:.6g} ≤ 0 (faces oriented inwards)")
        if not problems:
            chi = len(X) - len(self.edges) + len(self.faces)
            if chi % 2:
                problems.append(f"odd Euler characteristic {chi}")
        return problems

    @property
    def is_valid(self):
        return not self.check()

    def validate(self):
        """Raise :class:`OrigamiError` naming the first problem, else return self."""
        p = self.check()
        if p:
            raise OrigamiError(f"polyhedron {self.name!r} is invalid: {p[0]}"
                               + (f" (and {len(p) - 1} more)" if len(p) > 1 else ""))
        return self

    @property
    def is_convex(self):
        """True if every vertex lies behind every face plane (to a relative tolerance)."""
        X = self.vertices
        eps = COINCIDENT_REL * self.scale
        n = self.face_normals
        for i, f in enumerate(self.faces):
            if np.any((X - X[f[0]]) @ n[i] > eps):
                return False
        return True

    # ----------------------------------------------------------- conversions
    def transformed(self, R=None, t=None):
        """A copy moved by x → R x + t."""
        X = self.vertices
        if R is not None:
            X = X @ np.asarray(R, dtype=float).T
        if t is not None:
            X = X + np.asarray(t, dtype=float)
        return Polyhedron(X, self.faces, self.name)

    def triangles(self):
        """(T, 3) fan triangulation of the (convex or star-shaped) faces."""
        out = []
        for f in self.faces:
            for i in range(1, len(f) - 1):
                out.append((f[0], f[i], f[i + 1]))
        return np.asarray(out, dtype=np.int64).reshape(-1, 3)


# ---------------------------------------------------------------- construction
def polyhedron_from_halfspaces(normals, offsets, name="", rel_tol=COINCIDENT_REL, scale=None):
    """The convex polyhedron {x : normals · x ≤ offsets} with exact planar faces.

    Vertices are enumerated from plane triples (robust for the small plane sets of
    panels and hinge pieces; degenerate points where more than three planes meet are
    welded), and each face is the convex polygon of the vertices on its plane.
    Raises :class:`OrigamiError` if the region is empty, flat or unbounded.
    """
    N = np.asarray(normals, dtype=float)
    c = np.asarray(offsets, dtype=float)
    nn = np.linalg.norm(N, axis=1)
    if np.any(nn == 0):
        raise OrigamiError(f"{name}: a half-space has a zero normal")
    N = N / nn[:, None]
    c = c / nn
    m = len(N)
    if m < 4:
        raise OrigamiError(f"{name}: fewer than 4 half-spaces cannot bound a solid")
    # all plane triples i < j < k
    idx = np.fromiter(itertools.chain.from_iterable(itertools.combinations(range(m), 3)),
                      dtype=np.int64).reshape(-1, 3)
    A = N[idx]                                  # (T, 3, 3)
    det = np.linalg.det(A)
    ok = np.abs(det) > ROUNDOFF_REL
    A, idx = A[ok], idx[ok]
    P = np.linalg.solve(A, c[idx][..., None])[..., 0]
    if scale is None:
        # the model size from the admissible vertices (triples of nearly parallel planes
        # meet far away and must not inflate the tolerance)
        t0 = rel_tol * max(float(np.abs(c).max()), ROUNDOFF_REL)
        Q = P[np.all(P @ N.T <= c + t0, axis=1)]
        scale = float(np.linalg.norm(Q.max(axis=0) - Q.min(axis=0))) if len(Q) else 1.0
        scale = max(scale, ROUNDOFF_REL)
    tol = rel_tol * scale
    inside = np.all(P @ N.T <= c + tol, axis=1)
    P, idx = P[inside], idx[inside]
    if len(P) < 4:
        raise OrigamiError(f"{name}: the half-spaces bound no solid (empty or unbounded: "
                           f"{len(P)} vertices)")
    V, label = _weld(P, 10 * tol, labels=True)
    if len(V) < 4:
        raise OrigamiError(f"{name}: the half-spaces bound a degenerate solid")
    # a vertex lies on the planes it was computed from (all of them when several triples
    # gave the same point), and on a plane it is within ``tol`` of: a distance test alone
    # (10 tol, the weld radius) puts the corner of one plane onto a nearly parallel
    # neighbour (a bevel close to 90° beside a side plane) and breaks the faces along it
    on = np.abs(V @ N.T - c) <= tol             # (nV, m)
    on[np.repeat(label, 3), idx.ravel()] = True
    seen = set()
    rings = []
    corner = np.zeros(len(V), dtype=bool)
    for p in range(m):
        ids = np.flatnonzero(on[:, p])
        if len(ids) < 3:
            continue
        key = tuple(ids.tolist())
        if key in seen:          # duplicate plane
            continue
        seen.add(key)
        ring, straight = _face_ring(V, ids, N[p], tol)
        corner[ring[~straight]] = True
        rings.append(ring)
    # a vertex is dropped from a face only where it is straight in every face holding it
    # (a point inside an edge, from rounding): a corner of one face stays in all of them,
    # so the two faces along an edge always agree (a sliver beside a bevel close to 90°
    # has corners a few 1e-7 of its size apart that one face alone would call straight)
    faces = []
    for ring in rings:
        ring = ring[corner[ring]]
        if len(ring) >= 3:
            faces.append(np.asarray(ring, dtype=np.int64))
    ph = Polyhedron(V, faces, name)
    used = np.zeros(len(V), dtype=bool)
    for f in faces:
        used[f] = True
    if not used.all():
        # vertices dropped from every face (only possible through rounding): compact
        remap = -np.ones(len(V), dtype=np.int64)
        remap[used] = np.arange(int(used.sum()))
        ph = Polyhedron(V[used], [remap[f] for f in faces], name)
    if ph.volume <= tol ** 3:
        raise OrigamiError(f"{name}: the half-spaces bound a flat or empty solid")
    if not _edges_pair_up(ph.faces):
        # planes a fraction of a degree apart (a bevel close to 90° beside the top and bottom
        # planes, tiny edges) can still give faces that disagree along an edge: build the
        # same region by clipping, which closes the shell by construction
        lo, hi = P.min(axis=0), P.max(axis=0)
        pad = float(np.linalg.norm(hi - lo)) + scale
        clipped = clip_halfspaces(N, c, lo - pad, hi + pad, tol, name=name)
        problems = clipped.check()
        if problems:
            raise OrigamiError(f"{name}: its half-spaces give no closed solid ({problems[0]})")
        ph = clipped
    return ph


def _edges_pair_up(faces):
    """True when every directed edge of the faces is used once and its reverse once (a
    closed, consistently oriented shell; what the plane-triple faces can miss)."""
    a = np.concatenate(faces)
    b = np.concatenate([np.roll(f, -1) for f in faces])
    n = int(max(a.max(), b.max())) + 1
    fwd, rev = a * n + b, b * n + a
    return len(np.unique(fwd)) == len(fwd) and bool(np.isin(rev, fwd).all())


#: the faces of the starting box of :func:`clip_halfspaces`, outward counter-clockwise,
#: corner k = (x, y, z) bits of k
_BOX_FACES = ((0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2),
              (1, 3, 7, 5))


def clip_halfspaces(normals, offsets, lo, hi, tol, name=""):
    """The convex polyhedron {x : normals · x ≤ offsets} (unit normals) inside the box
    [lo, hi], by cutting the box with one plane after the other.

    Which side of a plane a vertex is on is decided once per vertex (beyond ``tol``: cut
    away; else kept), each cut edge gets one new point shared by its two faces, and the new
    face on the plane is the loop of the edges left without a partner: the shell is closed
    and its faces agree along every edge by construction, whatever the angles between the
    planes. Slower than the plane-triple enumeration of :func:`polyhedron_from_halfspaces`
    (Python loops), which uses it only when its own faces do not close. Raises
    :class:`OrigamiError` when the region is empty or reaches the box (unbounded)."""
    N = np.asarray(normals, dtype=float)
    c = np.asarray(offsets, dtype=float)
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    X = [np.where([k & 1, k & 2, k & 4], hi, lo) for k in range(8)]
    faces = [(-1, list(f)) for f in _BOX_FACES]
    for p in range(len(N)):
        V = np.asarray(X)
        dist = V @ N[p] - c[p]
        live = np.unique(np.concatenate([f for _, f in faces]))
        if not np.any(dist[live] > tol):
            continue
        if not np.any(dist[live] <= tol):
            raise OrigamiError(f"{name}: the half-spaces bound no solid (empty)")
        out = dist > tol
        cut = {}
        kept = []
        for pid, ring in faces:
            r = []
            for a, b in zip(ring, ring[1:] + ring[:1]):
                if not out[a]:
                    r.append(a)
                if out[a] != out[b] and min(abs(dist[a]), abs(dist[b])) > tol:
                    key = (min(a, b), max(a, b))
                    if key not in cut:
                        X.append(V[a] + dist[a] / (dist[a] - dist[b]) * (V[b] - V[a]))
                        cut[key] = len(X) - 1
                    r.append(cut[key])
            if len(r) >= 3:
                kept.append((pid, r))
        directed = {(r[i - 1], r[i]) for _, r in kept for i in range(len(r))}
        nxt = {}
        for a, b in directed:
            if (b, a) not in directed:
                if b in nxt:
                    raise OrigamiError(f"{name}: cutting by plane {p} leaves a branched rim")
                nxt[b] = a
        if nxt:
            ring = [next(iter(nxt))]
            while nxt[ring[-1]] != ring[0]:
                ring.append(nxt[ring[-1]])
                if len(ring) > len(nxt):
                    break
            if len(ring) != len(nxt):
                raise OrigamiError(f"{name}: cutting by plane {p} leaves a rim of more than "
                                   f"one loop")
            kept.append((p, ring))
        faces = kept
    if any(pid < 0 for pid, _ in faces):
        raise OrigamiError(f"{name}: the half-spaces bound no solid (unbounded)")
    V = np.asarray(X)
    used = np.unique(np.concatenate([f for _, f in faces]))
    remap = -np.ones(len(V), dtype=np.int64)
    remap[used] = np.arange(len(used))
    return Polyhedron(V[used], [remap[np.asarray(f)] for _, f in faces], name)


def _weld(P, tol, labels=False):
    """Merge points closer than tol (in every coordinate) into their cluster means (and,
    with ``labels``, the cluster of each point)."""
    n = len(P)
    if n == 0:
        return (P.reshape(0, 3), np.zeros(0, dtype=np.int64)) if labels else P.reshape(0, 3)
    close = np.all(np.abs(P[:, None, :] - P[None, :, :]) <= tol, axis=2)
    label = np.full(n, -1, dtype=np.int64)
    k = 0
    for i in range(n):
        if label[i] < 0:
            label[close[i] & (label < 0)] = k
            k += 1
    counts = np.bincount(label, minlength=k).astype(float)
    out = np.zeros((k, 3))
    np.add.at(out, label, P)
    out /= counts[:, None]
    return (out, label) if labels else out


def _cross3(a, b):
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def _face_ring(V, ids, n, tol):
    """The points of one face ordered counter-clockwise around its outward normal n, and
    for each whether it is straight there (within ``tol`` of the line through its two
    neighbours): a convex polytope's vertex on a face plane is a corner of that face, a
    straight one comes from rounding (or lies inside an edge)."""
    Q = V[ids]
    cen = Q.mean(axis=0)
    u = Q - cen
    k = int(np.argmax(np.einsum("ij,ij->i", u, u)))
    e1 = u[k] / max(float(np.sqrt(u[k] @ u[k])), DIVISION_GUARD)
    e2 = _cross3(n, e1)
    ang = np.arctan2(u @ e2, u @ e1)
    ring = ids[np.argsort(ang)]
    p0, p1, p2 = V[np.roll(ring, 1)], V[ring], V[np.roll(ring, -1)]
    cr = _cross3(p1 - p0, p2 - p1) @ n
    L = np.sqrt(np.einsum("ij,ij->i", p2 - p0, p2 - p0))
    return ring, cr <= tol * np.maximum(L, DIVISION_GUARD)


def convex_hull_polyhedron(points, name=""):
    """The convex hull of points as a Polyhedron with merged coplanar facets."""
    P = np.asarray(points, dtype=float)
    hull = ConvexHull(P)
    eq = hull.equations
    scale = float(np.linalg.norm(P.max(axis=0) - P.min(axis=0)))
    return polyhedron_from_halfspaces(eq[:, :3], -eq[:, 3], name=name, scale=scale)


# ---------------------------------------------------------------- clearance
class ConvexPart:
    """Cached data of a convex body for the separating-axis test."""

    __slots__ = ("vertices", "normals", "edge_dirs", "lo", "hi")

    def __init__(self, poly_or_points):
        if isinstance(poly_or_points, Polyhedron):
            X = poly_or_points.vertices
            normals = poly_or_points.face_normals
            E = poly_or_points.edges
        else:
            X = np.asarray(poly_or_points, dtype=float)
            hull = ConvexHull(X)
            normals = hull.equations[:, :3]
            S = hull.simplices
            E = np.unique(np.sort(np.concatenate([S[:, [0, 1]], S[:, [1, 2]], S[:, [0, 2]]]),
                                  axis=1), axis=0)
        self.vertices = X
        self.normals = _unique_dirs(normals)
        d = X[E[:, 1]] - X[E[:, 0]]
        d = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), DIVISION_GUARD)
        self.edge_dirs = _unique_dirs(d)
        self.lo = X.min(axis=0)
        self.hi = X.max(axis=0)


def _unique_dirs(D, tol=COINCIDENT_REL):
    """Directions up to sign, deduplicated."""
    D = np.asarray(D, dtype=float)
    if len(D) == 0:
        return D.reshape(0, 3)
    # canonical sign: first significant component positive
    s = np.sign(D[np.arange(len(D)), np.argmax(np.abs(D) > tol, axis=1)])
    D = D * s[:, None]
    key = np.round(D / tol).astype(np.int64)
    _, first = np.unique(key, axis=0, return_index=True)
    return D[np.sort(first)]


def convex_clearance(A, B):
    """Signed clearance between two convex bodies (:class:`ConvexPart`, Polyhedron or
    point sets): > 0 separation (a lower bound of the distance, see the module notes),
    < 0 minus the penetration depth, ≈ 0 touching. Returns (clearance, axis)."""
    A = A if isinstance(A, ConvexPart) else ConvexPart(A)
    B = B if isinstance(B, ConvexPart) else ConvexPart(B)
    cross = np.cross(A.edge_dirs[:, None, :], B.edge_dirs[None, :, :]).reshape(-1, 3)
    cn = np.linalg.norm(cross, axis=1)
    cross = cross[cn > COINCIDENT_REL] / cn[cn > COINCIDENT_REL, None]
    # closest vertex pair direction (exact for vertex–vertex closest features)
    D = B.vertices[None, :, :] - A.vertices[:, None, :]
    d2 = np.einsum("ijk,ijk->ij", D, D)
    a, b = np.unravel_index(int(np.argmin(d2)), d2.shape)
    extra = [D[a, b]] if d2[a, b] > 0 else []
    extra.append(B.vertices.mean(axis=0) - A.vertices.mean(axis=0))
    extra = np.asarray(extra, dtype=float)
    en = np.linalg.norm(extra, axis=1)
    extra = extra[en > 0] / en[en > 0, None]
    axes = np.vstack([A.normals, B.normals, cross, extra])
    pa = A.vertices @ axes.T
    pb = B.vertices @ axes.T
    # separation along +axis (B beyond A) and along −axis
    s1 = pb.min(axis=0) - pa.max(axis=0)
    s2 = pa.min(axis=0) - pb.max(axis=0)
    s = np.maximum(s1, s2)
    k = int(np.argmax(s))
    return float(s[k]), axes[k]


def aabb_gap(A, B):
    """Lower bound of the distance between two parts from their bounding boxes (≥ 0)."""
    g = np.maximum(A.lo - B.hi, B.lo - A.hi)
    g = np.maximum(g, 0.0)
    return float(np.linalg.norm(g))
