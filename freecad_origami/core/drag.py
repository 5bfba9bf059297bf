"""The constrained drag step of paper §3 (Eq. 13–16): projection, chord Newton, guards.

Split out of :mod:`freecad_origami.core.solver`, which re-exports every public name, so
``from freecad_origami.core.solver import drag_step`` keeps working.

Drag step (:func:`drag_step`)
-----------------------------
Eq. 16: Δ = (I − C⁺C) Δ₀ with C the Jacobian of the active hard constraints, then Newton–Raphson
back onto the constraint set. Both need a pseudo-inverse *truncated at the numerical rank*
(docs/method.md §14.1). It is computed sparsely, without any dense (3V+E)² or m² matrix:

* K = C Cᵀ + ε² I (m × m, sparse) is factorised once per step as an LDLᵀ with a
  nested-dissection ordering (:class:`~freecad_origami.core.sparse_spd.SPDFactor`);
  ε = ``rank_rel`` · max_i ‖C_i‖ is the truncation threshold on the singular values of C.
* The minimum-norm solution of C x = b is x = Cᵀ y; iterated Tikhonov refinement
  x ← x + Cᵀ K⁻¹ (b − C x), ``refine`` times, applies the spectral filter
  φ(σ) = 1 − (ε²/(σ² + ε²))^refine to each singular component: ≈ 1 for σ ≫ ε (exact
  pseudo-inverse there) and ≈ refine·σ²/ε² → 0 for σ ≪ ε, i.e. a sharp truncation at the
  numerical rank. The rank reported is the number of eigenvalues σ² + ε² of K above 100 ε²
  (σ > 10 ε); the LDLᵀ pivots tell cheaply when there is no candidate null direction,
  otherwise the few smallest eigenvalues of K are computed (Lanczos on K⁻¹ with the same
  factorisation). A solved state has a clear gap: the redundant constraints' singular values
  are O(residual).
* C is evaluated at the *solved* state the step starts from, where the redundant directions are
  singular to O(1e-10), and that factorisation is reused by the Newton corrector (a chord
  Newton method). This is what makes the truncation rank-stable: re-linearising at the
  off-manifold predictor would turn those directions into O(h) singular values that an
  untruncated (or too finely truncated) inverse would invert. If the chord iteration
  converges too slowly the Jacobian is refreshed once at the current iterate. The drag
  projection takes one Tikhonov sweep; the Newton iterations that follow are further sweeps
  on what is left, so a step costs one solve with the cached factor per iteration (three
  after a 1 % drag: the projection and two corrections).
* A drag along a path (the same weights w step after step, the task panel's mouse drag)
  reuses more (:class:`_DragPath`): the projection becomes a product with a block
  K⁻¹ C B made once (B the three columns w ⊗ e_c), and the corrector starts at the
  projected point plus the extrapolated corrections of the last steps, where the residual
  is ≈ |Δ|³ instead of |Δ|²: one solve per step, or none, instead of three or four.
* Eq. 12 is kept exactly by exploiting homogeneity: every hard constraint is homogeneous in W
  (Eq. 11 and hole rows linear, Eq. 10 area rows quadratic, G constraints independent of W), so
  after the corrector W is rescaled by k = max(1, α / min_e s_e w_e). That multiplies the
  residual of the W-dependent rows by k (k² for the area rows): a corrector that stopped just
  under the tolerance can end just over it, and then the chord corrector runs again, to a
  tenth of the tolerance (:func:`_correct_after_rescale`). The residual after the rescaling
  is the corrector's last one times k^d row by row (d the row's degree in W,
  :meth:`~freecad_origami.core.constraints.Constraint.w_degrees`), not a new evaluation. A step that would flip the
  sign of a constrained w (a mountain becoming a valley) is rejected, as is one that carries
  a dihedral through ±180° (two panels folding through each other), or one that makes an
  edge shorter than ``min_edge_rel`` × the mean edge length.
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SolverError
from ..results import Result
from .. import threads
from .. import tolerances as tol
from . import constraints as cs
from .constraints import DesignError
from .sparse_spd import SOLVE_ORDERING, SPDFactor

__all__ = ["StepResult", "drag_step", "translation", "rotation", "MinNormSolver",
           "MAX_CHORD_ITERATIONS"]

@dataclasses.dataclass
class StepResult(Result):
    """Result of :func:`drag_step` (a :class:`~freecad_origami.results.Result`).

    ``state`` (the new state, or the old one when rejected), ``success``, ``message``,
    ``residual`` (max |hard row| of ``state``), ``rank``, ``nit`` (Newton iterations, i.e.
    solves with the cached factor after the projection; also readable as
    ``newton_iterations``), ``displacement`` (V, 3) the applied vertex motion,
    ``refactorized`` (a new factorisation of K was made), ``time``.
    """
    state: object = None
    residual: float = float("nan")
    rank: object = None
    nit: int = 0
    displacement: np.ndarray = None
    refactorized: bool = False
    time: float = 0.0

    _json_exclude = ("state", "displacement")

    @property
    def newton_iterations(self):
        """The Newton iterations of the step (``nit``)."""
        return self.nit


# --------------------------------------------------------------------- linear algebra
LINEAR_SOLVERS = SPDFactor.METHODS


def _check_linear_solver(linear_solver):
    if linear_solver not in LINEAR_SOLVERS:
        raise ValueError(f"linear_solver must be one of {', '.join(LINEAR_SOLVERS)}, "
                         f"not {linear_solver!r}")
    return linear_solver


class MinNormSolver:
    """Rank-truncated minimum-norm solves with a sparse C (m × n); see the module docstring.

    ``linear_solver``: how K = C Cᵀ + ε² I is factorised — ``"auto"`` (sparse LDLᵀ, a dense
    Cholesky for small K), ``"dense"`` (a dense Cholesky at any size: the reference the
    benchmark compares against) or ``"sparse"`` (never dense); see
    :class:`~freecad_origami.core.sparse_spd.SPDFactor`.

    Attributes: ``C`` (CSR), ``K`` = C Cᵀ + ε² I (CSC), ``factor`` (its
    :class:`~freecad_origami.core.sparse_spd.SPDFactor`), ``eps2`` (ε²), ``pivots``,
    ``rank`` (computed on first use), ``linear_solver``."""

    def __init__(self, C, rank_rel=tol.DRAG_RANK_REL, refine=3, linear_solver="auto"):
        self.linear_solver = _check_linear_solver(linear_solver)
        self.C = sp.csr_matrix(C)
        self.CT = self.C.T.tocsr()
        self.refine = int(refine)
        m = self.C.shape[0]
        self.m = m
        if m == 0:
            self.eps2 = 0.0
            self._rank = 0
            self.factor = None
            self.K = None
            self.pivots = np.zeros(0)
            return
        rn2 = np.asarray(self.C.multiply(self.C).sum(axis=1)).ravel()
        big = float(rn2.max()) if rn2.size else 0.0
        self.eps2 = (rank_rel ** 2) * big if big > 0 else tol.TINY
        K = (self.C @ self.CT + sp.identity(m, format="csr") * self.eps2).tocsc()
        try:
            self.factor = SPDFactor(K, small_ordering=SOLVE_ORDERING, method=linear_solver)
        except RuntimeError as exc:  # pragma: no cover - K is SPD, should not happen
            raise SolverError(f"factorisation of C Cᵀ failed: {exc}") from None
        #: LDLᵀ pivots (a null direction y of C gives a pivot ≈ ε²/y_k² ≥ ε²)
        self.pivots = self.factor.pivots
        self.K = K
        self._rank = None
        #: what a drag along a path reuses of this factorisation (:class:`_DragPath`)
        self.drag_path = _DragPath()

    @property
    def rank(self):
        """Numerical rank of C: the number of eigenvalues σ² + ε² of K above 100 ε².

        Cheap when the LDLᵀ pivots show no candidate null direction (all > 10⁶ ε²); otherwise
        the smallest eigenvalues of K are computed (dense for m ≤ 400, else Lanczos on K⁻¹
        with the existing factorisation)."""
        if self._rank is None:
            self._rank = self._estimate_rank()
        return self._rank

    def _estimate_rank(self):
        m = self.m
        if m == 0:
            return 0
        cut = tol.RANK_CUT_REL * self.eps2
        cand = int((self.pivots < tol.PIVOT_CLEAR_REL * self.eps2).sum())
        if cand == 0:
            return m
        if m <= 400:
            with threads.dense(m):
                lam = np.linalg.eigvalsh(self.K.toarray())
            return int((lam > cut).sum())
        k = min(m - 2, 2 * cand + 6)
        op = spla.LinearOperator((m, m), matvec=self.factor.solve, dtype=float)
        while True:
            mu = spla.eigsh(op, k=k, which="LA", return_eigenvectors=False,
                             tol=tol.LANCZOS_TOL)
            null = int((1.0 / mu < cut).sum())
            if null < k or k >= m - 2:
                return m - null
            k = min(m - 2, 2 * k)

    def solve(self, b, refine=None):
        """x ≈ C⁺ b (truncated): the minimum-norm x with C x = b on the well-conditioned part.

        ``refine`` (default: the solver's) iterated-Tikhonov sweeps, each one LU solve."""
        if self.m == 0:
            return np.zeros(self.C.shape[1])
        b = np.asarray(b, dtype=float)
        x = self.CT @ self.factor.solve(b)
        for _ in range(max(1, self.refine if refine is None else int(refine)) - 1):
            x = x + self.CT @ self.factor.solve(b - self.C @ x)
        return x

    def project(self, d, refine=None):
        """(I − C⁺C) d: the component of d in the (numerical) null space of C."""
        if self.m == 0:
            return np.array(d, dtype=float)
        return d - self.solve(self.C @ d, refine=refine)


def _scaled_jacobian(state, z, constraints, D):
    if not constraints:
        return sp.csr_matrix((0, len(z)))
    J = sp.vstack([c.jacobian(z) for c in constraints], format="csr")
    return J @ sp.diags(D)


def _stacked_residual(constraints, z):
    if not constraints:
        return np.zeros(0)
    return np.concatenate([c.residual(z) for c in constraints])


def _newton(fun, zeta, mn, jac=None, *, tol_r, max_iter=10, refresh=False,
            rank_rel=tol.DRAG_RANK_REL, refine=3, linear_solver="auto", r0=None,
            with_residual=False):
    """Chord Newton with minimum-norm rank-truncated steps: ζ ← ζ − C⁺ r(ζ).

    ``mn`` is a :class:`MinNormSolver` for the Jacobian at a solved point near ζ (one LU solve
    per iteration: the outer iteration itself does the Tikhonov refinement). With ``refresh``
    and ``jac``, the Jacobian is re-factorised once if the contraction is poor.
    ``r0``: r(ζ) when the caller has it. Returns (ζ, residual, iterations, converged,
    solver), and r(ζ) as a sixth item with ``with_residual``."""
    out = _chord_iterations(fun, zeta, mn, jac, tol_r, max_iter, refresh, rank_rel, refine,
                            linear_solver, r0)
    return out if with_residual else out[:5]


def _chord_iterations(fun, zeta, mn, jac, tol_r, max_iter, refresh, rank_rel, refine,
                      linear_solver, r0):
    r = fun(zeta) if r0 is None else r0
    res = float(np.abs(r).max()) if len(r) else 0.0
    first = res
    it = 0
    refreshed = False
    slow = 0
    for it in range(1, max_iter + 1):
        if res <= tol_r:
            return zeta, res, it - 1, True, mn, r
        zeta = zeta - mn.solve(r, refine=1)
        r = fun(zeta)
        new = float(np.abs(r).max()) if len(r) else 0.0
        if not np.isfinite(new) or new > tol.NEWTON_BLOWUP * max(first, tol_r):
            return zeta, new, it, False, mn, r
        if new > 0.5 * res and new > tol_r:
            if refresh and jac is not None and not refreshed:
                mn = MinNormSolver(jac(zeta), rank_rel=rank_rel, refine=refine,
                                   linear_solver=linear_solver)
                refreshed = True
            else:
                slow += 1
                if slow >= 3:
                    return zeta, new, it, False, mn, r
        res = new
    return zeta, res, it, res <= tol_r, mn, r


# --------------------------------------------------------------------- margin helpers
def _margin_rescale(state, W):
    """Rescale W so that every constrained foldline has s_e w_e ≥ α. Returns (W, ok, msg)."""
    k, ok, msg = _margin_factor(state, W)
    return (W * k if k > 1.0 else W), ok, msg


def _margin_factor(state, W):
    """(k ≥ 1, ok, msg): the factor W ← k W that gives every constrained foldline
    s_e w_e ≥ α (1 when it already holds; not ok, with why, when a sign is lost)."""
    m = state.margin
    if m.n_rows == 0:
        return 1.0, True, ""
    w = W[m.edges]
    s = m.signs
    nan = np.isnan(s)
    sw = np.where(nan, np.abs(w), s * w)
    bad = np.flatnonzero(sw <= 0)
    if len(bad):
        e = int(m.edges[bad[0]])
        want = "valley" if s[bad[0]] > 0 else ("mountain" if s[bad[0]] < 0 else "nonzero")
        return 1.0, False, (f"foldline {e} (edge {int(state.surface.foldlines[e])}) would "
                            f"lose its {want} sign (w = {W[e]:.3g})")
    return max(1.0, state.alpha / float(sw.min())), True, ""


def _rescaled_residual(state, r, k):
    """The hard rows' residual after W ← k W, from r (before): every hard row is homogeneous
    in W (:meth:`~freecad_origami.core.constraints.Constraint.w_degrees`), so it is r · k^d —
    no new evaluation. None when a constraint does not say its degree."""
    model = getattr(state, "_model", None)
    deg = None if model is None else model.get("w degrees")
    if deg is None:
        parts = [c.w_degrees() for c in state.constraints]
        if any(p is None for p in parts):
            return None
        deg = np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)
        if model is not None:
            model["w degrees"] = deg
    if len(deg) != len(r):
        return None
    return r * np.power(float(k), deg)


def _min_edge_ok(state, X, min_edge_rel):
    return _min_edge_check(state, X, min_edge_rel)[:2]


def _min_edge_check(state, X, min_edge_rel):
    """(ok, why not, (shortest, mean) edge length at X)."""
    E = state.surface.edges
    d = cs._rows(X, E[:, 1]) - cs._rows(X, E[:, 0])
    L = np.sqrt(np.einsum("ij,ij->i", d, d))
    if not len(L):
        return True, "", (np.inf, 0.0)
    i = int(np.argmin(L))
    mean = float(L.mean())
    if L[i] < min_edge_rel * mean:
        return False, (f"edge {i} ({int(E[i, 0])}, {int(E[i, 1])}) would shrink to "
                       f"{L[i] / mean:.3g} of the mean edge length"), (float(L[i]), mean)
    return True, "", (float(L[i]), mean)


#: attribute of a state holding (a lower bound of its shortest edge, an upper bound of its
#: mean edge length): exact when computed, widened by the motion when passed on
_EDGE_BOUNDS = "_edge_length_bounds"


def _min_edge_guard(state, X, min_edge_rel):
    """:func:`_min_edge_ok` of the step from ``state.X`` to X, and the bounds to keep on the
    new state. No vertex moves farther than m = max_v |x_v − x_v⁰|, so no edge changes its
    length by more than 2m: when the old state's bounds widened by 2m already pass (the
    shortest edge ≥ ``min_edge_rel`` × the mean), the edges need not be measured — a drag step
    of 1 % of an edge passes that way for dozens of steps; otherwise they are measured."""
    b = getattr(state, _EDGE_BOUNDS, None)
    if b is None:
        b = _min_edge_check(state, state.X, min_edge_rel)[2]
        setattr(state, _EDGE_BOUNDS, b)
    dX = X - state.X
    m = 2.0 * float(np.sqrt(np.einsum("ij,ij->i", dX, dX).max())) if len(dX) else 0.0
    lo, hi = b[0] - m, b[1] + m
    if lo >= min_edge_rel * hi:
        return True, "", (lo, hi)
    return _min_edge_check(state, X, min_edge_rel)


# --------------------------------------------------------------------- drag step
#: iterated-Tikhonov sweeps of the drag projection (the Newton corrector refines further)
_DRAG_REFINE = 2
#: iterated-Tikhonov sweeps of the drag step's projection: one. A second sweep sharpens the
#: filter only for σ within a decade of ε, and the Newton corrector removes that part anyway:
#: measured on the folded Miura (1,000–2,500 vertices) the corrector needs the same 2
#: iterations after one sweep as after two, so the second sweep was a solve for nothing
_PROJECTION_REFINE = 1


#: chord iterations a drag step may take with the cached factor before it is retried with a
#: fresh one. Raising it to 10 kept the factor through the GUI's steps of up to 0.25 mean edge
#: lengths (12 such steps at 1,024 vertices: 11 refactorisations and 0.94 s CPU with 4, none
#: and 0.17 s with 10), but with 10 the GUI tier's snub drag (a full-tier run, twice) did not
#: move at all; not diagnosed, so kept at 4
MAX_CHORD_ITERATIONS = 4
#: the former limit: a longer chord run that a guard rejects is retried with a fresh factor
_CHORD_TRUSTED = 4


def _solver_key(rank_rel, refine, linear_solver="auto"):
    return ("drag solver", float(rank_rel), int(refine), str(linear_solver))


def _as_displacement(state, displacement, weights):
    V = state.n_vertices
    if isinstance(displacement, dict):
        d = np.zeros((V, 3))
        for v, vec in displacement.items():
            d[int(v)] = np.asarray(vec, dtype=float).reshape(3)
    else:
        a = np.asarray(displacement, dtype=float)
        if a.shape == (3,):
            if weights is None:
                raise DesignError("a single displacement vector needs per-vertex weights")
            d = np.tile(a, (V, 1))
        elif a.shape == (V, 3):
            d = a.copy()
        else:
            raise DesignError(f"displacement must be (V, 3), a dict or (3,), got {a.shape}")
    if weights is not None:
        w = np.zeros(V)
        if isinstance(weights, dict):
            for v, x in weights.items():
                w[int(v)] = float(x)
        else:
            w = np.asarray(weights, dtype=float).reshape(V)
        d = d * w[:, None]
    return d


def translation(state, vector, weights):
    """Weighted point-set translation: Δx_v = weights_v · vector ((V, 3) displacement).

    ``weights`` is a (V,) array or a dict {vertex: weight} (others 0)."""
    return _as_displacement(state, np.asarray(vector, float).reshape(3), weights)


def rotation(state, axis, angle, pivot, weights):
    """Weighted rotation about the line through ``pivot`` along ``axis`` by ``angle`` (rad):
    Δx_v = weights_v · (R(x_v − pivot) + pivot − x_v)."""
    axis = np.asarray(axis, dtype=float).reshape(3)
    axis = axis / np.linalg.norm(axis)
    p = np.asarray(pivot, dtype=float).reshape(3)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    R = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * (K @ K)
    Y = state.X - p
    d = Y @ R.T - Y
    V = state.n_vertices
    if isinstance(weights, dict):
        w = np.zeros(V)
        for v, x in weights.items():
            w[int(v)] = float(x)
    else:
        w = np.asarray(weights, dtype=float).reshape(V)
    return d * w[:, None]


def drag_step(state, displacement, *, weights=None, tol_residual=tol.RESIDUAL_REL,
              rank_rel=tol.DRAG_RANK_REL, refine=None, max_newton=12,
              min_edge_rel=tol.DRAG_MIN_EDGE_REL, solver=None, reuse=True,
              max_chord_iterations=None, linear_solver="auto"):
    """One constrained drag step (paper Eq. 13–16). Returns a :class:`StepResult`.

    ``displacement``: (V, 3) array, dict {vertex: (3,)} or a (3,) vector (then ``weights``, a
    (V,) array or dict {vertex: weight}, makes it a weighted point-set translation; with a
    (V, 3) array or dict the weights multiply per vertex). The requested vertex motion ΔX₀
    (ΔW₀ = 0) is projected onto the tangent space of the active hard constraints with a
    rank-truncated pseudo-inverse (Δ = (I − C⁺C) Δ₀, Eq. 16), applied, and corrected by chord
    Newton steps to max |residual| ≤ ``tol_residual``; W is then rescaled to keep Eq. 12. A
    step that cannot be satisfied is rejected: ``success=False`` and ``state`` is the
    unchanged input state.

    Cost: one solve with the cached factor for the projection (one Tikhonov sweep,
    :data:`_PROJECTION_REFINE`) and one per Newton iteration (``nit`` counts those; the
    corrector contracts the residual by about 10⁻³ per iteration, so 2 after a 1 % drag).
    Starting the corrector at the unprojected ζ₀ + Δ₀ instead, so that its first iterate is
    the projection, was tried: the planarity rows are nonlinear in X, and the larger
    unprojected step costs 1–2 more iterations than the projection saves. A drag along a
    path (equal weights step after step) costs less: no solve for the projection and usually
    one Newton iteration from the secant prediction (:class:`_DragPath`).

    Factorisation reuse (``reuse=True``): the :class:`MinNormSolver` of the last factorised
    solved state is cached in the states' shared model and reused by later steps (a chord
    method across steps: the projection uses a slightly older tangent space, Newton removes
    the difference). When that takes more than ``max_chord_iterations`` Newton iterations
    (default :data:`MAX_CHORD_ITERATIONS`) or fails, the step is retried with a fresh
    factorisation at the current state, which then becomes the cached one. ``solver``: an
    explicit :class:`MinNormSolver` to use instead. ``linear_solver``: ``"auto"``,
    ``"dense"`` or ``"sparse"``, how a new factorisation of K is made (see
    :class:`MinNormSolver`); a cached factorisation is reused only if it was made the same
    way. ``refine`` is kept for the factorisations made here (the rank estimate and callers
    of :meth:`MinNormSolver.solve`); the step itself refines by iterating.
    """
    with threads.single():
        return _drag_step(state, displacement, weights, tol_residual, rank_rel, refine,
                          max_newton, min_edge_rel, solver, reuse, max_chord_iterations,
                          _check_linear_solver(linear_solver))


def _drag_step(state, displacement, weights, tol_residual, rank_rel, refine, max_newton,
               min_edge_rel, solver, reuse, max_chord_iterations, linear_solver):
    t0 = time.perf_counter()
    refine = _DRAG_REFINE if refine is None else int(refine)
    if max_chord_iterations is None:
        max_chord_iterations = MAX_CHORD_ITERATIONS
    D = state.variable_scale
    V3 = 3 * state.n_vertices
    hard = state.constraints
    d0 = _as_displacement(state, displacement, weights)
    zeta0 = state.z / D
    fun = lambda q: _stacked_residual(hard, q * D)
    jac = lambda q: _scaled_jacobian(state, q * D, hard, D)
    refactorized = False

    def reject(msg, rank=None, it=0):
        return StepResult(state=state, success=False, message=msg,
                          residual=state.max_residual(), rank=rank, nit=it,
                          displacement=np.zeros_like(d0), refactorized=refactorized,
                          time=time.perf_counter() - t0)

    if not np.isfinite(d0).all():
        return reject("the displacement is not finite")
    key = _solver_key(rank_rel, refine, linear_solver)
    mn = solver
    if mn is None and reuse:
        mn = state._model.get(key)
    if mn is None:
        mn = MinNormSolver(jac(zeta0), rank_rel=rank_rel, refine=refine,
                           linear_solver=linear_solver)
        refactorized = True
    delta0 = np.zeros(len(zeta0))
    delta0[:V3] = d0.ravel() / state.ref_length
    total_it = 0
    pattern = _translation_pattern(d0)
    while True:
        path = _DragPath.of(mn)
        plain, secant = (path.predict(mn, delta0, pattern, state.ref_length) if path else
                         (mn.project(delta0, refine=_PROJECTION_REFINE), None))
        plain = zeta0 + plain
        starts = [(plain, None)]
        if secant is not None:
            # the secant start when it is clearly good, else the better of the two
            r_sec = fun(zeta0 + secant)
            starts = [(zeta0 + secant, r_sec)]
            if not np.abs(r_sec).max() <= tol.DRAG_SECANT_GOOD * tol_residual:
                r_plain = fun(plain)
                starts.append((plain, r_plain))
                if np.abs(r_plain).max() < np.abs(r_sec).max():
                    starts.reverse()
        for start, r_start in starts:
            zeta, res, it, ok, _, r = _newton(fun, start, mn, tol_r=tol_residual,
                                              max_iter=max_newton, r0=r_start,
                                              with_residual=True)
            total_it += it
            if ok:
                break
        final = refactorized or solver is not None
        why = ""
        if ok and (it <= max_chord_iterations or final):
            z = zeta * D
            why, k, W, X, facts = _step_guards(state, z, V3, min_edge_rel)
            if not why or final or it <= _CHORD_TRUSTED:
                break
        elif final:
            break
        mn = MinNormSolver(jac(zeta0), rank_rel=rank_rel, refine=refine,
                           linear_solver=linear_solver)
        refactorized = True
    if reuse and solver is None:
        state._model[key] = mn
    if not ok:
        return reject(f"Newton–Raphson did not reach the constraint set (residual {res:.3g} "
                      f"after {it} iterations); try a smaller displacement", mn.rank, total_it)
    if why:
        return reject(why, mn.rank, total_it)
    if k > 1.0:
        # the homogeneous rows scale with W (by k, or k² for the area rows): a corrector that
        # stopped just under the tolerance can end just over it here
        z = np.concatenate([z[:V3], W])
        r = _residual_after_rescale(state, hard, z, r, k)
        res = float(np.abs(r).max()) if len(r) else 0.0
        if res > tol_residual:
            why, z, res, W, X, facts, it = _correct_after_rescale(
                state, fun, z / D, r, mn, D, V3, tol_residual, max_newton, min_edge_rel)
            total_it += it
            if why:
                return reject(why, mn.rank, total_it)
    # (only an accepted step extrapolates the next one)
    path = _DragPath.of(mn)
    if path is not None:
        path.remember(pattern, zeta - plain)
    new = state.with_z(np.concatenate([z[:V3], W]))
    _keep_geometry(new, facts)
    return StepResult(state=new, success=True, message="ok", residual=res, rank=mn.rank,
                      nit=total_it, displacement=X - state.X, refactorized=refactorized,
                      time=time.perf_counter() - t0)


def _correct_after_rescale(state, fun, zeta, r, mn, D, V3, tol_residual, max_newton,
                           min_edge_rel):
    """Chord corrections with the cached factor from the margin-rescaled point ζ (residual r
    over ``tol_residual``) to :data:`~freecad_origami.tolerances.DRAG_RESCALE_TARGET` ×
    ``tol_residual``, then the guards and the Eq. 12 rescaling again (a factor 1 + O(residual)
    now). Returns (why it fails or "", z, residual, W, X, what the guards learnt of X
    (:func:`_step_guards`), iterations)."""
    zeta, res, it, ok, _, r = _newton(fun, zeta, mn,
                                      tol_r=tol.DRAG_RESCALE_TARGET * tol_residual,
                                      max_iter=max_newton, r0=r, with_residual=True)
    z = zeta * D
    why, k, W, X, facts = _step_guards(state, z, V3, min_edge_rel)
    if not why and ok:
        z = np.concatenate([z[:V3], W])
        if k > 1.0:
            r = _residual_after_rescale(state, state.constraints, z, r, k)
        res = float(np.abs(r).max()) if len(r) else 0.0
    if not why and (not ok or res > tol_residual):
        why = f"residual {res:.3g} after the margin rescaling and {it} corrections"
    return why, z, res, W, X, facts, it


def _translation_pattern(d0):
    """(key, w, v) when the displacement is a weighted translation d0 = w vᵀ (one vertex, or
    the drag panel's fall-off weights times one vector), else None. ``w`` is scaled so that its
    largest-motion vertex has weight 1; ``key`` identifies w (the support and the weights)."""
    rows = np.flatnonzero(np.any(d0 != 0, axis=1))
    if len(rows) == 0:
        return None
    # (on the moving rows only: the others are 0 in d0 and in w vᵀ alike)
    dr = d0[rows]
    i = int(np.argmax(np.abs(dr).max(axis=1)))
    v = dr[i].copy()
    wr = dr @ v / float(v @ v)
    if np.abs(dr - np.outer(wr, v)).max() > tol.DRAG_PATTERN_REL * np.abs(v).max():
        return None
    w = np.zeros(len(d0))
    w[rows] = wr
    key = (rows.tobytes(), np.round(wr, 12).tobytes())
    return key, w, v


#: corrections of the last steps a drag path's secant predictor extrapolates from
_HISTORY = 3
#: larger extrapolation weights mean nodes too close together: use fewer
_MAX_WEIGHT = 50.0


class _DragPath:
    """What a cached :class:`MinNormSolver` keeps for the drag of one selection (its
    ``drag_path``; a new factorisation starts a new one).

    *Projection*: for a weighted translation Δ₀ = (w ⊗ v)/ℓ the projection is linear in the
    3-vector v: (I − C⁺C) Δ₀ = Σ_c v_c (b_c − Cᵀ Y_c) with b_c = (w ⊗ e_c)/ℓ and
    Y = K⁻¹ C [b₀ b₁ b₂]. When two consecutive steps drag with the same weights w (the drag
    panel's moves, a path), Y is made by one 3-column solve and every later projection of that
    w costs two sparse products instead of a solve (the same numbers to rounding).

    *Secant predictor*: with the factor unchanged, steps of one w in nearly the same direction
    (cos ≥ :data:`~freecad_origami.tolerances.DRAG_SECANT_COS`) have the same tangent step up
    to scale, and the corrector's total correction c (the second-order term of the
    constraint set, ≈ −½ C⁺ D²r[Δ, Δ]) changes little from one step to the next. The
    corrector starts at the projected point + s² c_prev (s the ratio of the step lengths)
    instead of the projected point: c lies in the range of Cᵀ, so the iterates stay in the
    same affine subspace and converge to the same point, from a residual ≈ |Δ|³ instead of
    |Δ|². If that start does not converge the plain one is tried.

    ``last`` (the weights key of the last step), ``blocks`` ({key: (B, Y)}, the newest
    :attr:`KEEP`), ``secant`` ((key, v, drag distance, [(t, s, correction), …] newest
    first) of the last accepted step or None)."""

    KEEP = 4

    def __init__(self):
        self.last = None
        self.blocks = {}
        self.secant = None
        self._continues = False     # this step goes on in the last accepted step's direction

    @staticmethod
    def of(mn):
        """The solver's drag-path state, or None (no rows, or a solver without one)."""
        if not isinstance(mn, MinNormSolver) or mn.m == 0:
            return None
        return mn.drag_path

    def predict(self, mn, delta0, pattern, ref_length):
        """(projected step Δ, Δ + the extrapolated correction or None): the corrector's
        starts minus ζ₀."""
        self._continues = False
        if pattern is None:
            return mn.project(delta0, refine=_PROJECTION_REFINE), None
        key, w, v = pattern
        sec = self.secant
        if sec is not None and sec[0] == key:
            # (computed once per step: remember() continues the history on the same test)
            cos = float(v @ sec[1]) / (np.linalg.norm(v) * np.linalg.norm(sec[1]))
            self._continues = cos >= tol.DRAG_SECANT_COS
        Y = self.blocks.get(key)
        if Y is None and self.last == key:
            V3 = 3 * len(w)
            B = np.zeros((mn.C.shape[1], 3))
            for c in range(3):
                B[c:V3:3, c] = w / ref_length
            Y = (B, mn.factor.solve(np.asarray(mn.C @ B)))
            self.blocks[key] = Y
            while len(self.blocks) > self.KEEP:
                self.blocks.pop(next(iter(self.blocks)))
        self.last = key
        if Y is None:
            return mn.project(delta0, refine=_PROJECTION_REFINE), None
        B, KY = Y
        # (the caller adds ζ₀ to both)
        step = delta0 - mn.CT @ (KY @ v)
        if not self._continues:
            return step, None
        t_next, hist = sec[2], sec[3]
        lam = _extrapolation_weights([(t, sl) for t, sl, _ in hist], t_next,
                                     float(np.linalg.norm(v)))
        return step, step + sum(c * h[2] for c, h in zip(lam, hist))

    def remember(self, pattern, correction):
        """Keep the corrector's total correction of an accepted step for the next ones (after
        :meth:`predict` of the same step)."""
        if pattern is None:
            return
        v = pattern[2]
        s_now = float(np.linalg.norm(v))
        hist, t = [], 0.0
        if self._continues:
            hist, t = self.secant[3][:_HISTORY - 1], self.secant[2]
        self.secant = (pattern[0], v.copy(), t + s_now, [(t, s_now, correction)] + hist)


def _extrapolation_weights(nodes, t_next, s_next):
    """Weights λ_i (newest first): Σ λ_i c_i predicts the next step's correction from the
    last ones, c_i made at drag distance t_i (the start of step i along the path) with step
    length s_i. Model: c = s · p(t) with p the polynomial of degree n − 1 through the n ≥ 2
    last steps (the chord term (C(ζ₀) − C_f) Δ is proportional to the step and grows with the
    distance from the factor's state); from one step c = (s/s₁)² c₁ (the second-order term
    alone). Equal steps give the usual extrapolation weights (2, −1) and (3, −3, 1). Falls
    back to fewer steps when the weights come out large (nodes too close together)."""
    n = len(nodes)
    while n >= 2:
        tau = np.array([(t - t_next) / s_next for t, _ in nodes[:n]])
        sig = np.array([sl / s_next for _, sl in nodes[:n]])
        Phi = np.array([sig * tau ** j for j in range(n)])
        rhs = np.zeros(n)
        rhs[0] = 1.0                       # at the next step: σ = 1, τ = 0
        try:
            lam = np.linalg.solve(Phi, rhs)
        except np.linalg.LinAlgError:
            lam = None
        if lam is not None and np.all(np.isfinite(lam)) and np.abs(lam).max() <= _MAX_WEIGHT:
            return lam
        n -= 1
    return np.array([(s_next / nodes[0][1]) ** 2])


def _residual_after_rescale(state, hard, z, r, k):
    """The hard rows' residual at z, whose W is k times that of the point with residual r."""
    out = _rescaled_residual(state, r, k)
    return _stacked_residual(hard, z) if out is None else out


def _step_guards(state, z, V3, min_edge_rel):
    """(why the corrected z is rejected or "", the Eq. 12 factor k ≥ 1, W after the
    rescaling W ← k W, X, what they learnt of X: (the foldlines' dihedral angles, the edge
    length bounds) or None): the sign, edge-length and ±180° guards of a drag step."""
    W = z[V3:]
    k, ok_sign, msg = _margin_factor(state, W)
    if k > 1.0:
        W = W * k
    if not ok_sign:
        return msg, k, W, None, None
    X = z[:V3].reshape(-1, 3)
    ok_edge, msg, bounds = _min_edge_guard(state, X, min_edge_rel)
    if not ok_edge:
        return msg, k, W, X, None
    msg, rho_new = _through_180_angles(state, X)
    return msg, k, W, X, (rho_new, bounds)


def _keep_geometry(new, facts):
    """Keep what the guards computed at the new state's X for its next step."""
    if facts is not None:
        rho, bounds = facts
        _FOLD_ANGLES.cache(new, rho)
        setattr(new, _EDGE_BOUNDS, bounds)


class _FoldAngleGeometry:
    """The foldlines' dihedral angles ρ at any X of one topology, from index arrays made once
    (kept in the states' shared model): the same formula as :attr:`Surface.fold_angles`,
    ρ = atan2(−(N_f × N_g)·t, N_f·N_g) with t the unit direction u→v, but with the Newell
    vectors N left unnormalised (both arguments scale by |N_f||N_g|, which atan2 ignores; a
    zero N gives 0 as a zero normal does there) and without building a Surface. It is what
    the ±180° guard evaluates once per drag step: 2.4 ms of a 13 ms step at 1,024 vertices
    through the Surface, mostly validation and caching that a guard does not need.

    Twice the Newell vector, Σ x_i × x_{i+1}, is for a triangle (x₁ − x₀) × (x₂ − x₀) and
    for a quadrilateral the cross product of its diagonals (x₂ − x₀) × (x₃ − x₁) (the same
    polynomial): one cross product per panel instead of one per half-edge and three
    bincounts, for the panels of 3 and 4 corners; larger panels take the half-edge sum."""

    key = "fold angle geometry"

    def __init__(self, surface):
        sizes = np.asarray(surface.panel_sizes)
        off = np.asarray(surface.panel_offsets)
        H = surface.halfedges
        self.n_panels = int(surface.n_panels)
        self.tri = np.flatnonzero(sizes == 3)
        self.quad = np.flatnonzero(sizes == 4)
        corner = lambda faces, i: H[off[faces] + i, 0]
        self.tri_corners = [corner(self.tri, i) for i in range(3)]
        self.quad_corners = [corner(self.quad, i) for i in range(4)]
        big = np.flatnonzero(sizes > 4)
        he = np.flatnonzero(np.isin(surface.halfedge_panel, big))
        self.big = big
        self.tail, self.head = H[he, 0], H[he, 1]
        # the big panels' half-edges summed into rows 0 … len(big) − 1
        slot = np.zeros(self.n_panels, dtype=np.int64)
        slot[big] = np.arange(len(big))
        self.big_slot = slot[surface.halfedge_panel[he]]
        fl = surface.foldlines
        self.f, self.g = surface.edge_panels[fl, 0], surface.edge_panels[fl, 1]
        self.u, self.v = surface.edges[fl, 0], surface.edges[fl, 1]

    @classmethod
    def of(cls, state):
        model = getattr(state, "_model", None)    # (a bare stand-in with X and surface:
        if model is None:                          # nothing to keep it in)
            return cls(state.surface)
        geo = model.get(cls.key)
        if geo is None:
            geo = model[cls.key] = cls(state.surface)
        return geo

    def newell(self, X):
        """(F, 3) Σ x_i × x_{i+1} of every panel (twice its Newell vector) at X."""
        N = np.zeros((self.n_panels, 3))
        if len(self.tri):
            a, b, c = (cs._rows(X, i) for i in self.tri_corners)
            N[self.tri] = cs._cross(b - a, c - a)
        if len(self.quad):
            a, b, c, d = (cs._rows(X, i) for i in self.quad_corners)
            N[self.quad] = cs._cross(c - a, d - b)
        if len(self.big):
            m = cs._cross(cs._rows(X, self.tail), cs._rows(X, self.head))
            for k in range(3):
                N[self.big, k] = np.bincount(self.big_slot, weights=m[:, k],
                                             minlength=len(self.big))
        return N

    def angles(self, X):
        """(E_in,) ρ of the foldlines at vertex positions X (V, 3)."""
        N = self.newell(X)
        t = cs._rows(X, self.v) - cs._rows(X, self.u)
        nf, ng = cs._rows(N, self.f), cs._rows(N, self.g)
        # atan2(−(N_f × N_g)·t/|t|, N_f·N_g), with |t| moved to the second argument
        return np.arctan2(-np.einsum("ij,ij->i", cs._cross(nf, ng), t),
                          np.einsum("ij,ij->i", nf, ng) * np.sqrt(np.einsum("ij,ij->i", t, t)))


class _FoldAngleCache:
    """The foldlines' dihedral angles of a state's X, kept on the state object itself (a
    drag session computes them once per step for the ±180° guard; the next step starts from
    that state and needs the same numbers)."""

    attr = "_fold_angles_of_X"

    def get(self, state):
        rho = getattr(state, self.attr, None)
        if rho is None:
            rho = _FoldAngleGeometry.of(state).angles(state.X)
            self.cache(state, rho)
        return rho

    def cache(self, state, rho):
        if rho is not None:
            setattr(state, self.attr, rho)


_FOLD_ANGLES = _FoldAngleCache()


def _through_180(state, X):
    """Why the step from ``state.X`` to ``X`` carries a dihedral through ±180° (two panels
    folding through each other: the sign of the fold angle changes on the far side, where
    |ρ_old| + |ρ_new| > π), or "" when none does."""
    return _through_180_angles(state, X)[0]


def _through_180_angles(state, X):
    """(:func:`_through_180`'s message, the foldlines' dihedral angles at ``X``)."""
    s = state.surface
    fl = s.foldlines
    if len(fl) == 0:
        return "", None
    a = _FOLD_ANGLES.get(state)
    b = _FoldAngleGeometry.of(state).angles(np.asarray(X, dtype=float))
    bad = (np.sign(a) * np.sign(b) < 0) & (np.abs(a) + np.abs(b) > np.pi)
    if not bad.any():
        return "", b
    i = int(np.flatnonzero(bad)[0])
    u, v = s.edges[fl[i]]
    return (f"the step folds edge ({u}, {v}) through ±180° (from {np.degrees(a[i]):+.4g}° to "
            f"{np.degrees(b[i]):+.4g}°): its panels would pass through each other"), b

