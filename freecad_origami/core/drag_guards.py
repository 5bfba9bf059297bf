"""The geometric guards of a drag step (core/drag.py): the shortest edge and the dihedral
angles carried through ±180° (two panels folding through each other).

Split out of :mod:`freecad_origami.core.drag`, which imports every name back (the tests and
callers that use ``drag._min_edge_guard`` etc. keep working)."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import constraints as cs


class _EdgeCheck(NamedTuple):
    """The shortest-edge guard's verdict on a drag step's X."""
    ok: bool
    why: str                # why not, or ""
    bounds: tuple           # (a lower bound of the shortest edge, an upper bound of the mean)


def _min_edge_check(state, X, min_edge_rel):
    """:class:`_EdgeCheck` of X, its bounds exact: (shortest, mean) edge length at X."""
    E = state.surface.edges
    d = cs._rows(X, E[:, 1]) - cs._rows(X, E[:, 0])
    L = np.sqrt(np.einsum("ij,ij->i", d, d))
    if not len(L):
        return _EdgeCheck(True, "", (np.inf, 0.0))
    i = int(np.argmin(L))
    mean = float(L.mean())
    if L[i] < min_edge_rel * mean:
        return _EdgeCheck(False, (f"edge {i} ({int(E[i, 0])}, {int(E[i, 1])}) would shrink "
                                  f"to {L[i] / mean:.3g} of the mean edge length"),
                          (float(L[i]), mean))
    return _EdgeCheck(True, "", (float(L[i]), mean))


#: attribute of a state holding (a lower bound of its shortest edge, an upper bound of its
#: mean edge length): exact when computed, widened by the motion when passed on
_EDGE_BOUNDS = "_edge_length_bounds"


def _min_edge_guard(state, X, min_edge_rel):
    """:func:`_min_edge_check` of the step from ``state.X`` to X, and the bounds to keep on the
    new state. No vertex moves farther than m = max_v |x_v − x_v⁰|, so no edge changes its
    length by more than 2m: when the old state's bounds widened by 2m already pass (the
    shortest edge ≥ ``min_edge_rel`` × the mean), the edges need not be measured — a drag step
    of 1 % of an edge passes that way for dozens of steps; otherwise they are measured."""
    b = getattr(state, _EDGE_BOUNDS, None)
    if b is None:
        b = _min_edge_check(state, state.X, min_edge_rel).bounds
        setattr(state, _EDGE_BOUNDS, b)
    dX = X - state.X
    m = 2.0 * float(np.sqrt(np.einsum("ij,ij->i", dX, dX).max())) if len(dX) else 0.0
    lo, hi = b[0] - m, b[1] + m
    if lo >= min_edge_rel * hi:
        return _EdgeCheck(True, "", (lo, hi))
    return _min_edge_check(state, X, min_edge_rel)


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
