"""Rigid folding simulation: follow the mechanism of a finitely flexible surface.

The state is the vertex coordinates X (V × 3). Panels are kept *rigid* by
:class:`~freecad_origami.core.rigid_panels.RigidPanelModel` (a reference triangle per panel
keeps its side lengths, every further panel vertex is a fixed affine combination of it; one
panel is pinned), re-exported here.

The motion is driven by one fold angle (the largest one, or a chosen foldline): a predictor
along the tangent of the solution curve (the solution of [J; ∇ρ_d] t = [0; 1]) and a Newton
corrector on [constraints; ρ_d − target] solved as sparse least squares (normal equations
with a tiny Levenberg damping, a symmetric sparse LU; the predictor reuses the
corrector's last factorisation). Starting from a flat state the
branch is chosen from the second-order null directions (paper Eq. 9) that match the M/V
assignment (docs/method.md §14.5).

:func:`simulate_folding` returns a :class:`FoldingResult` (a :class:`~freecad_origami.results.
Result`); :func:`freecad_origami.io.fold.folding_frames` spells its frames as FOLD
``file_frames``.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import OrigamiError, OrigamiWarning
from ..results import Result, jsonable
from .interpenetration import panels_interpenetrate
from .kinematics import (Branch, hinge_rates_to_vertex_velocities, locally_flat_vertices,
                         singular_branches)
from .linalg import largest_entry, numerical_rank
from .rigid_panels import RigidPanelModel, panel_distance_error
from .sparse_spd import SPDFactor, ordering
from .. import tolerances as tol

__all__ = ["RigidPanelModel", "FoldingResult", "simulate_folding", "panel_distance_error",
           "hinge_rates_to_vertex_velocities", "panels_interpenetrate", "STOP_REASONS"]

#: from this many free coordinates on, the corrector uses a cached nested-dissection ordering:
#: BoxPleatTessellation (17,316) 0.19 s per factorisation, 0.37 s with SuperLU ordering each
#: time, the ordering 0.46 s once; at BoxPleatPyramid's 8,100 the two are even
FOLD_ND_MIN = 10000

#: from this many free coordinates on, the corrector's 'auto' factorisation is the sparse
#: LDLᵀ, below it :class:`SPDFactor`'s own choice (a dense Cholesky up to its DENSE_MAX): the
#: normal matrix of a rigid-panel model has about 11 entries per row, and at 963 unknowns
#: (miura_sharpangle.svg) the sparse factorisation takes 3.0 ms against 13.7 ms dense (one
#: solve 0.07 against 0.68 ms), at 576 (the waterbomb) 1.1 against 2.7 ms; small models keep
#: the dense factor (and the motions computed with it to the last bit)
FOLD_SPARSE_MIN = 400

#: values of :attr:`FoldingResult.stopped_because`
STOP_REASONS = ("target", "flat", "flat-folded", "bifurcation", "interpenetration", "failure",
                "stopped")


# ================================================================ Newton machinery
def _normal_ordering(model):
    """Fill-reducing ordering of the corrector's normal equations (None below
    :data:`FOLD_ND_MIN`: SuperLU orders), once per model from the structural pattern of JᵀJ
    (exact zeros at a flat state change each JᵀJ's own) and through :func:`ordering`'s cache
    once per surface; the driver row's few extra entries cost fill, never correctness.

    The dissection runs on the free *vertices* (the pattern of JᵀJ compressed to one node
    per vertex, whose three columns are consecutive) and each vertex's three coordinates
    follow one another: a third of the nodes, a ninth of the edges. BoxPleatTessellation
    (17,316 free coordinates): the ordering 0.21 s instead of 0.74 s, one factorisation
    0.24 s instead of 0.22 s (3.6 M factor entries instead of 3.2 M; SuperLU's MMD: 3.9 M,
    0.45 s)."""
    if len(model.free_cols) < FOLD_ND_MIN:
        return None
    perm = getattr(model, "_nd_perm", None)
    if perm is None:
        J = model.jacobian(model.reference)
        n = J.shape[1]                  # 3 × the free vertices, a vertex's columns adjacent
        to_vertex = sp.csr_matrix((np.ones(n), (np.arange(n), np.arange(n) // 3)),
                                  shape=(n, n // 3))
        S = sp.csr_matrix((np.ones_like(J.data), J.indices, J.indptr), shape=J.shape)
        Sv = S @ to_vertex
        pv = ordering((Sv.T @ Sv).tocsc())
        perm = model._nd_perm = (3 * pv[:, None] + np.arange(3)).ravel()
    return perm


def _ls_solver(A, damping=tol.FOLD_LS_DAMPING, perm=None, method="auto"):
    """Factorise the least-squares problem A x ≈ rhs once; returns ``solve(rhs) -> x``.

    Sparse normal equations with a tiny Levenberg damping (keeps redundant/near-singular
    directions from blowing up). The damped normal matrix is symmetric positive definite:
    it is factorised as an LDLᵀ (:class:`SPDFactor`) with the symmetric ordering ``perm``
    (:func:`_normal_ordering`; None: :class:`SPDFactor` chooses), the general LU of
    ``spsolve`` being the fallback. ``method`` is :class:`SPDFactor`'s ('dense': a dense
    Cholesky at any order, the benchmark's reference; the ordering is then not used), except
    that 'auto' is 'sparse' here from :data:`FOLD_SPARSE_MIN` unknowns on."""
    if method == "auto" and A.shape[1] >= FOLD_SPARSE_MIN:
        method = "sparse"
    A = sp.csr_matrix(A)
    M = (A.T @ A).tocsc()
    d = M.diagonal()
    mu = damping * (float(np.mean(d)) if len(d) else 1.0)
    M = M + mu * sp.identity(M.shape[0], format="csc")
    M.eliminate_zeros()
    try:
        lu = SPDFactor(M, perm=None if method == "dense" else perm, method=method)
    except RuntimeError:  # exactly singular (mu = 0): the general LU decides
        return lambda rhs: np.asarray(spla.spsolve(M, A.T @ rhs)).ravel()
    return lambda rhs: np.asarray(lu.solve(A.T @ rhs)).ravel()


def _augmented(model, X, k, target):
    """Stack the constraint Jacobian (free columns) and the driver row (scaled by the scale)."""
    J = model.jacobian(X)
    g = model.fold_angle_gradient(X, k)[model.free_cols] * model.scale
    A = sp.vstack([J, sp.csr_matrix(g[None, :])]).tocsr()
    r = model.residual(X)
    rho = model.fold_angles(X, k)[0]
    rd = _wrap(rho - target) * model.scale if target is not None else 0.0
    return A, np.concatenate([r, [rd]])


def _wrap(a):
    """Angle(s) wrapped to [−π, π)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def _tangent(model, X, k, solve=None, method="auto"):
    """Unit-driver-rate tangent: J t = 0, ∇ρ_k · t = 1 (free columns), as (V, 3).

    ``solve``: a factorisation (:func:`_ls_solver`) of the augmented Jacobian at a point
    next to X (the corrector's last one: it differs from X by the last, tiny Newton step,
    plenty for a predictor); default: factorise at X."""
    if solve is None:
        solve = _ls_solver(_augmented(model, X, k, None)[0], perm=_normal_ordering(model),
                           method=method)
    rhs = np.zeros(model.n_rows + 1)
    rhs[-1] = model.scale  # row was scaled by s
    t = solve(rhs)
    out = np.zeros(3 * model.surface.n_vertices)
    out[model.free_cols] = t
    return out.reshape(-1, 3)


def _keep_direction(model, X, k, solve, secant, method="auto"):
    """The tangent (J t = 0, ∇ρ_k · t = 1) nearest to ``secant`` p (V, 3): p − A⁺(A p − e),
    A the augmented Jacobian at X, ``solve`` a factorisation of it or of one next to X."""
    A = _augmented(model, X, k, None)[0]
    if solve is None:
        solve = _ls_solver(A, perm=_normal_ordering(model), method=method)
    p = np.asarray(secant, float).ravel()[model.free_cols]
    rhs = np.zeros(model.n_rows + 1)
    rhs[-1] = model.scale  # row was scaled by s
    t = p - solve(A @ p - rhs)
    out = np.zeros(3 * model.surface.n_vertices)
    out[model.free_cols] = t
    return out.reshape(-1, 3)


def _newton(model, X, k, target, tol_abs, max_iter=8):
    """Newton–Gauss corrector on [constraints; ρ_k − target]; returns (X, ok, iterations,
    residual history)."""
    return _corrector(model, X, k, target, tol_abs, max_iter)[:4]


def _corrector(model, X, k, target, tol_abs, max_iter=8, memo=None, method="auto",
               chord=False, solve0=None):
    """:func:`_newton`, also returning the factorisation (:func:`_ls_solver`) of its last
    corrector step (None if X needed none), reused for the next predictor.

    ``memo`` (a list, empty the first time): the iterates of a call from this same start
    (X, k, target) are recorded there, and a later call with the list replays them instead
    of computing them again, whatever its ``tol_abs`` — the iteration is deterministic, so
    a looser target stops at the iterate a fresh computation would stop at, with the same
    factorisation for the next predictor. ``chord``: reuse the factorisation after a small
    step (see the loop; the corrector then stops closer to ``tol_abs`` than Newton's
    quadratic overshoot would). ``solve0`` (with ``chord``): a factorisation from an earlier
    point (the last accepted state's), tried first as a chord step and kept while each step
    with it either reaches ``tol_abs`` or cuts the residual FOLD_CHORD_CONTRACTION-fold
    (what the analysis judges, ≤ 5 iterations per step, then holds for such steps as for
    Newton's; a step may need one iteration more than Newton's quadratic convergence); the
    first step it does not is made again with a fresh factorisation."""
    X = X.copy()
    hist = []
    solve = None
    moved = math.inf                 # size of the last Newton step (max |Δx|)
    memo = [] if memo is None else memo
    ahead = None                     # (A, r) at X, evaluated by a chord step's check
    at_floor = False                 # a fresh factorisation did no better than a chord step

    def shifted(X, dx):
        step = np.zeros(3 * len(X))
        step[model.free_cols] = dx
        return X + step.reshape(-1, 3)

    for it in range(max_iter + 1):
        A = r = None
        if it < len(memo):
            X, res = memo[it]["X"], memo[it]["res"]
        else:
            A, r = ahead if ahead is not None else _augmented(model, X, k, target)
            res = float(np.max(np.abs(r)))
            memo.append({"X": X, "res": res})
        ahead = None
        hist.append(res)
        if not np.isfinite(res):
            return X, False, it, hist, solve
        if res <= tol_abs:
            return X, True, it, hist, solve
        if it == max_iter:
            break
        if it >= 2 and res > 0.5 * hist[-2]:
            # not converging quadratically (or at all): give up, caller halves the step
            if it >= 3:
                break
        if "dx" in memo[it]:
            solve, dx = memo[it]["solve"], memo[it]["dx"]
        else:
            if A is None:
                A, r = _augmented(model, X, k, target)
            dx = None
            chord_res = math.inf
            if chord and solve0 is not None and (solve is None or solve is solve0):
                # the earlier point's factorisation, while it does what a Newton step does
                dx = solve0(-r)
                ahead = _augmented(model, shifted(X, dx), k, target)
                old_res = float(np.max(np.abs(ahead[1])))
                if old_res <= tol_abs or old_res <= tol.FOLD_CHORD_CONTRACTION * res:
                    solve = solve0
                else:
                    dx = ahead = None
                    solve0 = None        # stale: a fresh factorisation from here on
            elif chord and solve is not None and moved <= tol.FOLD_CHORD_STEP_REL * model.scale:
                # the last step moved X by ≤ FOLD_CHORD_STEP_REL × scale: the factorised
                # Jacobian is this one to about that relative size, so a chord step with it
                # contracts nearly like a Newton step (the factorisation is most of an
                # iteration). Kept if it cut the residual FOLD_CHORD_CONTRACTION-fold, or
                # once a fresh factorisation did no better than a chord step (the residual
                # is at the floor the data allow); else the step is made again with a
                # fresh factorisation
                dx = solve(-r)
                if not at_floor:
                    ahead = _augmented(model, shifted(X, dx), k, target)
                    chord_res = float(np.max(np.abs(ahead[1])))
                    if chord_res > tol.FOLD_CHORD_CONTRACTION * res:
                        dx = ahead = None
            if dx is None:
                solve = _ls_solver(A, perm=_normal_ordering(model), method=method)
                dx = solve(-r)
                if math.isfinite(chord_res):
                    ahead = _augmented(model, shifted(X, dx), k, target)
                    at_floor = float(np.max(np.abs(ahead[1]))) > 0.5 * chord_res
            memo[it]["solve"], memo[it]["dx"] = solve, dx
        moved = float(np.max(np.abs(dx))) if len(dx) else 0.0
        X = shifted(X, dx)
    return X, False, max_iter, hist, solve


def _fold_rows(model, X):
    """(E_in, free columns) sparse gradients of every fold angle at X (the rows of
    :meth:`RigidPanelModel.fold_angle_gradient`, all foldlines at once)."""
    X = np.asarray(X, dtype=float)
    H, W = model.hinges, model.wings
    u, v = H[:, 0], H[:, 1]
    e = X[v] - X[u]
    ee = np.einsum("ij,ij->i", e, e)
    rows, cols, vals = [], [], []
    k = np.arange(len(H))
    for w, sign in ((W[:, 0], 1.0), (W[:, 1], -1.0)):
        r = X[w] - X[u]
        n = np.cross(e, r) * sign
        gw = n * (np.sqrt(ee) / np.einsum("ij,ij->i", n, n))[:, None]
        lam = (np.einsum("ij,ij->i", r, e) / ee)[:, None]
        for vert, g in ((w, gw), (u, -(1.0 - lam) * gw), (v, -lam * gw)):
            rows.append(np.repeat(k, 3))
            cols.append((3 * vert[:, None] + np.arange(3)).ravel())
            vals.append(g.ravel())
    G = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(len(H), 3 * len(X)))
    return G[:, model.free_cols]


def _land_flat(model, X, tol_abs, method="auto", max_iter=12):
    """The flat state next to X: Gauss–Newton on [constraints; every fold angle = 0] (the
    rows of the fold angles scaled by the model's scale). At a flat state every first-order
    mode of the pinned model moves some fold, so the stacked Jacobian has full column rank
    there and the iteration converges to the flat state itself — where the motion's own
    corrector, holding only the driver at 0, stops on the residual tolerance up to
    √tolerance away from it, or on a branch next to it. Returns the flat vertices, or None
    when the iteration does not get every residual (length units) under ``tol_abs`` (no
    flat state nearby: the surface does not develop)."""
    s = model.scale
    X = np.array(X, dtype=float)
    for _ in range(max_iter + 1):
        r = np.concatenate([model.residual(X), model.fold_angles(X) * s])
        res = float(np.max(np.abs(r))) if len(r) else 0.0
        if not np.isfinite(res):
            return None
        if res <= tol_abs:
            return X
        A = sp.vstack([model.jacobian(X), _fold_rows(model, X) * s]).tocsr()
        dx = _ls_solver(A, perm=_normal_ordering(model), method=method)(-r)
        step = np.zeros(3 * len(X))
        step[model.free_cols] = dx
        X = X + step.reshape(-1, 3)
    return None


# ====================================================================== result object
@dataclass(kw_only=True)
class FoldingResult(Result):
    """Frames of a rigid folding motion.

    Attributes
    ----------
    frames : list of (V, 3) arrays
        Vertex coordinates, one per output frame (the first is the start state).
    fold_angles : list of (E,) arrays
        Fold angles in degrees aligned with ``surface.edges`` (valley +, 0 on the boundary).
    driver : int
        Edge index (into ``surface.edges``) of the driving foldline.
    stopped_because : str
        One of :data:`STOP_REASONS`: 'flat' when the target was 0 and the motion landed on
        the flat state (every fold 0; a rank change there is expected, not a bifurcation).
    success : bool
        True when the motion reached the target, the flat state or a flat-folded state.
    residuals : list of float
        Max constraint residual (length units) of each frame.
    newton_iterations : list of int
        Corrector iterations of every accepted internal step.
    warnings : list of str
    branch : dict
        How the start direction was chosen (flat start: second-order branch data).
    mirrored : bool
        True when the motion folds the mirror image of the assignment (every M crease goes
        positive, every V negative): only with ``mirror=True`` or an explicit ``branch``.
    """
    surface: object
    frames: list = field(default_factory=list)
    fold_angles: list = field(default_factory=list)
    driver: int = -1
    stopped_because: str = "failure"
    success: bool = False
    residuals: list = field(default_factory=list)
    newton_iterations: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    branch: dict = field(default_factory=dict)
    message: str = ""
    mirrored: bool = False
    #: first-order modes of the rigid-panel model at the first output frame and at the last
    #: one (the economical mode's rank check; None where the rank was not counted)
    modes_at_ends: tuple | None = None

    @property
    def n_frames(self):
        return len(self.frames)

    def surfaces(self):
        """The frames as :class:`Surface` objects (same topology and edge data)."""
        return [self.surface.with_vertices(X) for X in self.frames]

    def to_dict(self):
        """A JSON-ready summary (through :func:`~freecad_origami.results.jsonable`; the
        frames themselves are left out)."""
        return jsonable({
            "n_frames": self.n_frames,
            "driver": int(self.driver),
            "stopped_because": self.stopped_because,
            "success": bool(self.success),
            "max_residual": float(max(self.residuals)) if self.residuals else None,
            "max_newton_iterations": int(max(self.newton_iterations))
            if self.newton_iterations else 0,
            "driver_angles": [float(a[self.driver]) for a in self.fold_angles],
            "warnings": list(self.warnings),
            "message": self.message,
            "mirrored": bool(self.mirrored),
            "modes_at_ends": None if self.modes_at_ends is None else
            [int(m) for m in self.modes_at_ends],
        })


# ============================================================================ driver
def _resolve_driver(surface, driver):
    """Foldline index (into surface.foldlines) of ``driver`` given as edge index or (u, v)."""
    fl = surface.foldlines
    if isinstance(driver, (tuple, list)) and len(driver) == 2:
        e = surface.edge_index(int(driver[0]), int(driver[1]))
    else:
        e = int(driver)
    pos = np.flatnonzero(fl == e)
    if len(pos) == 0:
        raise OrigamiError(f"driver edge {e} is not a foldline (it is a boundary edge or "
                           f"out of range)")
    return int(pos[0])


def _tied_driver(rho, to_degrees):
    """Foldline index of the largest |ρ| (:func:`largest_entry`: the lowest within
    BRANCH_TIE_REL of it); with a non-zero ``to_degrees``, the lowest of those whose fold has
    its sign, when one has."""
    k = largest_entry(rho)
    if to_degrees is None or not float(to_degrees):
        return k
    a = np.abs(rho)
    same = np.flatnonzero((a >= a.max() * (1.0 - tol.BRANCH_TIE_REL)) &
                          (np.sign(rho) == math.copysign(1.0, float(to_degrees))))
    return int(same[0]) if len(same) else k


def _assignment_signs(surface):
    a = surface.assignment[surface.foldlines]
    return np.where(a == "V", 1.0, np.where(a == "M", -1.0, 0.0))


def simulate_folding(surface, *, to_degrees=None, frames=20, driver=None, branch=None,
                     mirror=False, max_steps=2000, step_degrees=2.0, flat_tol_degrees=0.5,
                     check_rank=None, check_collisions=True, stop_at_flat_folded=True,
                     reference=None, pin_panel=0, residual_tol=None, frame_check=None,
                     grow_steps=False, model=None, linear_solver="auto", follow_secant=False):
    """Follow the rigid folding motion of ``surface`` (a finitely flexible surface).

    Parameters
    ----------
    surface : Surface
        The start state; panels must be planar (they are kept congruent to ``reference``,
        default the start state itself).
    to_degrees : float, optional
        Target fold angle of the driver in degrees (valley +, mountain −). Default: towards
        flat-folded, ±(180 − ``flat_tol_degrees``) with the sign of the driver's motion. 0
        from a folded state: back to the flat state, landed on exactly when every fold
        ends within FOLD_FLAT_END_DEG of 0 (``stopped_because`` 'flat'). A sign opposite to
        the side the driver folds to (from flat: the assignment's branch; folded: its own
        sign) folds the driver to −``to_degrees`` with a warning, unless ``mirror``.
    frames : int
        Number of output frames after the start (evenly spaced in the driver angle).
    driver : int or (u, v), optional
        Edge index or vertex pair of the driving foldline. Default: the foldline with the
        largest |fold angle| (from flat: the largest |rate| of the chosen branch), the
        lowest of those equal to BRANCH_TIE_REL.
    branch : None, 'assignment', array (E_in,) or (E,) of rates/signs, or dict, optional
        Start direction. From a flat state: the second-order null direction whose signs
        best match these signs (default: the M/V assignment); a
        :class:`~freecad_origami.core.kinematics.Branch` (an entry of
        ``flat_branches(...).branches``) is used as it is. From a folded state: the sign of
        the motion (default: continue away from flat, i.e. |ρ_driver| increasing).
    mirror : bool
        When ``to_degrees`` has the sign opposite to the driver's on the branch that follows
        the assignment (from flat) or to the driver's own fold (folded start): False
        (default) follows the assignment and folds the driver to −``to_degrees`` (mountains
        go negative; a warning says so); True folds the mirror image (from flat: M and V
        swapped, :attr:`FoldingResult.mirrored`; folded: through the flat state).
    max_steps : int
        Maximum number of internal continuation steps.
    step_degrees : float
        Largest internal step of the driver angle.
    flat_tol_degrees : float
        A fold with |ρ| ≥ 180 − this is flat-folded (stop).
    check_rank : bool, optional
        Detect bifurcations by a rank change of the constraint Jacobian at each frame (dense
        eigenvalues; default on for ≤ 1200 free coordinates).
    check_collisions : bool
        Check each frame for crossing panels (stop with 'interpenetration').
    stop_at_flat_folded : bool
        Stop when a fold reaches ±(180 − ``flat_tol_degrees``) while growing (default).
        False follows the kinematics through (collisions ignored, as in the paper).
    residual_tol : float, optional
        Corrector target (length units) when it must be looser than the default
        :data:`~freecad_origami.tolerances.STRICT_RESIDUAL` × scale: input data rounded to a
        few digits are a mechanism only to their precision (the analysis passes
        10 × max(precision, LOOSE_RESIDUAL_MIN) × scale, precision relative).
    frame_check : callable, optional
        Called with the :class:`FoldingResult` after each output frame; a non-empty string
        it returns stops the motion there (``stopped_because`` 'stopped', the string is the
        message). The analysis stops a motion as soon as its frames show a jump.
    grow_steps : bool
        Economical mode for the analysis (evidence of a motion only): each internal step
        starts at twice the last accepted one (at most ``step_degrees``), so step sizes that
        just failed are not all tried again; the corrector reuses its factorisation after a
        small step (a chord step, kept when it cuts the residual FOLD_CHORD_CONTRACTION-
        fold) and predicts with the last one when it needed none; with ``check_rank`` the
        rank is compared between the first output frame and the last one of a run that got
        there, not at every frame. The frames meet the same
        residual target but differ from the default's (near a bifurcation; a chord step
        stops just under the target where Newton overshoots it by decades).
    model : RigidPanelModel, optional
        A model of this surface (``reference``, ``pin_panel`` as here) to reuse: runs from
        one state build it, its ordering, branch velocities and first step off flat once.
    linear_solver : 'auto', 'dense' or 'sparse'
        How the corrector's normal equations are factorised (:class:`~freecad_origami.core.
        sparse_spd.SPDFactor`'s ``method``): 'dense' is the reference the benchmark compares
        against (a dense Cholesky at any size), 'sparse' never dense, 'auto' dense only for
        small models.
    follow_secant : bool
        With several degrees of freedom the default tangent (least vertex speed, driver
        rate 1) turns away from the direction the first step off flat took; True predicts
        with the last step's secant projected on the tangent space instead (the straightest
        path: the displacement grows with the driver, as the analysis's jump test needs).
        With ``grow_steps`` too the predictor is second order: the last two secants give the
        path's curvature (fewer corrector iterations), and a step cut short only to land on
        a frame's target does not shrink the next one.

    Returns
    -------
    FoldingResult
    """
    if surface.n_panels < 2 or len(surface.foldlines) == 0:
        raise OrigamiError("simulate_folding: the surface has no foldlines")
    if linear_solver not in SPDFactor.METHODS:
        raise OrigamiError(f"simulate_folding: linear_solver must be one of "
                           f"{', '.join(SPDFactor.METHODS)}, not {linear_solver!r}")
    frames = int(frames)
    if frames < 1:
        raise OrigamiError(f"simulate_folding: frames must be ≥ 1, got {frames}")
    if model is None:
        model = RigidPanelModel(surface, reference=reference, pin_panel=pin_panel)
    elif model.surface is not surface or model.pin_panel != pin_panel or (
            reference is not None and not np.array_equal(model.reference, reference)):
        raise OrigamiError("simulate_folding: the model given is not one of this surface "
                           "with this reference and pin_panel")
    memo = model.__dict__.setdefault("_memo", {})
    X = np.array(surface.vertices, dtype=float)
    s = model.scale
    # corrector target: STRICT_RESIDUAL × scale, but not below the round-off of the coordinates
    tol_abs = max(tol.STRICT_RESIDUAL * s, 100.0 * tol.EPS * float(np.max(np.abs(X))))
    if residual_tol is not None:
        tol_abs = max(tol_abs, float(residual_tol))
    res = FoldingResult(surface=surface)
    if check_rank is None:
        check_rank = len(model.free_cols) <= 1200
    if model.residual_norm(X) > tol.START_VIOLATION_REL * s:
        res.warnings.append(f"the start state violates the panel constraints by "
                            f"{model.residual_norm(X):.3g} (panels not planar?); corrected")
    rho0 = model.fold_angles(X)
    signs = _assignment_signs(surface)
    given = None
    if isinstance(branch, Branch):
        # an entry of flat_branches(...).branches: use its rates as they are
        given = branch
        branch = np.asarray(given.rates, float)
    if branch is not None and not (isinstance(branch, str) and branch == "assignment"):
        b = np.asarray(branch, float).ravel()
        if b.shape == (len(surface.edges),):
            b = b[surface.foldlines]
        if b.shape != (len(surface.foldlines),):
            raise OrigamiError(f"branch must have one entry per foldline "
                               f"({len(surface.foldlines)}) or per edge, got {b.shape}")
        signs = b
    # a singular start (flat, or with locally flat vertices such as stacked 180° layers):
    # the first-order modes overcount, choose a second-order branch
    # (degenerate hole loops of a non-flat surface, e.g. parallel hinges of a prism, are a
    # structural degeneracy that persists along the motion: a regular start)
    is_flat = bool(surface.is_flat) or len(locally_flat_vertices(surface)[0]) > 0
    res.frames.append(X.copy())
    res.fold_angles.append(np.degrees(model.edge_fold_angles(X)))
    res.residuals.append(model.residual_norm(X))

    # ------------------------------------------------------------- start direction
    if is_flat:
        branches = [given] if given is not None else \
            singular_branches(surface, guide=signs,
                              n_starts=4 if np.any(signs != 0) else None).branches
        if not branches:
            res.stopped_because = "failure"
            res.message = ("flat state: no first-order mode extends to second order "
                           "(Eq. 9); the pattern cannot fold rigidly from flat")
            res.warnings.append(res.message)
            return _finish(res)
        best = branches[0]
        rate = np.asarray(best.rates, float)
        res.branch = best.to_dict()
        res.branch["n_branches"] = len(branches)
        if np.any(signs != 0) and best.sign_agreement < 1.0:
            res.warnings.append(
                f"no second-order branch matches the M/V signs everywhere (best agreement "
                f"{best.sign_agreement:.2f})")
        k = _resolve_driver(surface, driver) if driver is not None else largest_entry(rate)
        if abs(rate[k]) < tol.BRANCH_ZERO_RATE * np.max(np.abs(rate)):
            raise OrigamiError(f"driver foldline {int(surface.foldlines[k])} does not move on "
                               f"the chosen branch")
        direction = 1.0 if rate[k] > 0 else -1.0
        # driver rate +1: X + h·vel moves the driver by h for either sign of h
        unit = rate / rate[k]
        key = ("velocity", unit.tobytes(), pin_panel or 0)
        if key not in memo:
            memo[key] = hinge_rates_to_vertex_velocities(surface, unit, X,
                                                         root=pin_panel or 0)
        vel = memo[key]
    else:
        # among equal largest |fold angles| (a Miura's mountains and valleys) the lowest
        # foldline, as from flat, and of those with a target's sign the lowest: np.argmax
        # took whichever rounding made a unit in the last place larger, a mountain or a
        # valley
        k = _resolve_driver(surface, driver) if driver is not None else \
            _tied_driver(rho0, to_degrees)
        if branch is not None and np.any(signs != 0):
            t = _tangent(model, X, k, method=linear_solver)
            # rates of all folds along the tangent: choose the sign matching `signs`
            dr = np.array([model.fold_angle_gradient(X, j) @ t.ravel()
                           for j in range(len(model.foldlines))])
            direction = 1.0 if float(dr @ signs) >= 0 else -1.0
        else:
            direction = 1.0 if rho0[k] >= 0 else -1.0
        vel = None
    res.driver = int(surface.foldlines[k])
    start = float(rho0[k])
    if to_degrees is None:
        target = direction * (math.pi - math.radians(flat_tol_degrees))
        toward_flat_fold = True
    else:
        target = math.radians(float(to_degrees))
        toward_flat_fold = False
        follows = not mirror and given is None and (branch is None or isinstance(branch, str))
        if (target - start) * direction < 0:
            if follows and (np.any(signs != 0) if is_flat else target * start < 0):
                # the assignment decides the side (a folded start's: the sign of its driver's
                # fold, the letter of a folded state), the number asked for the driver's
                # |fold|: fold the driver to the mirrored target
                res.warnings.append(
                    f"to_degrees={math.degrees(target):+.6g}° would fold the mirror image of "
                    f"the assignment (driver edge {int(surface.foldlines[k])} is "
                    f"{surface.assignment[surface.foldlines[k]]}): folding it to "
                    f"{-math.degrees(target):+.6g}° instead (mirror=True folds the mirror "
                    f"image)")
                target = -target
                if (target - start) * direction < 0:     # a folded start unfolds to it
                    direction = -direction
            else:
                direction = -direction
                if is_flat:
                    res.mirrored = True
                    res.warnings.append("the target lies on the other side: following the "
                                        "branch with reversed rates (the mirror image: M/V "
                                        "swapped)")
    if abs(target) >= math.pi:
        raise OrigamiError(f"target fold angle {math.degrees(target):.6g}° is outside (−180, 180)")
    frame_targets = start + (target - start) * np.arange(1, frames + 1) / frames
    # folding back to 0 on a surface that is not flat: the end may be the flat state
    flat_target = abs(target) <= tol.ANGLE_REACHED and not is_flat
    flat_end = False
    flat_lim = math.pi - math.radians(flat_tol_degrees)

    # ------------------------------------------------------------- first step off flat
    cur = start
    if is_flat:
        h = math.radians(min(step_degrees, 1.0)) * direction
        Xp = X + h * vel
        first = memo.setdefault(("first step", key, k, h, linear_solver, grow_steps), [])
        Xn, ok, it, hist, solve = _corrector(model, Xp, k, start + h, tol_abs, max_iter=12,
                                             memo=first, method=linear_solver,
                                             chord=grow_steps)
        if not ok:
            res.stopped_because = "failure"
            res.message = (f"could not leave the flat state along the chosen branch "
                           f"(residual {hist[-1]:.3g})")
            res.warnings.append(res.message)
            return _finish(res)
        secant = (Xn - X) / h
        X = Xn
        cur = start + h
        res.newton_iterations.append(it)
        h_last = h
    else:
        solve, secant, h_last = None, None, None
    # economical mode along the secant: the last two secants give the path's curvature,
    # and the predictor is second order (see the loop)
    curved = grow_steps and follow_secant
    secant_prev = h_prev = None
    base_nullity = None
    base_state = None            # economical mode: (X, driver) of the first output frame
    steps = 0
    rho_prev = model.fold_angles(X)
    h_max = math.radians(step_degrees)
    h_next = h_max               # the step to try first: twice the last accepted one
    # economical mode with a loosened target: the corrector starts with the last accepted
    # state's factorisation (a strict target is judged on Newton's own iterates: chord steps
    # that stop just under it let a shaky drawing creep along at the tolerance — Origami
    # Simulator's miura_sharpangle.svg then "folds" 6°)
    reuse = grow_steps and residual_tol is not None
    for fi, ft in enumerate(frame_targets):
        stop = None
        while abs(ft - cur) > tol.ANGLE_REACHED:
            if steps >= max_steps:
                stop = "failure"
                res.message = f"max_steps={max_steps} reached"
                break
            h0 = min(h_max, abs(ft - cur))
            # the smallest step tried is h0 / 2⁷ (eight halvings from h0); with
            # ``grow_steps`` a step starts at twice the last accepted size instead of at h0
            # again, so the sizes that just failed are not all tried again at every step
            h_min = h0 * 0.5 ** 7
            h = math.copysign(max(min(h0, h_next), h_min) if grow_steps else h0, ft - cur)
            ok = False
            if reuse and solve is None:          # kept: the corrector's chord steps use it
                solve = _ls_solver(_augmented(model, X, k, None)[0],
                                   perm=_normal_ordering(model), method=linear_solver)
            t = _tangent(model, X, k, solve, method=linear_solver)
            acc = None
            if curved and secant_prev is not None:
                # second-order predictor: the secants (X_k − X_{k−1}) / h_k are the path's
                # velocity at the steps' midpoints, so their difference over the midpoints'
                # distance is its second derivative a; the velocity at X is the last secant
                # plus a·h_k/2, and X + h t + a h²/2 lands O(h³) off the path, where the
                # tangent alone lands O(h²) off (one Newton iteration fewer per step)
                acc = (secant - secant_prev) / (0.5 * (h_last + h_prev))
                t = _keep_direction(model, X, k, solve, secant + 0.5 * h_last * acc,
                                    linear_solver)
            elif follow_secant and secant is not None:
                t = _keep_direction(model, X, k, solve, secant, linear_solver)
            while True:
                Xp = X + h * t if acc is None else X + h * t + 0.5 * h * h * acc
                Xn, ok, it, hist, solve_n = _corrector(model, Xp, k, cur + h, tol_abs,
                                                       method=linear_solver,
                                                       chord=grow_steps,
                                                       solve0=solve if reuse else None)
                if ok:
                    # a jump to another branch shows up as a large corrector move
                    move = np.linalg.norm(Xn - Xp) / max(np.linalg.norm(h * t), tol.TINY)
                    if move < 0.5 or abs(h) < tol.MIN_STEP_RAD:
                        break
                    ok = False
                if abs(h) * 0.5 < h_min * (1.0 - tol.STEP_SIZE_SLACK):
                    break
                h *= 0.5
            steps += 1
            if ok and not (abs(h) >= h0 * (1.0 - tol.STEP_SIZE_SLACK) and h0 < h_next):
                # (a step cut short only to land on the frame's target does not shrink
                # the next one)
                h_next = min(h_max, 2.0 * abs(h))
            if not ok:
                stop = "failure"
                res.message = (f"corrector failed near driver angle "
                               f"{math.degrees(cur):.6g}° (residual {hist[-1]:.3g})")
                break
            # a predictor accepted as it was leaves no factorisation: the economical mode
            # predicts the next tangent with the previous one (a step older, the corrector
            # absorbs the difference)
            secant_prev, h_prev = secant, h_last
            secant, h_last = (Xn - X) / h, h
            X, solve = Xn, (solve_n if solve_n is not None or not grow_steps else solve)
            cur += h
            res.newton_iterations.append(it)
            rho = model.fold_angles(X)
            rho_un = rho_prev + _wrap(rho - rho_prev)       # continuous through ±180°
            reached = (np.abs(rho_un) >= flat_lim) & (np.abs(rho_un) > np.abs(rho_prev) + tol.ANGLE_GROWS)
            rho_prev = rho_un
            if reached.any() and stop_at_flat_folded:
                stop = "flat-folded"
                break
        if stop == "failure":
            res.stopped_because = "failure"
            res.warnings.append(res.message)
            break
        if stop is None and fi == len(frame_targets) - 1 and flat_target and \
                np.max(np.abs(model.fold_angles(X))) <= math.radians(tol.FOLD_FLAT_END_DEG):
            # the target is the flat state: land on it (the driver's corrector leaves the
            # other folds up to FOLD_FLAT_END_DEG off it, on a branch next to it)
            Xf = _land_flat(model, X, tol_abs, method=linear_solver)
            if Xf is not None:
                X, flat_end = Xf, True
        res.frames.append(X.copy())
        res.fold_angles.append(np.degrees(model.edge_fold_angles(X)))
        res.residuals.append(model.residual_norm(X))
        if check_rank and grow_steps:
            if base_state is None:
                base_state = (X.copy(), cur)     # compared with the end state below
        elif check_rank:
            nul = _nullity(model, X)
            if base_nullity is None:
                base_nullity = nul
            elif flat_end:
                # every flat state is a bifurcation point of a generic rigid origami: more
                # first-order modes there is expected, not a stop (Tachi, §2.2)
                res.modes_at_ends = (base_nullity, nul)
            elif nul != base_nullity:
                res.stopped_because = "bifurcation"
                res.message = (f"rank change of the constraint Jacobian at driver angle "
                               f"{math.degrees(cur):.6g}° ({base_nullity} → {nul} modes)")
                res.warnings.append(res.message)
                break
        if check_collisions:
            hit = panels_interpenetrate(surface, X)
            if hit is not None:
                res.stopped_because = "interpenetration"
                res.message = (f"panels {hit[0]} and {hit[1]} cross at driver angle "
                               f"{math.degrees(cur):.6g}°")
                res.warnings.append(res.message)
                break
        if stop == "flat-folded":
            res.stopped_because = "flat-folded"
            break
        why = frame_check(res) if frame_check is not None else None
        if why:
            res.stopped_because = "stopped"
            res.message = str(why)
            break
    else:
        res.stopped_because = "flat" if flat_end else "flat-folded" if (
            toward_flat_fold and np.max(np.abs(rho_prev)) >= flat_lim - tol.FLAT_LIMIT_SLACK) \
            else "target"
    if base_state is not None and res.stopped_because in ("target", "flat", "flat-folded") \
            and len(res.frames) > 2:
        # economical mode: the rank at the first output frame against the one at the end
        # (a run that fails on the way needs neither); a change in between that does not
        # last to the end is not seen
        base_nullity, nul = _nullity(model, base_state[0]), _nullity(model, X)
        res.modes_at_ends = (base_nullity, nul)
        if nul != base_nullity and not flat_end:
            res.stopped_because = "bifurcation"
            res.message = (f"rank change of the constraint Jacobian between driver angle "
                           f"{math.degrees(base_state[1]):.6g}° and "
                           f"{math.degrees(cur):.6g}° ({base_nullity} → {nul} modes)")
            res.warnings.append(res.message)
    res.success = res.stopped_because in ("target", "flat", "flat-folded")
    if res.stopped_because == "flat" and not res.message:
        modes = "" if res.modes_at_ends is None or res.modes_at_ends[0] == \
            res.modes_at_ends[1] else (f"; {res.modes_at_ends[0]} → {res.modes_at_ends[1]} "
                                       f"first-order modes there, where the motions of the "
                                       f"pattern meet: folding on from it may follow another "
                                       f"branch")
        res.message = f"the motion reached its target, the flat state, after " \
                      f"{steps} steps{modes}"
    if not res.message:
        res.message = (f"{res.stopped_because}: driver at "
                       f"{res.fold_angles[-1][res.driver]:.6g}° after {steps} steps")
    return _finish(res)


def _finish(res):
    for w in res.warnings:
        warnings.warn(w, OrigamiWarning, stacklevel=3)
    return res


def _nullity(model, X, rel=tol.NULLITY_REL):
    """Number of non-trivial first-order modes of the (pinned) model at X (dense eigenvalues
    of JᵀJ, their square roots ranked at ``rel`` × σ_max)."""
    J = model.jacobian(X)
    if J.shape[0] == 0:
        return J.shape[1]
    M = (J.T @ J).toarray()
    sv = np.sqrt(np.maximum(np.linalg.eigvalsh(M), 0.0))
    return int(len(sv) - numerical_rank(sv, rel, refine=False).rank)
