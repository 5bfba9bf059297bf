"""Labels engraved on the parts: each panel's id in its middle and, along each side that is
a hinge or a cut to glue, the id of the panel that joins it there.

A label is a line of text of height h centred at a point and turned by an angle; its box is
``CHAR_WIDTH · h`` per character by h, and it is engraved as the single-stroke paths of
:mod:`.stroke_font` (:meth:`Label.strokes`), which lie inside that box. The panel label is centred on the panel's centroid (or
the middle of its widest horizontal chord when the centroid falls outside); a side label
reads along its side, its foot towards it, at ``pad`` inside. Each label starts at the
material's label height and shrinks (×0.8 per try) until its box lies inside the panel,
away from the other labels of the panel; one that would be smaller than ``MIN_HEIGHT`` is
left out and reported.

A label that reads as another id when the part lies upside down (6 and 9, 16 and 91, 68
and 89, …: every digit one of 0 1 6 8 9 and the half-turned text different) is underlined
(:func:`rotation_ambiguous`), so the maker knows which way up it reads.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .nesting import point_in_polygon, polygon_area, polygon_inside, transform
from .stroke_font import CHAR_WIDTH, stroke_length, text_strokes

__all__ = ["Label", "label_box", "panel_labels", "rotation_ambiguous", "CHAR_WIDTH",
           "MIN_HEIGHT"]

#: smallest label height written (mm); below it a laser engraving is unreadable
MIN_HEIGHT = 0.7
#: each retry shrinks the label by this factor
_SHRINK = 0.8
#: the middle label is at most this fraction of the panel's width across its longest side
_WIDTH_RATIO = 0.25
#: side labels are this fraction of the panel label's height
_SIDE_RATIO = 0.75


#: digits after a half turn (0, 1 and 8 look the same, 6 and 9 swap)
_HALF_TURN = {"0": "0", "1": "1", "8": "8", "6": "9", "9": "6"}


def rotation_ambiguous(text):
    """True if ``text`` turned by half a turn reads as a different string of digits."""
    text = str(text)
    if not text or any(ch not in _HALF_TURN for ch in text):
        return False
    return "".join(_HALF_TURN[ch] for ch in reversed(text)) != text


@dataclass
class Label:
    """Engraved text: ``text`` of ``height`` mm centred at ``position``, reading along
    ``angle`` degrees; ``kind`` "panel" or "side" (then ``neighbour`` is the panel id it
    names); ``part``/``panel`` it belongs to; ``box`` its (4, 2) corners."""
    text: str
    position: np.ndarray
    height: float
    angle: float
    kind: str
    panel: int
    neighbour: int = -1
    part: int = -1
    box: np.ndarray = None

    def strokes(self):
        """The engraved polylines ((k, 2) arrays, mm, sheet coordinates), inside ``box``."""
        return text_strokes(self.text, self.position, self.height, self.angle,
                            underline=self.underlined)

    @property
    def underlined(self):
        """Underlined: the text reads as another id upside down (6 / 9)."""
        return rotation_ambiguous(self.text)

    @property
    def stroke_length(self):
        return stroke_length(self.text, self.height, underline=self.underlined)


def _upright(angle):
    """The same line direction, turned so the text is not upside down: (−90°, 90°]."""
    a = (float(angle) + 180.0) % 360.0 - 180.0
    if a > 90.0:
        a -= 180.0
    elif a <= -90.0:
        a += 180.0
    return a


def label_box(text, position, height, angle_deg):
    w = CHAR_WIDTH * height * max(len(text), 1)
    B = np.array([[-w / 2, -height / 2], [w / 2, -height / 2], [w / 2, height / 2],
                  [-w / 2, height / 2]])
    return transform(B, math.radians(angle_deg), position)


def _boxes_apart(A, B):
    from ..nets import polygons_overlap
    return not polygons_overlap(A, B, 0.0)


def _centre(P):
    A = 0.0
    c = np.zeros(2)
    for i in range(len(P)):
        p, q = P[i], P[(i + 1) % len(P)]
        cr = p[0] * q[1] - q[0] * p[1]
        A += cr
        c += (p + q) * cr
    if abs(A) > 0:
        c = c / (3.0 * A)
        if point_in_polygon(c, P):
            return c
    y = 0.5 * (P[:, 1].min() + P[:, 1].max())
    xs = []
    for i in range(len(P)):
        p, q = P[i], P[(i + 1) % len(P)]
        if (p[1] > y) != (q[1] > y):
            xs.append(p[0] + (q[0] - p[0]) * (y - p[1]) / (q[1] - p[1]))
    xs.sort()
    best = max(((xs[k + 1] - xs[k], k) for k in range(0, len(xs) - 1, 2)), default=(0, 0))
    k = best[1]
    return np.array([0.5 * (xs[k] + xs[k + 1]), y]) if xs else P.mean(axis=0)


def _fit(text, pos_fn, angle, h0, P, others, spots=(0.5,)):
    h = h0
    while h >= MIN_HEIGHT:
        for t in spots:
            pos = pos_fn(h, t)
            B = label_box(text, pos, h, angle)
            if polygon_inside(B, P) and all(_boxes_apart(B, o) for o in others):
                return pos, h, B
        h *= _SHRINK
    return None


#: where along a side (fractions of its length) a side label is tried
_SPOTS = (0.5, 0.4, 0.6, 0.3, 0.7, 0.2, 0.8)


def panel_labels(P, panel, neighbours, height, *, pad=None, part=-1):
    """Labels of one panel ``P`` ((k, 2) counter-clockwise, mm, as placed on its sheet):
    its id, and ``neighbours[i]`` (a panel id or −1 for none) along side i (corner i →
    i+1). Returns ``(labels, missed)`` — missed: the texts that did not fit."""
    P = np.asarray(P, float)
    labels, missed, boxes = [], [], []
    c = _centre(P)
    # along the panel's longest side (slivers read along their length), no taller than a
    # fraction of the panel's width across that side (2·area / its length)
    E = np.roll(P, -1, axis=0) - P
    Ls = np.hypot(E[:, 0], E[:, 1])
    j = int(np.argmax(Ls))
    ang0 = _upright(math.degrees(math.atan2(E[j, 1], E[j, 0])))
    hs = _SIDE_RATIO * height
    height = min(height, _WIDTH_RATIO * 2.0 * abs(polygon_area(P)) / Ls[j])
    r = _fit(str(panel), lambda h, t: c, ang0, height, P, [])
    if r is None:
        missed.append(str(panel))
    else:
        pos, h, B = r
        labels.append(Label(str(panel), pos, h, ang0, "panel", panel, part=part, box=B))
        boxes.append(B)
    for i, g in enumerate(neighbours):
        if g is None or g < 0:
            continue
        a, b = P[i], P[(i + 1) % len(P)]
        e = b - a
        L = math.hypot(*e)
        if L <= 0:
            continue
        t = e / L
        n = np.array([-t[1], t[0]])
        ang = _upright(math.degrees(math.atan2(t[1], t[0])))
        gap = pad if pad is not None else 0.0

        def pos_fn(h, t, a=a, e=e, n=n, gap=gap):
            return a + t * e + n * (gap + 0.5 * h + 0.35 * h)
        r = _fit(str(g), pos_fn, ang, hs, P, boxes, _SPOTS)
        if r is None:
            missed.append(f"{panel}→{g}")
            continue
        pos, h, B = r
        labels.append(Label(str(g), pos, h, ang, "side", panel, neighbour=int(g), part=part,
                            box=B))
        boxes.append(B)
    return labels, missed
