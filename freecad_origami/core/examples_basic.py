"""Small built-in example surfaces that need no solver (used by the workbench's
"New example" command and by the tests).

Miura-ori layout
----------------
Vertex ``(i, j)`` (row ``i = 0..ny``, column ``j = 0..nx``) of the crease pattern sits at
``(j·a_x, i·b + (j mod 2)·h)``: the *columns* are straight lines, the *rows* are zigzags, and
every panel is the same parallelogram with sides ``a = hypot(a_x, h)`` and ``b`` and the acute
angle ``angle`` between them.

Assignment (flat-foldable, Maekawa M − V = ±2 and Big-Little-Big at every interior vertex):
each zigzag row is one letter along its length, alternating from row to row (odd rows are
mountains); the straight columns alternate segment by segment: the segment between rows ``i``
and ``i+1`` of an odd column takes the letter of row ``i``, of an even column that of row ``i+1``.

``fold`` in [0, 1) gives a rigidly folded state of the same pattern (0 = flat): the columns
tilt out of the plane by ``fold · φ_max`` while every panel stays a congruent planar
parallelogram, so all edge lengths and sector angles equal the flat pattern's. Seen from +z,
odd rows become ridges, which matches their mountain letter (valley positive, FOLD convention).
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import InvalidSurfaceError
from .surface import Surface


def miura_ori(nx=4, ny=4, a=1.0, b=1.0, angle=60.0, fold=0.0, name="Miura-ori"):
    """A Miura-ori crease pattern of ``nx × ny`` parallelogram panels.

    Parameters
    ----------
    nx, ny : int
        Number of panels along x (across the columns) and along y (across the zigzag rows).
    a : float
        Length of a zigzag (row) segment.
    b : float
        Length of a straight (column) segment.
    angle : float
        Acute angle of the parallelograms in degrees, in (0, 90).
    fold : float
        0 for the flat crease pattern, up to (but excluding) 1 for a rigidly folded state.

    Returns
    -------
    Surface
        With ``assignment`` (B on the boundary, M/V inside) and ``fold_angle``
        (flat-folded targets: −180° for M, +180° for V, NaN on the boundary).
    """
    nx, ny = int(nx), int(ny)
    if nx < 1 or ny < 1:
        raise InvalidSurfaceError(f"miura_ori: need at least 1 × 1 panels, got {nx} × {ny}")
    if not (0.0 < angle < 90.0):
        raise InvalidSurfaceError(f"miura_ori: angle must be in (0, 90) degrees, got {angle}")
    if not (a > 0 and b > 0):
        raise InvalidSurfaceError(f"miura_ori: lengths must be positive, got a={a}, b={b}")
    if not (0.0 <= fold < 1.0):
        raise InvalidSurfaceError(f"miura_ori: fold must be in [0, 1), got {fold}")
    g = math.radians(angle)
    # flat pattern: row segment (a_x, ±h) makes the angle g with the column direction (0, 1)
    ax, h = a * math.sin(g), a * math.cos(g)
    # folded: columns tilt by phi in the y-z plane; y-offset V and x-step S keep |row| = a
    # and the sector angle (V·L = h·b keeps the dot product of row and column vectors)
    phi_max = math.acos(min(1.0, h / a))
    phi = fold * phi_max
    L, H = b * math.cos(phi), b * math.sin(phi)
    V = h * b / L
    S = math.sqrt(max(a * a - V * V, 0.0))
    if fold == 0.0:
        S, V = ax, h
    i, j = np.meshgrid(np.arange(ny + 1), np.arange(nx + 1), indexing="ij")
    X = np.column_stack([
        (j * S).ravel(),
        (i * L + (j % 2) * V).ravel(),
        ((i % 2) * H).ravel(),
    ]).astype(float)

    def vid(r, c):
        return r * (nx + 1) + c

    panels = [[vid(r, c), vid(r, c + 1), vid(r + 1, c + 1), vid(r + 1, c)]
              for r in range(ny) for c in range(nx)]
    letters, angles = {}, {}

    def row_letter(r):
        return "M" if r % 2 == 1 else "V"

    for r in range(1, ny):  # interior zigzag rows
        for c in range(nx):
            letters[(vid(r, c), vid(r, c + 1))] = row_letter(r)
    for c in range(1, nx):  # interior straight columns
        for r in range(ny):
            letters[(vid(r, c), vid(r + 1, c))] = row_letter(r if c % 2 == 1 else r + 1)
    for key, letter in letters.items():
        angles[key] = -180.0 if letter == "M" else 180.0
    # boundary edges default to "B", with unknown (NaN) target angle
    return Surface(X, panels, assignment=letters, fold_angle=angles, name=name,
                   metadata={"generator": "miura_ori",
                             "parameters": {"nx": nx, "ny": ny, "a": a, "b": b,
                                            "angle": angle, "fold": fold}})
