"""A cheap test for crossing panels along a folding motion (the simulator's
``check_collisions``, the FOLD checker's frames): fan triangles of the panels, candidate pairs
from a k-d tree of their centres, and a vectorised segment–triangle piercing test. Moved out
of :mod:`freecad_origami.core.folding`, which re-exports :func:`panels_interpenetrate`."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .. import tolerances as tol

__all__ = ["panels_interpenetrate"]


def _panel_triangles(surface):
    tris, owner = [], []
    for f, p in enumerate(surface.panels):
        for i in range(1, len(p) - 1):
            tris.append((p[0], p[i], p[i + 1]))
            owner.append(f)
    return np.array(tris, dtype=np.int64), np.array(owner, dtype=np.int64)


def panels_interpenetrate(surface, X, rel=tol.TOUCH_REL):
    """A cheap check for panels crossing: returns a pair of panel indices whose (fan)
    triangles intersect properly (an edge of one strictly pierces the other), or None.
    Panels sharing an edge are skipped (they meet at their hinge); touching within ``rel``
    times the scale is not crossing. Convex panels assumed (fan triangulation)."""
    from scipy.spatial import cKDTree
    X = np.asarray(X, float)
    T, owner = _panel_triangles(surface)
    if len(T) < 2:
        return None
    P = X[T]                       # (n, 3, 3)
    c = P.mean(axis=1)
    rad = np.max(np.linalg.norm(P - c[:, None, :], axis=2), axis=1)
    tree = cKDTree(c)
    pairs = tree.query_pairs(2.0 * float(rad.max()), output_type="ndarray")
    if len(pairs) == 0:
        return None
    i, j = pairs[:, 0], pairs[:, 1]
    keep = owner[i] != owner[j]
    keep &= np.linalg.norm(c[i] - c[j], axis=1) <= rad[i] + rad[j]
    # panels sharing an edge (two vertices) meet at a hinge and cannot cross properly;
    # panels sharing only a vertex are tested (contact at the vertex is not a strict crossing)
    F = surface.n_panels
    hp = surface.halfedge_panel
    inc = sp.csr_matrix((np.ones(len(hp)), (hp, surface.halfedges[:, 0])),
                        shape=(F, surface.n_vertices))
    adj = (inc @ inc.T).tocsr()
    share = np.asarray(adj[owner[i], owner[j]]).ravel() >= 2
    keep &= ~share
    eps = rel * surface.scale
    idx = np.flatnonzero(keep)
    if len(idx) == 0:
        return None
    A, B = P[i[idx]], P[j[idx]]
    hit = np.zeros(len(idx), dtype=bool)
    for k in range(3):
        hit |= _seg_tri(A[:, k], A[:, (k + 1) % 3], B, eps)
        hit |= _seg_tri(B[:, k], B[:, (k + 1) % 3], A, eps)
    if hit.any():
        n = idx[int(np.flatnonzero(hit)[0])]
        return int(owner[i[n]]), int(owner[j[n]])
    return None


def _seg_tri(a, b, T, eps):
    """Vectorised: does segment a_k b_k pierce triangle T_k properly? a, b: (n, 3),
    T: (n, 3, 3). The ends must lie strictly (beyond eps) on opposite sides of the plane and
    the piercing point strictly inside: touching is not crossing."""
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    nn = np.linalg.norm(n, axis=1)
    good = nn > 0
    n = n / np.where(good, nn, 1.0)[:, None]
    da = np.einsum("ij,ij->i", a - T[:, 0], n)
    db = np.einsum("ij,ij->i", b - T[:, 0], n)
    straddle = ((da > eps) & (db < -eps)) | ((da < -eps) & (db > eps))
    denom = np.where(straddle, da - db, 1.0)
    sgm = np.where(straddle, da / denom, 0.0)
    q = a + sgm[:, None] * (b - a)
    inside = good & straddle
    for k in range(3):
        e = T[:, (k + 1) % 3] - T[:, k]
        inside &= np.einsum("ij,ij->i", np.cross(e, q - T[:, k]), n) >= eps
    return inside
