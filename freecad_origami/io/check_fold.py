"""The FOLD checks of :func:`freecad_origami.io.check.check`: structure (keys, types, lengths,
frames) and meaning (letters against dihedrals, crossings, flat-foldability); see
:mod:`.check` for what is checked and why."""
from __future__ import annotations

import math
import warnings

import numpy as np

from .. import tolerances
from ..errors import FileFormatError, InvalidSurfaceError, OrigamiError
from .check_report import (FOLD_KEYS, _LETTERS, CheckReport, _Sink)


# ============================================================================ FOLD
def _is_int(x):
    return isinstance(x, int) and not isinstance(x, bool)


def _is_num(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _check_fold_data(data, label, opts):
    rep = CheckReport(path=label, format="FOLD")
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


def _key_list(fr, key, sink, k):
    """``fr[key]``: None when absent; a value that is not a list is reported and read as
    an empty list."""
    value = fr.get(key)
    if value is not None and not isinstance(value, list):
        sink.add("structure", f"{key} is not a list", frame=k, kind="key", index=key)
        return []
    return value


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
    EV = _key_list(fr, "edges_vertices", sink, k)
    edges = []
    ekey = {}
    if EV is not None:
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
    FV = _key_list(fr, "faces_vertices", sink, k)
    faces = []
    if FV is not None:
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
    for f in np.flatnonzero(nrm <= tolerances.DIVISION_GUARD):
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


def _missing_topology(sink, key, k):
    sink.add("topology-missing", f"{key} is missing (fold-convert --flat-fold and other FOLD "
             f"tools need it)", frame=k, kind="key", index=key)


def _check_face_edge_keys(fr, faces, edges, ekey, side_faces, k, sink):
    FE = fr.get("faces_edges")
    if FE is None:
        _missing_topology(sink, "faces_edges", k)
    elif isinstance(FE, list) and len(FE) == len(faces):
        for f, (fv, fe) in enumerate(zip(faces, FE)):
            want = [ekey.get((min(fv[i], fv[(i + 1) % len(fv)]),
                              max(fv[i], fv[(i + 1) % len(fv)]))) for i in range(len(fv))]
            if fe != want:
                sink.add("topology", f"faces_edges[{f}] = {fe} does not follow faces_vertices "
                         f"(expected {want})", frame=k, kind="face", index=f)
    EF = fr.get("edges_faces")
    if EF is None:
        _missing_topology(sink, "edges_faces", k)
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
    return float(np.max(np.abs(P[:, 2] - P[0, 2]))) <= tolerances.ROUNDOFF_REL * span


def _is_flat(P):
    if len(P) < 4:
        return True
    c = P - P.mean(axis=0)
    s = np.linalg.svd(c, compute_uv=False)
    span = float(np.linalg.norm(P.max(axis=0) - P.min(axis=0))) or 1.0
    return bool(s[-1] / math.sqrt(len(P)) <= tolerances.COINCIDENT_REL * span)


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
        claim = all(angles[e] is None or abs(abs(angles[e]) - 180.0) <= tolerances.FOLD_ANGLE_SLACK_DEG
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
