"""The reciprocal(-parallel) figure of the foldline network (paper §2, Theorem 1).

It is the "force diagram" of the foldline network (compas_ags style: a separate object built
from the form (X) and the weights (W)): one node x'_f per panel f, one segment per foldline,
with, for the panels f (left of u→v, i.e. holding the half-edge u→v) and g (right of it),

    x'_f − x'_g = w_uv (x_u − x_v)        (docs/method.md §2)

so every segment is parallel to its foldline and its length is the fold rate |Δρ_uv|. x'_f is
the angular velocity of panel f. The nodes are placed by walking a breadth-first spanning tree
of the dual graph (panels adjacent across foldlines) from ``root`` (placed at ``origin``); the
non-tree foldlines then close only if the loop conditions hold: around every interior vertex
that is Eq. 11, around a hole it is the rotation part of the hole closure. ``closure_error`` is
the largest mismatch over all foldlines.
"""
from __future__ import annotations

from collections import deque
from weakref import WeakKeyDictionary

import numpy as np

from ..errors import InvalidSurfaceError
from .surface import Surface


class ReciprocalFigure:
    """Nodes (F, 3), segments (E_in, 2, 3) and the closure check of a reciprocal figure.

    Attributes
    ----------
    nodes : (F, 3) x'_f, one per panel.
    segments : (E_in, 2, 3) [x'_f, x'_g] per foldline (Surface.foldlines order); drawing these
        draws the figure.
    vectors : (E_in, 3) w_e (x_u − x_v), the segment each foldline asks for.
    mismatch : (E_in,) |x'_f − x'_g − w_e (x_u − x_v)| (zero on tree foldlines).
    closure_error : max of ``mismatch``.
    relative_closure_error : closure_error / max |vectors|.
    tree : (E_in,) bool, True for the foldlines of the spanning tree.
    """

    def __init__(self, nodes, segments, vectors, mismatch, tree, surface):
        self.nodes = nodes
        self.segments = segments
        self.vectors = vectors
        self.mismatch = mismatch
        self.tree = tree
        self.surface = surface

    @property
    def closure_error(self):
        return float(self.mismatch.max()) if len(self.mismatch) else 0.0

    @property
    def relative_closure_error(self):
        if not len(self.vectors):
            return 0.0
        big = float(np.sqrt((self.vectors ** 2).sum(axis=1)).max())
        return self.closure_error / big if big > 0 else 0.0

    @property
    def fold_rates(self):
        """(E_in,) segment lengths = |Δρ_e| = |w_e| ℓ_e."""
        return np.sqrt((self.vectors ** 2).sum(axis=1))

    def placed_segments(self, offset=None):
        """Segments scaled to the surface's size and moved beside it (for drawing next to it).

        The figure's own scale is that of the angular velocities; it is scaled so its bounding
        box matches the surface's and shifted along x by 1.3 × the surface's width (or by
        ``offset``, a 3-vector)."""
        X = self.surface.vertices
        seg = self.segments.reshape(-1, 3)
        size = float(np.ptp(X, axis=0).max()) or 1.0
        fsize = float(np.ptp(seg, axis=0).max()) if len(seg) else 1.0
        k = size / fsize if fsize > 0 else 1.0
        c = seg.mean(axis=0) if len(seg) else np.zeros(3)
        if offset is None:
            offset = X.mean(axis=0) + [1.3 * float(np.ptp(X[:, 0])) or 1.3 * size, 0, 0]
        return ((self.segments - c) * k + np.asarray(offset, float))

    def placed_nodes(self):
        """(F, 3) the nodes moved with :meth:`placed_segments` (beside the surface, at its
        size): what a drawing of the figure next to its surface shows. The OBJ spelling of
        the figure is :func:`freecad_origami.io.obj.write_reciprocal_obj`."""
        seg = self.placed_segments()
        nodes = np.zeros_like(self.nodes)
        fp = self.surface.foldline_panels
        nodes[fp[:, 0]] = seg[:, 0]
        nodes[fp[:, 1]] = seg[:, 1]
        return nodes

    def __repr__(self):
        return (f"<ReciprocalFigure nodes={len(self.nodes)} segments={len(self.segments)} "
                f"closure_error={self.closure_error:.3g}>")


def reciprocal_figure(surface_or_state, W=None, *, root=0, origin=(0.0, 0.0, 0.0)):
    """Build the reciprocal figure of a surface (or a DesignState) for weights W.

    ``W`` defaults to the state's weights. Raises InvalidSurfaceError if W has the wrong size.
    """
    if isinstance(surface_or_state, Surface):
        surface = surface_or_state
        X = surface.vertices
        if W is None:
            raise InvalidSurfaceError("reciprocal_figure: W is needed with a Surface")
    else:
        state = surface_or_state
        surface = state.surface
        X = state.X
        if W is None:
            W = state.W
    W = np.asarray(W, dtype=float).reshape(-1)
    fl = surface.foldlines
    if W.shape != (len(fl),):
        raise InvalidSurfaceError(f"reciprocal_figure: W has {W.size} entries, the surface has "
                                  f"{len(fl)} foldlines")
    uv = surface.foldline_vertices
    fg = surface.foldline_panels
    vec = W[:, None] * (X[uv[:, 0]] - X[uv[:, 1]])
    tree = _dual_tree(surface, int(root))
    nodes = np.asarray(origin, dtype=float) + tree.offsets(vec)
    segments = np.stack([nodes[fg[:, 0]], nodes[fg[:, 1]]], axis=1)
    mismatch = np.sqrt(((segments[:, 0] - segments[:, 1] - vec) ** 2).sum(axis=1))
    return ReciprocalFigure(nodes, segments, vec, mismatch, tree.in_tree.copy(), surface)



class _DualTree:
    """The breadth-first spanning tree of the dual graph from ``root``: topology only, so it
    is made once per surface (a drag moves X and W, never the panels) and every figure of
    that surface is then a few vectorised sums.

    Panel g's node is x'_root + the signed foldline vectors along its tree path; the sums
    are formed by pointer jumping: ``jumps[k][f]`` is the 2^k-th ancestor of f (the root is
    its own ancestor), so ⌈log₂ depth⌉ passes over all panels give every path sum."""

    def __init__(self, surface, root):
        fg = surface.foldline_panels
        E = len(fg)
        F = surface.n_panels
        # adjacency lists of the dual graph (panel → (neighbour, foldline))
        order = np.argsort(np.r_[fg[:, 0], fg[:, 1]], kind="stable")
        src = np.r_[fg[:, 0], fg[:, 1]][order]
        dst = np.r_[fg[:, 1], fg[:, 0]][order]
        eid = np.r_[np.arange(E), np.arange(E)][order]
        start = np.searchsorted(src, np.arange(F + 1))
        parent = np.full(F, root, dtype=np.int64)
        edge = np.zeros(F, dtype=np.int64)
        sign = np.zeros(F)  # 0 at the root: its offset is zero
        in_tree = np.zeros(E, dtype=bool)
        seen = np.zeros(F, dtype=bool)
        seen[root] = True
        queue = deque([root])
        while queue:
            f = queue.popleft()
            for k in range(start[f], start[f + 1]):
                g, e = int(dst[k]), int(eid[k])
                if seen[g]:
                    continue
                # x'_left − x'_right = vec[e]: g is right of e when f is left of it
                parent[g], edge[g] = f, e
                sign[g] = -1.0 if fg[e, 0] == f else 1.0
                seen[g] = True
                in_tree[e] = True
                queue.append(g)
        if not seen.all():
            raise InvalidSurfaceError(
                f"reciprocal_figure: panel {int(np.flatnonzero(~seen)[0])} is not connected "
                f"to panel {root} across foldlines")
        self.edge, self.sign, self.in_tree = edge, sign, in_tree
        jumps = []
        anc = parent
        while (anc != root).any():
            jumps.append(anc)
            anc = anc[anc]
        self.jumps = jumps

    def offsets(self, vec):
        """(F, 3) x'_f − x'_root for the foldline vectors ``vec`` (E, 3)."""
        acc = self.sign[:, None] * vec[self.edge] if len(vec) else \
            np.zeros((len(self.sign), 3))
        for anc in self.jumps:
            acc = acc + acc[anc]
        return acc


#: surface → {root: _DualTree}; dropped with the surface
_TREES = WeakKeyDictionary()


def _dual_tree(surface, root):
    per_root = _TREES.setdefault(surface, {})
    tree = per_root.get(root)
    if tree is None:
        tree = per_root[root] = _DualTree(surface, root)
    return tree
