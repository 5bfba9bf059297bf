"""Planar straight-line graphs: faces of a graph, arrangement of crossing segments.

Two building blocks for reading crease patterns (SVG drawings, FOLD files without
faces, DXF):

* :func:`arrange_segments` turns raw, possibly crossing drawn segments into a
  planar straight-line graph: every segment is split where it meets another one
  (crossings, T-junctions, collinear overlaps), near-duplicate vertices are
  merged, zero-length and duplicate edges are dropped.
* :func:`planar_faces` finds the bounded faces of such a graph (the panels of a
  crease pattern) with the usual half-edge angular sort.

Pure numpy/scipy; works with numpy 1.24 / scipy 1.10 as well as numpy 2.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..errors import InvalidSurfaceError

__all__ = ["planar_faces", "arrange_segments", "prune_dangling_edges", "signed_area"]


# --------------------------------------------------------------------------- helpers
def signed_area(polygon):
    """Signed area of a 2D polygon (shoelace formula): > 0 when counter-clockwise."""
    P = np.asarray(polygon, dtype=float)
    x, y = P[:, 0], P[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _unique_edges(edges, n):
    """Undirected edges as a sorted (u < v) unique array, loops removed; also the
    index of the first input row of each output edge."""
    E = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    lo = np.minimum(E[:, 0], E[:, 1])
    hi = np.maximum(E[:, 0], E[:, 1])
    keep = lo != hi
    rows = np.flatnonzero(keep)
    key = lo[keep] * max(n, 1) + hi[keep]
    ukey, first = np.unique(key, return_index=True)
    out = np.column_stack([ukey // max(n, 1), ukey % max(n, 1)]).astype(np.int64)
    return out, rows[first]


def prune_dangling_edges(n_vertices, edges):
    """Remove spurs: repeatedly drop edges that end at a vertex of degree 1.

    Returns a boolean mask over ``edges`` (True = kept). Trees hanging off a
    cycle and isolated trees disappear entirely; cycles are untouched.
    """
    E = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    keep = np.ones(len(E), dtype=bool)
    while True:
        deg = np.bincount(E[keep].ravel(), minlength=n_vertices)
        bad = keep & ((deg[E[:, 0]] <= 1) | (deg[E[:, 1]] <= 1))
        if not bad.any():
            return keep
        keep &= ~bad


def _trace_faces(P, E):
    """Trace every face cycle of the graph (P, E); E unique, u < v, no loops.

    Half-edge 2e is E[e,0]→E[e,1], 2e+1 the reverse. The face to the left of
    half-edge h = (u→v) continues with the half-edge leaving v that comes just
    before twin(h) = (v→u) in counter-clockwise order around v (i.e. the first one
    clockwise from it). Returns (cycles of half-edge ids, next array).
    """
    m = len(E)
    tail = np.empty(2 * m, dtype=np.int64)
    head = np.empty(2 * m, dtype=np.int64)
    tail[0::2], head[0::2] = E[:, 0], E[:, 1]
    tail[1::2], head[1::2] = E[:, 1], E[:, 0]
    d = P[head] - P[tail]
    ang = np.arctan2(d[:, 1], d[:, 0])
    order = np.lexsort((ang, tail))           # grouped by tail, CCW by angle
    t_sorted = tail[order]
    start = np.searchsorted(t_sorted, t_sorted, side="left")
    count = np.searchsorted(t_sorted, t_sorted, side="right") - start
    pos = np.arange(2 * m)
    cw_neighbour = np.empty(2 * m, dtype=np.int64)   # previous in CCW order (cyclic)
    cw_neighbour[order] = order[start + (pos - start - 1) % count]
    twin = np.arange(2 * m) ^ 1
    nxt = cw_neighbour[twin]
    seen = np.zeros(2 * m, dtype=bool)
    cycles = []
    nxt_l = nxt.tolist()
    for h0 in range(2 * m):
        if seen[h0]:
            continue
        cyc = []
        h = h0
        while not seen[h]:
            seen[h] = True
            cyc.append(h)
            h = nxt_l[h]
        cycles.append(np.asarray(cyc, dtype=np.int64))
    return cycles, tail


def planar_faces(points, edges, *, return_edges=False):
    """Bounded faces of a planar straight-line graph, as counter-clockwise vertex cycles.

    Parameters
    ----------
    points : array_like (N, 2)
        Vertex coordinates (extra columns, e.g. z = 0, are ignored).
    edges : array_like (M, 2) of int
        Vertex pairs. Edges must not cross (use :func:`arrange_segments` first);
        duplicate edges and self-loops are ignored.
    return_edges : bool
        Also return the mask of input edges that bound a face (``used``).

    Returns
    -------
    list of int arrays
        One array per bounded face, its vertices in counter-clockwise order
        (positive signed area). Unbounded faces — the outer face of each
        connected component, traced clockwise — are dropped.

    Notes
    -----
    * **Dangling edges** (spurs, trees hanging off a cycle, isolated trees) bound
      no face: they are pruned before tracing.
    * **Bridges** (an edge whose removal disconnects the graph, e.g. one edge
      joining two separate squares or a hole to the outer boundary) are traversed
      twice by the same face; such edges are dropped, newly dangling edges pruned,
      and the faces re-traced, so every returned face is a cycle that uses each
      edge at most once.
    * A connected component lying inside a face of another one (a disconnected
      hole) is not subtracted from the surrounding face: that face is returned as
      its outer cycle only, and the inner component's own bounded faces are
      returned too. Callers that need holes must check for this (more than one
      connected component).
    * A face may still visit one vertex twice when two cycles touch at a single
      vertex inside it; such a face is returned as traced.
    """
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[1] < 2:
        raise InvalidSurfaceError(f"planar_faces: points must be an N × 2 array, got {P.shape}")
    P = P[:, :2]
    n = len(P)
    E_in = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if len(E_in) and (E_in.min() < 0 or E_in.max() >= n):
        bad = int(np.flatnonzero((E_in < 0).any(1) | (E_in >= n).any(1))[0])
        raise InvalidSurfaceError(
            f"planar_faces: edge {bad} {E_in[bad].tolist()} refers to a vertex out of "
            f"range 0..{n - 1}")
    E, rows = _unique_edges(E_in, n)
    faces = []
    active = prune_dangling_edges(n, E)
    while True:
        idx = np.flatnonzero(active)
        if len(idx) == 0:
            break
        cycles, tail = _trace_faces(P, E[idx])
        bridge = np.zeros(len(idx), dtype=bool)
        for cyc in cycles:
            e = cyc >> 1
            u, c = np.unique(e, return_counts=True)
            bridge[u[c > 1]] = True
        if bridge.any():
            active[idx[bridge]] = False
            sub = np.flatnonzero(active)
            keep = prune_dangling_edges(n, E[sub])
            active[sub[~keep]] = False
            continue
        for cyc in cycles:
            verts = tail[cyc]
            if signed_area(P[verts]) > 0:
                faces.append(verts)
        break
    if return_edges:
        used = np.zeros(len(E_in), dtype=bool)
        used[rows[active]] = True
        # duplicates of a used edge are used too
        lo = np.minimum(E_in[:, 0], E_in[:, 1])
        hi = np.maximum(E_in[:, 0], E_in[:, 1])
        keyin = lo * max(n, 1) + hi
        keyact = E[active, 0] * max(n, 1) + E[active, 1]
        used |= np.isin(keyin, keyact) & (lo != hi)
        return faces, used
    return faces


# ----------------------------------------------------------------- arrangement
def _cluster_points(X, tol, prefer=None):
    """Merge points closer than ``tol`` (transitively). Returns (labels, representatives).

    The representative of a cluster is the mean of its ``prefer``-flagged members
    (drawn endpoints) when it has any, else the mean of all its members.
    """
    n = len(X)
    if n == 0:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 2))
    if tol > 0:
        pairs = cKDTree(X).query_pairs(tol, output_type="ndarray")
    else:
        pairs = np.zeros((0, 2), dtype=np.int64)
    if len(pairs) == 0:
        # still merge exact duplicates
        _, labels = np.unique(X, axis=0, return_inverse=True)
        labels = labels.ravel()
    else:
        A = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        _, labels = connected_components(A, directed=False)
    labels = np.asarray(labels, dtype=np.int64)
    # renumber by first occurrence so the output is deterministic and ordered
    _, first, inv = np.unique(labels, return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    labels = rank[inv.ravel()]
    k = len(first)
    w = np.ones(n) if prefer is None else np.where(prefer, 1.0, 0.0)
    cnt = np.bincount(labels, weights=w, minlength=k)
    if prefer is not None:
        empty = cnt == 0
        if empty.any():
            w = w + np.where(empty[labels], 1.0, 0.0)
            cnt = np.bincount(labels, weights=w, minlength=k)
    rep = np.column_stack([np.bincount(labels, weights=w * X[:, 0], minlength=k),
                           np.bincount(labels, weights=w * X[:, 1], minlength=k)]) / cnt[:, None]
    return labels, rep


def _candidate_pairs(lo, hi, tol, budget=2_000_000):
    """Pairs (i, j), i < j, of boxes [lo, hi] overlapping (with slack tol), in chunks.

    A sort-and-sweep along the axis whose overlap count is smaller; yields arrays
    (I, J) of at most about ``budget`` pairs each.
    """
    K = len(lo)
    best = None
    for ax in (0, 1):
        order = np.argsort(lo[:, ax], kind="stable")
        s_lo = lo[order, ax]
        stop = np.searchsorted(s_lo, hi[order, ax] + tol, side="right")
        counts = np.maximum(stop - np.arange(K) - 1, 0)
        total = int(counts.sum())
        if best is None or total < best[0]:
            best = (total, ax, order, counts)
    _, ax, order, counts = best
    other = 1 - ax
    csum = np.cumsum(counts)
    start = 0
    while start < K:
        base = csum[start - 1] if start else 0
        end = int(np.searchsorted(csum, base + budget, side="right"))
        end = max(end, start + 1)
        end = min(end, K)
        c = counts[start:end]
        if c.sum():
            ii = np.repeat(np.arange(start, end), c)
            off = np.arange(int(c.sum())) - np.repeat(np.cumsum(c) - c, c)
            jj = ii + 1 + off
            I, J = order[ii], order[jj]
            ok = (lo[I, other] <= hi[J, other] + tol) & (lo[J, other] <= hi[I, other] + tol)
            I, J = I[ok], J[ok]
            if len(I):
                yield np.minimum(I, J), np.maximum(I, J)
        start = end


def _point_on_segment(A, D, L2, Q, tol):
    """For segments A + t·D (squared length L2) and points Q: parameter t of the
    projection and whether Q lies within tol of the segment's interior (not within
    tol of an end)."""
    t = np.einsum("ij,ij->i", Q - A, D) / L2
    foot = A + t[:, None] * D
    dist2 = np.einsum("ij,ij->i", Q - foot, Q - foot)
    L = np.sqrt(L2)
    inside = (t * L > tol) & ((1 - t) * L > tol) & (dist2 <= tol * tol)
    return t, inside


def arrange_segments(segments, tol):
    """Split drawn segments into a planar straight-line graph.

    Parameters
    ----------
    segments : array_like (K, 2, 2)
        Segment end points ``segments[k] = [[x0, y0], [x1, y1]]``; they may cross,
        overlap and end on one another (T-junctions).
    tol : float
        Absolute merge distance (callers pass ``tolerances.MERGE_REL`` × drawing
        size, or larger for hand-drawn files). Points closer than ``tol`` are
        merged (transitively: a chain of close points becomes one vertex), a point
        within ``tol`` of a segment splits it.

    Returns
    -------
    points : (N, 2) float array
    edges : (M, 2) int array, u < v, no duplicates, no zero-length edges
    edge_source : (M,) int array
        Index of the input segment each output edge came from. Where several input
        segments cover the same edge (overlaps, duplicates) the lowest index wins,
        so callers can order the input by priority.

    Notes
    -----
    Steps: (1) drop segments shorter than ``tol``; (2) find candidate pairs with
    overlapping bounding boxes by a sort-and-sweep along one axis (vectorised,
    processed in chunks; cost grows with the number of overlapping boxes, not with
    K²); (3) for each pair, split a segment at every end point of the other lying
    within ``tol`` of it (T-junctions, collinear overlaps), and at the crossing
    point of non-parallel segments crossing in both interiors; (4) cluster all
    points (end points and split points) within ``tol`` with a k-d tree; a cluster's
    position is the mean of its drawn end points (computed crossings only when it
    has none), so drawn vertices are not moved by round-off in crossings;
    (5) emit the sub-edges, drop zero-length and duplicate ones.
    """
    S = np.asarray(segments, dtype=float)
    if S.size == 0:
        return np.zeros((0, 2)), np.zeros((0, 2), dtype=np.int64), np.zeros(0, dtype=np.int64)
    if S.ndim != 3 or S.shape[1:] != (2, 2):
        raise InvalidSurfaceError(f"arrange_segments: segments must be K × 2 × 2, got {S.shape}")
    if not np.isfinite(S).all():
        k = int(np.flatnonzero(~np.isfinite(S).all(axis=(1, 2)))[0])
        raise InvalidSurfaceError(f"arrange_segments: segment {k} has a non-finite coordinate")
    tol = float(tol)
    if not tol >= 0:
        raise InvalidSurfaceError(f"arrange_segments: tolerance must be >= 0, got {tol}")
    A0, B0 = S[:, 0], S[:, 1]
    L2_all = np.einsum("ij,ij->i", B0 - A0, B0 - A0)
    src = np.flatnonzero(L2_all > tol * tol) if tol > 0 else np.flatnonzero(L2_all > 0)
    A, B = A0[src], B0[src]
    D = B - A
    L2 = L2_all[src]
    K = len(src)

    # split records: segment index (into src), parameter t, point, drawn flag
    rec_seg = [np.repeat(np.arange(K), 2)]
    rec_t = [np.tile([0.0, 1.0], K)]
    rec_pt = [np.stack([A, B], axis=1).reshape(-1, 2)]
    rec_drawn = [np.ones(2 * K, dtype=bool)]

    if K > 1:
        lo = np.minimum(A, B)
        hi = np.maximum(A, B)
        for I, J in _candidate_pairs(lo, hi, tol):
            # end points of one segment on the interior of the other
            for s_on, s_pt in ((I, J), (J, I)):
                for Q in (A[s_pt], B[s_pt]):
                    t, inside = _point_on_segment(A[s_on], D[s_on], L2[s_on], Q, tol)
                    if inside.any():
                        rec_seg.append(s_on[inside])
                        rec_t.append(t[inside])
                        rec_pt.append(Q[inside])
                        rec_drawn.append(np.zeros(int(inside.sum()), dtype=bool))
            # proper crossings of non-parallel segments
            r, s = D[I], D[J]
            qp = A[J] - A[I]
            den = r[:, 0] * s[:, 1] - r[:, 1] * s[:, 0]
            Lr, Ls = np.sqrt(L2[I]), np.sqrt(L2[J])
            nonpar = np.abs(den) > 1e-12 * Lr * Ls
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (qp[:, 0] * s[:, 1] - qp[:, 1] * s[:, 0]) / den
                u = (qp[:, 0] * r[:, 1] - qp[:, 1] * r[:, 0]) / den
            cross = nonpar & (t * Lr > tol) & ((1 - t) * Lr > tol) & \
                (u * Ls > tol) & ((1 - u) * Ls > tol)
            if cross.any():
                X = A[I[cross]] + t[cross, None] * r[cross]
                nc = int(cross.sum())
                rec_seg += [I[cross], J[cross]]
                rec_t += [t[cross], u[cross]]
                rec_pt += [X, X]
                rec_drawn += [np.zeros(nc, dtype=bool)] * 2

    seg = np.concatenate(rec_seg)
    tt = np.concatenate(rec_t)
    pts = np.concatenate(rec_pt)
    drawn = np.concatenate(rec_drawn)
    labels, rep = _cluster_points(pts, tol, prefer=drawn)
    # along each segment, consecutive split points form sub-edges
    order = np.lexsort((tt, seg))
    seg_o, lab_o = seg[order], labels[order]
    same = seg_o[1:] == seg_o[:-1]
    u, v = lab_o[:-1][same], lab_o[1:][same]
    esrc = seg_o[:-1][same]
    keep = u != v
    u, v, esrc = u[keep], v[keep], esrc[keep]
    lo_v, hi_v = np.minimum(u, v), np.maximum(u, v)
    n = len(rep)
    key = lo_v * max(n, 1) + hi_v
    # lowest source index wins among duplicates
    o2 = np.lexsort((esrc, key))
    key_s = key[o2]
    first = o2[np.r_[True, key_s[1:] != key_s[:-1]]] if len(key_s) else o2
    first = first[np.lexsort((key[first], esrc[first]))]
    edges = np.column_stack([lo_v[first], hi_v[first]]).astype(np.int64)
    edge_source = src[esrc[first]].astype(np.int64)
    # drop unused points (clusters of dropped segments cannot exist, but renumber anyway)
    used = np.zeros(n, dtype=bool)
    used[edges.ravel()] = True
    new = np.cumsum(used) - 1
    points = rep[used]
    edges = new[edges] if len(edges) else edges
    edges = np.sort(edges, axis=1)
    return points, edges.astype(np.int64), edge_source
