"""Example surfaces, each built exactly from its definition (pure numpy).

Every generator returns a validated :class:`~freecad_origami.core.surface.Surface` with
``name`` and ``assignment`` set; geometry-derived assignments use the FOLD sign
convention of :attr:`Surface.fold_angles` (valley +, mountain −).

Examples
--------
* :func:`snub_dodecahedron` — the convex snub dodecahedron (paper §4, Fig. 6) with a set of
  edges *combinatorially* flipped to valleys (method-notes §6.9). The geometry stays convex:
  the flipped edges are labelled ``V`` while still geometrically convex; the solver
  (two-step least squares, paper §3) moves the vertices to make them reflex.
* :func:`tower` — a closed tower of twisted triangulated rings capped by two apexes (Fig. 7).
* :func:`tube`, :func:`square_tube` — open cylinders (two boundary loops, one hole).
* :func:`miura` — Miura-ori per method-notes §4, flat (``H = 0``) or folded (``H > 0``);
  :func:`miura_fold_angles` gives the analytic fold angles.
* :func:`generalized_miura`, :func:`curved_pattern` — flat quadrivalent crease patterns that
  are developable and flat-foldable (Kawasaki) at every interior vertex *exactly* by
  construction ("bi-directionally flat-foldable", paper §5, Fig. 8a). At a developable
  degree-4 vertex Kawasaki means opposite sector angles are supplementary
  (θ1 + θ3 = θ2 + θ4 = π).
* :func:`eggbox` — the folded eggbox quad mesh (opposite sector angles *equal*, not developable).
* :func:`triangulated_disk`, :func:`quad_grid` — small test meshes.

:data:`EXAMPLES` maps a name to a zero-argument callable; :func:`make_example` builds one.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import InvalidSurfaceError, OrigamiError
from .surface import Surface

__all__ = [
    "snub_dodecahedron", "snub_dodecahedron_vertices", "snub_twofold_edges", "icosahedral_rotations",
    "flip_assignments", "tower", "tower_side_vertices", "tube", "square_tube",
    "miura", "miura_fold_angles", "generalized_miura", "curved_pattern", "eggbox",
    "triangulated_disk", "quad_grid", "EXAMPLES", "make_example", "example_names",
]

_PHI = (1.0 + math.sqrt(5.0)) / 2.0


# ----------------------------------------------------------------------------- helpers
def _rotation(axis, angle):
    """Rotation matrix about ``axis`` by ``angle`` (right hand rule)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def _scale_to_unit_mean_edge(surface):
    s = surface.scale
    return surface.with_vertices(surface.vertices / s)


def _assign_from_geometry(surface, designed=None, flat_letter="U", rel=1e-9):
    """Assignment letters from the sign of the current fold angles (valley +).

    ``designed`` (dict edge index → letter) overrides; boundary edges get ``B``; interior
    edges whose |fold angle| ≤ rel get ``flat_letter``.
    """
    rho = surface.fold_angles
    a = np.where(rho > rel, "V", np.where(rho < -rel, "M", flat_letter)).astype("<U1")
    a[surface.is_boundary_edge] = "B"
    if designed:
        for e, letter in designed.items():
            a[e] = letter
    return a


def _fold_degrees(surface):
    """Current fold angles in degrees, NaN on the boundary (FOLD ``edges_foldAngle``)."""
    f = np.degrees(surface.fold_angles)
    f[surface.is_boundary_edge] = np.nan
    return f


def _check_int(name, value, lo):
    try:
        v = int(value)
    except (TypeError, ValueError):
        raise InvalidSurfaceError(f"{name} must be an integer, got {value!r}") from None
    if v != value or v < lo:
        raise InvalidSurfaceError(f"{name} must be an integer ≥ {lo}, got {value!r}")
    return v


def _check_positive(name, value):
    if not (np.isfinite(value) and value > 0):
        raise InvalidSurfaceError(f"{name} must be a positive number, got {value!r}")
    return float(value)


# ------------------------------------------------------------------ snub dodecahedron
def icosahedral_rotations():
    """The 60 rotation matrices of the icosahedral group I (closure of a 5-fold and a 3-fold
    rotation), as a (60, 3, 3) array; element 0 is the identity."""
    g5 = _rotation([0.0, 1.0, _PHI], 2 * math.pi / 5)
    g3 = _rotation([1.0, 1.0, 1.0], 2 * math.pi / 3)
    group = [np.eye(3)]
    frontier = [np.eye(3)]
    while frontier:
        new = []
        for M in frontier:
            for g in (g5, g3):
                P = g @ M
                if not any(np.abs(P - Q).max() < 1e-9 for Q in group):
                    group.append(P)
                    new.append(P)
        frontier = new
    if len(group) != 60:  # pragma: no cover - a guard on the construction
        raise OrigamiError(f"icosahedral group closure gave {len(group)} elements, not 60")
    return np.array(group)


def _rotation_axes(group, angle):
    """Unit axes (both signs, deduplicated) of the group elements rotating by ``angle``."""
    out = []
    for M in group:
        c = np.clip((np.trace(M) - 1.0) / 2.0, -1.0, 1.0)
        if abs(math.acos(c) - angle) > 1e-6:
            continue
        w, v = np.linalg.eig(M)
        ax = np.real(v[:, np.argmin(np.abs(w - 1.0))])
        ax /= np.linalg.norm(ax)
        for a in (ax, -ax):
            if not any(np.abs(a - b).max() < 1e-9 for b in out):
                out.append(a)
    return np.array(out)


def snub_dodecahedron_vertices():
    """The 60 vertices of a snub dodecahedron on the unit sphere (one enantiomer).

    Construction (computed here, not tabulated): the snub is the orbit of one point p under
    the rotation group I. p belongs to a pentagon about a 5-fold axis a5, to a triangle
    about an adjacent 3-fold axis a3, and to an edge crossing the adjacent 2-fold axis a2.
    The three edges at p are then the chords p → R p for the rotations by 72°, 120°, 180°
    about these axes, of lengths 2 sin(36°) d5, √3 d3 and 2 d2 (d = distance of p from the
    axis). Requiring them equal with |p| = 1 gives three equations, solved by Newton's
    method to machine precision from the centre of the spherical triangle (a5, a3, a2).
    (Equivalently the coordinates are algebraic in the real root ξ of ξ³ + 2ξ² − φ² = 0;
    the circumradius/edge ratio is 2.15583737…, checked in the tests.)
    """
    G = icosahedral_rotations()
    ax5 = _rotation_axes(G, 2 * math.pi / 5)
    ax3 = _rotation_axes(G, 2 * math.pi / 3)
    ax2 = _rotation_axes(G, math.pi)
    a5 = ax5[0]
    a3 = ax3[np.argmax(ax3 @ a5)]
    a2 = ax2[np.argmax(ax2 @ a5 + ax2 @ a3)]

    def dist(p, a):
        return math.sqrt(max(0.0, float(p @ p) - float(p @ a) ** 2))

    def F(p):
        d5, d3, d2 = dist(p, a5), dist(p, a3), dist(p, a2)
        e5, e3, e2 = 2 * math.sin(math.pi / 5) * d5, math.sqrt(3.0) * d3, 2.0 * d2
        return np.array([float(p @ p) - 1.0, e5 - e3, e3 - e2])

    p = a5 + a3 + a2
    p /= np.linalg.norm(p)
    for _ in range(50):
        r = F(p)
        if np.abs(r).max() < 1e-15:
            break
        J = np.empty((3, 3))
        h = 1e-7
        for k in range(3):
            dp = np.zeros(3)
            dp[k] = h
            J[:, k] = (F(p + dp) - F(p - dp)) / (2 * h)
        p = p - np.linalg.solve(J, r)
    if np.abs(F(p)).max() > 1e-13:  # pragma: no cover
        raise OrigamiError("snub dodecahedron: Newton iteration for the generating point failed")
    return np.einsum("gij,j->gi", G, p)


def snub_twofold_edges(surface):
    """Edge indices of the triangle–triangle edges whose two triangles both share an edge
    with a pentagon (the 30 edges lying on the snub dodecahedron's 2-fold axes)."""
    sizes = surface.panel_sizes
    touches_pentagon = np.zeros(surface.n_panels, dtype=bool)
    ep = surface.edge_panels
    for f, g in ep:
        if f >= 0 and g >= 0:
            if sizes[f] == 5 and sizes[g] == 3:
                touches_pentagon[g] = True
            elif sizes[g] == 5 and sizes[f] == 3:
                touches_pentagon[f] = True
    f, g = ep[:, 0], ep[:, 1]
    ok = (f >= 0) & (g >= 0)
    sel = ok & (sizes[np.where(ok, f, 0)] == 3) & (sizes[np.where(ok, g, 0)] == 3)
    sel &= touches_pentagon[np.where(ok, f, 0)] & touches_pentagon[np.where(ok, g, 0)]
    return np.flatnonzero(sel)


def snub_dodecahedron(flip="twofold", name="snub-dodecahedron"):
    """The snub dodecahedron: 60 vertices, 150 edges, 80 triangles + 12 regular pentagons,
    scaled to unit mean edge length (all edges equal).

    Parameters
    ----------
    flip : "twofold" or None
        ``"twofold"``: the 30 triangle–triangle edges on the 2-fold symmetry axes (each joins
        two of the 60 triangles touching a pentagon; together a perfect matching of those
        triangles) are assigned ``V``, every other edge ``M`` (method-notes §6.9).
        ``None``: all edges ``M`` (the convex polyhedron).

    Notes
    -----
    The flip is *combinatorial*: the vertices are those of the convex polyhedron, so the
    ``V`` edges are still geometrically convex (negative fold angle). The solver moves the
    vertices to realise them as reflex folds. ``metadata["flipped_edges"]`` lists them and
    ``metadata["pentagons"]`` the pentagon panel indices.
    """
    if flip not in ("twofold", None, "none"):
        raise OrigamiError(f"snub_dodecahedron: unknown flip {flip!r} (use 'twofold' or None)")
    X = snub_dodecahedron_vertices()
    n = len(X)
    D = np.linalg.norm(X[:, None, :] - X[None, :, :], axis=2)
    np.fill_diagonal(D, np.inf)
    ell = D.min()
    adj = np.abs(D - ell) < 1e-9 * ell
    nbrs = [set(np.flatnonzero(adj[i]).tolist()) for i in range(n)]
    tris = sorted({tuple(sorted((i, j, k))) for i in range(n) for j in nbrs[i] for k in nbrs[i]
                   if j < k and k in nbrs[j]})
    G = icosahedral_rotations()
    pents = []
    for a in _rotation_axes(G, 2 * math.pi / 5):
        h = X @ a
        ring = np.argsort(-h)[:5]
        c = X[ring].mean(axis=0)
        u = X[ring[0]] - c
        u -= (u @ a) * a
        u /= np.linalg.norm(u)
        w = np.cross(a, u)
        ang = np.arctan2((X[ring] - c) @ w, (X[ring] - c) @ u)
        pents.append(ring[np.argsort(ang)].tolist())
    panels = [list(t) for t in tris] + pents
    surf = Surface(X, panels, name=name)
    surf = _scale_to_unit_mean_edge(surf)
    letters = np.full(len(surf.edges), "M", dtype="<U1")
    flipped = np.zeros(0, dtype=np.int64)
    if flip == "twofold":
        flipped = snub_twofold_edges(surf)
        letters[flipped] = "V"
    meta = {"generator": "snub_dodecahedron", "flip": flip or "none",
            "flipped_edges": flipped.tolist(),
            "pentagons": np.flatnonzero(surf.panel_sizes == 5).tolist()}
    out = surf.with_edge_data(assignment=letters)
    out.metadata.update(meta)
    return out


def flip_assignments(surface, edges):
    """A copy of ``surface`` with the M/V letters of ``edges`` (edge indices) swapped.

    Purely combinatorial, like the paper's flipped snub dodecahedron (§4): the geometry is
    unchanged, so a flipped edge is labelled against its current fold sign until the solver
    moves the vertices. Raises for boundary edges and for letters other than M/V.
    """
    edges = np.atleast_1d(np.asarray(edges, dtype=np.int64))
    a = surface.assignment.copy()
    for e in edges:
        if e < 0 or e >= len(a):
            raise OrigamiError(f"flip_assignments: edge {int(e)} out of range 0..{len(a) - 1}")
        if surface.is_boundary_edge[e]:
            raise OrigamiError(f"flip_assignments: edge {int(e)} {tuple(surface.edges[e])} "
                               "is a boundary edge")
        if a[e] not in ("M", "V"):
            raise OrigamiError(f"flip_assignments: edge {int(e)} {tuple(surface.edges[e])} "
                               f"is {a[e]!r}, not M or V")
        a[e] = "V" if a[e] == "M" else "M"
    out = surface.with_edge_data(assignment=a)
    return out


# ------------------------------------------------------------------- towers and tubes
def _ring_vertices(n, levels, twist, height, radius):
    rows = []
    for r in range(levels + 1):
        ang = 2 * math.pi * np.arange(n) / n + r * twist
        rows.append(np.column_stack([radius * np.cos(ang), radius * np.sin(ang),
                                     np.full(n, r * height)]))
    return np.vstack(rows)


def _ring_triangles(n, levels):
    """Triangles of the twisted rings and the sets of diagonal / vertical / ring edges."""
    def vid(r, k):
        return r * n + (k % n)
    tris, diag, vert, ring = [], [], [], []
    for r in range(levels):
        for k in range(n):
            a, b, c, d = vid(r, k), vid(r, k + 1), vid(r + 1, k + 1), vid(r + 1, k)
            tris.append([a, b, c])
            tris.append([a, c, d])
            diag.append((a, c))
            vert.append((a, d))
    for r in range(levels + 1):
        for k in range(n):
            ring.append((vid(r, k), vid(r, k + 1)))
    return tris, diag, vert, ring


def _tower_geometry_check(n, levels, twist):
    n = _check_int("n", n, 3)
    levels = _check_int("levels", levels, 1)
    if not (0.0 < twist < 2 * math.pi / n):
        raise InvalidSurfaceError(
            f"twist must lie in (0, 2π/n) = (0, {2 * math.pi / n:.4g}) rad, got {twist!r}")
    return n, levels


def tower(n=6, levels=3, twist=None, height=1.0, radius=1.0, cap_height=0.5,
          valleys="diagonal", cap="mountain", name="tower"):
    """A closed polyhedral tower (paper Fig. 7): ``levels`` twisted triangulated rings of
    regular ``n``-gon cross-section stacked on each other, each ring rotated by ``twist``
    against the one below, capped top and bottom by a fan of triangles to an apex vertex.

    Ring vertex ``(r, k)`` (``r = 0..levels``, ``k = 0..n-1``) has index ``r·n + k`` and sits
    at angle ``2πk/n + r·twist`` on a circle of ``radius`` at height ``r·height``; the bottom
    apex is vertex ``(levels+1)·n`` at ``−cap_height``, the top apex the last one. Each
    twisted quad (r,k),(r,k+1),(r+1,k+1),(r+1,k) is split along its long diagonal
    (r,k)–(r+1,k+1), which lies inside the convex hull: with ``twist > 0`` these diagonals
    are geometrically reflex (valleys), like the valley diagonals of a Kresling tube.

    Parameters
    ----------
    twist : float, optional
        Rotation per level in radians, in (0, 2π/n); default π/n (antiprism-like).
    valleys : "diagonal" or "zigzag"
        ``"diagonal"``: the diagonals are V, all other edges M (matches the geometry).
        ``"zigzag"``: in addition the intermediate ring edges are V (a waisted, bellows-like
        choice); these are labels, not geometry.
    cap : "mountain" or "alternate"
        Letters of the cap edges (apex to ring). ``"mountain"`` (default) follows the convex
        geometry. Eq. 11 at an apex with all cap edges M (Σ w_k (x_k − apex) = 0, all
        w_k < 0) puts the apex in the convex hull of its ring, so a solved shaky tower has
        (nearly) flat apexes and the top and bottom *rings* carry the curvature — the
        reading of Fig. 7 used here. ``"alternate"``: M, V, M, V, … around each apex
        (combinatorial flips, geometry unchanged), so the apexes can keep a non-zero angle
        defect; every vertex then has both letters.

    ``metadata["developable_vertices"]`` lists the vertices of the intermediate rings
    (r = 1..levels−1), the ones the solver should make developable (they already are in this
    congruent-ring geometry). Not all ring vertices can be: by Gauss–Bonnet the angle defects
    of a closed polyhedron sum to 4π, which two non-degenerate apexes alone cannot carry (each
    would need 2π, i.e. a collapsed cap). ``metadata["side_vertices"]`` lists all ring
    vertices, ``metadata["apex_vertices"]`` the bottom and top apex.
    """
    n = _check_int("n", n, 3)
    twist = math.pi / n if twist is None else float(twist)
    n, levels = _tower_geometry_check(n, levels, twist)
    height = _check_positive("height", height)
    radius = _check_positive("radius", radius)
    cap_height = _check_positive("cap_height", cap_height)
    if valleys not in ("diagonal", "zigzag"):
        raise OrigamiError(f"tower: unknown valleys {valleys!r} (use 'diagonal' or 'zigzag')")
    if cap not in ("alternate", "mountain"):
        raise OrigamiError(f"tower: unknown cap {cap!r} (use 'alternate' or 'mountain')")
    X = _ring_vertices(n, levels, twist, height, radius)
    bottom = len(X)
    top = bottom + 1
    X = np.vstack([X, [0.0, 0.0, -cap_height], [0.0, 0.0, levels * height + cap_height]])
    tris, diag, vert, ring = _ring_triangles(n, levels)
    for k in range(n):
        tris.append([bottom, (k + 1) % n, k])
        tris.append([top, levels * n + k, levels * n + (k + 1) % n])
    surf = Surface(X, tris, name=name)
    letters = np.full(len(surf.edges), "M", dtype="<U1")
    for u, v in diag:
        letters[surf.edge_index(u, v)] = "V"
    if valleys == "zigzag":
        for r in range(1, levels):
            for k in range(n):
                letters[surf.edge_index(r * n + k, r * n + (k + 1) % n)] = "V"
    cap_edges = ([surf.edge_index(bottom, k) for k in range(n)]
                 + [surf.edge_index(top, levels * n + k) for k in range(n)])
    if cap == "alternate":
        for k in range(1, n, 2):
            letters[cap_edges[k]] = "V"
            letters[cap_edges[n + k]] = "V"
    out = surf.with_edge_data(assignment=letters)
    out.metadata.update({
        "generator": "tower", "n": n, "levels": levels, "twist": twist, "height": height,
        "radius": radius, "cap_height": cap_height, "valleys": valleys, "cap": cap,
        "cap_edges": cap_edges,
        "developable_vertices": list(range(n, n * levels)),
        "side_vertices": list(range(n * (levels + 1))),
        "apex_vertices": [bottom, top],
        "diagonal_edges": sorted(surf.edge_index(u, v) for u, v in diag),
    })
    return out


def tower_side_vertices(surface):
    """The vertices of a :func:`tower` to be made developable (``metadata
    ["developable_vertices"]``: the intermediate rings, see :func:`tower`)."""
    try:
        return np.asarray(surface.metadata["developable_vertices"], dtype=np.int64)
    except KeyError:
        raise OrigamiError(f"surface {surface.name!r} was not made by tower(): "
                           "no metadata['developable_vertices']") from None


def tube(n=6, levels=2, twist=None, height=1.0, radius=1.0, name="tube"):
    """An open twisted triangulated tube (Kresling-like): the rings of :func:`tower` without
    caps, so two boundary loops (an annulus: one outer boundary and one hole).

    Diagonals (r,k)–(r+1,k+1) are V (reflex for ``twist > 0``); vertical and intermediate ring
    edges M; the two end rings are boundary (B). ``twist = 0`` is not allowed (the quads would
    be planar and the diagonals flat); use :func:`square_tube` for a prism of quads.
    """
    n = _check_int("n", n, 3)
    twist = math.pi / n if twist is None else float(twist)
    n, levels = _tower_geometry_check(n, levels, twist)
    height = _check_positive("height", height)
    radius = _check_positive("radius", radius)
    X = _ring_vertices(n, levels, twist, height, radius)
    tris, diag, vert, ring = _ring_triangles(n, levels)
    surf = Surface(X, tris, name=name)
    # an open tube has mean normal ~0: make the normals point outwards explicitly
    if _outward_score(surf) < 0:
        surf = Surface(X, [t[::-1] for t in tris], name=name)
    letters = np.where(surf.is_boundary_edge, "B", "M").astype("<U1")
    for u, v in diag:
        letters[surf.edge_index(u, v)] = "V"
    out = surf.with_edge_data(assignment=letters, fold_angle=_fold_degrees(surf))
    out.metadata.update({"generator": "tube", "n": n, "levels": levels, "twist": twist,
                         "height": height, "radius": radius,
                         "diagonal_edges": sorted(surf.edge_index(u, v) for u, v in diag)})
    return out


def _outward_score(surf):
    """Σ over panels of normal · radial direction (> 0 when normals point away from the z-axis)."""
    c = surf.panel_centroids.copy()
    c[:, 2] = 0.0
    return float(np.einsum("ij,ij->", surf.panel_normals, c))


def square_tube(side=1.0, length=1.0, name="square-tube"):
    """Four square panels joined by four parallel hinges: a square prism open at both ends
    (vertices at z = 0 and z = ``length``). Normals point outwards, the four hinges are
    convex (M, −90°), the end loops are boundary (B). The check case of method-notes §2:
    exactly one first-order (and finite) mode, square ↔ rhombus."""
    side = _check_positive("side", side)
    length = _check_positive("length", length)
    sq = np.array([[0, 0], [side, 0], [side, side], [0, side]], dtype=float)
    X = np.vstack([np.column_stack([sq, np.zeros(4)]), np.column_stack([sq, np.full(4, length)])])
    panels = [[k, (k + 1) % 4, 4 + (k + 1) % 4, 4 + k] for k in range(4)]
    surf = Surface(X, panels, name=name)
    c = surf.panel_centroids - np.array([side / 2, side / 2, 0.0])
    c[:, 2] = 0
    if float(np.einsum("ij,ij->", surf.panel_normals, c)) < 0:
        surf = Surface(X, [p[::-1] for p in panels], name=name)
    letters = _assign_from_geometry(surf)
    out = surf.with_edge_data(assignment=letters, fold_angle=_fold_degrees(surf))
    out.metadata.update({"generator": "square_tube", "side": side, "length": length})
    return out


# ------------------------------------------------------------------------ Miura-ori
def _miura_params(a, b, gamma, H):
    L = math.sqrt(a * a - H * H)
    S = a * b * math.cos(gamma) / L
    W = math.sqrt(b * b - S * S)
    return L, S, W


def miura_fold_angles(gamma, H, a=1.0, b=1.0):
    """Analytic |fold angles| (radians) of the Miura-ori of method-notes §4: (straight, zigzag).

    With L, S, W as in :func:`miura`, the panel normals are (∓HW, ±HS, LW); across a zigzag
    crease the x- and y-components flip, across a straight crease only the x-component:

        cos ρ_zigzag   = (L²W² − H²b²) / (L²W² + H²b²)
        cos ρ_straight = (L²W² + H²(W² − S²)) / (L²W² + H²b²)

    which satisfy tan(ρ_straight/2) = cos γ · tan(ρ_zigzag/2). ``gamma`` in radians,
    0 ≤ H < a·sin γ (H = a sin γ would be fully folded flat). The angles do not depend on b.
    """
    a = _check_positive("a", a)
    b = _check_positive("b", b)
    if not (0.0 < gamma < math.pi / 2):
        raise OrigamiError(f"miura_fold_angles: gamma must lie in (0, π/2) rad, got {gamma!r}")
    if not (0.0 <= H < a * math.sin(gamma)):
        raise OrigamiError(f"miura_fold_angles: H must lie in [0, a·sin γ) = "
                           f"[0, {a * math.sin(gamma):.6g}), got {H!r}")
    L, S, W = _miura_params(a, b, gamma, H)
    den = L * L * W * W + H * H * b * b
    cz = (L * L * W * W - H * H * b * b) / den
    cs = (L * L * W * W + H * H * (W * W - S * S)) / den
    return math.acos(max(-1.0, min(1.0, cs))), math.acos(max(-1.0, min(1.0, cz)))


def miura(nx=4, ny=4, a=1.0, b=1.0, gamma=math.radians(60.0), H=0.0, name="miura"):
    """Miura-ori of ``nx × ny`` congruent parallelogram panels (method-notes §4).

    x(i, j) = (i·L + (j mod 2)·S, j·W, (i mod 2)·H), L = √(a² − H²), S = a b cos γ / L,
    W = √(b² − S²), i = 0..nx, j = 0..ny; panels (i,j),(i+1,j),(i+1,j+1),(i,j+1); vertex
    (i, j) has index ``j·(nx+1) + i``. ``H = 0`` is the flat crease pattern, ``0 < H <
    a sin γ`` a rigidly folded state with the same edge lengths and sector angles.

    *Straight* creases are the edges (i,j)–(i+1,j) (straight lines in the crease pattern),
    *zigzag* creases the edges (i,j)–(i,j+1). M/V are derived from the folded geometry:
    the signs of :attr:`Surface.fold_angles` of the state with the given ``H`` (or, for
    ``H = 0``, of a reference state with ``H = a sin γ / 2``, the same branch). Each zigzag
    line is one letter, alternating between lines; straight lines alternate segment by
    segment. ``fold_angle`` holds the current fold angles in degrees (0 when flat).
    ``gamma`` in radians, in (0, π/2).

    ``metadata`` holds ``straight_edges``, ``zigzag_edges`` and the parameters.
    """
    nx = _check_int("nx", nx, 1)
    ny = _check_int("ny", ny, 1)
    miura_fold_angles(gamma, H, a, b)  # validates a, b, gamma, H

    def build(Hh):
        L, S, W = _miura_params(a, b, gamma, Hh)
        i, j = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1))
        i, j = i.ravel(), j.ravel()
        X = np.column_stack([i * L + (j % 2) * S, j * W, (i % 2) * Hh])
        return X

    def vid(i, j):
        return j * (nx + 1) + i
    panels = [[vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)]
              for j in range(ny) for i in range(nx)]
    H_ref = H if H > 0 else 0.5 * a * math.sin(gamma)
    ref = Surface(build(H_ref), panels, name=name)
    letters = _assign_from_geometry(ref)
    surf = ref if H > 0 else Surface(build(0.0), panels, name=name)
    if not np.array_equal(surf.edges, ref.edges):  # pragma: no cover
        raise OrigamiError("miura: edge order differs between flat and folded states")
    straight = sorted(surf.edge_index(vid(i, j), vid(i + 1, j))
                      for j in range(ny + 1) for i in range(nx))
    zigzag = sorted(surf.edge_index(vid(i, j), vid(i, j + 1))
                    for j in range(ny) for i in range(nx + 1))
    out = surf.with_edge_data(assignment=letters, fold_angle=_fold_degrees(surf))
    out.metadata.update({"generator": "miura", "nx": nx, "ny": ny, "a": a, "b": b,
                         "gamma": gamma, "H": H, "straight_edges": straight,
                         "zigzag_edges": zigzag})
    return out


# ------------------------------------------ developable + flat-foldable quad patterns
def _kawasaki_direction(v, right, left, down):
    """Unit direction from ``v`` towards its fourth neighbour ``up`` so that the degree-4
    vertex with CCW neighbours (right, up, left, down) satisfies Kawasaki, θ1 + θ3 = π with
    θ1 = ∠(right → up), θ3 = ∠(left → down) (counter-clockwise angles)."""
    def ang(p):
        d = p - v
        return math.atan2(d[1], d[0])
    aR, aL, aD = ang(right), ang(left), ang(down)
    theta3 = (aD - aL) % (2 * math.pi)
    theta1 = math.pi - theta3
    span = (aL - aR) % (2 * math.pi)  # CCW room from right to left (through "up")
    if not (0.0 < theta1 < span):
        return None
    a = aR + theta1
    return np.array([math.cos(a), math.sin(a)])


def _ray_circle(p, d, centre, radius):
    """Smallest t > 0 with |p + t d − centre| = radius, or None."""
    q = p - centre
    bq = float(q @ d)
    c = float(q @ q) - radius * radius
    disc = bq * bq - c
    if disc < 0:
        return None
    s = math.sqrt(disc)
    for t in (-bq - s, -bq + s):
        if t > 1e-12:
            return t
    return None


def _propagate_rows(row0, row1, next_row_target, n_rows):
    """Grow a flat quad mesh row by row, imposing Kawasaki at every interior vertex.

    ``row0``, ``row1`` are (m, 2) arrays; for each interior vertex of row j ≥ 1 the Kawasaki
    direction gives a ray to row j+1, and ``next_row_target(j+1, point, direction, k)`` returns
    the distance along it. The two end vertices of a new row (boundary, no condition) move
    parallel to their neighbouring column's ray.
    """
    rows = [np.asarray(row0, float), np.asarray(row1, float)]
    m = len(row0)
    for j in range(1, n_rows - 1):
        prev, cur = rows[j - 1], rows[j]
        new = np.empty_like(cur)
        dirs = [None] * m
        for k in range(1, m - 1):
            d = _kawasaki_direction(cur[k], cur[k + 1], cur[k - 1], prev[k])
            if d is None:
                raise OrigamiError(f"pattern construction failed at row {j}, column {k}: "
                                   "Kawasaki direction leaves the sector (parameters too extreme)")
            dirs[k] = d
        # boundary columns (no Kawasaki condition): run parallel to the neighbouring column
        dirs[0], dirs[m - 1] = dirs[1], dirs[m - 2]
        for k in range(m):
            t = next_row_target(j + 1, cur[k], dirs[k], k)
            if t is None:
                raise OrigamiError(f"pattern construction failed at row {j + 1}, column {k}: "
                                   "the ray misses the target curve")
            new[k] = cur[k] + t * dirs[k]
        rows.append(new)
    return np.stack(rows)


def _quad_panels(nx, ny):
    def vid(i, j):
        return j * (nx + 1) + i
    return [[vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)]
            for j in range(ny) for i in range(nx)]


def _check_fan_ok(surface, label):
    """All sector angles in (0, π) and every interior angle sum 2π (no fold-over)."""
    sa = surface.sector_angles
    if (sa <= 1e-9).any() or (sa >= math.pi - 1e-9).any():
        h = int(np.flatnonzero((sa <= 1e-9) | (sa >= math.pi - 1e-9))[0])
        raise OrigamiError(f"{label}: degenerate corner at vertex {int(surface.halfedges[h, 0])}"
                           " (parameters too extreme)")
    iv = surface.interior_vertices
    bad = np.abs(surface.vertex_angle_sums[iv] - 2 * math.pi) > 1e-9
    if bad.any():
        raise OrigamiError(f"{label}: panels overlap at vertex {int(iv[bad][0])}")


def _mv_for_flat_pattern(surface):
    """M/V of a flat Miura-like quad pattern folding in mode B at every interior vertex.

    Columns (i const) are one letter each, alternating between columns (M for even i). At an
    interior vertex with CCW creases right, up, left, down and sectors α = ∠(right, up),
    β = ∠(up, left), mode B of method-notes §4 (ρ_down = ρ_up, ρ_left = −ρ_right,
    tan(ρ_up/2) = sin((α+β)/2)/sin((α−β)/2) · tan(ρ_right/2)) gives the right crease the
    column's letter when α > β and the opposite one when α < β; the left crease gets the
    other letter (Maekawa 3–1). Boundary edges B. Raises if two vertices disagree about a
    row segment (the pattern is then not Miura-like).
    """
    nx, ny = surface.metadata["nx"], surface.metadata["ny"]
    X = surface.vertices[:, :2]
    letters = np.where(surface.is_boundary_edge, "B", "U").astype("<U1")
    flip = {"M": "V", "V": "M"}

    def vid(i, j):
        return j * (nx + 1) + i
    col = ["M" if i % 2 == 0 else "V" for i in range(nx + 1)]
    for j in range(ny):
        for i in range(nx + 1):
            e = surface.edge_index(vid(i, j), vid(i, j + 1))
            if letters[e] != "B":
                letters[e] = col[i]

    def ang(v, w):
        d = X[w] - X[v]
        return math.atan2(d[1], d[0])
    for j in range(1, ny):
        for i in range(1, nx):
            v = vid(i, j)
            aR, aU, aL = ang(v, vid(i + 1, j)), ang(v, vid(i, j + 1)), ang(v, vid(i - 1, j))
            alpha = (aU - aR) % (2 * math.pi)
            beta = (aL - aU) % (2 * math.pi)
            right = col[i] if alpha > beta else flip[col[i]]
            for e, want in ((surface.edge_index(v, vid(i + 1, j)), right),
                            (surface.edge_index(vid(i - 1, j), v), flip[right])):
                if letters[e] == "U":
                    letters[e] = want
                elif letters[e] != want:
                    raise OrigamiError(
                        f"vertex {v} (column {i}, row {j}): the mode-B assignment of row edge "
                        f"{tuple(surface.edges[e])} disagrees with its neighbour's")
    return letters


def generalized_miura(nx=6, ny=4, widths=None, heights=None, angles=None, name="generalized-miura"):
    """A flat generalized Miura crease pattern with a different zigzag angle per column.

    Rows j = 0..ny are straight horizontal lines y = Y_j (``heights`` gives the row spacings);
    column i is a zigzag x = X_i + cot(θ_i)·z_j with z_j = Σ_{k<j} (−1)^k (Y_{k+1} − Y_k), i.e.
    every segment of column i makes the angle θ_i (``angles``, radians) with the rows and the
    segments alternate direction. At an interior vertex the straight row continues and the
    column is mirrored about it, so the sector angles are θ, π−θ, π−θ, θ (CCW from the right):
    developable (flat) and Kawasaki (θ1 + θ3 = π) hold exactly, for any angles. Panels are
    trapezoids with two horizontal sides. Vertex (i, j) has index j·(nx+1) + i.

    Defaults: widths 1, heights 1, angles varying linearly from 55° to 75° across the columns.
    Assignment: mode B of method-notes §4 at every vertex (each column one letter,
    alternating between columns; rows alternate along their length; Maekawa 3–1), see
    :func:`_mv_for_flat_pattern`. ``fold_angle`` NaN (flat pattern).
    """
    nx = _check_int("nx", nx, 1)
    ny = _check_int("ny", ny, 1)
    widths = np.ones(nx) if widths is None else np.asarray(widths, float)
    heights = np.ones(ny) if heights is None else np.asarray(heights, float)
    if angles is None:
        angles = np.radians(np.linspace(55.0, 75.0, nx + 1))
    angles = np.asarray(angles, float)
    if widths.shape != (nx,) or heights.shape != (ny,) or angles.shape != (nx + 1,):
        raise OrigamiError(f"generalized_miura: need {nx} widths, {ny} heights and "
                           f"{nx + 1} angles, got {widths.shape}, {heights.shape}, {angles.shape}")
    if (widths <= 0).any() or (heights <= 0).any():
        raise OrigamiError("generalized_miura: widths and heights must be positive")
    if ((angles <= 0) | (angles >= math.pi)).any():
        raise OrigamiError("generalized_miura: angles must lie in (0, π)")
    Y = np.concatenate([[0.0], np.cumsum(heights)])
    z = np.concatenate([[0.0], np.cumsum(heights * (-1.0) ** np.arange(ny))])
    Xc = np.concatenate([[0.0], np.cumsum(widths)])
    cot = 1.0 / np.tan(angles)
    P = np.array([[Xc[i] + cot[i] * z[j], Y[j]] for j in range(ny + 1) for i in range(nx + 1)])
    surf = Surface(P, _quad_panels(nx, ny), name=name)
    surf.metadata.update({"generator": "generalized_miura", "nx": nx, "ny": ny,
                          "angles": angles.tolist(), "widths": widths.tolist(),
                          "heights": heights.tolist()})
    _check_fan_ok(surf, "generalized_miura")
    out = surf.with_edge_data(assignment=_mv_for_flat_pattern(surf))
    return out


def curved_pattern(nx=10, ny=6, radius=8.0, spacing=0.8, arc=1.0, offset=0.4,
                   drift=0.3, name="curved"):
    """A discretised curved-folding crease pattern (paper Fig. 8a): a flat quad mesh whose
    rows approximate non-concentric circular arcs (the curved creases) and whose columns
    zigzag between them, developable and flat-foldable (Kawasaki) at every interior vertex
    *exactly* (to rounding) by construction, yet generically not rigid-foldable — the
    "invalid pattern" that Eq. (10) repairs.

    Construction: row 0 lies on the circle of ``radius`` about the origin at nx+1 equally
    spaced angles spanning ``arc`` radians; row 1 on the circle of radius − spacing at the same
    angles shifted by ``offset``/radius (the zigzag); every further interior vertex's
    fourth crease direction is fixed by Kawasaki (θ1 + θ3 = π) and its length by intersecting
    that ray with the next row's circle (radius − j·spacing), whose centre drifts by
    ``drift``·j·spacing along +x (so the arcs are not concentric). The end columns (boundary)
    run parallel to their neighbours. Vertex (i, j) has index j·(nx+1) + i.

    Assignment: Miura-like, mode B at every vertex (see :func:`_mv_for_flat_pattern`).
    """
    nx = _check_int("nx", nx, 2)
    ny = _check_int("ny", ny, 1)
    radius = _check_positive("radius", radius)
    spacing = _check_positive("spacing", spacing)
    if radius - ny * spacing <= 0:
        raise OrigamiError(f"curved_pattern: radius {radius} too small for {ny} rows of "
                           f"spacing {spacing}")
    phis = math.pi / 2 + np.linspace(-arc / 2, arc / 2, nx + 1)
    row0 = radius * np.column_stack([np.cos(phis), np.sin(phis)])
    r1 = radius - spacing
    c1 = np.array([drift * spacing, 0.0])
    p1 = phis + offset / radius
    row1 = c1 + r1 * np.column_stack([np.cos(p1), np.sin(p1)])

    def target(j, p, d, k):
        centre = np.array([drift * spacing * j, 0.0])
        return _ray_circle(p, d, centre, radius - j * spacing)

    # (i, j) grows towards −x and −y: a half-turn of the (right, up) frame, so the CCW order
    # (right, up, left, down) used by the Kawasaki step is preserved.
    rows = np.stack([row0, row1]) if ny == 1 else _propagate_rows(row0, row1, target, ny + 1)
    P = rows.reshape(-1, 2)
    surf = Surface(P, _quad_panels(nx, ny), name=name)
    surf.metadata.update({"generator": "curved_pattern", "nx": nx, "ny": ny, "radius": radius,
                          "spacing": spacing, "arc": arc, "offset": offset, "drift": drift})
    _check_fan_ok(surf, "curved_pattern")
    return surf.with_edge_data(assignment=_mv_for_flat_pattern(surf))


def eggbox(nx=4, ny=4, a=1.0, b=1.0, hx=0.4, hy=0.4, name="eggbox"):
    """The folded eggbox quad mesh: x(i, j) = (i·a, j·b, (i mod 2)·hx + (j mod 2)·hy).

    A translational surface, so every panel is a planar parallelogram; at every interior
    vertex opposite sector angles are *equal* (θ1 = θ3, θ2 = θ4) — the "bi-directionally
    flat-foldable" eggbox of method-notes §4 (not developable: Σθ ≠ 2π). Assignment
    from the geometry.
    """
    nx = _check_int("nx", nx, 1)
    ny = _check_int("ny", ny, 1)
    i, j = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1))
    i, j = i.ravel(), j.ravel()
    X = np.column_stack([i * a, j * b, (i % 2) * hx + (j % 2) * hy])
    surf = Surface(X, _quad_panels(nx, ny), name=name)
    out = surf.with_edge_data(assignment=_assign_from_geometry(surf),
                              fold_angle=_fold_degrees(surf))
    out.metadata.update({"generator": "eggbox", "nx": nx, "ny": ny})
    return out


# ------------------------------------------------------------------ small test meshes
def triangulated_disk(rings=2, jitter=0.15, height=0.0, seed=0, name="triangulated-disk"):
    """A small random-ish triangulated disk: a centre vertex and ``rings`` hexagonal rings
    (6·r points on ring r), jittered in the plane with a seeded RNG and Delaunay-triangulated.

    ``height`` lifts the points onto the saddle z = height·(x² − y²)/R (R the disk radius);
    0 gives a flat disk. Assignment from the geometry's fold signs (``U`` for flat creases).
    With E > 3·V_in this is the paper's "3V < E" case (step 1 alone reaches U = 0).
    """
    from scipy.spatial import Delaunay
    rings = _check_int("rings", rings, 1)
    rng = np.random.default_rng(seed)
    pts = [np.zeros(2)]
    for r in range(1, rings + 1):
        m = 6 * r
        ang = 2 * math.pi * (np.arange(m) + 0.5 * (r % 2)) / m
        ring = r * np.column_stack([np.cos(ang), np.sin(ang)])
        if r < rings:  # keep the outer ring convex-ish and regular
            ring = ring + jitter * rng.uniform(-1, 1, ring.shape)
        pts.extend(ring)
    P = np.array(pts)
    tri = Delaunay(P)
    simplices = tri.simplices
    # drop slivers on the outer boundary
    A = P[simplices]
    e1, e2 = A[:, 1] - A[:, 0], A[:, 2] - A[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    simplices = simplices[area > 1e-3]
    R = float(rings)
    Z = height * (P[:, 0] ** 2 - P[:, 1] ** 2) / R
    X = np.column_stack([P, Z])
    surf = Surface(X, simplices.tolist(), name=name)
    out = surf.with_edge_data(assignment=_assign_from_geometry(surf),
                              fold_angle=_fold_degrees(surf))
    out.metadata.update({"generator": "triangulated_disk", "rings": rings, "seed": seed,
                         "jitter": jitter, "height": height})
    return out


def quad_grid(nx=3, ny=3, a=1.0, b=1.0, jitter=0.0, bend=0.0, seed=0, name="quad-grid"):
    """A grid of ``nx × ny`` quads. Flat with rectangular panels by default.

    ``jitter`` moves interior vertices in the plane (seeded RNG, × min(a, b)): a generic flat
    quad grid, still planar panels, which cannot fold (method-notes §3). ``bend`` (radians)
    folds every interior column crease x = i·a by that angle, bending the grid around
    a polygonal cylinder (panels stay planar rectangles); ``jitter`` and ``bend`` exclude each
    other. Assignment from the geometry (``U`` for flat creases).
    """
    nx = _check_int("nx", nx, 1)
    ny = _check_int("ny", ny, 1)
    a = _check_positive("a", a)
    b = _check_positive("b", b)
    if jitter and bend:
        raise OrigamiError("quad_grid: jitter and bend cannot be combined (panels would warp)")
    i, j = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1))
    i, j = i.ravel(), j.ravel()
    if bend:
        # polyline in the xz-plane turning by `bend` at each interior column
        xs, zs, ang = [0.0], [0.0], 0.0
        for _ in range(nx):
            xs.append(xs[-1] + a * math.cos(ang))
            zs.append(zs[-1] + a * math.sin(ang))
            ang += bend
        X = np.column_stack([np.asarray(xs)[i], j * b, np.asarray(zs)[i]])
    else:
        X = np.column_stack([i * a, j * b, np.zeros(len(i))])
        if jitter:
            rng = np.random.default_rng(seed)
            inner = (i > 0) & (i < nx) & (j > 0) & (j < ny)
            X[inner, :2] += jitter * min(a, b) * rng.uniform(-1, 1, (int(inner.sum()), 2))
    surf = Surface(X, _quad_panels(nx, ny), name=name)
    out = surf.with_edge_data(assignment=_assign_from_geometry(surf),
                              fold_angle=_fold_degrees(surf))
    out.metadata.update({"generator": "quad_grid", "nx": nx, "ny": ny, "jitter": jitter,
                         "bend": bend})
    return out


# --------------------------------------------------------------------- registry
EXAMPLES = {
    "snub-dodecahedron": lambda: snub_dodecahedron(),
    "snub-dodecahedron-convex": lambda: snub_dodecahedron(flip=None,
                                                          name="snub-dodecahedron-convex"),
    "tower": lambda: tower(),
    "tube": lambda: tube(),
    "square-tube": lambda: square_tube(),
    "miura": lambda: miura(4, 4, H=0.0),
    "miura-folded": lambda: miura(4, 4, H=0.5, name="miura-folded"),
    "generalized-miura": lambda: generalized_miura(),
    "curved": lambda: curved_pattern(),
    "eggbox": lambda: eggbox(),
    "triangulated-disk": lambda: triangulated_disk(height=0.15),
    "quad-grid": lambda: quad_grid(),
}


def example_names():
    """Sorted names accepted by :func:`make_example`."""
    return sorted(EXAMPLES)


def make_example(name):
    """Build the example surface called ``name`` (see :data:`EXAMPLES`)."""
    try:
        factory = EXAMPLES[name]
    except (KeyError, TypeError):
        raise OrigamiError(f"unknown example {name!r}; valid names: "
                           f"{', '.join(example_names())}") from None
    return factory()
