"""Measures shared by several core test modules (not a test module itself).

``congruence_error``: the pattern claims' measure of a rigid motion, used by the pattern,
resch, multi-DOF analysis and fitting tests alike."""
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
