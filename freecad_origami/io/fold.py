"""FOLD (``.fold``) reader and writer.

FOLD is the JSON interchange format of computational origami (FOLD 1.0–1.2,
github.com/edemaine/fold ``doc/spec.md``). This module maps one *frame* of a FOLD
file onto a :class:`~freecad_origami.core.surface.Surface` and back.

What the Surface holds
----------------------
``vertices_coords`` (2D input gets z = 0), ``faces_vertices`` (the panels),
``edges_vertices`` + ``edges_assignment`` (``Surface.assignment``, letters
B M V F U C J, read case-insensitively) and ``edges_foldAngle`` (``Surface.fold_angle``,
degrees, valley +, ``null`` → NaN; the FOLD 1.0 name ``edges_foldAngles`` is accepted).
Vertex order is kept identical to the file. When a frame has no ``faces_vertices``
the panels are rebuilt from the planar edge graph of the crease pattern with
:func:`freecad_origami.core.planar.planar_faces` (2D or flat coordinates only).

What is kept in ``surface.metadata``
------------------------------------
``metadata["fold"]``
    Every other key of the file (``file_*`` keys and the frame's keys), unchanged,
    e.g. ``file_spec``, ``frame_classes``, ``frame_unit``, ``faceOrders``, custom
    ``cpedit:page`` keys, and — when frame 0 was read — the raw ``file_frames``.
    :func:`write_fold` writes them back, so unknown keys survive a round trip.
``metadata["fold_layout"]``
    Bookkeeping for a faithful round trip (JSON-ready): the source label, frame index,
    coordinate dimension, vertex count, the file's ``edges_vertices`` in file order,
    digests of the panels and edges as read, and the *non-panel edges*.

Non-panel edges (decision)
    An edge listed in ``edges_vertices`` that is not a side of any panel (a dangling
    crease, a construction line, a diagonal through a panel) is not part of the
    Surface. It is kept in ``metadata["fold_layout"]["nonpanel_edges"]`` as
    ``[file_index, u, v, assignment, foldAngle-or-None]`` and written back by
    :func:`write_fold`. An edge that makes no sense — an index out of range, a loop
    ``u == u`` or a repeated edge — raises :class:`FileFormatError`.

Per-element arrays of keys the Surface does not hold
    ``vertices_*`` arrays stay valid because vertex order is kept. ``faces_*``
    arrays (and ``faceOrders``) are written back only when the faces came from the
    file and the panels are unchanged. ``edges_*`` arrays (and ``edgeOrders``) are
    written back only when the surface's edge set is unchanged: the writer then
    writes the edges in the file's order (and orientation). Otherwise such keys are
    dropped with an :class:`~freecad_origami.errors.OrigamiWarning`.
    The derived topology keys ``vertices_vertices``, ``vertices_edges``,
    ``vertices_faces``, ``edges_faces``, ``faces_edges`` and ``faces_faces`` are
    never copied: when the file had them, the writer recomputes them from the Surface,
    so they always agree with the written faces and edges.

Project data
------------
Custom keys of this project use the single namespace prefix ``origami:``
(:data:`PREFIX`): ``file_origami:version``, ``edges_origami:weight``,
``edges_origami:foldAngleRate``, ``vertices_origami:fixed``, ``faces_origami:…``.

Frames
------
Frame 0 is the top-level frame, frame ``k`` is ``file_frames[k-1]``. A frame with
``frame_inherit: true`` takes every key it lacks from its ``frame_parent``
(recursively). :func:`fold_frames` returns the resolved frame dicts,
:func:`read_fold_frames` one Surface per frame. :func:`write_fold` writes a motion as
``file_frames`` (each inheriting from frame 0, with its own ``vertices_coords`` and
``edges_foldAngle``).

Errors
------
Everything wrong with a file — unreadable, invalid JSON, missing keys, wrong
types, mismatched lengths, indices out of range, non-finite coordinates, a bad frame
index, a surface that cannot be built — raises :class:`FileFormatError` naming the
file, the frame, the key and the index.
"""
from __future__ import annotations

import copy
import json
import math
import operator
import os
import warnings

import numpy as np

from ..tolerances import FOLD_ANGLE_ZERO_DEG
from .atomic import read_input_bytes
from .sniff import HEAD_BYTES, mismatch
from ..errors import FileFormatError, InvalidSurfaceError, OrigamiWarning
from ..core.surface import ASSIGNMENTS, Surface
from .. import tolerances as tol
from .fold_common import (  # noqa: F401  (the shared FOLD vocabulary, re-exported)
    PREFIX, UNITS, LAYOUT_KEY, HELD_KEYS, DERIVED_KEYS,
    _LINK_KEYS, _STRING_LISTS, _MAX_ANGLE, MAX_NESTING, _check_nesting,
    _is_int, _is_num, _digest, _edge_digest, _panel_digest,
    _edge_keys, _match_edges)


# ===================================================================== reading
def fold_frames(source):
    """All frames of a FOLD file as dicts, inheritance resolved.

    ``frames[0]`` is the top-level frame (the file's keys without ``file_*``),
    ``frames[k]`` is ``file_frames[k-1]``; a frame with ``frame_inherit: true`` holds
    its parent's keys for every key it does not set itself (recursively).

    Parameters
    ----------
    source : str, os.PathLike or dict
        A path to a ``.fold`` file or an already-parsed FOLD dict (not modified).
    """
    data, label = _load(source)
    return _resolve_frames(data, label)


def folding_frames(result):
    """FOLD ``file_frames`` entries of a folding motion (a
    :class:`~freecad_origami.core.folding.FoldingResult`): one dict per frame with
    ``vertices_coords``, ``edges_assignment`` (the letters of the state itself: a mirrored
    motion's frames say M/V swapped) and ``edges_foldAngle`` (degrees), plus a
    ``frame_title``; JSON-ready."""
    zero = FOLD_ANGLE_ZERO_DEG
    out = []
    for i, (X, a) in enumerate(zip(result.frames, result.fold_angles)):
        a = np.asarray(a, float)
        letters = np.where(a > zero, "V", np.where(a < -zero, "M", "F"))
        letters = np.where(result.surface.is_boundary_edge, "B", letters)
        out.append({
            "frame_title": f"folding step {i}" + (" (mirror image of the assignment)"
                                                  if result.mirrored and i else ""),
            "frame_classes": ["foldedForm"],
            "frame_attributes": ["3D"],
            "vertices_coords": [[float(c) for c in row] for row in X],
            "edges_assignment": [str(x) for x in letters],
            "edges_foldAngle": [float(x) if abs(x) > zero else 0.0 for x in a],
        })
    return out


def read_fold(source, frame=None):
    """Read one frame of a FOLD file as a :class:`Surface`.

    Parameters
    ----------
    source : str, os.PathLike or dict
        A path to a ``.fold`` file or an already-parsed FOLD dict (not modified).
    frame : int, optional
        Frame index: 0 (the default) is the top-level frame, ``k`` is
        ``file_frames[k-1]``.

    Returns
    -------
    Surface
        With ``assignment`` and ``fold_angle`` (degrees) from the file, and the
        file's other keys in ``metadata["fold"]`` (see the module docstring).

    Raises
    ------
    FileFormatError
        For anything wrong with the file; the message names file, frame, key, index.
    """
    data, label = _load(source)
    frames = _resolve_frames(data, label)
    k = _frame_index(frame, len(frames), label)
    return _surface_from_frame(data, frames[k], k, label)


def read_fold_frames(source):
    """Every frame of a FOLD file as a list of Surfaces (frame 0 first)."""
    data, label = _load(source)
    frames = _resolve_frames(data, label)
    return [_surface_from_frame(data, fr, k, label) for k, fr in enumerate(frames)]


def _load(source):
    """(dict, label) from a path or a dict; FileFormatError for anything unreadable."""
    if isinstance(source, dict):
        _check_nesting(source, "<FOLD dict>")
        return copy.deepcopy(source), "<FOLD dict>"
    if not isinstance(source, (str, bytes, os.PathLike)):
        raise FileFormatError(
            f"FOLD source must be a path or a dict, got {type(source).__name__}")
    path = os.fsdecode(os.fspath(source))
    label = path
    raw = read_input_bytes(path, label)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FileFormatError(f"{label}: not UTF-8 text (bad byte at offset {exc.start})"
                              f"{mismatch(raw[:HEAD_BYTES], 'FOLD')}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise FileFormatError(f"{label}: invalid JSON at line {exc.lineno}, column "
                              f"{exc.colno}: {exc.msg}{mismatch(raw[:HEAD_BYTES], 'FOLD')}") \
            from None
    except RecursionError:
        raise FileFormatError(f"{label}: invalid JSON: arrays or objects nested too deeply "
                              f"(a FOLD file nests at most {MAX_NESTING} levels)") from None
    except ValueError as exc:
        raise FileFormatError(f"{label}: invalid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise FileFormatError(f"{label}: the top level must be a JSON object, "
                              f"got {_jtype(data)}")
    _check_nesting(data, label)
    return data, label


def _jtype(x):
    if x is None:
        return "null"
    if isinstance(x, bool):
        return "a boolean"
    if isinstance(x, (int, float)):
        return "a number"
    if isinstance(x, str):
        return "a string"
    if isinstance(x, list):
        return "an array"
    if isinstance(x, dict):
        return "an object"
    return type(x).__name__


def _resolve_frames(data, label):
    """List of frame dicts (frame 0 = top level) with frame_inherit resolved."""
    raw = data.get("file_frames", [])
    if not isinstance(raw, list):
        raise FileFormatError(f"{label}: key 'file_frames' must be an array of frames, "
                              f"got {_jtype(raw)}")
    top = {k: v for k, v in data.items() if not k.startswith("file_")}
    own = [top]
    for i, fr in enumerate(raw):
        if not isinstance(fr, dict):
            raise FileFormatError(f"{label}: file_frames[{i}] (frame {i + 1}) must be an "
                                  f"object, got {_jtype(fr)}")
        own.append(fr)
    n = len(own)
    for k, fr in enumerate(own):
        where = f"{label}: frame {k}"
        inherit = fr.get("frame_inherit", False)
        if not isinstance(inherit, bool):
            raise FileFormatError(f"{where}: key 'frame_inherit' must be true or false, "
                                  f"got {_jtype(inherit)}")
        if "frame_parent" in fr:
            p = fr["frame_parent"]
            if not _is_int(p):
                raise FileFormatError(f"{where}: key 'frame_parent' must be a frame index, "
                                      f"got {_jtype(p)}")
            if not 0 <= int(p) < n or int(p) == k:
                raise FileFormatError(f"{where}: frame_parent {p} is out of range (0..{n - 1}, "
                                      f"not the frame itself)")
        elif inherit:
            raise FileFormatError(f"{where}: frame_inherit is true but frame_parent is missing")

    resolved = [None] * n

    def resolve(k, chain):
        if resolved[k] is not None:
            return resolved[k]
        fr = own[k]
        if fr.get("frame_inherit", False):
            p = int(fr["frame_parent"])
            if p in chain:
                cyc = " → ".join(str(c) for c in chain + [p])
                raise FileFormatError(f"{label}: frame {k}: frame_parent cycle ({cyc})")
            merged = dict(resolve(p, chain + [p]))
            for key in _LINK_KEYS:
                merged.pop(key, None)
            merged.update(fr)
        else:
            merged = dict(fr)
        resolved[k] = merged
        return merged

    for k in range(n):
        resolve(k, [k])
    return resolved


def _frame_index(frame, n, label):
    if frame is None:
        return 0
    if isinstance(frame, bool):
        raise FileFormatError(f"{label}: frame index must be an integer, got {frame!r}")
    try:
        k = operator.index(frame)
    except TypeError:
        raise FileFormatError(f"{label}: frame index must be an integer, got {frame!r}") \
            from None
    if not 0 <= k < n:
        raise FileFormatError(f"{label}: frame {k} requested, the file has {n} frame"
                              f"{'s' if n != 1 else ''} (0..{n - 1})")
    return k


def _coords(value, where):
    key = "vertices_coords"
    if value is None:
        raise FileFormatError(f"{where}: missing key '{key}' (or it is null)")
    if not isinstance(value, list):
        raise FileFormatError(f"{where}: key '{key}' must be an array, got {_jtype(value)}")
    if not value:
        raise FileFormatError(f"{where}: key '{key}' is empty")
    dim = None
    for i, c in enumerate(value):
        if not isinstance(c, list):
            raise FileFormatError(f"{where}: {key}[{i}] must be an array of 2 or 3 numbers, "
                                  f"got {_jtype(c)}")
        if dim is None:
            dim = len(c)
            if dim not in (2, 3):
                raise FileFormatError(f"{where}: {key}[{i}] has {dim} coordinates "
                                      f"(2 or 3 expected)")
        elif len(c) != dim:
            raise FileFormatError(f"{where}: {key}[{i}] has {len(c)} coordinates, "
                                  f"vertex 0 has {dim}")
        for j, x in enumerate(c):
            if not _is_num(x):
                raise FileFormatError(f"{where}: {key}[{i}][{j}] must be a number, "
                                      f"got {_jtype(x)}")
            if not math.isfinite(x):
                raise FileFormatError(f"{where}: {key}[{i}][{j}] is not finite ({x!r})")
    return np.array(value, dtype=np.float64), dim


def _index_lists(value, key, where, n_vertices, size=None, min_size=None):
    """Validate an array of arrays of vertex indices; returns list of lists of int."""
    if not isinstance(value, list):
        raise FileFormatError(f"{where}: key '{key}' must be an array, got {_jtype(value)}")
    out = []
    for i, row in enumerate(value):
        if not isinstance(row, list):
            raise FileFormatError(f"{where}: {key}[{i}] must be an array of vertex indices, "
                                  f"got {_jtype(row)}")
        if size is not None and len(row) != size:
            raise FileFormatError(f"{where}: {key}[{i}] has {len(row)} entries "
                                  f"({size} expected)")
        if min_size is not None and len(row) < min_size:
            raise FileFormatError(f"{where}: {key}[{i}] has {len(row)} vertices "
                                  f"(at least {min_size} needed)")
        r = []
        for j, x in enumerate(row):
            if not _is_int(x):
                raise FileFormatError(f"{where}: {key}[{i}][{j}] must be an integer vertex "
                                      f"index, got {_jtype(x)} {x!r}")
            x = int(x)
            if not 0 <= x < n_vertices:
                raise FileFormatError(f"{where}: {key}[{i}][{j}] = {x} is out of range: the "
                                      f"file has {n_vertices} vertices (0..{n_vertices - 1})")
            r.append(x)
        out.append(r)
    return out


def _per_edge(value, key, where, n_edges):
    if not isinstance(value, list):
        raise FileFormatError(f"{where}: key '{key}' must be an array, got {_jtype(value)}")
    if len(value) != n_edges:
        raise FileFormatError(f"{where}: key '{key}' has {len(value)} entries, "
                              f"edges_vertices has {n_edges}")
    return value


def _assignments(value, where, n_edges):
    key = "edges_assignment"
    _per_edge(value, key, where, n_edges)
    out = []
    for i, a in enumerate(value):
        if not isinstance(a, str):
            raise FileFormatError(f"{where}: {key}[{i}] must be a letter "
                                  f"({'/'.join(ASSIGNMENTS)}), got {_jtype(a)}")
        u = a.strip().upper()
        if u not in ASSIGNMENTS:
            raise FileFormatError(f"{where}: {key}[{i}] = {a!r} is not a FOLD assignment "
                                  f"({', '.join(ASSIGNMENTS)})")
        out.append(u)
    return out


def _fold_angles(value, key, where, n_edges):
    _per_edge(value, key, where, n_edges)
    out = np.full(n_edges, np.nan)
    for i, a in enumerate(value):
        if a is None:
            continue
        if not _is_num(a):
            raise FileFormatError(f"{where}: {key}[{i}] must be a number (degrees) or null, "
                                  f"got {_jtype(a)}")
        a = float(a)
        if math.isnan(a):
            continue
        if not abs(a) <= _MAX_ANGLE:
            raise FileFormatError(f"{where}: {key}[{i}] = {a!r} is outside [-180, 180] degrees")
        out[i] = a
    return out


def _check_meta_types(fr, where):
    for key in _STRING_LISTS:
        if key in fr:
            v = fr[key]
            if not isinstance(v, list) or not all(isinstance(s, str) for s in v):
                raise FileFormatError(f"{where}: key '{key}' must be an array of strings")
    if "file_spec" in fr and not (_is_num(fr["file_spec"]) or isinstance(fr["file_spec"], str)):
        raise FileFormatError(f"{where}: key 'file_spec' must be a version number, "
                              f"got {_jtype(fr['file_spec'])}")
    for key in ("file_creator", "file_author", "file_title", "frame_title"):
        if key in fr and not isinstance(fr[key], str):
            raise FileFormatError(f"{where}: key '{key}' must be a string, "
                                  f"got {_jtype(fr[key])}")
    if "frame_unit" in fr:
        u = fr["frame_unit"]
        if not isinstance(u, str):
            raise FileFormatError(f"{where}: key 'frame_unit' must be a string, got {_jtype(u)}")
        if u not in UNITS:
            warnings.warn(f"{where}: unknown frame_unit {u!r} (FOLD units: {', '.join(UNITS)})",
                          OrigamiWarning, stacklevel=4)


def _surface_from_frame(data, fr, k, label):
    where = f"{label}: frame {k}"
    file_keys = {key: v for key, v in data.items()
                 if key.startswith("file_") and key != "file_frames"}
    _check_meta_types(file_keys, label)
    _check_meta_types(fr, where)

    X, dim = _coords(fr.get("vertices_coords"), where)
    V = len(X)

    EV = None
    if fr.get("edges_vertices") is not None:
        EV = _index_lists(fr["edges_vertices"], "edges_vertices", where, V, size=2)
        if EV:
            arr = np.asarray(EV, dtype=np.int64)
            loops = np.flatnonzero(arr[:, 0] == arr[:, 1])
            if len(loops):
                i = int(loops[0])
                raise FileFormatError(f"{where}: edges_vertices[{i}] = {EV[i]} joins a vertex "
                                      f"to itself")
            keys = _edge_keys(arr, V)
            order = np.argsort(keys, kind="stable")
            dup = np.flatnonzero(keys[order][1:] == keys[order][:-1])
            if len(dup):
                a, b = int(order[dup[0]]), int(order[dup[0] + 1])
                raise FileFormatError(f"{where}: edges_vertices[{b}] = {EV[b]} repeats "
                                      f"edges_vertices[{a}] = {EV[a]}")
    n_edges = len(EV) if EV is not None else 0
    assign = None
    if fr.get("edges_assignment") is not None:
        if EV is None:
            raise FileFormatError(f"{where}: edges_assignment is given but edges_vertices "
                                  f"is missing")
        assign = _assignments(fr["edges_assignment"], where, n_edges)
    angle_key = "edges_foldAngle" if fr.get("edges_foldAngle") is not None else (
        "edges_foldAngles" if fr.get("edges_foldAngles") is not None else None)
    angles = None
    if angle_key is not None:
        if EV is None:
            raise FileFormatError(f"{where}: {angle_key} is given but edges_vertices is missing")
        angles = _fold_angles(fr[angle_key], angle_key, where, n_edges)

    faces_from_file = fr.get("faces_vertices") is not None
    if faces_from_file:
        faces = _index_lists(fr["faces_vertices"], "faces_vertices", where, V, min_size=3)
        if not faces:
            raise FileFormatError(f"{where}: key 'faces_vertices' is empty")
    else:
        faces = _rebuild_faces(X, dim, EV, where)

    name = fr.get("frame_title") or data.get("file_title") or (
        os.path.splitext(os.path.basename(label))[0] if not label.startswith("<") else "")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            surf = Surface(X, faces, name=str(name))
        for w in caught:
            warnings.warn(f"{where}: {w.message}", w.category, stacklevel=3)
    except InvalidSurfaceError as exc:
        raise FileFormatError(f"{where}: {exc}") from exc

    nonpanel = []
    if EV:
        idx = _match_edges(surf, EV)
        a = surf.assignment.copy()
        f = surf.fold_angle.copy()
        ok = idx >= 0
        if assign is not None:
            a[idx[ok]] = np.asarray(assign, dtype="<U1")[ok]
        if angles is not None:
            f[idx[ok]] = angles[ok]
        try:
            surf = surf.with_edge_data(a, f)
        except InvalidSurfaceError as exc:
            raise FileFormatError(f"{where}: {exc}") from exc
        for i in np.flatnonzero(~ok):
            i = int(i)
            ang = None if angles is None or np.isnan(angles[i]) else float(angles[i])
            nonpanel.append([i, EV[i][0], EV[i][1],
                             assign[i] if assign is not None else "U", ang])

    meta = dict(file_keys)
    for key, v in fr.items():
        if key in HELD_KEYS or key in _LINK_KEYS or key.startswith("file_"):
            continue
        meta[key] = v
    if k == 0 and "file_frames" in data:
        meta["file_frames"] = data["file_frames"]
    counts = {"vertices_": (V, "vertex"),
              "faces_": (surf.n_panels if faces_from_file else None, "face"),
              "edges_": (n_edges if EV is not None else None, "edge")}
    for key, v in meta.items():
        for prefix, (n, noun) in counts.items():
            if key.startswith(prefix) and key not in DERIVED_KEYS and isinstance(v, list) \
                    and n is not None and len(v) != n:
                warnings.warn(f"{where}: key '{key}' has {len(v)} entries, expected {n} "
                              f"(one per {noun}); it will be dropped on write",
                              OrigamiWarning, stacklevel=3)
    layout = {
        "source": label,
        "frame": k,
        "dim": dim,
        "n_vertices": V,
        "edges_vertices": EV,
        "nonpanel_edges": nonpanel,
        "faces_from_file": faces_from_file,
        "has_fold_angle": angles is not None,
        "panel_digest": _panel_digest(surf),
        "edge_digest": _edge_digest(surf),
    }
    surf.metadata["fold"] = meta
    surf.metadata[LAYOUT_KEY] = layout
    return surf


def _rebuild_faces(X, dim, EV, where):
    """Panels from the planar edge graph of a crease pattern (no faces_vertices)."""
    if not EV:
        raise FileFormatError(f"{where}: neither faces_vertices nor edges_vertices is given")
    if dim == 3:
        span = float(np.ptp(X[:, 2]))
        if span > tol.PLANARITY_REL * tol.model_scale(X):
            raise FileFormatError(
                f"{where}: faces_vertices is missing and the 3D coordinates are not flat "
                f"(z spans {span:.3g}); faces can only be rebuilt from a flat crease pattern")
    try:
        from ..core.planar import planar_faces
    except ImportError as exc:
        raise FileFormatError(f"{where}: faces_vertices is missing and faces cannot be "
                              f"rebuilt (freecad_origami.core.planar unavailable: {exc})") \
            from exc
    try:
        faces = planar_faces(np.ascontiguousarray(X[:, :2]), np.asarray(EV, dtype=np.int64))
    except InvalidSurfaceError as exc:
        raise FileFormatError(f"{where}: faces_vertices is missing and rebuilding the faces "
                              f"from the edges failed: {exc}") from exc
    faces = [np.asarray(f, dtype=np.int64).tolist() for f in faces]
    if not faces:
        raise FileFormatError(f"{where}: faces_vertices is missing and the edges enclose "
                              f"no faces")
    return faces


# the writing half lives in fold_write, re-exported here (the public import paths stay) on
# first use: reading a file — the ``info`` command — does not import the writer
_FROM_FOLD_WRITE = frozenset({
    "FLAT_EDGE_RAD", "flat_foldable_vertices", "meaningful_edge_data", "write_fold",
    "_derived_topology", "_extra_keys", "_motion_frame", "_jsonable", "_dumps",
    "write_fold_data"})


def __getattr__(name):
    if name in _FROM_FOLD_WRITE:
        from . import fold_write
        return getattr(fold_write, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
