"""Wavefront OBJ reader and writer, with the Freeform Origami dialect.

The dialect (Tachi's Freeform Origami; Origami Simulator writes it too):

* ``v x y z`` — folded vertex positions (extra values such as ``w`` or vertex
  colours are ignored),
* ``vt u v`` — crease-pattern coordinates, normalised to [0, 1] by one common scale
  (the larger side of the crease pattern's bounding box), so the aspect ratio is kept,
* ``f a/b c/d …`` — faces, 1-based; each corner is ``v``, ``v/vt``, ``v//vn`` or
  ``v/vt/vn``; negative indices count back from the last ``v`` (or ``vt``) so far,
* ``#e i j type angle`` — one comment line per edge: 1-based vertex indices, type
  0 boundary, 1 flat, 2 valley, 3 mountain, and the fold angle in degrees.

Extensions of this package (ignored by other readers, which only read four fields):
an optional fifth token on an ``#e`` line carries a FOLD assignment letter the four
types cannot express (``U``, ``C``, ``J``); the writer adds it only for those.

Fold angles on ``#e`` lines: the sign follows the type (valley +, mountain −)
whatever sign the file uses, and an angle of exactly 0 on a mountain, valley or
unassigned edge means "unknown" (Origami Simulator writes 0 for every edge) and is
read as NaN. The writer writes NaN as 0.

Errors: everything wrong with a file raises :class:`FileFormatError` naming the
file and the line.
"""
from __future__ import annotations

import math
import os
import warnings

import numpy as np

from ..errors import FileFormatError, InvalidSurfaceError, NoPanelsError, OrigamiWarning
from ..core.surface import ASSIGNMENTS, Surface
from .atomic import atomic_write_text, read_input_bytes
from .sniff import HEAD_BYTES, mismatch
from .. import tolerances as tol

#: ``#e`` type → FOLD assignment
TYPE_TO_ASSIGNMENT = {0: "B", 1: "F", 2: "V", 3: "M"}
#: FOLD assignment → ``#e`` type (U, C, J have no type: written as 1 / 0 plus a letter)
ASSIGNMENT_TO_TYPE = {"B": 0, "F": 1, "V": 2, "M": 3, "U": 1, "C": 0, "J": 1}

_IGNORED = {"vn", "vp", "o", "g", "s", "usemtl", "mtllib", "l", "p", "cstype", "deg",
            "curv", "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end", "con",
            "mg", "bevel", "c_interp", "d_interp", "lod", "shadow_obj", "trace_obj",
            "ctech", "stech", "bmat", "step", "call", "csh", "maplib", "usemap"}


def read_obj(path):
    """Read an OBJ file (Freeform Origami dialect understood) as a :class:`Surface`.

    Returns
    -------
    Surface
        ``vertices`` from the ``v`` lines (in file order), panels from the ``f`` lines,
        ``assignment`` / ``fold_angle`` from the ``#e`` lines (other edges get the
        defaults B / U and NaN).

        When the file has ``vt`` lines, ``metadata["crease_pattern"]`` is a (V, 2)
        float array of crease-pattern coordinates in *vertex* order, as written in the
        file (normalised): vertex ``a`` gets texture vertex ``b`` from a face corner
        ``a/b``. When no face corner names a ``vt`` but there is one ``vt`` per ``v``,
        the i-th ``vt`` belongs to the i-th ``v``. Vertices in no face get NaN rows.
        If a vertex is given two different ``vt`` (a texture seam) or a used vertex
        has none, the file is not a crease-pattern OBJ: no ``crease_pattern`` is
        stored and an :class:`OrigamiWarning` says why.

    Raises
    ------
    FileFormatError
        Unreadable file, malformed line, index 0 or out of range, non-finite
        coordinate, unknown ``#e`` type, an ``#e`` edge that is not a face edge, or a
        surface that cannot be built (the Surface's message, prefixed with the file).
    """
    path = os.fsdecode(os.fspath(path))
    label = path
    raw = read_input_bytes(path, label)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        try:
            text = raw.decode("latin-1")
        except UnicodeDecodeError:  # pragma: no cover - latin-1 decodes everything
            raise FileFormatError(f"{label}: not a text file") from None
    if "\x00" in text:
        raise FileFormatError(f"{label}: not a text file (contains NUL bytes)"
                              f"{mismatch(raw[:HEAD_BYTES], 'OBJ')}")

    verts, texs = [], []
    faces, face_tex, face_lines = [], [], []
    elines = []  # (line number, i, j, type, angle, letter)
    for ln, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s:
            continue
        where = f"{label}: line {ln}"
        if s.startswith("#"):
            body = s[1:]
            if body[:1] == "e" and (len(body) == 1 or body[1:2].isspace()):
                elines.append(_parse_e(body[1:].split(), where, ln))
            continue
        tok = s.split()
        kw = tok[0]
        if kw == "v":
            verts.append(_floats(tok[1:], 3, where, "v"))
        elif kw == "vt":
            t = _floats(tok[1:], 1, where, "vt")
            texs.append((t[0], t[1] if len(t) > 1 else 0.0))
        elif kw == "f":
            if len(tok) < 4:
                raise FileFormatError(f"{where}: a face needs at least 3 corners, "
                                      f"got {len(tok) - 1}")
            fv, ft = [], []
            for c in tok[1:]:
                vi, ti = _corner(c, len(verts), len(texs), where)
                fv.append(vi)
                ft.append(ti)
            faces.append(fv)
            face_tex.append(ft)
            face_lines.append(ln)
        elif kw in _IGNORED:
            continue
        else:
            continue  # unknown statements are ignored, as OBJ readers do

    V = len(verts)
    if V == 0:
        raise FileFormatError(f"{label}: no vertices ('v' lines)"
                              f"{mismatch(raw[:HEAD_BYTES], 'OBJ')}")
    if not faces:
        raise NoPanelsError(f"{label}: no faces ('f' lines)")
    for fv, ft, ln in zip(faces, face_tex, face_lines):
        for vi, ti in zip(fv, ft):
            if not 0 <= vi < V:
                raise FileFormatError(f"{label}: line {ln}: vertex index {vi + 1} is out of "
                                      f"range (the file has {V} vertices)")
            if ti is not None and not 0 <= ti < len(texs):
                raise FileFormatError(f"{label}: line {ln}: texture index {ti + 1} is out of "
                                      f"range (the file has {len(texs)} vt lines)")
    X = np.asarray(verts, dtype=np.float64)[:, :3]
    name = os.path.splitext(os.path.basename(label))[0]
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            surf = Surface(X, faces, name=name)
        for w in caught:
            warnings.warn(f"{label}: {w.message}", w.category, stacklevel=2)
    except InvalidSurfaceError as exc:
        raise FileFormatError(f"{label}: {exc}") from exc

    if elines:
        a = surf.assignment.copy()
        f = surf.fold_angle.copy()
        seen = {}
        for ln, i, j, typ, ang, letter in elines:
            where = f"{label}: line {ln}"
            for x in (i, j):
                if not 0 <= x < V:
                    raise FileFormatError(f"{where}: #e vertex {x + 1} is out of range "
                                          f"(the file has {V} vertices)")
            try:
                e = surf.edge_index(i, j)
            except KeyError:
                raise FileFormatError(f"{where}: #e {i + 1} {j + 1}: these vertices are not "
                                      f"joined by a face edge") from None
            if e in seen:
                raise FileFormatError(f"{where}: #e {i + 1} {j + 1} repeats the edge of "
                                      f"line {seen[e]}")
            seen[e] = ln
            letter = letter or TYPE_TO_ASSIGNMENT[typ]
            a[e] = letter
            if letter in ("M", "V", "U") and ang == 0.0:
                f[e] = np.nan
            elif letter == "V":
                f[e] = abs(ang)
            elif letter == "M":
                f[e] = -abs(ang)
            else:
                f[e] = ang
        try:
            surf = surf.with_edge_data(a, f)
        except InvalidSurfaceError as exc:  # pragma: no cover - letters validated above
            raise FileFormatError(f"{label}: {exc}") from exc

    if texs:
        cp = _crease_pattern(V, texs, faces, face_tex, surf.used_vertices, label)
        if cp is not None:
            surf.metadata["crease_pattern"] = cp
    return surf


def _floats(tok, n_min, where, kw):
    if len(tok) < n_min:
        raise FileFormatError(f"{where}: '{kw}' needs at least {n_min} numbers, got {len(tok)}")
    out = []
    for t in tok[:3]:
        try:
            x = float(t)
        except ValueError:
            raise FileFormatError(f"{where}: '{kw}': {t!r} is not a number") from None
        if not math.isfinite(x):
            raise FileFormatError(f"{where}: '{kw}': coordinate {t!r} is not finite")
        out.append(x)
    return out


def _index(t, count, where, what):
    try:
        i = int(t)
    except ValueError:
        raise FileFormatError(f"{where}: {what} index {t!r} is not an integer") from None
    if i == 0:
        raise FileFormatError(f"{where}: {what} index 0 (OBJ indices start at 1)")
    if i < 0:
        i = count + i
        if i < 0:
            raise FileFormatError(f"{where}: relative {what} index {t} reaches before the "
                                  f"first {what}")
        return i
    return i - 1


def _corner(c, nv, nt, where):
    parts = c.split("/")
    if len(parts) > 3 or not parts[0]:
        raise FileFormatError(f"{where}: face corner {c!r} is not v, v/vt, v//vn or v/vt/vn")
    vi = _index(parts[0], nv, where, "vertex")
    ti = None
    if len(parts) > 1 and parts[1]:
        ti = _index(parts[1], nt, where, "texture")
    return vi, ti


def _parse_e(tok, where, ln):
    if len(tok) < 3:
        raise FileFormatError(f"{where}: '#e' needs 'i j type [angle]', got {' '.join(tok)!r}")
    try:
        i, j, typ = int(tok[0]), int(tok[1]), int(tok[2])
    except ValueError:
        raise FileFormatError(f"{where}: '#e' vertex indices and type must be integers, "
                              f"got {' '.join(tok[:3])!r}") from None
    if i < 1 or j < 1:
        raise FileFormatError(f"{where}: '#e' vertex indices start at 1, got {i} {j}")
    if i == j:
        raise FileFormatError(f"{where}: '#e {i} {j}' joins a vertex to itself")
    if typ not in TYPE_TO_ASSIGNMENT:
        raise FileFormatError(f"{where}: '#e' type {typ} is unknown (0 boundary, 1 flat, "
                              f"2 valley, 3 mountain)")
    ang = 0.0
    if len(tok) > 3:
        try:
            ang = float(tok[3])
        except ValueError:
            raise FileFormatError(f"{where}: '#e' angle {tok[3]!r} is not a number") from None
        if not math.isfinite(ang):
            raise FileFormatError(f"{where}: '#e' angle {tok[3]!r} is not finite")
        if abs(ang) > 180.0 + tol.FOLD_ANGLE_SLACK_DEG:
            raise FileFormatError(f"{where}: '#e' angle {ang!r} is outside [-180, 180] degrees")
    letter = None
    if len(tok) > 4:
        letter = tok[4].upper()
        if letter not in ASSIGNMENTS:
            raise FileFormatError(f"{where}: '#e' assignment {tok[4]!r} is not one of "
                                  f"{', '.join(ASSIGNMENTS)}")
    return (ln, i - 1, j - 1, typ, ang, letter)


def _crease_pattern(V, texs, faces, face_tex, used, label):
    T = np.asarray(texs, dtype=np.float64)
    cp = np.full((V, 2), np.nan)
    any_ref = any(t is not None for ft in face_tex for t in ft)
    if not any_ref:
        if len(T) != V:
            warnings.warn(f"{label}: {len(T)} vt lines for {V} vertices and no face names a "
                          f"vt: no crease pattern stored", OrigamiWarning, stacklevel=3)
            return None
        cp[:] = T
        return cp
    for fv, ft in zip(faces, face_tex):
        for vi, ti in zip(fv, ft):
            if ti is None:
                continue
            if np.isnan(cp[vi, 0]):
                cp[vi] = T[ti]
            elif not np.array_equal(cp[vi], T[ti]):
                warnings.warn(f"{label}: vertex {vi + 1} has two different vt coordinates "
                              f"(a texture seam): no crease pattern stored",
                              OrigamiWarning, stacklevel=3)
                return None
    missing = np.flatnonzero(used & np.isnan(cp[:, 0]))
    if len(missing):
        warnings.warn(f"{label}: vertex {int(missing[0]) + 1} has no vt coordinate: no "
                      f"crease pattern stored", OrigamiWarning, stacklevel=3)
        return None
    return cp


def _fmt(x):
    x = float(x)
    if x == 0.0:
        return "0" if math.copysign(1.0, x) > 0 else "-0.0"
    r = repr(x)
    return r[:-2] if r.endswith(".0") else r


def write_obj(surface, path, *, crease_pattern=None):
    """Write a Surface as an OBJ file in the Freeform Origami dialect.

    Parameters
    ----------
    surface : Surface
    path : str or os.PathLike
        Written atomically (temporary file in the same folder, then ``os.replace``).
    crease_pattern : (V, 2) array_like, optional
        Crease-pattern coordinates in vertex order, written as ``vt`` lines after
        normalising to [0, 1] by one common scale (translation to the origin, division
        by the larger bounding-box side); faces then name ``v/vt`` with ``vt`` index =
        vertex index. Default: ``surface.metadata["crease_pattern"]`` if present.
        Rows of vertices in no panel may be NaN (written as 0 0).

    Every edge gets one ``#e i j type angle`` line (1-based, in ``surface.edges``
    order; type and angle as :func:`.fold.meaningful_edge_data` gives them: a folded
    state's from its geometry, a flat pattern's targets; NaN → 0).
    """
    if not isinstance(surface, Surface):
        raise FileFormatError(f"write_obj expects a Surface, got {type(surface).__name__}")
    label = os.fspath(path)
    V = surface.n_vertices
    if crease_pattern is None:
        crease_pattern = surface.metadata.get("crease_pattern")
    uv = None
    if crease_pattern is not None:
        try:
            cp = np.array(crease_pattern, dtype=np.float64)
        except (TypeError, ValueError):
            raise FileFormatError(f"{label}: crease_pattern is not a numeric array") from None
        if cp.ndim != 2 or cp.shape[0] != V or cp.shape[1] not in (2, 3):
            raise FileFormatError(f"{label}: crease_pattern must be a ({V}, 2) array, got "
                                  f"shape {cp.shape}")
        cp = cp[:, :2]
        used = surface.used_vertices
        bad = np.flatnonzero(used & ~np.isfinite(cp).all(axis=1))
        if len(bad):
            raise FileFormatError(f"{label}: crease_pattern row {int(bad[0])} (a vertex of a "
                                  f"panel) is not finite")
        lo = np.nanmin(cp[used], axis=0)
        hi = np.nanmax(cp[used], axis=0)
        s = float(np.max(hi - lo))
        if not s > 0:
            raise FileFormatError(f"{label}: crease_pattern has zero extent")
        uv = (cp - lo) / s
        uv[~np.isfinite(uv).all(axis=1)] = 0.0

    from .. import __version__
    out = [f"# freecad-origami {__version__} (Freeform Origami compatible OBJ)",
           f"# {V} vertices"]
    out += ["v " + " ".join(_fmt(c) for c in p) for p in surface.vertices]
    if uv is not None:
        out.append("# crease pattern coordinates (normalised)")
        out += [f"vt {_fmt(u)} {_fmt(v)}" for u, v in uv]
    out.append(f"# {surface.n_panels} faces")
    if uv is not None:
        out += ["f " + " ".join(f"{i + 1}/{i + 1}" for i in p) for p in surface.panels]
    else:
        out += ["f " + " ".join(str(i + 1) for i in p) for p in surface.panels]
    E = surface.edges
    out.append(f"# {len(E)} edges: #e i j type(0 boundary, 1 flat, 2 valley, 3 mountain) "
               f"angle(degrees)")
    from .fold import meaningful_edge_data   # a folded state's letters are its geometry's
    for (u, v), a, ang in zip(E, *meaningful_edge_data(surface)):
        a = str(a)
        line = f"#e {u + 1} {v + 1} {ASSIGNMENT_TO_TYPE[a]} {_fmt(0.0 if np.isnan(ang) else ang)}"
        if a in ("U", "C", "J"):
            line += " " + a
        out.append(line)
    atomic_write_text(path, "\n".join(out) + "\n")


def write_reciprocal_obj(figure, path, *, placed=True):
    """Write a reciprocal figure (:class:`freecad_origami.core.reciprocal.ReciprocalFigure`)
    as OBJ line elements: one ``v`` per node (panel), one ``l f g`` per foldline (1-based).
    ``placed``: the nodes moved beside the surface at its size (``figure.placed_nodes()``),
    else the figure's own coordinates (the scale of the fold rates). Written atomically."""
    nodes = figure.placed_nodes() if placed else figure.nodes
    fp = figure.surface.foldline_panels
    lines = ["# reciprocal figure (freecad-origami): one node per panel, one line per foldline",
             f"# closure error {figure.closure_error:.6g} "
             f"(relative {figure.relative_closure_error:.3g})"]
    lines += [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in nodes]
    lines += [f"l {f + 1} {g + 1}" for f, g in fp]
    atomic_write_text(path, "\n".join(lines) + "\n")
