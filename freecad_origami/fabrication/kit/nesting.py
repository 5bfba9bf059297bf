"""Polygons on sheets: plane geometry for the kit and a true-shape nesting of its parts.

:func:`nest` places parts (closed outlines, in mm) on sheets of a given size by their
outlines, not their boxes: the sheet and each turned part are rasters of small cells, the
part's cells covering its outline grown by half the spacing, and a part goes at the lowest,
then leftmost, place where its cells meet no filled cell (bottom-left fill, all places of a
rotation at once by one correlation of the two rasters), then slides down and left until it
touches: its outline exactly the spacing from a placed part's (vertex–side distances, not
cells) or on the border. A concave part's notch and the room beside a triangle are used by
the next parts; quarter turns include the half turn, so triangles and trapezoids go head to
toe. The tests check non-overlap with an
independent polygon test (:func:`freecad_origami.fabrication.nets.find_overlaps`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ... import tolerances as tol
from ...errors import OrigamiError, SheetFitError

__all__ = ["polygon_area", "point_in_polygon", "polygon_inside", "transform", "offset_edges",
           "convex_hull", "min_area_angle", "nest", "Placement", "perimeter", "fits_sheet"]


#: a mitred corner reaching further than this many moves is bevelled (a narrow notch is
#: followed to its tip instead)
MITER_LIMIT = 4.0


def polygon_area(P):
    """Signed area (counter-clockwise positive)."""
    P = np.asarray(P, float)
    x, y = P[:, 0], P[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def perimeter(P, closed=True):
    P = np.asarray(P, float)
    d = (np.roll(P, -1, axis=0) - P) if closed else np.diff(P, axis=0)
    return float(np.hypot(d[:, 0], d[:, 1]).sum())


def point_in_polygon(pt, P):
    """True if ``pt`` is inside the simple polygon ``P`` (even-odd ray casting)."""
    x, y = float(pt[0]), float(pt[1])
    P = np.asarray(P, float)
    xi, yi = P[:, 0], P[:, 1]
    xj, yj = np.roll(xi, 1), np.roll(yi, 1)
    cond = (yi > y) != (yj > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = (xj - xi) * (y - yi) / (yj - yi) + xi
    return bool(np.count_nonzero(cond & (x < xc)) % 2)


def _segments_cross(a, b, c, d):
    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    o1, o2 = orient(a, b, c), orient(a, b, d)
    o3, o4 = orient(c, d, a), orient(c, d, b)
    return (o1 * o2 < 0) and (o3 * o4 < 0)


def polygon_inside(Q, P):
    """True if the polygon ``Q`` lies inside the simple polygon ``P``: every corner of Q
    inside P and no side of Q crossing a side of P."""
    Q = np.asarray(Q, float)
    P = np.asarray(P, float)
    if not all(point_in_polygon(q, P) for q in Q):
        return False
    for i in range(len(Q)):
        a, b = Q[i], Q[(i + 1) % len(Q)]
        for j in range(len(P)):
            if _segments_cross(a, b, P[j], P[(j + 1) % len(P)]):
                return False
    return True


def transform(P, angle, offset):
    """Points ``P`` turned by ``angle`` radians about the origin, then moved by ``offset``."""
    c, s = math.cos(angle), math.sin(angle)
    P = np.asarray(P, float)
    return P @ np.array([[c, s], [-s, c]]) + np.asarray(offset, float)


def offset_edges(P, d):
    """The counter-clockwise polygon ``P`` with each side i (corner i → i+1) moved inwards
    by ``d[i]`` (a negative d moves it outwards). Corners are the intersections of the
    moved sides (mitred); where two consecutive sides are parallel the corner moves along
    their common normal (the two sides' moves when they differ, a step)."""
    P = np.asarray(P, float)
    n = len(P)
    d = np.broadcast_to(np.asarray(d, float), (n,))
    E = np.roll(P, -1, axis=0) - P
    L = np.hypot(E[:, 0], E[:, 1])
    T = E / L[:, None]
    N = np.column_stack([-T[:, 1], T[:, 0]])          # inward (left) normals
    out = []
    for i in range(n):
        h = i - 1
        p0 = P[i] + d[h] * N[h]            # moved previous side passes here
        p1 = P[i] + d[i] * N[i]            # moved next side passes here
        cr = T[h, 0] * T[i, 1] - T[h, 1] * T[i, 0]
        if abs(cr) <= tol.KIT_FIT_ABS and float(np.dot(T[h], T[i])) < 0:
            out.append(P[i].copy())     # the outline turns back: a slit, followed to its tip
            continue
        if abs(cr) <= tol.KIT_FIT_ABS:
            out.append(p0)
            if abs(d[h] - d[i]) > tol.KIT_LENGTH_ABS:
                out.append(p1)
            continue
        # p0 + s T[h] = p1 + r T[i]
        w = p1 - p0
        s = (w[0] * T[i, 1] - w[1] * T[i, 0]) / cr
        q = p0 + s * T[h]
        m = q - P[i]
        ml = math.hypot(*m)
        reach = max(abs(d[h]), abs(d[i]))
        if ml > MITER_LIMIT * reach:
            # the moved sides bulge out here (a sharp corner moved outwards, or a notch
            # moved inwards): bevel it at the moved sides' own ends
            bulge = (cr > 0) == (d[h] + d[i] < 0)
            if bulge:
                out.append(p0)
                out.append(p1)
                continue
            # a narrow notch (a slit where a net's cut copies meet at a vertex): the moved
            # sides meet far from its tip, where it is still as narrow as the kerf, and the
            # sheet between there and the tip would stay uncut, joining the panels; the path
            # goes in to the tip instead (cutting the slit's sides by up to the move)
            q = P[i].copy()
        out.append(q)
    return np.asarray(out)


def convex_hull(P):
    """Counter-clockwise convex hull (monotone chain)."""
    pts = sorted(set(map(tuple, np.asarray(P, float).tolist())))
    if len(pts) <= 2:
        return np.asarray(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.asarray(lower[:-1] + upper[:-1])


def min_area_angle(P):
    """The rotation (radians) that makes the bounding box of ``P`` smallest (one of the
    hull's sides horizontal)."""
    H = convex_hull(P)
    best = (math.inf, 0.0)
    for i in range(len(H)):
        e = H[(i + 1) % len(H)] - H[i]
        a = -math.atan2(e[1], e[0])
        Q = transform(H, a, (0.0, 0.0))
        w, h = np.ptp(Q, axis=0)
        if w * h < best[0] - tol.KIT_FIT_ABS:
            best = (w * h, a)
    return best[1]


@dataclass
class Placement:
    """Where a part goes: on ``sheet``, its outline turned by ``angle`` radians and moved
    by ``offset`` (:func:`transform`)."""
    sheet: int
    angle: float
    offset: np.ndarray


#: rotations tried for each part: quarter turns of its smallest-box angle and of its own
#: orientation (a net's or panel's sides often lie along the sheet already)
QUARTER_TURNS = 4


def _rotations(a0):
    out = []
    for base in (a0, 0.0):
        for k in range(QUARTER_TURNS):
            a = (base + 0.5 * math.pi * k) % (2 * math.pi)
            if all(abs(math.remainder(a - b, 2 * math.pi)) > tol.KIT_FIT_ABS for b in out):
                out.append(a)
    return out

#: raster cells (mm) of the true-shape nesting: at least this, and at least the sheet's
#: longer side over MAX_CELLS (a bounded grid for large sheets)
CELL_MM = 0.5
MAX_CELLS = 800


def _mask(Q, d, r, lo=None):
    """Cells (r mm) whose square may meet the polygon ``Q`` grown by ``d``: every cell whose
    centre is inside Q or within d + r·√2/2 of its sides (a cell's points are within r·√2/2
    of its centre, so the grown polygon lies in the union of the marked cells). The grid's
    corner is ``lo`` (default ``Q.min − d − r``); returns (mask[ix, iy], corner)."""
    if lo is None:
        lo = Q.min(axis=0) - d - r
    n = np.ceil((Q.max(axis=0) + d + r - lo) / r).astype(int) + 1
    x = lo[0] + (np.arange(n[0]) + 0.5) * r
    y = lo[1] + (np.arange(n[1]) + 0.5) * r
    reach = d + r * math.sqrt(0.5)
    near = np.zeros((n[0], n[1]), bool)
    odd = np.zeros((n[0], n[1]), bool)
    for i in range(len(Q)):
        (x1, y1), (x2, y2) = Q[i], Q[(i + 1) % len(Q)]
        # cells within reach of the side: only those of its box grown by the reach
        i0 = np.searchsorted(x, min(x1, x2) - reach)
        i1 = np.searchsorted(x, max(x1, x2) + reach, side="right")
        j0 = np.searchsorted(y, min(y1, y2) - reach)
        j1 = np.searchsorted(y, max(y1, y2) + reach, side="right")
        if i1 > i0 and j1 > j0:
            X, Y = np.meshgrid(x[i0:i1], y[j0:j1], indexing="ij")
            ex, ey = x2 - x1, y2 - y1
            L2 = ex * ex + ey * ey
            t = np.clip(((X - x1) * ex + (Y - y1) * ey) / L2, 0.0, 1.0) if L2 > 0 else 0.0
            near[i0:i1, j0:j1] |= (X - x1 - t * ex) ** 2 + (Y - y1 - t * ey) ** 2 <= reach ** 2
        # even-odd: the rows the side crosses flip left of the crossing
        rows = np.flatnonzero((y1 > y) != (y2 > y))
        if len(rows):
            xc = x1 + (y[rows] - y1) * ((x2 - x1) / (y2 - y1))
            odd[:, rows] ^= x[:, None] < xc[None, :]
    return near | odd, lo


class _Sheet:
    """A sheet's raster: filled cells, their count and the cached Fourier transform of the
    filled cells (padded to ``shape``) that :meth:`free` correlates each part's mask with."""

    def __init__(self, G, shape):
        self.occ = np.zeros(G, bool)
        self.shape = shape
        self.filled = 0
        self._fft = None
        self.polys = []          # the placed outlines (sheet coordinates)

    def free(self, M, room):
        """Cells (i, j) ≤ room where the mask M put there meets no filled cell."""
        if self.filled == 0:
            return np.ones((room[0] + 1, room[1] + 1), bool)
        if self.filled + int(M.sum()) > self.occ.size:
            return np.zeros((room[0] + 1, room[1] + 1), bool)
        from scipy import fft
        if self._fft is None:
            self._fft = fft.rfft2(self.occ.astype(float), self.shape)
        C = fft.irfft2(self._fft * fft.rfft2(M[::-1, ::-1].astype(float), self.shape),
                       self.shape)
        a, b = M.shape
        return C[a - 1:a + room[0], b - 1:b + room[1]] < 0.5

    def fill(self, M, i, j):
        # a mask reaching past the grid (a part slid onto the border) is cut to it
        M = M[max(-i, 0):, max(-j, 0):]
        i, j = max(i, 0), max(j, 0)
        a = min(M.shape[0], self.occ.shape[0] - i)
        b = min(M.shape[1], self.occ.shape[1] - j)
        self.occ[i:i + a, j:j + b] |= M[:a, :b]
        self.filled = int(self.occ.sum())
        self._fft = None


# ------------------------------------------------------------- sliding to contact
#: rounds of "down, then left" after the raster's place (each stops at the first contact)
SLIDE_ROUNDS = 6


def _hits(Pts, A, B, u, s):
    """For points ``Pts`` (n, 2) moving along the unit vector ``u`` and segments A→B
    (m, 2 each): the smallest t ≥ 0 at which a point comes within ``s`` of a segment
    (the point meets the segment's capsule of radius s), +inf if none."""
    if not len(Pts) or not len(A):
        return math.inf
    p = Pts[:, None, :]
    best = np.full((len(Pts), len(A)), np.inf)
    for C in (A, B):                                   # the capsule's end circles
        w = p - C[None, :, :]
        wu = w @ u
        c = (w * w).sum(-1) - s * s
        disc = wu * wu - c
        with np.errstate(invalid="ignore"):
            t = -wu - np.sqrt(np.where(disc >= 0, disc, np.nan))
        t = np.where((disc >= 0) & (c >= 0) & (t >= 0), t, np.inf)
        t = np.where((c < 0) & (wu < 0), 0.0, t)        # already inside, moving closer
        best = np.minimum(best, t)
    E = B - A
    L = np.hypot(E[:, 0], E[:, 1])
    ok = L > 0
    T = np.where(ok[:, None], E / np.where(ok, L, 1.0)[:, None], 0.0)
    N = np.column_stack([-T[:, 1], T[:, 0]])
    w = p - A[None, :, :]
    h = (w * N[None]).sum(-1)                           # signed distance to the line
    rate = N @ u
    sig = np.where(h >= 0, 1.0, -1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (sig * s - h) / rate[None, :]
    approach = (sig * rate[None, :]) < 0
    t = np.where(approach & (np.abs(h) >= s) & (t >= 0), t, np.inf)
    q = w + np.where(np.isfinite(t), t, 0.0)[..., None] * u
    along = (q * T[None]).sum(-1)
    t = np.where((along >= 0) & (along <= L[None, :]) & ok[None, :], t, np.inf)
    best = np.minimum(best, t)
    return float(best.min())


def _contact(Q, others, u, s, limit):
    """How far (≤ ``limit``) the polygon ``Q`` moves along ``u`` before it comes within
    ``s`` of a polygon of ``others``: the smallest vertex–side contact either way."""
    lo = Q.min(axis=0) - s
    hi = Q.max(axis=0) + s
    # the region Q sweeps: its box grown by s, stretched by the limit along u
    slo = np.minimum(lo, lo + limit * u)
    shi = np.maximum(hi, hi + limit * u)
    t = limit
    QA, QB = Q, np.roll(Q, -1, axis=0)
    for R in others:
        if (R.max(axis=0) < slo).any() or (R.min(axis=0) > shi).any():
            continue
        RA, RB = R, np.roll(R, -1, axis=0)
        t = min(t, _hits(Q, RA, RB, u, s), _hits(R, QA, QB, -u, s))
        if t <= 0:
            return 0.0
    return t


def _slide(Q, others, s, margin):
    """``Q`` moved down, then left, then down … until it touches (keeps exactly ``s`` from)
    a polygon of ``others`` or the margin: the shift (2,)."""
    shift = np.zeros(2)
    for _ in range(SLIDE_ROUNDS):
        moved = 0.0
        for u in (np.array([0.0, -1.0]), np.array([-1.0, 0.0])):
            R = Q + shift
            room = float(R[:, 1].min() - margin) if u[1] else float(R[:, 0].min() - margin)
            if room <= tol.KIT_SLIDE_SLACK:
                continue
            t = _contact(R, others, u, s, room) - tol.KIT_SLIDE_SLACK
            if t > 0:
                shift = shift + t * u
                moved += t
        if moved <= tol.KIT_SLIDE_MIN:
            break
    return shift


def fits_sheet(P, Wu, Hu):
    """True if the outline ``P`` fits a usable area ``Wu`` × ``Hu`` in one of the rotations
    :func:`nest` tries."""
    P = np.asarray(P, float)
    for a in _rotations(min_area_angle(P)):
        w, h = np.ptp(transform(P, a, (0.0, 0.0)), axis=0)
        if w <= Wu + tol.KIT_FIT_ABS and h <= Hu + tol.KIT_FIT_ABS:
            return True
    return False


@dataclass
class _Option:
    angle: float
    Q: np.ndarray           # the part turned, not moved
    mask: np.ndarray
    corner: np.ndarray      # the mask's corner in the part's turned coordinates
    room: tuple             # the largest cell index (i, j) that keeps Q inside the sheet


def nest(outlines, width, height, *, margin=5.0, spacing=2.0, names=None):
    """Place closed outlines (each a (k, 2) array, mm) on sheets ``width`` × ``height``:
    true-shape, bottom-left fill on a raster, each part then slid to touch (exact spacing).

    Each part (largest area first) is tried in up to 8 rotations (quarter turns of its
    smallest-box angle and of its own orientation) and goes where its outline is lowest, then leftmost, on the first
    sheet with room; a new sheet is opened when none has. Sheets and parts are rasters of
    :func:`_mask` cells (the part grown by ``spacing``/2), so two placed parts have disjoint
    cell sets and their outlines keep at least ``spacing`` apart; each part is then slid
    down and left (:func:`_slide`, exact vertex–side distances) until it is ``spacing`` from
    a placed part or on the ``margin``. Parts stay inside the margin. The tests check that with an independent polygon test.

    Returns ``(placements, n_sheets)``. Raises :class:`OrigamiError` naming the part when
    one does not fit an empty sheet in any rotation."""
    Wu, Hu = width - 2 * margin, height - 2 * margin
    if not (Wu > 0 and Hu > 0):
        raise OrigamiError(f"sheet {width:g} × {height:g} mm leaves no room inside its "
                           f"{margin:g} mm border")
    names = names or [str(i) for i in range(len(outlines))]
    r = max(CELL_MM, max(Wu, Hu) / MAX_CELLS)
    d = 0.5 * spacing
    # the sheet's grid: its corner at (margin − d − r) on both axes, as far past the far side
    grid0 = np.array([margin - d - r, margin - d - r])
    G = (int(math.ceil((Wu + 2 * d + 2 * r) / r)) + 2,
         int(math.ceil((Hu + 2 * d + 2 * r) / r)) + 2)
    opts_of = []
    for i, P in enumerate(outlines):
        P = np.asarray(P, float)
        a0 = min_area_angle(P)
        opts = []
        for a in _rotations(a0):
            Q = transform(P, a, (0.0, 0.0))
            w, h = np.ptp(Q, axis=0)
            if w > Wu + tol.KIT_FIT_ABS or h > Hu + tol.KIT_FIT_ABS:
                continue
            M, corner = _mask(Q, d, r)
            # cell (i, j) puts the mask's corner on grid0 + (i, j)·r: Q moves by
            # grid0 + (i, j)·r − corner, and Q.min lands at margin + (i, j)·r
            room = (int(math.floor((Wu - w) / r + tol.KIT_FIT_ABS)),
                    int(math.floor((Hu - h) / r + tol.KIT_FIT_ABS)))
            if M.shape[0] > G[0] or M.shape[1] > G[1]:
                continue
            opts.append(_Option(a, Q, M, corner, room))
        if not opts:
            Q = transform(P, a0, (0.0, 0.0))
            w, h = sorted(np.ptp(Q, axis=0))[::-1]
            problem = (f"part {names[i]} ({w:.1f} × {h:.1f} mm) does not fit on the "
                       f"{width:g} × {height:g} mm sheet (usable {Wu:g} × {Hu:g} inside the "
                       f"border)")
            raise SheetFitError(f"{problem}: a larger sheet or a smaller scale fits it",
                                problem=problem)
        opts_of.append(opts)
    # largest first; parts of equal area to rounding (a panel and its mirror image) keep
    # their own order, so the layout does not depend on rounding noise in the folded model
    # (a greedy fill is sensitive to that order: on a folded Miura 8–10 of its 16 panels
    # land on the first 200 × 150 sheet depending on it; trying several orders and keeping
    # the best cost 3.6× for 4 orders and gained one panel, so it is not done)
    area = [round(abs(polygon_area(P)), tol.KIT_AREA_DIGITS) for P in outlines]
    order = sorted(range(len(outlines)), key=lambda i: (-area[i], i))
    from scipy.fft import next_fast_len
    big = [max(o.mask.shape[k] for opts in opts_of for o in opts) for k in (0, 1)]
    shape = tuple(next_fast_len(G[k] + big[k] - 1, real=True) for k in (0, 1))

    sheets = []
    out = [None] * len(outlines)
    for i in order:
        for s in list(range(len(sheets))) + [None]:
            if s is None:
                sheets.append(_Sheet(G, shape))
                s = len(sheets) - 1
            best = None
            for o in opts_of[i]:
                ij = np.argwhere(sheets[s].free(o.mask, o.room))
                if not len(ij):
                    continue
                # each rotation at its lowest, then leftmost raster place (Q.min lands at
                # margin + (i, j)·r), then slid down and left until it touches a placed
                # part or the border (the raster's cells give away up to a cell and a
                # half per gap); the rotations compare by where the part's bottom, then
                # its left side, ended
                k = int(np.lexsort((ij[:, 0], ij[:, 1]))[0])
                off = grid0 + ij[k] * r - o.corner
                off = off + _slide(o.Q + off, sheets[s].polys, spacing, margin)
                R = o.Q + off
                key = (round(float(R[:, 1].min()), 6), round(float(R[:, 0].min()), 6))
                if best is None or key < best[0]:
                    best = (key, o, off)
            if best is None:
                continue
            _key, o, off = best
            R = o.Q + off
            # the raster gets the part where it ended (cells aligned to the sheet's grid)
            lo = grid0 + np.floor((R.min(axis=0) - d - r - grid0) / r) * r
            M, _ = _mask(R, d, r, lo)
            ci, cj = (int(round(v)) for v in (lo - grid0) / r)
            sheets[s].fill(M, ci, cj)
            sheets[s].polys.append(R)
            out[i] = Placement(s, o.angle, off)
            break
    return out, len(sheets)
