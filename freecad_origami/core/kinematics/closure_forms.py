"""The second-order closure forms kept factored: Q_k(c) = Σ_r L[k, r] (N_r c)ᵀ A_r (N_r c).

Each closure row r of the compatibility matrix (3 per interior vertex, 6 per hole, in C's row
order) has a second-order term that is a small quadratic form A_r on the fold rates of its own
foldlines (the fan of a vertex, the chain of a hole: Tachi, Eq. 2 expanded to second order;
Eq. 9 at a flat vertex). On the first-order mode coordinates c (ρ̇ = N c) the forms of the
analysis are linear combinations of these rows — the normal of each flat vertex, the
directions orthogonal to a hole's twists, the self-stresses ω (the stress test ωᵀ q(N c)) —
so a form is a row of a coefficient matrix L over the closure rows.

:class:`ClosureForms` keeps that factorisation: the residual q(c) and its Jacobian cost
O(Σ deg² + deg·m) per row and one product with L, where the dense (forms × m × m) array
costs forms × m² memory and work on every evaluation. :meth:`ClosureForms.dense` builds the
dense array when it is wanted (in chunks, one triangle, without the rows × m × m array of
every row's form).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["ClosureForms", "closure_row_groups"]

#: :meth:`ClosureForms.dense` builds the rows' forms this many entries at a time (16 MB)
DENSE_CHUNK_ENTRIES = 2_000_000
#: forms with at most this many entries in all (8 MB) are evaluated dense: one product with
#: a small array is cheaper than the batched rows (:meth:`ClosureForms.evaluator`)
DENSE_EVAL_ENTRIES = 1_000_000


def closure_row_groups(vertex_groups, hole_forms, n_vertices):
    """The closure rows as batches: a list of (row numbers (k·a,), foldline positions (k, d),
    forms A (k, a, d, d)) with a = 3 for vertex groups of one degree d and a = 6 for a hole.

    ``vertex_groups`` is a list of (positions into interior_vertices (k,), foldline
    positions (k, d), A (k, 3, d, d)); ``hole_forms`` the (positions, A (6, n, n), twists)
    of :func:`~freecad_origami.core.kinematics.hole_second_order_forms`."""
    groups = []
    for rows, ks, A in vertex_groups:
        r = (3 * np.asarray(rows, dtype=np.int64)[:, None] + np.arange(3)).ravel()
        groups.append((r, np.asarray(ks, dtype=np.int64), np.asarray(A, float)))
    nv = 3 * n_vertices
    for hi, (ks, A, _xi) in enumerate(hole_forms):
        if len(ks):
            groups.append((nv + 6 * hi + np.arange(6), np.asarray(ks, dtype=np.int64)[None],
                           np.asarray(A, float)[None]))
    return groups


class ClosureForms:
    """Quadratic forms on the mode coordinates, factored through the closure rows.

    ``groups`` from :func:`closure_row_groups`, ``N`` (E_in, m) the mode basis, ``parts`` a
    list of coefficient matrices (forms, rows) over the closure rows, dense or sparse; the
    forms are the parts' rows in order. ``len``, ``shape`` and :meth:`dense` as for the dense
    (forms, m, m) array; :meth:`residual` gives q(c) = (cᵀ Q_k c)_k and (Q_k c)_k."""

    def __init__(self, groups, N, parts, n_rows):
        self.N = np.asarray(N, float)
        self.m = self.N.shape[1]
        self.n_rows = int(n_rows)
        self.parts = [p for p in parts if p.shape[0]]
        self._groups = [(r, ks, A, self.N[ks]) for r, ks, A in groups]
        self._dense = None                  # kept by evaluator() when small

    # ------------------------------------------------------------ the array's shape
    def __len__(self):
        return int(sum(p.shape[0] for p in self.parts))

    @property
    def shape(self):
        return (len(self), self.m, self.m)

    def stack(self, other):
        """The forms of ``self`` followed by those of ``other`` (same rows and modes)."""
        out = ClosureForms([], self.N, self.parts + other.parts, self.n_rows)
        out._groups = self._groups
        return out

    # ------------------------------------------------------------ evaluation
    def _rows(self, c):
        """b_r = u_rᵀ A_r u_r and g_r = (A_r u_r)ᵀ N_r (half the gradient), u = N c."""
        u = self.N @ c
        b = np.zeros(self.n_rows)
        g = np.zeros((self.n_rows, self.m))
        for r, ks, A, NK in self._groups:
            uk = u[ks]                                        # (k, d)
            Au = np.einsum("kaij,kj->kai", A, uk)             # (k, a, d)
            b[r] = np.einsum("kai,ki->ka", Au, uk).ravel()
            g[r] = np.matmul(Au, NK).reshape(-1, self.m)      # (k, a, m)
        return b, g

    def residual(self, c):
        """q (forms,) with q_k = cᵀ Q_k c, and Q c (forms, m) (half the Jacobian)."""
        b, g = self._rows(np.asarray(c, float))
        if not self.parts:
            return np.zeros(0), np.zeros((0, self.m))
        q = np.concatenate([np.asarray(p @ b).ravel() for p in self.parts])
        Qc = np.concatenate([np.asarray(p @ g) for p in self.parts])
        return q, Qc

    def evaluator(self):
        """c ↦ (q, Q c) as :meth:`residual`; through the dense array (built once, kept) when
        it is small (DENSE_EVAL_ENTRIES), factored otherwise."""
        if len(self) * self.m * self.m > DENSE_EVAL_ENTRIES:
            return self.residual
        if self._dense is None:
            self._dense = self.dense()
        nq, m = len(self), self.m
        Qf = self._dense.reshape(nq * m, m)

        def resid(c):
            Qc = (Qf @ c).reshape(nq, m)
            return Qc @ c, Qc
        return resid

    # ------------------------------------------------------------ the dense array
    def dense(self, chunk_entries=DENSE_CHUNK_ENTRIES):
        """The (forms, m, m) array, symmetric: the upper triangle of each closure row's form
        N_rᵀ A_r N_r, a chunk of rows at a time, times the coefficients (one matrix product
        per chunk), then mirrored."""
        m, nq = self.m, len(self)
        iu = np.triu_indices(m)
        half = np.zeros((nq, len(iu[0])))
        cols = [p.tocsc() if sp.issparse(p) else p for p in self.parts]
        step_rows = max(1, int(chunk_entries // max(len(iu[0]), 1)))
        for r, ks, A, NK in self._groups:
            k, a = A.shape[0], A.shape[1]
            step = max(1, step_rows // a)
            for s in range(0, k, step):
                NKs = NK[s:s + step]
                Bs = np.matmul(np.swapaxes(NKs, 1, 2)[:, None],
                               np.matmul(A[s:s + step], NKs[:, None]))   # (kc, a, m, m)
                Bh = Bs.reshape(-1, m, m)[:, iu[0], iu[1]]
                rs = r[a * s:a * (s + len(NKs))]
                i0 = 0
                for p in cols:
                    i1 = i0 + p.shape[0]
                    half[i0:i1] += p[:, rs] @ Bh
                    i0 = i1
        out = np.empty((nq, m, m))
        out[:, iu[0], iu[1]] = half
        out[:, iu[1], iu[0]] = half
        return out

    def max_abs_exceeds(self, level):
        """Whether the largest |entry| of the dense forms exceeds ``level`` (as
        ``np.max(np.abs(dense)) > level``) without building them when bounds decide: the
        largest |diagonal entry| bounds it from below, Σ_r |L_kr| ‖A_r‖₂ ‖N_r‖²_F from above."""
        if len(self) == 0:
            return False
        m = self.m
        bd = np.zeros((self.n_rows, m))     # diagonal entries of each row's form
        bound = np.zeros(self.n_rows)
        for r, ks, A, NK in self._groups:
            bd[r] = np.einsum("kdi,kade,kei->kai", NK, A, NK).reshape(-1, m)
            nA = np.linalg.norm(A, ord=2, axis=(2, 3))                     # (k, a)
            bound[r] = (nA * np.sum(NK * NK, axis=(1, 2))[:, None]).ravel()
        low = max(float(np.max(np.abs(np.asarray(p @ bd)))) for p in self.parts)
        if low > level:
            return True
        up = max(float(np.max(abs(p) @ bound)) for p in self.parts)
        if up <= level:
            return False
        d = self.dense()
        return bool(max(float(d.max()), -float(d.min())) > level)
