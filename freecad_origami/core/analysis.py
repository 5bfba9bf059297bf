"""Classification of a surface's flexibility in the hinge formulation: rigid, infinitesimally
flexible (shaky) or finitely flexible (a mechanism).

Hinge formulation (the origami itself, not a bar-joint surrogate): the unknowns are the
fold-angle rates ρ̇_e of the foldlines, the constraints

* for each interior vertex v: Σ_e ρ̇_e t_e = 0 over its foldlines, t_e the unit direction of
  foldline e away from v (paper Eq. 6; 3 rows), and
* for each hole the screw closure Σ ρ̇_e [t_e ; (x_w − c) × t_e] = 0 over the foldlines e
  incident to the hole's vertices w, t_e pointing away from w (method-notes §2; 6 rows:
  forces and moments of the hole acting as a rigid body, paper Eq. 8),

i.e. a sparse (3 V_in + 6 holes) × E_in compatibility matrix C (:func:`compatibility_matrix`).
first-order modes = E_in − rank C, self-stresses = rows − rank C (minus the rows that vanish
identically at flat vertices, reported as ``degenerate_rows``). Sign convention: across
foldline (u, v) the panel f left of u→v turns relative to the right one g with angular
velocity ω_f − ω_g = ρ̇ (x_v − x_u)/ℓ, ρ̇ > 0 folding towards valley (FOLD sign).

Second order (:func:`vertex_second_order_forms`): along ρ(t) = tρ̇ + ½t²ρ̈ a fan closes to
second order iff Σ ρ̈_i t_i + Σ_{i<j} ρ̇_i ρ̇_j t_i × t_j = 0; a first-order mode extends to
second order iff ωᵀ q(ρ̇) = 0 for every self-stress ω (the stress test). At a *flat* vertex
the normal row of C vanishes and this condition is Eq. 9 (zero signed area). Flat states
(method-notes §3): only first-order modes satisfying Eq. 9 count — none left ⇒ 'rigid'
(a generic flat quad grid). The real solutions of these quadratic systems on the mode space
are found by multi-start Gauss–Newton (:func:`quadratic_cone_branches`); each solution is a
*branch* with its local dimension (``tangent_dim``) and its agreement with the M/V signs.

'finite' rests on evidence: a continuation in vertex coordinates with rigid panels
(:class:`~freecad_origami.core.folding.RigidPanelModel`, rank-truncated Gauss–Newton
corrector, :func:`continuation_test`; from singular states the folding simulator along the
chosen branch) that converges in a few iterations per step while an invariant changes in
proportion to the path length (method-notes §5). A first-order mode without such a motion,
or one failing the stress test, is 'infinitesimal'.

The work is bounded (:class:`Budget`): the second-order search has an iteration budget
from the problem's size and stops early when new starts find nothing new; an optional time
limit makes :func:`analyze` raise :class:`AnalysisGaveUp` naming the step. A panel off its
plane or a zero-length foldline is reported ('undetermined'), never classified.

Rank decisions use a tolerance chosen from the data precision (:func:`data_precision`) and
are moved to the clearest singular-value gap nearby; the report gives the singular values
around the cut and the gap ratio. Up to :data:`DENSE_MAX` foldlines use dense SVDs, larger
models a sparse shift-invert eigensolver (then the stress test of non-trivial
self-stresses is skipped, as the report's warnings say).

A bar-and-joint cross-check (:mod:`freecad_origami.core.rigidity`, independent code) is
reported alongside on non-flat states.
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..errors import OrigamiError, OrigamiWarning, SolverError
from .sparse_spd import SPDFactor, small_singular
from .. import tolerances as tol

__all__ = ["compatibility_matrix", "data_precision", "surface_precision", "Budget",
           "AnalysisGaveUp", "vertex_second_order_forms",
           "hole_second_order_forms", "locally_flat_vertices", "second_order_forms",
           "quadratic_cone_branches", "flat_branches", "singular_branches",
           "continuation_test", "analyze", "analyze_file_report", "AnalysisReport",
           "CLASSIFICATIONS", "DENSE_MAX"]

CLASSIFICATIONS = ("rigid", "infinitesimal", "finite", "undetermined")

#: matrices with at most this many columns are analysed with a dense SVD
DENSE_MAX = 4000


# ============================================================ the compatibility matrix
def _plane_frame(X):
    """(centre, e1, e2, n) of the best-fit plane of the points."""
    c = X.mean(axis=0)
    _, _, Vt = np.linalg.svd(X - c, full_matrices=len(X) < 3)   # only the 3 × 3 factor
    return c, Vt[0], Vt[1], Vt[2]


def _foldline_directions(surface, X):
    uv = surface.edges[surface.foldlines]
    t = X[uv[:, 1]] - X[uv[:, 0]]
    return uv, t / np.linalg.norm(t, axis=1, keepdims=True)


def compatibility_matrix(surface, X=None, *, flat=None, holes=True):
    """Sparse compatibility matrix of the hinge formulation (CSR) and a row description.

    Columns: the foldlines (``surface.foldlines`` order). Rows: 3 per interior vertex
    (Eq. 6), then 6 per hole (force, moment; moments about the model centre, divided by the
    model scale so every entry is dimensionless). When ``flat`` (default: ``surface.is_flat``)
    only the rows that do not vanish identically are kept: the 2 in-plane rows per vertex
    and, per hole, 2 in-plane force rows and the normal moment row.

    Returns
    -------
    C : scipy.sparse.csr_matrix
    rows : list of (kind, index) with kind 'vertex' or 'hole', one per row
    """
    X = surface.vertices if X is None else np.asarray(X, float)
    if flat is None:
        flat = bool(surface.is_flat)
    uv, t = _foldline_directions(surface, X)
    E_in = len(uv)
    iv = surface.interior_vertices
    s = surface.scale
    if flat:
        c0, e1, e2, n = _plane_frame(X[surface.used_vertices])
        P = np.column_stack([e1, e2])           # in-plane components
    else:
        c0 = X[surface.used_vertices].mean(axis=0)
        P = np.eye(3)
    d = P.shape[1]
    row_of = np.full(surface.n_vertices, -1, dtype=np.int64)
    row_of[iv] = np.arange(len(iv))
    R, Ccol, Val = [], [], []
    tp = t @ P                                   # (E_in, d)
    for end, sign in ((0, 1.0), (1, -1.0)):      # outward from u is +t, from v is −t
        r = row_of[uv[:, end]]
        m = r >= 0
        k = np.flatnonzero(m)
        for a in range(d):
            R.append(d * r[m] + a)
            Ccol.append(k)
            Val.append(sign * tp[m, a])
    rows = [("vertex", int(v)) for v in iv for _ in range(d)]
    nrow = d * len(iv)
    if holes:
        for hi, loop in enumerate(surface.holes):
            on = np.zeros(surface.n_vertices, dtype=bool)
            on[loop] = True
            blocks = []
            for end, sign in ((0, 1.0), (1, -1.0)):
                m = on[uv[:, end]]
                k = np.flatnonzero(m)
                tt = sign * t[m]
                mom = np.cross((X[uv[m, end]] - c0) / s, tt)
                blocks.append((k, tt, mom))
            if flat:
                nr = 3
                for k, tt, mom in blocks:
                    for a, vals in enumerate((tt @ e1, tt @ e2, mom @ n)):
                        R.append(np.full(len(k), nrow + a))
                        Ccol.append(k)
                        Val.append(vals)
            else:
                nr = 6
                for k, tt, mom in blocks:
                    for a in range(3):
                        R.append(np.full(len(k), nrow + a))
                        Ccol.append(k)
                        Val.append(tt[:, a])
                        R.append(np.full(len(k), nrow + 3 + a))
                        Ccol.append(k)
                        Val.append(mom[:, a])
            rows += [("hole", hi)] * nr
            nrow += nr
    if R:
        C = sp.coo_matrix((np.concatenate(Val), (np.concatenate(R), np.concatenate(Ccol))),
                          shape=(nrow, E_in)).tocsr()
    else:
        C = sp.csr_matrix((nrow, E_in))
    return C, rows


# ================================================================ rank decisions
def data_precision(X, scale=None, share=0.6):
    """Relative precision of the coordinates (half a unit in the last significant digit
    present, over the model scale): ~1e-7 for a file with 6–7 digits, ~1e-16 for computed
    data.

    The digits are those of most coordinates (at least ``share`` of them, up to 12
    significant digits): a drawing's vertices carry its digits, while the points where
    its lines cross are computed from them and carry all 16 — they are no more precise
    than the lines they come from."""
    X = np.asarray(X, float).ravel()
    X = X[X != 0]
    if scale is None:
        scale = float(np.max(np.abs(X))) if len(X) else 1.0
    if len(X) == 0:
        return float(tol.EPS)
    worst = 0.0
    e = np.floor(np.log10(np.abs(X)))
    for digits in range(1, 17):
        unit = 10.0 ** (e - digits + 1)
        m = X / unit
        ok = np.abs(m - np.round(m)) <= 1e-3
        if ok.all() or (digits <= 12 and ok.mean() >= share):
            # ≤ 3 significant digits: small integers / simple fractions, taken as exact
            worst = float(np.max(0.5 * unit[ok])) if digits > 3 else 0.0
            break
    else:
        worst = float(np.max(np.abs(X))) * tol.EPS
    return max(worst / scale, float(tol.EPS))


def surface_precision(surface):
    """:func:`data_precision` of a surface's used vertices, and not finer than what was done
    to them on reading: a snapped drawing (``--snap``) was moved by up to its
    ``max_displacement``, so it is no more precise than that."""
    X = surface.vertices[surface.used_vertices]
    prec = data_precision(X, surface.scale)
    snap = surface.metadata.get("svg:snap") if isinstance(surface.metadata, dict) else None
    if isinstance(snap, dict):
        try:
            moved = float(snap.get("max_displacement", 0.0))
        except (TypeError, ValueError):
            moved = 0.0
        if math.isfinite(moved) and moved > 0:
            prec = max(prec, moved / surface.scale)
    return float(prec)


def _auto_rank_tol(prec):
    """Relative rank tolerance from the data precision (≥ 1e-10, ~1e-6 for 6-digit files)."""
    return float(min(1e-4, max(1e-10, 30.0 * prec)))


def _rank_with_gap(s, rank_tol, window=6):
    """Rank of descending singular values ``s`` at ``rank_tol``·s_max, refined to the
    clearest gap within three decades of the cut. Returns (rank, gap_ratio, cut, around)."""
    s = np.asarray(s, float)
    if len(s) == 0 or s[0] == 0:
        return 0, math.inf, 0.0, []
    cut = rank_tol * s[0]
    r = int(np.sum(s > cut))
    # refine: the clearest gap s[k-1]/s[k] between consecutive singular values near the cut
    lo, hi = cut * 1e-3, cut * 1e3
    best_r, best = r, _ratio(s, r)
    for k in range(1, len(s)):
        if s[k] > 0 and (lo <= s[k] <= hi or lo <= s[k - 1] <= hi):
            g = s[k - 1] / s[k]
            if g > 10 * best:
                best_r, best = k, g
    r = best_r
    around = s[max(0, r - window):r + window].tolist()
    return r, _ratio(s, r), cut, around


def _ratio(s, r):
    if r == 0 or r >= len(s):
        return math.inf
    return float(s[r - 1] / s[r]) if s[r] > 0 else math.inf


def _svd(C):
    A = C.toarray() if sp.issparse(C) else np.asarray(C)
    if A.shape[1] > DENSE_MAX:
        raise OrigamiError(f"analysis: {A.shape[1]} foldlines exceed the dense limit "
                           f"{DENSE_MAX} of this version")
    if A.size == 0:
        return np.zeros(0), np.eye(A.shape[1])
    _, s, Vt = np.linalg.svd(A, full_matrices=A.shape[0] < A.shape[1])   # Vt is n × n either way
    return s, Vt


# ========================================================== second order (flat states)
def vertex_second_order_forms(surface, X=None):
    """Second-order terms of the vertex closures (Eq. 2 expanded to second order; paper
    Eq. 9 is its normal component at a flat vertex).

    Along ρ(t) = t ρ̇ + ½ t² ρ̈ the closure of the fan around an interior vertex holds to
    second order iff Σ_i ρ̈_i t_i + Σ_{i<j} ρ̇_i ρ̇_j (t_i × t_j) = 0 (i, j in fan order,
    t outward; on first-order modes the start of the fan does not matter). Returns a list,
    one per interior vertex, of (foldline positions (deg,), A (3, deg, deg)) with
    ρ̇ᵀ A[a] ρ̇ = (Σ_{i<j} ρ̇_i ρ̇_j t_i × t_j)_a. At a flat vertex the normal component is
    twice the signed area of the polygon of the vectors ρ̇_i t_i (Eq. 9).
    """
    pos = np.full(len(surface.edges), -1, dtype=np.int64)
    pos[surface.foldlines] = np.arange(len(surface.foldlines))
    he = surface.halfedge_edge
    out = [None] * len(surface.interior_vertices)
    for rows, fans, tv in _fans_by_degree(surface, X):
        n = fans.shape[1]
        cr = np.cross(tv[:, :, None, :], tv[:, None, :, :])          # (k, n, n, 3)
        upper = np.triu(np.ones((n, n)), 1)[None, :, :, None]
        A = 0.5 * (cr * upper + np.transpose(cr * upper, (0, 2, 1, 3)))
        A = np.transpose(A, (0, 3, 1, 2))                            # (k, 3, n, n)
        ks = pos[he[fans]]
        for j, r in enumerate(rows):
            out[r] = (ks[j], A[j].copy())
    return out


def _fans_by_degree(surface, X=None):
    """The interior vertices' fans grouped by degree: a list of (positions into
    ``interior_vertices`` (k,), fan corners (k, n), unit foldline directions (k, n, 3)),
    so per-vertex work can be batched."""
    X = surface.vertices if X is None else np.asarray(X, float)
    H = surface.halfedges
    groups = {}
    for i, v in enumerate(surface.interior_vertices):
        fan = surface.vertex_fans[v]
        rows, vs, fans = groups.setdefault(len(fan), ([], [], []))
        rows.append(i)
        vs.append(v)
        fans.append(fan)
    out = []
    for rows, vs, fans in groups.values():
        fans = np.asarray(fans, dtype=np.int64)
        tv = X[H[fans, 1]] - X[np.asarray(vs, dtype=np.int64)][:, None, :]
        tv /= np.linalg.norm(tv, axis=-1, keepdims=True)
        out.append((np.asarray(rows, dtype=np.int64), fans, tv))
    return out


def locally_flat_vertices(surface, X=None, rel=1e-9):
    """Interior vertices whose foldlines are coplanar (their normal closure row vanishes
    identically, method-notes §3), and the unit normals of those planes.

    Returns (positions into ``surface.interior_vertices``, normals (k, 3))."""
    idx, normals = [], []
    for rows, fans, tv in _fans_by_degree(surface, X):
        _, sv, Vt = np.linalg.svd(tv)
        flat = np.ones(len(rows), bool) if sv.shape[1] < 3 else \
            sv[:, 2] <= rel * np.maximum(sv[:, 0], 1e-300)
        nrm = Vt[:, -1]
        idx.append(rows[flat])
        normals.append(nrm[flat])
    if not idx:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 3))
    idx, normals = np.concatenate(idx), np.concatenate(normals)
    order = np.argsort(idx, kind="stable")
    return idx[order].astype(np.int64), normals[order].reshape(-1, 3)


def hole_second_order_forms(surface, X=None):
    """Second-order terms of the hole closures (method-notes §2 taken to second order).

    The panels around a hole form a closed chain: the fans of the hole's vertices, taken
    in reverse boundary order, each counter-clockwise. Crossing foldline e in the fan of
    hole vertex w is the unit twist ξ = (t, (x_w − c)/s × t), t pointing away from w (the
    columns of the hole rows of C). Along ρ(t) = tρ̇ + ½t²ρ̈ the chain closes to second
    order iff Σ ρ̈_i ξ_i + Σ_{i<j} ρ̇_i ρ̇_j [ξ_i, ξ_j] = 0 with the twist bracket
    [(a, u), (b, v)] = (a × b, a × v − b × u) (for pure rotations this is the vertex term).

    Returns one (foldline positions (n,), A (6, n, n), twists (n, 6)) per hole.
    """
    X = surface.vertices if X is None else np.asarray(X, float)
    c0 = X[surface.used_vertices].mean(axis=0)
    sc = surface.scale
    pos = np.full(len(surface.edges), -1, dtype=np.int64)
    pos[surface.foldlines] = np.arange(len(surface.foldlines))
    H = surface.halfedges
    he = surface.halfedge_edge
    out = []
    for loop in surface.holes:
        ks, xis = [], []
        for w in loop[::-1]:
            fan = surface.vertex_fans[int(w)]
            for h in fan[1:]:                     # corner 0 leaves along the boundary edge
                k = pos[he[h]]
                if k < 0:
                    continue
                t = X[H[h, 1]] - X[w]
                t /= np.linalg.norm(t)
                ks.append(int(k))
                xis.append(np.concatenate([t, np.cross((X[w] - c0) / sc, t)]))
        ks = np.asarray(ks, dtype=np.int64)
        xi = np.asarray(xis, float).reshape(-1, 6)
        n = len(ks)
        A = np.zeros((6, n, n))
        for i in range(n):
            for j in range(i + 1, n):
                a, u = xi[i, :3], xi[i, 3:]
                b, v = xi[j, :3], xi[j, 3:]
                br = 0.5 * np.concatenate([np.cross(a, b), np.cross(a, v) - np.cross(b, u)])
                A[:, i, j] = br
                A[:, j, i] = br
        out.append((ks, A, xi))
    return out


def second_order_forms(surface, modes, stresses=None, X=None, rel_flat=1e-9):
    """Quadratic forms on the first-order mode coordinates c (ρ̇ = N c).

    * ``trivial`` (k, m, m): the second-order term along every row of C that vanishes
      identically — the normal at each locally flat vertex (Eq. 9) and, per hole, the
      directions orthogonal to all its twists (3 of them when the surface is flat). A mode
      violating one of these is a spurious flat mode.
    * ``stress`` (s, m, m): ωᵀ q(N c) for each self-stress ω (left null vector of C, rows
      in C's order): the second-order stress test.
    """
    N = np.asarray(modes, float)
    m = N.shape[1]
    forms = vertex_second_order_forms(surface, X)
    hforms = hole_second_order_forms(surface, X) if surface.holes else []
    nv = 3 * len(forms)
    B = np.zeros((nv + 6 * len(hforms), m, m))
    for i, (ks, A) in enumerate(forms):
        Nv = N[ks]                               # (deg, m): two matrix products, O(deg m²)
        B[3 * i:3 * i + 3] = np.matmul(Nv.T[None], np.matmul(A, Nv[None]))
    triv = []
    flat_idx, normals = locally_flat_vertices(surface, X, rel_flat)
    for i, nrm in zip(flat_idx, normals):
        triv.append(np.tensordot(nrm, B[3 * i:3 * i + 3], axes=1))
    for hi, (ks, A, xi) in enumerate(hforms):
        r0 = nv + 6 * hi
        if len(ks):
            Nh = N[ks]
            B[r0:r0 + 6] = np.matmul(Nh.T[None], np.matmul(A, Nh[None]))
            _, sv, Vt = np.linalg.svd(xi, full_matrices=True)
            rank = int(np.sum(sv > rel_flat * max(float(sv[0]), 1e-300)))
            dirs = Vt[rank:]
        else:
            dirs = np.eye(6)
        for d in dirs:
            triv.append(np.tensordot(d, B[r0:r0 + 6], axes=1))
    trivial = np.asarray(triv, float).reshape(-1, m, m)
    if stresses is None or np.size(stresses) == 0:
        stress = np.zeros((0, m, m))
    else:
        Wt = np.asarray(stresses, float)[:len(B)]
        stress = np.tensordot(Wt, B, axes=(0, 0))          # BLAS, not a loop
    return trivial, stress


def _degenerate_hole_rows(surface, X=None, rel=1e-9):
    """Number of hole rows of C that vanish identically (6 − rank of each hole's twists)."""
    n = 0
    for ks, A, xi in hole_second_order_forms(surface, X) if surface.holes else []:
        if len(ks) == 0:
            n += 6
            continue
        sv = np.linalg.svd(xi, compute_uv=False)
        n += 6 - int(np.sum(sv > rel * max(float(sv[0]), 1e-300)))
    return n


class AnalysisGaveUp(SolverError):
    """The analysis stopped at a step because its time limit (``max_seconds``) ran out; the
    message names the step and what had been done."""

    def __init__(self, step, message):
        super().__init__(message)
        self.step = step


class Budget:
    """The work limits of one analysis.

    * ``max_seconds`` (wall clock, optional): checked between the units of work (each
      Gauss–Newton iteration of the second-order search, each continuation step); when it
      runs out :class:`AnalysisGaveUp` names the step and what was done.
    * a deterministic cap on the second-order search: Gauss–Newton iterations over all its
      starts, at most ``cone_flops`` floating-point operations worth (an iteration on q
      quadratic forms of an m-dimensional mode space costs ≈ 2 q m² + 4 q m min(q, m)),
      never fewer than ``min_cone_iterations``. The search stops early when starts stop
      finding new branches; what it used and why it stopped is reported.
    """

    def __init__(self, max_seconds=None, cone_flops=2e9, min_cone_iterations=60):
        if max_seconds is not None:
            max_seconds = float(max_seconds)
            if not (max_seconds >= 0 and math.isfinite(max_seconds)):
                raise OrigamiError(f"analysis: max_seconds must be a finite number ≥ 0, "
                                   f"got {max_seconds}")
        self.max_seconds = max_seconds
        self.cone_flops = float(cone_flops)
        self.min_cone_iterations = int(min_cone_iterations)
        self.t0 = time.perf_counter()
        self.searches = []          # one dict per second-order search

    def elapsed(self):
        return time.perf_counter() - self.t0

    def check(self, step, done=""):
        """Raise :class:`AnalysisGaveUp` if the time limit has run out."""
        if self.max_seconds is not None and self.elapsed() > self.max_seconds:
            raise AnalysisGaveUp(step, (
                f"analysis gave up at step '{step}' after {self.elapsed():.3g} s "
                f"(time limit {self.max_seconds:g} s)" + (f": {done}" if done else "")))

    def cone_iterations(self, n_forms, m):
        q = max(int(n_forms), 1)
        cost = 2.0 * q * m * m + 4.0 * q * m * min(q, m)
        return int(max(self.min_cone_iterations, self.cone_flops // max(cost, 1.0)))

    def to_dict(self):
        return {"max_seconds": self.max_seconds, "seconds": float(self.elapsed()),
                "cone_flops": self.cone_flops, "second_order_searches": list(self.searches)}


def _solve_quadratic_cone(Q, c0, iters=40, tol_q=1e-13, budget=None, step="second order"):
    """Levenberg–Marquardt for cᵀ Q_v c = 0 (all v), |c| = 1, from c0.

    Each step is the damped minimum-norm Gauss–Newton step in the tangent space of the
    sphere, from an SVD of the projected Jacobian: δ = −Σ_i s_i/(s_i² + μ²) v_i u_iᵀ q. The
    damping μ never falls below 1e-8·s_max, so a rank-deficient Jacobian (more unknowns
    than independent forms, the usual case) is never inverted where it is singular — the
    step does not depend on rounding. Returns (c, max|q|, iterations)."""
    Q = np.asarray(Q, float)
    nq, m = Q.shape[0], Q.shape[1]
    Qf = Q.reshape(nq * m, m)
    c = np.asarray(c0, float) / np.linalg.norm(c0)

    def resid(c):
        Qc = (Qf @ c).reshape(nq, m)
        return Qc @ c, Qc

    q, Qc = resid(c)
    f = float(q @ q)
    lam = 1e-3
    it = 0
    for it in range(1, iters + 1):
        if budget is not None:
            budget.check(step, "in the search for second-order folding directions")
        if np.max(np.abs(q)) < tol_q:
            it -= 1
            break
        Jq = 2.0 * Qc                          # ∂q/∂c (Q symmetric)
        Jt = Jq - np.outer(Jq @ c, c)          # projected onto the tangent of |c| = 1
        U, s, Vt = np.linalg.svd(Jt, full_matrices=False)
        if len(s) == 0 or s[0] <= 0:
            break
        Uq = U.T @ q
        improved = False
        for _k in range(8):
            mu = max(lam, 1e-8) * s[0]
            step_c = -(Vt.T @ (s / (s * s + mu * mu) * Uq))
            cn = c + step_c - c * float(c @ step_c)
            cn /= np.linalg.norm(cn)
            qn, Qcn = resid(cn)
            fn = float(qn @ qn)
            if fn < f:
                c, q, Qc, f = cn, qn, Qcn, fn
                lam = lam / 10
                improved = True
                break
            lam = min(lam * 10, 1e8)
        if not improved:
            break
    return c, (float(np.max(np.abs(q))) if len(q) else 0.0), it


def quadratic_cone_branches(Q, N, *, guide=None, n_starts=None, seed=0, rel=1e-9,
                            budget=None, step="second order", patience=6, initial=()):
    """Real solutions of cᵀ Q_i c = 0 (all i), |c| = 1 by multi-start Gauss–Newton: the
    second-order folding directions ρ̇ = N c. See :func:`flat_branches` for the output.

    The search is bounded: at most ``n_starts`` starts (default min(200, 24 + 4 m)) and at
    most :meth:`Budget.cone_iterations` Gauss–Newton iterations in all; it stops early when
    ``patience`` starts in a row find no new branch after one was found, or when it has
    found 4 points on a cone of dimension ≥ 2 (a family, not separate branches). The output's
    ``search`` says what was used and why it stopped."""
    N = np.asarray(N, float)
    E_in, m = N.shape
    out = {"first_order_modes_raw": int(m), "branches": [], "min_residual": None,
           "search": {"starts": 0, "iterations": 0, "stopped_because": "nothing to search"}}
    if m == 0:
        return out
    Q = np.asarray(Q, float).reshape(-1, m, m)
    qscale = float(np.max(np.abs(Q))) if Q.size else 0.0   # forms are O(1) when active
    g = None
    if guide is not None:
        g = np.asarray(guide, float).ravel()
        if not np.any(g != 0):
            g = None
    if len(Q) == 0 or qscale <= rel:
        # no second-order condition: every first-order direction is a second-order one
        c = N.T @ g if g is not None and np.linalg.norm(N.T @ g) > 0 else np.eye(m)[0]
        out["branches"].append(_branch(N, c / np.linalg.norm(c), 0.0, int(m), g))
        out["min_residual"] = 0.0
        out["search"]["stopped_because"] = "no active second-order condition"
        return out
    budget = Budget() if budget is None else budget
    max_it = budget.cone_iterations(len(Q), m)
    rng = np.random.default_rng(seed)
    if n_starts is None:
        n_starts = int(min(200, 24 + 4 * m))
    guided = None
    if g is not None:
        c0 = N.T @ g
        if np.linalg.norm(c0) > 0:
            guided = c0
    found = []
    best_res = math.inf
    used = 0
    starts = 0
    since_new = 0
    stopped = "all starts tried"
    first = [np.asarray(c, float) for c in initial if np.linalg.norm(c) > 0]
    if guided is not None:
        first.append(guided)
    total = n_starts + len(first)
    for i in range(total):
        if used >= max_it:
            stopped = f"iteration budget ({max_it}) spent"
            break
        c0 = first[i] if i < len(first) else rng.standard_normal(m)
        c, res, it = _solve_quadratic_cone(Q, c0, iters=min(40, max(1, max_it - used)),
                                           budget=budget, step=step)
        used += max(it, 1)
        starts += 1
        best_res = min(best_res, res)
        new = res <= rel and not any(abs(float(c @ c2)) > 1 - 1e-6 for c2, _, _ in found)
        if new:
            Jq = 2.0 * (Q.reshape(-1, m) @ c).reshape(len(Q), m)
            sv = np.linalg.svd(Jq, compute_uv=False)
            rk = int(np.sum(sv > max(1e-6, 0.1 * rel)))
            found.append((c, res, int(m - rk)))
            since_new = 0
        else:
            since_new += 1
        if found and since_new >= patience:
            stopped = f"{patience} starts in a row found no new branch"
            break
        if len(found) >= 4 and all(d >= 2 for _, _, d in found):
            stopped = "4 points found on a cone of dimension ≥ 2"
            break
    out["min_residual"] = float(best_res)
    out["search"] = {"starts": int(starts), "iterations": int(used),
                     "iteration_budget": int(max_it), "max_starts": int(total),
                     "stopped_because": stopped}
    budget.searches.append(dict(out["search"], step=step, forms=int(len(Q)), modes=int(m)))
    branches = [_branch(N, c, res, d, g) for c, res, d in found]
    branches.sort(key=lambda b: (-b["sign_agreement"], b["residual"]))
    out["branches"] = branches
    return out


def _branch(N, c, res, dim, g):
    rate = N @ c
    agree = 1.0
    if g is not None:
        m_ = g != 0
        if float(np.sign(rate[m_]) @ np.sign(g[m_])) < 0:
            rate = -rate
        tiny = np.abs(rate) <= 1e-9 * np.max(np.abs(rate))
        ok = (np.sign(rate) == np.sign(g)) | tiny
        agree = float(np.mean(ok[m_]))
    rate = rate / np.max(np.abs(rate))
    return {"rates": rate, "residual": float(res), "tangent_dim": int(dim),
            "sign_agreement": agree}


# ---------------------------------------------------------------- large (sparse) models
def _sparse_small_singular(C, rank_tol, k0=16):
    """Small singular values and right vectors of a sparse C (E_in > :data:`DENSE_MAX`).

    :func:`~freecad_origami.core.sparse_spd.small_singular` (shift-invert ``eigsh`` on CᵀC
    just below zero, Rayleigh–Ritz SVD of C·Q) for every singular value below 1e3× the cut.
    Returns (s_max, s ascending, V with matching columns).
    """
    from scipy.sparse.linalg import eigsh
    M = (C.T @ C).tocsc()
    try:  # σ_max only sets the relative cut: a loose estimate is enough
        lmax = float(eigsh(M, k=1, which="LA", tol=1e-4, maxiter=500,
                           return_eigenvectors=False)[0])
    except Exception:  # no convergence: Gershgorin bound
        lmax = float(abs(M).sum(axis=1).max())
    smax = math.sqrt(max(lmax, 0.0))
    cut = rank_tol * smax
    found = small_singular(C, k0=k0, s_stop=1e3 * cut, sigma=-1e-10 * max(lmax, 1e-300),
                           k_max=2000, AtA=M)
    if found is None:
        raise OrigamiError("sparse analysis: more than 2000 small singular values; the "
                           "null space is too large for this version")
    return (smax,) + found


def _cone_branches_local(surface, N, vertices, normals, *, guide=None, n_starts=12, seed=0,
                         rel=1e-9, iters=40, budget=None):
    """Eq. 9 at the given interior vertices (positions into interior_vertices) on the mode
    space N without forming m × m matrices per vertex (for large models): q_v = u_vᵀ A_v u_v
    with u = N c restricted to the vertex's foldlines."""
    forms = vertex_second_order_forms(surface)
    sel = [(forms[i][0], np.einsum("a,aij->ij", nrm, forms[i][1]))
           for i, nrm in zip(vertices, normals)]
    E_in, m = N.shape
    # vertices grouped by degree d: rows (n,), foldlines K (n, d), forms A (n, d, d) and the
    # mode rows N[K] (n, d, m), so residual and Jacobian are a few batched products
    by_deg = {}
    for r, (ks, _) in enumerate(sel):
        by_deg.setdefault(len(ks), []).append(r)
    blocks = []
    for rs in by_deg.values():
        K = np.array([sel[r][0] for r in rs], dtype=np.int64)
        blocks.append((np.array(rs), K, np.array([sel[r][1] for r in rs]), N[K]))

    def resid_jac(c):
        """q_v = u_vᵀ A_v u_v and its gradient 2 (A_v u_v)ᵀ N_v with respect to c."""
        u = N @ c
        q, J = np.empty(len(sel)), np.empty((len(sel), m))
        for rs, K, A, NK in blocks:
            uk = u[K]
            Au = np.einsum("nij,nj->ni", A, uk)
            q[rs] = np.einsum("ni,ni->n", uk, Au)
            J[rs] = np.einsum("ni,nim->nm", 2.0 * Au, NK)
        return q, J

    g = None if guide is None or not np.any(np.asarray(guide) != 0) else \
        np.asarray(guide, float)
    rng = np.random.default_rng(seed)
    starts = ([N.T @ g] if g is not None and np.linalg.norm(N.T @ g) > 0 else []) + \
        [rng.standard_normal(m) for _ in range(n_starts)]
    out = {"first_order_modes_raw": int(m), "branches": [], "min_residual": None}
    found, best = [], math.inf
    budget = Budget() if budget is None else budget
    nq = len(sel)
    # one iteration: the batched forms (≈ 4 Σ deg² m) and a damped solve in the smaller of
    # the row and column spaces
    k = min(nq, m)
    cost = 4.0 * sum(len(ks) ** 2 for ks, _ in sel) * m + 2.0 * k * k * max(nq, m) + k ** 3
    max_it = int(max(budget.min_cone_iterations, budget.cone_flops // max(cost, 1.0)))
    used, since_new, stopped = 0, 0, "all starts tried"
    dims = []
    n_done = 0
    for c in starts:
        if used >= max_it:
            stopped = f"iteration budget ({max_it}) spent"
            break
        n_done += 1
        c = c / np.linalg.norm(c)
        q, J = resid_jac(c)
        lam = 1e-3
        for _ in range(iters):
            if used >= max_it:
                break
            budget.check("second order (Eq. 9)", "in the search for second-order folding "
                         "directions (batched forms)")
            if np.max(np.abs(q)) < 1e-13:
                break
            used += 1
            Jt = J - np.outer(J @ c, c)          # J projected onto the tangent of |c| = 1
            # damped Gauss–Newton, the damping never below 1e-10 of the mean curvature (the
            # normal matrix is singular when there are more modes than forms)
            lam = max(lam, 1e-10)
            if nq < m:
                K = Jt @ Jt.T
                mu = lam * (np.trace(K) / max(nq, 1) + 1e-300)
                step = -(Jt.T @ np.linalg.solve(K + mu * np.eye(nq), q))
            else:
                Mm = Jt.T @ Jt
                mu = lam * (np.trace(Mm) / m + 1e-300)
                step = -np.linalg.solve(Mm + mu * np.eye(m), Jt.T @ q)
            cn = c + step - c * float(c @ step)
            cn /= np.linalg.norm(cn)
            qn, Jn = resid_jac(cn)
            if qn @ qn < q @ q:
                c, q, J, lam = cn, qn, Jn, lam / 10
            else:
                lam *= 10
                if lam > 1e12:
                    break
        res = float(np.max(np.abs(q)))
        best = min(best, res)
        if res <= rel and not any(abs(float(c @ c2)) > 1 - 1e-6 for c2 in found):
            found.append(c)
            sv = np.linalg.svd(J, compute_uv=False)
            dims.append(int(m - np.sum(sv > max(1e-6, 0.1 * rel))))
            out["branches"].append(_branch(N, c, res, dims[-1], g))
            since_new = 0
        else:
            since_new += 1
        if found and since_new >= 6:
            stopped = "6 starts in a row found no new branch"
            break
        if len(found) >= 4 and all(d >= 2 for d in dims):
            stopped = "4 points found on a cone of dimension ≥ 2"
            break
    out["branches"].sort(key=lambda b: (-b["sign_agreement"], b["residual"]))
    out["min_residual"] = float(best)
    out["search"] = {"starts": int(n_done), "iterations": int(used),
                     "iteration_budget": int(max_it), "max_starts": int(len(starts)),
                     "stopped_because": stopped, "method": "batched Eq. 9 forms"}
    budget.searches.append(dict(out["search"], step="second order (Eq. 9)", forms=int(nq),
                                modes=int(m)))
    return out


def _modes_and_stresses(surface, rank_tol=1e-9):
    """First-order modes N (E_in × m) and self-stresses W (rows × s) of the full C (3 rows per
    interior vertex, 6 per hole)."""
    C, rows = compatibility_matrix(surface, flat=False)
    A = C.toarray()
    U, s, Vt = np.linalg.svd(A, full_matrices=True)
    r, *_ = _rank_with_gap(s, rank_tol)
    return Vt[r:].T, U[:, r:], s, r


def flat_branches(surface, *, guide=None, modes=None, stresses=None, n_starts=None, seed=0,
                  rel=1e-9, rank_tol=1e-9):
    """Second-order folding directions of a flat (or partly flat) state: real solutions of
    the second-order conditions — Eq. 9 at every locally flat vertex and the stress test of
    every self-stress — on the first-order mode space.

    Parameters
    ----------
    guide : (E_in,) signs or rates, optional
        Preferred signs (e.g. the M/V assignment, valley +1, mountain −1): the branch with the
        best sign agreement comes first and its orientation follows the guide.
    modes, stresses : arrays, optional
        Orthonormal bases of the first-order modes (E_in × m) and self-stresses (computed
        if omitted).

    Returns
    -------
    dict with ``first_order_modes_raw`` (m), ``branches`` (list of dicts: ``rates``
    (E_in,) with max |rate| = 1, ``residual``, ``tangent_dim`` local dimension of the
    second-order cone (finite DOF estimate of that branch), ``sign_agreement`` fraction of
    guided foldlines with matching sign), ``min_residual`` (smallest residual found relative
    to the forms' size: how far from second-order flexible a rigid pattern is).
    """
    if modes is None or stresses is None:
        N, W, _, _ = _modes_and_stresses(surface, rank_tol)
        modes = N if modes is None else modes
        stresses = W if stresses is None else stresses
    trivial, stress = second_order_forms(surface, modes, stresses)
    Q = np.concatenate([trivial, stress]) if len(stress) else trivial
    return quadratic_cone_branches(Q, modes, guide=guide, n_starts=n_starts, seed=seed,
                                   rel=rel)


def singular_branches(surface, *, guide=None, seed=0, rank_tol=None, n_starts=None,
                      rel=None):
    """Second-order branches of a flat or partly flat state, dense (:func:`flat_branches`)
    for up to :data:`DENSE_MAX` foldlines, else sparse (Eq. 9 at the locally flat vertices
    only; the stress test of non-trivial self-stresses is skipped).

    ``rank_tol`` and ``rel`` (the second-order residual accepted) default to what the
    data's precision allows, as in :func:`analyze`: a drawing with 3 decimals is
    flat-foldable only to its precision."""
    prec = surface_precision(surface)
    if rank_tol is None:
        rank_tol = _auto_rank_tol(prec)
    if rel is None:
        rel = max(1e-9, 100.0 * prec)
    E_in = len(surface.foldlines)
    if E_in <= DENSE_MAX:
        N, W, _, _ = _modes_and_stresses(surface, rank_tol)
        m = N.shape[1]
        n_flat = len(locally_flat_vertices(surface, rel=max(rank_tol, 1e-9))[0])
        if (n_flat + 6 * len(surface.holes) + W.shape[1]) * m * m <= FORMS_MAX:
            return flat_branches(surface, guide=guide, seed=seed, modes=N, stresses=W,
                                 n_starts=n_starts, rel=rel)
        V = N
    else:
        C, _ = compatibility_matrix(surface, flat=False)
        smax, sv, V = _sparse_small_singular(C, rank_tol)
        m = int(np.sum(sv <= rank_tol * smax))
        V = V[:, :m]
    idx, normals = locally_flat_vertices(surface, rel=max(rank_tol, 1e-9))
    return _cone_branches_local(surface, V, idx, normals, guide=guide, seed=seed,
                                n_starts=12 if n_starts is None else n_starts, rel=rel)


# ============================================================== continuation evidence
def _small_modes(J, rank_tol, cut=None, dense_max=400):
    """(σ_max, nullity, orthonormal null basis) of a sparse J at rank_tol·σ_max (or an
    absolute ``cut``): dense SVD up to ``dense_max`` columns, else shift-invert eigsh."""
    n = J.shape[1]
    if J.shape[0] == 0:
        return 0.0, n, np.eye(n)
    if n <= dense_max:
        Jd = J.toarray()
        _, sv, Vt = np.linalg.svd(Jd, full_matrices=Jd.shape[0] < n)
        smax = float(sv[0]) if len(sv) else 0.0
        c = rank_tol * smax if cut is None else cut
        r = int(np.sum(sv > c))
        return smax, n - r, Vt[r:].T
    smax, sv, V = _sparse_small_singular(J, rank_tol if cut is None else 1e-300)
    c = rank_tol * smax if cut is None else cut
    m = int(np.sum(sv <= c))
    return smax, m, V[:, :m]


def _bordered_step(J, N, r, damping=1e-14):
    """Gauss–Newton step Δ minimising |J Δ + r| subject to Nᵀ Δ = 0 (the pseudo-inverse
    truncated at the known rank, without an SVD): the sparse bordered system
    [[JᵀJ, N], [Nᵀ, 0]] [Δ; λ] = [−Jᵀ r; 0]."""
    import scipy.sparse.linalg as spla
    M = (J.T @ J).tocsc()
    d = M.diagonal()
    M = M + damping * (float(np.mean(d)) if len(d) else 1.0) * sp.identity(M.shape[0],
                                                                              format="csc")
    K = sp.bmat([[M, sp.csr_matrix(N)], [sp.csr_matrix(N.T), None]]).tocsc()
    sol = spla.spsolve(K, np.concatenate([-(J.T @ r), np.zeros(N.shape[1])]))
    return np.asarray(sol).ravel()[:M.shape[0]]


def _refresh_modes(J, N, shift=1e-12):
    """Orthonormal basis of the modes at a new point from the previous one: one step of
    block inverse iteration with (JᵀJ + μ I), μ = ``shift`` × mean diagonal."""
    M = (J.T @ J).tocsc()
    d = M.diagonal()
    M = M + shift * (float(np.mean(d)) if len(d) else 1.0) * sp.identity(M.shape[0],
                                                                          format="csc")
    Y = SPDFactor(M).solve(np.asarray(N, float))
    Q, _ = np.linalg.qr(Y.reshape(len(Y), -1))
    return Q


def continuation_test(surface, *, n_steps=6, step_degrees=None, seed=0, rank_tol=1e-8,
                      direction=None, max_iter=6, precision=0.0, budget=None):
    """Evidence for a finite motion of a non-flat state (method-notes §5).

    Predictor along a first-order mode of the rigid-panel model (a random combination, or
    ``direction`` (V, 3)), corrector Gauss–Newton with the pseudo-inverse truncated at the
    start's rank (method-notes §6.1), i.e. steps orthogonal to the current modes, solved as
    sparse least squares [J; Nᵀ] Δ = [−r; 0]. A mechanism converges in 1–3 iterations per step, the
    fold angles change in proportion to the path length, and the number of modes stays
    constant; a shaky structure does not converge (the truncated corrector cannot crawl
    back).

    Returns a JSON-ready dict: ``finite`` (bool), ``modes`` (nullity at the start),
    ``iterations`` per step, ``residuals``, ``fold_change`` (max |Δρ| in rad after each
    step), ``path`` (driver-normalised path length), ``linear_ratio`` (fold change at the
    end over that at half way, ≈ 2 for a mechanism), ``rank_constant``, ``reason``.

    ``precision`` is the relative data precision (:func:`data_precision`): rounded input
    data is only a mechanism to that precision, so the corrector's target residual is
    max(1e-11, 10·precision)·scale, and the default step (1°, or larger for imprecise data)
    keeps the O(h²) residual of a shaky structure far above it.
    """
    from .folding import RigidPanelModel
    model = RigidPanelModel(surface, pin_panel=0)
    X0 = np.array(surface.vertices, float)
    s = model.scale

    def gradient_matrix(X):
        return np.array([model.fold_angle_gradient(X, k)[model.free_cols]
                         for k in range(len(model.foldlines))])

    smax, m, N = _small_modes(model.jacobian(X0), rank_tol)
    cut = rank_tol * smax
    out = {"finite": False, "modes": int(m), "iterations": [], "residuals": [],
           "fold_change": [], "path": [], "rank_constant": True, "reason": ""}
    if m == 0:
        out["reason"] = "no first-order mode of the rigid-panel model"
        return out
    rng = np.random.default_rng(seed)
    if direction is not None:
        tvec = N @ (N.T @ np.asarray(direction, float).ravel()[model.free_cols])
    else:
        tvec = N @ rng.standard_normal(m)
    if step_degrees is None:
        step_degrees = max(1.0, math.degrees(math.sqrt(1e4 * precision)))
    h = math.radians(step_degrees)
    res_tol = max(1e-11, 10.0 * precision) * s
    out["step_degrees"] = float(step_degrees)
    out["residual_tol"] = float(res_tol)
    rho0 = model.fold_angles(X0)
    X = X0.copy()
    path = 0.0
    for step in range(n_steps):
        G = gradient_matrix(X)
        rate = float(np.max(np.abs(G @ tvec)))
        if rate <= 1e-12:
            out["reason"] = "the mode does not change any fold angle"
            return out
        tvec = tvec / rate                      # one radian of the fastest fold per unit
        full = np.zeros(3 * len(X))
        full[model.free_cols] = h * tvec
        Xk = X + full.reshape(-1, 3)
        # corrector moves orthogonally to the current modes: the pseudo-inverse truncated
        # at the start's rank (method-notes §6.1): min |J Δ + r| subject to Nᵀ Δ = 0
        ok = False
        hist = []
        for it in range(max_iter + 1):
            if budget is not None:
                budget.check("continuation", f"{step} of {n_steps} steps done")
            rr = model.residual(Xk)
            res = float(np.max(np.abs(rr)))
            hist.append(res)
            if res <= res_tol:
                ok = True
                break
            if it == max_iter:
                break
            dx = _bordered_step(model.jacobian(Xk), N, rr)
            full = np.zeros(3 * len(X))
            full[model.free_cols] = dx
            Xk = Xk + full.reshape(-1, 3)
        out["iterations"].append(int(it))
        out["residuals"].append(float(hist[-1]))
        if not ok:
            out["reason"] = (f"corrector did not converge at step {step + 1} "
                             f"(residual {hist[-1]:.3g} after {max_iter} iterations, "
                             f"history {[float('%.3g' % x) for x in hist]})")
            return out
        X = Xk
        path += h
        out["path"].append(path)
        dr = (model.fold_angles(X) - rho0 + math.pi) % (2 * math.pi) - math.pi
        out["fold_change"].append(float(np.max(np.abs(dr))))
        Jx = model.jacobian(X)
        if step == n_steps - 1 or step == (n_steps - 1) // 2:
            _, mk, _ = _small_modes(Jx, rank_tol, cut=cut)
            if mk != m:
                out["rank_constant"] = False
                out["modes_after"] = int(mk)
        N = _refresh_modes(Jx, N)               # one step of block inverse iteration
        tvec = N @ (N.T @ tvec)                 # keep the direction (and its sign)
        if np.linalg.norm(tvec) == 0:
            out["reason"] = "the mode vanished"
            return out
    fc = out["fold_change"]
    half = fc[len(fc) // 2 - 1] if len(fc) >= 2 else fc[0]
    ratio = fc[-1] / half if half > 0 else math.inf
    out["linear_ratio"] = float(ratio)
    expected = (len(fc)) / (len(fc) // 2) if len(fc) >= 2 else 1.0
    linear = abs(ratio - expected) <= 0.25 * expected and fc[-1] >= 0.3 * path
    quick = max(out["iterations"]) <= 4
    out["finite"] = bool(linear and quick and out["rank_constant"])
    if out["finite"]:
        out["reason"] = (f"converged in ≤ {max(out['iterations'])} iterations per step; fold "
                         f"angles changed {math.degrees(fc[-1]):.3g}° over a path of "
                         f"{math.degrees(path):.3g}° (ratio {ratio:.3g})")
    else:
        out["reason"] = (f"continuation not conclusive: linear={linear}, quick={quick}, "
                         f"rank constant={out['rank_constant']}, fold change "
                         f"{fc[-1]:.3g} rad over path {path:.3g}")
    return out


def _try_branches(surface, branches, prec, budget, tries=3):
    """:func:`_singular_continuation` along the first ``tries`` second-order branches (best
    sign agreement first) until one folds: (ok, info, branch). A flat state with many
    branches may fold along some and not others (or the start may jump off one); 'no
    finite motion' is said only after each was tried. ``info['branches_tried']`` counts."""
    info, best = {}, branches[0]
    for i, b in enumerate(branches[:max(1, tries)]):
        budget.check("continuation (folding simulation)", f"{i} branch(es) tried")
        ok, info = _singular_continuation(surface, b["rates"], given=b, precision=prec)
        info["branches_tried"] = i + 1
        if ok:
            return True, info, b
        if i == 0:
            first_fail = info
    first_fail["branches_tried"] = info["branches_tried"]
    return False, first_fail, best


def _singular_continuation(surface, branch_rates, n_frames=4, degrees=6.0, given=None,
                           precision=0.0):
    """Fold a singular (flat or partly flat) state a few degrees along a second-order
    branch with :func:`~freecad_origami.core.folding.simulate_folding`; (ok, info).

    Evidence for a finite motion: the target is reached with ≤ 5 corrector iterations per
    step, and the vertex displacement from the start (an invariant independent of the
    driven fold) grows in proportion to the driver angle (last frame ≈ 2 × the middle one).

    The corrector first aims at the strict residual (1e-12 × scale). Data rounded to a few
    digits are a mechanism only to their relative ``precision``, and float64 corrections on
    a model of a few hundred vertices do not always reach 1e-12 either: if the strict run
    fails it is repeated with the target 10 × max(precision, 1e-10) × scale. Over the
    2° steps (1° off flat) of this test a shaky state leaves a residual of order
    h² × scale ≥ 3e-4 × scale, which such a target does not hide as long as
    precision ≤ 1e-5 (above that the looser run is not made). ``info`` says which target
    was used (``residual_tol``, ``strict``) and, for the looser one, why the strict one
    failed.
    """
    s = float(surface.scale)
    ok, info = _fold_a_little(surface, branch_rates, n_frames, degrees, given, None)
    info["residual_tol"] = 1e-12 * s
    info["strict"] = True
    if ok or precision > 1e-5:
        return ok, info
    loose = 10.0 * max(precision, 1e-10) * s
    ok2, info2 = _fold_a_little(surface, branch_rates, n_frames, degrees, given, loose)
    info2["residual_tol"] = loose
    info2["strict"] = False
    info2["strict_result"] = info.get("reason", "")
    if ok2:
        info2["reason"] = (f"{info2['reason']}, to the data's precision (relative "
                           f"{precision:.2g}: corrector target {loose:.3g} = 10 × max(precision, "
                           f"1e-10) × scale); at the strict target {1e-12 * s:.3g} it failed "
                           f"({info['reason']}). The drawing is rigid-foldable to its "
                           f"precision: `design --from FILE` makes the motion exact (Eq. 10) "
                           f"by moving vertices by about that much")
    return ok2, info2


def _fold_a_little(surface, branch_rates, n_frames, degrees, given, residual_tol):
    from .folding import simulate_folding
    rates = np.asarray(branch_rates, float)
    k = int(np.argmax(np.abs(rates)))
    rho_k = math.degrees(float(surface.fold_angles[surface.foldlines[k]]))
    if abs(rho_k + math.copysign(degrees, rates[k])) >= 180.0:
        rates = -rates                      # move away from a flat-folded ±180°
    target = rho_k + math.copysign(degrees, rates[k])
    branch = rates if given is None else dict(given, rates=rates)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OrigamiWarning)
        try:
            res = simulate_folding(surface, to_degrees=target, frames=n_frames,
                                   driver=int(surface.foldlines[k]), branch=branch,
                                   step_degrees=2.0, check_collisions=False,
                                   stop_at_flat_folded=False, residual_tol=residual_tol)
        except OrigamiError as exc:
            return False, {"finite": False, "reason": str(exc)}
    info = res.to_dict()
    its = res.newton_iterations
    d = (res.fold_angles[-1] - res.fold_angles[0] + 180.0) % 360.0 - 180.0
    moved = float(np.max(np.abs(d)))
    disp = [float(np.max(np.linalg.norm(X - res.frames[0], axis=1))) for X in res.frames]
    ratio = disp[-1] / disp[len(disp) // 2] if len(disp) >= 3 and disp[len(disp) // 2] > 0 \
        else math.nan
    expected = (len(disp) - 1) / (len(disp) // 2) if len(disp) >= 3 else math.nan
    info["displacement_ratio"] = ratio
    linear = bool(abs(ratio - expected) <= 0.25 * expected) if math.isfinite(ratio) else False
    ok = res.stopped_because == "target" and (max(its) if its else 99) <= 5 and \
        moved >= 0.5 * degrees and linear
    info["finite"] = bool(ok)
    if ok:
        info["reason"] = (f"folded {moved:.3g}° along the branch, ≤ {max(its) if its else 0} "
                          f"corrector iterations per step")
    elif res.stopped_because == "target" and not linear:
        info["reason"] = (f"{res.message}, but the displacement from the start did not grow "
                          f"with the fold (ratio {ratio:.3g}, expected {expected:.3g}): a "
                          f"jump, not a motion")
    else:
        info["reason"] = res.message
    return ok, info


# ================================================================== the report object
@dataclass
class AnalysisReport:
    """Flexibility of a surface in the hinge formulation (see module docstring).

    ``classification`` is 'rigid' (no first-order mode; for flat states none that extends to
    second order), 'infinitesimal' (first-order modes but no finite motion found) or 'finite'
    (a continuation confirmed a motion) or 'undetermined' (not classified: a panel is not
    planar or a foldline has zero length; ``success`` is False and ``message`` says why).
    ``dof`` is the number of independent finite modes. ``tolerances`` lists the tolerances
    the verdict used, each derived from the data's precision; ``budget`` what the bounded
    searches used.
    """
    name: str
    classification: str
    dof: int
    first_order_modes: int
    self_stresses: int
    flat: bool
    singular_values: list
    gap_ratio: float
    rank: int
    rank_tol: float
    data_precision: float
    n_rows: int
    n_foldlines: int
    n_interior_vertices: int
    n_holes: int
    kind: str
    first_order_modes_raw: int = 0
    degenerate_rows: int = 0
    vertex_model_modes: int | None = None
    bar_joint: dict | None = None
    second_order: dict | None = None
    continuation: dict | None = None
    reason: str = ""
    warnings: list = field(default_factory=list)
    mode_basis: np.ndarray | None = field(default=None, repr=False)
    #: False when the surface could not be classified (non-planar panels, a degenerate
    #: configuration): ``classification`` is then 'undetermined' and ``message`` says why
    success: bool = True
    message: str = ""
    #: the tolerances the verdict used (rank, second order, continuation residual), each
    #: derived from the data's precision
    tolerances: dict | None = None
    #: what the bounded searches used (:class:`Budget`)
    budget: dict | None = None

    def to_dict(self):
        """A JSON-ready dict (no numpy types, no infinities: ∞ is written as None)."""
        def clean(x):
            if isinstance(x, dict):
                return {str(k): clean(v) for k, v in x.items()}
            if isinstance(x, (list, tuple)):
                return [clean(v) for v in x]
            if isinstance(x, np.ndarray):
                return clean(x.tolist())
            if isinstance(x, (bool, np.bool_)):
                return bool(x)
            if isinstance(x, (int, np.integer)):
                return int(x)
            if isinstance(x, (float, np.floating)):
                x = float(x)
                return x if math.isfinite(x) else None
            return x
        d = {k: getattr(self, k) for k in (
            "name", "classification", "dof", "first_order_modes", "self_stresses", "flat",
            "singular_values", "gap_ratio", "rank", "rank_tol", "data_precision", "n_rows",
            "n_foldlines", "n_interior_vertices", "n_holes", "kind", "first_order_modes_raw",
            "degenerate_rows", "vertex_model_modes", "bar_joint", "second_order", "continuation", "reason",
            "warnings", "success", "message", "tolerances", "budget")}
        return clean(d)


def _bar_joint_check(surface, rank_tol):
    try:
        from .rigidity import first_order_analysis
    except ImportError:  # pragma: no cover - module written in parallel
        return None
    try:
        rep = first_order_analysis(surface, rank_tol=rank_tol)
    except Exception as exc:  # pragma: no cover - report, never fail the analysis
        return {"error": str(exc)}
    return {"first_order_modes": int(rep.first_order_modes),
            "self_stresses": int(rep.self_stresses),
            "gap_ratio": float(rep.gap_ratio)}


def analyze(surface, *, frames=None, rank_tol=None, continuation=True, bar_joint=True,
            seed=0, max_seconds=None, budget=None):
    try:
        return _analyze(surface, frames=frames, rank_tol=rank_tol, continuation=continuation,
                        bar_joint=bar_joint, seed=seed, max_seconds=max_seconds,
                        budget=budget)
    except np.linalg.LinAlgError as exc:   # never expected: one clear error, not a traceback
        raise SolverError(f"analysis of {surface.name!r}: a linear solve failed ({exc}); "
                          f"the configuration is numerically degenerate") from None


def _analyze(surface, *, frames=None, rank_tol=None, continuation=True, bar_joint=True,
             seed=0, max_seconds=None, budget=None):
    """Classify the flexibility of ``surface`` in its current state.

    Steps: (1) rank of the hinge compatibility matrix C (dense SVD, rank at ``rank_tol``
    refined to the clearest gap) → first-order modes N and self-stresses W. (2) If some
    interior vertices are locally flat (the whole surface flat, or stacked 180° layers), a
    first-order mode counts only if it satisfies Eq. 9 there (second order); none left →
    'rigid'. (3) Second-order stress test with every self-stress; no real solution →
    'infinitesimal' (shaky). (4) Continuation evidence → 'finite' (dof = the local dimension
    of the motion), otherwise 'infinitesimal'.

    Parameters
    ----------
    surface : Surface
    frames : int, optional
        Number of continuation steps used as evidence for 'finite' (default 6).
    rank_tol : float, optional
        Relative rank tolerance of the compatibility matrix. Default from the data precision
        (:func:`data_precision`): 1e-10 for computed data, ~1e-5 for files with 6–7 digits;
        the rank is moved to the clearest singular-value gap within three decades.
    continuation : bool
        Run the continuation evidence (else first-order modes are reported 'infinitesimal').
    bar_joint : bool
        Add the independent bar-and-joint count (rigidity.py) on non-flat states.
    max_seconds : float, optional
        Time limit: when it runs out, :class:`AnalysisGaveUp` (a
        :class:`~freecad_origami.errors.SolverError`) names the step it gave up on. Without
        it the work is still bounded (:class:`Budget`: the second-order search has an
        iteration cap from the problem's size, the continuations a step cap).
    budget : Budget, optional
        The limits to use (``max_seconds`` is ignored then).

    Returns
    -------
    AnalysisReport (its ``budget`` says what the bounded searches used)
    """
    if len(surface.foldlines) == 0:
        raise OrigamiError(f"analyze: surface {surface.name!r} has no foldlines")
    if budget is None:
        budget = Budget(max_seconds=max_seconds)
    X = surface.vertices
    flat = bool(surface.is_flat)
    prec = surface_precision(surface)
    if rank_tol is None:
        rank_tol = _auto_rank_tol(prec)
    q_rel = max(1e-9, 100.0 * prec)        # second-order residuals (dimensionless forms)
    warn = []
    if surface.kind == "other":
        warn.append(f"surface kind 'other' (genus {surface.genus}): loops around handles "
                    f"are not constrained; modes may be overcounted")
    tols = {"data_precision": float(prec), "rank_tol": float(rank_tol),
            "second_order": float(q_rel), "planarity": float(_planarity_tol(prec))}
    bad = _invalid_state(surface, prec)
    if bad is not None:
        rep = AnalysisReport(
            name=surface.name, classification="undetermined", dof=0, first_order_modes=0,
            self_stresses=0, flat=flat, singular_values=[], gap_ratio=math.nan, rank=0,
            rank_tol=float(rank_tol), data_precision=float(prec), n_rows=0,
            n_foldlines=int(len(surface.foldlines)),
            n_interior_vertices=int(len(surface.interior_vertices)),
            n_holes=int(len(surface.holes)), kind=surface.kind, warnings=warn + [bad],
            reason=bad, tolerances=tols)
        return _done(rep, budget)
    C, rows = compatibility_matrix(surface, flat=False)
    E_in = C.shape[1]
    if E_in > DENSE_MAX:
        rep = _analyze_large(surface, C, flat=flat, prec=prec, rank_tol=rank_tol,
                             q_rel=q_rel, continuation=continuation, seed=seed, warn=warn,
                             budget=budget)
        tols["continuation_residual"] = (rep.continuation or {}).get("residual_tol")
        if rep.second_order and rep.second_order.get("tolerance"):
            tols["second_order"] = float(rep.second_order["tolerance"])
        rep.tolerances = tols
        return _done(rep, budget)
    A = C.toarray()
    U, s, Vt = np.linalg.svd(A, full_matrices=True)
    r, gap, cut, around = _rank_with_gap(s, rank_tol)
    m_raw = E_in - r
    if gap < 100:
        warn.append(f"no clear singular-value gap at the rank cut (ratio {gap:.3g}); the "
                    f"mode count is uncertain at rank_tol={rank_tol:.3g}")
    N = Vt[r:].T if m_raw else np.zeros((E_in, 0))
    W = U[:, r:]
    flat_idx, _ = locally_flat_vertices(surface, rel=max(rank_tol, 1e-9))
    n_deg_holes = _degenerate_hole_rows(surface, rel=max(rank_tol, 1e-9))
    n_degenerate = int(len(flat_idx)) + n_deg_holes
    rep = AnalysisReport(
        name=surface.name, classification="rigid", dof=0, first_order_modes=m_raw,
        self_stresses=int(max(0, C.shape[0] - r - n_degenerate)), flat=flat,
        singular_values=around, gap_ratio=gap, rank=int(r), rank_tol=float(rank_tol),
        data_precision=float(prec), n_rows=int(C.shape[0]), n_foldlines=int(E_in),
        n_interior_vertices=int(len(surface.interior_vertices)),
        n_holes=int(len(surface.holes)), kind=surface.kind, first_order_modes_raw=m_raw,
        mode_basis=N, warnings=warn, tolerances=tols)
    rep.degenerate_rows = n_degenerate
    if flat:
        rep.bar_joint = None
    n_steps = 6 if frames is None else max(2, int(frames))
    signs = _signs(surface)
    singular = len(flat_idx) > 0 or n_deg_holes > 0
    if bar_joint and not flat:
        rep.bar_joint = _bar_joint_check(surface, rank_tol)
        bj = rep.bar_joint
        if bj and "first_order_modes" in bj and bj["first_order_modes"] != m_raw:
            warn.append(f"bar-joint model counts {bj['first_order_modes']} first-order "
                        f"modes, the hinge formulation {m_raw}")
    if m_raw == 0:
        rep.classification, rep.dof = "rigid", 0
        rep.reason = "no first-order folding mode (C has full column rank)"
        return _done(rep, budget)
    n_forms = len(flat_idx) + 6 * len(surface.holes) + W.shape[1]
    if singular and n_forms * m_raw * m_raw > FORMS_MAX:
        # the dense m × m forms would not fit: Eq. 9 vertex by vertex (batched), as for
        # large models
        return _done(_local_second_order(surface, rep, N, flat=flat, q_rel=q_rel, seed=seed,
                                         signs=signs, continuation=continuation, prec=prec,
                                         rank_tol=rank_tol, budget=budget, tols=tols),
                     budget)
    trivial, stress = second_order_forms(surface, N, W, rel_flat=max(rank_tol, 1e-9))
    so = {"locally_flat_vertices": int(len(flat_idx)), "stress_forms": int(len(stress)),
          "tolerance": float(q_rel)}
    rep.second_order = so
    if flat:
        # flat state: modes violating Eq. 9 are spurious (method-notes §3), not mobility.
        # (Partly flat, non-flat states keep the raw first-order count, which is what a
        # bar-joint model sees; the second-order test below then separates shaky from
        # flexible.)
        budget.check("second order (Eq. 9)")
        br = quadratic_cone_branches(trivial, N, guide=signs, seed=seed, rel=q_rel,
                                     budget=budget, step="second order (Eq. 9)")
        so["flat_branches"] = len(br["branches"])
        so["search_flat"] = br["search"]
        so["min_residual_flat"] = br["min_residual"]
        if not br["branches"]:
            so["n_branches"], so["min_residual"], so["branches"] = 0, br["min_residual"], []
            rep.first_order_modes = 0
            rep.classification, rep.dof = "rigid", 0
            rep.reason = (f"flat: {m_raw} first-order modes, none satisfies the second-order "
                          f"conditions (Eq. 9 at {len(flat_idx)} interior vertices, "
                          f"{len(surface.holes)} hole closure(s); smallest residual "
                          f"{br['min_residual']:.3g})")
            return _done(rep, budget)
        rep.first_order_modes = int(max(b["tangent_dim"] for b in br["branches"]))
    active_stress = len(stress) and float(np.max(np.abs(stress))) > q_rel
    if flat and not active_stress:
        pass                                   # same system as above: reuse its branches
    else:
        Q = np.concatenate([trivial, stress]) if singular else stress
        budget.check("second-order stress test")
        # the flat search's solutions already satisfy Eq. 9: start there
        warm = [N.T @ b["rates"] for b in br["branches"]] if flat else ()
        br = quadratic_cone_branches(Q, N, guide=signs, seed=seed, rel=q_rel,
                                     budget=budget, step="second-order stress test",
                                     initial=warm)
    so["n_branches"] = len(br["branches"])
    so["min_residual"] = br["min_residual"]
    so["search"] = br["search"]
    so["branches"] = [{k: v for k, v in b.items() if k != "rates"} for b in br["branches"]]
    if not br["branches"]:
        rep.classification, rep.dof = "infinitesimal", 0
        rep.reason = (f"{rep.first_order_modes} first-order mode(s), none extends to second "
                      f"order (stress test; smallest residual {br['min_residual']:.3g}): "
                      f"shaky, not flexible")
        return _done(rep, budget)
    best = br["branches"][0]
    if not continuation:
        rep.classification, rep.dof = "infinitesimal", 0
        rep.reason = f"{rep.first_order_modes} first-order mode(s); continuation not run"
        return _done(rep, budget)
    if singular:
        ok, info, best = _try_branches(surface, br["branches"], prec, budget)
        rep.continuation = info
        tols["continuation_residual"] = info.get("residual_tol")
        if ok:
            rep.classification, rep.dof = "finite", int(best["tangent_dim"])
            kind = "flat" if flat else (f"{n_degenerate} identically vanishing rows "
                                        f"(flat vertices, degenerate hole loops)")
            rep.reason = (f"{kind}: {len(br['branches'])} second-order branch(es); "
                          f"{info['reason']}")
        else:
            rep.classification, rep.dof = "infinitesimal", 0
            rep.reason = ("second-order branches exist but no finite motion was found: "
                          f"{info.get('reason', '')}")
        return _done(rep, budget)
    direction = None
    if best["tangent_dim"] < m_raw:
        from .folding import hinge_rates_to_vertex_velocities
        direction = hinge_rates_to_vertex_velocities(surface, best["rates"])
    budget.check("continuation")
    info = continuation_test(surface, n_steps=n_steps, seed=seed, direction=direction,
                             rank_tol=max(rank_tol, 1e-9), precision=prec, budget=budget)
    rep.continuation = info
    tols["continuation_residual"] = info.get("residual_tol")
    rep.vertex_model_modes = info.get("modes")
    if info.get("modes") is not None and info["modes"] != m_raw:
        warn.append(f"rigid-panel vertex model has {info['modes']} modes, the hinge "
                    f"formulation {m_raw}")
    if info.get("finite"):
        rep.classification = "finite"
        rep.dof = int(m_raw if direction is None else best["tangent_dim"])
        rep.reason = info["reason"]
    else:
        rep.classification, rep.dof = "infinitesimal", 0
        rep.reason = (f"{m_raw} first-order mode(s) but no finite motion: "
                      f"{info.get('reason', '')}")
    return _done(rep, budget)


#: largest number of entries of the dense second-order forms (q × m × m) the dense
#: classification builds (≈ 160 MB); above it Eq. 9 is evaluated vertex by vertex
FORMS_MAX = 20_000_000


def _local_second_order(surface, rep, N, *, flat, q_rel, seed, signs, continuation, prec,
                        rank_tol, budget, tols):
    """Second order at the locally flat vertices with batched per-vertex forms (no m × m
    matrices), then the folding-simulation continuation; the stress test of non-trivial
    self-stresses and the hole terms are skipped (said in the warnings)."""
    flat_idx, normals = locally_flat_vertices(surface, rel=max(rank_tol, 1e-9))
    m_raw = N.shape[1]
    budget.check("second order (Eq. 9)")
    br = _cone_branches_local(surface, N, flat_idx, normals, guide=signs, seed=seed,
                              rel=q_rel, budget=budget)
    so = {"locally_flat_vertices": int(len(flat_idx)), "n_branches": len(br["branches"]),
          "min_residual": br["min_residual"], "search": br["search"], "tolerance": float(q_rel),
          "branches": [{k: v for k, v in b.items() if k != "rates"} for b in br["branches"]]}
    rep.second_order = so
    rep.warnings.append(
        f"{m_raw} first-order modes: the second order is evaluated vertex by vertex (Eq. 9 "
        f"at {len(flat_idx)} flat vertices); the stress test of "
        f"{rep.self_stresses} non-trivial self-stress(es) and the hole terms are skipped")
    if not br["branches"]:
        if flat:
            rep.first_order_modes = 0
            rep.classification, rep.dof = "rigid", 0
            rep.reason = (f"flat: {m_raw} first-order modes, none satisfies Eq. 9 (smallest "
                          f"residual {br['min_residual']:.3g})")
        else:
            rep.classification, rep.dof = "infinitesimal", 0
            rep.reason = "no first-order mode satisfies Eq. 9 at the flat vertices"
        return rep
    best = br["branches"][0]
    if flat:
        rep.first_order_modes = int(max(b["tangent_dim"] for b in br["branches"]))
    if not continuation:
        rep.classification, rep.dof = "infinitesimal", 0
        rep.reason = f"{rep.first_order_modes} first-order mode(s); continuation not run"
        return rep
    ok, info, best = _try_branches(surface, br["branches"], prec, budget, tries=2)
    rep.continuation = info
    tols["continuation_residual"] = info.get("residual_tol")
    if ok:
        rep.classification, rep.dof = "finite", int(best["tangent_dim"])
        rep.reason = f"{len(br['branches'])} second-order branch(es); {info['reason']}"
    else:
        rep.classification, rep.dof = "infinitesimal", 0
        rep.reason = ("second-order branches exist but no finite motion was found: "
                      f"{info.get('reason', '')}")
    return rep


def _planarity_tol(prec):
    """Largest distance of a panel's vertex from its plane, relative to the mean edge, that
    the data's precision explains (10× the precision, at least 1e-7)."""
    return max(1e-7, 10.0 * prec)


def _invalid_state(surface, prec):
    """Why ``surface`` cannot be classified in the hinge formulation (rigid planar panels
    joined by foldlines of positive length), or None: a non-planar panel beyond what the
    data's precision explains, or a foldline of (nearly) zero length."""
    L = surface.edge_lengths
    mean = float(L.mean()) if len(L) else 1.0
    fl = surface.foldlines
    short = np.flatnonzero(L[fl] <= 1e-9 * mean)
    if len(short):
        u, v = surface.edges[fl[short[0]]]
        return (f"degenerate configuration: foldline {int(fl[short[0]])} ({int(u)}–{int(v)}) "
                f"has length {float(L[fl[short[0]]]):.3g} ({len(short)} such foldline(s)); "
                f"nothing is classified")
    err = surface.planarity_error / mean
    tol_p = _planarity_tol(prec)
    worst = int(np.argmax(err)) if len(err) else 0
    if len(err) and err[worst] > tol_p:
        n = int(np.sum(err > tol_p))
        return (f"panel {worst} is not planar: a vertex is {err[worst]:.3g} of the mean edge "
                f"off its plane (tolerance {tol_p:.3g} from the data's precision; {n} "
                f"non-planar panel(s)); the hinge formulation assumes rigid planar panels, so "
                f"nothing is classified")
    return None


analyze.__doc__ = _analyze.__doc__


def _analyze_large(surface, C, *, flat, prec, rank_tol, q_rel, continuation, seed, warn,
                   budget):
    """:func:`analyze` for more than :data:`DENSE_MAX` foldlines: sparse null space
    (shift-invert eigsh), Eq. 9 at the locally flat vertices evaluated vertex by vertex,
    no stress test of non-trivial self-stresses and no second-order hole terms (reported in
    the warnings), continuation
    with the sparse folding simulator."""
    E_in = C.shape[1]
    flat_idx, normals = locally_flat_vertices(surface, rel=max(rank_tol, 1e-9))
    n_deg = int(len(flat_idx)) + _degenerate_hole_rows(surface, rel=max(rank_tol, 1e-9))
    # the degenerate rows vanish identically, so E_in − (rows − n_deg) bounds the nullity
    # from below: start the eigen-solver's subspace just above it (room for the 6 singular
    # values above the cut that the report lists) instead of doubling up to it
    k0 = min(max(16, E_in - (C.shape[0] - n_deg) + 8), 2000)
    smax, sv, V = _sparse_small_singular(C, rank_tol, k0=k0)
    cut = rank_tol * smax
    m_raw = int(np.sum(sv <= cut))
    r = E_in - m_raw
    gap = float(sv[m_raw] / sv[m_raw - 1]) if 0 < m_raw < len(sv) and sv[m_raw - 1] > 0 \
        else math.inf
    lo = max(0, m_raw - 6)
    around = sorted(sv[lo:m_raw + 6].tolist(), reverse=True)
    N = V[:, :m_raw]
    warn.append(f"large model ({E_in} foldlines): sparse analysis; the second-order stress "
                f"test of non-trivial self-stresses is skipped")
    rep = AnalysisReport(
        name=surface.name, classification="rigid", dof=0, first_order_modes=m_raw,
        self_stresses=int(max(0, C.shape[0] - r - n_deg)), flat=flat, singular_values=around,
        gap_ratio=gap, rank=int(r), rank_tol=float(rank_tol), data_precision=float(prec),
        n_rows=int(C.shape[0]), n_foldlines=int(E_in),
        n_interior_vertices=int(len(surface.interior_vertices)),
        n_holes=int(len(surface.holes)), kind=surface.kind, first_order_modes_raw=m_raw,
        degenerate_rows=n_deg, mode_basis=N, warnings=warn)
    if m_raw == 0:
        rep.reason = "no first-order folding mode (C has full column rank)"
        return rep
    signs = _signs(surface)
    best = None
    if len(flat_idx):
        budget.check("second order (Eq. 9)")
        # the sparse modes are null vectors only to their singular values: Eq. 9 evaluated
        # on them cannot be smaller than that, so the accepted residual is not either
        nul = float(sv[m_raw - 1]) / smax if smax > 0 else 0.0
        q_rel = max(q_rel, 10.0 * nul)
        br = _cone_branches_local(surface, N, flat_idx, normals, guide=signs, seed=seed,
                                  rel=q_rel, budget=budget)
        rep.second_order = {"locally_flat_vertices": int(len(flat_idx)),
                            "n_branches": len(br["branches"]),
                            "min_residual": br["min_residual"], "search": br["search"],
                            "tolerance": float(q_rel),
                            "branches": [{k: v for k, v in b.items() if k != "rates"}
                                         for b in br["branches"]]}
        if not br["branches"]:
            if flat:
                rep.first_order_modes = 0
                rep.reason = (f"flat: {m_raw} first-order modes, none satisfies Eq. 9 "
                              f"(smallest residual {br['min_residual']:.3g})")
            else:
                rep.classification = "infinitesimal"
                rep.reason = "no first-order mode satisfies Eq. 9 at the flat vertices"
            return rep
        best = br["branches"][0]
        if flat:
            rep.first_order_modes = int(max(b["tangent_dim"] for b in br["branches"]))
    if not continuation:
        rep.classification = "infinitesimal"
        rep.reason = f"{rep.first_order_modes} first-order mode(s); continuation not run"
        return rep
    budget.check("continuation (folding simulation)")
    if best is not None:
        ok, info, best = _try_branches(surface, br["branches"], prec, budget, tries=2)
        dof = int(best["tangent_dim"])
    else:
        rates = N @ np.random.default_rng(seed).standard_normal(m_raw)
        ok, info = _singular_continuation(surface, rates, given=None, precision=prec)
        dof = m_raw
    rep.continuation = info
    if ok:
        rep.classification, rep.dof = "finite", dof
        rep.reason = info["reason"]
    else:
        rep.classification = "infinitesimal"
        rep.reason = f"first-order modes but no finite motion found: {info.get('reason', '')}"
    return rep


def _settle(rep):
    """``success`` and ``message`` from the verdict: a surface that could not be classified
    is not a success; a bounded search that found nothing says so in the warnings, and when
    it also came close (smallest residual within 1000× of the tolerance) it decided
    nothing: 'undetermined'."""
    so = rep.second_order or {}
    srch = so.get("search") or so.get("search_flat")
    mr, tq = so.get("min_residual"), so.get("tolerance")
    cut = bool(srch and "budget" in srch.get("stopped_because", ""))
    if so and not so.get("n_branches") and rep.classification in ("rigid", "infinitesimal"):
        marginal = mr is not None and tq and math.isfinite(mr) and mr < 1e3 * tq
        if cut and marginal:
            was = rep.classification
            rep.classification, rep.dof = "undetermined", 0
            rep.first_order_modes = rep.first_order_modes_raw
            rep.reason = (f"second-order search inconclusive: it spent its budget "
                          f"({srch['iterations']} Gauss–Newton iterations, {srch['starts']} "
                          f"start(s)) and came within {mr:.3g} of a second-order direction "
                          f"(tolerance {tq:.3g}) without reaching one; '{was}' is not claimed")
            rep.warnings.append(rep.reason)
        elif cut:
            rep.warnings.append(
                f"the second-order search stopped after {srch['starts']} start(s): "
                f"{srch['stopped_because']}; no branch was found within it (smallest "
                f"residual {mr:.3g}), so '{rep.classification}' is the verdict within this "
                f"budget")
        elif marginal:
            rep.warnings.append(
                f"marginal second-order verdict: the smallest residual found ({mr:.3g}) is "
                f"within 1000× of the tolerance ({tq:.3g})")
    if rep.classification == "undetermined":
        rep.success = False
    if not rep.message:
        rep.message = f"{rep.classification}: {rep.reason}" if rep.reason else rep.classification


def _done(rep, budget=None):
    if budget is not None:
        rep.budget = budget.to_dict()
    _settle(rep)
    for w in rep.warnings:
        warnings.warn(w, OrigamiWarning, stacklevel=4)
    return rep


def _signs(surface):
    a = surface.assignment[surface.foldlines]
    return np.where(a == "V", 1.0, np.where(a == "M", -1.0, 0.0))


def analyze_file_report(surface, **kwargs):
    """The CLI's ``analyze FILE --json`` payload: a JSON-ready dict with at least
    ``first_order_modes``, ``self_stresses``, ``dof``, ``classification``,
    ``singular_values`` (plus everything in :meth:`AnalysisReport.to_dict`)."""
    return analyze(surface, **kwargs).to_dict()
