"""FreeCAD Part shapes and STEP from the fabrication polyhedra (the app-layer twin of
:mod:`freecad_origami.io.step`, which writes the same polyhedra headless through cadquery).

Imports FreeCAD's ``Part`` lazily, so the module can be imported anywhere, but its functions
need FreeCAD (inside FreeCAD, freecadcmd, or a Python that can import FreeCAD's lib).
"""
from __future__ import annotations

from ..errors import FileFormatError, OrigamiError
from ..io.atomic import atomic_path
from ..io.step import _solid_list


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
        if abs(solid.Volume - P.volume) > 1e-6 * max(abs(P.volume), 1e-300):
            raise OrigamiError(f"{label}: FreeCAD volume {solid.Volume:.9g} differs from "
                               f"the polyhedron's {P.volume:.9g}")
        out.append(solid)
    return out


def write_step_freecad(solids, path):
    """Write the polyhedra as one compound to STEP through FreeCAD's Part; returns the count."""
    import Part
    shapes = polyhedra_to_part_shapes(solids)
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
