"""A single-stroke vector font for engraving labels: each character is a few polylines, so
a laser follows them as paths (no outlines to fill, no font on the cutter's computer).

Glyphs are drawn on a 4 × 6 grid (x 0..4, y 0..6, baseline at y = 0, cap height 6), one
case only (lower-case letters are drawn as capitals). The font has the digits, the 26
letters and the symbols ``- + / ( ) : . , _ # = × → ? '``; any other character is drawn
as ``?``. A space advances without strokes.

:func:`text_strokes` lays a line of text out as a label is boxed in :mod:`.labels`: a
line of ``n`` characters of box height h is ``n · CHAR_WIDTH · h`` wide, its cap height
``CAP_RATIO · h`` centred in the box, and every stroke point lies inside that box, so a
label whose box is inside its panel has every stroke inside the panel.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["GLYPHS", "CHAR_WIDTH", "CAP_RATIO", "text_strokes", "glyph", "stroke_length"]

#: width of one character in text (box) heights; the box estimate of :mod:`.labels`
CHAR_WIDTH = 0.75
#: cap height of the engraved characters relative to the label box height
CAP_RATIO = 0.7
#: the glyph grid: width and cap height in grid units
GRID_W, GRID_H = 4.0, 6.0

# strokes "x,y x,y …" separated by "|", on the 4 × 6 grid
_SRC = {
    "0": "1,0 3,0 4,1 4,5 3,6 1,6 0,5 0,1 1,0|0.5,0.8 3.5,5.2",
    "1": "1,5 2,6 2,0|1,0 3,0",
    "2": "0,5 1,6 3,6 4,5 4,4 0,0 4,0",
    "3": "0,6 4,6 2,3.5 3,3.5 4,2.5 4,1 3,0 1,0 0,1",
    "4": "3,0 3,6 0,2 4,2",
    "5": "4,6 0,6 0,3.5 3,3.5 4,2.5 4,1 3,0 0,0",
    "6": "4,6 1,6 0,5 0,1 1,0 3,0 4,1 4,2.5 3,3.5 0,3.5",
    "7": "0,6 4,6 1.5,0",
    "8": "1,3.5 0,4.5 0,5 1,6 3,6 4,5 4,4.5 3,3.5 1,3.5 0,2.5 0,1 1,0 3,0 4,1 4,2.5 3,3.5",
    "9": "0,0 3,0 4,1 4,5 3,6 1,6 0,5 0,3.5 1,2.5 4,2.5",
    "A": "0,0 0,4 2,6 4,4 4,0|0,3 4,3",
    "B": "0,0 0,6 3,6 4,5 4,4 3,3 0,3|3,3 4,2 4,1 3,0 0,0",
    "C": "4,1 3,0 1,0 0,1 0,5 1,6 3,6 4,5",
    "D": "0,0 0,6 2.5,6 4,4.5 4,1.5 2.5,0 0,0",
    "E": "4,0 0,0 0,6 4,6|0,3 3,3",
    "F": "0,0 0,6 4,6|0,3 3,3",
    "G": "4,5 3,6 1,6 0,5 0,1 1,0 3,0 4,1 4,3 2,3",
    "H": "0,0 0,6|4,0 4,6|0,3 4,3",
    "I": "1,0 3,0|2,0 2,6|1,6 3,6",
    "J": "0,1 1,0 2.5,0 3.5,1 3.5,6|1.5,6 4,6",
    "K": "0,0 0,6|4,6 0,2|1.3,3.3 4,0",
    "L": "0,6 0,0 4,0",
    "M": "0,0 0,6 2,3 4,6 4,0",
    "N": "0,0 0,6 4,0 4,6",
    "O": "1,0 3,0 4,1 4,5 3,6 1,6 0,5 0,1 1,0",
    "P": "0,0 0,6 3,6 4,5 4,3.5 3,2.5 0,2.5",
    "Q": "1,0 3,0 4,1 4,5 3,6 1,6 0,5 0,1 1,0|2.5,1.5 4,0",
    "R": "0,0 0,6 3,6 4,5 4,4 3,3 0,3|2,3 4,0",
    "S": "0,1 1,0 3,0 4,1 4,2 3,3 1,3 0,4 0,5 1,6 3,6 4,5",
    "T": "0,6 4,6|2,6 2,0",
    "U": "0,6 0,1 1,0 3,0 4,1 4,6",
    "V": "0,6 2,0 4,6",
    "W": "0,6 1,0 2,4 3,0 4,6",
    "X": "0,0 4,6|0,6 4,0",
    "Y": "0,6 2,3 4,6|2,3 2,0",
    "Z": "0,6 4,6 0,0 4,0",
    "-": "1,3 3,3",
    "+": "0.5,3 3.5,3|2,1.5 2,4.5",
    "/": "0.5,0 3.5,6",
    "(": "2.5,6 1.5,5 1.5,1 2.5,0",
    ")": "1.5,6 2.5,5 2.5,1 1.5,0",
    ":": "2,1 2,1.7|2,4 2,4.7",
    ".": "2,0 2,0.7",
    ",": "2.2,1 1.6,0",
    "_": "0,0 4,0",
    "#": "1.2,0 1.7,6|2.3,0 2.8,6|0,2 4,2|0,4 4,4",
    "=": "0.5,2 3.5,2|0.5,4 3.5,4",
    "×": "0.7,1.5 3.3,4.5|0.7,4.5 3.3,1.5",
    "→": "0,3 4,3|2.5,4.5 4,3 2.5,1.5",
    "?": "0,5 1,6 3,6 4,5 4,4 2,2.5 2,1.5|2,0.7 2,0",
    "'": "2,6 2,4.5",
    " ": "",
}


def _parse(src):
    return [np.array([[float(v) for v in p.split(",")] for p in s.split()], float)
            for s in src.split("|") if s.strip()]


#: character → list of (k, 2) polylines on the 4 × 6 grid
GLYPHS = {c: _parse(s) for c, s in _SRC.items()}


def glyph(ch):
    """The strokes of one character (capitals for lower case, ``?`` when not in the font)."""
    g = GLYPHS.get(ch)
    if g is None:
        g = GLYPHS.get(ch.upper(), GLYPHS["?"])
    return g


#: an underline runs this far (box heights) below the box's centre: under the glyphs
#: (their foot at −CAP_RATIO/2) and above the box's foot (at −1/2)
UNDERLINE_AT = 0.425


def text_strokes(text, position, height, angle_deg, underline=False):
    """The polylines ((k, 2) arrays, mm) engraving ``text`` in a label box of ``height``
    mm centred at ``position``, reading along ``angle_deg`` degrees (see the module
    notes); with ``underline`` a line under the glyphs, inside the box too."""
    text = str(text)
    n = max(len(text), 1)
    cap = CAP_RATIO * height
    u = cap / GRID_H                                 # mm per grid unit
    adv = CHAR_WIDTH * height                        # advance per character
    gap = adv - GRID_W * u                           # white space per character
    x0 = -0.5 * n * adv + 0.5 * gap                  # the first glyph's left side
    y0 = -0.5 * cap
    a = math.radians(angle_deg)
    c, s = math.cos(a), math.sin(a)
    R = np.array([[c, s], [-s, c]])
    pos = np.asarray(position, float)
    out = []
    for i, ch in enumerate(text):
        for S in glyph(ch):
            Q = np.column_stack([x0 + i * adv + S[:, 0] * u, y0 + S[:, 1] * u])
            out.append(Q @ R + pos)
    if underline:
        x1 = x0 + (len(text) - 1) * adv + GRID_W * u
        out.append(np.array([[x0, -UNDERLINE_AT * height], [x1, -UNDERLINE_AT * height]])
                   @ R + pos)
    return out


def stroke_length(text, height, underline=False):
    """Total engraved path length (mm) of ``text`` at label box ``height``."""
    u = CAP_RATIO * height / GRID_H
    n = len(str(text))
    line = ((n - 1) * CHAR_WIDTH * height + GRID_W * u) if (underline and n) else 0.0
    return float(sum(np.hypot(*np.diff(S, axis=0).T).sum() for ch in str(text)
                     for S in glyph(ch))) * u + line
