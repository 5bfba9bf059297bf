"""The classification of a surface's flexibility: rigid, infinitesimally flexible (shaky) or
finitely flexible (a mechanism), written once for both first-order backends.

Steps (:func:`analyze`): (1) the first-order step of the hinge kinematics
(:func:`~freecad_origami.core.kinematics.first_order`, dense SVD or sparse shift-invert) →
first-order modes N and self-stresses W. (2) At locally flat vertices (the whole surface
flat, or stacked 180° layers) a first-order mode counts only if it satisfies Tachi's Eq. 9
there (second order); none left → 'rigid'. (3) Second-order stress test with every
self-stress; no real solution → 'infinitesimal' (shaky). (4) Continuation evidence
(:mod:`.continuation`) → 'finite' (dof = the local dimension of the motion), otherwise
'infinitesimal'.

The second order is formed densely (q × m × m forms) when it fits (:data:`~freecad_origami.
core.kinematics.FORMS_MAX`) and the dense backend gave the self-stresses. The sparse backend
of a regular state (no flat vertex) runs the stress test on the closure terms projected on
the self-stresses (:func:`~freecad_origami.core.kinematics.projected_stress_forms`, no
self-stress basis needed); of a singular state, Eq. 9 is evaluated vertex by vertex at the
locally flat vertices and the stress test of non-trivial self-stresses and the second-order
hole terms are skipped (the warnings say so).

The work is bounded (:class:`~freecad_origami.core.kinematics.Budget`); an optional time
limit makes :func:`analyze` raise :class:`~freecad_origami.errors.AnalysisGaveUp` naming the
step. A panel off its plane or a zero-length foldline is reported ('undetermined'), never
classified. A bar-and-joint cross-check (:mod:`freecad_origami.core.rigidity`, independent
code) is reported alongside on non-flat states.
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from ...errors import OrigamiError, OrigamiWarning, SolverError
from ... import tolerances as tol
from ..kinematics import (FORMS_MAX, Budget, auto_rank_tol, compatibility_matrix,
                          cone_branches_local, degenerate_hole_rows, first_order,
                          hinge_rates_to_vertex_velocities, projected_stress_forms,
                          locally_flat_vertices, quadratic_cone_branches, second_order_forms,
                          second_order_tol, surface_precision)
from ..rigidity import first_order_analysis
from .continuation import (BRANCHES_TRIED_MAX, continuation_test, singular_continuation,
                           try_branches)
from .report import AnalysisReport, ContinuationEvidence

__all__ = ["analyze", "analyze_file_report", "INPUT_CHECK"]

#: ``AnalysisReport.undetermined_step`` of an input that is not rigid planar panels joined
#: by foldlines of positive length (bad input, not a search that gave up)
INPUT_CHECK = "input check"

#: with ``method='auto'`` a regular state (no locally flat vertex, no degenerate hole loop)
#: with more foldlines than this takes the sparse first order and its projected stress test
#: (:func:`~freecad_origami.core.kinematics.projected_stress_forms`): the dense SVD with the
#: full self-stress basis costs 6.5 s of CPU at 1,860 foldlines (a 1,024-vertex folded
#: Miura) and 14.5 s at 3,000 (the 1,002-vertex sphere), the sparse path under 1 s. Singular
#: states keep the dense path up to DENSE_MAX (the sparse one has no stress test there)
SPARSE_REGULAR_MIN = 1500


def _bar_joint_check(surface, rank_tol):
    try:
        rep = first_order_analysis(surface, rank_tol=rank_tol)
    except Exception as exc:  # noqa: BLE001 - a cross-check reports, it never fails the analysis
        return {"error": str(exc)}
    return {"first_order_modes": int(rep.first_order_modes),
            "self_stresses": int(rep.self_stresses),
            "gap_ratio": float(rep.gap_ratio)}


def analyze(surface, *, frames=None, rank_tol=None, continuation=True, bar_joint=True,
            seed=0, max_seconds=None, budget=None, method="auto"):
    try:
        return _analyze(surface, frames=frames, rank_tol=rank_tol, continuation=continuation,
                        bar_joint=bar_joint, seed=seed, max_seconds=max_seconds,
                        budget=budget, method=method)
    except np.linalg.LinAlgError as exc:   # never expected: one clear error, not a traceback
        raise SolverError(f"analysis of {surface.name!r}: a linear solve failed ({exc}); "
                          f"the configuration is numerically degenerate") from None


def _analyze(surface, *, frames=None, rank_tol=None, continuation=True, bar_joint=True,
             seed=0, max_seconds=None, budget=None, method="auto"):
    """Classify the flexibility of ``surface`` in its current state.

    Parameters
    ----------
    surface : Surface
    frames : int, optional
        Number of continuation steps used as evidence for 'finite' (default 6).
    rank_tol : float, optional
        Relative rank tolerance of the compatibility matrix. Default from the data precision
        (:func:`~freecad_origami.core.kinematics.data_precision`): RANK_TOL_MIN for computed data,
        about 10⁻⁵ for files with 6–7 digits; the rank is moved to the clearest singular-value gap
        within three decades.
    continuation : bool
        Run the continuation evidence (else first-order modes are reported 'infinitesimal').
    bar_joint : bool
        Add the independent bar-and-joint count (rigidity.py) on non-flat states (dense
        backend only).
    max_seconds : float, optional
        Time limit: when it runs out, :class:`~freecad_origami.errors.AnalysisGaveUp` (a
        :class:`~freecad_origami.errors.SolverError`) names the step it gave up on. Without
        it the work is still bounded (the second-order search has an iteration cap from the
        problem's size, the continuations a step cap).
    budget : Budget, optional
        The limits to use (``max_seconds`` is ignored then).
    method : 'auto', 'dense' or 'sparse'
        The first-order backend (auto: dense up to
        :data:`~freecad_origami.core.kinematics.DENSE_MAX` foldlines, and for a regular state
        — no flat vertex, no degenerate hole loop — up to :data:`SPARSE_REGULAR_MIN`).

    Returns
    -------
    AnalysisReport (its ``budget`` says what the bounded searches used)
    """
    if len(surface.foldlines) == 0:
        raise OrigamiError(f"analyze: surface {surface.name!r} has no foldlines")
    if budget is None:
        budget = Budget(max_seconds=max_seconds)
    flat = bool(surface.is_flat)
    prec = surface_precision(surface)
    if rank_tol is None:
        rank_tol = auto_rank_tol(prec)
    q_rel = second_order_tol(prec)          # second-order residuals (dimensionless forms)
    warn = []
    if surface.kind == "other":
        warn.append(f"surface kind 'other' (genus {surface.genus}): loops around handles "
                    f"are not constrained; modes may be overcounted")
    tols = {"data_precision": float(prec), "rank_tol": float(rank_tol),
            "second_order": float(q_rel), "planarity": float(_planarity_tol(prec))}
    counts = dict(name=surface.name, n_foldlines=int(len(surface.foldlines)),
                  n_interior_vertices=int(len(surface.interior_vertices)),
                  n_holes=int(len(surface.holes)), kind=surface.kind, flat=flat,
                  rank_tol=float(rank_tol), data_precision=float(prec), tolerances=tols,
                  warnings=warn)
    bad = _invalid_state(surface, prec)
    if bad is not None:
        warn.append(bad)
        rep = AnalysisReport(classification="undetermined", dof=0, first_order_modes=0,
                             self_stresses=0, singular_values=[], gap_ratio=math.nan, rank=0,
                             n_rows=0, reason=bad, undetermined_step=INPUT_CHECK, **counts)
        return _done(rep, budget)

    # ---------------------------------------------------------------- first order
    C, _ = compatibility_matrix(surface, flat=False)
    flat_rel = max(rank_tol, tol.FLAT_VERTEX_REL)
    flat_idx, normals = locally_flat_vertices(surface, rel=flat_rel)
    n_deg_holes = degenerate_hole_rows(surface, rel=flat_rel)
    n_degenerate = int(len(flat_idx)) + n_deg_holes
    if method == "auto" and n_degenerate == 0 and SPARSE_REGULAR_MIN < C.shape[1]:
        method = "sparse"       # a regular state: the sparse path has its own stress test
    fo = first_order(C, rank_tol, method, degenerate_rows=n_degenerate, budget=budget)
    sparse = fo.method == "sparse"
    r, m_raw, N, W = fo.rank, fo.n_modes, fo.modes, fo.stresses
    projected = sparse and n_degenerate == 0 and C.shape[0] * m_raw * m_raw <= FORMS_MAX
    if projected:
        warn.append(f"large model ({C.shape[1]} foldlines): sparse analysis; the "
                    f"second-order stress test uses the closure terms projected on the "
                    f"self-stresses by least squares (no self-stress basis)")
    elif sparse:
        warn.append(f"large model ({C.shape[1]} foldlines): sparse analysis; the "
                    f"second-order stress test of non-trivial self-stresses is skipped")
    elif fo.gap < tol.RANK_GAP_CLEAR:
        warn.append(f"no clear singular-value gap at the rank cut (ratio {fo.gap:.3g}); the "
                    f"mode count is uncertain at rank_tol={rank_tol:.3g}")
    rep = AnalysisReport(
        classification="rigid", dof=0, first_order_modes=m_raw,
        self_stresses=int(max(0, C.shape[0] - r - n_degenerate)),
        singular_values=fo.around, gap_ratio=fo.gap, rank=int(r), n_rows=int(C.shape[0]),
        first_order_modes_raw=m_raw, degenerate_rows=n_degenerate, mode_basis=N, **counts)
    signs = _signs(surface)
    singular = n_degenerate > 0
    if bar_joint and not flat and not sparse:
        rep.bar_joint = _bar_joint_check(surface, rank_tol)
        bj = rep.bar_joint
        if bj and "first_order_modes" in bj and bj["first_order_modes"] != m_raw:
            warn.append(f"bar-joint model counts {bj['first_order_modes']} first-order "
                        f"modes, the hinge formulation {m_raw}")
    if m_raw == 0:
        rep.reason = "no first-order folding mode (C has full column rank)"
        return _done(rep, budget)

    # ---------------------------------------------------------------- second order
    n_forms = len(flat_idx) + 6 * len(surface.holes) + (0 if W is None else W.shape[1])
    local = sparse or (singular and n_forms * m_raw * m_raw > FORMS_MAX)
    stress_branch = None
    if local:
        if not len(flat_idx):
            branches = None          # no Eq. 9 to test (sparse, no flat vertex)
            if projected:
                q_rel = max(q_rel, 10.0 * fo.null_sv)
                tols["second_order"] = float(q_rel)
                budget.check("second-order stress test")
                stress = projected_stress_forms(surface, C, N, fo.smax)
                br = quadratic_cone_branches(stress, N, guide=signs, seed=seed, rel=q_rel,
                                             budget=budget, step="second-order stress test")
                rep.second_order = {
                    "locally_flat_vertices": 0, "stress_forms": int(len(stress)),
                    "tolerance": float(q_rel), "method": "projected on the self-stresses",
                    "n_branches": len(br.branches), "min_residual": br.min_residual,
                    "search": br.search, "branches": list(br.branches)}
                if not br.branches:
                    return _done(_shaky(rep, br), budget)
                stress_branch = br.branches[0]
        else:
            # the sparse modes are null vectors only to their singular values: Eq. 9
            # evaluated on them cannot be smaller than that, so the accepted residual is not
            # either
            if sparse:
                q_rel = max(q_rel, 10.0 * fo.null_sv)
                tols["second_order"] = float(q_rel)
            else:
                which = (" (first_order_modes_raw; first_order_modes is the dimension of "
                         "the largest second-order branch, Eq. 9 at the flat vertices)"
                         if flat else "")
                warn.append(
                    f"{m_raw} raw first-order modes of the hinge model{which}: the second "
                    f"order is evaluated vertex by "
                    f"vertex (Eq. 9 at {len(flat_idx)} flat vertices); the stress test of "
                    f"{rep.self_stresses} non-trivial self-stress(es) and the hole terms "
                    f"are skipped")
            budget.check("second order (Eq. 9)")
            br = cone_branches_local(surface, N, flat_idx, normals, guide=signs, seed=seed,
                                     rel=q_rel, budget=budget)
            rep.second_order = _second_order_evidence(br, flat_idx, q_rel)
            if not br.branches:
                return _done(_no_branch(rep, br, flat, m_raw, len(flat_idx), local=True),
                             budget)
            branches = br.branches
            if flat:
                rep.first_order_modes = int(max(b.tangent_dim for b in branches))
    else:
        trivial, stress = second_order_forms(surface, N, W, rel_flat=flat_rel, factored=True)
        so = {"locally_flat_vertices": int(len(flat_idx)), "stress_forms": int(len(stress)),
              "tolerance": float(q_rel)}
        rep.second_order = so
        warm = ()
        if flat:
            # flat state: modes violating Eq. 9 are spurious, not mobility. (Partly flat,
            # non-flat states keep the raw first-order count, which is what a bar-joint
            # model sees; the second-order test below then separates shaky from flexible.)
            budget.check("second order (Eq. 9)")
            br = quadratic_cone_branches(trivial, N, guide=signs, seed=seed, rel=q_rel,
                                         budget=budget, step="second order (Eq. 9)")
            so["flat_branches"] = len(br.branches)
            so["search_flat"] = br.search
            so["min_residual_flat"] = br.min_residual
            if not br.branches:
                so["n_branches"], so["min_residual"], so["branches"] = 0, br.min_residual, []
                return _done(_no_branch(rep, br, flat, m_raw, len(flat_idx), local=False),
                             budget)
            rep.first_order_modes = int(max(b.tangent_dim for b in br.branches))
            # the flat search's solutions already satisfy Eq. 9: start there
            warm = [N.T @ b.rates for b in br.branches]
        active_stress = len(stress) and stress.max_abs_exceeds(q_rel)
        if not (flat and not active_stress):   # else: the same system as above
            Q = trivial.stack(stress) if singular else stress
            budget.check("second-order stress test")
            br = quadratic_cone_branches(Q, N, guide=signs, seed=seed, rel=q_rel,
                                         budget=budget, step="second-order stress test",
                                         initial=warm)
        so["n_branches"] = len(br.branches)
        so["min_residual"] = br.min_residual
        so["search"] = br.search
        so["branches"] = list(br.branches)
        if not br.branches:
            return _done(_shaky(rep, br), budget)
        branches = br.branches if singular else None
        best = br.branches[0]

    # ---------------------------------------------------------------- finite motion
    if not continuation:
        rep.classification, rep.dof = "infinitesimal", 0
        rep.reason = f"{rep.first_order_modes} first-order mode(s); continuation not run"
        return _done(rep, budget)
    if branches is not None:
        budget.check("continuation (folding simulation)")
        ok, info, best = try_branches(surface, branches, prec, budget,
                                      tries=BRANCHES_TRIED_MAX)
        ev = rep.continuation = ContinuationEvidence.from_info(info)
        tols["continuation_residual"] = ev.residual_tol
        if ok:
            rep.classification, rep.dof = "finite", int(best.tangent_dim)
            kind = "flat" if flat else (f"{n_degenerate} identically vanishing rows "
                                        f"(flat vertices, degenerate hole loops)")
            rep.reason = (f"{kind}: {len(branches)} second-order branch(es); "
                          f"{ev.reason}")
            _bound_dof(rep, ev, "the flat state" if flat else "the start", model_size(surface))
            if ev.strict is False:
                warn.append(f"finite only within the data's precision (relative "
                            f"{prec:.2g}): the motion was checked to the corrector target "
                            f"{ev.residual_tol:.3g} over {ev.degrees:.3g}°, not "
                            f"exactly")
        else:
            rep.classification, rep.dof = "infinitesimal", 0
            rep.reason = ("second-order branches exist but no finite motion was found: "
                          f"{ev.reason}")
            near = ev.at_precision or {}
            if near.get("finite"):
                warn.append(f"'infinitesimal' as drawn (strict corrector target "
                            f"{ev.residual_tol:.3g}); within the data's precision "
                            f"(relative {prec:.2g}, target {near['residual_tol']:.3g}) it "
                            f"folds {near['degrees']:.3g}°, which at this precision does not "
                            f"tell a mechanism from a shaky pattern")
        return _done(rep, budget)
    if local:
        # sparse backend, no flat vertex: fold along a random first-order mode (along the
        # stress test's branch when it is narrower than the mode space)
        budget.check("continuation (folding simulation)")
        dof = m_raw
        if stress_branch is not None and stress_branch.tangent_dim < m_raw:
            rates, dof = stress_branch.rates, int(stress_branch.tangent_dim)
        else:
            rates = N @ np.random.default_rng(seed).standard_normal(m_raw)
        ok, info = singular_continuation(surface, rates, given=None, precision=prec,
                                         budget=budget)
        ev = rep.continuation = ContinuationEvidence.from_info(info)
        tols["continuation_residual"] = ev.residual_tol
        if ok:
            rep.classification, rep.dof = "finite", dof
            rep.reason = ev.reason
            _bound_dof(rep, ev, "the start", model_size(surface))
        else:
            rep.classification = "infinitesimal"
            rep.reason = f"first-order modes but no finite motion found: {ev.reason}"
        return _done(rep, budget)
    direction = None
    if best.tangent_dim < m_raw:
        direction = hinge_rates_to_vertex_velocities(surface, best.rates)
    budget.check("continuation")
    info = continuation_test(surface, n_steps=6 if frames is None else max(2, int(frames)),
                             seed=seed, direction=direction, rank_tol=flat_rel,
                             precision=prec, budget=budget)
    ev = rep.continuation = ContinuationEvidence.from_info(info)
    tols["continuation_residual"] = ev.residual_tol
    rep.vertex_model_modes = ev.modes
    if ev.modes is not None and ev.modes != m_raw:
        warn.append(f"rigid-panel vertex model has {ev.modes} modes, the hinge "
                    f"formulation {m_raw}")
    if ev.finite:
        rep.classification = "finite"
        rep.dof = int(m_raw if direction is None else best.tangent_dim)
        rep.reason = ev.reason
        along = "" if direction is None else "along the second-order branch "
        rep.dof_bounds = [1, None if ev.modes is None else int(ev.modes)]
        rep.dof_evidence = (
            f"dof {rep.dof}: the first-order modes {along}at the start; one motion was "
            f"followed, so dof ≥ 1; the rigid-panel model has {ev.modes} first-order modes "
            f"at the start and the same number half way and at the end of the "
            f"continuation (constant rank), so at most {ev.modes}")
    else:
        rep.classification, rep.dof = "infinitesimal", 0
        rep.reason = (f"{m_raw} first-order mode(s) but no finite motion: "
                      f"{ev.reason}")
    return _done(rep, budget)


analyze.__doc__ = _analyze.__doc__


def model_size(surface):
    """Free coordinates of the folding simulation's rigid-panel model (one panel pinned)."""
    return 3 * int(surface.n_vertices)


def _bound_dof(rep, ev, start, n_coords):
    """``dof_bounds`` and ``dof_evidence`` of a 'finite' verdict from a folding run along a
    second-order branch: the run confirms one motion (dof ≥ 1); the first-order modes of the
    rigid-panel model at its first and last folded frame (counted by the run where the
    model is small enough for a dense count) bound the motion's freedom there from above.
    A ``dof`` above that bound, or not bounded at all, is said to be unconfirmed (a
    warning)."""
    dof = int(rep.dof)
    ends = (ev.details or {}).get("modes_at_ends")
    what = (f"dof {dof}: the first-order modes that satisfy the second-order conditions at "
            f"{start} (the tangent dimension of the branch followed)")
    moved = f"one motion was followed ({ev.degrees:.3g}°), so dof ≥ 1"
    if not ends:
        rep.dof_bounds = [1, None]
        rep.dof_evidence = (f"{what}; {moved}; the first-order modes of the folded states "
                            f"were not counted (about {n_coords} coordinates), so {dof} is "
                            f"not confirmed beyond that")
    else:
        top = int(max(ends))
        rep.dof_bounds = [1, top]
        rep.dof_evidence = (f"{what}; {moved}; the rigid-panel model has {ends[0]} and "
                            f"{ends[-1]} first-order modes at the first and the last folded "
                            f"frame, so at most {top} there")
        if top >= dof:
            return
        rep.dof_evidence += f": dof {dof} is not confirmed"
    if dof > 1:
        why = ("the folded states' first-order modes were not counted" if not ends else
               f"the folded states have at most {rep.dof_bounds[1]} first-order modes")
        rep.warnings.append(f"dof {dof} is not confirmed: one motion was followed (dof ≥ 1); "
                            f"{why} (dof_evidence)")


def _second_order_evidence(br, flat_idx, q_rel):
    return {"locally_flat_vertices": int(len(flat_idx)), "n_branches": len(br.branches),
            "min_residual": br.min_residual, "search": br.search, "tolerance": float(q_rel),
            "branches": list(br.branches)}


def _shaky(rep, br):
    """The verdict when the stress test leaves no second-order direction: shaky."""
    rep.classification, rep.dof = "infinitesimal", 0
    rep.reason = (f"{rep.first_order_modes} first-order mode(s), none extends to second "
                  f"order (stress test; smallest residual {br.min_residual:.3g}): shaky, "
                  f"not flexible")
    return rep


def _no_branch(rep, br, flat, m_raw, n_flat, *, local):
    """The verdict when no first-order mode satisfies the second-order conditions at the
    flat vertices: a flat state is 'rigid' (its modes were spurious), a partly flat one
    'infinitesimal'."""
    if flat:
        rep.first_order_modes = 0
        rep.classification, rep.dof = "rigid", 0
        if local:
            rep.reason = (f"flat: {m_raw} first-order modes, none satisfies Eq. 9 (smallest "
                          f"residual {br.min_residual:.3g})")
        else:
            rep.reason = (f"flat: {m_raw} first-order modes, none satisfies the second-order "
                          f"conditions (Eq. 9 at {n_flat} interior vertices, "
                          f"{rep.n_holes} hole closure(s); smallest residual "
                          f"{br.min_residual:.3g})")
    else:
        rep.classification, rep.dof = "infinitesimal", 0
        rep.reason = "no first-order mode satisfies Eq. 9 at the flat vertices"
    return rep


def _planarity_tol(prec):
    """Largest distance of a panel's vertex from its plane, relative to the mean edge, that
    the data's precision explains."""
    return max(tol.PLANARITY_MIN, tol.PLANARITY_PER_PRECISION * prec)


def _invalid_state(surface, prec):
    """Why ``surface`` cannot be classified in the hinge formulation (rigid planar panels
    joined by foldlines of positive length), or None: a non-planar panel beyond what the
    data's precision explains, or a foldline of (nearly) zero length."""
    L = surface.edge_lengths
    mean = float(L.mean()) if len(L) else 1.0
    fl = surface.foldlines
    short = np.flatnonzero(L[fl] <= tol.ZERO_LENGTH_REL * mean)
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


def _settle(rep):
    """``success`` and ``message`` from the verdict: a surface that could not be classified
    is not a success; a bounded search that found nothing says so in the warnings, and when
    it also came close (smallest residual within MARGINAL_FACTOR × the tolerance) it decided
    nothing: 'undetermined'."""
    so = rep.second_order or {}
    srch = so.get("search") or so.get("search_flat")
    mr, tq = so.get("min_residual"), so.get("tolerance")
    cut = bool(srch and "budget" in srch.get("stopped_because", ""))
    if so and not so.get("n_branches") and rep.classification in ("rigid", "infinitesimal"):
        marginal = mr is not None and tq and math.isfinite(mr) and mr < tol.MARGINAL_FACTOR * tq
        if cut and marginal:
            was = rep.classification
            rep.classification, rep.dof = "undetermined", 0
            rep.first_order_modes = rep.first_order_modes_raw
            rep.undetermined_step = srch.get("step", "second order")
            rep.reason = (f"second-order search inconclusive at step "
                          f"'{rep.undetermined_step}': it spent its budget "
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
                f"within {tol.MARGINAL_FACTOR:g}× of the tolerance ({tq:.3g})")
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
