"""Solvers of paper §3: the two-step initial solution (the drag step: :mod:`.drag`).

Everything works in *normalised* variables ζ = z / D with D = [ℓ_ref (3V), α (E_in)]
(:attr:`DesignState.variable_scale`) and with the dimensionless residuals of
:mod:`freecad_origami.core.constraints`, so one tolerance (``RESIDUAL_REL``) and one metric serve
models of any size.

Initial solution (:func:`initial_solution`)
-------------------------------------------
Paper §3: (1) minimise U over W with X fixed, (2) minimise over X and W together. Both steps
use a sparse Levenberg–Marquardt iteration (:func:`_levenberg_marquardt`) on the stacked
residuals: hard rows (Eq. 11 / Eq. 10, hole closure, planarity, …) and the Eq. 12 margin rows
max(0, 1 − s_e w_e/α). The margin rows are piecewise linear, so Gauss–Newton on them *is* an
active-set method: each step solves the least-squares problem with the currently violated
margins as equations, and the set settles after a few steps. Each step solves
(JᵀJ + λ diag(JᵀJ)) δ = −Jᵀ r with a sparse LDLᵀ (:mod:`~freecad_origami.core.sparse_spd`); on the problem sizes
of interest (≤ 10⁴ variables) this converges to machine precision in far fewer iterations than
conjugate gradients (used in the paper) or scipy's ``least_squares(trf, lsmr)``, whose inexact
steps stall around U ≈ 1e-16. Step 1 is linear in W (except the quadratic area rows of Eq. 10),
so it converges in a handful of iterations. Step 2 adds the soft closeness term
μ Σ |x_v − x_v⁰|²/ℓ² whose weight decays stage by stage (``closeness``·``decay``^k) down to 0,
with the scale fixed (docs/method.md §14.6); a final rank-truncated Gauss–Newton projection
(the same as the drag step's corrector) brings the hard residuals to ≤ ``tol``. If the last
stage stalls at a positive U (no flexible configuration near the start, docs/method.md §14.9) the result
says so: ``success=False`` and the reached ``U``.

"""
from __future__ import annotations

import dataclasses
import time

import numpy as np
import scipy.sparse as sp

from ..errors import SolverError
from ..results import Result
from .. import threads
from .. import tolerances as tol
from . import constraints as cs
from .linalg import numerical_rank
from .sparse_spd import DENSE_MAX, SPDFactor
# the drag step lives in core/drag.py; its public names (and the private ones tests and
# callers use) are re-exported here so every existing import keeps working
from .drag import (LINEAR_SOLVERS, MAX_CHORD_ITERATIONS, MinNormSolver, StepResult,  # noqa: F401
                   _DRAG_REFINE, _check_linear_solver, _margin_rescale,
                   _newton, _scaled_jacobian, _solver_key, _stacked_residual, _through_180,
                   drag_step, rotation, translation)

__all__ = ["SolveResult", "StepResult", "initial_solution", "drag_step", "translation",
           "rotation", "MinNormSolver", "weight_modes"]


@dataclasses.dataclass
class SolveResult(Result):
    """Result of :func:`initial_solution` (a :class:`~freecad_origami.results.Result`).

    ``x`` (z vector), ``state`` (DesignState), ``success``, ``message``, ``U`` (dimensionless
    objective), ``residual`` (max |hard row|), ``equilibrium_residual`` (max |Eq. 11/10 row|),
    ``margin_ok``, ``nit`` (total LM iterations; also readable as ``iterations``), ``steps``
    (1 or 2), ``rank`` (numerical rank of the hard-constraint Jacobian at the result),
    ``time``, ``history`` (list of (stage, μ, U[, iterations])), ``linear_solver`` (the
    factorisation asked for).
    """
    x: np.ndarray = None
    state: object = None
    U: float = float("nan")
    residual: float = float("nan")
    equilibrium_residual: float = float("nan")
    margin_ok: bool = False
    nit: int = 0
    steps: int = 0
    rank: object = None
    time: float = 0.0
    history: list = dataclasses.field(default_factory=list)
    linear_solver: str = "auto"

    _json_exclude = ("x", "state")

    @property
    def iterations(self):
        """The total LM iterations (``nit``)."""
        return self.nit



def _normal_matrix(J, linear_solver="auto"):
    """JᵀJ as (A, U) with JᵀJ = A + U Uᵀ: the sparse part A from the ordinary rows and a thin
    dense U (n × k) from the k *dense* rows — rows touching more than max(32, 4 √n) columns,
    e.g. the scale fix, whose Jacobian row involves every vertex — when n exceeds
    :data:`~freecad_origami.core.sparse_spd.DENSE_MAX` (below, JᵀJ is factorised densely). Left in A, one such row would
    make the whole 3V × 3V block of JᵀJ dense (7 GB at 10,000 vertices); kept apart it costs
    k extra solves (Sherman–Morrison–Woodbury, :func:`_solve_low_rank_update`). U is None
    when there is no dense row."""
    J = sp.csr_matrix(J)
    n = J.shape[1]
    nnz = np.diff(J.indptr)
    dense = nnz > max(32.0, 4.0 * np.sqrt(max(n, 1)))
    if n <= DENSE_MAX or linear_solver == "dense" or not dense.any():
        # small (or asked for): one dense Cholesky of JᵀJ is exact
        return (J.T @ J).tocsc(), None
    Js = J[~dense]
    return (Js.T @ Js).tocsc(), J[dense].T.toarray()


def _solve_low_rank_update(factor, M, U, b, refine=2):
    """(M + U Uᵀ)⁻¹ b from a factorisation of M (Sherman–Morrison–Woodbury).

    When the dense rows are what makes M + U Uᵀ regular (the scale row fixes the one
    direction that M only holds through the LM damping), the formula cancels large terms and
    loses about cond(M)·eps; ``refine`` sweeps of iterative refinement on the full matrix
    (one solve each) recover the accuracy."""
    y = factor.solve(b)
    if U is None:
        return y
    Y = factor.solve(U)
    S = np.eye(U.shape[1]) + U.T @ Y

    def apply_inverse(v, Mv=None):
        w = factor.solve(v) if Mv is None else Mv
        return w - Y @ np.linalg.solve(S, U.T @ w)

    x = apply_inverse(b, y)
    for _ in range(int(refine)):
        x = x + apply_inverse(b - (M @ x + U @ (U.T @ x)))
    return x


def _levenberg_marquardt(fun, jac, zeta, free, *, max_iter=100, U_tol=tol.LM_U_TOL,
                         rel_tol=tol.LM_STALL_REL, lam=tol.LM_LAMBDA0, linear_solver="auto"):
    """Sparse LM in normalised variables. ``fun(ζ) -> r``, ``jac(ζ) -> sparse J`` (all columns);
    only the columns in ``free`` (bool mask) move. Returns (ζ, U, iterations, converged, stalled)."""
    zeta = zeta.copy()
    r = fun(zeta)
    U = float(r @ r)
    it = 0
    small = 0
    free_idx = np.flatnonzero(free)
    for it in range(1, max_iter + 1):
        if U <= U_tol:
            return zeta, U, it - 1, True, False
        J = jac(zeta).tocsc()[:, free_idx]
        g = J.T @ r
        A, Ud = _normal_matrix(J, linear_solver)
        d = A.diagonal() if Ud is None else A.diagonal() + np.einsum("ij,ij->i", Ud, Ud)
        dmax = float(d.max()) if d.size else 1.0
        Dg = np.maximum(d, tol.LM_DIAG_FLOOR_REL * max(dmax, tol.TINY))
        accepted = False
        while lam < tol.LM_LAMBDA_MAX:
            M = (A + sp.diags(lam * Dg)).tocsc()
            try:
                # M is symmetric positive definite: LDLᵀ, nested-dissection ordering
                # (computed once: every iteration has the same pattern)
                step = -_solve_low_rank_update(SPDFactor(M, method=linear_solver), M,
                                               Ud, g)
            except (RuntimeError, np.linalg.LinAlgError):
                lam *= 10
                continue
            zt = zeta.copy()
            zt[free_idx] += step
            rt = fun(zt)
            Ut = float(rt @ rt)
            if np.isfinite(Ut) and Ut < U:
                dec = (U - Ut) / max(U, tol.TINY)
                zeta, r, U = zt, rt, Ut
                lam = max(lam / 10.0, tol.LM_LAMBDA_MIN)
                accepted = True
                small = small + 1 if dec < rel_tol else 0
                break
            lam *= 8.0
        if not accepted:
            return zeta, U, it, U <= U_tol, True
        if small >= 3:
            return zeta, U, it, U <= U_tol, True
    return zeta, U, it, U <= U_tol, False


# --------------------------------------------------------------------- initial solution
def initial_solution(state, *, closeness=tol.CLOSENESS_START, decay=tol.CLOSENESS_DECAY,
                     min_closeness=tol.CLOSENESS_MIN,
                     max_iter=200, stage_iter=8, tol_residual=tol.RESIDUAL_REL,
                     rank_rel=tol.DRAG_RANK_REL, step2=True, vertex_weights=None,
                     linear_solver="auto"):
    """Paper §3 two-step initial solution. Returns a :class:`SolveResult`.

    Step 1: minimise U over W with X fixed (sparse LM = active-set least squares).
    If every hard residual is then ≤ ``tol_residual`` (e.g. a triangulated disk, 3V < E),
    step 2 is skipped. Step 2: minimise U + μ Σ|x − x⁰|²/ℓ² over X and W, μ = ``closeness``,
    ``closeness``·``decay``, … down to ``min_closeness`` then 0, followed by a rank-truncated
    Gauss–Newton projection onto the hard constraints and the W rescaling that keeps Eq. 12.
    Success requires max |hard residual| ≤ ``tol_residual`` and all margins held.
    ``stage_iter`` caps the LM iterations of each closeness stage (they need not converge; the
    last, μ = 0, stage gets ``max_iter``). ``vertex_weights`` (V,) weights the closeness term
    per vertex (weighted closeness to the original shape). ``linear_solver``: ``"auto"``,
    ``"dense"`` or ``"sparse"``, how the LM normal equations and K = C Cᵀ + ε² I are
    factorised (:class:`~freecad_origami.core.sparse_spd.SPDFactor`; ``"dense"`` is the
    reference the benchmark compares against).
    """
    with threads.single():
        return _initial_solution(state, closeness, decay, min_closeness, max_iter, stage_iter,
                                 tol_residual, rank_rel, step2, vertex_weights,
                                 _check_linear_solver(linear_solver))


def _initial_solution(state, closeness, decay, min_closeness, max_iter, stage_iter,
                      tol_residual, rank_rel, step2, vertex_weights, linear_solver):
    t0 = time.perf_counter()
    D = state.variable_scale
    z0 = state.z
    zeta = z0 / D
    V3 = 3 * state.n_vertices
    hard = state.constraints
    margin = state.margin
    history = []
    total_it = 0

    def make(extra):
        cl = hard + [margin] + extra
        fun = lambda q: _stacked_residual(cl, q * D)
        jac = lambda q: _scaled_jacobian(state, q * D, cl, D)
        return fun, jac

    # ---- step 1: W only
    wdep = [c for c in hard if isinstance(c, (cs.Equilibrium, cs.HoleClosure,
                                              cs.FlatSecondOrder))]
    cl1 = wdep + [margin]
    fun1 = lambda q: _stacked_residual(cl1, q * D)
    jac1 = lambda q: _scaled_jacobian(state, q * D, cl1, D)
    free = np.zeros(len(zeta), dtype=bool)
    free[V3:] = True
    if free.any() and cl1:
        zeta, U1, it1, _, _ = _levenberg_marquardt(fun1, jac1, zeta, free, max_iter=max_iter,
                                                   linear_solver=linear_solver)
        total_it += it1
        history.append(("step 1", None, U1))
    st = state.with_W(zeta[V3:] * D[V3:])  # X exactly as given
    steps = 1
    if st.max_residual() > tol_residual or not st.margin_ok() or not step2:
        if step2:
            steps = 2
            X0 = state.X.copy()
            mu = float(closeness)
            free = np.ones(len(zeta), dtype=bool)
            while True:
                wv = mu if vertex_weights is None else mu * np.asarray(vertex_weights, float)
                extra = ([cs.Closeness(state.surface, X0, weight=wv, length=state.ref_length)]
                         if mu > 0 else [])
                fun, jac = make(extra)
                zeta, U2, it2, _, _ = _levenberg_marquardt(
                    fun, jac, zeta, free, max_iter=stage_iter if mu > 0 else max_iter,
                    rel_tol=tol.LM_STAGE_STALL_REL if mu > 0 else tol.LM_STALL_REL,
                    linear_solver=linear_solver)
                total_it += it2
                history.append(("step 2", mu, U2, it2))
                if mu == 0:
                    break
                mu = mu * decay
                if mu < min_closeness:
                    mu = 0.0
            st = state.with_z(zeta * D)
    # ---- polish: rank-truncated Gauss–Newton on the hard rows, then keep Eq. 12 by scaling W
    z = st.z
    funh = lambda q: _stacked_residual(hard, q * D)
    jach = lambda q: _scaled_jacobian(state, q * D, hard, D)
    rank = None
    if hard and steps == 2:  # (step 1 alone keeps X fixed: no polish over X)
        zeta = z / D
        r = funh(zeta)
        if np.abs(r).max() > tol_residual and np.abs(r).max() < tol.POLISH_MAX_RESIDUAL:
            mn = MinNormSolver(jach(zeta), rank_rel=rank_rel, linear_solver=linear_solver)
            c = _newton(funh, zeta, mn, jach, tol_r=tol_residual, max_iter=15, refresh=True,
                        rank_rel=rank_rel, linear_solver=linear_solver)
            if c.converged:
                z = c.zeta * D
                history.append(("polish", None, c.residual))
    W, ok_sign, msg = _margin_rescale(st, z[V3:])
    z = np.concatenate([z[:V3], W])
    st = state.with_z(z)
    if hard:
        mn = MinNormSolver(jach(z / D), rank_rel=rank_rel, refine=_DRAG_REFINE,
                           linear_solver=linear_solver)
        rank = mn.rank
        # reused by the first drag step
        st._model[_solver_key(rank_rel, _DRAG_REFINE, linear_solver)] = mn
    res = st.max_residual()
    U = st.U()
    degenerate = _degeneracy(st)
    success = bool(res <= tol_residual and st.margin_ok() and ok_sign and not degenerate)
    trivial = bool(len(st.W) == 0 or np.max(np.abs(st.W)) <= tol.TRIVIAL_W_REL * float(state.alpha))
    if success and trivial:
        # w = 0 satisfies every homogeneous row (Eq. 11/10, holes) when no margin holds it
        # away: that is no first-order mode at all, not a flexible form
        success = False
        message = (f"no flexible form found: the solution has w = 0 (every fold rate "
                   f"vanishes; max |w| = {float(np.max(np.abs(st.W))) if len(st.W) else 0:.3g}), "
                   f"0 first-order modes. Assign mountain/valley folds (the margin |w| ≥ α) "
                   f"or start from another shape")
    elif success:
        message = (f"converged in step {steps}: max residual {res:.2e}, U = {U:.2e}")
    else:
        name, where, val = st.worst_row()
        why = msg or (f"largest residual {val:.3g} ({where})" if where else "")
        if degenerate and res <= tol_residual:
            why = f"the constraints hold but the shape degenerated: {degenerate}"
        message = (f"step {steps} stalled at U = {U:.3g} (max residual {res:.3g}); {why}. "
                   f"No flexible configuration was found near the start (docs/method.md §14.9: try "
                   f"another mountain/valley assignment or fewer constraints).")
    return SolveResult(x=z, state=st, success=success, message=message, U=U, residual=res,
                       equilibrium_residual=st.equilibrium_residual(), margin_ok=st.margin_ok(),
                       nit=total_it, steps=steps, rank=rank,
                       time=time.perf_counter() - t0, history=history,
                       linear_solver=linear_solver)


# --------------------------------------------------------------------- analysis helper
def _degeneracy(state, min_edge_rel=tol.DRAG_MIN_EDGE_REL):
    """Why a solved shape is degenerate (docs/method.md §14.6), or "" when it is fine.

    Eq. 11 is homogeneous in X: a shape collapsed onto a line or a plane, or with an edge shrunk
    to nothing, satisfies it trivially. Such a result is not a design."""
    X = state.X
    s = state.surface
    E = s.edges
    L = np.linalg.norm(X[E[:, 1]] - X[E[:, 0]], axis=1)
    if len(L) and L.min() < min_edge_rel * L.mean():
        e = int(np.argmin(L))
        return (f"edge ({E[e, 0]}, {E[e, 1]}) shrank to {L[e] / L.mean():.2g} of the mean edge")
    c = X - X.mean(axis=0)
    sv = np.linalg.svd(c, compute_uv=False)
    if sv[0] <= 0:
        return "all vertices coincide"
    if sv[1] < tol.COLLAPSE_REL * sv[0]:
        return "all vertices lie on one line"
    if s.kind == "closed" and sv[2] < tol.COLLAPSE_REL * sv[0]:
        return "the closed polyhedron collapsed into a plane"
    cur = state.current_surface()
    small = np.flatnonzero(cur.panel_areas < tol.COLLAPSED_AREA_REL * float(L.mean()) ** 2)
    if len(small):
        return f"panel {int(small[0])} collapsed (area {cur.panel_areas[small[0]]:.2g})"
    rho = np.abs(cur.fold_angles[cur.foldlines])
    if len(rho) and rho.max() > np.radians(179.9):
        e = int(cur.foldlines[np.argmax(rho)])
        return (f"the panels on foldline ({E[e, 0]}, {E[e, 1]}) are folded flat onto each "
                f"other")
    return ""


def weight_modes(state, rel_tol=tol.WEIGHT_MODE_REL, dense_limit=4000):
    """First-order modes at fixed X: the null space of ∂(Eq. 11/10 + hole rows)/∂W.

    Returns (nullity, singular values ascending, basis (k, E_in) of fold-rate weight vectors,
    gap = smallest kept / largest dropped singular value). Dense SVD: for small models only.
    """
    J = state.weight_jacobian()
    E = J.shape[1]
    if E > dense_limit:
        raise SolverError(f"weight_modes: {E} foldlines is too many for a dense SVD")
    A = J.toarray() * state.alpha  # normalised W columns
    if A.shape[0] == 0:
        return E, np.zeros(E), np.eye(E), np.inf
    _, s, vt = np.linalg.svd(A, full_matrices=True)
    s_full = np.concatenate([s, np.zeros(E - len(s))]) if len(s) < E else s[:E]
    r = numerical_rank(s_full, rel_tol, refine=False).rank   # kept: s > rel_tol · s_max
    k = E - r
    gap = (s_full[r - 1] / max(s_full[r], tol.TINY)) if k and r else np.inf
    return k, np.sort(s_full), vt[E - k:], gap
