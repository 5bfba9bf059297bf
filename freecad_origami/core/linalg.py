"""Small numerical primitives shared by the kinematics, the classifier and the folding
simulator: the numerical rank of a list of singular values, and the best-fit plane of points.

The bar-and-joint cross-check (:mod:`freecad_origami.core.rigidity`) keeps its own rank
decision on purpose (it is the independent check); the solver's ``weight_modes`` uses
:func:`numerical_rank` without the gap refinement (a plain cut at ``rel`` · s_max).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import tolerances as tol

__all__ = ["Rank", "numerical_rank", "plane_frame", "largest_entry"]


@dataclass(frozen=True)
class Rank:
    """A numerical rank decision.

    ``rank`` the number of singular values kept, ``gap`` the ratio s[rank−1]/s[rank] at the
    cut (∞ when one side is empty or the next value is zero), ``cut`` the absolute threshold
    (rel · s_max, or the one given), ``around`` the singular values (descending) on both sides
    of the cut, as evidence for the report.
    """
    rank: int
    gap: float
    cut: float
    around: list = field(default_factory=list)


def _ratio(s, r):
    if r == 0 or r >= len(s):
        return math.inf
    return float(s[r - 1] / s[r]) if s[r] > 0 else math.inf


def numerical_rank(s, rel, *, cut=None, refine=True, window=6):
    """Rank of the singular values ``s`` (any order) at ``rel`` · s_max (or at the absolute
    ``cut``).

    With ``refine`` the rank moves to the clearest gap s[k−1]/s[k] between consecutive values
    within :data:`~freecad_origami.tolerances.RANK_GAP_SEARCH` decades either side of the
    cut, when that gap is more than :data:`~freecad_origami.tolerances.RANK_GAP_PREFER`
    times the one at the cut: the data decide where zero is, not the tolerance alone.
    """
    s = np.sort(np.abs(np.asarray(s, float).ravel()))[::-1]
    if len(s) == 0 or s[0] == 0:
        return Rank(0, math.inf, 0.0, [])
    c = rel * s[0] if cut is None else float(cut)
    r = int(np.sum(s > c))
    if refine:
        lo, hi = c / tol.RANK_GAP_SEARCH, c * tol.RANK_GAP_SEARCH
        best_r, best = r, _ratio(s, r)
        for k in range(1, len(s)):
            if s[k] > 0 and (lo <= s[k] <= hi or lo <= s[k - 1] <= hi):
                g = s[k - 1] / s[k]
                if g > tol.RANK_GAP_PREFER * best:
                    best_r, best = k, g
        r = best_r
    around = s[max(0, r - window):r + window].tolist()
    return Rank(int(r), _ratio(s, r), float(c), around)


def plane_frame(X):
    """(centre, e1, e2, n) of the best-fit plane of the points ``X`` (n, 3): e1, e2 span the
    plane, n is its unit normal."""
    X = np.asarray(X, float)
    c = X.mean(axis=0)
    _, _, Vt = np.linalg.svd(X - c, full_matrices=len(X) < 3)   # only the 3 × 3 factor
    return c, Vt[0], Vt[1], Vt[2]


def largest_entry(values, rel=tol.BRANCH_TIE_REL):
    """Index of the largest |value|, ties broken by the lowest index: every entry within
    ``rel`` (relative) of the largest counts as tied. ``np.argmax`` alone takes whichever of
    several equal entries rounding made a unit in the last place larger, which differs
    between LAPACK builds (a flat Miura pattern's driver was foldline 25 with numpy 1.24 and
    21 with numpy 2.x)."""
    a = np.abs(np.asarray(values, float)).ravel()
    if not len(a):
        raise ValueError("largest_entry of an empty array")
    top = float(a.max())
    return int(np.flatnonzero(a >= top * (1.0 - rel))[0])
