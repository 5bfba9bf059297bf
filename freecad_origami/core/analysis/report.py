"""The analysis's result type, :class:`AnalysisReport` (a :class:`~freecad_origami.results.
Result`), and the typed records it carries (:class:`~freecad_origami.core.kinematics.Branch`
for the second-order folding directions, :class:`ContinuationEvidence` for the evidence of a
finite motion)."""
from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from ...results import Result, jsonable
from ..kinematics import Branch

__all__ = ["AnalysisReport", "Branch", "ContinuationEvidence", "CLASSIFICATIONS"]

CLASSIFICATIONS = ("rigid", "infinitesimal", "finite", "undetermined")


@dataclass
class ContinuationEvidence:
    """The evidence for (or against) a finite motion: a continuation of a regular state
    (:func:`~freecad_origami.core.analysis.continuation_test`) or a short folding simulation
    from a singular state along a branch (``singular_continuation``).

    ``finite`` the verdict, ``reason`` why, ``residual_tol`` the corrector target (length
    units). A regular continuation fills ``modes`` (nullity of the rigid-panel model at the
    start), ``iterations`` and ``residuals`` per step and ``linear_ratio`` (fold change at
    the end over that half way, ≈ 2 for a mechanism). A folding run fills ``strict`` (False:
    the target was loosened to the data's precision; then ``strict_result`` says why the
    strict one failed), ``degrees`` (how far it folded), ``at_precision`` (the looser run
    reported beside a strict failure) and ``branches_tried``. Whatever else the run reported
    is in ``details``. :meth:`to_dict` writes the JSON keys the dict of earlier versions had:
    the fields that are set, and the details beside them.
    """
    finite: bool = False
    reason: str = ""
    residual_tol: float | None = None
    modes: int | None = None
    iterations: list | None = None
    residuals: list | None = None
    linear_ratio: float | None = None
    strict: bool | None = None
    strict_result: str | None = None
    degrees: float | None = None
    at_precision: dict | None = None
    branches_tried: int | None = None
    details: dict = field(default_factory=dict)

    @classmethod
    def from_info(cls, info):
        """The record of a continuation's info dict (its unknown keys go to ``details``)."""
        info = dict(info)
        names = [f.name for f in fields(cls) if f.name != "details"]
        kw = {k: info.pop(k) for k in names if k in info}
        kw["finite"] = bool(kw.get("finite", False))
        kw["reason"] = str(kw.get("reason", ""))
        return cls(details=info, **kw)

    def to_dict(self):
        out = {f.name: getattr(self, f.name) for f in fields(self)
               if f.name != "details" and getattr(self, f.name) is not None}
        out.update(self.details)
        return jsonable(out)


@dataclass(kw_only=True)
class AnalysisReport(Result):
    """Flexibility of a surface in the hinge formulation.

    ``classification`` is 'rigid' (no first-order mode; for flat states none that extends to
    second order), 'infinitesimal' (first-order modes but no finite motion found) or 'finite'
    (a continuation confirmed a motion) or 'undetermined' (not classified: a panel is not
    planar, a foldline has zero length, or a bounded search decided nothing; ``success`` is
    False and ``message`` says why). ``dof`` is the number of independent finite modes the evidence points to
    (``dof_bounds`` and ``dof_evidence`` say how much of it the evidence confirmed).
    ``tolerances`` lists the tolerances the verdict used, each derived from the data's
    precision; ``budget`` what the bounded searches used. ``second_order`` is a dict of the
    second-order evidence whose ``branches`` are :class:`Branch` records (their rates are
    left out of :meth:`to_dict`).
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
    continuation: ContinuationEvidence | None = None
    reason: str = ""
    mode_basis: np.ndarray | None = field(default=None, repr=False)
    #: the tolerances the verdict used (rank, second order, continuation residual), each
    #: derived from the data's precision
    tolerances: dict | None = None
    #: what the bounded searches used (:class:`~freecad_origami.core.kinematics.Budget`)
    budget: dict | None = None
    #: for 'undetermined': the step that decided nothing — 'input check' (the input is not
    #: a surface of rigid planar panels: bad input) or the bounded search that gave up
    undetermined_step: str | None = None
    #: for 'finite': what the evidence confirmed of ``dof`` — [lower, upper]: lower 1 (the
    #: motion followed), upper the first-order modes of the rigid-panel model at the
    #: motion's folded states where they were counted (None: not counted)
    dof_bounds: list | None = None
    #: for 'finite': the same in words (what ``dof`` counts, what was confirmed)
    dof_evidence: str = ""

    _json_exclude = ("mode_basis", "second_order", "continuation")

    def _json_extra(self):
        c = self.continuation
        out = {"continuation": None if c is None else c.to_dict()}
        out.update(self._second_order_json())
        return out

    def _second_order_json(self):
        so = self.second_order
        if so is None:
            return {"second_order": None}
        so = dict(so)
        if "branches" in so:
            so["branches"] = [b.to_dict() if isinstance(b, Branch) else b
                              for b in so["branches"]]
        return {"second_order": jsonable(so)}
