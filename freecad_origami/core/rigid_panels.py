"""The rigid-panel model of the folding simulation (:mod:`.folding`): the constraints that keep
every panel of a surface congruent to a reference state, in vertex coordinates.

* for each panel a reference triangle (a, b, c) of its vertices keeps its three side lengths
  (rows (|x_i − x_j|² − ℓ²)/(2 s), s the model scale), and
* every further vertex p of the panel is the fixed affine combination
  x_p = (1 − α − β) x_a + α x_b + β x_c of the reference triangle (three linear rows),

so every pairwise distance inside a panel and its planarity are kept, and the kernel of the
constraint Jacobian is exactly the rigid motions plus the hinge folding modes (distances
alone are not enough for a planar panel: docs/method.md §6). The six rigid-body degrees of
freedom are fixed by pinning every vertex of one panel. The names are re-exported by
:mod:`.folding`.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from ..errors import InvalidSurfaceError
from .. import tolerances as tol

__all__ = ["RigidPanelModel", "panel_distance_error"]

# ============================================================================ the model
class RigidPanelModel:
    """Rigid-panel constraints of a surface in vertex coordinates (see module docstring).

    Parameters
    ----------
    surface : Surface
        Topology and the reference geometry (edge lengths, panel shapes) — normally the
        crease pattern or the current state.
    reference : (V, 3) array, optional
        Coordinates defining the panel shapes (defaults to ``surface.vertices``).
    pin_panel : int or None
        Panel whose vertices are held fixed (removes the rigid-body motions). None: no pin.
    """

    def __init__(self, surface, reference=None, pin_panel=0):
        self.surface = surface
        Xr = np.asarray(surface.vertices if reference is None else reference, dtype=float)
        if Xr.shape != (surface.n_vertices, 3):
            raise InvalidSurfaceError(
                f"reference coordinates have shape {Xr.shape}, expected {(surface.n_vertices, 3)}")
        self.reference = Xr.copy()
        self.scale = float(surface.scale)
        flat, offs, sizes = _panel_segments(surface.panels)
        tri = _reference_triangles(Xr, flat, offs, sizes)
        # the three sides of every reference triangle (shared sides once, sorted)
        sides = np.sort(tri[:, [0, 1, 1, 2, 0, 2]].reshape(-1, 2), axis=1)
        self.pairs = np.unique(sides, axis=0).reshape(-1, 2).astype(np.int64)
        d = Xr[self.pairs[:, 0]] - Xr[self.pairs[:, 1]]
        self.pair_len2 = np.einsum("ij,ij->i", d, d)
        # every further panel vertex q as an affine combination of its panel's triangle
        owner = np.repeat(np.arange(len(sizes)), sizes)
        rest = np.all(flat[:, None] != tri[owner], axis=1)
        q, (a, b, c) = flat[rest], tri[owner[rest]].T
        B = np.stack([Xr[b] - Xr[a], Xr[c] - Xr[a]], axis=-1)            # (n, 3, 2)
        coef = np.einsum("nij,nj->ni", np.linalg.pinv(B), Xr[q] - Xr[a]) if len(q) else \
            np.zeros((0, 2))
        self.affine = np.column_stack([q, a, b, c]).astype(np.int64).reshape(-1, 4)
        self.affine_coef = coef.reshape(-1, 2)
        self.n_rows = len(self.pairs) + 3 * len(self.affine)
        # wing vertices of each foldline (farthest panel vertex from the hinge line)
        fl = surface.foldlines
        self.foldlines = fl
        uv = surface.edges[fl]
        fp = surface.edge_panels[fl]
        wings = _farthest_from_lines(Xr, flat, offs, sizes, fp.ravel(),
                                     np.repeat(uv[:, 0], 2), np.repeat(uv[:, 1], 2))
        self.hinges = uv
        self.wings = wings.reshape(-1, 2)
        # pinned vertices
        V = surface.n_vertices
        self.free = np.ones(V, dtype=bool)
        self.pin_panel = pin_panel
        if pin_panel is not None:
            self.free[surface.panels[int(pin_panel)]] = False
        self.free_cols = np.flatnonzero(np.repeat(self.free, 3))
        self._jac_pattern()

    # ------------------------------------------------------------------ constraints
    def _jac_pattern(self):
        P, A = self.pairs, self.affine
        nP = len(P)
        rows_p = np.repeat(np.arange(nP), 6)
        cols_p = np.column_stack([3 * P[:, 0] + k for k in range(3)] +
                                 [3 * P[:, 1] + k for k in range(3)]).ravel()
        nA = len(A)
        r_a = nP + 3 * np.arange(nA)
        rows_a, cols_a, vals_a = [], [], []
        if nA:
            al, be = self.affine_coef[:, 0], self.affine_coef[:, 1]
            coefs = [np.ones(nA), -(1 - al - be), -al, -be]
            for col in range(4):
                for k in range(3):
                    rows_a.append(r_a + k)
                    cols_a.append(3 * A[:, col] + k)
                    vals_a.append(coefs[col])
        self._rows_p, self._cols_p = rows_p, cols_p
        if nA:
            self._rows_a = np.concatenate(rows_a)
            self._cols_a = np.concatenate(cols_a)
            self._vals_a = np.concatenate(vals_a)
        else:
            self._rows_a = self._cols_a = np.zeros(0, dtype=np.int64)
            self._vals_a = np.zeros(0)

    def residual(self, X):
        """Constraint residuals (length units): pair rows then affine rows (3 each)."""
        X = np.asarray(X, dtype=float)
        P = self.pairs
        d = X[P[:, 0]] - X[P[:, 1]]
        rp = (np.einsum("ij,ij->i", d, d) - self.pair_len2) / (2.0 * self.scale)
        A = self.affine
        if len(A):
            al, be = self.affine_coef[:, :1], self.affine_coef[:, 1:]
            ra = X[A[:, 0]] - ((1 - al - be) * X[A[:, 1]] + al * X[A[:, 2]] + be * X[A[:, 3]])
            return np.concatenate([rp, ra.ravel()])
        return rp

    def jacobian(self, X, free_only=True):
        """Sparse (rows × 3V) Jacobian of :meth:`residual` (CSR); only free columns if asked.

        The pattern does not depend on X: it is built once per ``free_only`` (the CSR index
        arrays and where each entry's value goes), and every call only fills in the values —
        the same matrix, entry for entry, as a COO → CSR conversion of the entries."""
        X = np.asarray(X, dtype=float)
        P = self.pairs
        d = (X[P[:, 0]] - X[P[:, 1]]) / self.scale
        vals = np.concatenate([np.column_stack([d, -d]).ravel(), self._vals_a])
        tpl = self.__dict__.setdefault("_jac_templates", {}).get(bool(free_only))
        if tpl is None:
            tpl = self._jac_templates[bool(free_only)] = self._jac_template(free_only)
        keep, order, indices, indptr, shape = tpl
        data = (vals if keep is None else vals[keep])[order]
        return sp.csr_matrix((data, indices.copy(), indptr.copy()), shape=shape)

    def _jac_template(self, free_only):
        """(kept entries, CSR order of the kept entries, indices, indptr, shape)."""
        rows = np.concatenate([self._rows_p, self._rows_a])
        cols = np.concatenate([self._cols_p, self._cols_a])
        n_cols = 3 * len(self.reference)
        keep = None
        if free_only:  # renumber the free columns, drop the pinned ones
            new = np.full(n_cols, -1, dtype=np.int64)
            new[self.free_cols] = np.arange(len(self.free_cols))
            cols = new[cols]
            keep = np.flatnonzero(cols >= 0)
            rows, cols, n_cols = rows[keep], cols[keep], len(self.free_cols)
        # tag every entry by its position + 1 (no tag is 0, and no (row, col) repeats: the
        # two vertices of a pair and the four of an affine row are distinct)
        tag = np.arange(1, len(rows) + 1, dtype=float)
        T = sp.coo_matrix((tag, (rows, cols)), shape=(self.n_rows, n_cols)).tocsr()
        order = T.data.astype(np.int64) - 1
        return keep, order, T.indices, T.indptr, T.shape

    def hessian_pairs(self):
        """The pair rows are the only non-linear ones: row k has Hessian (1/s)·[[I, −I], [−I, I]]
        on the blocks of its two vertices (used by second-order stress tests)."""
        return self.pairs, 1.0 / self.scale

    # ------------------------------------------------------------------ fold angles
    def fold_angles(self, X, which=None):
        """(E_in,) fold angles (radians, valley +) from the hinge and wing vertices; only
        those of the foldlines ``which`` (indices into foldlines) if given."""
        X = np.asarray(X, dtype=float)
        sel = slice(None) if which is None else np.atleast_1d(np.asarray(which, np.int64))
        H, W = self.hinges[sel], self.wings[sel]
        u, v = H[:, 0], H[:, 1]
        e = X[v] - X[u]
        el = np.linalg.norm(e, axis=1, keepdims=True)
        t = e / el
        nf = np.cross(e, X[W[:, 0]] - X[u])
        ng = np.cross(X[W[:, 1]] - X[u], e)
        nf /= np.linalg.norm(nf, axis=1, keepdims=True)
        ng /= np.linalg.norm(ng, axis=1, keepdims=True)
        c = np.cross(nf, ng)
        return np.arctan2(-np.einsum("ij,ij->i", c, t), np.einsum("ij,ij->i", nf, ng))

    def fold_angle_gradient(self, X, k):
        """(3V,) gradient of the fold angle of foldline ``k`` (index into foldlines).

        ∂ρ/∂x_wf = n_f / h_f, ∂ρ/∂x_wg = n_g / h_g (wing vertices at heights h from the hinge),
        and the hinge ends take −(1 − λ) and −λ of them (λ the wing's projection parameter),
        so the gradient is blind to rigid motions.
        """
        X = np.asarray(X, dtype=float)
        u, v = self.hinges[k]
        wf, wg = self.wings[k]
        e = X[v] - X[u]
        ee = float(e @ e)
        g = np.zeros(3 * len(X))
        for w, sign in ((wf, 1.0), (wg, -1.0)):
            r = X[w] - X[u]
            n = np.cross(e, r) * sign
            nn = float(n @ n)
            # n/|n| / h = n · |e| / |n|²  (|n| = |e| h)
            gw = n * math.sqrt(ee) / nn
            lam = float(r @ e) / ee
            g[3 * w:3 * w + 3] += gw
            g[3 * u:3 * u + 3] -= (1.0 - lam) * gw
            g[3 * v:3 * v + 3] -= lam * gw
        return g

    def edge_fold_angles(self, X):
        """(E,) fold angles in radians aligned with ``surface.edges`` (0 on the boundary)."""
        out = np.zeros(len(self.surface.edges))
        out[self.foldlines] = self.fold_angles(X)
        return out

    def residual_norm(self, X):
        r = self.residual(X)
        return float(np.max(np.abs(r))) if len(r) else 0.0


def _panel_segments(panels):
    """Panel vertex lists as one flat array with per-panel offsets and sizes."""
    sizes = np.array([len(p) for p in panels], dtype=np.int64)
    offs = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    flat = np.concatenate([np.asarray(p, dtype=np.int64) for p in panels])
    return flat, offs, sizes


def _segment_first_argmax(vals, starts, lens):
    """Position (into ``vals``) of the first maximum of every segment."""
    owner = np.repeat(np.arange(len(starts)), lens)
    hit = np.flatnonzero(vals == np.maximum.reduceat(vals, starts)[owner])
    _, first = np.unique(owner[hit], return_index=True)
    return hit[first]


def _expand(offs, sizes, which):
    """Flat positions of the vertices of panels ``which`` (concatenated) and the start and
    length of each panel's run."""
    lens = sizes[which]
    starts = np.cumsum(lens) - lens
    pos = np.arange(int(lens.sum())) - np.repeat(starts, lens) + np.repeat(offs[which], lens)
    return pos, starts, lens


def _reference_triangles(X, flat, offs, sizes):
    """(F, 3) three well-spread vertices of every panel: a its first vertex, b the farthest
    from a, c the farthest from the line ab."""
    F = len(sizes)
    pos, starts, lens = _expand(offs, sizes, np.arange(F))
    P = X[flat[pos]]
    own = np.repeat(np.arange(F), lens)
    Pa = P[starts][own]
    b = _segment_first_argmax(np.linalg.norm(P - Pa, axis=1), starts, lens)
    ab = P[b][own] - Pa
    cr = np.linalg.norm(np.cross(P - Pa, ab), axis=1)
    c = _segment_first_argmax(cr, starts, lens)
    ab2 = np.einsum("ij,ij->i", ab[starts], ab[starts])
    bad = np.flatnonzero(cr[c] <= tol.PANEL_COLLINEAR_REL * np.maximum(ab2, tol.TINY))
    if len(bad):
        raise InvalidSurfaceError(f"panel {int(bad[0])} is degenerate (its vertices are "
                                  f"collinear)")
    return np.column_stack([flat[pos[starts]], flat[pos[b]], flat[pos[c]]])


def _farthest_from_lines(X, flat, offs, sizes, panels, u, v):
    """For each (panel, u, v): the panel vertex other than u, v farthest from the line uv."""
    pos, starts, lens = _expand(offs, sizes, np.asarray(panels, dtype=np.int64))
    w = flat[pos]
    uu, vv = np.repeat(u, lens), np.repeat(v, lens)
    d = np.linalg.norm(np.cross(X[w] - X[uu], X[vv] - X[uu]), axis=1)
    d[(w == uu) | (w == vv)] = -1.0
    return w[_segment_first_argmax(d, starts, lens)]


def panel_distance_error(surface, X, reference=None):
    """Largest relative change of any pairwise distance within any panel (congruence check,
    independent of the model's choice of reference triangles)."""
    Xr = surface.vertices if reference is None else np.asarray(reference, float)
    worst = 0.0
    for p in surface.panels:
        i, j = np.triu_indices(len(p), 1)
        d0 = np.linalg.norm(Xr[p[i]] - Xr[p[j]], axis=1)
        d1 = np.linalg.norm(X[p[i]] - X[p[j]], axis=1)
        worst = max(worst, float(np.max(np.abs(d1 - d0) / d0)))
    return worst
