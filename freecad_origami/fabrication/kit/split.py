"""Islands of a net larger than the sheet, split along hinges into pieces that fit.

An island of a :class:`~freecad_origami.fabrication.nets.Net` is a tree of panels joined at
folds. :func:`split_islands` cuts an island that does not fit the sheet at the fold of its
tree that leaves the two pieces smallest (the larger piece's smallest bounding box measured
against the sheet), and again inside each piece until every piece fits; a piece of one panel
that still does not fit is an error naming the panel. The panels keep their places in the
net's layout, so each piece is the net's own drawing, only cut apart.

Each cut hinge becomes an edge to join, with the same labels a net's cut edges get (each of
the two panels names the other along that side, :mod:`.labels`), and a glue tab: a
trapezoid on one panel's side, over the room where the other piece was, the hinge under it
scored as a fold; when neither side has room for it (another panel or tab of the piece is
there), the hinge is to be taped instead and is reported so, and :func:`tape_marks` gives
the marks engraved where the tape goes: a bracket on each piece's side of that hinge, near
each end, so the two pieces laid together show a box across the hinge.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import OrigamiError, SheetFitError
from .. import polygon
from ..nets import TAB_CLEARANCE, TOUCH_REL, outline_loops, polygons_overlap

__all__ = ["SplitHinge", "Split", "split_islands", "tape_marks", "TAB_RATIO", "TAB_ANGLE"]

#: a split hinge's tab: its height relative to the surface's scale (as a net's tabs), and
#: the angle of its sides (degrees); smaller tabs are tried when the full one has no room
TAB_RATIO = 0.2
TAB_ANGLE = 45.0
_TAB_TRIES = ((1.0, 1.0), (0.5, 1.0), (0.5, 0.5), (0.25, 0.5))
#: a tape mark: a bracket at each of these fractions along the hinge side, at most this wide
#: (mm, and a fraction of the side), this deep and this far inside the side (mm)
TAPE_AT = (0.2, 0.8)
TAPE_WIDTH = 4.0
TAPE_WIDTH_RATIO = 0.15
TAPE_DEPTH = 1.5
TAPE_INSET = 0.3


@dataclass
class SplitHinge:
    """A fold cut to split an island: surface ``edge`` between ``panels`` (f, g), now on
    two pieces; ``join`` "tab" (a glue tab on ``tab_panel``'s side) or "tape"."""
    edge: int
    panels: tuple
    join: str
    tab_panel: int = -1


@dataclass
class Split:
    """Pieces of a net: ``panel_piece`` (F,), ``outlines`` and ``outline_piece`` (the
    closed loops, model units, outer CCW first per piece), ``segment_piece`` for the net's
    segments (−1 for a cut hinge that is no longer drawn), ``hinges`` the cut ones, the
    new ``tabs`` ((4, 2) polygons) and ``n_pieces``."""
    panel_piece: np.ndarray
    outlines: list
    outline_piece: np.ndarray
    segment_piece: np.ndarray
    hinges: list
    tabs: list
    n_pieces: int


def _size(points):
    """(long, short) sides of the smallest-area box of ``points``."""
    from .nesting import min_area_angle, transform
    Q = transform(points, min_area_angle(points), (0.0, 0.0))
    return sorted(np.ptp(Q, axis=0))[::-1]


def split_islands(surface, n, fits, room, *, mm_per_unit=1.0):
    """Split the islands of net ``n`` of ``surface`` that do not ``fits(loop)`` (a closed
    outline in model units → bool). ``room`` = (long, short) usable sheet sides in model
    units, to compare piece sizes while choosing where to cut; ``mm_per_unit`` (the kit's
    scale) gives the sizes in an error in millimetres."""
    F = surface.n_panels
    off = surface.panel_offsets
    he_edge, he_twin = surface.halfedge_edge, surface.halfedge_twin
    he_panel = surface.halfedge_panel
    placed = n.polygons
    joined = {int(n.parent_edge[f]) for f in range(F) if n.parent[f] >= 0}
    joined |= {int(e) for e in n.rejoined}
    he_of = {(int(he_panel[h]), int(he_edge[h])): h for h in range(len(he_edge))}
    tab_at = {}
    for t in n.tabs:
        tab_at[he_of[(t.panel, int(n.segment_edge[t.segment]))]] = t.polygon
    eps = TOUCH_REL * float(surface.scale)
    piece = np.full(F, -1, dtype=np.int64)
    new_tabs = {}                 # half-edge → tab polygon (of a cut hinge)

    def outlines_of(members):
        mem = set(members)

        def inner(h):
            return int(he_twin[h]) >= 0 and int(he_edge[h]) in joined and \
                int(he_panel[int(he_twin[h])]) in mem

        def tab_corners(h):
            T = tab_at.get(h)
            if T is None:
                T = new_tabs.get(h)
            return [] if T is None else [T[2], T[3]]
        loops = outline_loops(surface, members, placed, inner, tab_corners)
        loops.sort(key=lambda L: -polygon.signed_area(L))
        return loops

    def cost(members):
        L, s = _size(np.vstack([placed[f] for f in members]))
        return max(L / room[0], s / room[1])

    def subtree(root, members):
        mem = set(members)
        kids = {}
        for f in members:
            kids.setdefault(int(n.parent[f]), []).append(f)
        out, stack = [], [root]
        while stack:
            f = stack.pop()
            out.append(f)
            stack += [g for g in kids.get(f, []) if g in mem]
        return out

    hinges = []
    pieces = []

    def add_tab(f, g, e, members):
        """A glue tab on f's side of edge e (towards where g was), if the piece of
        ``members`` has room for it."""
        h = he_of[(f, e)]
        k = len(placed[f])
        i = h - int(off[f])
        a, b = placed[f][i], placed[f][(i + 1) % k]
        d = b - a
        L = float(np.hypot(*d))
        if L <= 0:
            return False
        d = d / L
        nr = np.array([d[1], -d[0]])                 # right of a→b: outside panel f
        others = [P for m in members for P in _convex(placed[m])]
        others += [T for hh, T in list(tab_at.items()) + list(new_tabs.items())
                   if int(he_panel[hh]) in members]
        for frac, ang_frac in _TAB_TRIES:
            t_ = math.tan(math.radians(TAB_ANGLE * ang_frac))
            hgt = min(frac * TAB_RATIO * float(surface.scale), 0.4 * L * t_)
            inset = hgt / t_
            m = TAB_CLEARANCE * hgt
            T_test = np.array([b, a, a + (hgt + m) * nr + (inset - m) * d,
                               b + (hgt + m) * nr - (inset - m) * d])
            if not any(polygons_overlap(T_test, P, eps) for P in others):
                new_tabs[h] = np.array([b, a, a + hgt * nr + inset * d,
                                        b + hgt * nr - inset * d])
                return True
        return False

    def split(members, name):
        loops = outlines_of(members)
        if fits(loops[0]):
            pieces.append(members)
            return
        if len(members) == 1:
            L, s = (mm_per_unit * x for x in _size(loops[0]))
            problem = (f"panel {members[0]} ({L:.4g} × {s:.4g} mm, with its tabs) does not "
                       f"fit on the sheet even alone")
            raise SheetFitError(f"{problem}: a larger sheet or a smaller scale fits it",
                                problem=problem)
        mem = set(members)
        best = None
        for f in members:
            p = int(n.parent[f])
            if p < 0 or p not in mem:
                continue
            A = subtree(f, members)
            B = [g for g in members if g not in set(A)]
            c = (max(cost(A), cost(B)), abs(len(A) - len(B)))
            if best is None or c < best[0]:
                best = (c, A, B)
        if best is None:          # no tree fold inside (cannot happen for a connected piece)
            raise OrigamiError(f"island {name}: no fold to split it along")
        _c, A, B = best
        sa, sb = set(A), set(B)
        for e in sorted(joined):
            f, g = (int(v) for v in surface.edge_panels[e])
            if (f in sa and g in sb) or (f in sb and g in sa):
                fa, gb = (f, g) if f in sa else (g, f)
                if add_tab(fa, gb, e, A):
                    hinges.append(SplitHinge(e, (fa, gb), "tab", fa))
                elif add_tab(gb, fa, e, B):
                    hinges.append(SplitHinge(e, (fa, gb), "tab", gb))
                else:
                    hinges.append(SplitHinge(e, (fa, gb), "tape"))
        joined.difference_update(h.edge for h in hinges)
        split(A, name + "a")
        split(B, name + "b")

    for I, members in enumerate(n.islands):
        split([int(f) for f in members], f"I{I}")
    outlines, outline_piece = [], []
    for p, members in enumerate(pieces):
        piece[members] = p
        for L in outlines_of(members):
            outlines.append(L)
            outline_piece.append(p)
    seg_piece = piece[n.segment_panel].copy()
    cut = {h.edge: h for h in hinges}
    for s in range(len(n.segments)):
        e = int(n.segment_edge[s])
        if e in cut and n.kinds[s] in ("M", "V", "F"):
            h = cut[e]
            seg_piece[s] = piece[h.tab_panel] if h.join == "tab" else -1
    return Split(piece, outlines, np.asarray(outline_piece, dtype=np.int64), seg_piece,
                 hinges, list(new_tabs.values()), len(pieces))


def _convex(P):
    P = np.asarray(P, float)
    return [P[idx] for idx in polygon.convex_pieces(P)]


def tape_marks(P, a, b):
    """The engraved marks of a taped hinge along the side ``a``–``b`` of the (placed) panel
    polygon ``P``: near each end of the side a bracket (a polyline of 4 points, its two legs
    towards the side), inside P; a bracket that would leave the panel is left out."""
    from .nesting import point_in_polygon
    a, b = np.asarray(a, float), np.asarray(b, float)
    e = b - a
    L = float(np.hypot(*e))
    if L <= 0:
        return []
    t = e / L
    n = np.array([-t[1], t[0]])
    mid = 0.5 * (a + b)
    if not point_in_polygon(mid + n * TAPE_INSET, P):
        n = -n                                   # the panel lies on the other side
    w = 0.5 * min(TAPE_WIDTH, TAPE_WIDTH_RATIO * L)
    out = []
    for f in TAPE_AT:
        c = a + f * e
        M = np.array([c - w * t + TAPE_INSET * n, c - w * t + (TAPE_INSET + TAPE_DEPTH) * n,
                      c + w * t + (TAPE_INSET + TAPE_DEPTH) * n, c + w * t + TAPE_INSET * n])
        if all(point_in_polygon(q, P) for q in M):
            out.append(M)
    return out
