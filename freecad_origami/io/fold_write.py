"""FOLD writer: a Surface (and optionally a motion and project data) as a FOLD dict or file,
with letters and angles that mean what the geometry says (:func:`meaningful_edge_data`).
The reader and the file format's notes are in :mod:`.fold`; the shared key vocabulary in
:mod:`.fold_common`."""
from __future__ import annotations

import json
import math
import os
import warnings

import numpy as np

from .atomic import atomic_write_text
from ..errors import FileFormatError, OrigamiWarning
from ..core.surface import Surface
from ..results import NotJSONable, jsonable
from .. import tolerances as tol
from .fold_common import (PREFIX, UNITS, LAYOUT_KEY, HELD_KEYS, DERIVED_KEYS, _LINK_KEYS,
                          _check_nesting, _is_num, _edge_digest, _panel_digest,
                          _match_edges)


# ===================================================================== writing
# ===================================================================== meaning
#: |dihedral| (radians) below which a 3D edge is flat (letter F, angle 0)
FLAT_EDGE_RAD = tol.FLAT_EDGE_RAD


def flat_foldable_vertices(surface, kawasaki_tol=tol.ANGLE_ABS):
    """(V,) bool: interior vertices whose M/V creases satisfy Kawasaki (alternating sector
    sums within ``kawasaki_tol`` radians) and Maekawa (|#M − #V| = 2); True on the boundary
    and at vertices without M/V creases (they claim nothing)."""
    ok = np.ones(surface.n_vertices, dtype=bool)
    fl = surface.foldlines
    a = surface.assignment
    mv = np.zeros(len(surface.edges), dtype=bool)
    mv[fl] = np.isin(a[fl], ("M", "V"))
    if not mv.any():
        return ok
    kaw = surface.kawasaki_error()
    for v in surface.interior_vertices:
        fan = surface.vertex_fans[v]
        es = surface.halfedge_edge[fan]
        if not mv[es].any():
            continue
        if not mv[es].all():
            ok[v] = False      # F or U creases at the vertex: Kawasaki over M/V not claimed
            continue
        nm = int(np.count_nonzero(a[es] == "M"))
        nv = len(es) - nm
        k = kaw[v]
        ok[v] = bool(np.isfinite(k) and k <= kawasaki_tol and abs(nm - nv) == 2)
    return ok


def meaningful_edge_data(surface):
    """The assignment and fold angles (degrees) a writer puts in a file for ``surface``.

    * A folded (non-flat) state: letters and angles are the geometry's — every foldline's
      angle is its dihedral (valley +), its letter M or V by the sign (F when flat within
      :data:`FLAT_EDGE_RAD`; C and J letters are kept), the border B with 0. Panels folded
      onto each other (±180°) keep their given letter, which the geometry cannot judge —
      flipped when the letters of every crease it can judge are the opposite of the
      geometry's (a file whose M and V are seen from the other side of its panels).
    * A flat crease pattern: angles are targets. An M or V crease without a target (NaN or
      0) gets ±180° when every interior end vertex folds flat (Kawasaki and Maekawa),
      a target of the wrong sign takes the letter's sign; B, F, U, C, J without a value
      get 0 (FOLD: "zero for flat, unassigned and border").

    Returns ``(assignment (E,) str, fold_angle (E,) float)``; an M/V crease of a flat
    pattern that folds flat nowhere and has no target stays NaN (written as null; ``check``
    reports it).
    """
    a = np.array(surface.assignment, dtype="<U1")
    ang = np.array(surface.fold_angle, dtype=float)
    bnd = surface.is_boundary_edge
    if len(a) == 0:
        return a, ang
    if not surface.is_flat:
        rho = surface.fold_angles
        fl = surface.foldlines
        keep = np.isin(a[fl], ("C", "J"))
        letters = np.where(rho[fl] > FLAT_EDGE_RAD, "V",
                           np.where(rho[fl] < -FLAT_EDGE_RAD, "M", "F"))
        # folded flat onto each other (|ρ| = 180°): the geometry cannot tell M from V,
        # the given letter decides
        stacked = (np.pi - np.abs(rho[fl]) <= FLAT_EDGE_RAD) & np.isin(a[fl], ("M", "V"))
        given = a[fl]
        told = ~stacked & np.isin(given, ("M", "V")) & np.isin(letters, ("M", "V"))
        if told.any() and np.all(given[told] != letters[told]):
            # every crease the geometry can judge has the other letter: the file names M and
            # V as seen from the other side of its panels, so its stacked letters are read
            # from that side too (else the written pattern would mix the two sides)
            given = np.where(given == "M", "V", np.where(given == "V", "M", given))
        letters = np.where(stacked, given, letters)
        r = np.where(stacked, np.where(given == "V", np.pi, -np.pi), rho[fl])
        a[fl] = np.where(keep, a[fl], letters)
        ang[:] = 0.0
        ang[fl] = np.where(np.abs(r) > FLAT_EDGE_RAD, np.degrees(r), 0.0)
        a[bnd & (a != "C")] = "B"
        return a, ang
    ff = flat_foldable_vertices(surface)
    E = surface.edges
    mv = np.isin(a, ("M", "V")) & ~bnd
    sign = np.where(a == "V", 1.0, -1.0)
    missing = mv & ~(np.isfinite(ang) & (ang != 0))
    can = ff[E[:, 0]] & ff[E[:, 1]]
    ang = np.where(missing & can, 180.0 * sign, ang)
    wrong = mv & np.isfinite(ang) & (ang != 0) & (np.sign(ang) != sign)
    ang = np.where(wrong, -ang, ang)
    other = ~mv & ~np.isfinite(ang)
    ang[other] = 0.0
    ang[np.isin(a, ("B", "F"))] = 0.0
    return a, ang


def letter_rewrites(surface):
    """What a writer changes in the M/V letters of ``surface`` (:func:`meaningful_edge_data`):
    ``(n, why)``, the number of edges whose M or V letter is written otherwise (or that get
    one), and a sentence saying so and why ('' when n is 0)."""
    given = np.asarray(surface.assignment, dtype="<U1")
    written = meaningful_edge_data(surface)[0]
    mv_g, mv_w = np.isin(given, ("M", "V")), np.isin(written, ("M", "V"))
    changed = (given != written) & (mv_g | mv_w)
    n = int(changed.sum())
    if n == 0:
        return 0, ""
    swap = changed & mv_g & mv_w
    head = f"{n} M/V letter{'s' if n > 1 else ''} rewritten"
    tail = "the letters written are those of the folded geometry (valley: fold angle > 0)"
    if int(swap.sum()) == n == int((mv_g & mv_w).sum()):
        return n, (f"{head}, M and V swapped on every crease: the file names mountain and "
                   f"valley as seen from the other side of its panels; {tail}")
    parts = []
    for mask, words in ((swap, "M and V swapped (folded against the letter in this state)"),
                        (changed & mv_g & (written == "F"), "M/V to F (flat in this state)"),
                        (changed & mv_g & (written == "B"), "M/V to B (on the border)"),
                        (changed & ~mv_g, "given no M or V, now the fold's own")):
        if mask.any():
            parts.append(f"{int(mask.sum())} {words}")
    return n, f"{head}: {', '.join(parts)}; {tail}"



def write_fold(surface, path=None, *, frames=None, extra=None, frame_unit=None):
    """Write a Surface as a FOLD dict (and as a ``.fold`` JSON file when ``path`` is given).

    Parameters
    ----------
    surface : Surface
        Its ``metadata["fold"]`` keys are written back (see the module docstring for
        which per-element keys survive a change of topology).
    path : str or os.PathLike, optional
        Written atomically: to a temporary file in the same folder, then ``os.replace``.
    frames : sequence of (V, 3) arrays or Surfaces, optional
        A motion, written as ``file_frames``: each frame has ``frame_parent`` 0,
        ``frame_inherit`` true, ``frame_classes`` ``["foldedForm"]``, its own
        ``vertices_coords``, ``edges_assignment`` and ``edges_foldAngle`` (the letters and
        dihedral angles of that state, degrees, in the written edge order; ``null`` for
        non-panel edges; a frame whose letters swap M and V against the key frame says so
        in ``frame_description``). A flat key frame's creases without a target get the
        last frame's angles.
        Replaces any ``file_frames`` kept from a file.
    extra : dict, optional
        Additional keys, e.g. ``{"edges_origami:weight": w}``. Values may be numpy
        arrays. Per-element arrays are aligned with the Surface: ``vertices_*`` with
        ``surface.vertices``, ``faces_*`` with ``surface.panels`` and ``edges_*`` with
        ``surface.edges`` (the writer reorders them into the written edge order; non-panel
        edges get ``null``). Overrides keys of the same name from ``metadata["fold"]``.
    frame_unit : str, optional
        One of :data:`UNITS`; default: the file's ``frame_unit``, if any.

    Returns
    -------
    dict
        The FOLD data (JSON-ready).
    """
    if not isinstance(surface, Surface):
        raise FileFormatError(f"write_fold expects a Surface, got {type(surface).__name__}")
    meta = surface.metadata.get("fold") or {}
    layout = surface.metadata.get(LAYOUT_KEY) or {}
    V = surface.n_vertices
    X = np.asarray(surface.vertices, dtype=float)
    dropped = []

    same_vertices = bool(layout) and layout.get("n_vertices") == V
    dim = 3
    if not np.any(X[:, 2] != 0) and not (same_vertices and layout.get("dim") == 3):
        dim = 2

    # ---- edges: the file's order when the edge set is unchanged, else Surface.edges order
    E = surface.edges
    file_edges = layout.get("edges_vertices") if same_vertices else None
    nonpanel = [list(r) for r in (layout.get("nonpanel_edges") or [])] if same_vertices else []
    same_edges = bool(file_edges) and layout.get("edge_digest") == _edge_digest(surface)
    if same_edges:
        out_edges = [list(map(int, e)) for e in file_edges]
        emap = _match_edges(surface, out_edges)
        np_set = {int(r[0]) for r in nonpanel}
        if any((emap[i] < 0) != (i in np_set) for i in range(len(out_edges))) or \
                np.count_nonzero(emap >= 0) != len(E):
            same_edges = False  # e.g. the file did not list every panel edge
    if same_edges:
        np_data = {int(r[0]): r for r in nonpanel}
    else:
        out_edges = E.tolist()
        emap = np.arange(len(E), dtype=np.int64)
        np_data = {}
        if nonpanel:
            keep = []
            for r in nonpanel:
                u, v = int(r[1]), int(r[2])
                if 0 <= u < V and 0 <= v < V and u != v and \
                        _match_edges(surface, [[u, v]])[0] < 0:
                    keep.append(r)
            for r in keep:
                np_data[len(out_edges)] = r
                out_edges.append([int(r[1]), int(r[2])])
            emap = np.concatenate([emap, np.full(len(keep), -1, dtype=np.int64)])
    n_out = len(out_edges)
    panel_rows = emap >= 0

    assignment = [""] * n_out
    angles = [None] * n_out
    # what the file says is what the geometry (or, flat, the target) means; the design's
    # own letters, where they differ, stay in edges_origami:assignment
    sa, sf = meaningful_edge_data(surface)
    if frames is not None and len(frames) and surface.is_flat:
        # a flat key frame's creases without a target: the motion's last state is the target
        gap = np.isin(sa, ("M", "V")) & ~np.isfinite(sf)
        if gap.any():
            last = frames[-1]
            last = last if isinstance(last, Surface) else \
                surface.with_vertices(np.asarray(last, dtype=float).reshape(-1, 3)
                                      if np.asarray(last).shape[-1] == 3 else
                                      np.column_stack([np.asarray(last, float),
                                                       np.zeros(len(last))]))
            sf = np.where(gap, np.degrees(last.fold_angles), sf)
    if np.any(sa != surface.assignment) and \
            not (extra and "edges_" + PREFIX + "assignment" in extra):
        extra = dict(extra or {})
        extra["edges_" + PREFIX + "assignment"] = [str(x) for x in surface.assignment]
    for i in range(n_out):
        e = int(emap[i])
        if e >= 0:
            assignment[i] = str(sa[e])
            a = float(sf[e])
            angles[i] = None if math.isnan(a) else a
        else:
            r = np_data[i]
            assignment[i] = str(r[3])
            angles[i] = None if r[4] is None else float(r[4])

    same_faces = bool(layout) and layout.get("faces_from_file", False) and same_vertices and \
        layout.get("panel_digest") == _panel_digest(surface)

    # ---- header
    spec = 1.1
    if any(a in ("C", "J") for a in assignment):
        spec = 1.2
    old = meta.get("file_spec")
    if _is_num(old) and 1.1 <= float(old) <= 1.2:
        spec = max(spec, float(old))
    from .. import __version__
    out = {"file_spec": spec, "file_creator": f"freecad-origami {__version__}"}
    for key in ("file_author", "file_title", "file_description"):
        if key in meta:
            out[key] = meta[key]
    classes = list(meta.get("file_classes") or ["singleModel"])
    if frames is not None and len(frames) and "animation" not in classes:
        classes.append("animation")
    out["file_classes"] = classes
    out["file_" + PREFIX + "version"] = __version__
    if "frame_title" in meta:
        out["frame_title"] = meta["frame_title"]
    elif surface.name and surface.name != meta.get("file_title"):
        out["frame_title"] = surface.name
    out["frame_classes"] = list(meta.get("frame_classes") or
                                (["creasePattern"] if dim == 2 else ["foldedForm"]))
    attrs = [a for a in (meta.get("frame_attributes") or []) if a not in ("2D", "3D")]
    out["frame_attributes"] = [f"{dim}D"] + attrs
    if frame_unit is not None:
        if frame_unit not in UNITS:
            raise FileFormatError(f"write_fold: frame_unit {frame_unit!r} is not a FOLD unit "
                                  f"({', '.join(UNITS)})")
        out["frame_unit"] = frame_unit
    elif "frame_unit" in meta:
        out["frame_unit"] = meta["frame_unit"]

    # ---- geometry and edge data
    out["vertices_coords"] = (X[:, :2] if dim == 2 else X).tolist()
    out["edges_vertices"] = out_edges
    out["edges_assignment"] = assignment
    if any(a is not None for a in angles) or layout.get("has_fold_angle", False) or \
            any(a in ("M", "V") for a in assignment):
        out["edges_foldAngle"] = angles
    out["faces_vertices"] = [p.tolist() for p in surface.panels]

    # ---- keys kept from the file
    # faces_edges and edges_faces always (tools such as fold-convert --flat-fold need them)
    derived = [k for k in DERIVED_KEYS if k in meta or k in ("faces_edges", "edges_faces")]
    for key, v in meta.items():
        if key in out or key in DERIVED_KEYS or key in HELD_KEYS or key == "file_frames" \
                or key in _LINK_KEYS or key == "file_creator":
            continue
        if key == "file_spec":
            continue
        if key.startswith("vertices_"):
            ok = same_vertices and (not isinstance(v, list) or len(v) == V)
        elif key.startswith("edges_") or key == "edgeOrders":
            ok = same_edges and (key == "edgeOrders" or not isinstance(v, list)
                                 or len(v) == n_out)
        elif key.startswith("faces_") or key == "faceOrders":
            ok = same_faces and (key == "faceOrders" or not isinstance(v, list)
                                 or len(v) == surface.n_panels)
        else:
            ok = True
        if ok:
            out[key] = v
        else:
            dropped.append(key)
    if derived:
        out.update(_derived_topology(surface, out_edges, emap, derived))

    if extra:
        out.update(_extra_keys(surface, extra, emap, n_out))

    # ---- frames
    if frames is not None:
        out["file_frames"] = [_motion_frame(surface, fr, i, emap, assignment)
                              for i, fr in enumerate(frames)]
    elif "file_frames" in meta:
        if same_vertices and (same_edges or not layout.get("edges_vertices")) and \
                (same_faces or not layout.get("faces_from_file")):
            out["file_frames"] = meta["file_frames"]
        else:
            dropped.append("file_frames")
    if dropped:
        warnings.warn(
            f"write_fold: the surface's topology differs from the file it was read from; "
            f"dropped per-element keys that no longer match: {', '.join(sorted(dropped))}",
            OrigamiWarning, stacklevel=2)
    _check_nesting(out, os.fspath(path) if path is not None else "write_fold")
    out = _jsonable(out, "write_fold")
    if path is not None:
        atomic_write_text(path, _dumps(out))
    return out


def _derived_topology(surface, out_edges, emap, keys):
    """Recompute derived FOLD topology keys for the written faces and edges."""
    res = {}
    E = len(surface.edges)
    inv = np.full(E, -1, dtype=np.int64)
    rows = np.flatnonzero(emap >= 0)
    inv[emap[rows]] = rows
    H = surface.halfedges
    hp = surface.halfedge_panel
    twin = surface.halfedge_twin
    he_out = inv[surface.halfedge_edge] if len(H) else np.zeros(0, dtype=np.int64)
    off = surface.panel_offsets
    if "faces_edges" in keys:
        res["faces_edges"] = [he_out[off[f]:off[f + 1]].tolist() for f in range(surface.n_panels)]
    if "faces_faces" in keys:
        across = np.where(twin >= 0, hp[np.maximum(twin, 0)], -1)
        res["faces_faces"] = [[None if g < 0 else int(g) for g in across[off[f]:off[f + 1]]]
                              for f in range(surface.n_panels)]
    if "edges_faces" in keys:
        ep = surface.edge_panels
        ef = []
        for i, (u, v) in enumerate(out_edges):
            e = int(emap[i])
            if e < 0:
                ef.append([])
                continue
            left, right = int(ep[e, 0]), int(ep[e, 1])
            if u > v:
                left, right = right, left
            ef.append([None if left < 0 else left, None if right < 0 else right])
        res["edges_faces"] = ef
    if any(k in keys for k in ("vertices_vertices", "vertices_edges", "vertices_faces")):
        prev = surface.halfedge_prev
        key_of = {}
        for i, (u, v) in enumerate(out_edges):
            key_of[(min(u, v), max(u, v))] = i
        extra_nb = {}
        for i in np.flatnonzero(emap < 0):
            u, v = out_edges[int(i)]
            extra_nb.setdefault(u, []).append(v)
            extra_nb.setdefault(v, []).append(u)
        vv, ve, vf = [], [], []
        for v, fan in enumerate(surface.vertex_fans):
            nb = [int(H[h, 1]) for h in fan]
            fc = [int(hp[h]) for h in fan]
            if len(fan) and twin[prev[fan[-1]]] < 0:
                nb.append(int(H[prev[fan[-1]], 0]))
                fc.append(None)
            nb += extra_nb.get(v, [])
            vv.append(nb)
            ve.append([key_of[(min(v, w), max(v, w))] for w in nb])
            vf.append(fc)
        if "vertices_vertices" in keys:
            res["vertices_vertices"] = vv
        if "vertices_edges" in keys:
            res["vertices_edges"] = ve
        if "vertices_faces" in keys:
            res["vertices_faces"] = vf
    return res


def _extra_keys(surface, extra, emap, n_out):
    if not isinstance(extra, dict):
        raise FileFormatError(f"write_fold: extra must be a dict, got {type(extra).__name__}")
    res = {}
    counts = {"vertices_": surface.n_vertices, "faces_": surface.n_panels,
              "edges_": len(surface.edges)}
    for key, v in extra.items():
        if not isinstance(key, str):
            raise FileFormatError(f"write_fold: extra key {key!r} is not a string")
        if key in HELD_KEYS or key in DERIVED_KEYS:
            raise FileFormatError(f"write_fold: extra may not set {key!r} (written from the "
                                  f"surface)")
        if isinstance(v, np.ndarray):
            v = v.tolist()
        for prefix, n in counts.items():
            if key.startswith(prefix) and isinstance(v, (list, tuple)):
                if len(v) != n:
                    raise FileFormatError(
                        f"write_fold: extra key {key!r} has {len(v)} entries, the surface has "
                        f"{n} {prefix[:-1]}")
                if prefix == "edges_":
                    v = [None if e < 0 else v[int(e)] for e in emap[:n_out]]
        res[key] = v
    return res


def _motion_frame(surface, fr, i, emap, key_letters):
    if isinstance(fr, Surface):
        Xk = np.asarray(fr.vertices, dtype=float)
    else:
        try:
            Xk = np.asarray(fr, dtype=float)
        except (TypeError, ValueError):
            raise FileFormatError(f"write_fold: frames[{i}] is not a (V, 3) array") from None
    if Xk.ndim == 2 and Xk.shape[1] == 2:
        Xk = np.column_stack([Xk, np.zeros(len(Xk))])
    if Xk.shape != (surface.n_vertices, 3):
        raise FileFormatError(f"write_fold: frames[{i}] has shape {Xk.shape}, expected "
                              f"({surface.n_vertices}, 3)")
    if not np.isfinite(Xk).all():
        raise FileFormatError(f"write_fold: frames[{i}] has non-finite coordinates")
    st = fr if isinstance(fr, Surface) and fr.panels is surface.panels else \
        surface.with_vertices(Xk)
    # the frame's own letters and angles, from its geometry (a motion can be the mirror
    # image of the key frame's assignment: then the letters say so)
    la, lang = meaningful_edge_data(st)
    ang = [None if e < 0 else float(lang[e]) for e in emap]
    letters = [key_letters[j] if e < 0 else str(la[e]) for j, e in enumerate(emap)]
    out = {"frame_classes": ["foldedForm"], "frame_attributes": ["3D"],
           "frame_parent": 0, "frame_inherit": True,
           "vertices_coords": Xk.tolist(), "edges_assignment": letters,
           "edges_foldAngle": ang}
    swapped = sum(1 for p, q in zip(key_letters, letters)
                  if {p, q} == {"M", "V"})
    if swapped:
        out["frame_description"] = (f"mirror image of the key frame's assignment on {swapped} "
                                    f"crease(s): M and V swapped")
    return out


def _jsonable(x, where):
    """Plain JSON data (:func:`freecad_origami.results.jsonable`, strict: NaN → None, an
    infinite value or an object JSON cannot hold raises) — as a FileFormatError."""
    try:
        return jsonable(x, strict=True, where=where)
    except NotJSONable as exc:
        raise FileFormatError(str(exc)) from None


def _dumps(data):
    """JSON text: one top-level key per line, compact values (small and diff-friendly)."""
    lines = [f"  {json.dumps(k)}: {json.dumps(v, separators=(', ', ': '), allow_nan=False)}"
             for k, v in data.items()]
    return "{\n" + ",\n".join(lines) + "\n}\n"


def write_fold_data(data, path):
    """Write an already-built FOLD dict (e.g. from :func:`write_fold` plus extra frames) as a
    ``.fold`` file, atomically, in the same layout as :func:`write_fold`."""
    _check_nesting(data, os.fspath(path))
    atomic_write_text(path, _dumps(_jsonable(data, os.fspath(path))))
