"""STEP output of the fabrication solids (numpy :class:`Polyhedron` objects).

Headless back end: cadquery / OCP (``pip install cadquery``; optional, imported lazily, never
inside FreeCAD — it ships its own OpenCASCADE): :func:`write_step`, :func:`read_step_volumes`,
:func:`read_step_solids`. The FreeCAD back end, built from the same polyhedra, lives in the app
layer (:mod:`freecad_origami.app.part_step`), so this io module never imports FreeCAD.

Each solid is built from its planar faces: polygon wire → planar face → sewn shell →
solid, checked with ``isValid()`` and a closed shell; one compound holds all solids.
Lengths are written as they are (the STEP unit is millimetre).

Opening the file in FreeCAD: the GUI's File → Import and ``Part.read(path)`` (or
``Part.Shape().read(path)``) read the compound fine in FreeCAD 0.20 and 1.0. FreeCAD
0.20.2's *headless* ``Import.insert`` / ``Import.open`` (``freecadcmd``) crashes with a
segmentation fault on any STEP file with more than one solid — every multi-solid compound,
not only ours (a FreeCAD bug); use ``Part.read`` there. Panels built with ``hinge_gap=0`` touch
along their hinges, and FreeCAD's shape check reports the compound as self-intersecting;
``export`` and the demo use ``hinge_gap=None`` of
:func:`freecad_origami.fabrication.thick.thick_panels` (5 % of the thickness), which keeps
them apart.
"""
from __future__ import annotations

import warnings

import numpy as np

from .atomic import atomic_path
from ..errors import FileFormatError, OrigamiError, OverlappingSolidsError
from .. import tolerances as tol


def _solid_list(solids):
    """Accept a Polyhedron, a list of them, or an object with ``.solids`` (ThickPanels)."""
    from ..fabrication.polyhedron import Polyhedron
    if isinstance(solids, Polyhedron):
        return [solids]
    if hasattr(solids, "solids") and not isinstance(solids, (list, tuple)):
        solids = solids.solids
    out = []
    for s in solids:
        if isinstance(s, Polyhedron):
            out.append(s)
        elif hasattr(s, "solid") and isinstance(s.solid, Polyhedron):   # hinge pieces
            out.append(s.solid)
        else:
            raise OrigamiError(f"not a Polyhedron: {type(s).__name__}")
    if not out:
        raise OrigamiError("no solids to write")
    return out


#: attempts to sew one solid, (vertex merge distance, sewing tolerance) relative to the solid's
#: own size; the first that gives one closed, valid shell with the right volume is kept (the
#: reasons are beside the values in :mod:`freecad_origami.tolerances`)
SEW_ATTEMPTS = tol.STEP_SEW_ATTEMPTS


def _sew_tolerance(P, rel=SEW_ATTEMPTS[0][1]):
    return rel * P.scale


def _volume_tolerance(P, sew_tol):
    """How far OpenCASCADE's volume may differ from the polyhedron's: STEP_VOLUME_REL
    relative, plus the volume swept by moving every face by the sewing tolerance (tiny
    solids)."""
    area = float(np.linalg.norm(P.face_vector_areas(), axis=1).sum())
    return tol.STEP_VOLUME_REL * abs(P.volume) + sew_tol * area


def _merged_faces(P, eps):
    """The faces of ``P`` with vertices closer than ``eps`` merged (faces left with fewer
    than 3 vertices dropped)."""
    X = np.asarray(P.vertices, dtype=float)
    if eps <= 0:
        return X, [list(f) for f in P.faces]
    rep = np.arange(len(X))
    for i in range(len(X)):
        if rep[i] == i:
            close = np.flatnonzero(np.linalg.norm(X[i + 1:] - X[i], axis=1) <= eps) + i + 1
            rep[close[rep[close] == close]] = i
    faces = []
    for f in P.faces:
        g = [int(rep[v]) for v in f]
        g = [v for j, v in enumerate(g) if v != g[j - 1]]
        if len(set(g)) >= 3:
            faces.append(g)
    return X, faces


def _open_edge(P):
    """None when the faces of ``P`` form a closed, consistently oriented shell once vertices
    closer than the data's precision (``tolerances.COINCIDENT_REL`` × its size: duplicates
    from rounding) are one; else a description of the first edge without its opposite face.

    The sewing tolerances and the vertex merge of :data:`SEW_ATTEMPTS` are larger than that
    precision (they let OpenCASCADE keep a tapered panel's tiny edges): on a shell with a gap
    they would sew the gap shut and write an open solid as a closed one, so a shell is checked
    here first, on its own topology."""
    _, faces = _merged_faces(P, tol.COINCIDENT_REL * P.scale)
    directed = {}
    for i, f in enumerate(faces):
        for a, b in zip(f, f[1:] + f[:1]):
            if (a, b) in directed:
                return (f"its edge ({a}, {b}) is used twice in the same direction (faces "
                        f"{directed[(a, b)]} and {i}: non-manifold or misoriented)")
            directed[(a, b)] = i
    for (a, b), i in directed.items():
        if (b, a) not in directed:
            X = np.asarray(P.vertices, dtype=float)
            return (f"its edge ({a}, {b}) of face {i} has no opposite face: the shell is open "
                    f"(length {float(np.linalg.norm(X[a] - X[b])):.3g})")
    return None


# ------------------------------------------------------------------- cadquery
def _import_cadquery():
    try:
        import cadquery as cq
    except ImportError as exc:
        raise OrigamiError(
            "STEP export through cadquery needs the optional package cadquery "
            "(pip install cadquery); inside FreeCAD use freecad_origami.app.part_step.write_step_freecad") from exc
    return cq


def polyhedra_to_cadquery(solids):
    """cadquery ``Solid`` objects, one per polyhedron (validated)."""
    cq = _import_cadquery()
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Sewing
    from OCP.ShapeFix import ShapeFix_Solid
    from OCP.TopAbs import TopAbs_SHELL
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS
    def attempt(P, label, merge_rel, sew_rel):
        X, faces = _merged_faces(P, merge_rel * P.scale)
        tol = _sew_tolerance(P, sew_rel)
        sew = BRepBuilderAPI_Sewing(tol)
        for f in faces:
            wire = cq.Wire.makePolygon([cq.Vector(*map(float, X[i])) for i in f], close=True)
            try:
                face = cq.Face.makeFromWires(wire)
            except ValueError as exc:            # e.g. "wires not planar"
                return None, f"{label}: OpenCASCADE cannot make a face: {exc}"
            sew.Add(face.wrapped)
        sew.Perform()
        sewn = sew.SewedShape()
        exp = TopExp_Explorer(sewn, TopAbs_SHELL)
        shells = []
        while exp.More():
            shells.append(TopoDS.Shell_s(exp.Current()))
            exp.Next()
        if len(shells) != 1:
            return None, f"{label}: sewing its faces gave {len(shells)} shells"
        shell = cq.Shell(shells[0])
        if not shell.Closed():
            return None, f"{label}: its faces do not form a closed shell"
        solid = cq.Solid(ShapeFix_Solid().SolidFromShell(shells[0]))
        if not solid.isValid():
            return None, f"{label}: OpenCASCADE reports an invalid solid"
        if abs(solid.Volume() - P.volume) > _volume_tolerance(P, tol):
            return None, (f"{label}: OpenCASCADE volume {solid.Volume():.9g} differs "
                          f"from the polyhedron's {P.volume:.9g}")
        return solid, None

    out = []
    for k, P in enumerate(_solid_list(solids)):
        label = P.name or f"solid {k}"
        gap = _open_edge(P)
        if gap is not None:
            raise OrigamiError(f"{label}: its faces do not form a closed shell ({gap}); "
                               f"not sewn shut")
        reasons = []
        for merge_rel, sew_rel in SEW_ATTEMPTS:
            solid, why = attempt(P, label, merge_rel, sew_rel)
            if solid is not None:
                break
            why = why[len(label) + 2:]
            if why not in reasons:
                reasons.append(why)
        else:
            raise OrigamiError(f"{label}: no valid solid at any sewing tolerance "
                               f"({'; '.join(reasons)})")
        out.append(solid)
    return out


def touching_pairs(solids, touch_rel=tol.MERGE_REL, groups=None):
    """``(i, j, distance)`` of every pair of cadquery solids closer than ``touch_rel`` of
    their common bounding box's diagonal (touching or overlapping: a printer or CNC fuses
    them, FreeCAD's shape check calls the compound self-intersecting), with i < j, in order.
    Bounding boxes first, OpenCASCADE's exact distance (``BRepExtrema_DistShapeShape``) for
    the pairs whose boxes meet. ``groups[k]`` (optional): solids of one group (the convex
    pieces of one panel) touch by construction and are not paired. The one test of
    ``check`` on a STEP file and of :func:`write_step` before it writes."""
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    boxes = []
    for sol in solids:
        bb = sol.BoundingBox()
        boxes.append((bb.xmin, bb.ymin, bb.zmin, bb.xmax, bb.ymax, bb.zmax))

    def distance(i, j):
        d = BRepExtrema_DistShapeShape(solids[i].wrapped, solids[j].wrapped)
        return float(d.Value()) if d.IsDone() else None
    return close_pairs(boxes, distance, touch_rel, groups)


def close_pairs(boxes, distance, touch_rel=tol.MERGE_REL, groups=None):
    """The search of :func:`touching_pairs` for any back end (cadquery here, FreeCAD's Part
    in :mod:`freecad_origami.app.part_step`): ``boxes[k]`` the bounding box of solid k as
    ``(xmin, ymin, zmin, xmax, ymax, zmax)``, ``distance(i, j)`` the exact distance of two
    solids (None: not computed). Returns ``(i, j, distance)`` of the pairs closer than
    ``touch_rel`` of the boxes' common diagonal, i < j, in order; ``groups`` as there."""
    if len(boxes) == 0:
        return []
    B = np.array(boxes, float).reshape(-1, 6)
    size = float(np.linalg.norm(B[:, 3:].max(axis=0) - B[:, :3].min(axis=0))) or 1.0
    near_tol = touch_rel * size
    out = []
    for i in range(len(B)):
        near = np.flatnonzero(np.all(B[i + 1:, :3] <= B[i, 3:] + near_tol, axis=1) &
                              np.all(B[i + 1:, 3:] >= B[i, :3] - near_tol, axis=1)) + i + 1
        for j in near:
            j = int(j)
            if groups is not None and groups[i] == groups[j]:
                continue
            d = distance(i, j)
            if d is not None and d <= near_tol:
                out.append((i, j, float(d)))
    return out


#: what ``write_step(..., overlap=)`` does with solids that touch or overlap
OVERLAP_MODES = ("allow", "refuse", "warn")


def _overlap_message(pairs, labels):
    i, j, d = pairs[0]
    more = f"; {len(pairs) - 1} more pair(s) of solids" if len(pairs) > 1 else ""
    return f"{labels[i]} and {labels[j]} touch or overlap (distance {d:.3g}{more})"


def check_overlap_mode(overlap):
    """Refuse an ``overlap=`` that is not one of :data:`OVERLAP_MODES`."""
    if overlap not in OVERLAP_MODES:
        raise OrigamiError(f"overlap must be one of {', '.join(OVERLAP_MODES)}, "
                           f"not {overlap!r}")


def act_on_overlap(pairs, path, overlap, labels, stacklevel=2):
    """What ``overlap=`` does with the touching ``pairs`` (``labels[k]`` names solid k):
    "refuse" raises :class:`~freecad_origami.errors.OverlappingSolidsError` naming the
    first pair, "warn" warns with it, "allow" (or no pair) does nothing. Shared by both
    STEP back ends."""
    if not pairs or overlap == "allow":
        return
    msg = _overlap_message(pairs, labels)
    if overlap == "refuse":
        raise OverlappingSolidsError(f"{path}: not written: {msg}", pairs=pairs)
    warnings.warn(f"{path}: {msg}", stacklevel=stacklevel + 1)


def overlap_of_solids(solids, polys, shapes, pairs_of, path, overlap):
    """The overlap test of a STEP writer before it writes: ``shapes`` (its back end's
    solids of the polyhedra ``polys``, from ``solids``, e.g. a ThickPanels whose convex
    pieces of one panel are one group) searched by ``pairs_of(shapes, groups=)``, then
    :func:`act_on_overlap`."""
    if overlap == "allow":
        return
    groups = list(solids.panel_of) if hasattr(solids, "panel_of") else None
    act_on_overlap(pairs_of(shapes, groups=groups), path, overlap,
                   [P.name or f"solid {k}" for k, P in enumerate(polys)], stacklevel=3)


def write_step(solids, path, *, overlap="allow"):
    """Write the polyhedra as one compound of solids to a STEP file (cadquery/OCP).

    ``overlap``: what to do when two solids touch or overlap (:func:`touching_pairs`, the
    test of ``check`` on STEP files): ``"allow"`` (the library default: panels built with
    ``hinge_gap=0`` touch along their hinges by design), ``"refuse"`` (raise
    :class:`~freecad_origami.errors.OverlappingSolidsError` naming the first pair; no file
    is written) or ``"warn"`` (write, and warn with that pair). The convex pieces of one
    panel of a :class:`ThickPanels` touch by construction and are never paired.

    Returns the number of solids written.
    """
    check_overlap_mode(overlap)
    cq = _import_cadquery()
    polys = _solid_list(solids)
    cs = polyhedra_to_cadquery(polys)
    overlap_of_solids(solids, polys, cs, touching_pairs, path, overlap)
    comp = cq.Compound.makeCompound(cs)
    try:
        with atomic_path(path) as tmp:
            comp.exportStep(tmp)
    except FileFormatError:
        raise
    except Exception as exc:            # OCP raises plain exceptions
        raise FileFormatError(f"{path}: STEP export failed: {exc}") from exc
    return len(cs)


def read_step_solids(path):
    """[(volume, is_valid, closed)] of every solid in a STEP file (cadquery importer)."""
    cq = _import_cadquery()
    try:
        wp = cq.importers.importStep(str(path))
    except Exception as exc:
        raise FileFormatError(f"{path}: cannot read STEP: {exc}") from exc
    out = []
    for s in wp.solids().vals():
        closed = all(sh.Closed() for sh in s.Shells())
        out.append((float(s.Volume()), bool(s.isValid()), bool(closed)))
    return out


def read_step_volumes(path):
    """Volumes of the solids of a STEP file (cadquery importer)."""
    return [v for v, _, _ in read_step_solids(path)]
