"""FreeCAD Part shapes and STEP from the fabrication polyhedra (the app-layer twin of
:mod:`freecad_origami.io.step`, which writes the same polyhedra headless through cadquery).

Imports FreeCAD's ``Part`` lazily, so the module can be imported anywhere, but its functions
need FreeCAD (inside FreeCAD, freecadcmd, or a Python that can import FreeCAD's lib).

Importing it inside FreeCAD registers FreeCAD's STEP writer with :func:`freecad_origami.io.write`
in place of the cadquery one (which must never be imported there: it brings its own
OpenCASCADE), for polyhedra and thick panels and for any ``Part.Shape`` (:func:`register`).
"""
from __future__ import annotations

import sys

from ..errors import FileFormatError, OrigamiError
from ..io.atomic import atomic_path
from ..io.registry import Writer, is_solids, register_writer
from ..io.step import (_solid_list, _sew_tolerance, _volume_tolerance, act_on_overlap,
                       check_overlap_mode, close_pairs, overlap_of_solids)
from .. import tolerances as tol


def polyhedra_to_part_shapes(solids):
    """FreeCAD ``Part.Solid`` objects, one per polyhedron (needs FreeCAD's Part)."""
    import FreeCAD
    import Part
    out = []
    for k, P in enumerate(_solid_list(solids)):
        label = P.name or f"solid {k}"
        X = P.vertices
        faces = []
        for f in P.faces:
            pts = [FreeCAD.Vector(*map(float, X[i])) for i in f]
            faces.append(Part.Face(Part.makePolygon(pts + [pts[0]])))
        shell = Part.Shell(faces)
        shell.sewShape()
        if not shell.isClosed():
            shell = Part.makeShell(faces)
            shell.sewShape()
        if not shell.isClosed():
            raise OrigamiError(f"{label}: its faces do not form a closed shell")
        solid = Part.Solid(shell)
        if solid.Volume < 0:
            solid.reverse()
        if not solid.isValid():
            raise OrigamiError(f"{label}: FreeCAD reports an invalid solid")
        if abs(solid.Volume - P.volume) > _volume_tolerance(P, _sew_tolerance(P)):
            raise OrigamiError(f"{label}: FreeCAD volume {solid.Volume:.9g} differs from "
                               f"the polyhedron's {P.volume:.9g}")
        out.append(solid)
    return out


def part_touching_pairs(shapes, touch_rel=tol.MERGE_REL, groups=None):
    """``(i, j, distance)`` of the pairs of ``Part`` solids that touch or overlap: the test
    of :func:`freecad_origami.io.step.touching_pairs` (the same search,
    :func:`~freecad_origami.io.step.close_pairs`, and OpenCASCADE's same exact distance,
    here through ``Shape.distToShape``)."""
    boxes = []
    for sh in shapes:
        bb = sh.BoundBox
        boxes.append((bb.XMin, bb.YMin, bb.ZMin, bb.XMax, bb.YMax, bb.ZMax))

    def distance(i, j):
        try:
            return float(shapes[i].distToShape(shapes[j])[0])
        except Exception:               # OpenCASCADE found no distance: like IsDone() False
            return None
    return close_pairs(boxes, distance, touch_rel, groups)


def write_step_freecad(solids, path, overlap="allow"):
    """Write the polyhedra as one compound to STEP through FreeCAD's Part; returns the count.
    ``overlap`` ("allow", "refuse", "warn"): as in :func:`freecad_origami.io.step.write_step`
    (the convex pieces of one panel of a ThickPanels are never paired); refused, nothing is
    written."""
    import Part
    check_overlap_mode(overlap)
    polys = _solid_list(solids)
    shapes = polyhedra_to_part_shapes(polys)
    overlap_of_solids(solids, polys, shapes, part_touching_pairs, path, overlap)
    try:
        with atomic_path(path) as tmp:
            Part.makeCompound(shapes).exportStep(tmp)
    except FileFormatError:
        raise
    except Exception as exc:
        raise FileFormatError(f"{path}: STEP export failed: {exc}") from exc
    return len(shapes)


def read_step_volumes_freecad(path):
    """Volumes of the solids of a STEP file, read with FreeCAD's Part."""
    import Part
    shape = Part.Shape()
    try:
        shape.read(str(path))
    except Exception as exc:
        raise FileFormatError(f"{path}: cannot read STEP: {exc}") from exc
    return [float(s.Volume) for s in shape.Solids]


def _is_part_shape(obj):
    Part = sys.modules.get("Part")
    return Part is not None and isinstance(obj, Part.Shape)


def write_shape_step(shape, path, overlap="allow", groups=None, checked=None, labels=None):
    """Write a ``Part.Shape`` (e.g. a document object's ``Shape``) to STEP, atomically;
    returns the number of solids in it. ``overlap`` as in :func:`write_step_freecad`, on the
    first ``checked`` solids of the shape (all when None; e.g. the panels of a thick-panel
    object, not its hinge pieces), ``groups[k]`` the panel of solid k, ``labels[k]`` its
    name in the message."""
    check_overlap_mode(overlap)
    if shape.isNull():
        raise OrigamiError(f"{path}: the shape is empty: nothing to write as STEP")
    if overlap != "allow":
        solids = list(shape.Solids)[:checked]
        if labels is None:
            labels = [f"solid {k}" for k in range(len(solids))]
        act_on_overlap(part_touching_pairs(solids, groups=groups), path, overlap, labels)
    try:
        with atomic_path(path) as tmp:
            shape.exportStep(tmp)
    except FileFormatError:
        raise
    except Exception as exc:
        raise FileFormatError(f"{path}: STEP export failed: {exc}") from exc
    return len(shape.Solids)


def register():
    """Make :func:`freecad_origami.io.write` write STEP through FreeCAD's Part (idempotent):
    polyhedra and thick panels (replacing the cadquery writer) and Part shapes."""
    exts = (".step", ".stp")
    register_writer(exts, Writer("step", "polyhedra or thick panels", is_solids,
                                 write_step_freecad), replace=True)
    register_writer(exts, Writer("part-shape", "a FreeCAD Part shape", _is_part_shape,
                                 write_shape_step), replace=True)


if "FreeCAD" in sys.modules:          # inside FreeCAD (or freecadcmd): never cadquery there
    register()
