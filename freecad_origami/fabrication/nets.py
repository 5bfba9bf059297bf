"""Nets of polyhedra: unfold any surface into non-overlapping 2D islands with cuts and tabs.

A closed polyhedron (or any surface that is not a developable disk) cannot be unfolded in
one piece without cuts. :func:`net` chooses a spanning tree of the dual graph (breadth-
first, or the tree of longest edges, which minimises the total cut length), places each
panel from its own planar shape (exact 3D edge lengths and angles, see
:func:`~freecad_origami.fabrication.unfold.panel_frames`) next to its parent, and checks
every newly placed panel against the panels already placed in its island:

* the overlap test is a separating-axis test between convex pieces (a convex panel is one
  piece, a non-convex one is ear-clipped into triangles); polygons that only touch along
  an edge or at a vertex (within ``1e-9`` of the model scale) do not overlap. It is
  vectorised: each island keeps its pieces in padded numpy arrays (corners, unit edge
  normals, bounding boxes) on a uniform grid, and a query gathers the candidates of its
  cells, drops those whose bounding boxes are apart and tests the rest in one batch (all
  tab candidates of a cut pair are tested together); the final check over the whole
  layout (:func:`find_overlaps`) pairs pieces by a sorted sweep over their x ranges;
* when a panel would overlap, it is attached across another foldline to any already
  placed neighbour where it fits (re-rooting that branch); if there is none it starts a
  new island and its subtree follows it there. Several islands are allowed and reported.

Edges: a foldline joining two panels of an island is drawn once with the sign of its 3D
dihedral (M < 0, V > 0, F ≈ 0; fold angle in degrees, valley +); every other foldline is
a *cut pair*: two C copies, one per panel, with the same ``pair_id``; boundary edges of an
open surface are B. Optional trapezoid glue tabs sit on one copy of each cut pair,
outside its panel, and are checked against every panel and tab of the island (the other
copy, then lower tabs with steeper sides are tried, else the pair is listed in
``tab_failures``). The tab's
base then becomes a fold (its sign is that of the edge's dihedral: the tab lies against
the neighbouring panel).

Islands are packed in rows with a gap; each island's outline (a closed loop with the
material on the left, tabs included) is walked topologically, so it is well defined even
where the outline touches itself at a vertex. The panels are seen from the side their
normals point to (the outside of a closed surface): a convex edge is a mountain.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order, minimum_spanning_tree

from ..errors import InvalidSurfaceError, ParameterError
from .. import tolerances as tol
from . import polygon
from .unfold import PLANAR_REL, LineDrawing, panel_frames, place_on_edge

__all__ = ["Net", "Tab", "net", "polygons_overlap", "convex_pieces", "find_overlaps"]

#: relative (to the model scale) slack under which touching polygons are not overlapping
TOUCH_REL = tol.COINCIDENT_REL


# --------------------------------------------------------------------------- geometry

# clearance a glue tab keeps from every other outline, in tab heights
TAB_CLEARANCE = 0.02
# flattest side a fallback glue tab may have, degrees
MIN_TAB_SIDE_ANGLE = 10.0

def convex_pieces(P, eps=0.0):
    """A list of convex polygons (point arrays) covering the simple CCW polygon ``P`` (itself
    if convex): :func:`.polygon.convex_pieces`. ``eps`` is accepted for compatibility and
    unused."""
    P = np.asarray(P, float)
    return [P[idx] for idx in polygon.convex_pieces(P)]


def polygons_overlap(A, B, eps):
    """True if the interiors of the convex polygons A and B overlap by more than ``eps``
    (separating-axis test over the edge normals of both)."""
    for Q in (A, B):
        d = np.roll(Q, -1, axis=0) - Q
        L = np.hypot(d[:, 0], d[:, 1])
        ok = L > 0
        n = np.column_stack([-d[ok, 1], d[ok, 0]]) / L[ok, None]
        pa = A @ n.T
        pb = B @ n.T
        sep = (pa.max(axis=0) <= pb.min(axis=0) + eps) | (pb.max(axis=0) <= pa.min(axis=0) + eps)
        if sep.any():
            return False
    return True


def _pad_pieces(pieces, K=None):
    """Pack convex polygons into padded arrays for the batched separating-axis test.

    Returns ``V`` (n, K, 2) corners, each polygon padded by repeating its last corner (the
    padding adds only zero-length edges, so the set of edge normals is unchanged), ``N``
    (n, K, 2) unit edge normals (zero on zero-length edges), ``ok`` (n, K) which normals
    are real, and ``bb`` (n, 4) bounding boxes (xmin, ymin, xmax, ymax)."""
    n = len(pieces)
    if K is None:
        K = max((len(Q) for Q in pieces), default=1)
    if n == 1 and len(pieces[0]) == K:
        V = np.asarray(pieces[0], float)[None]
    else:
        V = np.empty((n, K, 2))
        for i, Q in enumerate(pieces):
            k = len(Q)
            V[i, :k] = Q
            V[i, k:] = Q[k - 1]
    d = np.concatenate((V[:, 1:], V[:, :1]), axis=1) - V
    L = np.hypot(d[..., 0], d[..., 1])
    ok = L > 0
    N = np.stack((-d[..., 1], d[..., 0]), axis=-1) / np.where(ok, L, 1.0)[..., None]
    N[~ok] = 0.0
    bb = np.concatenate((V.min(axis=1), V.max(axis=1)), axis=1)
    return V, N, ok, bb


def _sat_batch(AV, AN, Aok, BV, BN, Bok, eps):
    """Row-wise :func:`polygons_overlap` of padded convex polygons: (m,) bool, True where
    the interiors of A[i] and B[i] overlap by more than ``eps``."""
    N = np.concatenate((AN, BN), axis=1)  # every edge normal of both is a candidate axis
    ok = np.concatenate((Aok, Bok), axis=1)
    pa = np.einsum("mkd,mjd->mjk", AV, N)  # (m, axes, corners)
    pb = np.einsum("mkd,mjd->mjk", BV, N)
    sep = (pa.max(axis=2) <= pb.min(axis=2) + eps) | (pb.max(axis=2) <= pa.min(axis=2) + eps)
    return ~(sep & ok).any(axis=1)


#: pairs per chunk of the batched test (bounds the temporary arrays to a few MB)
_SAT_CHUNK = 1 << 20
#: candidate pairs generated at once by :func:`find_overlaps`
_PAIR_CHUNK = 1 << 18


def _sat_pairs(V, N, ok, i, j, eps, V2=None, N2=None, ok2=None):
    """:func:`_sat_batch` over the index pairs (i[k], j[k]) (into V/N/ok, and V2/N2/ok2 for
    ``j`` if given), in chunks."""
    if V2 is None:
        V2, N2, ok2 = V, N, ok
    out = np.empty(len(i), dtype=bool)
    step = max(1, _SAT_CHUNK // max(1, V.shape[1] * V2.shape[1] * 4))
    for s in range(0, len(i), step):
        a, b = i[s:s + step], j[s:s + step]
        out[s:s + step] = _sat_batch(V[a], N[a], ok[a], V2[b], N2[b], ok2[b], eps)
    return out


class _PieceIndex:
    """Convex pieces on a uniform grid of cells, for incremental overlap queries.

    The pieces are stored in padded arrays (corners, unit edge normals, bounding boxes) so a
    query gathers its candidates from the grid, drops those whose bounding boxes do not
    overlap by more than ``eps``, and runs one batched separating-axis test over the rest."""

    def __init__(self, cell, eps):
        self.cell = float(cell)
        self.eps = float(eps)
        self.grid = {}
        self.owners = []
        self.n = 0
        self._V = np.zeros((0, 1, 2))
        self._N = np.zeros((0, 1, 2))
        self._ok = np.zeros((0, 1), dtype=bool)
        self._bb = np.zeros((0, 4))
        self._raw = []  # the unpadded pieces (to re-pad when a larger piece arrives)

    def _cells(self, bb):
        c = self.cell
        x0, y0 = int(math.floor(bb[0] / c)), int(math.floor(bb[1] / c))
        x1, y1 = int(math.floor(bb[2] / c)), int(math.floor(bb[3] / c))
        for i in range(x0, x1 + 1):
            for j in range(y0, y1 + 1):
                yield (i, j)

    def _reserve(self, m, K):
        """Room for ``m`` more pieces of up to ``K`` corners (amortised doubling; a larger
        ``K`` re-pads the stored pieces)."""
        n = self.n
        cap, K0 = self._V.shape[0], self._V.shape[1]
        if n + m <= cap and K <= K0:
            return
        cap2 = max(n + m, 2 * cap, 16) if n + m > cap else cap
        K2 = max(K, K0)
        V = np.empty((cap2, K2, 2))
        N = np.zeros((cap2, K2, 2))
        ok = np.zeros((cap2, K2), dtype=bool)
        bb = np.empty((cap2, 4))
        if n and K2 == K0:
            V[:n], N[:n], ok[:n], bb[:n] = self._V[:n], self._N[:n], self._ok[:n], self._bb[:n]
        elif n:
            V[:n], N[:n], ok[:n], bb[:n] = _pad_pieces(self._raw, K2)
        self._V, self._N, self._ok, self._bb = V, N, ok, bb

    def add(self, pieces, owner):
        if not len(pieces):
            return
        K = max(len(Q) for Q in pieces)
        self._reserve(len(pieces), K)
        V, N, ok, bb = _pad_pieces(pieces, self._V.shape[1])
        n, m = self.n, len(pieces)
        self._V[n:n + m], self._N[n:n + m], self._ok[n:n + m], self._bb[n:n + m] = V, N, ok, bb
        self._raw.extend(np.asarray(Q, float) for Q in pieces)
        for k in range(m):
            self.owners.append(owner)
            for c in self._cells(bb[k]):
                self.grid.setdefault(c, []).append(n + k)
        self.n = n + m

    def _pairs(self, qbb):
        """Candidate (query, stored) index pairs whose bounding boxes overlap by > eps."""
        qi, ci = [], []
        for q, bb in enumerate(qbb):
            cand = set()
            for c in self._cells(bb):
                cand.update(self.grid.get(c, ()))
            if cand:
                ci.extend(cand)
                qi.extend([q] * len(cand))
        qi = np.asarray(qi, dtype=np.intp)
        ci = np.asarray(ci, dtype=np.intp)
        if len(ci):
            e = self.eps
            rb = self._bb[ci]
            b = qbb[qi]
            keep = ~((rb[:, 0] >= b[:, 2] - e) | (b[:, 0] >= rb[:, 2] - e) |
                     (rb[:, 1] >= b[:, 3] - e) | (b[:, 1] >= rb[:, 3] - e))
            qi, ci = qi[keep], ci[keep]
        return qi, ci

    def _test(self, pieces):
        if not self.n or not len(pieces):
            return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
        QV, QN, Qok, qbb = _pad_pieces(pieces)
        qi, ci = self._pairs(qbb)
        if not len(qi):
            return qi, ci
        hit = _sat_pairs(QV, QN, Qok, qi, ci, self.eps, self._V, self._N, self._ok)
        return qi[hit], ci[hit]

    def blocked(self, pieces):
        """True if any of ``pieces`` overlaps a stored piece."""
        return bool(len(self._test(pieces)[0]))

    def blocked_each(self, pieces):
        """(len(pieces),) bool: which of ``pieces`` overlap a stored piece (one query)."""
        out = np.zeros(len(pieces), dtype=bool)
        out[self._test(pieces)[0]] = True
        return out

    def hits(self, pieces, skip=()):
        """Owners of stored pieces overlapping any of ``pieces`` (each once)."""
        out = []
        for k in self._test(pieces)[1]:
            o = self.owners[int(k)]
            if o not in skip and o not in out:
                out.append(o)
        return out


def find_overlaps(polygons, eps):
    """All pairs (i, j), i < j, of the simple CCW polygons whose interiors overlap.

    Vectorised: the convex pieces of all polygons are packed once, candidate pairs come from
    a sweep over the sorted bounding-box x ranges (``searchsorted``), are filtered by their
    y ranges, and go through one batched separating-axis test."""
    pieces, owner = [], []
    for i, P in enumerate(polygons):
        pcs = convex_pieces(P)
        pieces.extend(pcs)
        owner.extend([i] * len(pcs))
    if len(pieces) < 2:
        return []
    owner = np.asarray(owner, dtype=np.intp)
    V, N, ok, bb = _pad_pieces(pieces)
    e = float(eps)
    # sweep: piece b after a in x-min order can overlap a only if xmin_b < xmax_a - eps
    srt = np.argsort(bb[:, 0], kind="stable")
    xs = bb[srt, 0]
    hi = np.searchsorted(xs, bb[srt, 2] - e, side="left")
    cnt = np.maximum(hi - np.arange(len(srt)) - 1, 0)
    if not int(cnt.sum()):
        return []
    out = set()
    start = np.cumsum(cnt) - cnt
    # chunk the pair generation over the sorted pieces so the temporaries stay small
    step_pairs = _PAIR_CHUNK
    a0 = 0
    cum = np.cumsum(cnt)
    while a0 < len(srt):
        a1 = int(np.searchsorted(cum, (cum[a0 - 1] if a0 else 0) + step_pairs, side="right"))
        a1 = max(a1, a0 + 1)
        c = cnt[a0:a1]
        m = int(c.sum())
        if m:
            ra = np.repeat(np.arange(a0, a1), c)
            rb = ra + 1 + (np.arange(m) - np.repeat(start[a0:a1] - start[a0], c))
            i, j = srt[ra], srt[rb]
            bi, bj = bb[i], bb[j]
            keep = ~((bj[:, 0] >= bi[:, 2] - e) | (bi[:, 0] >= bj[:, 2] - e) |
                     (bj[:, 1] >= bi[:, 3] - e) | (bi[:, 1] >= bj[:, 3] - e))
            keep &= owner[i] != owner[j]
            i, j = i[keep], j[keep]
            if len(i):
                hit = _sat_pairs(V, N, ok, i, j, e)
                oi, oj = owner[i[hit]], owner[j[hit]]
                out.update(zip(np.minimum(oi, oj).tolist(), np.maximum(oi, oj).tolist()))
        a0 = a1
    return sorted(out)


# --------------------------------------------------------------------------- result
@dataclass
class Tab:
    """A trapezoid glue tab on one copy of a cut pair."""
    #: (4, 2) CCW: the base end b, the base start a (a→b is the C copy, its panel on the
    #: left), the top corner near a, the top corner near b
    polygon: np.ndarray
    pair_id: int
    panel: int
    segment: int  # index (in Net.segments) of the C copy it sits on


@dataclass
class Net:
    """A net: panels placed in 2D islands, with cut pairs, folds and optional tabs.

    Attributes
    ----------
    polygons : list of (k, 2) arrays
        Each panel's corners in 2D (same order as the surface's panel), final layout.
    islands : list of int arrays
        The panels of each island, in placement order (the first is its root).
    panel_island : (F,) int
    parent, parent_edge : (F,) int
        The tree: the panel each panel was attached to and across which edge (−1 at roots).
    segments : (S, 2, 2) float; kinds : (S,) str ('M', 'V', 'F', 'C', 'B');
    segment_edge : (S,) int  — the surface edge of each segment;
    segment_panel : (S,) int — the panel whose copy it is (for a fold: the panel left of u→v);
    pair_id : (S,) int — the cut-pair id of a C copy (both copies share it), −1 otherwise;
    fold_angle : (S,) float — dihedral in degrees (valley +) of folds and cut edges, NaN on B.
    tabs : list of :class:`Tab`
    tab_failures : list of int
        Cut pairs that asked for a tab but had no room on either side.
    outlines : list of (k, 2) arrays
        The closed cut outlines (tabs included), material on the left: one outer loop
        (counter-clockwise) per island, plus a clockwise loop per hole of an island.
    outline_island : (K,) int
        The island of each outline.
    rejoined : (R,) int
        Foldlines outside the tree whose two copies coincide in their island (around a
        developable vertex): glued back and drawn as folds, not cut. So the cut pairs number
        (interior edges) − (F − islands) − R.
    overlaps : list of tuples
        Overlapping pairs found by the final check over all panels and tabs
        (("panel", i) or ("tab", k)); empty for a valid net.
    """
    polygons: list
    islands: list
    panel_island: np.ndarray
    parent: np.ndarray
    parent_edge: np.ndarray
    segments: np.ndarray
    kinds: np.ndarray
    segment_edge: np.ndarray
    segment_panel: np.ndarray
    pair_id: np.ndarray
    fold_angle: np.ndarray
    tabs: list = field(default_factory=list)
    tab_failures: list = field(default_factory=list)
    outlines: list = field(default_factory=list)
    outline_island: np.ndarray = None
    rejoined: np.ndarray = None
    overlaps: list = field(default_factory=list)
    scale: float = 1.0
    name: str = ""

    @property
    def n_islands(self):
        return len(self.islands)

    @property
    def n_cut_pairs(self):
        p = self.pair_id[self.pair_id >= 0]
        return int(len(np.unique(p)))

    @property
    def overlap_free(self):
        return not self.overlaps

    def drawing(self):
        """A :class:`LineDrawing`: folds, cut copies, boundary, tab outlines (T) and tab
        hinges (the tabbed C copy drawn as a fold of the edge's dihedral sign)."""
        segs = [self.segments]
        kinds = self.kinds.copy()
        angle = self.fold_angle.copy()
        on = np.isin(kinds, ("C", "B"))
        for t in self.tabs:
            a = angle[t.segment]
            kinds[t.segment] = "V" if a > 0 else "M"
            on[t.segment] = False
        extra_s, extra_k = [], []
        for t in self.tabs:
            T = t.polygon
            for a, b in ((T[1], T[2]), (T[2], T[3]), (T[3], T[0])):
                if np.hypot(*(b - a)) > 0:
                    extra_s.append([a, b])
                    extra_k.append("T")
        if extra_s:
            segs.append(np.asarray(extra_s, float))
        S = np.concatenate(segs, axis=0) if len(segs) > 1 else self.segments.copy()
        k = np.concatenate([kinds, np.asarray(extra_k, dtype="<U1")])
        ang = np.concatenate([angle, np.full(len(extra_k), np.nan)])
        on = np.concatenate([on, np.ones(len(extra_k), dtype=bool)])
        return LineDrawing(S, k, ang, outlines=[o.copy() for o in self.outlines], on_outline=on)


# --------------------------------------------------------------------------- net
def outline_loops(surface, members, placed, inner, extra_corners):
    """The closed outline loops (material on the left) of the panels ``members`` placed at
    ``placed[f]``: the panel sides whose half-edge ``h`` is not ``inner(h)`` (joined to
    another member), in order around the piece, with ``extra_corners(h)`` (a tab's top
    corners) after the start corner of side h."""
    off = surface.panel_offsets
    he_twin, he_panel, nxt = surface.halfedge_twin, surface.halfedge_panel, surface.halfedge_next
    loops, visited = [], set()
    for f0 in members:
        for i0 in range(len(surface.panels[f0])):
            start = int(off[f0] + i0)
            if start in visited or inner(start):
                continue
            loop, h = [], start
            while True:
                visited.add(h)
                f = int(he_panel[h])
                loop.append(placed[f][h - int(off[f])])
                loop += list(extra_corners(h))
                h2 = int(nxt[h])
                while inner(h2):
                    h2 = int(nxt[int(he_twin[h2])])
                h = h2
                if h == start or h in visited:
                    break
            loops.append(np.asarray(loop, float))
    return loops


def _tree(surface, root, method):
    A = surface.dual_adjacency
    if method == "bfs":
        order, pred = breadth_first_order(A, root, directed=False, return_predecessors=True)
        return order, pred
    if method == "longest":
        fl = surface.foldlines
        fp = surface.foldline_panels
        L = surface.edge_lengths[fl]
        w = (L.max() * 1.001 + tol.DIVISION_GUARD) - L  # positive: the MST of w keeps the longest edges
        n = surface.n_panels
        W = sp.coo_matrix((np.r_[w, w], (np.r_[fp[:, 0], fp[:, 1]], np.r_[fp[:, 1], fp[:, 0]])),
                          shape=(n, n)).tocsr()
        T = minimum_spanning_tree(W)
        T = T + T.T
        order, pred = breadth_first_order(T, root, directed=False, return_predecessors=True)
        return order, pred
    raise ParameterError(f"net: unknown tree method {method!r} (expected 'bfs' or 'longest')")


def net(surface, *, tabs=False, tab_width=None, tab_angle=45.0, root=0, tree="bfs",
        gap=None, strict=True):
    """Unfold ``surface`` into a non-overlapping net.

    Parameters
    ----------
    surface : Surface
        Any connected surface with planar panels (closed polyhedra are the usual case).
    tabs : bool
        Add a trapezoid glue tab on one copy of each cut pair.
    tab_width : float, optional
        Tab height (distance from its edge), default 0.2 × the mean edge length; reduced
        on short edges so the tab's top keeps a positive length.
    tab_angle : float
        Angle in degrees between a tab's sides and its base (default 45°).
    root : int
        The first panel placed.
    tree : 'bfs' or 'longest'
        Breadth-first tree, or the spanning tree of longest edges (shortest total cut).
    gap : float, optional
        Space between islands (default half the mean edge length plus two tab widths).
    strict : bool
        Raise :class:`InvalidSurfaceError` for a non-planar panel.

    Returns
    -------
    Net
    """
    F = surface.n_panels
    if F == 0:
        raise InvalidSurfaceError("net: the surface has no panels")
    scale = float(surface.scale)
    eps = TOUCH_REL * scale
    if strict:
        pe = surface.planarity_error
        bad = np.flatnonzero(pe > PLANAR_REL * scale)
        if len(bad):
            f = int(bad[np.argmax(pe[bad])])
            raise InvalidSurfaceError(f"net: panel {f} is not planar (deviation {pe[f]:.3g})")
    root = int(root)
    if not 0 <= root < F:
        raise InvalidSurfaceError(f"net: root panel {root} out of range 0..{F - 1}")
    if tab_width is None:
        tab_width = 0.2 * scale
    tab_width = float(tab_width)
    if tabs and not tab_width > 0:
        raise ParameterError(f"net: tab_width must be positive, got {tab_width}")
    if not 0.0 < tab_angle < 90.0:
        raise ParameterError(f"net: tab_angle must be in (0, 90) degrees, got {tab_angle}")

    local = panel_frames(surface)
    order, pred = _tree(surface, root, tree)
    if len(order) != F:
        raise InvalidSurfaceError("net: the panels are not connected across foldlines")

    E = surface.edges
    he_edge = surface.halfedge_edge
    he_twin = surface.halfedge_twin
    he_panel = surface.halfedge_panel
    off = surface.panel_offsets
    # (f, g) → list of shared edges
    shared = {}
    for e, (f, g) in zip(surface.foldlines, surface.foldline_panels):
        shared.setdefault((int(f), int(g)), []).append(int(e))
        shared.setdefault((int(g), int(f)), []).append(int(e))
    nbrs = [[] for _ in range(F)]
    for (f, g) in shared:
        nbrs[f].append(g)

    pos_in = [{int(w): k for k, w in enumerate(p)} for p in surface.panels]
    placed = [None] * F
    island_of = np.full(F, -1, dtype=np.int64)
    parent = np.full(F, -1, dtype=np.int64)
    parent_edge = np.full(F, -1, dtype=np.int64)
    islands = []
    indexes = []
    cell = 2.0 * scale

    # convex split of each panel, from its own frame (placements are rigid motions)
    split = [None if polygon.is_convex(P) else polygon.ear_clip(P) for P in local]

    def pieces_of(f, P):
        t = split[f]
        return [P] if t is None else [P[list(k)] for k in t]

    def attach(f, g, e):
        u, v = E[e]
        P = placed[g]
        return place_on_edge(local[f], pos_in[f][int(u)], pos_in[f][int(v)],
                             P[pos_in[g][int(u)]], P[pos_in[g][int(v)]])

    for f in order:
        f = int(f)
        tp = int(pred[f])
        cands = []
        if tp >= 0:
            cands.append(tp)
        cands += sorted((g for g in nbrs[f] if placed[g] is not None and g != tp),
                        key=lambda g: (island_of[g] != island_of[tp] if tp >= 0 else 0, g))
        done = False
        for g in cands:
            if placed[g] is None:
                continue
            for e in shared[(f, g)]:
                P = attach(f, g, e)
                pcs = pieces_of(f, P)
                I = int(island_of[g])
                if not indexes[I].blocked(pcs):
                    placed[f] = P
                    island_of[f] = I
                    parent[f] = g
                    parent_edge[f] = e
                    islands[I].append(f)
                    indexes[I].add(pcs, ("panel", f))
                    done = True
                    break
            if done:
                break
        if not done:  # a new island
            P = local[f].copy()
            placed[f] = P
            island_of[f] = len(islands)
            islands.append([f])
            idx = _PieceIndex(cell, eps)
            idx.add(pieces_of(f, P), ("panel", f))
            indexes.append(idx)

    # ---------------------------------------------------------------- edges
    joined = set()
    for f in range(F):
        if parent[f] >= 0:
            joined.add(int(parent_edge[f]))
    # a foldline whose two copies landed on each other in the same island (e.g. around a
    # developable vertex) is glued back: the paper is continuous there, it is a fold
    rejoined = []
    ep = surface.edge_panels
    for e in surface.foldlines:
        e = int(e)
        if e in joined:
            continue
        f, g = int(ep[e, 0]), int(ep[e, 1])
        if island_of[f] != island_of[g]:
            continue
        u, v = int(E[e, 0]), int(E[e, 1])
        du = np.hypot(*(placed[f][pos_in[f][u]] - placed[g][pos_in[g][u]]))
        dv = np.hypot(*(placed[f][pos_in[f][v]] - placed[g][pos_in[g][v]]))
        if max(du, dv) <= eps:
            rejoined.append(e)
    joined.update(rejoined)
    dihedral = np.degrees(surface.fold_angles)
    angle_tol = 1e3 * tol.ANGLE_ABS
    seg, kind, s_edge, s_panel, s_pair, s_angle = [], [], [], [], [], []
    seg_of_he = np.full(len(he_edge), -1, dtype=np.int64)
    pair_of_edge = {}
    for f in range(F):
        P = placed[f]
        k = len(P)
        for i in range(k):
            h = int(off[f] + i)
            e = int(he_edge[h])
            t = int(he_twin[h])
            a, b = P[i], P[(i + 1) % k]
            if t < 0:
                seg_of_he[h] = len(seg)
                seg.append([a, b]); kind.append("B"); s_edge.append(e); s_panel.append(f)
                s_pair.append(-1); s_angle.append(np.nan)
                continue
            g = int(he_panel[t])
            if e in joined:
                if f != int(ep[e, 0]):  # draw the fold once, from the panel left of u→v
                    continue
                rho = dihedral[e]
                kd = "F" if abs(math.radians(rho)) <= angle_tol else ("V" if rho > 0 else "M")
                seg_of_he[h] = len(seg)
                seg.append([a, b]); kind.append(kd); s_edge.append(e); s_panel.append(f)
                s_pair.append(-1); s_angle.append(rho)
                continue
            pid = pair_of_edge.setdefault(e, len(pair_of_edge))
            seg_of_he[h] = len(seg)
            seg.append([a, b]); kind.append("C"); s_edge.append(e); s_panel.append(f)
            s_pair.append(pid); s_angle.append(dihedral[e])
    seg = np.asarray(seg, float).reshape(-1, 2, 2)

    # ---------------------------------------------------------------- tabs
    tab_list, failures = [], []
    tab_of_he = {}
    if tabs:
        by_pair = {}
        for s, pid in enumerate(s_pair):
            if pid >= 0:
                by_pair.setdefault(pid, []).append(s)
        he_of_seg = {int(s): h for h, s in enumerate(seg_of_he) if s >= 0}
        # full tab first; then lower and steeper ones (a tab's sides leave the corners at
        # the side angle, so only a smaller angle fits into a narrow gap between panels)
        # (never flatter than MIN_TAB_SIDE_ANGLE: Origami Simulator's importer removes a
        # corner whose two lines bend by less than about 8°, and a cutter blurs it too)
        configs = [(f, a) for f, a in
                   [(1.0, tab_angle), (0.5, tab_angle), (1.0, tab_angle / 2),
                    (0.5, tab_angle / 2), (0.5, tab_angle / 4), (0.25, tab_angle / 4)]
                   if a >= min(tab_angle, MIN_TAB_SIDE_ANGLE)]
        for pid in sorted(by_pair):
            copies = sorted(by_pair[pid], key=lambda s: s_panel[s])
            # every candidate (config-major, then copy) is tested against the same index
            # state in one batched query per island; the first one that fits is kept
            trials = []
            for frac, ang in configs:
                tan = math.tan(math.radians(ang))
                for s in copies:
                    a, b = seg[s]
                    d = b - a
                    L = float(np.hypot(*d))
                    if L <= 0:
                        continue
                    d = d / L
                    nr = np.array([d[1], -d[0]])  # right of a→b: outside the panel
                    h = min(frac * tab_width, 0.4 * L * tan)
                    inset = h / tan
                    # CCW: a→b runs clockwise around the tab (it is outside), so start at b
                    T = np.array([b, a, a + h * nr + inset * d, b + h * nr - inset * d])
                    # tested with its free corners moved out by 2 % of its height: a tab
                    # whose corner merely touches another outline passes the overlap test,
                    # but a cutter (or Origami Simulator's vertex merge) joins the two lines
                    m = TAB_CLEARANCE * h
                    T_test = np.array([b, a, a + (h + m) * nr + (inset - m) * d,
                                       b + (h + m) * nr - (inset - m) * d])
                    trials.append((s, int(island_of[s_panel[s]]), T, T_test))
            free = np.zeros(len(trials), dtype=bool)
            for I in {t[1] for t in trials}:
                ks = [k for k, t in enumerate(trials) if t[1] == I]
                free[ks] = ~indexes[I].blocked_each([trials[k][3] for k in ks])
            if not free.any():
                failures.append(pid)
                continue
            s, I, T, _ = trials[int(np.argmax(free))]
            indexes[I].add([T], ("tab", len(tab_list)))
            tab_of_he[he_of_seg[s]] = len(tab_list)
            tab_list.append(Tab(polygon=T, pair_id=pid, panel=int(s_panel[s]), segment=int(s)))

    # ---------------------------------------------------------------- outlines (local)
    def is_joined_he(h):
        return int(he_twin[h]) >= 0 and int(he_edge[h]) in joined

    def tab_corners(h):
        if h in tab_of_he:
            T = tab_list[tab_of_he[h]].polygon
            return [T[2], T[3]]
        return []

    outlines, outline_island = [], []
    for I, members in enumerate(islands):
        for loop in outline_loops(surface, members, placed, is_joined_he, tab_corners):
            outlines.append(loop)
            outline_island.append(I)
    outline_island = np.asarray(outline_island, dtype=np.int64)

    # ---------------------------------------------------------------- layout
    if gap is None:
        gap = 0.5 * scale + (2 * tab_width if tabs else 0.0)
    boxes = []
    for I, members in enumerate(islands):
        pts = [placed[f] for f in members] + [outlines[k] for k in
                                              np.flatnonzero(outline_island == I)]
        Q = np.vstack(pts)
        boxes.append((Q[:, 0].min(), Q[:, 1].min(), Q[:, 0].max(), Q[:, 1].max()))
    shift = [np.zeros(2) for _ in islands]
    if len(islands) > 1:
        total = sum((b[2] - b[0] + gap) * (b[3] - b[1] + gap) for b in boxes)
        width = max(max(b[2] - b[0] for b in boxes), 1.3 * math.sqrt(total))
        order_i = sorted(range(len(islands)), key=lambda I: -(boxes[I][3] - boxes[I][1]))
        x = y = 0.0
        row_h = 0.0
        for I in order_i:
            b = boxes[I]
            w, hgt = b[2] - b[0], b[3] - b[1]
            if x > 0 and x + w > width:
                x = 0.0
                y -= row_h + gap
                row_h = 0.0
            shift[I] = np.array([x - b[0], y - b[3]])
            x += w + gap
            row_h = max(row_h, hgt)
    for I, members in enumerate(islands):
        for f in members:
            placed[f] = placed[f] + shift[I]
    outlines = [o + shift[int(I)] for o, I in zip(outlines, outline_island)]
    for t in tab_list:
        t.polygon = t.polygon + shift[int(island_of[t.panel])]
    if len(seg):
        sh = np.array([shift[int(island_of[f])] for f in s_panel])
        seg = seg + sh[:, None, :]

    # ---------------------------------------------------------------- final check
    polys = list(placed) + [t.polygon for t in tab_list]
    names = [("panel", f) for f in range(F)] + [("tab", k) for k in range(len(tab_list))]
    overlaps = [(names[i], names[j]) for i, j in find_overlaps(polys, eps)]

    return Net(
        polygons=placed, islands=[np.asarray(m, dtype=np.int64) for m in islands],
        panel_island=island_of, parent=parent, parent_edge=parent_edge, segments=seg,
        kinds=np.asarray(kind, dtype="<U1"), segment_edge=np.asarray(s_edge, dtype=np.int64),
        segment_panel=np.asarray(s_panel, dtype=np.int64),
        pair_id=np.asarray(s_pair, dtype=np.int64), fold_angle=np.asarray(s_angle, float),
        tabs=tab_list, tab_failures=failures, outlines=outlines,
        outline_island=outline_island, rejoined=np.asarray(rejoined, dtype=np.int64),
        overlaps=overlaps,
        scale=scale, name=surface.name)
