"""Measures shared by several core test modules (not a test module itself).

``congruence_error``: the pattern claims' measure of a rigid motion, used by the pattern,
resch, multi-DOF analysis and fitting tests alike. ``panel_dihedrals``: fold angles measured
from the panels' own normals (the folding and CLI tests' check of a flat end state)."""
import itertools

import numpy as np


def congruence_error(reference, frames):
    """Largest relative change of a distance between two vertices of one panel of
    ``reference`` (a Surface) over the vertex arrays ``frames``."""
    X0 = reference.vertices
    worst = 0.0
    for p in reference.panels:
        pairs = np.array(list(itertools.combinations(p, 2)))
        d0 = np.linalg.norm(X0[pairs[:, 0]] - X0[pairs[:, 1]], axis=1)
        for X in frames:
            d = np.linalg.norm(X[pairs[:, 0]] - X[pairs[:, 1]], axis=1)
            worst = max(worst, float(np.abs(d - d0).max() / d0.max()))
    return worst


def panel_dihedrals(surf, X):
    """|fold angle| (radians) of every foldline of ``surf`` at vertices X from its two panels'
    Newell normals: independent of the folding model (whose fold angles use the hinge's
    wing vertices)."""
    X = np.asarray(X, float)
    n = []
    for p in surf.panels:
        P = X[list(p)]
        v = np.cross(P, np.roll(P, -1, axis=0)).sum(axis=0)
        n.append(v / np.linalg.norm(v))
    n = np.array(n)
    f, g = surf.foldline_panels.T
    return np.arctan2(np.linalg.norm(np.cross(n[f], n[g]), axis=1),
                      np.einsum("ij,ij->i", n[f], n[g]))
