"""Thick panels: one closed solid per panel, and an interference check over a motion.

Geometry (docs/method.md §15)
--------------------------
Every panel f has its plane (Newell normal n_f through the centroid) and a slab
``-t_bottom ≤ h ≤ t_top`` along n_f (h = signed height above the ideal zero-thickness
panel). The hinges stay on the ideal surface, so the kinematics are exactly those of the
zero-thickness model. Each panel edge contributes half-spaces:

* the *side plane*: perpendicular to the panel through the edge, pulled into the panel by
  ``kerf/2`` (every edge: panels are cut out separately) plus ``hinge_gap/2`` (foldlines);
* on a crease, on each side towards which the crease folds (the normal side for valley
  folds, ρ > 0; the other side for mountain folds), a *bevel*: the plane through the
  (pulled-back) hinge line tilted by β from the panel normal into the panel, so the face at
  height |h| = t is inset by ``d = t·tan β`` from the hinge.

  - both panels have material on that side: β = ρ_max/2 (the two bevels meet exactly at
    ρ = ρ_max: in the cross-section the panels occupy the wedges [0°, 90°−β] and
    [90°+β−ρ, 180°−ρ] around the hinge, disjoint while ρ ≤ 2β);
  - only one of them has material on that side: β = max(0, ρ_max − 90°);
  - ρ_max ≥ 180° on a side that needs a bevel is impossible (β = 90°, d → ∞) and raises.

Boundary edges get only the kerf. Each convex panel solid is the intersection of these
half-spaces (vertices from plane triples, exact planar faces); a non-convex panel is split
into convex pieces first (ear clipping, then merging pieces while they stay convex), so
its solid is a list of touching convex pieces. Mitred offsets at a reflex corner are
approximated there by the pieces (a small notch when kerf/gap > 0): a known limitation.
A straight corner (a vertex inside a straight side, e.g. a T-junction) is ignored when
both sub-edges get the same planes; when their trims differ the panel is split there, so
each trim acts along its own sub-edge only.

Pass the motion (``frames=``) whenever the solids are rebuilt for several states: the
trims (sides and angles) then come from the whole motion and are the same bodies in every
state; a flat state alone does not tell towards which side a crease will fold (then both
sides are bevelled when ``rho_max`` is given, unless the M/V assignment says).

Methods
-------
``method="tapered"`` (default): ``side="both"`` gives a slab from −t to +t (t is the
thickness *per side*, total 2t), ``side="top"`` material 0..t on the normal side,
``side="bottom"`` −t..0. ρ_max < 180° on every crease.

``method="offset"``: every panel is a one-sided slab of thickness t placed on the side
*away from which it folds* (``side="auto"``: the side opposite to the sign of
Σ(valley range − mountain range) over its creases; or ``"top"``/``"bottom"`` for all). The
hinge axes are the ideal creases, i.e. they run along the slab faces lying on the ideal
surface. A crease that folds away from the material of both of its panels needs no trim
and may reach 180° (e.g. all valleys with ``side="bottom"``); a crease folding towards
material is bevelled as above (and still cannot reach 180°). This is the honest
zero-thickness-kinematics version of the offset technique; hinge shift and
offset-compensation schemes that change the kinematics are not modelled.

Angles: ``rho_max`` is in degrees (like FOLD fold angles and ``Surface.fold_angle``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.surface import Surface
from ..errors import OrigamiError, InvalidSurfaceError, FoldRangeError
from .. import tolerances as tol
from ..results import Result
from .polygon import convex_pieces
from .polyhedron import (ConvexPart, polyhedron_from_halfspaces,
                         convex_clearance, aabb_gap)

_HALF_PI = 0.5 * np.pi
#: a panel corner within this angle (radians) of 180° is straight (files carry 6–7 digits)
_STRAIGHT = tol.STRAIGHT_CORNER_RAD


# ------------------------------------------------------------------ fold ranges
def _frame_surface(base, frame):
    if isinstance(frame, Surface):
        return frame
    if base is None:
        raise OrigamiError("motion frames given as vertex arrays need a base Surface")
    return base.with_vertices(frame)


def fold_ranges(surface, frames=None):
    """(E_in, 2) array, per foldline (order of ``surface.foldlines``): the largest valley
    angle (≥ 0) and the largest mountain angle (≥ 0), in radians.

    From the motion ``frames`` (Surfaces or vertex arrays of the same topology) when
    given, else from the surface's own fold angles and its target ``fold_angle`` data.
    """
    fl = surface.foldlines
    out = np.zeros((len(fl), 2))
    if frames is not None:
        frames = list(frames)
        if not frames:
            raise OrigamiError("fold_ranges: the motion has no frames")
        for fr in frames:
            s = _frame_surface(surface, fr)
            if s.n_panels != surface.n_panels:
                raise OrigamiError("a motion frame has a different number of panels")
            r = s.fold_angles[fl]
            out[:, 0] = np.maximum(out[:, 0], r)
            out[:, 1] = np.maximum(out[:, 1], -r)
        return out
    r = surface.fold_angles[fl]
    out[:, 0] = np.maximum(r, 0)
    out[:, 1] = np.maximum(-r, 0)
    target = np.radians(surface.fold_angle[fl])
    ok = np.isfinite(target)
    out[ok, 0] = np.maximum(out[ok, 0], np.maximum(target[ok], 0))
    out[ok, 1] = np.maximum(out[ok, 1], np.maximum(-target[ok], 0))
    return out


def _rho_sides(surface, rho_max, frames):
    """Per-foldline (E_in, 2) [valley side, mountain side] maximal fold angles (radians)."""
    ranges = fold_ranges(surface, frames)
    if rho_max is None:
        return ranges
    fl = surface.foldlines
    val = np.radians(np.asarray(rho_max, dtype=float))
    if val.ndim == 0:
        val = np.full(len(fl), float(val))
    if val.shape != (len(fl),):
        raise OrigamiError(f"rho_max must be a scalar or one value per foldline "
                           f"({len(fl)}), got shape {val.shape}")
    if np.any(val < 0) or not np.all(np.isfinite(val)):
        i = int(np.flatnonzero(~(val >= 0))[0])
        raise OrigamiError(f"rho_max of foldline {int(fl[i])} is {np.degrees(val[i])}° "
                           f"(must be ≥ 0)")
    # which sides: from the data's fold directions, else the assignment, else both
    sides = ranges > 0
    a = surface.assignment[fl]
    none = ~sides.any(axis=1)
    sides[none & (a == "V"), 0] = True
    sides[none & (a == "M"), 1] = True
    rest = ~sides.any(axis=1)
    sides[rest] = True
    return np.where(sides, val[:, None], 0.0)


# --------------------------------------------------------------------- result
@dataclass
class ThickPanels:
    """The thick-panel solids of one state of a surface.

    ``panel_solids[f]`` is the list of convex solids of panel f (one for a convex panel);
    ``solids`` is the flat list, ``panel_of[k]`` the panel of ``solids[k]``.
    """
    surface: Surface
    panel_solids: list
    method: str
    thickness_top: np.ndarray          # (F,)
    thickness_bottom: np.ndarray       # (F,)
    rho_max: np.ndarray                # (E_in, 2) radians, [valley side, mountain side]
    bevel: np.ndarray                  # (H, 2) radians, per half-edge [+n side, −n side]
    inset: np.ndarray                  # (H, 2) d = t·tan β per half-edge and side
    params: dict = field(default_factory=dict)

    @property
    def solids(self):
        return [s for ss in self.panel_solids for s in ss]

    @property
    def panel_of(self):
        return np.asarray([f for f, ss in enumerate(self.panel_solids) for _ in ss],
                          dtype=np.int64)

    @property
    def volumes(self):
        """(F,) volume of each panel."""
        return np.asarray([sum(s.volume for s in ss) for ss in self.panel_solids])

    @property
    def total_volume(self):
        return float(self.volumes.sum())

    def check(self):
        """Problems of the solids (empty list if all are closed valid polyhedra)."""
        out = []
        for f, ss in enumerate(self.panel_solids):
            for s in ss:
                out += [f"panel {f}: {p}" for p in s.check()]
        return out


# ------------------------------------------------------------------ builder
#: default hinge gap, as a fraction of the (smallest) thickness: with no gap the side faces
#: of neighbouring panels touch along the hinge and a STEP compound of the panels is one
#: self-intersecting shape to CAD checkers (FreeCAD's shape check reports SelfIntersect)
DEFAULT_GAP_REL = 0.05
#: an error names at most this many panels that cannot be made (then how many more)
MAX_NAMED_PANELS = 5


def narrowest_panel(surface):
    """``(panel index, width)`` of the narrowest panel of ``surface``: width = 4·area /
    perimeter, twice the inradius of a tangential polygon. A kerf plus hinge gap as wide as
    that pulls its sides together until nothing is left: the CLI (``export --kerf /
    --hinge-gap``) and the thick-panels object (``Kerf`` / ``HingeGap``) refuse such values
    before cutting, with this width in the message."""
    X = surface.vertices
    perim = np.array([np.linalg.norm(X[np.roll(p, -1)] - X[p], axis=1).sum()
                      for p in surface.panels])
    width = 4.0 * np.asarray(surface.panel_areas, dtype=float) / perim
    i = int(np.argmin(width))
    return i, float(width[i])


def thick_panels(surface, thickness, *, method="tapered", rho_max=None, frames=None,
                 hinge_gap=0.0, kerf=0.0, side=None):
    """Thick-panel solids for ``surface`` (its current, possibly folded, state).

    Parameters
    ----------
    surface : Surface
    thickness : float or (F,) array
        Material thickness t per side (tapered, ``side="both"``: slab −t..+t), or of the
        one-sided slab (``side="top"/"bottom"``, and ``method="offset"``).
    method : "tapered" | "offset"
        See the module notes.
    rho_max : None, float or (E_in,) array, degrees
        Maximal fold angle of each foldline (order of ``surface.foldlines``). None: the
        largest |fold angle| over ``frames`` (per side), or of the surface itself and its
        target fold angles. A user value applies to the side(s) the crease folds towards
        (from the data, else its M/V assignment, else both sides).
    frames : sequence of Surfaces or (V, 3) arrays, optional
        A motion; used for the default ``rho_max``.
    hinge_gap : float or None
        Clear gap between the side faces at each crease (each panel pulled back by gap/2).
        0 (the library default, exact geometry) gives panels that touch along their hinges;
        ``None`` is the product default of ``export`` and the demo: :data:`DEFAULT_GAP_REL`
        × the smallest thickness, so neighbouring panels never touch.
    kerf : float
        Material removed by the cutter: every edge pulled in by kerf/2.
    side : "both" | "top" | "bottom" (tapered; default "both") or "auto" | "top" | "bottom"
        (offset; default "auto"). "top" is the normal side of the panels.
    """
    if not isinstance(surface, Surface):
        raise OrigamiError("thick_panels needs a Surface")
    if method not in ("tapered", "offset"):
        raise OrigamiError(f"unknown thick-panel method {method!r} (tapered or offset)")
    F = surface.n_panels
    t = np.asarray(thickness, dtype=float)
    t = np.broadcast_to(t, (F,)).astype(float) if t.ndim == 0 else t.astype(float)
    if t.shape != (F,) or np.any(~(t > 0)):
        raise OrigamiError(f"thickness must be > 0 (a scalar or one value per panel), "
                           f"got {thickness!r}")
    if hinge_gap is None:
        hinge_gap = DEFAULT_GAP_REL * float(np.min(t))
    hinge_gap = float(hinge_gap)
    if not (hinge_gap >= 0) or not (kerf >= 0):
        raise OrigamiError("hinge_gap and kerf must be ≥ 0")
    rho, fl_pos, top, bot, bevel, side = _trims(surface, t, method, rho_max, frames, side)
    hp = surface.halfedge_panel
    he = surface.halfedge_edge
    depth = np.column_stack([top[hp], bot[hp]])
    inset = depth * np.tan(bevel)

    X = surface.vertices
    normals = surface.panel_normals
    cents = surface.panel_centroids
    off = surface.panel_offsets
    sa = surface.sector_angles

    def _edge_offset(h):
        return 0.5 * kerf + (0.5 * hinge_gap if fl_pos[he[h]] >= 0 else 0.0)

    panel_solids = []
    failed = []
    for f, p in enumerate(surface.panels):
        n, c = normals[f], cents[f]
        hs_all = np.arange(off[f], off[f + 1])
        # straight corners (a vertex in the middle of a straight side, T-junctions) are
        # dropped when both sides of it get the same planes; otherwise the panel is split
        # there (the trims change at that vertex)
        spec = [(round(float(_edge_offset(h)), 15), float(bevel[h, 0]), float(bevel[h, 1]))
                for h in hs_all]
        k0 = len(p)
        keep = [i for i in range(k0)
                if not (abs(sa[hs_all[i]] - np.pi) <= _STRAIGHT and spec[i - 1] == spec[i])]
        if len(keep) < 3:
            raise InvalidSurfaceError(f"panel {f} has fewer than 3 corners")
        p = p[keep]
        hs = hs_all[keep]
        pieces = _convex_pieces(X[p], n)
        sols = []
        for q, piece in enumerate(pieces):
            name = f"panel {f}" if len(pieces) == 1 else f"panel {f} piece {q}"
            Nl = [n, -n]
            cl = [n @ c + top[f], -(n @ c) + bot[f]]
            m_p = len(piece)
            for i in range(m_p):
                ia, ib = piece[i], piece[(i + 1) % m_p]
                a, b = X[p[ia]], X[p[ib]]
                tdir = (b - a) / np.linalg.norm(b - a)
                m = np.cross(n, tdir)
                if (ib - ia) % len(p) != 1:        # a diagonal of the decomposition
                    Nl.append(-m)
                    cl.append(-(m @ a))
                    continue
                h = hs[ia]
                o = _edge_offset(h)
                Nl.append(-m)
                cl.append(-(m @ a) - o)
                for s, sgn in ((0, 1.0), (1, -1.0)):
                    if bevel[h, s] > 0:
                        tb = np.tan(bevel[h, s])
                        Nl.append(-m + tb * sgn * n)
                        cl.append(-(m @ a) - o + tb * sgn * (n @ c))
            try:
                sols.append(polyhedron_from_halfspaces(np.asarray(Nl), np.asarray(cl),
                                                       name=name, scale=surface.scale))
            except OrigamiError as exc:
                # the whole slab (top + bottom): the per-side t of a tapered slab read
                # as half the Thickness the FreeCAD object shows
                failed.append(f"panel {f}: no material left (slab {top[f] + bot[f]:.6g} "
                              f"thick, largest "
                              f"inset {inset[hs].max():.6g}, kerf {kerf}, hinge gap "
                              f"{hinge_gap}): {exc}")
                break
        panel_solids.append(sols)
    if failed:          # every panel that cannot be made, named in one error
        more = len(failed) - MAX_NAMED_PANELS
        raise OrigamiError("; ".join(failed[:MAX_NAMED_PANELS])
                           + (f"; and {more} more panel(s)" if more > 0 else ""))
    return ThickPanels(surface=surface, panel_solids=panel_solids, method=method,
                       thickness_top=top, thickness_bottom=bot, rho_max=rho, bevel=bevel,
                       inset=inset, params=dict(thickness=thickness, hinge_gap=hinge_gap,
                                                kerf=kerf, side=side, rho_max=rho_max))


def _trims(surface, t, method, rho_max, frames, side):
    """The fold ranges and the trims they ask for, before any solid is built:
    ``(rho, fl_pos, top, bot, bevel, side)``. Raises :class:`FoldRangeError` for a crease
    that folds 180° towards material (the bevel would be 90°)."""
    F = surface.n_panels
    rho = _rho_sides(surface, rho_max, frames)
    fl = surface.foldlines
    fl_pos = -np.ones(len(surface.edges), dtype=np.int64)
    fl_pos[fl] = np.arange(len(fl))

    if method == "tapered":
        side = side or "both"
        if side not in ("both", "top", "bottom"):
            raise OrigamiError(f"tapered panels: side must be both, top or bottom, not {side!r}")
        top = t if side in ("both", "top") else np.zeros(F)
        bot = t if side in ("both", "bottom") else np.zeros(F)
    else:
        side = side or "auto"
        if side not in ("auto", "top", "bottom"):
            raise OrigamiError(f"offset panels: side must be auto, top or bottom, not {side!r}")
        if side == "auto":
            score = np.zeros(F)
            fp = surface.foldline_panels
            w = rho[:, 0] - rho[:, 1]
            np.add.at(score, fp[:, 0], w)
            np.add.at(score, fp[:, 1], w)
            on_top = score < 0       # folds mostly as mountain → material on the normal side
        else:
            on_top = np.full(F, side == "top")
        top = np.where(on_top, t, 0.0)
        bot = np.where(on_top, 0.0, t)
    material = np.column_stack([top > 0, bot > 0])          # (F, 2) [+n, −n]

    H = surface.halfedges
    hp = surface.halfedge_panel
    he = surface.halfedge_edge
    twin = surface.halfedge_twin
    bevel = np.zeros((len(H), 2))
    for h in range(len(H)):
        k = fl_pos[he[h]]
        if k < 0:
            continue
        f, g = hp[h], hp[twin[h]]
        for s in (0, 1):                       # 0: +n side (valley), 1: −n (mountain)
            r = rho[k, s]
            if r <= 0 or not material[f, s]:
                continue
            beta = 0.5 * r if material[g, s] else max(0.0, r - _HALF_PI)
            if beta <= 0:
                continue
            if beta >= _HALF_PI - 1e-9:
                u, v = surface.edges[he[h]]
                kind = "valley" if s == 0 else "mountain"
                # in words of no one interface: the CLI and the FreeCAD object add their
                # own option and property names
                hint = ("the offset method (all the material on the side away from the "
                        "fold) or a smaller maximum fold angle reaches it"
                        if method == "tapered" else
                        "a smaller maximum fold angle, or the material of these panels on "
                        "their other side, reaches it")
                problem = (f"foldline ({u}, {v}) folds {np.degrees(r):.6g}° to its {kind} "
                           f"side: its bevel would need {np.degrees(beta):.6g}° from the "
                           f"normal (inset d = t·tan β → ∞)")
                raise FoldRangeError(
                    f"{problem}; {hint}", problem=problem,
                    # β = ρ/2 (material on both panels) or ρ − 90° (on one): 90° at ρ = 180°
                    max_fold_degrees=180.0)
            bevel[h, s] = beta
    return rho, fl_pos, top, bot, bevel, side


def check_fold_range(surface, thickness=1.0, *, method="tapered", rho_max=None, frames=None,
                     side=None):
    """Raise :class:`FoldRangeError` when :func:`thick_panels` with these options would
    refuse the fold angles (a crease folding 180° towards material); cheap: no solid is
    built. Returns None."""
    F = surface.n_panels
    t = np.broadcast_to(np.asarray(thickness, dtype=float), (F,))
    _trims(surface, t, method, rho_max, frames, side)


# ------------------------------------------------------- convex decomposition
def _convex_pieces(P3, n):
    """Split a planar polygon (CCW about n) into convex pieces: lists of corner indices
    (:func:`.polygon.convex_pieces` in the panel's plane; a straight corner left in the
    polygon splits it, since its two sub-sides get different trims)."""
    e1 = P3[1] - P3[0]
    e1 = e1 / np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    Q = np.column_stack([(P3 - P3[0]) @ e1, (P3 - P3[0]) @ e2])
    return convex_pieces(Q, straight_ok=False)


# --------------------------------------------------------------- interference
@dataclass(kw_only=True)
class InterferenceReport(Result):
    """Worst clearance over a motion: negative = the panels interpenetrate by that depth.
    ``success`` (and ``ok``): no pair interferes; ``message`` says the worst one."""
    min_clearance: float
    pair: tuple                 # (f, g) panels of the worst clearance
    frame: int                  # frame index of the worst clearance
    tolerance: float
    per_frame: list             # min clearance of each frame
    interfering: list           # (frame, f, g, clearance) with clearance < −tolerance
    pairs_checked: int

    def __post_init__(self):
        self.success = not self.interfering
        if not self.message:
            f, g = self.pair
            self.message = (f"worst clearance {self.min_clearance:.3g} between panels {f} and "
                            f"{g} in frame {self.frame}; {len(self.interfering)} interfering "
                            f"pair-frame(s) of {self.pairs_checked} pairs checked")

    @property
    def ok(self):
        return not self.interfering


def interference(surface_frames, panels_fn, *, base=None, rel_tol=tol.COINCIDENT_REL,
                 pairs=None):
    """Sample a motion and test every pair of panel solids.

    Parameters
    ----------
    surface_frames : sequence of Surfaces or (V, 3) vertex arrays (same topology)
    panels_fn : callable(Surface) -> ThickPanels (or list of lists of Polyhedron per panel)
        Rebuilds the solids for each state, e.g.
        ``lambda s: thick_panels(s, 0.05, rho_max=120)``.
    base : Surface, needed when frames are arrays.
    rel_tol : touching tolerance relative to the model scale.

    Clearances: negative values are exact penetration depths (convex pieces); positive
    ones are lower bounds of the distance (separating-axis estimate, or the bounding-box
    gap for far pairs), typically within 1 % of it.
    pairs : optional iterable of (f, g) to test (default: all pairs). Adjacent panels
        share their hinge line and touch there (clearance 0), which is not interference:
        every pair, adjacent or not, passes when its signed clearance is ≥ −tolerance.
    """
    frames = list(surface_frames)
    if pairs is not None:
        pairs = [(int(f), int(g)) for f, g in pairs]
    if not frames:
        raise OrigamiError("interference: no frames")
    if base is None and isinstance(frames[0], Surface):
        base = frames[0]
    worst = (np.inf, (-1, -1), -1)
    per_frame, bad = [], []
    checked = 0
    tol = None
    for k, fr in enumerate(frames):
        s = _frame_surface(base, fr)
        if tol is None:
            tol = rel_tol * s.scale
        tp = panels_fn(s)
        ps = tp.panel_solids if isinstance(tp, ThickPanels) else tp
        parts = [[ConvexPart(x) for x in ss] for ss in ps]
        F = len(parts)
        todo = pairs if pairs is not None else ((f, g) for f in range(F)
                                                for g in range(f + 1, F))
        fmin = np.inf
        for f, g in todo:
            c = np.inf
            for A in parts[f]:
                for B in parts[g]:
                    if aabb_gap(A, B) > 0:
                        c = min(c, aabb_gap(A, B))
                        continue
                    c = min(c, convex_clearance(A, B)[0])
            checked += 1
            if c < fmin:
                fmin = c
            if c < worst[0]:
                worst = (c, (f, g), k)
            if c < -tol:
                bad.append((k, f, g, c))
        per_frame.append(fmin)
    return InterferenceReport(min_clearance=float(worst[0]), pair=worst[1], frame=worst[2],
                              tolerance=float(tol), per_frame=per_frame, interfering=bad,
                              pairs_checked=checked)
