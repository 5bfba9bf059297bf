"""Constraints of the design problem with analytic sparse Jacobians (paper §2–§3).

Variables
---------
``z = [X, W]``: ``X`` the ``3V`` vertex coordinates (row-major ``x0, y0, z0, x1, …``) and ``W``
one weight per foldline in :attr:`Surface.foldlines` order, ``w_e = Δρ_e / ℓ_e``.

Every constraint is an object with ``residual(z) -> (m,)`` and ``jacobian(z) -> csr_matrix``
of shape ``(m, 3V + E_in)``. The sparsity pattern is computed once per topology (in the
constructor) and only the data array is recomputed per call (:class:`SparsePattern`).

Units: all residuals are made *dimensionless* so that they can be stacked in one least-squares
problem and compared with one relative tolerance (docs/method.md §14.2):

* ``length`` is the model's reference length ℓ_ref (mean edge length of the starting shape);
* ``rate`` is the reference fold rate ``c = α·ℓ_ref`` (a fold-angle rate, w·ℓ); the margin α of
  Eq. 12 is ``rate / length``.

Rows of Eq. 11 are divided by ``c``, the hole moment rows by ``c·ℓ_ref``, the signed-area rows of
Eq. 9/10 by ``c²``, planarity volumes by ``ℓ_ref³``, positions and lengths by ``ℓ_ref``; angles
are already dimensionless.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..errors import InvalidSurfaceError, OrigamiError  # noqa: F401
from ..errors import DesignError  # noqa: F401  (its home is errors.py; re-exported here)
from .. import tolerances as tol


# ------------------------------------------------------------------ sparse helper
class SparsePattern:
    """A fixed sparsity pattern built once from (row, col) entry lists (duplicates allowed).

    ``matrix(values)`` sums the values of duplicate entries into a CSR matrix with sorted
    indices; ``values`` must be given in the order of the entries passed to the constructor.
    """

    def __init__(self, rows, cols, shape):
        rows = np.asarray(rows, dtype=np.int64).ravel()
        cols = np.asarray(cols, dtype=np.int64).ravel()
        self.shape = (int(shape[0]), int(shape[1]))
        n_cols = max(self.shape[1], 1)
        key = rows * n_cols + cols
        ukey, inv = np.unique(key, return_inverse=True)
        self._inv = np.asarray(inv).ravel()
        self.nnz = len(ukey)
        r = ukey // n_cols
        self._indices = (ukey % n_cols).astype(np.int32)
        self._indptr = np.searchsorted(r, np.arange(self.shape[0] + 1)).astype(np.int32)
        self.n_entries = len(rows)

    def matrix(self, values):
        values = np.asarray(values, dtype=float).ravel()
        if len(values) != self.n_entries:
            raise DesignError(f"SparsePattern: expected {self.n_entries} values, got {len(values)}")
        data = np.bincount(self._inv, weights=values, minlength=self.nnz) if self.nnz else \
            np.zeros(0)
        return sp.csr_matrix((data, self._indices.copy(), self._indptr.copy()), shape=self.shape)


def _split(z, n_vertices):
    z = np.asarray(z, dtype=float)
    X = z[:3 * n_vertices].reshape(n_vertices, 3)
    W = z[3 * n_vertices:]
    return X, W


def _cross(a, b):
    """Row-wise cross product of (n, 3) arrays: the same arithmetic as ``np.cross`` (the
    results are identical) without its axis handling, which costs more than the products
    on the arrays of a residual evaluation (the drag step evaluates several per step)."""
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=1)


def _rows(A, idx):
    """A[idx] for an (n, 3) array and integer indices: np.take along axis 0, the same copy
    as the fancy index, which with numpy 2 costs about three times more on the arrays of a
    residual evaluation (0.04 against 0.012 ms for 2,000 rows)."""
    return np.take(A, idx, axis=0)


def _aggregator(rows, n_rows):
    """Sparse (n_rows × n) 0/1 matrix summing entry values into their rows."""
    rows = np.asarray(rows, dtype=np.int64)
    n = len(rows)
    return sp.csr_matrix((np.ones(n), (rows, np.arange(n))), shape=(n_rows, n))


def _cross_matrices(y):
    """(n, 3, 3) matrices [y]× with [y]× a = y × a."""
    n = len(y)
    M = np.zeros((n, 3, 3))
    M[:, 0, 1] = -y[:, 2]
    M[:, 0, 2] = y[:, 1]
    M[:, 1, 0] = y[:, 2]
    M[:, 1, 2] = -y[:, 0]
    M[:, 2, 0] = -y[:, 1]
    M[:, 2, 1] = y[:, 0]
    return M


def foldline_position(surface):
    """(E,) position of each edge in :attr:`Surface.foldlines`, −1 for boundary edges."""
    pos = np.full(len(surface.edges), -1, dtype=np.int64)
    pos[surface.foldlines] = np.arange(len(surface.foldlines))
    return pos


class Constraint:
    """Base class: residual rows r(z) and their sparse Jacobian J(z) = ∂r/∂z."""

    #: short identifier used in reports
    name = "constraint"
    #: degree of homogeneity of every row in W (r(X, k W) = k^d r(X, W)), or None when the
    #: rows are not homogeneous in W or it is not known (:meth:`w_degrees`)
    W_DEGREE = None

    def __init__(self, surface):
        self.n_vertices = int(surface.n_vertices)
        self.n_weights = int(len(surface.foldlines))
        self.n_vars = 3 * self.n_vertices + self.n_weights
        self.n_rows = 0

    def residual(self, z):  # pragma: no cover - interface
        raise NotImplementedError

    def jacobian(self, z):  # pragma: no cover - interface
        raise NotImplementedError

    def describe_row(self, i):
        """A human-readable name of row ``i`` (for error messages)."""
        return f"{self.name} row {i}"

    def w_degrees(self):
        """(n_rows,) degree of homogeneity of each row in W, or None (not homogeneous): the
        drag step's Eq. 12 rescaling W ← k W then scales the residual by k^d instead of
        evaluating it again."""
        if self.W_DEGREE is None:
            return None
        return np.full(self.n_rows, self.W_DEGREE, dtype=np.int64)

    def __repr__(self):
        return f"<{type(self).__name__} rows={self.n_rows}>"


# --------------------------------------------------------------- Eq. 11 (and holes)
class _IncidenceSum:
    """Shared machinery for sums  Σ w_e (x_o − x_r)  over (row-block, r, o, e) entries."""

    def __init__(self, block, r, o, e, n_blocks, n_vertices, row_offset=0, row_stride=3):
        self.block = np.asarray(block, dtype=np.int64)
        self.r = np.asarray(r, dtype=np.int64)
        self.o = np.asarray(o, dtype=np.int64)
        self.e = np.asarray(e, dtype=np.int64)
        self.n_blocks = n_blocks
        self.V = n_vertices
        self.S = _aggregator(self.block, n_blocks)
        rows3 = (row_stride * self.block[:, None] + row_offset + np.arange(3)[None, :])
        cx_o = 3 * self.o[:, None] + np.arange(3)[None, :]
        cx_r = 3 * self.r[:, None] + np.arange(3)[None, :]
        cw = np.repeat((3 * n_vertices + self.e)[:, None], 3, axis=1)
        self.rows = np.concatenate([rows3.ravel(), rows3.ravel(), rows3.ravel()])
        self.cols = np.concatenate([cx_o.ravel(), cx_r.ravel(), cw.ravel()])

    def value(self, X, W):
        d = _rows(X, self.o) - _rows(X, self.r)
        return self.S @ (W[self.e, None] * d), d

    def jac_values(self, X, W, d=None):
        if d is None:
            d = _rows(X, self.o) - _rows(X, self.r)
        w3 = np.repeat(W[self.e], 3)
        return np.concatenate([w3, -w3, d.ravel()])


class Equilibrium(Constraint):
    """Paper Eq. 11: at every interior vertex v, Σ_u w_uv (x_u − x_v) = 0 (3 rows per vertex).

    Jacobian (Eq. 14, 15): ∂Δf_v/∂x_u = w_uv I, ∂Δf_v/∂x_v = −Σ_u w_uv I,
    ∂Δf_v/∂w_uv = x_u − x_v. Rows are divided by the reference fold rate ``rate``.
    Every edge at an interior vertex is a foldline, so all neighbours enter.
    """

    name = "equilibrium"
    W_DEGREE = 1

    def __init__(self, surface, rate=1.0):
        super().__init__(surface)
        self.rate = float(rate)
        self.vertices = np.asarray(surface.interior_vertices, dtype=np.int64)
        row_of = np.full(self.n_vertices, -1, dtype=np.int64)
        row_of[self.vertices] = np.arange(len(self.vertices))
        fv = surface.foldline_vertices
        ef = np.arange(len(fv))
        blocks, rs, os_, es = [], [], [], []
        for a, b in ((0, 1), (1, 0)):
            keep = row_of[fv[:, a]] >= 0
            blocks.append(row_of[fv[keep, a]])
            rs.append(fv[keep, a])
            os_.append(fv[keep, b])
            es.append(ef[keep])
        self._sum = _IncidenceSum(np.concatenate(blocks), np.concatenate(rs),
                                  np.concatenate(os_), np.concatenate(es),
                                  len(self.vertices), self.n_vertices)
        self.n_rows = 3 * len(self.vertices)
        self._pattern = SparsePattern(self._sum.rows, self._sum.cols, (self.n_rows, self.n_vars))
        # the residual per foldline: d_e = x_v − x_u once per foldline, summed into the rows of
        # its interior ends with sign +1 at u and −1 at v (the signed incidence B, V_in × E_in);
        # half the gathers and products of the per-(vertex, foldline) sum, the same numbers
        # (the Jacobian keeps the per-entry form)
        self._fv = np.asarray(fv, dtype=np.int64)
        rows, cols, vals = [], [], []
        for a, sign in ((0, 1.0), (1, -1.0)):
            keep = row_of[fv[:, a]] >= 0
            rows.append(row_of[fv[keep, a]])
            cols.append(ef[keep])
            vals.append(np.full(int(keep.sum()), sign))
        self._incidence = sp.csr_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
            shape=(len(self.vertices), len(fv)))

    def forces(self, z):
        """(V_in, 3) unscaled Δf_v of Eq. 11 at the interior vertices."""
        X, W = _split(z, self.n_vertices)
        fv = self._fv
        return self._incidence @ (W[:, None] * (_rows(X, fv[:, 1]) - _rows(X, fv[:, 0])))

    def residual(self, z):
        return self.forces(z).ravel() / self.rate

    def jacobian(self, z):
        X, W = _split(z, self.n_vertices)
        return self._pattern.matrix(self._sum.jac_values(X, W) / self.rate)

    def describe_row(self, i):
        return f"equilibrium (Eq. 11) at vertex {int(self.vertices[i // 3])}, component {'xyz'[i % 3]}"


def hole_crossings(surface, hole):
    """The foldline crossings of a dual loop of panels around ``hole`` (a boundary loop).

    Returns arrays ``(b, a, e)``: the loop crosses foldline ``e`` (index into ``foldlines``)
    joining hole vertex ``b`` to ``a``, oriented so that the step contributes
    ``w_e (x_a − x_b)`` to the relative angular velocity. See :class:`HoleClosure`.
    """
    on_hole = np.zeros(surface.n_vertices, dtype=bool)
    on_hole[np.asarray(hole, dtype=np.int64)] = True
    fv = surface.foldline_vertices
    ef = np.arange(len(fv))
    bs, as_, es = [], [], []
    for i, j in ((0, 1), (1, 0)):
        # chords (both ends on this hole) are crossed twice in opposite directions: they
        # cancel exactly in both sums and are left out.
        keep = on_hole[fv[:, i]] & ~on_hole[fv[:, j]]
        bs.append(fv[keep, i])
        as_.append(fv[keep, j])
        es.append(ef[keep])
    return np.concatenate(bs), np.concatenate(as_), np.concatenate(es)


class HoleClosure(Constraint):
    """Closure of the relative screw motion around each hole (paper §2.1, Eq. 6 and Eq. 8).

    Derivation (docs/method.md §3). Give every panel f an angular velocity ω_f (the reciprocal
    node x'_f) and a velocity field v_f(p) = ω_f × p + t_f. Across foldline (a, b) between the
    panel f holding the half-edge a→b and the panel g holding b→a, the relative motion is a
    rotation about the hinge line: ω_f − ω_g = w_ab (x_a − x_b) and, since the hinge points do
    not move relative to each other, t_f − t_g = x_p × (ω_f − ω_g) for any point p on the
    hinge. Summing the differences along a closed chain of panels gives, for that loop,

        Σ_k w_k (x_a − x_b) = 0           (rotation closure, "force" rows, Eq. 6 form)
        Σ_k w_k  x_b × (x_a − x_b) = Σ_k w_k x_b × x_a = 0     (translation closure, Eq. 8)

    For the loop around an interior vertex the second sum vanishes identically and the first
    is Eq. 11. For a hole take the chain of panels that touch the hole's boundary loop: around
    each hole vertex b it runs through b's fan from one boundary edge to the other, crossing
    every foldline at b once, and the end of b's fan is the start of the next hole vertex's fan.
    So the loop crosses exactly the foldlines with an endpoint b on the hole, each contributing
    w (x_a − x_b) with a the other endpoint. A chord (both endpoints on the same hole) is
    crossed twice, once from each end, with opposite orientation: its two contributions cancel
    in both sums, so chords are omitted. Because interior vertex conditions hold, any other loop
    homotopic to the hole gives an equivalent condition.

    Square tube check: 4 quads joined by 4 parallel hinges from bottom vertex i to top vertex i
    (an annulus, one of its two loops is the "hole"). Taking the top loop, the crossings are the
    4 hinges, x_a − x_b = (0, 0, −1): the force rows give Σ w_i = 0 and the moment rows
    Σ w_i (−y_i, x_i) = 0 — 3 independent rows on 4 weights, 1 mode (square ↔ rhombus,
    w = (1, −1, 1, −1)); without them all 4 weights are free.

    6 rows per hole; moments are taken about the fixed point ``origin`` (the starting
    centroid) and divided by ``rate·length`` to keep them dimensionless and well scaled.
    """

    name = "hole closure"
    W_DEGREE = 1

    def __init__(self, surface, rate=1.0, length=1.0, origin=(0.0, 0.0, 0.0), holes=None):
        super().__init__(surface)
        self.rate = float(rate)
        self.length = float(length)
        self.origin = np.asarray(origin, dtype=float).reshape(3)
        self.holes = list(surface.holes if holes is None else holes)
        hb, bb, ab, eb = [], [], [], []
        for h, loop in enumerate(self.holes):
            b, a, e = hole_crossings(surface, loop)
            hb.append(np.full(len(b), h, dtype=np.int64))
            bb.append(b)
            ab.append(a)
            eb.append(e)
        cat = (lambda L: np.concatenate(L) if L else np.zeros(0, dtype=np.int64))
        self.h, self.b, self.a, self.e = cat(hb), cat(bb), cat(ab), cat(eb)
        nh = len(self.holes)
        self.n_rows = 6 * nh
        self._force = _IncidenceSum(self.h, self.b, self.a, self.e, nh, self.n_vertices,
                                    row_offset=0, row_stride=6)
        self.S = self._force.S
        n = len(self.e)
        rows = (6 * self.h[:, None, None] + 3 + np.arange(3)[None, :, None]) * np.ones((1, 1, 3),
                                                                                       dtype=np.int64)
        cols_b = (3 * self.b[:, None, None] + np.arange(3)[None, None, :]) * np.ones((1, 3, 1),
                                                                                    dtype=np.int64)
        cols_a = (3 * self.a[:, None, None] + np.arange(3)[None, None, :]) * np.ones((1, 3, 1),
                                                                                    dtype=np.int64)
        rows_w = 6 * self.h[:, None] + 3 + np.arange(3)[None, :]
        cols_w = np.repeat((3 * self.n_vertices + self.e)[:, None], 3, axis=1)
        allrows = np.concatenate([self._force.rows, rows.ravel(), rows.ravel(), rows_w.ravel()])
        allcols = np.concatenate([self._force.cols, cols_b.ravel(), cols_a.ravel(),
                                  cols_w.ravel()])
        self._n_entries = n
        self._pattern = SparsePattern(allrows, allcols, (self.n_rows, self.n_vars))

    def residual(self, z):
        X, W = _split(z, self.n_vertices)
        F, _ = self._force.value(X, W)
        yb = _rows(X, self.b) - self.origin
        ya = _rows(X, self.a) - self.origin
        M = self.S @ (W[self.e, None] * _cross(yb, ya))
        out = np.concatenate([F / self.rate, M / (self.rate * self.length)], axis=1)
        return out.ravel()

    def jacobian(self, z):
        X, W = _split(z, self.n_vertices)
        fv = self._force.jac_values(X, W) / self.rate
        yb = _rows(X, self.b) - self.origin
        ya = _rows(X, self.a) - self.origin
        k = W[self.e][:, None, None] / (self.rate * self.length)
        # m = y_b × y_a:  ∂m/∂y_b = −[y_a]×,  ∂m/∂y_a = [y_b]×
        jb = -_cross_matrices(ya) * k
        ja = _cross_matrices(yb) * k
        jw = _cross(yb, ya) / (self.rate * self.length)
        return self._pattern.matrix(np.concatenate([fv, jb.ravel(), ja.ravel(), jw.ravel()]))

    def describe_row(self, i):
        h, k = divmod(i, 6)
        what = "rotation (Eq. 6)" if k < 3 else "translation (Eq. 8)"
        return f"hole {h} closure, {what} component {'xyz'[k % 3]}"


# ----------------------------------------------------------- Eq. 9/10, flat states
def _plane_frame(X):
    """Orthonormal rows (e1, e2, n) of the best-fit plane of the points X (n = normal)."""
    c = X - X.mean(axis=0)
    # only the 3 × 3 right factor is needed: never build the V × V left factor
    _, _, vt = np.linalg.svd(c, full_matrices=len(c) < 3)
    R = vt.copy()
    if np.linalg.det(R) < 0:
        R[1] *= -1
    # prefer the xy plane's own axes when the points lie in it
    if abs(abs(R[2, 2]) - 1.0) < tol.ROTATION_UNIT_ABS:
        R = np.eye(3)
    return R


class FlatSecondOrder(Constraint):
    """Paper Eq. 10 for a planar (flat) pattern: per interior vertex 3 rows

        e1·Δf_v,  e2·Δf_v,  n·A_v,  A_v = Σ_i Σ_{j<i} d_j × d_i,  d_i = w_i (x_i − x_v),

    where (e1, e2, n) is a fixed orthonormal frame of the pattern's plane (the xy plane for a
    pattern drawn there) and the d_i are taken counter-clockwise around v (the order of
    :attr:`Surface.vertex_fans`). In the flat state the vectors d_i = L_i Δρ_i of Eq. 5 lie in the
    plane, so Eq. 5 has only its two in-plane rows and Eq. 9 (twice the signed area of the
    reciprocal cell, the polygon with sides d_0, d_1, …) only its normal row; Eq. 10, their sum,
    therefore amounts to the in-plane rows of Eq. 11 plus the normal row of Eq. 9. Area rows are
    divided by ``rate²``, force rows by ``rate``. Once Σ d_i = 0 the area does not depend on
    which crease starts the fan.

    Gradient of A with respect to d_k (in frame coordinates): with prefix P_k = Σ_{j<k} d_j
    and suffix S_k = Σ_{i>k} d_i, ∂A/∂d_k = ((S_k − P_k)_2, −(S_k − P_k)_1, 0).
    """

    name = "flat second order"

    def __init__(self, surface, rate=1.0, frame=None):
        super().__init__(surface)
        self.rate = float(rate)
        X0 = surface.vertices
        self.frame = _plane_frame(X0) if frame is None else np.asarray(frame, dtype=float)
        self.vertices = np.asarray(surface.interior_vertices, dtype=np.int64)
        fans = surface.vertex_fans
        H = surface.halfedges
        fpos = foldline_position(surface)
        seg, vv, oo, ee = [], [], [], []
        for s, v in enumerate(self.vertices):
            fan = fans[v]
            seg.append(np.full(len(fan), s, dtype=np.int64))
            vv.append(np.full(len(fan), v, dtype=np.int64))
            oo.append(H[fan, 1])
            ee.append(fpos[surface.halfedge_edge[fan]])
        cat = (lambda L: np.concatenate(L) if L else np.zeros(0, dtype=np.int64))
        self.seg, self.v, self.o, self.e = cat(seg), cat(vv), cat(oo), cat(ee)
        if (self.e < 0).any():
            raise InvalidSurfaceError("an interior vertex has a boundary edge")
        nv = len(self.vertices)
        counts = np.bincount(self.seg, minlength=nv)
        self.start = np.concatenate([[0], np.cumsum(counts)])
        self.n_rows = 3 * nv
        self.S = _aggregator(self.seg, nv)
        n = len(self.e)
        # entries: for each fan entry, 3 rows × (x_o 3 + x_v 3 + w 1)
        rows = 3 * self.seg[:, None] + np.arange(3)[None, :]          # (n, 3)
        R3 = np.repeat(rows[:, :, None], 3, axis=2)                     # (n, 3, 3)
        co = np.repeat((3 * self.o[:, None] + np.arange(3))[:, None, :], 3, axis=1)
        cv = np.repeat((3 * self.v[:, None] + np.arange(3))[:, None, :], 3, axis=1)
        cw = np.repeat((3 * self.n_vertices + self.e)[:, None], 3, axis=1)
        self._pattern = SparsePattern(
            np.concatenate([R3.ravel(), R3.ravel(), rows.ravel()]),
            np.concatenate([co.ravel(), cv.ravel(), cw.ravel()]),
            (self.n_rows, self.n_vars))
        self._n = n

    def _parts(self, z):
        X, W = _split(z, self.n_vertices)
        diff = _rows(X, self.o) - _rows(X, self.v)   # (n, 3) world
        d = (W[self.e, None] * diff) @ self.frame.T  # frame coords
        C0 = np.vstack([np.zeros((1, 3)), np.cumsum(d, axis=0)])
        st = self.start[self.seg]
        en = self.start[self.seg + 1]
        P = C0[np.arange(len(d))] - C0[st]
        T = C0[en] - C0[st]
        Sfx = T - P - d
        return X, W, diff, d, P, Sfx

    def signed_areas(self, z):
        """(V_in,) A_v·n of Eq. 9 (twice the reciprocal cells' signed areas), unscaled."""
        _, _, _, d, P, _ = self._parts(z)
        cz = P[:, 0] * d[:, 1] - P[:, 1] * d[:, 0]
        return self.S @ cz

    def residual(self, z):
        _, _, _, d, P, _ = self._parts(z)
        F = self.S @ d
        cz = P[:, 0] * d[:, 1] - P[:, 1] * d[:, 0]
        A = self.S @ cz
        return np.column_stack([F[:, 0] / self.rate, F[:, 1] / self.rate,
                                A / self.rate ** 2]).ravel()

    def jacobian(self, z):
        X, W, diff, d, P, Sfx = self._parts(z)
        R = self.frame
        n = len(d)
        D = Sfx - P
        g = np.column_stack([D[:, 1], -D[:, 0], np.zeros(n)])          # ∂A/∂d' (frame)
        G = np.empty((n, 3, 3))                                          # ∂row/∂d (world)
        G[:, 0, :] = R[0] / self.rate
        G[:, 1, :] = R[1] / self.rate
        G[:, 2, :] = (g @ R) / self.rate ** 2
        w = W[self.e][:, None, None]
        jx_o = G * w
        jx_v = -G * w
        jw = np.einsum("nij,nj->ni", G, diff)
        return self._pattern.matrix(np.concatenate([jx_o.ravel(), jx_v.ravel(), jw.ravel()]))

    def w_degrees(self):
        """Per vertex: the two force rows are linear in W, the area row quadratic."""
        return np.tile(np.array([1, 1, 2], dtype=np.int64), self.n_rows // 3)

    def describe_row(self, i):
        what = ("in-plane equilibrium e1", "in-plane equilibrium e2", "zero signed area (Eq. 9)")
        return f"flat condition (Eq. 10) at vertex {int(self.vertices[i // 3])}: {what[i % 3]}"


# -------------------------------------------------------------------- Eq. 12 margin
def assignment_signs(surface, unassigned="free"):
    """(E_in,) required sign of w per foldline: +1 valley, −1 mountain, 0 unconstrained.

    ``unassigned="abs"`` marks other foldlines with NaN: they get |w| ≥ α instead.
    """
    a = surface.assignment[surface.foldlines]
    s = np.zeros(len(a))
    s[a == "V"] = 1.0
    s[a == "M"] = -1.0
    if unassigned == "abs":
        s[(a != "V") & (a != "M")] = np.nan
    elif unassigned != "free":
        raise DesignError(f"unassigned must be 'free' or 'abs', got {unassigned!r}")
    return s


class Margin(Constraint):
    """Paper Eq. 12 as a penalty: r_e = max(0, α − s_e w_e) / α, s_e = +1 valley, −1 mountain.

    Foldlines with ``s_e = 0`` are unconstrained (no row); ``s_e = NaN`` asks for |w_e| ≥ α
    (r_e = max(0, α − |w_e|)/α). α = ``rate / length`` is proportional to the inverse model
    scale, so α·ℓ_e (the fold-rate margin) is the same for any model size. Dividing by α makes
    the row dimensionless: it is the relative shortfall of the fold rate.
    """

    name = "margin"

    def __init__(self, surface, signs, alpha):
        super().__init__(surface)
        signs = np.asarray(signs, dtype=float)
        self.edges = np.flatnonzero(signs != 0)   # NaN != 0 is True
        self.signs = signs[self.edges]
        self.alpha = float(alpha)
        self.n_rows = len(self.edges)
        self._pattern = SparsePattern(np.arange(self.n_rows),
                                      3 * self.n_vertices + self.edges, (self.n_rows, self.n_vars))

    def _sw(self, W):
        w = W[self.edges]
        s = np.where(np.isnan(self.signs), np.where(w >= 0, 1.0, -1.0), self.signs)
        return s, s * w

    def residual(self, z):
        _, W = _split(z, self.n_vertices)
        _, sw = self._sw(W)
        return np.maximum(0.0, self.alpha - sw) / self.alpha

    def jacobian(self, z):
        _, W = _split(z, self.n_vertices)
        s, sw = self._sw(W)
        return self._pattern.matrix(np.where(sw < self.alpha, -s / self.alpha, 0.0))

    def describe_row(self, i):
        return f"margin (Eq. 12) of foldline {int(self.edges[i])}"


# ------------------------------------------------------------ optional G constraints
class Planarity(Constraint):
    """Panel planarity: for each panel with k ≥ 4 vertices, k − 3 signed tetrahedron volumes

        det(x_b − x_a, x_c − x_a, x_i − x_a) / ℓ_ref³

    with a well-spread reference triangle (a, b, c) = corners (0, ⌊k/3⌋, ⌊2k/3⌋) of the panel and
    i every other corner. Zero iff the panel is planar (for a non-degenerate reference
    triangle). ∂/∂x_b = (c−a)×(i−a), ∂/∂x_c = (i−a)×(b−a), ∂/∂x_i = (b−a)×(c−a),
    ∂/∂x_a = −(sum of the three).
    """

    name = "planarity"
    W_DEGREE = 0

    def __init__(self, surface, length=1.0, panels=None):
        super().__init__(surface)
        self.length = float(length)
        A, B, C, I, P = [], [], [], [], []
        ids = range(surface.n_panels) if panels is None else panels
        for f in ids:
            p = surface.panels[f]
            k = len(p)
            if k < 4:
                continue
            ia, ib, ic = 0, k // 3, (2 * k) // 3
            for i in range(k):
                if i in (ia, ib, ic):
                    continue
                A.append(p[ia]); B.append(p[ib]); C.append(p[ic]); I.append(p[i]); P.append(f)
        self.a, self.b, self.c, self.i = (np.asarray(t, dtype=np.int64) for t in (A, B, C, I))
        self.panel_of_row = np.asarray(P, dtype=np.int64)
        self.n_rows = len(self.a)
        rows = np.repeat(np.arange(self.n_rows)[:, None], 3, axis=1)
        cols = [3 * idx[:, None] + np.arange(3)[None, :] for idx in (self.a, self.b, self.c, self.i)]
        self._pattern = SparsePattern(np.concatenate([rows.ravel()] * 4),
                                      np.concatenate([c.ravel() for c in cols]),
                                      (self.n_rows, self.n_vars))

    def residual(self, z):
        X, _ = _split(z, self.n_vertices)
        xa = _rows(X, self.a)
        u, v, t = _rows(X, self.b) - xa, _rows(X, self.c) - xa, _rows(X, self.i) - xa
        return np.einsum("ij,ij->i", u, _cross(v, t)) / self.length ** 3

    def jacobian(self, z):
        X, _ = _split(z, self.n_vertices)
        xa = _rows(X, self.a)
        u, v, t = _rows(X, self.b) - xa, _rows(X, self.c) - xa, _rows(X, self.i) - xa
        gb = _cross(v, t)
        gc = _cross(t, u)
        gi = _cross(u, v)
        ga = -(gb + gc + gi)
        s = 1.0 / self.length ** 3
        return self._pattern.matrix(np.concatenate([ga.ravel(), gb.ravel(), gc.ravel(),
                                                    gi.ravel()]) * s)

    def describe_row(self, i):
        return f"planarity of panel {int(self.panel_of_row[i])}"


class _CornerAngles:
    """Sector angles θ at chosen corners (half-edges) and their gradients."""

    def __init__(self, surface, corners):
        H = surface.halfedges
        prev = surface.halfedge_prev
        corners = np.asarray(corners, dtype=np.int64)
        self.v = H[corners, 0]
        self.p = H[corners, 1]
        self.q = H[prev[corners], 0]

    def angles(self, X):
        a = _rows(X, self.p) - _rows(X, self.v)
        b = _rows(X, self.q) - _rows(X, self.v)
        c = _cross(a, b)
        cn = np.sqrt(np.einsum("ij,ij->i", c, c))
        dt = np.einsum("ij,ij->i", a, b)
        return np.arctan2(cn, dt), a, b, cn, dt

    def gradients(self, X):
        th, a, b, cn, dt = self.angles(X)
        cn = np.where(cn > 0, cn, np.finfo(float).tiny)
        ga = -(b - (dt / np.einsum("ij,ij->i", a, a))[:, None] * a) / cn[:, None]
        gb = -(a - (dt / np.einsum("ij,ij->i", b, b))[:, None] * b) / cn[:, None]
        return th, ga, gb


class _AngleSums(Constraint):
    """Σ_corners c_i θ_i − target per vertex (developability / Kawasaki). Convex corners
    (θ < π) are assumed: θ = atan2(|a × b|, a·b)."""

    W_DEGREE = 0

    def __init__(self, surface, vertices, coefficient_fn, target):
        super().__init__(surface)
        self.vertices = np.asarray(vertices, dtype=np.int64)
        fans = surface.vertex_fans
        corners, coef, rows = [], [], []
        for r, v in enumerate(self.vertices):
            fan = fans[v]
            corners.append(fan)
            coef.append(coefficient_fn(len(fan)))
            rows.append(np.full(len(fan), r, dtype=np.int64))
        cat = (lambda L, dt: np.concatenate(L).astype(dt) if L else np.zeros(0, dtype=dt))
        self.corners = cat(corners, np.int64)
        self.coef = cat(coef, float)
        self.rowof = cat(rows, np.int64)
        self.target = float(target)
        self._ang = _CornerAngles(surface, self.corners)
        self.n_rows = len(self.vertices)
        self.S = _aggregator(self.rowof, self.n_rows)
        rr = np.repeat(self.rowof[:, None], 3, axis=1).ravel()
        cols = [3 * idx[:, None] + np.arange(3)[None, :]
                for idx in (self._ang.p, self._ang.q, self._ang.v)]
        self._pattern = SparsePattern(np.concatenate([rr] * 3),
                                      np.concatenate([c.ravel() for c in cols]),
                                      (self.n_rows, self.n_vars))

    def residual(self, z):
        X, _ = _split(z, self.n_vertices)
        th = self._ang.angles(X)[0]
        return self.S @ (self.coef * th) - self.target

    def jacobian(self, z):
        X, _ = _split(z, self.n_vertices)
        _, ga, gb = self._ang.gradients(X)
        c = self.coef[:, None]
        return self._pattern.matrix(np.concatenate([(c * ga).ravel(), (c * gb).ravel(),
                                                    (-c * (ga + gb)).ravel()]))


class Developability(_AngleSums):
    """Σ sector angles − 2π = 0 at the chosen (interior) vertices."""

    name = "developability"

    def __init__(self, surface, vertices=None):
        if vertices is None:
            vertices = surface.interior_vertices
        super().__init__(surface, vertices, lambda n: np.ones(n), 2 * np.pi)

    def describe_row(self, i):
        return f"developability at vertex {int(self.vertices[i])}"


class FlatFoldability(_AngleSums):
    """Kawasaki: alternating sum of sector angles Σ (−1)^i θ_i = 0 at chosen even-degree
    interior vertices (odd-degree vertices are skipped)."""

    name = "flat-foldability"

    def __init__(self, surface, vertices=None):
        if vertices is None:
            vertices = surface.interior_vertices
        fans = surface.vertex_fans
        vertices = [int(v) for v in vertices if len(fans[v]) % 2 == 0 and len(fans[v]) > 0]
        super().__init__(surface, vertices,
                         lambda n: np.where(np.arange(n) % 2 == 0, 1.0, -1.0), 0.0)

    def describe_row(self, i):
        return f"flat-foldability (Kawasaki) at vertex {int(self.vertices[i])}"


class FixedCoordinates(Constraint):
    """Pin coordinates: (x_v[k] − target) / ℓ_ref = 0 for chosen (vertex, axis) pairs.

    ``fixed`` maps vertex → target (3,) (all three axes) or → dict {axis: value}.
    """

    name = "fixed"
    W_DEGREE = 0

    def __init__(self, surface, fixed, length=1.0):
        super().__init__(surface)
        self.length = float(length)
        vs, ks, ts = [], [], []
        for v, tgt in dict(fixed).items():
            if isinstance(tgt, dict):
                items = tgt.items()
            else:
                items = enumerate(np.asarray(tgt, dtype=float).reshape(3))
            for k, t in items:
                vs.append(int(v)); ks.append(int(k)); ts.append(float(t))
        self.v = np.asarray(vs, dtype=np.int64)
        self.k = np.asarray(ks, dtype=np.int64)
        self.targets = np.asarray(ts, dtype=float)
        self.n_rows = len(self.v)
        self._cols = 3 * self.v + self.k
        self._pattern = SparsePattern(np.arange(self.n_rows), self._cols,
                                      (self.n_rows, self.n_vars))

    def residual(self, z):
        z = np.asarray(z, dtype=float)
        return (z[self._cols] - self.targets) / self.length

    def jacobian(self, z):
        return self._pattern.matrix(np.full(self.n_rows, 1.0 / self.length))

    def describe_row(self, i):
        return f"fixed coordinate {'xyz'[self.k[i]]} of vertex {int(self.v[i])}"


class ScaleFix(Constraint):
    """Scale fixing (docs/method.md §14.6): mean edge length / ℓ_ref − 1 = 0 (one row).

    Eq. 11 is homogeneous in X; without this the optimiser may shrink the model."""

    name = "scale"
    W_DEGREE = 0

    def __init__(self, surface, length=1.0):
        super().__init__(surface)
        self.length = float(length)
        self.edges = np.asarray(surface.edges, dtype=np.int64)
        self.n_rows = 1
        m = len(self.edges)
        cu = 3 * self.edges[:, 0:1] + np.arange(3)
        cv = 3 * self.edges[:, 1:2] + np.arange(3)
        self._pattern = SparsePattern(np.zeros(6 * m, dtype=np.int64),
                                      np.concatenate([cu.ravel(), cv.ravel()]),
                                      (1, self.n_vars))

    def residual(self, z):
        X, _ = _split(z, self.n_vertices)
        d = _rows(X, self.edges[:, 1]) - _rows(X, self.edges[:, 0])
        L = np.sqrt(np.einsum("ij,ij->i", d, d))
        return np.array([L.mean() / self.length - 1.0])

    def jacobian(self, z):
        X, _ = _split(z, self.n_vertices)
        d = _rows(X, self.edges[:, 1]) - _rows(X, self.edges[:, 0])
        L = np.sqrt(np.einsum("ij,ij->i", d, d))
        u = d / np.where(L > 0, L, 1.0)[:, None] / (len(L) * self.length)
        return self._pattern.matrix(np.concatenate([(-u).ravel(), u.ravel()]))

    def describe_row(self, i):
        return "scale (mean edge length)"


class KeepInPlane(Constraint):
    """Keep every (used) vertex in the fixed plane through ``origin`` with normal ``normal``:
    n·(x_v − origin)/ℓ_ref = 0 (used with :class:`FlatSecondOrder`)."""

    name = "keep flat"
    W_DEGREE = 0

    def __init__(self, surface, normal, origin, length=1.0):
        super().__init__(surface)
        self.normal = np.asarray(normal, dtype=float).reshape(3)
        self.normal = self.normal / np.linalg.norm(self.normal)
        self.origin = np.asarray(origin, dtype=float).reshape(3)
        self.length = float(length)
        self.vertices = np.flatnonzero(surface.used_vertices)
        self.n_rows = len(self.vertices)
        rows = np.repeat(np.arange(self.n_rows)[:, None], 3, axis=1)
        cols = 3 * self.vertices[:, None] + np.arange(3)
        self._pattern = SparsePattern(rows.ravel(), cols.ravel(), (self.n_rows, self.n_vars))

    def residual(self, z):
        X, _ = _split(z, self.n_vertices)
        return (_rows(X, self.vertices) - self.origin) @ self.normal / self.length

    def jacobian(self, z):
        return self._pattern.matrix(np.tile(self.normal / self.length, self.n_rows))

    def describe_row(self, i):
        return f"keep vertex {int(self.vertices[i])} in the pattern's plane"


class Closeness(Constraint):
    """Soft term for step 2: sqrt(weight_v)·(x_v − x_v⁰)/ℓ_ref for all vertices (3V rows).

    ``weight`` is a scalar or a (V,) array of per-vertex weights (e.g. 0 for vertices that
    may move freely, larger for ones to keep)."""

    name = "closeness"
    W_DEGREE = 0

    def __init__(self, surface, X0, weight=1.0, length=1.0):
        super().__init__(surface)
        self.X0 = np.asarray(X0, dtype=float).reshape(-1)
        w = np.broadcast_to(np.asarray(weight, dtype=float), (self.n_vertices,))
        if (w < 0).any():
            raise DesignError("closeness weights must be ≥ 0")
        self.weight = np.repeat(w, 3)
        self.length = float(length)
        self.n_rows = 3 * self.n_vertices
        self._pattern = SparsePattern(np.arange(self.n_rows), np.arange(self.n_rows),
                                      (self.n_rows, self.n_vars))

    def residual(self, z):
        z = np.asarray(z, dtype=float)
        return np.sqrt(self.weight) * (z[:self.n_rows] - self.X0) / self.length

    def jacobian(self, z):
        return self._pattern.matrix(np.sqrt(self.weight) / self.length)


def stack(constraints, z):
    """Concatenated residuals and vertically stacked Jacobians of ``constraints`` at ``z``."""
    if not constraints:
        return np.zeros(0), None
    r = np.concatenate([c.residual(z) for c in constraints])
    J = sp.vstack([c.jacobian(z) for c in constraints], format="csr")
    return r, J
