"""Read Origami Simulator crease-pattern SVG files into a :class:`Surface`.

The Origami Simulator palette (``docs/formats.md`` §3.1): the stroke colour of each
line gives its FOLD assignment::

    #ff0000 M mountain   #0000ff V valley    #000000 B boundary
    #00ff00 C cut        #ffff00 F facet     #ff00ff U undriven hinge

and the target fold angle is ``±opacity·180°`` with opacity = ``opacity`` (of the
element and all its ancestor groups, multiplied) × ``stroke-opacity`` (inherited):
valley +, mountain −; facet lines get 0°, boundary, cut and undriven lines NaN.

What is read
------------
* Elements ``line``, ``polyline``, ``polygon``, ``rect`` (corner radii ignored) and
  ``path``: ``M L H V Z`` in absolute and relative forms. Curves (``C S Q T A``)
  are replaced by their chord by default (crease lines are straight; a curved
  crease cannot be a hinge between planar panels); ``curve_segments=n`` flattens
  Bézier curves into ``n`` pieces instead (elliptical arcs are always chords).
* Nested ``<g>`` (and nested ``<svg>``, as a translation by its x, y) with
  ``transform`` lists of ``matrix translate scale rotate skewX skewY``, composed
  as SVG does (the element's own transform first, then its parents').
* Colours as a ``stroke`` attribute or in ``style=""`` (style wins), as
  ``#rgb``, ``#rrggbb``, ``rgb(r, g, b)`` (numbers or percentages) or CSS colour
  names (``red blue black green lime yellow magenta fuchsia`` name palette entries
  directly; ``currentColor`` takes the inherited ``color``; paint servers ``url(#…)``
  are ignored with a warning). Other colours are matched to the nearest palette
  colour; colours farther than ``colour_tol`` (a fraction of the RGB cube
  diagonal) from every palette entry, or about equally near two of them, are
  ignored with a warning; strokes ``none`` (or no stroke) are skipped.
* Content of ``<defs>``, ``<symbol>``, ``<clipPath>``, ``<mask>``, ``<pattern>``,
  ``<marker>``, ``<metadata>``, non-SVG namespaces (Inkscape's ``namedview``), and
  elements with ``display:none`` / ``visibility:hidden`` are skipped. ``<use>``,
  ``<circle>``, ``<ellipse>`` and ``<text>`` are ignored.

Coordinates
-----------
SVG user units of the root element (its viewBox is not applied), **y flipped**:
an SVG point (x, y) becomes (x, −y, 0), so the pattern reads as drawn (SVG's y
axis points down; without the flip the pattern would be mirrored and every panel
clockwise). No scaling to mm is applied (``metadata["svg:unit"] = "user"``).

Building the surface
--------------------
All lines are split at crossings and T-junctions and near-duplicate vertices are
merged (:func:`freecad_origami.core.planar.arrange_segments` with a tolerance
``merge_tol_rel`` × the drawing's bounding-box diagonal, default
:data:`SVG_MERGE_REL` = 1e-4: Illustrator/Inkscape files round to 1e-3 units and
real files have gaps of ~2e-5 × their size where lines should meet, e.g.
``huffmanWaterbomb.svg``), then the bounded faces
of the planar graph become panels (:func:`~freecad_origami.core.planar.planar_faces`).
Where lines of different colours overlap, the assignment is chosen by priority
M, V > C > U > F > B. Boundary and cut lines separate the sheet: faces connected
through fold lines (M, V, F, U) form pieces, and the largest piece (by area) is
kept; other pieces (cut-out holes, scraps outside the outline) are dropped with a
warning. Edges of the kept piece with one panel are ``B`` (or ``C`` if drawn as
cuts), whatever their drawn colour; an edge drawn ``B`` that ends up between two
panels (a black slit ending inside the sheet) becomes ``U``; an edge drawn ``C``
between two panels keeps ``C`` (a Surface cannot open a slit). Dangling lines
bound no panel and are dropped (counted in ``metadata["svg:dropped_edges"]``), with one
warning that names the first and how far its free end is from the nearest vertex.

Limitations: a hole (or any closed outline) not connected by any line to the
rest of the pattern lies inside a panel that would cover it; this raises
:class:`FileFormatError` (draw a flat ``F`` line connecting it).
"""
from __future__ import annotations

import math
import os
import re
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..errors import FileFormatError, OrigamiWarning, InvalidSurfaceError
from .. import tolerances
from ..core.planar import arrange_segments, planar_faces, signed_area
from ..core.surface import Surface
from .atomic import check_input_file
from .sniff import head_of, mismatch

try:  # defusedxml protects against entity-expansion attacks; optional
    from defusedxml import ElementTree as _SafeET  # type: ignore
except Exception:  # pragma: no cover - depends on the environment
    _SafeET = None

__all__ = ["read_svg", "read_svg_segments", "parse_colour", "classify_colour",
           "parse_transform", "parse_path", "PALETTE", "SVG_MERGE_REL"]

#: Origami Simulator palette: assignment letter → RGB
PALETTE = {
    "M": (255, 0, 0),
    "V": (0, 0, 255),
    "B": (0, 0, 0),
    "C": (0, 255, 0),
    "F": (255, 255, 0),
    "U": (255, 0, 255),
}
#: overlapping lines: lower number wins
_PRIORITY = {"M": 0, "V": 0, "C": 1, "U": 2, "F": 3, "B": 4}

#: default merge tolerance for SVG drawings, relative to the bounding-box diagonal (the
#: reason, drawing programs' rounding, is beside the value in freecad_origami.tolerances)
SVG_MERGE_REL = max(tolerances.MERGE_REL, tolerances.SVG_MERGE_REL)

_SVG_NS = "http://www.w3.org/2000/svg"
_SKIP_TAGS = {"defs", "symbol", "clipPath", "mask", "pattern", "marker", "metadata", "title",
              "desc", "style", "script", "linearGradient", "radialGradient", "filter",
              "foreignObject"}
_IGNORED_TAGS = {"use", "circle", "ellipse", "text", "image", "switch"}

#: CSS colour names (the common ones; all CSS basic colours plus a few extended)
_NAMED = {
    "black": (0, 0, 0), "white": (255, 255, 255), "red": (255, 0, 0), "lime": (0, 255, 0),
    "green": (0, 128, 0), "blue": (0, 0, 255), "yellow": (255, 255, 0),
    "magenta": (255, 0, 255), "fuchsia": (255, 0, 255), "cyan": (0, 255, 255),
    "aqua": (0, 255, 255), "gray": (128, 128, 128), "grey": (128, 128, 128),
    "silver": (192, 192, 192), "maroon": (128, 0, 0), "navy": (0, 0, 128),
    "olive": (128, 128, 0), "purple": (128, 0, 128), "teal": (0, 128, 128),
    "orange": (255, 165, 0), "darkred": (139, 0, 0), "darkblue": (0, 0, 139),
    "darkgreen": (0, 100, 0), "limegreen": (50, 205, 50), "gold": (255, 215, 0),
    "violet": (238, 130, 238), "darkgray": (169, 169, 169), "darkgrey": (169, 169, 169),
}

#: colour names that mean a palette entry whatever their CSS value (CSS "green" is
#: #008000, halfway between black and lime, but a user writing it means a cut line)
_NAME_LETTER = {"red": "M", "blue": "V", "black": "B", "green": "C", "lime": "C",
                "yellow": "F", "magenta": "U", "fuchsia": "U"}

_UNITS = {"": 1.0, "px": 1.0, "pt": 96 / 72, "pc": 16.0, "mm": 96 / 25.4, "cm": 96 / 2.54,
          "in": 96.0}


# ------------------------------------------------------------------- colours
def parse_colour(text):
    """An SVG/CSS colour as an (r, g, b) tuple of floats in 0..255.

    Returns None for ``none`` / ``transparent``; raises ValueError when the text is
    not a colour. ``currentColor`` and paint servers (``url(#…)``) are not colours
    here (ValueError).
    """
    if text is None:
        return None
    s = text.strip().lower()
    if s in ("none", "transparent", ""):
        return None
    if s.startswith("#"):
        h = s[1:]
        if re.fullmatch(r"[0-9a-f]{3}", h):
            return tuple(float(int(c * 2, 16)) for c in h)
        if re.fullmatch(r"[0-9a-f]{6}", h):
            return tuple(float(int(h[i:i + 2], 16)) for i in (0, 2, 4))
        raise ValueError(f"bad hex colour {text!r}")
    m = re.fullmatch(r"rgba?\(\s*([^)]*)\)", s)
    if m:
        parts = [p for p in re.split(r"[\s,/]+", m.group(1)) if p]
        if len(parts) not in (3, 4):
            raise ValueError(f"bad rgb() colour {text!r}")
        out = []
        for p in parts[:3]:
            if p.endswith("%"):
                v = float(p[:-1]) * 255.0 / 100.0
            else:
                v = float(p)
            out.append(min(max(v, 0.0), 255.0))
        return tuple(out)
    if s in _NAMED:
        return tuple(float(c) for c in _NAMED[s])
    raise ValueError(f"unknown colour {text!r}")


def classify_colour(rgb, tol=0.3):
    """Nearest palette letter for an RGB colour, or None when it is farther than
    ``tol`` × 441.7 (the RGB cube diagonal) from every palette colour or ambiguous
    (two palette colours about equally near)."""
    if rgb is None:
        return None
    c = np.asarray(rgb, dtype=float)
    letters = list(PALETTE)
    d = np.array([np.linalg.norm(c - np.asarray(PALETTE[k], dtype=float)) for k in letters])
    order = np.argsort(d, kind="stable")
    best, second = d[order[0]], d[order[1]]
    if best > tol * math.sqrt(3) * 255:
        return None
    if best > 1e-9 and second - best < 0.05 * 255:
        return None  # e.g. orange: halfway between red and yellow
    return letters[order[0]]


# ---------------------------------------------------------------- transforms
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def parse_transform(text):
    """An SVG ``transform`` attribute as a 3 × 3 affine matrix (column vectors).

    A list ``t1 t2 …`` means ``T = T1 · T2 · …`` (the rightmost acts first).
    Raises ValueError on malformed input.
    """
    M = np.eye(3)
    if text is None:
        return M
    s = text.strip()
    pos = 0
    pat = re.compile(r"\s*,?\s*(matrix|translate|scale|rotate|skewX|skewY)\s*\(([^)]*)\)\s*")
    while pos < len(s):
        m = pat.match(s, pos)
        if not m:
            raise ValueError(f"bad transform {text!r} near {s[pos:pos + 20]!r}")
        name, args = m.group(1), [float(a) for a in re.findall(_NUM, m.group(2))]
        rest = re.sub(_NUM, "", m.group(2)).replace(",", "").strip()
        if rest:
            raise ValueError(f"bad transform arguments {m.group(2)!r} in {text!r}")
        T = np.eye(3)
        n = len(args)
        if name == "matrix":
            if n != 6:
                raise ValueError(f"matrix() needs 6 numbers in {text!r}")
            a, b, c, d, e, f = args
            T = np.array([[a, c, e], [b, d, f], [0, 0, 1.0]])
        elif name == "translate":
            if n not in (1, 2):
                raise ValueError(f"translate() needs 1 or 2 numbers in {text!r}")
            T[0, 2] = args[0]
            T[1, 2] = args[1] if n == 2 else 0.0
        elif name == "scale":
            if n not in (1, 2):
                raise ValueError(f"scale() needs 1 or 2 numbers in {text!r}")
            T[0, 0] = args[0]
            T[1, 1] = args[1] if n == 2 else args[0]
        elif name == "rotate":
            if n not in (1, 3):
                raise ValueError(f"rotate() needs 1 or 3 numbers in {text!r}")
            a = math.radians(args[0])
            R = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0],
                          [0, 0, 1.0]])
            if n == 3:
                cx, cy = args[1], args[2]
                Tp = np.array([[1, 0, cx], [0, 1, cy], [0, 0, 1.0]])
                Tm = np.array([[1, 0, -cx], [0, 1, -cy], [0, 0, 1.0]])
                R = Tp @ R @ Tm
            T = R
        elif name == "skewX":
            if n != 1:
                raise ValueError(f"skewX() needs 1 number in {text!r}")
            T[0, 1] = math.tan(math.radians(args[0]))
        elif name == "skewY":
            if n != 1:
                raise ValueError(f"skewY() needs 1 number in {text!r}")
            T[1, 0] = math.tan(math.radians(args[0]))
        M = M @ T
        pos = m.end()
    return M


# --------------------------------------------------------------------- paths
class _Scanner:
    """Reads numbers, flags and command letters from path data."""

    _num = re.compile(r"[\s,]*(" + _NUM + r")")
    _cmd = re.compile(r"[\s,]*([MmLlHhVvZzCcSsQqTtAa])")
    _flag = re.compile(r"[\s,]*([01])")

    def __init__(self, s):
        self.s = s
        self.pos = 0

    def at_end(self):
        return self.s[self.pos:].strip(" \t\r\n,") == ""

    def command(self):
        m = self._cmd.match(self.s, self.pos)
        if not m:
            return None
        self.pos = m.end()
        return m.group(1)

    def has_number(self):
        return self._num.match(self.s, self.pos) is not None

    def number(self):
        m = self._num.match(self.s, self.pos)
        if not m:
            raise ValueError(f"number expected at character {self.pos}: "
                             f"{self.s[self.pos:self.pos + 20]!r}")
        self.pos = m.end()
        return float(m.group(1))

    def flag(self):
        m = self._flag.match(self.s, self.pos)
        if not m:
            raise ValueError(f"arc flag (0 or 1) expected at character {self.pos}")
        self.pos = m.end()
        return int(m.group(1))


def _bezier(points, n):
    """n-piece polyline through a Bézier curve given by its control points (excluding start)."""
    P = np.asarray(points, dtype=float)
    t = np.linspace(0, 1, n + 1)[1:]
    deg = len(P) - 1
    out = np.zeros((len(t), 2))
    for i in range(deg + 1):
        out += math.comb(deg, i) * (t ** i * (1 - t) ** (deg - i))[:, None] * P[i]
    return [tuple(p) for p in out]


def parse_path(d, curve_segments=1):
    """Path data → list of polylines (each a list of (x, y) points, untransformed).

    ``M L H V Z`` and their relative forms exactly; Bézier curves ``C S Q T`` as
    ``curve_segments`` straight pieces (1 = the chord), arcs ``A`` as their chord.
    Raises ValueError on malformed data.
    """
    sc = _Scanner(d or "")
    polys = []
    cur = None          # current polyline
    x = y = 0.0
    sx = sy = 0.0       # subpath start
    last_ctrl = None    # (command class, control point) for S / T reflection
    cmd = None
    while not sc.at_end():
        c = sc.command()
        if c is None:
            if cmd is None:
                raise ValueError(f"path data must start with a command: {d[:20]!r}")
            if cmd in "Zz":
                raise ValueError(f"number after Z at character {sc.pos}")
            c = cmd  # implicit repetition
            if c == "M":
                c = "L"
            elif c == "m":
                c = "l"
        if cmd is None and c not in "Mm":
            raise ValueError(f"path data must start with M or m, not {c!r}")
        cmd = c
        rel = c.islower()
        C = c.upper()
        ox, oy = (x, y) if rel else (0.0, 0.0)
        if C == "Z":
            if cur is not None and len(cur) >= 1:
                if (x, y) != (sx, sy):
                    cur.append((sx, sy))
                polys.append(cur)
            cur = None
            x, y = sx, sy
            last_ctrl = None
            continue
        if C == "M":
            px, py = sc.number() + ox, sc.number() + oy
            if cur is not None and len(cur) > 1:
                polys.append(cur)
            cur = [(px, py)]
            x, y = sx, sy = px, py
            last_ctrl = None
            continue
        if cur is None:  # drawing after Z without M starts at the subpath start
            cur = [(x, y)]
        if C == "L":
            x, y = sc.number() + ox, sc.number() + oy
            cur.append((x, y))
            last_ctrl = None
        elif C == "H":
            x = sc.number() + (ox if rel else 0.0)
            cur.append((x, y))
            last_ctrl = None
        elif C == "V":
            y = sc.number() + (oy if rel else 0.0)
            cur.append((x, y))
            last_ctrl = None
        elif C in "CS":
            if C == "C":
                c1 = (sc.number() + ox, sc.number() + oy)
            else:
                c1 = (2 * x - last_ctrl[1][0], 2 * y - last_ctrl[1][1]) \
                    if last_ctrl and last_ctrl[0] == "C" else (x, y)
            c2 = (sc.number() + ox, sc.number() + oy)
            e = (sc.number() + ox, sc.number() + oy)
            if curve_segments > 1:
                cur.extend(_bezier([(x, y), c1, c2, e], curve_segments))
            else:
                cur.append(e)
            last_ctrl = ("C", c2)
            x, y = e
        elif C in "QT":
            if C == "Q":
                c1 = (sc.number() + ox, sc.number() + oy)
            else:
                c1 = (2 * x - last_ctrl[1][0], 2 * y - last_ctrl[1][1]) \
                    if last_ctrl and last_ctrl[0] == "Q" else (x, y)
            e = (sc.number() + ox, sc.number() + oy)
            if curve_segments > 1:
                cur.extend(_bezier([(x, y), c1, e], curve_segments))
            else:
                cur.append(e)
            last_ctrl = ("Q", c1)
            x, y = e
        elif C == "A":
            sc.number()
            sc.number()
            sc.number()
            sc.flag()
            sc.flag()
            x, y = sc.number() + ox, sc.number() + oy
            cur.append((x, y))
            last_ctrl = None
    if cur is not None and len(cur) > 1:
        polys.append(cur)
    return polys


# ------------------------------------------------------------------ the walk
def _local(tag):
    if tag.startswith("{"):
        ns, _, name = tag[1:].partition("}")
        return ns, name
    return "", tag


_PROPS = ("stroke", "stroke-opacity", "opacity", "display", "visibility", "color")


def _style(el):
    """Presentation attributes overridden by the style attribute."""
    props = {}
    for k in _PROPS:
        if k in el.attrib:
            props[k] = el.attrib[k].strip()
    st = el.attrib.get("style")
    if st:
        for decl in st.split(";"):
            if ":" in decl:
                k, _, v = decl.partition(":")
                k = k.strip().lower()
                if k in _PROPS:
                    props[k] = v.replace("!important", "").strip()
    return props


def _length(el, name, where, default=None):
    v = el.attrib.get(name)
    if v is None:
        if default is None:
            raise FileFormatError(f"{where}: attribute {name!r} is missing")
        return default
    m = re.fullmatch(r"\s*(" + _NUM + r")\s*([a-z]*)\s*", v)
    if not m or m.group(2) not in _UNITS:
        raise FileFormatError(f"{where}: attribute {name}={v!r} is not a length")
    return float(m.group(1)) * _UNITS[m.group(2)]


def _points_attr(el, where):
    txt = el.attrib.get("points", "")
    nums = re.findall(_NUM, txt)
    if re.sub(_NUM, "", txt).replace(",", "").strip():
        raise FileFormatError(f"{where}: bad points={txt[:40]!r}")
    if len(nums) % 2:
        raise FileFormatError(f"{where}: points has an odd count of numbers ({len(nums)})")
    v = [float(a) for a in nums]
    return [(v[i], v[i + 1]) for i in range(0, len(v), 2)]


def _opacity(v, where):
    try:
        f = float(v.strip().rstrip("%")) / (100.0 if v.strip().endswith("%") else 1.0)
    except ValueError:
        raise FileFormatError(f"{where}: opacity {v!r} is not a number") from None
    return min(max(f, 0.0), 1.0)


def read_svg_segments(path, *, colour_tol=0.3, curve_segments=1):
    """The drawn segments of an Origami Simulator SVG, transformed, y **not** flipped.

    Returns ``(segments (K, 2, 2), letters (K,) str, opacity (K,), where (K,) str, info)``
    where ``where`` names the element each segment came from and ``info`` counts
    skipped / ignored elements.
    """
    name = os.fspath(path)
    check_input_file(path, name, missing_ok=True)
    try:
        parser = _SafeET if _SafeET is not None else ET
        tree = parser.parse(name)
    except ET.ParseError as exc:
        raise FileFormatError(f"{name}: not a well-formed XML file ({exc})"
                              f"{mismatch(head_of(name), 'SVG')}") from None
    except OSError as exc:
        raise FileFormatError(f"{name}: cannot be read ({exc})") from None
    except Exception as exc:  # defusedxml refusals etc.
        raise FileFormatError(f"{name}: cannot be parsed as XML ({exc})") from None
    root = tree.getroot()
    ns, tag = _local(root.tag)
    if tag != "svg":
        raise FileFormatError(f"{name}: the root element is <{tag}>, not <svg>")

    segs, letters, opac, wheres = [], [], [], []
    info = {"ignored_elements": 0, "unmatched_colour": 0, "no_stroke": 0, "hidden": 0}
    unmatched = {}

    def walk(el, M, inh, where):
        ns, tag = _local(el.tag)
        if ns not in ("", _SVG_NS):
            return
        if tag in _SKIP_TAGS:
            return
        st = _style(el)
        if st.get("display", "").lower() == "none":
            info["hidden"] += 1
            return
        eid = el.attrib.get("id")
        label = f"<{tag} id={eid!r}>" if eid else f"<{tag}> ({where})"
        try:
            T = parse_transform(el.attrib.get("transform"))
        except ValueError as exc:
            raise FileFormatError(f"{name}: {label}: {exc}") from None
        if tag == "svg" and el is not root:
            T = np.array([[1, 0, _length(el, "x", label, 0.0)],
                          [0, 1, _length(el, "y", label, 0.0)], [0, 0, 1.0]]) @ T
        M = M @ T
        state = dict(inh)
        if "color" in st:
            state["color"] = st["color"]
        if "stroke" in st:
            state["stroke"] = st["stroke"]
        if "stroke-opacity" in st:
            state["stroke-opacity"] = _opacity(st["stroke-opacity"], f"{name}: {label}")
        if "visibility" in st:
            state["visibility"] = st["visibility"].lower()
        if "opacity" in st:
            state["opacity"] = state.get("opacity", 1.0) * _opacity(st["opacity"],
                                                                    f"{name}: {label}")
        if tag in ("svg", "g", "a"):
            counts = {}
            kids = []
            for child in el:
                _, ctag = _local(child.tag) if isinstance(child.tag, str) else ("", "?")
                counts[ctag] = counts.get(ctag, 0) + 1
                kids.append((child, M, state, f"{where}/{ctag}[{counts[ctag]}]"))
            todo.extend(reversed(kids))     # document order, without recursion
            return
        if tag in _IGNORED_TAGS or tag not in ("line", "polyline", "polygon", "path", "rect"):
            info["ignored_elements"] += 1
            return
        if state.get("visibility") in ("hidden", "collapse"):
            info["hidden"] += 1
            return
        where_full = f"{name}: {label}"
        stroke = state.get("stroke")
        if stroke is not None and stroke.strip().lower() == "currentcolor":
            stroke = state.get("color", "black")
        if stroke is not None and stroke.strip().lower().startswith("url("):
            info["unmatched_colour"] += 1     # gradients / patterns: not a crease colour
            unmatched.setdefault(stroke, label)
            return
        try:
            rgb = parse_colour(stroke)
        except ValueError as exc:
            raise FileFormatError(f"{where_full}: {exc}") from None
        if rgb is None:
            info["no_stroke"] += 1
            return
        letter = _NAME_LETTER.get(stroke.strip().lower()) or classify_colour(rgb, colour_tol)
        if letter is None:
            info["unmatched_colour"] += 1
            unmatched.setdefault(stroke, label)
            return
        # geometry in local coordinates
        if tag == "line":
            polys = [[(_length(el, "x1", where_full, 0.0), _length(el, "y1", where_full, 0.0)),
                      (_length(el, "x2", where_full, 0.0), _length(el, "y2", where_full, 0.0))]]
        elif tag in ("polyline", "polygon"):
            pts = _points_attr(el, where_full)
            if tag == "polygon" and len(pts) > 2:
                pts = pts + [pts[0]]
            polys = [pts]
        elif tag == "rect":
            x0 = _length(el, "x", where_full, 0.0)
            y0 = _length(el, "y", where_full, 0.0)
            w = _length(el, "width", where_full)
            h = _length(el, "height", where_full)
            if w < 0 or h < 0:
                raise FileFormatError(f"{where_full}: negative width or height")
            polys = [[(x0, y0), (x0 + w, y0), (x0 + w, y0 + h), (x0, y0 + h), (x0, y0)]]
        else:
            try:
                polys = parse_path(el.attrib.get("d", ""), curve_segments)
            except ValueError as exc:
                raise FileFormatError(f"{where_full}: bad path data: {exc}") from None
        op = state.get("opacity", 1.0) * state.get("stroke-opacity", 1.0)
        for poly in polys:
            if len(poly) < 2:
                continue
            with np.errstate(over="ignore", invalid="ignore"):
                P = np.column_stack([np.asarray(poly, dtype=float), np.ones(len(poly))]) @ M.T
            P = P[:, :2]
            if not np.isfinite(P).all():
                raise FileFormatError(f"{where_full}: a coordinate is not finite after the "
                                      f"transforms (overflow or NaN)")
            for a, b in zip(P[:-1], P[1:]):
                segs.append((a, b))
                letters.append(letter)
                opac.append(op)
                wheres.append(label)

    todo = [(root, np.eye(3), {}, "svg")]
    while todo:
        walk(*todo.pop())
    for colour, label in unmatched.items():
        warnings.warn(f"{name}: stroke colour {colour!r} (first at {label}) matches no "
                      f"Origami Simulator colour; those lines are ignored",
                      OrigamiWarning, stacklevel=3)
    S = np.asarray(segs, dtype=float).reshape(-1, 2, 2)
    return S, np.asarray(letters, dtype="<U1"), np.asarray(opac, dtype=float), \
        np.asarray(wheres, dtype=object), info


_LETTER_WORD = {"M": "mountain", "V": "valley", "C": "cut", "U": "undriven", "F": "flat",
                "B": "boundary"}


def _warn_dangling(name, points, edges, face_edges, eletter, esrc, wheres):
    """One warning for the line pieces that bound no face at all (a crease ending short of
    the line it should meet, a stray stroke): they are left out of the surface, and a
    designer should hear which one, since Origami Simulator joins ends closer than 3 user
    units and would fold that crease."""
    in_face = np.zeros(len(edges), dtype=bool)
    if face_edges:
        in_face[np.concatenate(face_edges)] = True
    loose = np.flatnonzero(~in_face)
    if not len(loose):
        return
    deg = np.bincount(edges.ravel(), minlength=len(points))
    e = int(loose[0])
    a, b = points[edges[e]]
    ends = f"({a[0]:.6g}, {-a[1]:.6g}) to ({b[0]:.6g}, {-b[1]:.6g})"   # SVG's y points down
    hint = ""
    free = [v for v in edges[e] if deg[v] == 1]
    if free and len(points) > 2:
        p = points[free[0]]
        d = np.hypot(*(points - p).T)
        d[free[0]] = np.inf
        d[edges[e]] = np.inf
        k = int(np.argmin(d))
        hint = (f"; its end ({p[0]:.6g}, {-p[1]:.6g}) is {d[k]:.3g} user units from the "
                f"vertex ({points[k][0]:.6g}, {-points[k][1]:.6g})")
    warnings.warn(f"{name}: {len(loose)} line piece(s) bound no panel and are left out, e.g. "
                  f"the {_LETTER_WORD.get(str(eletter[e]), 'line')} line {wheres[esrc[e]]} "
                  f"from {ends}{hint}: if it is a crease, draw it to end on the line it "
                  f"should meet (Origami Simulator joins ends closer than 3 user units and "
                  f"folds it)",
                  OrigamiWarning, stacklevel=3)


def read_svg(path, *, merge_tol_rel=None, colour_tol=0.3, curve_segments=1, snap=False):
    """Read an Origami Simulator crease-pattern SVG into a flat :class:`Surface` (z = 0).

    Parameters
    ----------
    path : str or os.PathLike
    merge_tol_rel : float, optional
        Vertex merge distance relative to the drawing's bounding-box diagonal
        (default :data:`SVG_MERGE_REL`).
    colour_tol : float
        Largest distance from a palette colour, as a fraction of the RGB cube diagonal.
    curve_segments : int
        Pieces per Bézier curve (1 = chord).
    snap : bool
        Move the vertices that are nearly flat-foldable (Kawasaki error < 1e-3 rad) by the
        least amount that makes them exactly flat-foldable
        (:func:`freecad_origami.core.regularize.snap_flat_foldable`); drawings carry few
        digits. The report is kept in ``metadata["svg:snap"]``.

    Returns
    -------
    Surface
        Assignment and fold angle (degrees, valley +) per edge; metadata records the
        source (``svg:*`` keys: file, merge tolerance, segment counts, dropped edges
        and pieces, y flip).

    Raises
    ------
    FileFormatError
        Not XML / not SVG, malformed attributes (naming the element), no usable
        lines, or lines that bound no face.
    """
    name = os.fspath(path)
    S, letters, opac, wheres, info = read_svg_segments(
        path, colour_tol=colour_tol, curve_segments=curve_segments)
    if len(S) == 0:
        raise FileFormatError(
            f"{name}: no usable lines (line, polyline, polygon, path or rect with an Origami "
            f"Simulator stroke colour); {info['unmatched_colour']} elements had other "
            f"colours, {info['no_stroke']} no stroke")
    from ..core.surface import MAX_COORDINATE
    if np.abs(S).max() > MAX_COORDINATE:
        k = int(np.argmax(np.abs(S).reshape(len(S), -1).max(axis=1)))
        raise FileFormatError(f"{name}: {wheres[k]}: coordinate {np.abs(S[k]).max():.3g} is "
                              f"too large to compute with (at most {MAX_COORDINATE:.0e})")
    S = S.copy()
    S[:, :, 1] *= -1.0  # SVG y points down: flip so the pattern is not mirrored
    lo = S.reshape(-1, 2).min(axis=0)
    hi = S.reshape(-1, 2).max(axis=0)
    diag = float(np.hypot(*(hi - lo)))       # hypot: no overflow of the squares
    if diag <= 0:
        raise FileFormatError(f"{name}: all lines have zero length (first: {wheres[0]})")
    rel = SVG_MERGE_REL if merge_tol_rel is None else float(merge_tol_rel)
    tol = rel * diag
    prio = np.array([_PRIORITY[a] for a in letters])
    order = np.argsort(prio, kind="stable")
    if not (np.isfinite(diag) and np.isfinite(tol) and tol > 0):
        raise FileFormatError(f"{name}: the drawing's extent {diag!r} cannot be used "
                              f"(coordinates too large)")
    try:
        points, edges, esrc_o = arrange_segments(S[order], tol)
        esrc = order[esrc_o]
        if len(edges) == 0:
            raise FileFormatError(f"{name}: all lines are shorter than the merge tolerance "
                                  f"{tol:.3g}")
        faces = planar_faces(points, edges)
    except InvalidSurfaceError as exc:
        raise FileFormatError(f"{name}: the lines of the drawing cannot be arranged into "
                              f"faces: {exc}") from None
    if not faces:
        raise FileFormatError(
            f"{name}: the lines form no closed face (e.g. {wheres[esrc[0]]} is not part of "
            f"a closed outline); draw the boundary as a closed outline")
    n = len(points)
    ekey = edges[:, 0] * n + edges[:, 1]
    eletter = letters[esrc]

    # edges are ordered by source segment: sort their keys for look-ups
    korder = np.argsort(ekey)
    ekey_sorted = ekey[korder]

    def face_edge_ids(f):
        a, b = f, np.roll(f, -1)
        k = np.minimum(a, b) * n + np.maximum(a, b)
        return korder[np.searchsorted(ekey_sorted, k)]

    fe = [face_edge_ids(f) for f in faces]
    F = len(faces)
    # pieces: faces joined across fold lines (not across boundary / cut lines)
    e_face = np.concatenate(fe)
    f_of = np.repeat(np.arange(F), [len(x) for x in fe])
    o = np.argsort(e_face, kind="stable")
    es, fs = e_face[o], f_of[o]
    pair = np.flatnonzero(es[1:] == es[:-1])
    ea, fa, fb = es[pair], fs[pair], fs[pair + 1]
    joins = ~np.isin(eletter[ea], ("B", "C"))
    A = sp.coo_matrix((np.ones(int(joins.sum())), (fa[joins], fb[joins])), shape=(F, F))
    ncomp, lab = connected_components(A, directed=False)
    areas = np.array([signed_area(points[f]) for f in faces])
    comp_area = np.bincount(lab, weights=areas, minlength=ncomp)
    keep_c = int(np.argmax(comp_area))
    kept = np.flatnonzero(lab == keep_c)
    dropped = np.flatnonzero(lab != keep_c)
    # a dropped face overlapping a kept one = a closed outline not connected to the rest
    if len(dropped):
        kf = [faces[k] for k in kept]
        tails = np.concatenate(kf)
        heads = np.concatenate([np.roll(f, -1) for f in kf])
        hface = np.repeat(np.arange(len(kf)), [len(f) for f in kf])
        X1, Y1 = points[tails, 0], points[tails, 1]
        X2, Y2 = points[heads, 0], points[heads, 1]
        for g in dropped:
            f = faces[g]
            p0, p1 = points[f[0]], points[f[1]]
            d = p1 - p0
            px, py = 0.5 * (p0 + p1) + 1e-4 * np.array([-d[1], d[0]])  # just inside face g
            cond = (Y1 > py) != (Y2 > py)
            with np.errstate(divide="ignore", invalid="ignore"):
                xint = X1 + (py - Y1) * (X2 - X1) / (Y2 - Y1)
            hits = np.bincount(hface[cond & (px < xint)], minlength=len(kf))
            if (hits % 2).any():
                raise FileFormatError(
                    f"{name}: a closed outline (through {wheres[esrc[fe[g][0]]]}) lies inside "
                    f"the sheet without touching any other line, so a panel would cover it; "
                    f"connect it to the crease pattern with a line")
    if len(dropped):
        warnings.warn(f"{name}: {ncomp - 1} separate piece(s) with {len(dropped)} face(s) "
                      f"(cut-out holes or scraps outside the outline) dropped; the largest "
                      f"piece is kept", OrigamiWarning, stacklevel=2)
    kept_faces = [faces[k] for k in kept]
    used = np.zeros(n, dtype=bool)
    for f in kept_faces:
        used[f] = True
    new = np.cumsum(used) - 1
    panels = [new[f] for f in kept_faces]
    V2 = points[used]
    meta = {
        "svg:file": os.path.basename(name),
        "svg:unit": "user",
        "svg:y_flipped": True,
        "svg:merge_tol": tol,
        "svg:segments": int(len(S)),
        "svg:dropped_faces": int(len(dropped)),
        "svg:ignored_elements": int(info["ignored_elements"] + info["unmatched_colour"]),
    }
    try:
        surf = Surface(np.column_stack([V2, np.zeros(len(V2))]), panels,
                       name=os.path.splitext(os.path.basename(name))[0], metadata=meta)
    except InvalidSurfaceError as exc:
        raise FileFormatError(f"{name}: the faces of the drawing do not form a valid "
                              f"surface: {exc}") from None
    # edge data aligned with surf.edges
    old_of_new = np.flatnonzero(used)
    SE = surf.edges
    ou, ov = old_of_new[SE[:, 0]], old_of_new[SE[:, 1]]
    k = np.minimum(ou, ov) * n + np.maximum(ou, ov)
    eid = korder[np.searchsorted(ekey_sorted, k)]
    lett = eletter[eid].copy()
    op = opac[esrc[eid]]
    bnd = surf.is_boundary_edge
    lett[bnd & (lett != "C")] = "B"
    slit = (~bnd) & (lett == "B")
    lett[slit] = "U"
    ang = np.full(len(SE), np.nan)
    ang[lett == "M"] = -180.0 * op[lett == "M"]
    ang[lett == "V"] = 180.0 * op[lett == "V"]
    ang[lett == "F"] = 0.0
    all_edges_used = np.zeros(len(edges), dtype=bool)
    all_edges_used[eid] = True
    surf.metadata["svg:dropped_edges"] = int((~all_edges_used).sum())
    _warn_dangling(name, points, edges, fe, eletter, esrc, wheres)
    surf.metadata["svg:interior_boundary_edges"] = int(slit.sum())
    if slit.any():
        warnings.warn(f"{name}: {int(slit.sum())} edge(s) drawn as boundary lie between two "
                      f"panels; they are read as unassigned (U)", OrigamiWarning, stacklevel=2)
    out = surf.with_edge_data(lett, ang)
    if snap:
        from ..core.regularize import snap_flat_foldable
        out, rep = snap_flat_foldable(out)
        out.metadata["svg:snap"] = rep.to_dict()
    return out
