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
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SolverError
from ..results import Result
from .. import threads
from .. import tolerances as tol
from . import constraints as cs
from .constraints import DesignError
from .drag_guards import (_EDGE_BOUNDS, _FOLD_ANGLES, _EdgeCheck,  # noqa: F401
                          _FoldAngleGeometry, _min_edge_check, _min_edge_guard, _through_180,
                          _through_180_angles)
from .sparse_spd import SOLVE_ORDERING, SPDFactor, ordering

__all__ = ["StepResult", "drag_step", "translation", "rotation", "MinNormSolver",
           "MAX_CHORD_ITERATIONS"]

@dataclasses.dataclass
class StepResult(Result):
    """Result of :func:`drag_step` (a :class:`~freecad_origami.results.Result`).

    ``state`` (the new state, or the old one when rejected), ``success``, ``message``,
    ``residual`` (max |hard row| of ``state``), ``rank``, ``nit`` (Newton iterations, i.e.
    solves with the cached factor after the projection; also readable as
    ``newton_iterations``), ``displacement`` (V, 3) the applied vertex motion,
    ``refactorized`` (a new factorisation of K was made), ``time``, ``timed_out`` (refused
    because the step's ``deadline`` passed).
    """
    state: object = None
    residual: float = float("nan")
    rank: object = None
    nit: int = 0
    displacement: np.ndarray = None
    refactorized: bool = False
    time: float = 0.0
    timed_out: bool = False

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
        the eigenvalues below the cut are counted: dense for m ≤ 400, else by Sylvester's law
        of inertia (:meth:`_count_below`: one more factorisation), with Lanczos on K⁻¹ as the
        fallback."""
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
        null = self._count_below(cut, cand)
        if null is not None:
            return m - null
        k = min(m - 2, 2 * cand + 6)
        op = spla.LinearOperator((m, m), matvec=self.factor.solve, dtype=float)
        while True:
            mu = spla.eigsh(op, k=k, which="LA", return_eigenvectors=False,
                             tol=tol.LANCZOS_TOL)
            null = int((1.0 / mu < cut).sum())
            if null < k or k >= m - 2:
                return m - null
            k = min(m - 2, 2 * k)

    def _count_below(self, cut, cand):
        """How many eigenvalues of K lie below ``cut``, or None when this cannot tell.

        Sylvester's law of inertia: K − cut·I = L D Lᵀ has as many negative pivots in D as K
        has eigenvalues below the cut. The LDLᵀ is SuperLU's with diagonal pivots only, in the
        drag factor's own ordering; a redundant constraint set (a quad mesh held developable,
        flat-foldable and planar: 484 null directions among 3,222 rows at 625 vertices) made
        the Lanczos count need ~1,000 eigenvalues, 10 s, where this is one factorisation.
        Without numerical pivoting an indefinite LDLᵀ can lose accuracy, so the count is
        trusted only when every pivot is finite and clear of zero (|d| above the eigenvalue
        gap's scale, ε²) and it does not exceed the ``cand`` small pivots of K itself."""
        n = self.m
        perm = getattr(self.factor, "perm", None)
        if perm is None:
            perm = ordering(self.K)
        A = (self.K - cut * sp.identity(n, format="csc"))[perm][:, perm].tocsc()
        try:
            lu = spla.splu(A, permc_spec="NATURAL", diag_pivot_thresh=0.0,
                           options=dict(SymmetricMode=True))
        except RuntimeError:             # an exactly zero pivot: ask Lanczos
            return None
        d = lu.U.diagonal()
        if not np.all(np.isfinite(d)) or np.abs(d).min(initial=np.inf) < self.eps2 \
                or not np.array_equal(lu.perm_c, np.arange(n)) \
                or not np.array_equal(lu.perm_r, np.arange(n)):
            return None
        null = int((d < 0).sum())
        return null if null <= cand else None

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


class _ChordResult(NamedTuple):
    """What :func:`_newton` ends with."""
    zeta: np.ndarray        # the last iterate
    residual: float         # max |r| there
    iterations: int         # solves with the factor (chord corrections)
    converged: bool         # residual ≤ the tolerance
    solver: object          # the MinNormSolver of the last correction (refreshed or not)
    r: np.ndarray           # r(ζ) at the last iterate
    timed_out: bool = False  # stopped at the deadline, not converged


#: chord corrections of :func:`_newton` combined by its Anderson mixing (the newest
#: differences kept). Measured on the 1,024-vertex Miura, 24 quarter-edge steps of one
#: vertex to and fro (the panel's chord limit): solves 124 plain, depth 3 → 120, 4 → 99,
#: 6 → 87, 8 → 83, 10 → 81, 16 → 80, the CPU time per step flat from 6 to 16
_ANDERSON_DEPTH = 8


def _newton(fun, zeta, mn, jac=None, *, tol_r, max_iter=10, refresh=False,
            rank_rel=tol.DRAG_RANK_REL, refine=3, linear_solver="auto", r0=None,
            deadline=None, clock=time.monotonic, memory=None):
    """Chord Newton with minimum-norm rank-truncated steps: ζ ← ζ − C⁺ r(ζ).

    ``mn`` is a :class:`MinNormSolver` for the Jacobian at a solved point near ζ (one LU solve
    per iteration: the outer iteration itself does the Tikhonov refinement). With ``refresh``
    and ``jac``, the Jacobian is re-factorised once if the contraction is poor.
    ``r0``: r(ζ) when the caller has it. ``deadline``: a time of ``clock`` after which no
    further correction is started (the result is then not converged, ``timed_out``).

    ``memory`` (an :class:`_AndersonHistory`, None: the plain chord iteration): Anderson
    mixing of the last :data:`_ANDERSON_DEPTH` corrections (type II, in the residual's
    space), starting with the differences the history holds. The chord iteration's error
    contracts by ‖(C(ζ) − C_f) C_f⁺‖ per step — C_f the factor's Jacobian, made at an older
    state — which on the drag panel's quarter-edge steps, a few steps away from the factor's
    state, is 0.2–0.35. With the differences ΔZ, ΔR of the last iterates and residuals, γ
    minimises ‖r − ΔR γ‖₂ (≤ :data:`_ANDERSON_DEPTH` columns) and the correction is made from
    the point ζ − ΔZ γ with the residual r − ΔR γ that the secant model predicts there:
    ζ ← ζ − ΔZ γ − C_f⁺ (r − ΔR γ). Still one solve per iteration; for a linear r it is
    GMRES, preconditioned by C_f⁺, where the plain chord is Richardson. Every correction is
    in the range of C_fᵀ, so the iterates stay in the affine subspace of the plain chord's
    and converge to the same point. An iterate that does not lower the residual drops the
    history (the next correction is a plain chord step).

    The drag step mixes only along a path (a step that drags the same selection as the
    last one, :meth:`_DragPath.memory_for`): there the factor's state falls behind and the
    plain contraction slows, and the history of the last step is a good start. A new
    selection takes the plain iteration: mixing would hide the aged factor from the
    refactorisation test of :func:`drag_step` (more than ``max_chord_iterations``
    solves), and every later step of a random sequence would pay 1–2 solves more for it
    (1,024 vertices, 1 % steps: 3–4 solves a step instead of 2 after a refactorisation)."""
    r = fun(zeta) if r0 is None else r0
    res = float(np.abs(r).max()) if len(r) else 0.0
    first = res
    it = 0
    refreshed = False
    slow = 0
    hist = memory if _ANDERSON_DEPTH > 0 else None
    if hist is not None:
        hist.fit(len(zeta), len(r))
    for it in range(1, max_iter + 1):
        if res <= tol_r:
            return _ChordResult(zeta, res, it - 1, True, mn, r)
        if deadline is not None and clock() > deadline:
            return _ChordResult(zeta, res, it - 1, False, mn, r, True)
        zs, rs = (zeta, r) if hist is None else hist.mix(zeta, r)
        new_zeta = zs - mn.solve(rs, refine=1)
        new_r = fun(new_zeta)
        new = float(np.abs(new_r).max()) if len(new_r) else 0.0
        if not np.isfinite(new) or new > tol.NEWTON_BLOWUP * max(first, tol_r):
            if hist is not None:
                hist.clear()
            return _ChordResult(new_zeta, new, it, False, mn, new_r)
        if hist is not None:
            if new < res:
                hist.add(new_zeta - zeta, new_r - r)
            else:
                hist.clear()
        zeta, r = new_zeta, new_r
        if new > 0.5 * res and new > tol_r:
            if refresh and jac is not None and not refreshed:
                mn = MinNormSolver(jac(zeta), rank_rel=rank_rel, refine=refine,
                                   linear_solver=linear_solver)
                refreshed = True
                if hist is not None:
                    hist.clear()
            else:
                slow += 1
                if slow >= 3:
                    return _ChordResult(zeta, new, it, False, mn, r)
        res = new
    return _ChordResult(zeta, res, it, res <= tol_r, mn, r)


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
              max_chord_iterations=None, linear_solver="auto", deadline=None,
              clock=time.monotonic):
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

    ``deadline``: a time of ``clock`` (default :func:`time.monotonic`; a caller with a CPU
    budget passes :func:`time.process_time`) after which the step starts no further chord
    correction and no factorisation of K: a step that runs out is refused (``success=False``,
    ``timed_out=True``, the state unchanged). A step already under way finishes the solve it
    is in, so it ends at most one correction (or one factorisation, if it had started)
    after the deadline.
    """
    with threads.single():
        return _drag_step(state, displacement, weights, tol_residual, rank_rel, refine,
                          max_newton, min_edge_rel, solver, reuse, max_chord_iterations,
                          _check_linear_solver(linear_solver), deadline, clock)


def _drag_step(state, displacement, weights, tol_residual, rank_rel, refine, max_newton,
               min_edge_rel, solver, reuse, max_chord_iterations, linear_solver, deadline,
               clock):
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

    def reject(msg, rank=None, it=0, timed_out=False):
        return StepResult(state=state, success=False, message=msg,
                          residual=state.max_residual(), rank=rank, nit=it,
                          displacement=np.zeros_like(d0), refactorized=refactorized,
                          time=time.perf_counter() - t0, timed_out=timed_out)

    def late(where, it=0):
        if reuse and solver is None and mn is not None:
            state._model[key] = mn          # (a factorisation made is kept for the next step)
        return reject(f"the step's deadline passed {where}; the state is unchanged",
                      None, it, True)

    if not np.isfinite(d0).all():
        return reject("the displacement is not finite")
    key = _solver_key(rank_rel, refine, linear_solver)
    mn = solver
    if mn is None and reuse:
        mn = state._model.get(key)
    if deadline is not None and clock() > deadline:
        return late("before the step began")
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
            c = _newton(fun, start, mn, tol_r=tol_residual, max_iter=max_newton, r0=r_start,
                        deadline=deadline, clock=clock,
                        memory=path.memory_for(pattern) if path is not None else None)
            zeta, res, it, ok, r = c.zeta, c.residual, c.iterations, c.converged, c.r
            total_it += it
            if ok or c.timed_out:
                break
        if c.timed_out:
            return late(f"after {total_it} chord corrections", total_it)
        final = refactorized or solver is not None
        why = ""
        if ok and (it <= max_chord_iterations or final):
            z = zeta * D
            why, k, W, X, facts = _step_guards(state, z, V3, min_edge_rel)
            if not why or final or it <= _CHORD_TRUSTED:
                break
        elif final:
            break
        if deadline is not None and clock() > deadline:
            return late(f"before a new factorisation of K ({total_it} chord corrections "
                        f"with the cached one)", total_it)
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
            why, z, res, W, X, facts, it, timed_out = _correct_after_rescale(
                state, fun, z / D, r, mn, D, V3, tol_residual, max_newton, min_edge_rel,
                deadline, clock)
            total_it += it
            if timed_out:
                return late(f"after {total_it} chord corrections", total_it)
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
                           min_edge_rel, deadline=None, clock=time.monotonic):
    """Chord corrections with the cached factor from the margin-rescaled point ζ (residual r
    over ``tol_residual``) to :data:`~freecad_origami.tolerances.DRAG_RESCALE_TARGET` ×
    ``tol_residual``, then the guards and the Eq. 12 rescaling again (a factor 1 + O(residual)
    now). Returns (why it fails or "", z, residual, W, X, what the guards learnt of X
    (:func:`_step_guards`), iterations, whether the deadline stopped it)."""
    c = _newton(fun, zeta, mn, tol_r=tol.DRAG_RESCALE_TARGET * tol_residual,
                max_iter=max_newton, r0=r, deadline=deadline, clock=clock)
    zeta, res, it, ok, r = c.zeta, c.residual, c.iterations, c.converged, c.r
    if c.timed_out:
        return "", None, res, None, None, None, it, True
    z = zeta * D
    why, k, W, X, facts = _step_guards(state, z, V3, min_edge_rel)
    if not why and ok:
        z = np.concatenate([z[:V3], W])
        if k > 1.0:
            r = _residual_after_rescale(state, state.constraints, z, r, k)
        res = float(np.abs(r).max()) if len(r) else 0.0
    if not why and (not ok or res > tol_residual):
        why = f"residual {res:.3g} after the margin rescaling and {it} corrections"
    return why, z, res, W, X, facts, it, False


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
        self.memory = _AndersonHistory()
        self._memory_key = None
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

    def memory_for(self, pattern):
        """The corrector's Anderson history for a step of ``pattern`` when it drags the same
        selection (the same weights) as the last step, with that step's differences; None
        (the plain chord iteration) for the first step of a selection or a displacement that
        is not a weighted translation."""
        key = None if pattern is None else pattern[0]
        if key is None or key != self._memory_key:
            self.memory.clear()
            self._memory_key = key
            return None
        return self.memory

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
    edge = _min_edge_guard(state, X, min_edge_rel)
    if not edge.ok:
        return edge.why, k, W, X, None
    msg, rho_new = _through_180_angles(state, X)
    return msg, k, W, X, (rho_new, edge.bounds)


def _keep_geometry(new, facts):
    """Keep what the guards computed at the new state's X for its next step."""
    if facts is not None:
        rho, bounds = facts
        _FOLD_ANGLES.cache(new, rho)
        setattr(new, _EDGE_BOUNDS, bounds)


class _AndersonHistory:
    """The last :data:`_ANDERSON_DEPTH` differences (ΔZ, ΔR) of a chord corrector's iterates
    and residuals, in preallocated rows (their order does not matter to the mixing), and the
    mixing itself. A drag path's (:class:`_DragPath`) outlives one step: the next step of the
    same selection starts with its differences (the Jacobian's action along them changes
    little from one step to the next, much less than it differs from the factor's)."""

    def __init__(self):
        self.Z = self.R = None
        self.k = self.next = 0

    def fit(self, n, m):
        """Make room for differences of ζ (n) and r (m); forget those of other sizes."""
        d = _ANDERSON_DEPTH
        if self.Z is None or self.Z.shape != (d, n) or self.R.shape != (d, m):
            self.Z, self.R = np.empty((d, n)), np.empty((d, m))
            self.clear()

    def clear(self):
        self.k = self.next = 0

    def add(self, dz, dr):
        self.Z[self.next] = dz
        self.R[self.next] = dr
        self.next = (self.next + 1) % len(self.Z)
        self.k = min(self.k + 1, len(self.Z))

    def mix(self, zeta, r):
        """(ζ − ΔZ γ, r − ΔR γ) with γ minimising ‖r − ΔR γ‖₂ (by its normal equations, a
        k × k system; directions that rounding decides are cut,
        :data:`~freecad_origami.tolerances.DRAG_ANDERSON_RCOND`)."""
        if self.k == 0:
            return zeta, r
        Z, R = self.Z[:self.k], self.R[:self.k]
        gamma = np.linalg.lstsq(R @ R.T, R @ r, rcond=tol.DRAG_ANDERSON_RCOND)[0]
        return zeta - gamma @ Z, r - gamma @ R
