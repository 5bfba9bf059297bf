"""Evidence for a finite motion: a continuation of a regular state in vertex coordinates
with rigid panels (:func:`continuation_test`), and from singular (flat or partly flat)
states the folding simulator along a second-order branch (:func:`singular_continuation`).

A mechanism converges in a few corrector iterations per step while an invariant changes in
proportion to the path length; a shaky structure leaves a residual of order h² that the
truncated corrector cannot remove.
"""
from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ...errors import AnalysisGaveUp, OrigamiError, OrigamiWarning
from ... import tolerances as tol
from ..folding import RigidPanelModel, simulate_folding
from ..kinematics import sparse_small_singular
from ..linalg import largest_entry, numerical_rank
from ..sparse_spd import SPDFactor

__all__ = ["continuation_test", "singular_continuation", "try_branches"]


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
        r = numerical_rank(sv, rank_tol, cut=cut, refine=False).rank
        return smax, n - r, Vt[r:].T
    smax, sv, V = sparse_small_singular(J, rank_tol if cut is None else tol.TINY)
    c = rank_tol * smax if cut is None else cut
    m = int(np.sum(sv <= c))
    return smax, m, V[:, :m]


def _bordered_step(J, N, r, damping=tol.CORRECTOR_DAMPING):
    """Gauss–Newton step Δ minimising |J Δ + r| subject to Nᵀ Δ = 0 (the pseudo-inverse
    truncated at the known rank, without an SVD): the sparse bordered system
    [[JᵀJ, N], [Nᵀ, 0]] [Δ; λ] = [−Jᵀ r; 0]."""
    M = (J.T @ J).tocsc()
    d = M.diagonal()
    M = M + damping * (float(np.mean(d)) if len(d) else 1.0) * sp.identity(M.shape[0],
                                                                              format="csc")
    K = sp.bmat([[M, sp.csr_matrix(N)], [sp.csr_matrix(N.T), None]]).tocsc()
    sol = spla.spsolve(K, np.concatenate([-(J.T @ r), np.zeros(N.shape[1])]))
    return np.asarray(sol).ravel()[:M.shape[0]]


def _refresh_modes(J, N, shift=tol.INVERSE_ITERATION_SHIFT):
    """Orthonormal basis of the modes at a new point from the previous one: one step of
    block inverse iteration with (JᵀJ + μ I), μ = ``shift`` × mean diagonal."""
    M = (J.T @ J).tocsc()
    d = M.diagonal()
    M = M + shift * (float(np.mean(d)) if len(d) else 1.0) * sp.identity(M.shape[0],
                                                                          format="csc")
    Y = SPDFactor(M).solve(np.asarray(N, float))
    Q, _ = np.linalg.qr(Y.reshape(len(Y), -1))
    return Q


def continuation_test(surface, *, n_steps=6, step_degrees=None, seed=0,
                      rank_tol=tol.CONTINUATION_RANK_REL,
                      direction=None, max_iter=6, precision=0.0, budget=None):
    """Evidence for a finite motion of a non-flat state (docs/method.md §6).

    Predictor along a first-order mode of the rigid-panel model (a random combination, or
    ``direction`` (V, 3)), corrector Gauss–Newton with the pseudo-inverse truncated at the
    start's rank (docs/method.md §14.1), i.e. steps orthogonal to the current modes, solved as
    sparse least squares [J; Nᵀ] Δ = [−r; 0]. A mechanism converges in 1–3 iterations per step, the
    fold angles change in proportion to the path length, and the number of modes stays
    constant; a shaky structure does not converge (the truncated corrector cannot crawl
    back).

    Returns a JSON-ready dict: ``finite`` (bool), ``modes`` (nullity at the start),
    ``iterations`` per step, ``residuals``, ``fold_change`` (max |Δρ| in rad after each
    step), ``path`` (driver-normalised path length), ``linear_ratio`` (fold change at the
    end over that at half way, ≈ 2 for a mechanism), ``rank_constant``, ``reason``.

    ``precision`` is the relative data precision
    (:func:`~freecad_origami.core.kinematics.data_precision`): rounded input data is only a
    mechanism to that precision, so the corrector's target residual is
    max(CONTINUATION_RESIDUAL_MIN, 10·precision)·scale, and the default step (1°, or larger
    for imprecise data) keeps the O(h²) residual of a shaky structure far above it.
    """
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
        step_degrees = max(1.0, math.degrees(math.sqrt(tol.STEP_PER_PRECISION * precision)))
    h = math.radians(step_degrees)
    res_tol = max(tol.CONTINUATION_RESIDUAL_MIN, 10.0 * precision) * s
    out["step_degrees"] = float(step_degrees)
    out["residual_tol"] = float(res_tol)
    rho0 = model.fold_angles(X0)
    X = X0.copy()
    path = 0.0
    for step in range(n_steps):
        G = gradient_matrix(X)
        rate = float(np.max(np.abs(G @ tvec)))
        if rate <= tol.RATE_VANISHES:
            out["reason"] = "the mode does not change any fold angle"
            return out
        tvec = tvec / rate                      # one radian of the fastest fold per unit
        full = np.zeros(3 * len(X))
        full[model.free_cols] = h * tvec
        Xk = X + full.reshape(-1, 3)
        # corrector moves orthogonally to the current modes: the pseudo-inverse truncated
        # at the start's rank (docs/method.md §14.1): min |J Δ + r| subject to Nᵀ Δ = 0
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


#: second-order branches followed before 'no finite motion' is said. Every branch a search
#: returns is tried up to this many: which of several branches folds and which jumps off
#: depends on rounding (Origami Simulator's reschTriTessellation.svg has 4; with numpy 1.24 /
#: scipy 1.10 the fourth folds, with numpy 2 the second), so stopping after two made the
#: verdict depend on the machine.
BRANCHES_TRIED_MAX = 8


def try_branches(surface, branches, prec, budget, tries=BRANCHES_TRIED_MAX):
    """:func:`singular_continuation` along the first ``tries`` second-order branches (best
    sign agreement first) until one folds: (ok, info, branch). A flat state with many
    branches may fold along some and not others (or the start may jump off one); 'no
    finite motion' is said only after each was tried. ``info['branches_tried']`` counts."""
    info, best = {}, branches[0]
    shared = {}         # one folding model (and its caches) for every run from this state
    for i, b in enumerate(branches[:max(1, tries)]):
        budget.check("continuation (folding simulation)", f"{i} branch(es) tried")
        # above LOOSE_PRECISION_MAX the looser run is only reported, and only the first
        # branch's report is kept: the others skip it
        ok, info = singular_continuation(surface, b.rates, given=b, precision=prec,
                                         report_loose=i == 0, shared=shared,
                                         budget=budget, done=f"{i} branch(es) tried")
        info["branches_tried"] = i + 1
        if ok:
            return True, info, b
        if i == 0:
            first_fail = info
    first_fail["branches_tried"] = info["branches_tried"]
    return False, first_fail, best


def singular_continuation(surface, branch_rates, n_frames=4, degrees=6.0, given=None,
                          precision=0.0, report_loose=True, shared=None, budget=None,
                          done=""):
    """Fold a singular (flat or partly flat) state a few degrees along a second-order
    branch with :func:`~freecad_origami.core.folding.simulate_folding`; (ok, info).

    Evidence for a finite motion: the target is reached with ≤ 5 corrector iterations per
    step, and the vertex displacement from the start (an invariant independent of the
    driven fold) grows in proportion to the driver angle (last frame ≈ 2 × the middle one).

    The corrector first aims at the strict residual (STRICT_RESIDUAL × scale). Data rounded
    to a few digits are a mechanism only to their relative ``precision``, and float64
    corrections on a model of a few hundred vertices do not always reach the strict target
    either: if the strict run fails it is repeated with the target 10 × max(precision,
    LOOSE_RESIDUAL_MIN) × scale. A shaky state folded by Θ leaves a residual of order
    Θ² × scale, so the looser run folds far enough for that to exceed the target
    LOOSE_MARGIN-fold: Θ = max(``degrees``, √(LOOSE_MARGIN × 10 × precision) rad) — 6° for
    a precision of 10⁻⁵, 13° for a drawing with 3–4 digits. Above LOOSE_PRECISION_MAX
    that still does not tell a mechanism from a shaky pattern (a generic grid rounded to a
    few digits folds within such a target too): the looser run is then only reported
    (``at_precision``) beside the strict failure. The looser run is made only when the
    strict corrector was the problem: a strict run that reached its target quickly but
    whose displacement did not grow (``jump``) is the verdict. ``info`` says which target
    was used (``residual_tol``, ``strict``), how far it folded (``degrees``) and, for the
    looser one, why the strict one failed. ``report_loose=False`` skips the looser run
    where it would only be reported (precision above LOOSE_PRECISION_MAX). ``shared`` (a
    dict): the folding model kept there is reused by the runs from this state (the looser
    run replays the strict one's first step instead of computing it again). ``budget``
    (:class:`~freecad_origami.core.kinematics.Budget`, optional) is checked after every
    folded frame and before the looser run (step 'continuation (folding simulation)', what
    was done so far: ``done`` and the frames of this run).
    """
    stage = {"budget": budget, "done": done, "run": "strict"}
    shared = {} if shared is None else shared
    s = float(surface.scale)
    ok, info = _fold_a_little(surface, branch_rates, n_frames, degrees, given, None,
                               shared, stage=stage)
    info["residual_tol"] = tol.STRICT_RESIDUAL * s
    info["strict"] = True
    info["degrees"] = float(degrees)
    if ok or info.get("jump"):
        # reached the target and failed only the displacement test (a jump): a looser
        # corrector target cannot turn a jump into a motion, so it is not tried
        return ok, info
    if precision > tol.LOOSE_PRECISION_MAX and not report_loose:
        return False, info
    rel = 10.0 * max(precision, tol.LOOSE_RESIDUAL_MIN)
    loose = rel * s
    far = max(float(degrees), math.degrees(math.sqrt(tol.LOOSE_MARGIN * rel)))
    stage["run"] = "looser (data precision)"
    _check_budget(stage, "the strict run failed")
    ok2, info2 = _fold_a_little(surface, branch_rates, n_frames, far, given, loose,
                                 shared, stage=stage)
    info2["residual_tol"] = loose
    info2["strict"] = False
    info2["degrees"] = far
    info2["strict_result"] = info.get("reason", "")
    if precision > tol.LOOSE_PRECISION_MAX:
        info["at_precision"] = {"finite": bool(ok2), "residual_tol": loose, "degrees": far,
                                "reason": info2.get("reason", "")}
        if ok2:
            info["reason"] = (
                f"{info['reason']}; within the drawing's precision (relative {precision:.2g}, "
                f"corrector target {loose:.3g}) it folds {far:.3g}° along this branch, but at "
                f"that precision a motion cannot be told from a shaky pattern: as drawn it is "
                f"not a mechanism, to its precision it may be (making the drawing exact "
                f"would tell)")
            info["exact_by"] = "snap"      # each front end names its own way to do that
        return False, info
    if ok2:
        info2["reason"] = (f"{info2['reason']}, only to the data's precision (relative "
                           f"{precision:.2g}: corrector target {loose:.3g} = 10 × max(precision, "
                           f"{tol.LOOSE_RESIDUAL_MIN:g}) × scale, over {far:.3g}° so that a "
                           f"shaky state would leave {tol.LOOSE_MARGIN:g}× that); at the strict "
                           f"target {tol.STRICT_RESIDUAL * s:.3g} it failed "
                           f"({info['reason']}). The drawing is rigid-foldable to its "
                           f"precision: designing it (Eq. 10) makes the motion exact by "
                           f"moving vertices by about that much")
        info2["exact_by"] = "design"
    return ok2, info2


#: the step a time limit names when it runs out in a folding run of the analysis
FOLDING_STEP = "continuation (folding simulation)"


def _check_budget(stage, what):
    """The time limit of a folding run of the analysis (``stage``: budget, what was done
    before this run, which run it is)."""
    budget = stage.get("budget")
    if budget is not None:
        done = "; ".join(x for x in (stage.get("done"), f"{stage['run']} run: {what}") if x)
        budget.check(FOLDING_STEP, done)


def _fold_a_little(surface, branch_rates, n_frames, degrees, given, residual_tol, shared,
                   stage=None):
    rates = np.asarray(branch_rates, float)
    k = largest_entry(rates)
    rho_k = math.degrees(float(surface.fold_angles[surface.foldlines[k]]))
    if abs(rho_k + math.copysign(degrees, rates[k])) >= 180.0:
        rates = -rates                      # move away from a flat-folded ±180°
    target = rho_k + math.copysign(degrees, rates[k])
    branch = rates if given is None else dataclasses.replace(given, rates=rates)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OrigamiWarning)
        try:
            if "model" not in shared:
                shared["model"] = RigidPanelModel(surface, pin_panel=0)
            res = simulate_folding(surface, to_degrees=target, frames=n_frames,
                                   driver=int(surface.foldlines[k]), branch=branch,
                                   step_degrees=2.0, check_collisions=False,
                                   stop_at_flat_folded=False, residual_tol=residual_tol,
                                   frame_check=_frame_check(stage, n_frames),
                                   grow_steps=True,
                                   model=shared["model"], follow_secant=True)
        except AnalysisGaveUp:
            raise                         # the time limit: not a verdict on the motion
        except OrigamiError as exc:
            return False, {"finite": False, "reason": str(exc)}
    info = res.to_dict()
    its = res.newton_iterations
    d = (res.fold_angles[-1] - res.fold_angles[0] + 180.0) % 360.0 - 180.0
    moved = float(np.max(np.abs(d)))
    disp = _displacements(res)
    ratio = disp[-1] / disp[len(disp) // 2] if len(disp) >= 3 and disp[len(disp) // 2] > 0 \
        else math.nan
    expected = (len(disp) - 1) / (len(disp) // 2) if len(disp) >= 3 else math.nan
    info["displacement_ratio"] = ratio
    linear = bool(math.isfinite(ratio) and abs(ratio - expected) <= tol.JUMP_SLACK * expected)
    quick = res.stopped_because == "target" and (max(its) if its else 99) <= 5 and \
        moved >= 0.5 * degrees
    ok = quick and linear
    info["finite"] = bool(ok)
    # a jump: the corrector reached its targets quickly but the displacement did not grow
    # with the fold, at the end or (the run stopped there) at an earlier frame
    info["jump"] = bool((quick and not linear) or res.stopped_because == "stopped")
    if ok:
        info["reason"] = (f"folded {moved:.3g}° along the branch, ≤ {max(its) if its else 0} "
                          f"corrector iterations per step")
    elif res.stopped_because == "stopped":
        info["reason"] = res.message
    elif res.stopped_because == "target" and not linear:
        info["reason"] = (f"{res.message}, but the displacement from the start did not grow "
                          f"with the fold (ratio {ratio:.3g}, expected {expected:.3g}): a "
                          f"jump, not a motion")
    else:
        info["reason"] = res.message
    return ok, info


def _displacements(res):
    """Largest vertex displacement from the start state, per frame."""
    return [float(np.max(np.linalg.norm(X - res.frames[0], axis=1))) for X in res.frames]


def _frame_check(stage, n_frames):
    """``frame_check`` of an analysis' folding run: the time limit after every frame
    (:func:`_check_budget`), then :func:`_jump_shown`."""
    if not stage or stage.get("budget") is None:
        return _jump_shown

    def check(res):
        _check_budget(stage, f"{len(res.frames) - 1} of {n_frames} frame(s) folded")
        return _jump_shown(res)
    return check


def _jump_shown(res):
    """``frame_check`` of the folding simulation: once two frames past the start exist, a
    displacement from the start that has stopped growing (frame j less than 1 +
    :data:`~freecad_origami.tolerances.JUMP_STALL` times frame 1, for frames reached in ≤ 5
    corrector iterations) is a jump; the rest of the motion is not run."""
    j = len(res.frames) - 1
    if j < 2 or max(res.newton_iterations, default=0) > 5:
        return None
    disp = _displacements(res)
    if disp[1] <= 0:
        return None
    ratio = disp[j] / disp[1]
    if ratio >= 1.0 + tol.JUMP_STALL:
        return None
    return (f"stopped at frame {j} of the motion (driver "
            f"{res.fold_angles[-1][res.driver]:.3g}°): the displacement from the start "
            f"stopped growing with the fold (frame {j} over frame 1: {ratio:.5g}, expected "
            f"{j}): a jump, not a motion")
