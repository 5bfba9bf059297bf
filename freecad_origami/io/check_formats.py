"""The OBJ, SVG, DXF and STEP checks of :func:`freecad_origami.io.check.check` (a surface file
is checked as the FOLD frame it reads as; see :mod:`.check`)."""
from __future__ import annotations

import math
import os
import warnings

import numpy as np

from ..errors import FileFormatError, NoPanelsError
from .. import tolerances
from .check_report import OS_MERGE_UNITS, CheckReport, _Sink
from .check_fold import _check_frame


# ============================================================================ OBJ
def _check_obj(path, opts):
    from .obj import read_obj
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = read_obj(path)
    except NoPanelsError:
        return _check_obj_lines(path)
    return _check_surface_geometry(s, path, "OBJ", opts, nulls_ok=True)._split()


def _check_obj_lines(path):
    """An OBJ of lines only (a reciprocal figure, a graph): vertices finite, every ``l``
    index in range."""
    rep = CheckReport(path=path, format="OBJ (lines)")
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
    rep = CheckReport(path=label, format=fmt)
    # OBJ and SVG have no faces_edges / edges_faces; an OBJ's 0 angle reads as unknown
    rep.problems = [p for p in sink.problems if p.code not in ("topology", "topology-missing")
                    and not (nulls_ok and p.code == "angle-null")]
    return rep


# ============================================================================ SVG
def _check_svg(path, opts):
    """Origami Simulator's reading of an SVG: line-level checks on the drawing, then the
    surface (faces, angles, flat foldability) when the lines form one."""
    from .svg import SVG_MERGE_REL, read_svg, read_svg_segments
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
        # end points meant to coincide (drawing round-off) are one vertex: grouped with the
        # reader's own merge distance, so that a pair read_svg takes for one vertex (and
        # Origami Simulator too) is not reported as two that Origami Simulator would merge
        tree = cKDTree(pts)
        lab = np.arange(len(pts))
        for a, b in tree.query_pairs(SVG_MERGE_REL * span, output_type="ndarray"):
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
                     f"Simulator merges vertices closer than {OS_MERGE_UNITS:g} units into "
                     f"one, this program reads two (draw them as one point, or at least "
                     f"{OS_MERGE_UNITS:g} units apart, e.g. in finer user units)", kind="vertex")
        if len(pairs) > 20:
            sink.add("os-merge", f"… and {len(pairs) - 20} more pairs of vertices closer than "
                     f"{OS_MERGE_UNITS:g} user units", kind="vertex")
    if np.any(letters == "C") and not np.any(letters == "B"):
        sink.add("outline-cut", "no boundary (black) line: the outline is drawn as cut "
                 "(green), which Origami Simulator reads as slits that split the sheet; draw "
                 "the outline black", kind="file")
    rep = CheckReport(path=path, format="SVG")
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
    rep = CheckReport(path=path, format="DXF")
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
        near = tolerances.MERGE_REL * span       # what the file's digits can tell apart
        try:
            emin, emax = doc.header.get("$EXTMIN"), doc.header.get("$EXTMAX")
        except Exception:  # noqa: BLE001 - a header without the variables
            emin = emax = None
        bad = emin is None or emax is None or \
            any(abs(float(c)) >= 1e19 for c in list(emin)[:2] + list(emax)[:2]) or \
            float(emin[0]) > lo[0] + near or float(emin[1]) > lo[1] + near or \
            float(emax[0]) < hi[0] - near or float(emax[1]) < hi[1] - near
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
def _check_step(path, touch_rel=tolerances.MERGE_REL):
    """Thick-panel solids in a STEP file (read with cadquery/OCP, the optional ``step``
    extra): at least one solid, every solid valid and closed, and no two solids touching or
    overlapping (panels that touch along a hinge make the compound self-intersecting for
    FreeCAD's shape check, and a printer or CNC fuses them). Two solids "touch" when their
    distance is below ``touch_rel`` of the model's size. The bounding box is a note (the
    size to compare with the cut sheets)."""
    try:
        import cadquery as cq
        import OCP.BRepExtrema  # noqa: F401 - the distance of touching_pairs
    except ImportError:
        raise FileFormatError(f"{path}: checking STEP needs the optional package cadquery "
                              f"(pip install cadquery)") from None
    try:
        if not os.path.isfile(path):
            raise OSError("no such file")
        from .target import _quiet_kernel     # OCP prints parse errors on fd 1
        with _quiet_kernel():
            solids = cq.importers.importStep(str(path)).solids().vals()
    except Exception as exc:        # noqa: BLE001 - OCP raises plain exceptions
        raise FileFormatError(f"{path}: not a readable STEP file: {exc}") from None
    rep = CheckReport(path=path, format="STEP")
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
        from .step import touching_pairs
        B = np.array(boxes, float)
        lo, hi = B[:, :3].min(axis=0), B[:, 3:].max(axis=0)
        touching = [(i, j) for i, j, _ in touching_pairs(solids, touch_rel)]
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
