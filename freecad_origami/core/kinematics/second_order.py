"""Second-order hinge kinematics: the quadratic forms of the vertex and hole closures, the
real solutions of those quadratic systems on the first-order mode space (the second-order
folding directions, :class:`Branch`), from flat and partly flat (singular) states.

Along ρ(t) = tρ̇ + ½t²ρ̈ a fan closes to second order iff Σ ρ̈_i t_i + Σ_{i<j} ρ̇_i ρ̇_j
t_i × t_j = 0; a first-order mode extends to second order iff ωᵀ q(ρ̇) = 0 for every
self-stress ω (the stress test). At a *flat* vertex the normal row of C vanishes and this
condition is Tachi's Eq. 9 (zero signed area): only first-order modes satisfying it count.
The real solutions are found by a bounded multi-start Gauss–Newton
(:func:`quadratic_cone_branches`); each is a :class:`Branch` with its local dimension
(``tangent_dim``) and its agreement with the M/V signs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ... import tolerances as tol
from . import hinge
from ..linalg import largest_entry
from ..sparse_spd import SPDFactor
from .budget import Budget
from .closure_forms import ClosureForms, closure_row_groups
from .hinge import (auto_rank_tol, compatibility_matrix, fans_by_degree,
                    locally_flat_vertices, modes_and_stresses, second_order_tol,
                    sparse_small_singular, surface_precision)

__all__ = ["Branch", "BranchSearch", "vertex_second_order_forms", "hole_second_order_forms",
           "second_order_forms", "degenerate_hole_rows", "quadratic_cone_branches",
           "cone_branches_local", "flat_branches", "singular_branches", "FORMS_MAX",
           "projected_stress_forms", "branch_order"]

#: largest number of entries of the dense second-order forms (q × m × m) the dense
#: classification builds (≈ 160 MB); above it Eq. 9 is evaluated vertex by vertex
FORMS_MAX = 20_000_000


# ================================================================== typed records
@dataclass
class Branch:
    """One second-order folding direction.

    ``rates`` (E_in,) fold-angle rates with max |rate| = 1, ``residual`` of the second-order
    conditions there (relative to the forms' size), ``tangent_dim`` the local dimension of
    the second-order cone (the finite DOF estimate of that branch), ``sign_agreement`` the
    fraction of guided foldlines whose sign matches the guide."""
    rates: np.ndarray = field(repr=False)
    residual: float
    tangent_dim: int
    sign_agreement: float = 1.0

    def to_dict(self, rates=False):
        """JSON-ready; the rates only when asked (they are E_in numbers)."""
        d = {"residual": float(self.residual), "tangent_dim": int(self.tangent_dim),
             "sign_agreement": float(self.sign_agreement)}
        if rates:
            d["rates"] = [float(x) for x in self.rates]
        return d


@dataclass
class BranchSearch:
    """What a second-order search found: the branches (best sign agreement first), the
    smallest residual reached (how far from second-order flexible a rigid pattern is), the
    dimension of the mode space searched and what the bounded search used (``search``:
    starts, iterations, budget, why it stopped)."""
    first_order_modes_raw: int
    branches: list = field(default_factory=list)
    min_residual: float | None = None
    search: dict = field(default_factory=dict)
    #: the point of smallest residual when no branch was found (a candidate direction, not a
    #: branch: its residual is above the tolerance)
    closest: Branch | None = None


# ========================================================== second-order forms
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
    out = [None] * len(surface.interior_vertices)
    for rows, ks, A in _vertex_groups(surface, X):
        for j, r in enumerate(rows):
            out[r] = (ks[j], A[j].copy())
    return out


def _vertex_groups(surface, X=None):
    """The vertex forms batched by degree: (positions into interior_vertices (k,), foldline
    positions (k, n), A (k, 3, n, n)) per degree n (see :func:`vertex_second_order_forms`)."""
    pos = np.full(len(surface.edges), -1, dtype=np.int64)
    pos[surface.foldlines] = np.arange(len(surface.foldlines))
    he = surface.halfedge_edge
    out = []
    for rows, fans, tv in fans_by_degree(surface, X):
        n = fans.shape[1]
        cr = np.cross(tv[:, :, None, :], tv[:, None, :, :])          # (k, n, n, 3)
        upper = np.triu(np.ones((n, n)), 1)[None, :, :, None]
        A = 0.5 * (cr * upper + np.transpose(cr * upper, (0, 2, 1, 3)))
        out.append((rows, pos[he[fans]], np.ascontiguousarray(np.transpose(A, (0, 3, 1, 2)))))
    return out


def hole_second_order_forms(surface, X=None):
    """Second-order terms of the hole closures (docs/method.md §3 taken to second order).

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


def second_order_forms(surface, modes, stresses=None, X=None, rel_flat=tol.FLAT_VERTEX_REL,
                       factored=False):
    """Quadratic forms on the first-order mode coordinates c (ρ̇ = N c).

    * ``trivial`` (k, m, m): the second-order term along every row of C that vanishes
      identically — the normal at each locally flat vertex (Eq. 9) and, per hole, the
      directions orthogonal to all its twists (3 of them when the surface is flat). A mode
      violating one of these is a spurious flat mode.
    * ``stress`` (s, m, m): ωᵀ q(N c) for each self-stress ω (left null vector of C, rows
      in C's order): the second-order stress test.

    With ``factored`` both are :class:`~.closure_forms.ClosureForms` (the same forms kept as
    coefficients over the closure rows, never m × m per form; :func:`quadratic_cone_branches`
    takes them as they are), else dense arrays.
    """
    N = np.asarray(modes, float)
    m = N.shape[1]
    vgroups = _vertex_groups(surface, X)
    hforms = hole_second_order_forms(surface, X) if surface.holes else []
    nvert = len(surface.interior_vertices)
    n_rows = 3 * nvert + 6 * len(hforms)
    groups = closure_row_groups(vgroups, hforms, nvert)
    # the trivial forms: coefficients (normal of a flat vertex, a hole's vanishing directions)
    # over the closure rows
    ri, ci, vals = [], [], []
    flat_idx, normals = locally_flat_vertices(surface, X, rel_flat)
    for k, (i, nrm) in enumerate(zip(flat_idx, normals)):
        ri += [k] * 3
        ci += [3 * int(i) + a for a in range(3)]
        vals += [float(x) for x in nrm]
    k = len(flat_idx)
    for hi, (ks, A, xi) in enumerate(hforms):
        r0 = 3 * nvert + 6 * hi
        if len(ks):
            _, sv, Vt = np.linalg.svd(xi, full_matrices=True)
            rank = int(np.sum(sv > rel_flat * max(float(sv[0]), tol.TINY)))
            dirs = Vt[rank:]
        else:
            dirs = np.eye(6)
        for d in dirs:
            ri += [k] * 6
            ci += list(range(r0, r0 + 6))
            vals += [float(x) for x in d]
            k += 1
    L_triv = sp.csr_matrix((vals, (ri, ci)), shape=(k, n_rows))
    trivial = ClosureForms(groups, N, [L_triv], n_rows)
    if stresses is None or np.size(stresses) == 0:
        L_stress = np.zeros((0, n_rows))
    else:
        L_stress = np.ascontiguousarray(np.asarray(stresses, float)[:n_rows].T)
    stress = ClosureForms(groups, N, [L_stress], n_rows)
    stress._groups = trivial._groups           # the same rows: one copy of N per row
    if factored:
        return trivial, stress
    both = trivial.stack(stress).dense()          # one pass over the rows' forms
    return both[:len(trivial)], both[len(trivial):]


def _closure_vectors(surface, N, X=None):
    """The second-order terms of every closure row of C (3 per interior vertex, 6 per hole,
    in C's row order) on the mode coordinates: B (rows, m, m) with q(N c) = B[:, i, j] c_i
    c_j (batched by degree); and the hole forms."""
    m = N.shape[1]
    hforms = hole_second_order_forms(surface, X) if surface.holes else []
    nvert = len(surface.interior_vertices)
    B = np.zeros((3 * nvert + 6 * len(hforms), m, m))
    for r, ks, A in closure_row_groups(_vertex_groups(surface, X), hforms, nvert):
        NK = N[ks]                               # (k, d, m): two products, O(d m²) per row
        B[r] = np.matmul(np.swapaxes(NK, 1, 2)[:, None],
                         np.matmul(A, NK[:, None])).reshape(-1, m, m)
    return B, hforms


def projected_stress_forms(surface, C, modes, smax, X=None):
    """The stress test without a self-stress basis (for the sparse first order): a mode
    combination c extends to second order iff ωᵀ q(N c) = 0 for every self-stress ω, i.e.
    iff the closure vectors' second-order term q lies in the range of C. So the closure
    vectors B (:func:`_closure_vectors`) are projected on the left null space of C by sparse
    least squares — R = B − C Y with Y the minimum-norm solution of C Y ≈ B (one
    factorisation of CᵀC + μI, μ = SHIFT_BELOW_ZERO · σ_max², one refinement step, the
    modes projected out) — and the forms are an orthonormal basis of what is left:
    Uₖᵀ R for the left singular vectors of R above PROJECTED_FORM_DROP × its largest
    singular value. They have the solutions of the dense ``stress`` forms of
    :func:`second_order_forms` (Σₖ (Uₖᵀ q)² = |P_W q|² = Σ (ωᵀ q)² over an orthonormal W).
    Returns (k, m, m) symmetric forms."""
    N = np.asarray(modes, float)
    m = N.shape[1]
    B, _ = _closure_vectors(surface, N, X)
    P = B.reshape(B.shape[0], m * m)
    if P.shape[0] == 0 or not np.any(P):
        return np.zeros((0, m, m))
    C = sp.csr_matrix(C)
    M = (C.T @ C).tocsc()
    F = SPDFactor(M + tol.SHIFT_BELOW_ZERO * max(float(smax) ** 2, tol.TINY)
                  * sp.identity(M.shape[0], format="csc"))
    Y = F.solve(np.asarray(C.T @ P))
    Y -= N @ (N.T @ Y)
    Y += F.solve(np.asarray(C.T @ (P - C @ Y)))          # one refinement step
    Y -= N @ (N.T @ Y)
    R = P - C @ Y
    U, sv, _ = np.linalg.svd(R, full_matrices=False)
    if len(sv) == 0 or sv[0] <= 0:
        return np.zeros((0, m, m))
    keep = sv > tol.PROJECTED_FORM_DROP * sv[0]
    forms = (U[:, keep].T @ R).reshape(-1, m, m)
    return 0.5 * (forms + np.transpose(forms, (0, 2, 1)))


def degenerate_hole_rows(surface, X=None, rel=tol.FLAT_VERTEX_REL):
    """Number of hole rows of C that vanish identically (6 − rank of each hole's twists)."""
    n = 0
    for ks, A, xi in hole_second_order_forms(surface, X) if surface.holes else []:
        if len(ks) == 0:
            n += 6
            continue
        sv = np.linalg.svd(xi, compute_uv=False)
        n += 6 - int(np.sum(sv > rel * max(float(sv[0]), tol.TINY)))
    return n


# ================================================== real solutions of the quadratic forms
def _solve_quadratic_cone(Q, c0, iters=40, tol_q=tol.CONE_CONVERGED, budget=None,
                          step="second order"):
    """Levenberg–Marquardt for cᵀ Q_v c = 0 (all v), |c| = 1, from c0.

    Each step is the damped minimum-norm Gauss–Newton step in the tangent space of the
    sphere, from an SVD of the projected Jacobian: δ = −Σ_i s_i/(s_i² + μ²) v_i u_iᵀ q. The
    damping μ never falls below CONE_DAMPING_MIN·s_max, so a rank-deficient Jacobian (more unknowns
    than independent forms, the usual case) is never inverted where it is singular — the
    step stays bounded. (On a family of solutions, a cone of dimension ≥ 2, the point reached
    still depends on rounding: directions whose singular values are rounding-sized get
    weights s/(s² + μ²) of the order of the real ones.) ``Q`` is a (forms, m, m) array or
    :class:`~.closure_forms.ClosureForms`. Returns (c, max|q|, iterations)."""
    resid = _residual_function(Q)
    c = np.asarray(c0, float) / np.linalg.norm(c0)

    q, Qc = resid(c)
    f = float(q @ q)
    lam = tol.CONE_DAMPING_START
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
            mu = max(lam, tol.CONE_DAMPING_MIN) * s[0]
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
            lam = min(lam * 10, tol.CONE_DAMPING_MAX)
        if not improved:
            break
    return c, (float(np.max(np.abs(q))) if len(q) else 0.0), it


def _residual_function(Q):
    """c ↦ (q, Q c) with q_k = cᵀ Q_k c, for a dense (forms, m, m) array or ClosureForms."""
    if isinstance(Q, ClosureForms):
        return Q.evaluator()
    Q = np.asarray(Q, float)
    nq, m = Q.shape[0], Q.shape[1]
    Qf = Q.reshape(nq * m, m)

    def resid(c):
        Qc = (Qf @ c).reshape(nq, m)
        return Qc @ c, Qc
    return resid


def quadratic_cone_branches(Q, N, *, guide=None, n_starts=None, seed=0,
                            rel=tol.SECOND_ORDER_MIN,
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
    out = BranchSearch(int(m), search={"starts": 0, "iterations": 0,
                                       "stopped_because": "nothing to search"})
    if m == 0:
        return out
    if isinstance(Q, ClosureForms):
        active = Q.max_abs_exceeds(rel)
    else:
        Q = np.asarray(Q, float).reshape(-1, m, m)
        active = bool(Q.size) and max(float(Q.max()), -float(Q.min())) > rel
    # (the forms are O(1) when active)
    g = None
    if guide is not None:
        g = np.asarray(guide, float).ravel()
        if not np.any(g != 0):
            g = None
    if len(Q) == 0 or not active:
        # no second-order condition: every first-order direction is a second-order one
        c = N.T @ g if g is not None and np.linalg.norm(N.T @ g) > 0 else np.eye(m)[0]
        out.branches.append(_branch(N, c / np.linalg.norm(c), 0.0, int(m), g))
        out.min_residual = 0.0
        out.search["stopped_because"] = "no active second-order condition"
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
    resid = _residual_function(Q)
    best_res, best_c = math.inf, None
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
        if res < best_res:
            best_res, best_c = res, c
        new = res <= rel and not any(abs(float(c @ c2)) > 1 - tol.SAME_DIRECTION
                                      for c2, _, _ in found)
        if new:
            Jq = 2.0 * resid(c)[1]
            sv = np.linalg.svd(Jq, compute_uv=False)
            rk = int(np.sum(sv > max(tol.CONE_RANK_MIN, 0.1 * rel)))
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
    out.min_residual = float(best_res)
    if best_c is not None and not found:
        out.closest = _branch(N, best_c, best_res, 0, g)
    out.search = {"starts": int(starts), "iterations": int(used),
                  "iteration_budget": int(max_it), "max_starts": int(total),
                  "stopped_because": stopped, "step": step}
    budget.searches.append(dict(out.search, forms=int(len(Q)), modes=int(m)))
    branches = [_branch(N, c, res, d, g) for c, res, d in found]
    branches.sort(key=branch_order)
    out.branches = branches
    return out


def _branch(N, c, res, dim, g):
    """The Branch of the mode combination c, oriented deterministically: the sign that
    agrees with the guide ``g`` on more guided foldlines (rates that are zero to
    BRANCH_ZERO_RATE do not vote: their sign is rounding); when both orientations agree
    equally, or without a guide, the driver (:func:`~freecad_origami.core.linalg.
    largest_entry`: the largest |rate|, lowest index among ties) folds the way its guide says
    (valley +), or positively where it has none. Nothing here depends on the sign LAPACK
    gave c."""
    rate = N @ c
    rate = rate / np.max(np.abs(rate))
    tiny = np.abs(rate) <= tol.BRANCH_ZERO_RATE
    sgn = np.where(tiny, 0.0, np.sign(rate))
    k = largest_entry(rate)
    vote = float(sgn @ np.sign(g)) if g is not None else 0.0
    lead = g[k] if g is not None and g[k] != 0 else 1.0
    if vote < 0 or (vote == 0 and rate[k] * lead < 0):
        rate, sgn = -rate, -sgn
    agree = 1.0
    if g is not None:
        m_ = g != 0
        ok = (sgn == np.sign(g)) | tiny
        agree = float(np.mean(ok[m_]))
    return Branch(rates=rate, residual=float(res), tangent_dim=int(dim), sign_agreement=agree)


def branch_order(b):
    """Sort key of the branches a search returns: the best sign agreement first, then
    (equal agreement) the rates themselves, rounded to BRANCH_TIE_REL and compared
    lexicographically, largest first — a rule on the branches' own numbers. The residual,
    which used to break the tie, is round-off (every accepted one is below the tolerance)
    and put simpleVertex.svg's two 3-of-4 branches in a different order with numpy 1.24 and
    2.x."""
    digits = int(round(-math.log10(tol.BRANCH_TIE_REL)))
    return (-b.sign_agreement,) + tuple(-np.round(np.asarray(b.rates, float), digits) + 0.0)




def cone_branches_local(surface, N, vertices, normals, *, guide=None, n_starts=12, seed=0,
                        rel=tol.SECOND_ORDER_MIN, iters=40, budget=None):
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
        if len(blocks) == 1:            # one degree (a box pleat, a Miura): no scatter
            _, K, A, NK = blocks[0]
            uk = u[K]
            Au = np.einsum("nij,nj->ni", A, uk)
            return (np.einsum("ni,ni->n", uk, Au),
                    np.matmul((2.0 * Au)[:, None, :], NK)[:, 0, :])
        q, J = np.empty(len(sel)), np.empty((len(sel), m))
        for rs, K, A, NK in blocks:
            uk = u[K]
            Au = np.einsum("nij,nj->ni", A, uk)
            q[rs] = np.einsum("ni,ni->n", uk, Au)
            J[rs] = np.matmul((2.0 * Au)[:, None, :], NK)[:, 0, :]
        return q, J

    g = None if guide is None or not np.any(np.asarray(guide) != 0) else \
        np.asarray(guide, float)
    rng = np.random.default_rng(seed)
    starts = ([N.T @ g] if g is not None and np.linalg.norm(N.T @ g) > 0 else []) + \
        [rng.standard_normal(m) for _ in range(n_starts)]
    out = BranchSearch(int(m))
    found, best, best_c = [], math.inf, None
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
        lam = tol.CONE_DAMPING_START
        for _ in range(iters):
            if used >= max_it:
                break
            budget.check("second order (Eq. 9)", "in the search for second-order folding "
                         "directions (batched forms)")
            if np.max(np.abs(q)) < tol.CONE_CONVERGED:
                break
            used += 1
            # J projected onto the tangent of |c| = 1: Jt = J − a cᵀ, a = J c
            # damped Gauss–Newton, the damping never below LOCAL_CONE_DAMPING_MIN of the mean
            # curvature (the normal matrix is singular when there are more modes than forms)
            lam = max(lam, tol.LOCAL_CONE_DAMPING_MIN)
            a = J @ c
            if nq < m:
                Jt = J - np.outer(a, c)
                K = Jt @ Jt.T
                mu = lam * (np.trace(K) / max(nq, 1) + tol.TINY)
                step = -(Jt.T @ np.linalg.solve(K + mu * np.eye(nq), q))
            else:
                # JtᵀJt = JᵀJ − b cᵀ − c bᵀ + (aᵀa) c cᵀ with b = Jᵀa, and Jtᵀq = Jᵀq −
                # (aᵀq) c: the tall (forms × modes) Jt is never formed
                b, aa = J.T @ a, float(a @ a)
                Mm = J.T @ J - np.outer(b, c) - np.outer(c, b) + aa * np.outer(c, c)
                mu = lam * (np.trace(Mm) / m + tol.TINY)
                step = -np.linalg.solve(Mm + mu * np.eye(m), J.T @ q - float(a @ q) * c)
            cn = c + step - c * float(c @ step)
            cn /= np.linalg.norm(cn)
            qn, Jn = resid_jac(cn)
            if qn @ qn < q @ q:
                c, q, J, lam = cn, qn, Jn, lam / 10
            else:
                lam *= 10
                if lam > tol.LOCAL_CONE_DAMPING_MAX:
                    break
        res = float(np.max(np.abs(q)))
        if res < best:
            best, best_c = res, c
        if res <= rel and not any(abs(float(c @ c2)) > 1 - tol.SAME_DIRECTION for c2 in found):
            found.append(c)
            sv = np.linalg.svd(J, compute_uv=False)
            dims.append(int(m - np.sum(sv > max(tol.CONE_RANK_MIN, 0.1 * rel))))
            out.branches.append(_branch(N, c, res, dims[-1], g))
            since_new = 0
        else:
            since_new += 1
        if found and since_new >= 6:
            stopped = "6 starts in a row found no new branch"
            break
        if len(found) >= 4 and all(d >= 2 for d in dims):
            stopped = "4 points found on a cone of dimension ≥ 2"
            break
    out.branches.sort(key=branch_order)
    out.min_residual = float(best)
    if best_c is not None and not found:
        out.closest = _branch(N, best_c, best, 0, g)
    out.search = {"starts": int(n_done), "iterations": int(used),
                     "iteration_budget": int(max_it), "max_starts": int(len(starts)),
                  "stopped_because": stopped, "method": "batched Eq. 9 forms",
                  "step": "second order (Eq. 9)"}
    budget.searches.append(dict(out.search, forms=int(nq), modes=int(m)))
    return out



def flat_branches(surface, *, guide=None, modes=None, stresses=None, n_starts=None, seed=0,
                  rel=tol.SECOND_ORDER_MIN, rank_tol=tol.RANK_REL):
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
    BranchSearch: ``first_order_modes_raw`` (m), ``branches`` (:class:`Branch` records,
    best sign agreement first), ``min_residual`` (smallest residual found relative to the
    forms' size: how far from second-order flexible a rigid pattern is), ``search``.
    """
    if modes is None or stresses is None:
        N, W, _, _ = modes_and_stresses(surface, rank_tol)
        modes = N if modes is None else modes
        stresses = W if stresses is None else stresses
    trivial, stress = second_order_forms(surface, modes, stresses, factored=True)
    Q = trivial.stack(stress) if len(stress) else trivial
    return quadratic_cone_branches(Q, modes, guide=guide, n_starts=n_starts, seed=seed,
                                   rel=rel)


def singular_branches(surface, *, guide=None, seed=0, rank_tol=None, n_starts=None,
                      rel=None):
    """Second-order branches of a flat or partly flat state, dense (:func:`flat_branches`)
    for up to :data:`~freecad_origami.core.kinematics.hinge.DENSE_MAX` foldlines, else
    sparse (Eq. 9 at the locally flat vertices only; the stress test of non-trivial
    self-stresses is skipped).

    ``rank_tol`` and ``rel`` (the second-order residual accepted) default to what the
    data's precision allows, as in :func:`freecad_origami.core.analysis.analyze`: a drawing with 3 decimals is
    flat-foldable only to its precision."""
    prec = surface_precision(surface)
    if rank_tol is None:
        rank_tol = auto_rank_tol(prec)
    if rel is None:
        rel = second_order_tol(prec)
    E_in = len(surface.foldlines)
    if E_in <= hinge.DENSE_MAX:          # read at call time (the benchmark raises it)
        N, W, _, _ = modes_and_stresses(surface, rank_tol)
        m = N.shape[1]
        n_flat = len(locally_flat_vertices(surface, rel=max(rank_tol, tol.FLAT_VERTEX_REL))[0])
        if (n_flat + 6 * len(surface.holes) + W.shape[1]) * m * m <= FORMS_MAX:
            return flat_branches(surface, guide=guide, seed=seed, modes=N, stresses=W,
                                 n_starts=n_starts, rel=rel)
        V = N
    else:
        C, _ = compatibility_matrix(surface, flat=False)
        smax, sv, V = sparse_small_singular(C, rank_tol)
        m = int(np.sum(sv <= rank_tol * smax))
        V = V[:, :m]
    idx, normals = locally_flat_vertices(surface, rel=max(rank_tol, tol.FLAT_VERTEX_REL))
    return cone_branches_local(surface, V, idx, normals, guide=guide, seed=seed,
                                n_starts=12 if n_starts is None else n_starts, rel=rel)


