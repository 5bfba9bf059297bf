"""Ron Resch's triangle tessellation (the flat crease pattern).

The pattern lives on the triangular lattice of side ``a``: lattice point (i, j) is
i·(a, 0) + j·(a/2, a·√3/2). Its triangles are of two classes:

* **tiles** — the downward small triangles (i+1, j), (i+1, j+1), (i, j+1) with
  i − j ≢ 0 (mod 3): they stay flat panels (in Resch's design they turn about their
  centres as the sheet folds and close up into its top surface);
* **stars** — every lattice point (i, j) with i − j ≡ 0 (mod 3) is the first corner of an upward
  triangle (i, j), (i+2, j), (i, j+2) of side 2a (four small triangles: the three upward
  ones at its corners and the downward one at its middle). Its three medians divide it into
  six right triangles (angles 30°, 60°, 90°) about its centre O: the half medians from O to
  the side midpoints (length a/√3) are mountain creases, the half medians from O to the
  corners (length 2a/√3) valley creases, and its sides (the tiles' edges) mountains.

Each lattice point is a corner of exactly one star and the midpoint of a side of exactly
one other, so the stars and the tiles fill the plane (stars 2/3 of the area, tiles 1/3).
Every interior vertex has degree 6: a star centre (six 60° sectors) or a lattice point
(sectors 90°, 90°, 60°, 30°, 30°, 60° in turn; opposite sums 180°, so Kawasaki holds);
Maekawa (|M − V| = 2) holds nowhere: a lattice point has five mountains and one valley, a
centre three and three, so the sheet does not fold flat with every crease at ±180°.

:func:`resch_triangle` builds ``columns`` × ``rows`` stars on a rectangular block (star
(p, q) has its corner at lattice point (p − q', p + 2q'), q' = q − ⌊p/2⌋, so its corner
lies at x = 1.5·a·p, y = (2q + p mod 2)·a·√3/2) and every tile with all three corners on
those stars; with ``rings`` ≥ 1 it builds a hexagonal patch instead: the star at the
origin and ``rings`` rings of stars about it (3·r² + 3·r + 1 stars; the star corners form a
triangular lattice of spacing √3·a, basis (1, 1) and (2, −1) in lattice coordinates), with
every tile between them — complete stars and tiles, the region that reads as Resch's sheet.
"""
from __future__ import annotations

import math

import numpy as np

from ... import tolerances as tol
from ...errors import InvalidSurfaceError
from ..surface import Surface
from ._common import check_int, check_positive

__all__ = ["resch_triangle", "resch_star_corners", "fold_guide", "fold_resch"]


def resch_star_corners(columns, rows, rings=0):
    """Lattice coordinates (i, j) of the corner of every star of the block, column-major;
    with ``rings`` ≥ 1 those of the hexagonal patch of that many rings (``columns`` and
    ``rows`` unused)."""
    out = []
    if rings:
        for m in range(-rings, rings + 1):
            for n in range(-rings, rings + 1):
                if max(abs(m), abs(n), abs(m + n)) <= rings:
                    out.append((m + 2 * n, m - n))
        return out
    for p in range(columns):
        for q in range(rows):
            qq = q - p // 2
            out.append((p - qq, p + 2 * qq))
    return out


def resch_triangle(columns=3, rows=3, a=1.0, name="resch-triangle", rings=0):
    """The flat Resch triangle tessellation of ``columns`` × ``rows`` stars (or, with
    ``rings`` ≥ 1, a hexagonal patch of ``rings`` rings of stars) with tiles of side ``a``
    (see the module docstring). Vertices: the lattice points (in the order they
    are first met), then the star centres. Letters as described there; ``fold_angle`` NaN
    (flat pattern). ``metadata["star_centres"]`` lists the centre vertices,
    ``metadata["tiles"]`` the tile panels' indices."""
    columns = check_int("columns", columns, 1)
    rows = check_int("rows", rows, 1)
    a = check_positive("a", a)
    rings = check_int("rings", rings, 0)
    corners = resch_star_corners(columns, rows, rings)
    index, keys = {}, []

    def vid(i, j):
        if (i, j) not in index:
            index[i, j] = len(keys)
            keys.append((i, j))
        return index[i, j]

    stars = []
    for i, j in corners:
        A, B, C = vid(i, j), vid(i + 2, j), vid(i, j + 2)
        mAB, mBC, mCA = vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)
        stars.append((A, mAB, B, mBC, C, mCA))
    on_star = set(index)
    tiles = []
    seen = set()
    for i, j in corners:                       # candidate tiles: around each star
        for di in range(-2, 3):
            for dj in range(-2, 3):
                ti, tj = i + di, j + dj
                if (ti - tj) % 3 == 0 or (ti, tj) in seen:
                    continue
                seen.add((ti, tj))
                tri = [(ti + 1, tj), (ti + 1, tj + 1), (ti, tj + 1)]
                if all(t in on_star for t in tri):
                    tiles.append([index[t] for t in tri])
    n_lattice = len(keys)
    P = np.array(keys, dtype=float)
    X2 = np.column_stack([a * (P[:, 0] + 0.5 * P[:, 1]), a * (math.sqrt(3) / 2) * P[:, 1]])
    centres = []
    panels, letters = [], {}
    for ring in stars:
        o = n_lattice + len(centres)
        centres.append(X2[[ring[0], ring[2], ring[4]]].mean(axis=0))
        for k in range(6):
            u, v = ring[k], ring[(k + 1) % 6]
            panels.append([u, v, o])
            letters[frozenset((u, v))] = "M"                        # side of the star
            letters[frozenset((o, u))] = "V" if k % 2 == 0 else "M"  # corner V, midpoint M
    tile_panels = list(range(len(panels), len(panels) + len(tiles)))
    panels += tiles
    X = np.column_stack([np.vstack([X2, np.array(centres)]),
                         np.zeros(n_lattice + len(centres))])
    surf = Surface(X, panels, name=name)
    marks = []
    for e, (u, v) in enumerate(surf.edges):
        marks.append("B" if surf.is_boundary_edge[e]
                     else letters.get(frozenset((int(u), int(v))), "M"))
    out = surf.with_edge_data(assignment=np.array(marks, dtype="<U1"))
    out.metadata.update({"generator": "resch_triangle", "columns": columns, "rows": rows,
                         "rings": rings, "a": a, "star_centres": list(range(n_lattice, len(X))),
                         "tiles": tile_panels})
    return out


def _size(surface):
    """The sheet's size in words, for the errors: "3 × 3 stars" or "2 rings (19 stars)"."""
    m = surface.metadata
    if m.get("rings"):
        r = int(m["rings"])
        return f"{r} rings ({3 * r * r + 3 * r + 1} stars)"
    return f"{m.get('columns', '?')} × {m.get('rows', '?')} stars"


def fold_guide(surface):
    """Fold rates per edge that start the folding of :func:`resch_triangle`'s flat pattern on
    a branch following its letters: valleys (the star's corner half medians) +1, the
    mountain half medians to the side midpoints −½ and the star sides −√3/2, which closes
    every lattice vertex to first order (its sides' rate s, its median's m and its valley's
    v satisfy √3·s = m + v). Boundary edges 0."""
    E = surface.edges
    length = np.linalg.norm(surface.vertices[E[:, 0]] - surface.vertices[E[:, 1]], axis=1)
    a = float(surface.metadata.get("a", 1.0))
    arm = np.abs(length - a / math.sqrt(3)) < np.abs(length - a)
    rates = np.where(surface.assignment == "V", 1.0,
                     np.where(arm, -0.5, -math.sqrt(3) / 2))
    rates[surface.is_boundary_edge] = 0.0
    return rates


def fold_resch(surface, degrees):
    """The flat pattern ``surface`` of :func:`resch_triangle` folded rigidly until the mean
    fold angle of its inner valleys (no end on the sheet's edge; all valleys if none) is
    ``degrees``. Every star folds at once, as in Resch's design; a motion driven by one
    crease (:func:`~freecad_origami.core.folding.simulate_folding`) folds the stars near
    its driver first, since the sheet has boundary vertices − 3 degrees of freedom.

    Off flat along the second-order branch closest to :func:`fold_guide`'s rates (the
    simulation, to :data:`~freecad_origami.tolerances.RESCH_START_DEG` on its driver), then
    a continuation in the mean valley angle: secant predictor, Newton corrector (damped
    least squares, so the smallest step) on the rigid-panel constraints
    (:class:`~freecad_origami.core.folding.RigidPanelModel`) and the mean, to
    :data:`~freecad_origami.tolerances.STRICT_RESIDUAL` × scale. Raises InvalidSurfaceError
    when the start or a step fails, a crease reaches ±180° first, or the panels of the
    folded state cross."""
    import warnings

    import scipy.sparse as sp      # here: building or reading a flat pattern needs no scipy

    from ..folding import RigidPanelModel, panels_interpenetrate, simulate_folding
    from ..sparse_spd import SPDFactor
    degrees = float(degrees)
    if degrees == 0:
        return surface
    model = RigidPanelModel(surface)
    valleys = np.flatnonzero(surface.assignment[model.foldlines] == "V")
    on_edge = np.zeros(surface.n_vertices, bool)
    on_edge[surface.edges[surface.is_boundary_edge].ravel()] = True
    inner = valleys[~on_edge[model.hinges[valleys]].any(axis=1)]
    if len(inner):      # the valleys ending on the sheet's edge swing freely: not driven
        valleys = inner
    free = model.free_cols
    tol_abs = tol.STRICT_RESIDUAL * model.scale
    # off flat: the simulation along the second-order branch closest to fold_guide's rates
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_folding(surface, to_degrees=tol.RESCH_START_DEG, frames=1,
                               branch=fold_guide(surface))
    if len(res.frames) < 2:
        raise InvalidSurfaceError(f"parameter fold: resch-triangle of {_size(surface)} does "
                                  f"not leave its flat state rigidly along its letters (the "
                                  f"branch search from flat fails on large sheets; fold a "
                                  f"smaller sheet): {res.message}")
    X = res.frames[-1].copy()

    def mean_valley(Y):
        return float(np.mean(model.fold_angles(Y)[valleys]))

    def corrector(Y, target):
        for _ in range(tol.RESCH_NEWTON_ITERATIONS):
            g = np.mean([model.fold_angle_gradient(Y, k)[free] for k in valleys], axis=0)
            A = sp.vstack([model.jacobian(Y), sp.csr_matrix(g[None, :] * model.scale)]).tocsr()
            r = np.concatenate([model.residual(Y), [(mean_valley(Y) - target) * model.scale]])
            if np.max(np.abs(r)) <= tol_abs:
                return Y, True
            M = (A.T @ A).tocsc()
            M = M + tol.FOLD_LS_DAMPING * float(np.mean(M.diagonal())) * sp.identity(
                M.shape[0], format="csc")
            step = np.zeros(Y.size)
            step[free] = -np.asarray(SPDFactor(M).solve(A.T @ r)).ravel()
            Y = Y + step.reshape(Y.shape)
        return Y, False

    goal = math.radians(degrees)
    cur, prev = mean_valley(X), None
    h = math.radians(tol.RESCH_STEP_DEG)
    while abs(goal - cur) > 0:
        target = cur + max(-h, min(h, goal - cur))
        guess = X if prev is None else X + (X - prev[0]) * (target - cur) / (cur - prev[1])
        Y, ok = corrector(guess, target)
        if not ok:
            if h < math.radians(tol.RESCH_MIN_STEP_DEG):
                raise InvalidSurfaceError(f"parameter fold: resch-triangle of "
                                          f"{_size(surface)} does not fold "
                                          f"rigidly to {degrees:g}° (the motion stops at "
                                          f"{math.degrees(cur):.1f}°)")
            h /= 2
            continue
        if np.abs(model.fold_angles(Y)).max() >= math.pi - math.radians(
                tol.RESCH_FLAT_FOLDED_DEG):
            raise InvalidSurfaceError(f"parameter fold: resch-triangle of {_size(surface)} "
                                      f"cannot fold to {degrees:g}°: at a mean valley angle "
                                      f"of {math.degrees(target):.1f}° a crease is folded "
                                      f"flat")
        prev, X, cur = (X, cur), Y, target
    if panels_interpenetrate(surface, X) is not None:
        raise InvalidSurfaceError(f"parameter fold: resch-triangle of {_size(surface)} cannot "
                                  f"fold to {degrees:g}°: its panels would cross")
    out = surface.with_vertices(X)
    out.metadata.update(surface.metadata)
    return out
