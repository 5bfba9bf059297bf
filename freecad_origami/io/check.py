"""``check``: does a file mean what it says? A validator for FOLD, OBJ, SVG and DXF files.

Structure is the easy half (every FOLD tool validates keys and index ranges); the other half
is *meaning*: a mountain whose angle is positive, a crease with no target, an angle that is
not the dihedral of the coordinates next to it, a folded state whose panels pass through
each other. Tools that read such a file do not fail, they silently fold the wrong thing.

What is checked (each problem names its frame and element):

Structure (FOLD 1.1/1.2)
    the top level is an object; ``file_spec`` is 1.0–1.2 (C and J assignments need 1.2);
    every key is a FOLD key or namespaced (``prefix:name``); the 1.0 name
    ``edges_foldAngles`` is not used; ``vertices_coords`` are finite 2- or 3-vectors;
    ``edges_vertices`` pairs of distinct vertex indices in range, no edge twice;
    ``faces_vertices`` at least 3 distinct indices in range; per-element arrays
    (``vertices_*``, ``edges_*``, ``faces_*``) have one entry per element; every side of a
    face is an edge; ``faces_edges`` and ``edges_faces`` are present (when there are faces)
    and agree with ``faces_vertices``; faces are counter-clockwise (2D frames) or
    consistently oriented (3D); ``file_frames`` are objects, ``frame_parent`` points to an
    existing frame without a cycle, ``frame_inherit`` is a boolean with a parent.
Fold angles (every frame, inheritance resolved)
    ``edges_foldAngle`` present when there are creases, never ``null``, |angle| ≤ 180°;
    its sign matches the assignment: M negative, V positive, 0 only on B, F, U, C, J (and
    B, F exactly 0); B only on edges with one face, M/V/F only on edges with two.
Geometry
    panels planar (distance to the panel's plane ≤ ``planarity_rel`` × the mean edge);
    in a folded (non-flat) frame every angle equals the geometric dihedral of its two faces
    to ``angle_tol_degrees`` and every M/V letter has the dihedral's sign, and no two panels
    cross (:func:`freecad_origami.core.folding.panels_interpenetrate`); in a flat frame,
    at every interior vertex whose creases all have target ±180° (a claim of flat folding),
    Kawasaki (alternating sector sums, to ``kawasaki_tol_degrees``) and Maekawa
    (|#M − #V| = 2).
OBJ
    the Freeform Origami ``#e`` types against the geometry, planarity, crossing panels.
SVG (Origami Simulator)
    every mountain and valley line has a non-zero target (opacity); no two vertices are
    closer than :data:`OS_MERGE_UNITS` user units (Origami Simulator merges them and loses
    a vertex); the outline is drawn as boundary (black), not as cut (green: Origami
    Simulator reads a cut outline as slits); flat foldability as for a flat FOLD frame.
DXF
    ezdxf's audit, no zero-length line, header extents ``$EXTMIN``/``$EXTMAX`` that bound
    the drawing.

Warnings (reported, not failing the check): keys without a namespace, a missing
``file_spec``, Kawasaki/Maekawa at a vertex whose creases target ±180°, SVG faces that could
not be built. A FOLD edge folded flat onto its neighbour (|dihedral| = 180°) may carry either
sign.

:func:`check` returns a :class:`CheckReport`; an unreadable file raises
:class:`~freecad_origami.errors.FileFormatError`.
"""
from __future__ import annotations

import json
import math
import os
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import FileFormatError, InvalidSurfaceError, OrigamiError
from . import fold as fold_io
from .atomic import check_input_file

__all__ = ["check", "CheckReport", "Problem", "OS_MERGE_UNITS", "FOLD_KEYS"]

#: Origami Simulator's importer merges vertices closer than this many SVG user units
OS_MERGE_UNITS = 3.0
#: keys of the FOLD 1.2 specification
FOLD_KEYS = frozenset({
    "file_spec", "file_creator", "file_author", "file_title", "file_description",
    "file_classes", "file_frames",
    "frame_author", "frame_title", "frame_description", "frame_classes", "frame_attributes",
    "frame_unit", "frame_parent", "frame_inherit",
    "vertices_coords", "vertices_vertices", "vertices_edges", "vertices_faces",
    "edges_vertices", "edges_faces", "edges_assignment", "edges_foldAngle", "edges_length",
    "edges_orders", "faces_vertices", "faces_edges", "faces_faces", "faces_orders",
    "faceOrders", "edgeOrders"})
_LETTERS = set("BMVFUCJ")
#: codes reported as warnings (legal, suspicious): do not fail the check
WARNING_CODES = frozenset({"keys-custom", "kawasaki", "maekawa", "spec-missing", "svg-faces"})


@dataclass
class Problem:
    """One problem: a short ``code``, the ``frame`` (FOLD frame index, None for the file),
    the element (``kind`` 'vertex', 'edge', 'face', 'key', 'file' and its ``index``) and a
    sentence ``message`` naming it. ``severity`` 'warning' marks what is legal but
    suspicious (a key without a namespace, a ±180° target at a vertex that cannot fold
    flat): reported, without failing the check."""
    code: str
    message: str
    frame: int = None
    kind: str = "file"
    index: object = None
    severity: str = "problem"

    def __str__(self):
        where = "" if self.frame is None else f"frame {self.frame}: "
        return f"{where}{self.message}"

    def to_dict(self):
        return {"code": self.code, "severity": self.severity, "frame": self.frame,
                "kind": self.kind, "index": self.index, "message": self.message}


@dataclass
class CheckReport:
    """What :func:`check` found. ``ok`` is True when ``problems`` is empty; ``notes`` are
    facts about the file that are not problems (frame count, what was checked)."""
    path: str
    format: str
    problems: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    frames: int = 1
    warnings: list = field(default_factory=list)

    @property
    def ok(self):
        return not self.problems

    def _split(self):
        allp = self.problems + self.warnings
        self.problems = [p for p in allp if p.severity != "warning"]
        self.warnings = [p for p in allp if p.severity == "warning"]
        return self

    def codes(self):
        """{code: count} of the problems."""
        out = {}
        for p in self.problems:
            out[p.code] = out.get(p.code, 0) + 1
        return out

    def to_dict(self):
        return {"path": self.path, "format": self.format, "ok": self.ok,
                "frames": self.frames, "counts": self.codes(),
                "problems": [p.to_dict() for p in self.problems],
                "warnings": [p.to_dict() for p in self.warnings], "notes": list(self.notes)}

    def text(self, limit=20):
        """Human-readable lines: at most ``limit`` problems per code."""
        lines = [f"{self.path}: {self.format}, {self.frames} frame(s), "
                 f"{len(self.problems)} problem(s), {len(self.warnings)} warning(s)"]
        shown, total = {}, {}
        for p in self.problems + self.warnings:
            key = (p.severity, p.code)
            total[key] = total.get(key, 0) + 1
            if total[key] <= limit:
                tag = p.code if p.severity != "warning" else f"warning: {p.code}"
                lines.append(f"  [{tag}] {p}")
        for (sev, code), n in total.items():
            if n > limit:
                lines.append(f"  [{code}] … and {n - limit} more")
        return "\n".join(lines)


class _Sink:
    def __init__(self):
        self.problems = []

    def add(self, code, message, frame=None, kind="file", index=None):
        sev = "warning" if code in WARNING_CODES else "problem"
        self.problems.append(Problem(code, message, frame, kind, index, sev))


# ============================================================================ entry point
def check(source, *, angle_tol_degrees=1e-3, kawasaki_tol_degrees=0.01, planarity_rel=1e-5):
    """Check a file (``.fold``, ``.obj``, ``.svg``), a parsed FOLD dict or a Surface.

    A Surface is checked as the FOLD file :func:`~freecad_origami.io.fold.write_fold` would
    write for it. Returns a :class:`CheckReport`; raises
    :class:`~freecad_origami.errors.FileFormatError` when the input cannot be read at all.
    """
    from ..core.surface import Surface
    opts = dict(angle_tol=float(angle_tol_degrees), kaw_tol=float(kawasaki_tol_degrees),
                plan_rel=float(planarity_rel))
    if isinstance(source, Surface):
        from .fold import write_fold
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            data = write_fold(source)
        return _check_fold_data(data, source.name or "<surface>", opts)
    if isinstance(source, dict):
        return _check_fold_data(source, "<FOLD data>", opts)
    try:
        path = os.fsdecode(os.fspath(source))
    except TypeError:
        raise FileFormatError(f"check expects a file path, a FOLD dict or a Surface, got "
                              f"{type(source).__name__}") from None
    ext = os.path.splitext(path)[1].lower()
    # the readers' own guards: a regular file of sane size (a FIFO or /dev/zero would hang)
    check_input_file(path)
    if ext == ".fold":
        data, _ = fold_io._load(path)     # JSON, encoding and nesting errors named once
        return _check_fold_data(data, path, opts)
    if ext == ".obj":
        return _check_obj(path, opts)
    if ext == ".svg":
        return _check_svg(path, opts)
    if ext == ".dxf":
        return _check_dxf(path)
    if ext in (".step", ".stp"):
        return _check_step(path)
    raise FileFormatError(f"{path}: unknown file extension {ext or '(none)'!r}; check reads "
                          f".fold, .obj, .svg, .dxf, .step")


# ============================================================================ FOLD
def _is_int(x):
    return isinstance(x, int) and not isinstance(x, bool)


def _is_num(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _check_fold_data(data, label, opts):
    rep = CheckReport(label, "FOLD")
    sink = _Sink()
    if not isinstance(data, dict):
        raise FileFormatError(f"{label}: a FOLD file is a JSON object, this one is a "
                              f"{type(data).__name__}")
    spec = data.get("file_spec")
    spec_v = None
    if spec is None:
        sink.add("spec-missing", "file_spec is missing (FOLD files state their version, 1.1 or 1.2)",
                 kind="key", index="file_spec")
    elif not _is_num(spec) or not 1.0 <= float(spec) <= 1.2:
        sink.add("spec", f"file_spec {spec!r} is not a FOLD version (1.0–1.2)", kind="key",
                 index="file_spec")
    else:
        spec_v = float(spec)
    frames_raw = data.get("file_frames", [])
    if not isinstance(frames_raw, list):
        sink.add("frames", f"file_frames is a {type(frames_raw).__name__}, not a list",
                 kind="key", index="file_frames")
        frames_raw = []
    top = {k: v for k, v in data.items() if not k.startswith("file_")}
    raw = [top] + list(frames_raw)
    for k, fr in enumerate(raw):
        if not isinstance(fr, dict):
            sink.add("frames", f"file_frames[{k - 1}] is a {type(fr).__name__}, not an object",
                     frame=k, kind="frame", index=k)
            raw[k] = {}
            continue
        for key in fr:
            if k > 0 and key.startswith("file_"):
                sink.add("keys", f"file-level key {key!r} inside a frame", frame=k, kind="key",
                         index=key)
            elif ":" not in key and key not in FOLD_KEYS:
                if key == "edges_foldAngles":
                    sink.add("keys", "edges_foldAngles is the FOLD 1.0 name; 1.1 and later "
                             "call it edges_foldAngle", frame=k, kind="key", index=key)
                else:
                    sink.add("keys-custom", f"key {key!r} is not a FOLD key (custom keys need a "
                             f"namespace, e.g. 'prefix:{key}')", frame=k, kind="key", index=key)
    for key in data:
        if key.startswith("file_") and ":" not in key and key not in FOLD_KEYS:
            sink.add("keys-custom", f"key {key!r} is not a FOLD key (custom keys need a namespace)",
                     kind="key", index=key)
    resolved = _resolve(raw, sink)
    rep.frames = len(raw)
    for k, fr in enumerate(resolved):
        if fr is None:
            continue
        _check_frame(fr, k, sink, opts, spec_v)
    rep.problems = sink.problems
    rep.notes.append(f"{len(raw)} frame(s) checked")
    return rep._split()


def _resolve(raw, sink):
    n = len(raw)
    out = [None] * n

    def parent_of(k):
        fr = raw[k]
        inherit = fr.get("frame_inherit", False)
        parent = fr.get("frame_parent")
        if "frame_inherit" in fr and not isinstance(inherit, bool):
            sink.add("frames", f"frame_inherit {inherit!r} is not a boolean", frame=k,
                     kind="key", index="frame_inherit")
            inherit = bool(inherit)
        if parent is not None and (not _is_int(parent) or not 0 <= parent < n):
            sink.add("frames", f"frame_parent {parent!r} is not a frame index (0–{n - 1})",
                     frame=k, kind="key", index="frame_parent")
            return None, False
        if parent == k:
            sink.add("frames", "frame_parent points to the frame itself", frame=k,
                     kind="key", index="frame_parent")
            return None, False
        if inherit and parent is None:
            sink.add("frames", "frame_inherit is true but there is no frame_parent", frame=k,
                     kind="key", index="frame_inherit")
        return parent, inherit

    def resolve(k, chain):
        if out[k] is not None:
            return out[k]
        if k in chain:
            sink.add("frames", f"frame_parent cycle through frames {sorted(chain)}", frame=k,
                     kind="key", index="frame_parent")
            return dict(raw[k])
        parent, inherit = parent_of(k)
        fr = dict(raw[k])
        if inherit and parent is not None:
            base = resolve(parent, chain | {k})
            merged = {kk: vv for kk, vv in base.items()
                      if kk not in ("frame_parent", "frame_inherit")}
            merged.update(fr)
            fr = merged
        out[k] = fr
        return fr

    for k in range(n):
        resolve(k, frozenset())
    return out


def _check_frame(fr, k, sink, opts, spec_v):
    """Structure, angle meaning and geometry of one resolved frame."""
    X = fr.get("vertices_coords")
    if X is None:
        if any(key in fr for key in ("edges_vertices", "faces_vertices")):
            sink.add("structure", "edges or faces but no vertices_coords", frame=k,
                     kind="key", index="vertices_coords")
        return
    if not isinstance(X, list) or not X:
        sink.add("structure", "vertices_coords is not a non-empty list", frame=k, kind="key",
                 index="vertices_coords")
        return
    dims = set()
    for i, p in enumerate(X):
        if not isinstance(p, list) or len(p) not in (2, 3) or \
                not all(_is_num(c) and math.isfinite(c) for c in p):
            sink.add("structure", f"vertex {i}: coordinates {p!r} are not 2 or 3 finite "
                     f"numbers", frame=k, kind="vertex", index=i)
            return
        dims.add(len(p))
    if len(dims) > 1:
        sink.add("structure", "vertices_coords mixes 2D and 3D points", frame=k, kind="key",
                 index="vertices_coords")
    P = np.array([list(p) + [0.0] * (3 - len(p)) for p in X], dtype=float)
    V = len(P)
    dim = max(dims)

    # ---- edges
    EV = fr.get("edges_vertices")
    edges = []
    ekey = {}
    if EV is not None:
        if not isinstance(EV, list):
            sink.add("structure", "edges_vertices is not a list", frame=k, kind="key",
                     index="edges_vertices")
            EV = []
        for e, uv in enumerate(EV):
            if not (isinstance(uv, list) and len(uv) == 2 and all(_is_int(x) for x in uv)):
                sink.add("structure", f"edge {e}: {uv!r} is not a pair of vertex indices",
                         frame=k, kind="edge", index=e)
                edges.append(None)
                continue
            u, v = uv
            if not (0 <= u < V and 0 <= v < V):
                sink.add("structure", f"edge {e}: vertex index out of range (0–{V - 1}) in "
                         f"{uv}", frame=k, kind="edge", index=e)
                edges.append(None)
                continue
            if u == v:
                sink.add("structure", f"edge {e}: a loop at vertex {u}", frame=k, kind="edge",
                         index=e)
                edges.append(None)
                continue
            key = (min(u, v), max(u, v))
            if key in ekey:
                sink.add("structure", f"edge {e} repeats edge {ekey[key]} ({u}–{v})", frame=k,
                         kind="edge", index=e)
            else:
                ekey[key] = e
            edges.append((u, v))
    E = len(edges)

    # ---- faces
    FV = fr.get("faces_vertices")
    faces = []
    if FV is not None:
        if not isinstance(FV, list):
            sink.add("structure", "faces_vertices is not a list", frame=k, kind="key",
                     index="faces_vertices")
            FV = []
        for f, fv in enumerate(FV):
            if not (isinstance(fv, list) and all(_is_int(x) for x in fv)):
                sink.add("structure", f"face {f}: {fv!r} is not a list of vertex indices",
                         frame=k, kind="face", index=f)
                faces.append(None)
                continue
            if len(fv) < 3:
                sink.add("structure", f"face {f} has {len(fv)} vertices (at least 3)",
                         frame=k, kind="face", index=f)
                faces.append(None)
                continue
            if any(not 0 <= x < V for x in fv):
                sink.add("structure", f"face {f}: vertex index out of range (0–{V - 1})",
                         frame=k, kind="face", index=f)
                faces.append(None)
                continue
            if len(set(fv)) != len(fv):
                sink.add("structure", f"face {f} repeats a vertex: {fv}", frame=k, kind="face",
                         index=f)
                faces.append(None)
                continue
            faces.append(list(fv))
    F = len(faces)

    # ---- per-element array lengths
    for key, val in fr.items():
        if not isinstance(val, list) or key in ("vertices_coords", "edges_vertices",
                                                "faces_vertices"):
            continue
        for prefix, n, what in (("vertices_", V, "vertices"), ("edges_", E, "edges"),
                                ("faces_", F, "faces")):
            if key.startswith(prefix) and (prefix != "edges_" or EV is not None) and \
                    (prefix != "faces_" or FV is not None) and len(val) != n:
                sink.add("structure", f"{key} has {len(val)} entries for {n} {what}",
                         frame=k, kind="key", index=key)

    # ---- assignments and angles
    EA = fr.get("edges_assignment")
    letters = [None] * E
    if isinstance(EA, list) and len(EA) == E:
        for e, a in enumerate(EA):
            if not isinstance(a, str) or a.upper() not in _LETTERS:
                sink.add("structure", f"edge {e}: assignment {a!r} is not one of B M V F U C J",
                         frame=k, kind="edge", index=e)
                continue
            letters[e] = a.upper()
            if a.upper() in ("C", "J") and spec_v is not None and spec_v < 1.2:
                sink.add("spec", f"edge {e}: assignment {a} needs file_spec 1.2 (file says "
                         f"{spec_v:g})", frame=k, kind="edge", index=e)
    EF = fr.get("edges_foldAngle")
    angles = [None] * E
    has_crease = any(a in ("M", "V") for a in letters)
    if EF is None:
        if has_crease:
            sink.add("angle-missing", "mountain/valley creases but no edges_foldAngle: tools "
                     "such as Origami Simulator fold them to 0", frame=k, kind="key",
                     index="edges_foldAngle")
    elif isinstance(EF, list) and len(EF) == E:
        for e, a in enumerate(EF):
            if a is None:
                sink.add("angle-null", f"edge {e}{_ename(edges, e)} ({letters[e] or '?'}): fold "
                         f"angle null (FOLD: 0 for flat, unassigned and border edges, the "
                         f"target angle for creases)", frame=k, kind="edge", index=e)
                continue
            if not _is_num(a) or not math.isfinite(a):
                sink.add("structure", f"edge {e}: fold angle {a!r} is not a number", frame=k,
                         kind="edge", index=e)
                continue
            angles[e] = float(a)
            if abs(a) > 180.0 + 1e-9:
                sink.add("angle-range", f"edge {e}{_ename(edges, e)}: fold angle {a:.6g}° is "
                         f"outside [−180°, 180°]", frame=k, kind="edge", index=e)
            L = letters[e]
            if L == "M" and not a < 0:
                sink.add("angle-sign", f"edge {e}{_ename(edges, e)} is M (mountain) but its "
                         f"fold angle is {a:+.6g}° (mountains are negative)", frame=k,
                         kind="edge", index=e)
            elif L == "V" and not a > 0:
                sink.add("angle-sign", f"edge {e}{_ename(edges, e)} is V (valley) but its "
                         f"fold angle is {a:+.6g}° (valleys are positive)", frame=k,
                         kind="edge", index=e)
            elif L in ("B", "F") and a != 0:
                sink.add("angle-sign", f"edge {e}{_ename(edges, e)} is {L} but its fold angle is "
                         f"{a:+.6g}° (must be 0)", frame=k, kind="edge", index=e)

    if FV is None or not faces:
        return
    if any(f is None for f in faces) or any(e is None for e in edges):
        return  # structure already broken: no geometry

    # ---- faces against edges
    side_faces = {}      # undirected key -> list of (face, directed (a, b))
    directed = {}
    for f, fv in enumerate(faces):
        for i in range(len(fv)):
            a, b = fv[i], fv[(i + 1) % len(fv)]
            side_faces.setdefault((min(a, b), max(a, b)), []).append((f, (a, b)))
            if (a, b) in directed:
                g = directed[(a, b)]
                if dim == 3 or not _flat_z(P):
                    sink.add("orientation", f"faces {g} and {f} both run {a}→{b}: the faces "
                             f"are not consistently oriented", frame=k, kind="face", index=f)
            directed[(a, b)] = f
    if EV is not None:
        for key, lst in side_faces.items():
            if key not in ekey:
                f = lst[0][0]
                sink.add("structure", f"face {f}: side {key[0]}–{key[1]} is not in "
                         f"edges_vertices", frame=k, kind="face", index=f)
        for e, (u, v) in enumerate(edges):
            nf = len(side_faces.get((min(u, v), max(u, v)), []))
            L = letters[e]
            if L == "B" and nf != 1:
                sink.add("boundary", f"edge {e}{_ename(edges, e)} is B (border) but has {nf} "
                         f"faces", frame=k, kind="edge", index=e)
            elif L in ("M", "V", "F") and nf == 1:
                sink.add("boundary", f"edge {e}{_ename(edges, e)} is {L} but lies on the "
                         f"border (one face)", frame=k, kind="edge", index=e)
        _check_face_edge_keys(fr, faces, edges, ekey, side_faces, k, sink)

    # ---- geometry
    flat = _is_flat(P)
    scale = _mean_edge(P, faces)
    normals = np.array([_newell(P[fv]) for fv in faces])
    nrm = np.linalg.norm(normals, axis=1)
    for f in np.flatnonzero(nrm <= 1e-300):
        sink.add("degenerate", f"face {int(f)} has zero area", frame=k, kind="face",
                 index=int(f))
    unit = normals / np.where(nrm > 0, nrm, 1.0)[:, None]
    if not flat:
        worst = []
        for f, fv in enumerate(faces):
            if len(fv) > 3:
                c = P[fv].mean(axis=0)
                d = float(np.max(np.abs((P[fv] - c) @ unit[f])))
                if d > opts["plan_rel"] * scale:
                    worst.append((d, f))
        for d, f in worst:
            sink.add("planarity", f"face {f} is not planar: a vertex is {d:.3g} from its plane "
                     f"({d / scale:.2g} of the mean edge)", frame=k, kind="face", index=f)
    classes = fr.get("frame_classes") or []
    folded_form = isinstance(classes, list) and "foldedForm" in classes
    if flat and not folded_form and (dim == 2 or _flat_z(P)):
        for f, fv in enumerate(faces):
            if normals[f, 2] < 0:
                sink.add("orientation", f"face {f} is clockwise (FOLD faces are "
                         f"counter-clockwise)", frame=k, kind="face", index=f)

    if EV is None:
        return
    if not flat:
        rho = _dihedrals(P, unit, edges, side_faces)
        tol = opts["angle_tol"]
        for e in range(E):
            r = rho[e]
            if r is None:
                continue
            L = letters[e]
            stacked = 180.0 - abs(r) <= tol     # folded flat: ±180° are the same state
            if stacked:
                pass
            elif L == "M" and r > tol:
                sink.add("letter-geometry", f"edge {e}{_ename(edges, e)} is M but the panels "
                         f"fold as a valley (dihedral {r:+.4g}°)", frame=k, kind="edge", index=e)
            elif L == "V" and r < -tol:
                sink.add("letter-geometry", f"edge {e}{_ename(edges, e)} is V but the panels "
                         f"fold as a mountain (dihedral {r:+.4g}°)", frame=k, kind="edge",
                         index=e)
            elif L in ("F", "B") and abs(r) > tol:
                sink.add("letter-geometry", f"edge {e}{_ename(edges, e)} is {L} (flat) but the "
                         f"panels meet at {r:+.4g}°", frame=k, kind="edge", index=e)
            a = angles[e]
            off = abs(a - r) if a is not None else 0.0
            if stacked:
                off = min(off, 360.0 - off)
            if a is not None and off > tol:
                sink.add("angle-geometry", f"edge {e}{_ename(edges, e)}: fold angle {a:+.6g}° but "
                         f"the panels' dihedral is {r:+.6g}° (off by {off:.3g}°)",
                         frame=k, kind="edge", index=e)
        _check_crossing(P, faces, k, sink)
    elif not folded_form:
        _check_flat_foldable(P, faces, edges, letters, angles, side_faces, k, sink, opts)


def _ename(edges, e):
    uv = edges[e] if e < len(edges) else None
    return "" if uv is None else f" ({uv[0]}–{uv[1]})"


def _check_face_edge_keys(fr, faces, edges, ekey, side_faces, k, sink):
    FE = fr.get("faces_edges")
    if FE is None:
        sink.add("topology-missing", "faces_edges is missing (fold-convert --flat-fold and "
                 "other FOLD tools need it)", frame=k, kind="key", index="faces_edges")
    elif isinstance(FE, list) and len(FE) == len(faces):
        for f, (fv, fe) in enumerate(zip(faces, FE)):
            want = [ekey.get((min(fv[i], fv[(i + 1) % len(fv)]),
                              max(fv[i], fv[(i + 1) % len(fv)]))) for i in range(len(fv))]
            if fe != want:
                sink.add("topology", f"faces_edges[{f}] = {fe} does not follow faces_vertices "
                         f"(expected {want})", frame=k, kind="face", index=f)
    EF = fr.get("edges_faces")
    if EF is None:
        sink.add("topology-missing", "edges_faces is missing (fold-convert --flat-fold and "
                 "other FOLD tools need it)", frame=k, kind="key", index="edges_faces")
    elif isinstance(EF, list) and len(EF) == len(edges):
        for e, (uv, ef) in enumerate(zip(edges, EF)):
            want = sorted(f for f, _ in side_faces.get((min(uv), max(uv)), []))
            got = sorted(x for x in (ef if isinstance(ef, list) else [None]) if x is not None)
            if got != want:
                sink.add("topology", f"edges_faces[{e}] = {ef} but the faces on edge "
                         f"{uv[0]}–{uv[1]} are {want}", frame=k, kind="edge", index=e)


def _newell(Q):
    Qn = np.roll(Q, -1, axis=0)
    return 0.5 * np.array([np.sum((Q[:, 1] - Qn[:, 1]) * (Q[:, 2] + Qn[:, 2])),
                           np.sum((Q[:, 2] - Qn[:, 2]) * (Q[:, 0] + Qn[:, 0])),
                           np.sum((Q[:, 0] - Qn[:, 0]) * (Q[:, 1] + Qn[:, 1]))])


def _mean_edge(P, faces):
    d = [np.linalg.norm(P[fv] - P[np.roll(fv, -1)], axis=1) for fv in faces]
    s = float(np.mean(np.concatenate(d))) if d else 0.0
    return s if s > 0 else 1.0


def _flat_z(P):
    span = float(np.linalg.norm(P.max(axis=0) - P.min(axis=0))) or 1.0
    return float(np.max(np.abs(P[:, 2] - P[0, 2]))) <= 1e-12 * span


def _is_flat(P):
    if len(P) < 4:
        return True
    c = P - P.mean(axis=0)
    s = np.linalg.svd(c, compute_uv=False)
    span = float(np.linalg.norm(P.max(axis=0) - P.min(axis=0))) or 1.0
    return bool(s[-1] / math.sqrt(len(P)) <= 1e-9 * span)


def _dihedrals(P, unit, edges, side_faces):
    """Geometric fold angle (degrees, FOLD convention: valley +) of every edge with two
    faces, with the faces' own orientation; None elsewhere."""
    out = [None] * len(edges)
    for e, (u, v) in enumerate(edges):
        lst = side_faces.get((min(u, v), max(u, v)), [])
        if len(lst) != 2:
            continue
        (f1, d1), (f2, d2) = lst
        if d1 == d2:
            continue  # inconsistent orientation, reported
        f, g = (f1, f2) if d1 == (u, v) else (f2, f1)   # f has u→v (f left of u→v)
        t = P[v] - P[u]
        t = t / np.linalg.norm(t)
        c = np.cross(unit[f], unit[g])
        out[e] = math.degrees(math.atan2(-float(c @ t), float(unit[f] @ unit[g])))
    return out


def _check_crossing(P, faces, k, sink):
    from ..core.surface import Surface
    from ..core.folding import panels_interpenetrate
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = Surface(P, faces)
            hit = panels_interpenetrate(s, s.vertices)
    except (InvalidSurfaceError, OrigamiError, ValueError) as exc:
        sink.add("surface", f"the faces do not form a surface to test for crossing panels: "
                 f"{exc}", frame=k, kind="file")
        return
    if hit is not None:
        # Surface keeps panel order, so the indices are the file's faces
        sink.add("crossing", f"faces {hit[0]} and {hit[1]} pass through each other (the "
                 f"folded state intersects itself)", frame=k, kind="face", index=list(hit))


def _plane_coords(P):
    """2D coordinates of a flat point set in its own plane, orientation kept for z = 0."""
    if _flat_z(P):
        return P[:, :2]
    c = P.mean(axis=0)
    _, _, vt = np.linalg.svd(P - c)
    n = vt[2]
    a, b = vt[0], vt[1]
    if n[2] < 0:
        b = -b
    return np.column_stack([(P - c) @ a, (P - c) @ b])


def _check_flat_foldable(P, faces, edges, letters, angles, side_faces, k, sink, opts):
    Q = _plane_coords(P)
    inc = {}
    for e, (u, v) in enumerate(edges):
        inc.setdefault(u, []).append((e, v))
        inc.setdefault(v, []).append((e, u))
    tol = math.radians(opts["kaw_tol"])
    for x, lst in sorted(inc.items()):
        # interior vertex: every incident edge has two faces
        if any(len(side_faces.get((min(x, y), max(x, y)), [])) != 2 for _, y in lst):
            continue
        creases = [(e, y) for e, y in lst if letters[e] in ("M", "V")]
        if not creases:
            continue
        if any(letters[e] in ("U", None) for e, _ in lst):
            continue  # unassigned creases: no claim
        claim = all(angles[e] is None or abs(abs(angles[e]) - 180.0) <= 1e-6
                    for e, _ in creases)
        if not claim:
            continue
        th = sorted(math.atan2(Q[y, 1] - Q[x, 1], Q[y, 0] - Q[x, 0]) for _, y in creases)
        n = len(th)
        sectors = [(th[(i + 1) % n] - th[i]) % (2 * math.pi) for i in range(n)]
        if n == 1:
            sectors = [2 * math.pi]
        nm = sum(letters[e] == "M" for e, _ in creases)
        nv = n - nm
        if n % 2:
            sink.add("kawasaki", f"vertex {x}: {n} creases (an odd number cannot fold flat)",
                     frame=k, kind="vertex", index=x)
            continue
        alt = abs(sum(s if i % 2 == 0 else -s for i, s in enumerate(sectors)))
        if alt > tol:
            sink.add("kawasaki", f"vertex {x}: alternating sector angles sum to "
                     f"{math.degrees(alt):.4g}° (Kawasaki: 0), yet its creases target ±180°",
                     frame=k, kind="vertex", index=x)
        if abs(nm - nv) != 2:
            sink.add("maekawa", f"vertex {x}: {nm} mountains and {nv} valleys (Maekawa: they "
                     f"differ by 2), yet its creases target ±180°", frame=k, kind="vertex",
                     index=x)


# ============================================================================ OBJ
def _check_obj(path, opts):
    from .obj import read_obj
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = read_obj(path)
    except FileFormatError as exc:
        if "no faces" not in str(exc):
            raise
        return _check_obj_lines(path)
    return _check_surface_geometry(s, path, "OBJ", opts, nulls_ok=True)._split()


def _check_obj_lines(path):
    """An OBJ of lines only (a reciprocal figure, a graph): vertices finite, every ``l``
    index in range."""
    rep = CheckReport(path, "OBJ (lines)")
    sink = _Sink()
    n_v, n_l = 0, 0
    with open(path, encoding="utf-8", errors="replace") as fh:
        for ln, line in enumerate(fh, 1):
            t = line.split()
            if not t:
                continue
            if t[0] == "v":
                try:
                    xyz = [float(x) for x in t[1:4]]
                except ValueError:
                    xyz = []
                if len(xyz) != 3 or not all(math.isfinite(c) for c in xyz):
                    sink.add("structure", f"line {ln}: vertex {n_v + 1} is not 3 finite "
                             f"numbers", kind="vertex", index=n_v)
                n_v += 1
            elif t[0] == "l":
                n_l += 1
                for tok in t[1:]:
                    try:
                        i = int(tok.split("/")[0])
                    except ValueError:
                        i = 0
                    if not (1 <= i <= n_v or -n_v <= i <= -1):
                        sink.add("structure", f"line {ln}: index {tok} is not a vertex "
                                 f"(1–{n_v})", kind="edge", index=n_l - 1)
    if n_l == 0:
        sink.add("structure", "neither faces ('f') nor lines ('l')")
    rep.problems = sink.problems
    rep.notes.append(f"{n_v} vertices, {n_l} lines")
    return rep._split()


def _check_surface_geometry(s, label, fmt, opts, nulls_ok):
    """A read Surface (OBJ, SVG) as one FOLD frame: the reader has oriented the panels."""
    edges = s.edges.tolist()
    ang = [None if not math.isfinite(a) else float(a) for a in s.fold_angle]
    fr = {"vertices_coords": np.asarray(s.vertices).tolist(),
          # the reader orients the panels itself: no clockwise test; an OBJ holds a state
          "frame_classes": ["foldedForm"] if fmt == "OBJ" else ["creasePattern"],
          "edges_vertices": edges, "edges_assignment": [str(a) for a in s.assignment],
          "faces_vertices": [p.tolist() for p in s.panels]}
    if not nulls_ok or any(a is not None for a in ang):
        fr["edges_foldAngle"] = ang
    sink = _Sink()
    _check_frame(fr, None, sink, opts, 1.2)
    rep = CheckReport(label, fmt)
    # OBJ and SVG have no faces_edges / edges_faces; an OBJ's 0 angle reads as unknown
    rep.problems = [p for p in sink.problems if p.code not in ("topology", "topology-missing")
                    and not (nulls_ok and p.code == "angle-null")]
    return rep


# ============================================================================ SVG
def _check_svg(path, opts):
    """Origami Simulator's reading of an SVG: line-level checks on the drawing, then the
    surface (faces, angles, flat foldability) when the lines form one."""
    from .svg import read_svg, read_svg_segments
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        segs, letters, opac, where, _info = read_svg_segments(path)
    sink = _Sink()
    letters = np.asarray(letters).astype(str)
    opac = np.asarray(opac, float)
    for i in np.flatnonzero(np.isin(letters, ("M", "V")) & ~(opac > 0)):
        sink.add("angle-sign", f"{where[i]}: a {'mountain' if letters[i] == 'M' else 'valley'} "
                 f"line with opacity {opac[i]:g}: Origami Simulator folds it to 0°",
                 kind="edge", index=int(i))
    # Origami Simulator's fixed vertex merge, on the drawing's end points (user units)
    from scipy.spatial import cKDTree
    pts = np.asarray(segs, float).reshape(-1, 2)
    if len(pts) > 1:
        span = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))) or 1.0
        # end points meant to coincide (drawing round-off) are one vertex
        tree = cKDTree(pts)
        lab = np.arange(len(pts))
        for a, b in tree.query_pairs(1e-6 * span, output_type="ndarray"):
            ra, rb = a, b
            while lab[ra] != ra:
                ra = lab[ra]
            while lab[rb] != rb:
                rb = lab[rb]
            lab[max(ra, rb)] = min(ra, rb)
        roots = np.array([_root(lab, i) for i in range(len(pts))])
        U = pts[np.unique(roots)]
        pairs = cKDTree(U).query_pairs(OS_MERGE_UNITS, output_type="ndarray")
        for a, b in pairs[:20]:
            d = float(np.linalg.norm(U[a] - U[b]))
            sink.add("os-merge", f"line end points ({U[a][0]:.6g}, {U[a][1]:.6g}) and "
                     f"({U[b][0]:.6g}, {U[b][1]:.6g}) are {d:.3g} user units apart: Origami "
                     f"Simulator merges vertices closer than {OS_MERGE_UNITS:g} units and "
                     f"loses one (write finer user units)", kind="vertex")
        if len(pairs) > 20:
            sink.add("os-merge", f"… and {len(pairs) - 20} more pairs of vertices closer than "
                     f"{OS_MERGE_UNITS:g} user units", kind="vertex")
    if np.any(letters == "C") and not np.any(letters == "B"):
        sink.add("outline-cut", "no boundary (black) line: the outline is drawn as cut "
                 "(green), which Origami Simulator reads as slits that split the sheet; draw "
                 "the outline black", kind="file")
    rep = CheckReport(path, "SVG")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = read_svg(path)
    except FileFormatError as exc:
        sink.add("svg-faces", f"faces not checked: {exc}")
        rep.problems = sink.problems
        return rep._split()
    srep = _check_surface_geometry(s, path, "SVG", opts, nulls_ok=False)
    # boundary, cut and undriven lines carry no angle in an SVG; M/V without angle are above
    keep = [p for p in srep.problems if p.code not in ("angle-null", "angle-sign")]
    bnd = s.is_boundary_edge
    cut_outline = np.flatnonzero(bnd & (s.assignment == "C"))
    if len(cut_outline) and not any(p.code == "outline-cut" for p in sink.problems):
        e = int(cut_outline[0])
        sink.add("outline-cut", f"{len(cut_outline)} outline edge(s) drawn as cut (green), e.g. "
                 f"{int(s.edges[e, 0])}–{int(s.edges[e, 1])}: Origami Simulator reads a cut "
                 f"outline as slits; draw the outline black", kind="edge", index=e)
    rep.problems = sink.problems + keep + srep.warnings
    return rep._split()


def _root(lab, i):
    while lab[i] != i:
        i = lab[i]
    return i


# ============================================================================ DXF
def _check_dxf(path):
    """A crease-pattern DXF: ezdxf's audit, no zero-length line, and header extents
    ($EXTMIN/$EXTMAX) that bound the drawing (viewers zoom to them)."""
    try:
        import ezdxf
        from ezdxf import recover
    except ImportError:
        raise FileFormatError(f"{path}: checking DXF needs ezdxf") from None
    try:
        doc, auditor = recover.readfile(path)
    except (OSError, ezdxf.DXFStructureError) as exc:
        raise FileFormatError(f"{path}: not a readable DXF file: {exc}") from None
    rep = CheckReport(path, "DXF")
    sink = _Sink()
    for err in auditor.errors[:20]:
        sink.add("dxf-audit", f"ezdxf audit: {err.message}")
    pts = []
    for i, e in enumerate(doc.modelspace()):
        t = e.dxftype()
        if t == "LINE":
            a, b = e.dxf.start, e.dxf.end
            pts += [(a[0], a[1]), (b[0], b[1])]
            if math.hypot(b[0] - a[0], b[1] - a[1]) == 0:
                sink.add("dxf-zero", f"entity {i} (LINE on {e.dxf.layer}) has zero length",
                         kind="entity", index=i)
        elif t == "LWPOLYLINE":
            pts += [(p[0], p[1]) for p in e.get_points("xy")]
    if pts:
        P = np.array(pts, float)
        lo, hi = P.min(axis=0), P.max(axis=0)
        span = float(np.linalg.norm(hi - lo)) or 1.0
        try:
            emin, emax = doc.header.get("$EXTMIN"), doc.header.get("$EXTMAX")
        except Exception:  # noqa: BLE001 - a header without the variables
            emin = emax = None
        bad = emin is None or emax is None or \
            any(abs(float(c)) >= 1e19 for c in list(emin)[:2] + list(emax)[:2]) or \
            float(emin[0]) > lo[0] + 1e-6 * span or float(emin[1]) > lo[1] + 1e-6 * span or \
            float(emax[0]) < hi[0] - 1e-6 * span or float(emax[1]) < hi[1] - 1e-6 * span
        if bad:
            sink.add("dxf-extents", f"header extents $EXTMIN {_xy(emin)} / $EXTMAX {_xy(emax)} "
                     f"do not bound the drawing ({lo[0]:.6g}, {lo[1]:.6g}) – ({hi[0]:.6g}, "
                     f"{hi[1]:.6g}): viewers zoom to the wrong place")
    rep.problems = sink.problems
    rep.notes.append(f"{len(pts)} points")
    return rep._split()


def _xy(p):
    return "unset" if p is None else f"({float(p[0]):.6g}, {float(p[1]):.6g})"


# ============================================================================ STEP
def _check_step(path, touch_rel=1e-6):
    """Thick-panel solids in a STEP file (read with cadquery/OCP, the optional ``step``
    extra): at least one solid, every solid valid and closed, and no two solids touching or
    overlapping (panels that touch along a hinge make the compound self-intersecting for
    FreeCAD's shape check, and a printer or CNC fuses them). Two solids "touch" when their
    distance is below ``touch_rel`` of the model's size. The bounding box is a note (the
    size to compare with the cut sheets)."""
    try:
        import cadquery as cq
        from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    except ImportError:
        raise FileFormatError(f"{path}: checking STEP needs the optional package cadquery "
                              f"(pip install cadquery)") from None
    try:
        if not os.path.isfile(path):
            raise OSError("no such file")
        solids = cq.importers.importStep(str(path)).solids().vals()
    except Exception as exc:        # noqa: BLE001 - OCP raises plain exceptions
        raise FileFormatError(f"{path}: not a readable STEP file: {exc}") from None
    rep = CheckReport(path, "STEP")
    sink = _Sink()
    if not solids:
        sink.add("step-empty", "the file holds no solid")
    boxes = []
    for i, sol in enumerate(solids):
        if not sol.isValid():
            sink.add("step-invalid", f"solid {i} is not a valid solid", kind="solid", index=i)
        if not all(sh.Closed() for sh in sol.Shells()):
            sink.add("step-open", f"solid {i} is not closed", kind="solid", index=i)
        bb = sol.BoundingBox()
        boxes.append((bb.xmin, bb.ymin, bb.zmin, bb.xmax, bb.ymax, bb.zmax))
    if boxes:
        B = np.array(boxes, float)
        lo, hi = B[:, :3].min(axis=0), B[:, 3:].max(axis=0)
        size = float(np.linalg.norm(hi - lo)) or 1.0
        tol = touch_rel * size
        touching = []
        for i in range(len(B)):
            near = np.flatnonzero(np.all(B[i + 1:, :3] <= B[i, 3:] + tol, axis=1) &
                                  np.all(B[i + 1:, 3:] >= B[i, :3] - tol, axis=1)) + i + 1
            for j in near:
                d = BRepExtrema_DistShapeShape(solids[i].wrapped, solids[int(j)].wrapped)
                if d.IsDone() and d.Value() <= tol:
                    touching.append((i, int(j)))
        for i, j in touching[:20]:
            sink.add("step-touch", f"solids {i} and {j} touch or overlap: FreeCAD's shape "
                     f"check calls the compound self-intersecting (leave a hinge gap)",
                     kind="solid", index=[i, j])
        if len(touching) > 20:
            sink.add("step-touch", f"… and {len(touching) - 20} more pairs of solids touch")
        ext = hi - lo
        rep.notes.append(f"{len(solids)} solid(s), bounding box {ext[0]:.6g} × {ext[1]:.6g} "
                         f"× {ext[2]:.6g} (file units, mm for our files)")
    rep.problems = sink.problems
    return rep._split()


# ============================================================================ command line
def main_check(path, as_json=False, out=None):
    """The ``check`` subcommand: prints the report, returns the exit status (0 clean,
    1 problems found); unreadable files raise FileFormatError (the CLI exits 2)."""
    import sys
    out = out or sys.stdout
    rep = check(path)
    if as_json:
        out.write(json.dumps(rep.to_dict(), indent=1) + "\n")
    else:
        out.write(rep.text() + "\n")
    return 0 if rep.ok else 1
