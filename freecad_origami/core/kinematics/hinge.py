"""First-order hinge kinematics: the compatibility matrix of the hinge formulation, the data's
precision, the locally flat vertices and the first-order modes and self-stresses.

Hinge formulation (the origami itself, not a bar-joint surrogate): the unknowns are the
fold-angle rates ρ̇_e of the foldlines, the constraints

* for each interior vertex v: Σ_e ρ̇_e t_e = 0 over its foldlines, t_e the unit direction of
  foldline e away from v (Tachi, Eq. 6; 3 rows), and
* for each hole the screw closure Σ ρ̇_e [t_e ; (x_w − c) × t_e] = 0 over the foldlines e
  incident to the hole's vertices w, t_e pointing away from w (6 rows: forces and moments of
  the hole acting as a rigid body, Tachi, Eq. 8),

i.e. a sparse (3 V_in + 6 holes) × E_in compatibility matrix C (:func:`compatibility_matrix`).
first-order modes = E_in − rank C, self-stresses = rows − rank C (minus the rows that vanish
identically at flat vertices). Sign convention: across foldline (u, v) the panel f left of
u→v turns relative to the right one g with angular velocity ω_f − ω_g = ρ̇ (x_v − x_u)/ℓ,
ρ̇ > 0 folding towards valley (FOLD sign).

Rank decisions use a tolerance chosen from the data precision (:func:`data_precision`,
:func:`auto_rank_tol`) and moved to the clearest singular-value gap nearby
(:func:`~freecad_origami.core.linalg.numerical_rank`). :func:`first_order` is the one
first-order step, with a dense SVD backend up to DENSE_MAX foldlines and a sparse
shift-invert backend above (which gives no self-stress basis).
"""
from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ...errors import OrigamiError
from ... import threads
from ... import tolerances as tol
from ..linalg import numerical_rank, plane_frame
from ..sparse_spd import SPDFactor, small_singular

__all__ = ["DENSE_MAX", "compatibility_matrix", "data_precision", "surface_precision",
           "auto_rank_tol", "fans_by_degree", "locally_flat_vertices",
           "sparse_small_singular", "modes_and_stresses", "FirstOrder", "first_order",
           "hinge_rates_to_vertex_velocities"]

#: matrices with at most this many columns are analysed with a dense SVD
DENSE_MAX = 4000


# ============================================================ the compatibility matrix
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
        c0, e1, e2, n = plane_frame(X[surface.used_vertices])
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



# ================================================================ data precision
def data_precision(X, scale=None, share=0.6):
    """Relative precision of the coordinates (half a unit in the last significant digit
    present, over the model scale): about 10⁻⁷ for a file with 6–7 digits, machine epsilon
    for computed data.

    The digits are those of most coordinates (at least ``share`` of them, up to 12
    significant digits): a drawing's vertices carry its digits, while the points where
    its lines cross are computed from them and carry all 16 — they are no more precise
    than the lines they come from.

    Coordinates that went through single precision (most of them exactly representable as
    float32 although they carry more than 7 decimal digits: Origami Simulator's FOLD export
    writes float32 values with 17 digits) are no more precise than float32: half a float32
    unit in the last place."""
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
        ok = np.abs(m - np.round(m)) <= tol.DIGIT_MATCH
        if ok.all() or (digits <= 12 and ok.mean() >= share):
            # ≤ 3 significant digits: small integers / simple fractions, taken as exact
            worst = float(np.max(0.5 * unit[ok])) if digits > 3 else 0.0
            break
    else:
        worst = float(np.max(np.abs(X))) * tol.EPS
    if digits > tol.FLOAT32_DIGITS:
        # more digits than single precision holds: were they written from float32 values?
        with np.errstate(over="ignore"):
            x32 = X.astype(np.float32)
        single = np.isfinite(x32) & (x32.astype(float) == X)
        if single.mean() >= share:
            worst = max(worst, float(np.max(0.5 * np.spacing(np.abs(x32[single])))))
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



def auto_rank_tol(prec):
    """Relative rank tolerance from the data precision: RANK_PER_PRECISION × precision
    (:mod:`freecad_origami.tolerances`), clipped to [RANK_TOL_MIN, RANK_TOL_MAX] (about 10⁻⁶
    for a file with 6 digits)."""
    return float(min(tol.RANK_TOL_MAX, max(tol.RANK_TOL_MIN, tol.RANK_PER_PRECISION * prec)))


def second_order_tol(prec):
    """Second-order residual (of the dimensionless forms) accepted as zero for data of
    relative precision ``prec``."""
    return float(max(tol.SECOND_ORDER_MIN, tol.SECOND_ORDER_PER_PRECISION * prec))


# ================================================================ locally flat vertices
def fans_by_degree(surface, X=None):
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


def locally_flat_vertices(surface, X=None, rel=tol.FLAT_VERTEX_REL):
    """Interior vertices whose foldlines are coplanar (their normal closure row vanishes
    identically, docs/method.md §4), and the unit normals of those planes.

    Returns (positions into ``surface.interior_vertices``, normals (k, 3))."""
    idx, normals = [], []
    for rows, fans, tv in fans_by_degree(surface, X):
        _, sv, Vt = np.linalg.svd(tv)
        flat = np.ones(len(rows), bool) if sv.shape[1] < 3 else \
            sv[:, 2] <= rel * np.maximum(sv[:, 0], tol.TINY)
        nrm = Vt[:, -1]
        idx.append(rows[flat])
        normals.append(nrm[flat])
    if not idx:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 3))
    idx, normals = np.concatenate(idx), np.concatenate(normals)
    order = np.argsort(idx, kind="stable")
    return idx[order].astype(np.int64), normals[order].reshape(-1, 3)



# ================================================================ first-order modes
#: the step a time limit names when it runs out in the sparse first order
FIRST_ORDER_STEP = "first order"


def sparse_small_singular(C, rank_tol, k0=16, block=False, budget=None):
    """Small singular values and right vectors of a sparse C (E_in > DENSE_MAX).

    :func:`~freecad_origami.core.sparse_spd.small_singular` (shift-invert ``eigsh`` on CᵀC
    just below zero, Rayleigh–Ritz SVD of C·Q) for every singular value below
    SPARSE_SEARCH_ABOVE_CUT × the cut. With ``block`` (the caller knows that about ``k0``
    singular values are zero, e.g. from the rows that vanish identically at flat vertices)
    block inverse iteration with that factor is tried first (:func:`_block_small_singular`),
    and the Lanczos search only when it does not settle. ``budget``
    (:class:`~freecad_origami.core.kinematics.Budget`, optional) is checked between the block
    iterations and before the Lanczos search (step 'first order').
    Returns (s_max, s ascending, V with matching columns).
    """
    from scipy.sparse.linalg import eigsh
    M = (C.T @ C).tocsc()
    try:  # σ_max only sets the relative cut: a loose estimate is enough
        lmax = float(eigsh(M, k=1, which="LA", tol=tol.EIGSH_SMAX_TOL, maxiter=500,
                           return_eigenvectors=False)[0])
    except Exception:  # no convergence: Gershgorin bound
        lmax = float(abs(M).sum(axis=1).max())
    smax = math.sqrt(max(lmax, 0.0))
    cut = rank_tol * smax
    sigma = -tol.SHIFT_BELOW_ZERO * max(lmax, tol.TINY)
    s_stop = tol.SPARSE_SEARCH_ABOVE_CUT * cut
    if block:
        found = _block_small_singular(C, M, k0, cut, s_stop, sigma, smax, budget)
        if found is not None:
            return (smax,) + found
    if budget is not None:
        budget.check(FIRST_ORDER_STEP, "before the shift-invert search for the small "
                                       "singular values")
    found = small_singular(C, k0=k0, s_stop=s_stop, sigma=sigma, k_max=2000, AtA=M)
    if found is None:
        raise OrigamiError("sparse analysis: more than 2000 small singular values; the "
                           "null space is too large for this version")
    return (smax,) + found


def _block_small_singular(C, M, k, cut, s_stop, sigma, smax, budget=None):
    """Block inverse iteration for the k smallest singular values of C: Y ← (CᵀC − σI)⁻¹ Y
    with one :class:`~freecad_origami.core.sparse_spd.SPDFactor` (σ slightly below 0),
    orthonormalised each time, then a Rayleigh–Ritz SVD of C·Q (s ascending, V), or None
    when it does not settle within BLOCK_ITERATIONS_MAX iterations or the block does not
    reach above ``s_stop`` (then the Lanczos search decides).

    A block of k vectors converges to the k smallest directions like ((λ_i − σ)/(λ_{k+1} −
    σ))ʲ: for a zero singular value against one above the rank cut that is ≤ 1e-2 per
    iteration, so two or three block solves (one factorisation, k right-hand sides at once)
    replace the hundreds of single solves and the Lanczos bookkeeping of ``eigsh`` with a
    subspace of 2k vectors (BoxPleatTessellation, 148 zero singular values: 0.5 s against
    2.9 s of CPU time). Settled means: at least BLOCK_ITERATIONS_MIN iterations, the number
    of Ritz values at or below ``cut`` unchanged from the previous iteration and every Ritz
    value up to ``s_stop`` within BLOCK_RITZ_STABLE (relative) of its previous value, so
    neither the count nor the values around the cut are still moving."""
    n = M.shape[0]
    k = int(min(max(k, 8), n - 1))
    if k <= 0 or 2 * k > n:
        return None
    F = SPDFactor(M - sigma * sp.identity(n, format="csc"))
    Q = np.random.default_rng(0).standard_normal((n, k))   # fixed: the same subspace every run
    gram_ok = cut > tol.BLOCK_GRAM_CUT * smax   # Gram eigenvalues resolve √eps · σ_max only
    prev = None
    for it in range(1, tol.BLOCK_ITERATIONS_MAX + 1):
        if budget is not None:
            budget.check(FIRST_ORDER_STEP, f"{it - 1} block inverse iteration(s) for the "
                                           f"small singular values done")
        Q, _ = np.linalg.qr(F.solve(Q))
        if it < tol.BLOCK_ITERATIONS_MIN - 1:
            continue
        CQ = C @ Q
        if gram_ok:
            ritz = np.sqrt(np.maximum(np.linalg.eigvalsh(CQ.T @ CQ), 0.0))
        else:
            ritz = np.linalg.svd(CQ, compute_uv=False)[::-1]
        if prev is not None:
            count, count0 = int(np.sum(ritz <= cut)), int(np.sum(prev <= cut))
            band = (ritz > cut) & (ritz <= s_stop)
            moving = np.abs(ritz[band] - prev[band]) > tol.BLOCK_RITZ_STABLE * ritz[band]
            if count == count0 and not np.any(moving):
                if ritz[-1] <= s_stop:
                    return None                 # the block is too small: Lanczos decides
                # the singular values and right vectors of CQ are those of its R factor
                # (CQ = Q₂R; U is not needed): half the work of the SVD of CQ itself
                _, sv, Wt = np.linalg.svd(np.linalg.qr(CQ, mode="r"), full_matrices=False)
                order = np.argsort(sv)
                return sv[order], Q @ Wt.T[:, order]
        prev = ritz
    return None


def modes_and_stresses(surface, rank_tol=tol.RANK_REL):
    """First-order modes N (E_in × m) and self-stresses W (rows × s) of the full C (3 rows per
    interior vertex, 6 per hole), dense; also the singular values and the rank."""
    C, _ = compatibility_matrix(surface, flat=False)
    fo = first_order(C, rank_tol, method="dense")
    return fo.modes, fo.stresses, fo.singular_values, fo.rank


@dataclass
class FirstOrder:
    """The first-order step: rank of C, the mode basis N (E_in × m, orthonormal columns), the
    self-stress basis W (rows × (rows − rank); None from the sparse backend), the singular
    values near the cut (descending), the gap ratio there, σ_max, the relative size of the
    largest singular value counted as zero (``null_sv``: the modes are null vectors only to
    that), and the backend used."""
    rank: int
    modes: np.ndarray
    stresses: np.ndarray | None
    around: list
    gap: float
    smax: float
    null_sv: float
    method: str
    singular_values: np.ndarray = field(default=None, repr=False)

    @property
    def n_modes(self):
        return int(self.modes.shape[1])


def first_order(C, rank_tol, method="auto", *, degenerate_rows=0, budget=None):
    """First-order modes and self-stresses of the compatibility matrix ``C`` at the relative
    rank tolerance ``rank_tol`` (refined to the clearest gap for the dense backend).

    ``method``: 'dense' (full SVD), 'sparse' (shift-invert, :func:`sparse_small_singular`;
    no self-stress basis) or 'auto' (dense up to :data:`DENSE_MAX` columns). The sparse
    backend starts its subspace just above the nullity's lower bound E_in − (rows −
    ``degenerate_rows``) (the rows that vanish identically do not count); its iterations
    check ``budget`` (optional), the dense SVD is one call."""
    if method not in ("auto", "dense", "sparse"):
        raise OrigamiError(f"first_order: method must be 'auto', 'dense' or 'sparse', "
                           f"got {method!r}")
    E_in = C.shape[1]
    if method == "auto":
        method = "dense" if E_in <= DENSE_MAX else "sparse"
    if method == "dense":
        A = C.toarray() if sp.issparse(C) else np.asarray(C, float)
        # a large SVD may use the idle cores (below DENSE_PARALLEL_MIN the process default,
        # one thread, holds and no limit is set)
        big = min(A.shape) >= threads.DENSE_PARALLEL_MIN
        with threads.dense(min(A.shape)) if big else contextlib.nullcontext():
            U, s, Vt = np.linalg.svd(A, full_matrices=True)
        rk = numerical_rank(s, rank_tol)
        r = rk.rank
        N = Vt[r:].T if E_in - r else np.zeros((E_in, 0))
        smax = float(s[0]) if len(s) else 0.0
        null_sv = float(s[r]) / smax if r < len(s) and smax > 0 else 0.0
        return FirstOrder(rank=int(r), modes=N, stresses=U[:, r:], around=rk.around,
                          gap=rk.gap, smax=smax, null_sv=null_sv, method="dense",
                          singular_values=s)
    # the degenerate rows vanish identically, so E_in − (rows − degenerate) bounds the
    # nullity from below: start the eigen-solver's subspace just above it (room for the 6
    # singular values above the cut that the report lists) instead of doubling up to it
    k0 = min(max(16, E_in - (C.shape[0] - int(degenerate_rows)) + 8), 2000)
    smax, sv, V = sparse_small_singular(C, rank_tol, k0=k0,
                                        block=degenerate_rows > 0, budget=budget)
    cut = rank_tol * smax
    m = int(np.sum(sv <= cut))
    gap = float(sv[m] / sv[m - 1]) if 0 < m < len(sv) and sv[m - 1] > 0 else math.inf
    lo = max(0, m - 6)
    around = sorted(sv[lo:m + 6].tolist(), reverse=True)
    null_sv = float(sv[m - 1]) / smax if m and smax > 0 else 0.0
    return FirstOrder(rank=int(E_in - m), modes=V[:, :m], stresses=None, around=around,
                      gap=gap, smax=float(smax), null_sv=null_sv, method="sparse",
                      singular_values=np.asarray(sv))


# ================================================ first-order modes as velocities
def hinge_rates_to_vertex_velocities(surface, rho_dot, X=None, root=0):
    """Vertex velocities (V, 3) of the hinge motion with fold-angle rates ``rho_dot`` (E_in,),
    panel ``root`` fixed.

    The panel twists are propagated over a spanning tree of the dual graph: across foldline
    (u, v) with f left of u→v, (ω_f − ω_g, v_f − v_g) = ρ̇ (t, x_u × t), t the unit direction
    u→v. A vertex's velocity is the mean over its panels of v_f + ω_f × x (they agree when
    ``rho_dot`` is a first-order mode).
    """
    X = surface.vertices if X is None else np.asarray(X, float)
    fl = surface.foldlines
    uv = surface.edges[fl]
    fp = surface.edge_panels[fl]
    rho_dot = np.asarray(rho_dot, float)
    t = X[uv[:, 1]] - X[uv[:, 0]]
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    lin = np.cross(X[uv[:, 0]], t)
    F = surface.n_panels
    nbrs = [[] for _ in range(F)]
    for k in range(len(fl)):
        f, g = fp[k]
        nbrs[f].append((g, k, -1.0))   # ξ_g = ξ_f − ρ̇ s
        nbrs[g].append((f, k, +1.0))   # ξ_f = ξ_g + ρ̇ s
    om = np.zeros((F, 3))
    vl = np.zeros((F, 3))
    seen = np.zeros(F, dtype=bool)
    seen[root] = True
    stack = [root]
    while stack:
        f = stack.pop()
        for g, k, sgn in nbrs[f]:
            if not seen[g]:
                seen[g] = True
                om[g] = om[f] + sgn * rho_dot[k] * t[k]
                vl[g] = vl[f] + sgn * rho_dot[k] * lin[k]
                stack.append(g)
    H = surface.halfedges
    hp = surface.halfedge_panel
    x = X[H[:, 0]]
    vel = vl[hp] + np.cross(om[hp], x)
    out = np.zeros_like(X)
    np.add.at(out, H[:, 0], vel)
    cnt = np.bincount(H[:, 0], minlength=len(X)).astype(float)
    cnt[cnt == 0] = 1.0
    return out / cnt[:, None]
