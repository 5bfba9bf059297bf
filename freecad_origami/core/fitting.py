"""Fit a design to a target surface while keeping its constraints (issue #17, paper Eq. 13–16).

The drag step of the paper moves a design along its constraint set: a requested vertex
motion ΔX₀ is projected on the tangent space of the hard constraints, Δ = (I − C⁺C) Δ₀
(Eq. 16), and Newton–Raphson brings the state back onto the constraints. Fitting repeats
that step with the requested motion ΔX₀ = (closest point on the target − x) for every
vertex (or only its component along the target's normal): each step is the least-squares
best motion towards the target among the motions the constraints allow, i.e. a
Gauss–Newton step of min Σ_v |x_v − Q(x_v)|² on the constraint set. So whatever holds for
the design — Eq. 11 (a first-order mode, the reciprocal figure), planarity, developability
and flat-foldability (a quadrivalent mesh that is finitely rigid-foldable, paper §5) —
holds to the solver's tolerance for every state the fit passes through.

The loop (:func:`fit_to_target`):

1. an optional rigid alignment (iterated closest points with the best rotation and
   translation, which leave every rigid-motion-invariant constraint exactly as it was);
2. constrained drag steps towards the closest points, the displacement capped at a
   fraction of the mean edge per step (the Newton corrector's basin); a rejected step halves
   the step fraction, an accepted one lets it grow back;
3. stop when the largest distance is below ``tol`` × the target's size, when the RMS
   distance has stopped improving for a few steps, or at ``max_seconds``.

The best state seen (smallest largest distance) is returned with its distances (max, RMS),
the constraint residual and the history.

A :class:`~freecad_origami.core.surface.Surface` given directly is set up by
:func:`fitting_state`: a folded quadrivalent mesh keeps Eq. 11, panel planarity,
developability and flat-foldability at every interior vertex (paper §5: such a mesh with a
3D state is finitely rigid-foldable); other surfaces keep their recipe's constraints
(:func:`~freecad_origami.core.recipes.recipe_options`). A flat state (Eq. 10 with the
vertices kept in the plane) cannot leave its plane: fold it first.
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np
import scipy.sparse as sp

from .. import tolerances as TOL
from ..errors import FlatFitError, SolverError
from ..results import Result
from .constraints import DesignError
from .design import DesignState
from .recipes import Design, recipe_options
from .solver import drag_step, initial_solution
from .surface import Surface
from .targets import check_target
from .weight_nullity import weight_nullity

__all__ = ["FitResult", "fit_to_target", "is_quad_mesh", "fitting_state", "fitting_options",
           "design_for_fitting", "fitted_design", "target_distances"]


@dataclasses.dataclass(kw_only=True)
class FitResult(Result):
    """Result of :func:`fit_to_target` (a :class:`~freecad_origami.results.Result`).

    ``surface`` (the fitted surface, in its folded state), ``state`` (its
    :class:`~freecad_origami.core.design.DesignState`), ``max_distance`` and
    ``rms_distance`` (of the vertices to the target), ``target_size`` (the target's
    bounding-box diagonal), ``relative_max_distance`` (= max / size), ``residual`` (max
    |hard constraint row|, dimensionless), ``iterations`` (drag steps tried), ``accepted``
    (steps accepted), ``constraints`` (the names of the constraints kept), ``points``
    (``"vertices"`` or ``"panels"``: whose distances), ``reached_tol`` (the largest distance
    reached the asked fraction of the size),
    ``initial_max_distance`` / ``initial_rms_distance`` (before fitting, after the rigid
    alignment when asked), ``aligned`` (the rigid alignment was applied), ``stopped_because``,
    ``time`` (CPU s), ``history`` (list of (step, max, rms) after each accepted step),
    ``alignment_translation`` (the rigid alignment's move of the fitted points' centroid,
    (3,)) and ``alignment_rotation`` (its turn, degrees; both 0 without alignment),
    ``size_ratio`` (the fitted points' bounding-box diagonal / the target's size: how much
    of the target the design covers)."""
    surface: object = None
    state: object = None
    max_distance: float = float("nan")
    rms_distance: float = float("nan")
    target_size: float = float("nan")
    residual: float = float("nan")
    iterations: int = 0
    accepted: int = 0
    constraints: list = dataclasses.field(default_factory=list)
    initial_max_distance: float = float("nan")
    initial_rms_distance: float = float("nan")
    points: str = "vertices"
    reached_tol: bool = False
    aligned: bool = False
    normal_only: bool = False
    stopped_because: str = ""
    time: float = 0.0
    history: list = dataclasses.field(default_factory=list)
    alignment_translation: list = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    alignment_rotation: float = 0.0
    size_ratio: float = float("nan")

    _json_exclude = ("surface", "state", "history")

    @property
    def relative_max_distance(self):
        return self.max_distance / self.target_size

    @property
    def alignment_distance(self):
        """Length of ``alignment_translation``."""
        return float(np.linalg.norm(self.alignment_translation))

    @property
    def relative_rms_distance(self):
        return self.rms_distance / self.target_size

    def _json_extra(self):
        return {"relative_max_distance": self.relative_max_distance,
                "relative_rms_distance": self.relative_rms_distance}


def target_distances(target, X):
    """(max, RMS) distance of the points X (k, 3) to ``target``."""
    X = np.asarray(X, dtype=float).reshape(-1, 3)
    Q, _ = target.closest_points(X)
    d = np.linalg.norm(Q - X, axis=1)
    return float(d.max()), float(np.sqrt(np.mean(d * d)))


class _FitPoints:
    """The points that are pulled onto the target: the vertices, or the panels' centroids
    (``"panels"``: the mid-surface of a corrugated sheet — a folded Miura's vertices lie
    alternately on two layers, its panel centroids half-way between them).

    ``points(X)`` (k, 3); ``request(d)`` the vertex motion (V, 3) asked for when the points
    should move by d (k, 3): for centroids, each vertex moves by the mean of its panels' d
    (the transpose of the averaging, normalised per vertex)."""

    def __init__(self, surface, which):
        self.which = which
        V = surface.n_vertices
        if which == "vertices":
            self.A = None
            return
        rows, cols, vals = [], [], []
        for i, p in enumerate(surface.panels):
            rows.extend([i] * len(p))
            cols.extend(int(v) for v in p)
            vals.extend([1.0 / len(p)] * len(p))
        self.A = sp.csr_matrix((vals, (rows, cols)), shape=(len(surface.panels), V))
        deg = np.asarray((self.A != 0).sum(axis=0)).ravel().astype(float)
        self.Bt = sp.diags(1.0 / np.maximum(deg, 1.0)) @ (self.A != 0).astype(float).T

    def points(self, X):
        return X if self.A is None else self.A @ X

    def request(self, d):
        return d if self.A is None else self.Bt @ d


def is_quad_mesh(surface):
    """Every panel a quadrilateral and every interior vertex of degree 4 (a quadrivalent
    mesh: the fit keeps developability and flat-foldability for it, paper §5)."""
    fans = surface.vertex_fans
    interior = surface.interior_vertices
    return (len(interior) > 0 and all(len(p) == 4 for p in surface.panels)
            and all(len(fans[v]) == 4 for v in interior))


def fitting_options(surface):
    """The DesignState options a fit of ``surface`` keeps (see :func:`fitting_state`)."""
    if is_quad_mesh(surface):
        return {"developable": "all", "flat_foldable": "all", "planarity": True}
    return recipe_options(surface)


def _solve_for_fitting(surface, label, solve_kw):
    """(options, SolveResult) of the initial solution of ``surface`` with the fit's constraints."""
    if surface.is_flat:
        problem = f"{label} is flat: a flat state cannot bend onto a target"
        raise FlatFitError(f"{problem}; fold it first", problem=problem)
    opts = fitting_options(surface)
    state = DesignState(surface, **opts)
    res = initial_solution(state, **solve_kw)
    if not res.success:
        raise SolverError(f"fitting {label}: its constraints "
                          f"({', '.join(state.constraint_dict())}) cannot be met near it: "
                          f"{res.message}")
    return opts, res


def design_for_fitting(surface, *, name=None, **solve_kw):
    """A :class:`~freecad_origami.core.recipes.Design` of the folded ``surface`` with the
    constraints a fit keeps (:func:`fitting_state`), solved by the initial solution, with its
    first-order mode count."""
    opts, res = _solve_for_fitting(surface, name or surface.name or "the surface", solve_kw)
    d = Design(name=name or surface.name or "design", source=surface, state=res.state,
               result=res, options=opts)
    if surface.n_vertices <= TOL.FIT_MODES_MAX_VERTICES:
        k, gap = weight_nullity(res.state)       # weight_modes' count, no dense SVD
        d.first_order_modes, d.mode_gap = int(k), float(gap)
    return d


def fitting_state(surface, **solve_kw):
    """A solved :class:`DesignState` of ``surface`` with the constraints a fit keeps.

    A folded quadrivalent mesh (every panel a quadrilateral, every interior vertex of degree
    4): Eq. 11 + planarity + developability + flat-foldability at every interior vertex (paper
    §5). Any other surface: its recipe's constraints. Raises
    :class:`~freecad_origami.errors.FlatFitError` (a DesignError) for a flat surface and
    :class:`~freecad_origami.errors.SolverError` when the constraints cannot be met near it.
    The first-order modes are not counted (:func:`design_for_fitting` does)."""
    return _solve_for_fitting(surface, surface.name or "the surface", solve_kw)[1].state


def fitted_design(design, fit):
    """The :class:`~freecad_origami.core.recipes.Design` ``design`` moved to the fitted state
    of ``fit`` (a :class:`FitResult`); its options record the fit's distances."""
    out = Design(name=design.name, source=design.source, state=fit.state,
                 result=design.result, options=dict(design.options))
    if fit.state.n_vertices <= TOL.FIT_MODES_MAX_VERTICES:
        k, gap = weight_nullity(fit.state)
        out.first_order_modes, out.mode_gap = int(k), float(gap)
    return out


def _as_state(design_or_state):
    if isinstance(design_or_state, DesignState):
        state = design_or_state
    elif isinstance(design_or_state, Surface):
        state = fitting_state(design_or_state)
    elif isinstance(getattr(design_or_state, "state", None), DesignState):
        state = design_or_state.state                 # a recipes.Design or a FitResult
    else:
        raise DesignError(f"fit_to_target needs a Design, a DesignState or a Surface, not "
                          f"{type(design_or_state).__name__}")
    if state.options.get("flat") or state.options.get("keep_flat"):
        problem = ("the design is a flat state (Eq. 10, vertices kept in the pattern's "
                   "plane): it cannot bend onto a target")
        raise FlatFitError(f"{problem}; fold it first and fit the folded surface",
                           problem=problem)
    if not state.max_residual() <= TOL.RESIDUAL_REL:
        res = initial_solution(state)
        if not res.success:
            raise SolverError(f"the design does not satisfy its constraints "
                              f"(max residual {state.max_residual():.3g}) and could not be "
                              f"solved: {res.message}")
        state = res.state
    return state


def _kabsch(P, Q):
    """Rotation R and translation t minimising Σ |R p + t − q|² (proper rotation)."""
    cp, cq = P.mean(axis=0), Q.mean(axis=0)
    H = (P - cp).T @ (Q - cq)
    U, _, Vt = np.linalg.svd(H)
    dfix = np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0
    R = Vt.T @ np.diag([1.0, 1.0, dfix]) @ U.T
    return R, cq - R @ cp


def _rigid_align(state, target, fp, iterations=TOL.FIT_ALIGN_ITERATIONS, deadline=None):
    """(state, aligned, out of time): the state moved rigidly by iterated closest points (of
    the fit points ``fp``), or ``state`` when that does not help or would break a constraint
    that is not rigid-motion invariant. Stops at the CPU time ``deadline``
    (``time.process_time()``) with the best alignment so far."""
    X = state.X.copy()
    rms0 = target_distances(target, fp.points(X))[1]
    best, best_rms = None, rms0
    late = False
    for _ in range(iterations):
        if deadline is not None and time.process_time() > deadline:
            late = True
            break
        P = fp.points(X)
        Q, _ = target.closest_points(P)
        R, t = _kabsch(P, Q)
        X = X @ R.T + t
        rms = target_distances(target, fp.points(X))[1]
        if rms < best_rms:
            gain = best_rms - rms
            best, best_rms = X.copy(), rms
            if gain > TOL.FIT_STALL_REL * target.size:
                continue
        break
    if best is None:
        return state, False, late
    moved = state.with_X(best)
    if not moved.max_residual() <= TOL.RESIDUAL_REL:
        return state, False, late
    return moved, True, late


def _polish(state):
    """``state`` with its constraints met to round-off (one more Newton correction, no motion):
    the drag steps stop at ``RESIDUAL_REL``, and an independent folding simulation, which
    keeps the panels congruent to ~1e-12 of the model's size, needs the mechanism exact to
    better than that. The state itself when the correction does not converge."""
    step = drag_step(state, np.zeros((state.n_vertices, 3)),
                     tol_residual=TOL.FIT_POLISH_RESIDUAL, reuse=False)
    return step.state if step.success else state


def _out_of_time(max_seconds, where):
    return f"the time budget of {max_seconds:g} CPU s (spent during {where})"


def fit_to_target(design_or_state, target, *, max_seconds=TOL.FIT_MAX_SECONDS,
                  tol=TOL.FIT_DISTANCE_REL, max_iterations=TOL.FIT_MAX_ITERATIONS,
                  points="auto", normal_only=False, align=True,
                  max_step_rel=TOL.FIT_MAX_STEP_REL, patience=TOL.FIT_PATIENCE,
                  callback=None):
    """Pull a design onto ``target`` with constrained drag steps; returns a :class:`FitResult`.

    ``design_or_state``: a :class:`~freecad_origami.core.recipes.Design`, a
    :class:`~freecad_origami.core.design.DesignState` (a folded one: a flat state cannot bend)
    or a folded :class:`~freecad_origami.core.surface.Surface` (set up by
    :func:`fitting_state`). ``target``: anything with ``closest_points(P) -> (Q, N)`` and
    ``size`` (:mod:`freecad_origami.core.targets`).

    ``points``: what lies on the target — ``"vertices"``, ``"panels"`` (the panel centroids:
    the mid-surface of a corrugated sheet, which keeps its fold; pulling a folded Miura's
    two layers of vertices onto one surface would unfold it) or ``"auto"`` (panels for a
    quadrivalent mesh, else vertices). The distances reported are those of these points.
    ``tol``: stop when the largest distance is ≤ ``tol`` × ``target.size``.
    ``max_seconds``: budget in CPU seconds of this process (the best state so far is
    returned; CPU time, so that a loaded machine gives the same fit).
    ``normal_only``: request only the normal component of (closest point − point) (the
    points may slide along the target). ``align``: start with a rigid alignment.
    ``max_step_rel``: the largest vertex motion requested per step, in mean edges.
    ``patience``: accepted steps without a better RMS distance before stopping.
    ``callback(step, state, max, rms)``: called after each accepted step.

    ``success`` means: the constraints hold (max residual ≤ ``tolerances.RESIDUAL_REL``);
    ``reached_tol``: the largest distance also reached ``tol`` × size — when it did not,
    ``warnings`` says how far it got and why the fit stopped.
    """
    t0 = time.process_time()
    for label, value in (("tol", tol), ("max_seconds", max_seconds),
                         ("max_step_rel", max_step_rel)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) \
                or not (np.isfinite(value) and value > 0):
            raise DesignError(f"fit_to_target: {label} must be a positive number, got "
                              f"{value!r}")
    target = check_target(target)
    size = float(target.size)
    state = _as_state(design_or_state)
    if points == "auto":
        points = "panels" if is_quad_mesh(state.surface) else "vertices"
    if points not in ("vertices", "panels"):
        raise DesignError(f"points must be 'auto', 'vertices' or 'panels', not {points!r}")
    fp = _FitPoints(state.surface, points)
    aligned = late = False
    deadline = t0 + float(max_seconds)
    before = fp.points(state.X)
    if align:
        state, aligned, late = _rigid_align(state, target, fp, deadline=deadline)
    shift, turn = _rigid_motion(before, fp.points(state.X))
    mx, rms = target_distances(target, fp.points(state.X))
    initial = (mx, rms)
    best = (mx, rms, state)
    history = [(0, mx, rms)]
    frac = 1.0
    cap = float(max_step_rel) * state.ref_length
    it = accepted = since_better = 0
    best_rms = rms
    stopped = ""
    last_reject = ""
    while True:
        if mx <= tol * size:
            stopped = f"the largest distance reached {tol:g} of the target's size"
            break
        if it >= max_iterations:
            stopped = f"{max_iterations} steps"
            break
        if late or time.process_time() > deadline:
            stopped = _out_of_time(max_seconds, "the rigid alignment" if late and not it
                                   else "the drag steps")
            break
        if since_better >= patience:
            stopped = f"the RMS distance stopped improving ({patience} steps)"
            break
        if frac < TOL.FIT_MIN_FRACTION:
            stopped = f"no step towards the target was accepted ({last_reject})"
            break
        it += 1
        P = fp.points(state.X)
        Q, N = target.closest_points(P)
        if time.process_time() > deadline:      # a slow closest-point search: no step more
            stopped = _out_of_time(max_seconds, "the closest-point search")
            break
        d = Q - P
        if normal_only:
            d = np.einsum("ij,ij->i", d, N)[:, None] * N
        d = fp.request(d)
        longest = float(np.linalg.norm(d, axis=1).max())
        scale = frac * min(1.0, cap / longest) if longest > 0 else 0.0
        step = drag_step(state, d * scale, deadline=deadline, clock=time.process_time)
        if step.timed_out:                      # (refused, the state unchanged)
            stopped = _out_of_time(max_seconds, "the drag steps")
            break
        if not step.success:
            frac *= 0.5
            last_reject = step.message
            continue
        frac = min(1.0, frac * TOL.FIT_GROW)
        state = step.state
        accepted += 1
        mx, rms = target_distances(target, fp.points(state.X))
        history.append((it, mx, rms))
        if callback is not None:
            callback(it, state, mx, rms)
        if mx < best[0]:
            best = (mx, rms, state)
        if rms < best_rms * (1.0 - TOL.FIT_STALL_REL):
            best_rms = rms
            since_better = 0
        else:
            since_better += 1
    mx, rms, state = best
    state = _polish(state)
    mx, rms = target_distances(target, fp.points(state.X))
    residual = state.max_residual()
    reached = mx <= tol * size
    ok = bool(residual <= TOL.RESIDUAL_REL and state.margin_ok())
    warnings = []
    if not ok:
        warnings.append(f"the constraints do not hold: max residual {residual:.3g}")
    if not reached:
        warnings.append(f"the largest distance {mx:.4g} is {mx / size:.2%} of the target's "
                        f"size, above the {tol:.2%} asked for ({stopped})")
    cover = _extent(fp.points(state.X)) / size
    warnings += _placement_warnings(cover, shift, _extent(before))
    message = (f"fitted {points} in {accepted} steps ({it} tried): max distance {mx:.4g} "
               f"({mx / size:.3%} of the target's size {size:.4g}), RMS {rms:.4g}, "
               f"constraint residual {residual:.2e}; rigid alignment: moved "
               f"{np.linalg.norm(shift):.4g}, turned {turn:.3g}°; the design's size is "
               f"{cover:.3g} × the target's; stopped: {stopped}")
    return FitResult(success=ok, message=message, warnings=warnings,
                     surface=state.current_surface(), state=state, max_distance=mx,
                     rms_distance=rms, target_size=size, residual=residual, iterations=it,
                     accepted=accepted, constraints=list(state.constraint_dict()),
                     points=points, reached_tol=bool(reached),
                     initial_max_distance=initial[0], initial_rms_distance=initial[1],
                     aligned=aligned, normal_only=bool(normal_only), stopped_because=stopped,
                     time=time.process_time() - t0, history=history,
                     alignment_translation=[float(v) for v in shift],
                     alignment_rotation=turn, size_ratio=float(cover))


def _extent(P):
    """Bounding-box diagonal of the points P (k, 3)."""
    return float(np.linalg.norm(P.max(axis=0) - P.min(axis=0)))


def _rigid_motion(P0, P1):
    """(move of the centroid (3,), turn in degrees) of the rigid motion taking P0 to P1."""
    R, _ = _kabsch(P0, P1)
    cos = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    return P1.mean(axis=0) - P0.mean(axis=0), float(np.degrees(np.arccos(cos)))


def _rounded(v):
    """``v`` with the components that are round-off of its length set to 0."""
    v = np.asarray(v, dtype=float)
    return np.where(np.abs(v) <= TOL.RESIDUAL_REL * np.linalg.norm(v), 0.0, v)


def _placement_warnings(cover, shift, design_size):
    """The warnings of a fit that is small on its target or was moved far (the rules of
    ``tolerances.FIT_SMALL_COVER`` and ``FIT_FAR_MOVE_REL``)."""
    out = []
    if cover < TOL.FIT_SMALL_COVER:
        out.append(f"the design covers a small part of the target: its size is {cover:.3g} × "
                   f"the target's (below {TOL.FIT_SMALL_COVER:g}), so the distances "
                   f"relative to the target's size say little; fit to one face "
                   f"(--target-face) or to a target of the design's size")
    move = float(np.linalg.norm(shift))
    if move > TOL.FIT_FAR_MOVE_REL * design_size:
        out.append(f"the rigid alignment moved the design by {move:.4g} "
                   f"({move / design_size:.3g} × its size, above {TOL.FIT_FAR_MOVE_REL:g}) "
                   f"along ({', '.join(f'{v:.4g}' for v in _rounded(shift))}): check that the target "
                   f"is the intended one and where it lies")
    return out
