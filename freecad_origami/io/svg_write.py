"""Write crease patterns and nets as Origami Simulator SVG.

Palette (``docs/formats.md`` §3.1): ``#ff0000`` mountain, ``#0000ff`` valley, ``#000000``
boundary — and every outline, including a net's cut copies and glue-tab outlines (Origami
Simulator reads a green outline as slits and splits the sheet) —, ``#00ff00`` cuts inside
the sheet, ``#ffff00`` facet/flat (F and J), ``#ff00ff`` undriven hinge (U). A mountain or
valley line carries its target fold angle as ``opacity = |angle| / 180`` (1 when the angle
is unknown), so Origami Simulator folds it to ``±opacity · 180°``; other lines have
opacity 1.

Coordinates: one SVG user unit is ``scale`` model units; **y is flipped** (an SVG point is
(x, −y)) because SVG's y axis points down, so a reader that flips back
(:func:`freecad_origami.io.svg.read_svg` maps (x, y) to (x, −y)) gets the pattern exactly,
unmirrored. The ``viewBox`` frames the drawing with a margin; coordinates are rounded to a
binary grid of 2^-26 (1.5e-8) of the drawing's extent (so that a reader's line intersections
are exact: Origami Simulator split collinear creases that meet at a vertex otherwise) and
written with 17 significant digits (the grid's values exactly). The file is written
atomically.

Physical size: one SVG user unit is ``user_unit`` = 0.01 mm by default and the root element
carries ``width``/``height`` in millimetres (``unit="mm"``), so with the default ``scale=1``
one model unit (the project's model unit is the millimetre) is 1 mm in a browser, Inkscape
or on paper, and a coordinate written to 17 digits loses nothing. Origami Simulator ignores
the root size: it merges vertices closer than 3 *user units* — with 1 unit = 1 mm that
swallowed real vertices of a 200 mm net; with 0.01 mm it takes vertices 0.03 mm apart.
Readers that do not apply the root size (:func:`freecad_origami.io.svg.read_svg`) get the
coordinates in user units, 100 × the model's.
"""
from __future__ import annotations

import math
import os
from xml.sax.saxutils import escape

import numpy as np

from .atomic import atomic_write_text
from ..errors import ParameterError
from .. import tolerances as tol

from ..fabrication.unfold import as_drawing

__all__ = ["write_crease_svg", "PALETTE"]

#: Origami Simulator stroke colours by drawing kind
PALETTE = {"M": "#ff0000", "V": "#0000ff", "B": "#000000", "C": "#00ff00", "T": "#00ff00",
           "F": "#ffff00", "J": "#ffff00", "U": "#ff00ff"}

#: drawing order: boundary and cuts under the creases
_ORDER = {"B": 0, "C": 1, "T": 1, "F": 2, "J": 2, "U": 3, "V": 4, "M": 5}


def _num(x):
    x = float(x)
    if x == 0:
        return "0"
    return format(x, ".17g")


def _on_exact_grid(S):
    """The points ``S`` rounded to a binary grid of 2^-SVG_EXACT_GRID_BITS of their extent,
    on which a reader's cross products of coordinate differences are exact (see
    :data:`~freecad_origami.tolerances.SVG_EXACT_GRID_BITS`): collinear creases through a
    vertex then meet only at their shared end in Origami Simulator's line intersections."""
    if not len(S):
        return S
    extent = float(np.ptp(S.reshape(-1, 2), axis=0).max())
    if not extent > 0:
        return S
    k = tol.SVG_EXACT_GRID_BITS - math.frexp(extent)[1]     # extent < 2**frexp(extent)[1]
    return np.ldexp(np.round(np.ldexp(S, k)), -k)


#: SVG length units accepted for ``width``/``height``
_UNITS = ("mm", "cm", "in", "pt", "pc", "px", "Q")


def write_crease_svg(pattern, path, *, stroke_width=None, scale=1.0, margin=None, unit="mm",
                     title=None, user_unit=0.01):
    """Write ``pattern`` (CreasePattern2D, Net, LineDrawing or a developable Surface) as an
    Origami Simulator SVG.

    Parameters
    ----------
    stroke_width : float, optional
        In SVG user units; default 0.2 % of the drawing's diagonal.
    scale : float
        Output length (``unit``) per model unit.
    user_unit : float
        The size of one SVG user unit in ``unit`` (default 0.01: coordinates are written in
        hundredths of a millimetre).
    margin : float, optional
        Space around the drawing in the viewBox (default 2 % of the diagonal).
    unit : str or None
        Unit of the root ``width``/``height`` (default ``"mm"``): they equal the viewBox
        width and height times ``user_unit``. One of ``mm, cm, in, pt, pc, px, Q``;
        ``None`` or ``""`` omits them (viewBox only).
    title : str, optional
        A ``<title>`` element.

    Returns
    -------
    dict
        ``path`` and ``counts`` (lines per kind).
    """
    if unit and unit not in _UNITS:
        raise ParameterError(f"write_crease_svg: unit must be one of {', '.join(_UNITS)} or None, "
                         f"got {unit!r}")
    dr = as_drawing(pattern)
    if not scale > 0:
        raise ParameterError(f"write_crease_svg: scale must be positive, got {scale}")
    if not user_unit > 0:
        raise ParameterError(f"write_crease_svg: user_unit must be positive, got {user_unit}")
    S = dr.segments * (float(scale) / float(user_unit))
    S = S.copy()
    S[:, :, 1] *= -1.0  # SVG y points down
    S = _on_exact_grid(S)
    if len(S):
        lo = S.reshape(-1, 2).min(axis=0)
        hi = S.reshape(-1, 2).max(axis=0)
    else:
        lo = np.zeros(2)
        hi = np.ones(2)
    diag = float(np.linalg.norm(hi - lo)) or 1.0
    if stroke_width is None:
        stroke_width = 0.002 * diag
    if margin is None:
        margin = 0.02 * diag
    x0, y0 = lo - margin
    w, h = hi - lo + 2 * margin
    size = ""
    if unit:
        size = f' width="{_num(w * user_unit)}{unit}" height="{_num(h * user_unit)}{unit}"'
    lines = []
    counts = {}
    order = sorted(range(len(S)), key=lambda i: _ORDER.get(dr.kinds[i], 2))
    tiny = tol.ROUNDOFF_REL * diag
    on_outline = np.asarray(dr.on_outline, dtype=bool)
    for i in order:
        k = str(dr.kinds[i])
        (ax, ay), (bx, by) = S[i]
        if math.hypot(bx - ax, by - ay) <= tiny:
            continue
        if k in ("C", "T") and on_outline[i]:
            k = "B"     # an outline is the sheet's boundary for Origami Simulator
        colour = PALETTE.get(k, PALETTE["F"])
        op = ""
        if k in ("M", "V"):
            a = dr.fold_angle[i]
            o = 1.0 if not np.isfinite(a) else min(1.0, abs(float(a)) / 180.0)
            op = f' opacity="{_num(o)}"'
        lines.append(f'    <line x1="{_num(ax)}" y1="{_num(ay)}" x2="{_num(bx)}" y2="{_num(by)}" '
                     f'stroke="{colour}"{op}/>')
        counts[k] = counts.get(k, 0) + 1
    head = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1"{size} '
        f'viewBox="{_num(x0)} {_num(y0)} {_num(w)} {_num(h)}">',
    ]
    if title:
        head.append(f"  <title>{escape(str(title))}</title>")
    head.append(f'  <g fill="none" stroke-width="{_num(stroke_width)}" '
                f'stroke-linecap="round">')
    text = "\n".join(head + lines + ["  </g>", "</svg>", ""])
    atomic_write_text(path, text)
    return {"path": os.fspath(path), "counts": counts}


