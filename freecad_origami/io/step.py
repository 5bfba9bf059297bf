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


from .atomic import atomic_path
from ..errors import FileFormatError, OrigamiError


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


def _sew_tolerance(P):
    return 1e-7 * P.scale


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
    out = []
    for k, P in enumerate(_solid_list(solids)):
        label = P.name or f"solid {k}"
        X = P.vertices
        sew = BRepBuilderAPI_Sewing(_sew_tolerance(P))
        for f in P.faces:
            wire = cq.Wire.makePolygon([cq.Vector(*map(float, X[i])) for i in f], close=True)
            face = cq.Face.makeFromWires(wire)
            sew.Add(face.wrapped)
        sew.Perform()
        sewn = sew.SewedShape()
        exp = TopExp_Explorer(sewn, TopAbs_SHELL)
        shells = []
        while exp.More():
            shells.append(TopoDS.Shell_s(exp.Current()))
            exp.Next()
        if len(shells) != 1:
            raise OrigamiError(f"{label}: sewing its faces gave {len(shells)} shells")
        shell = cq.Shell(shells[0])
        if not shell.Closed():
            raise OrigamiError(f"{label}: its faces do not form a closed shell")
        solid = cq.Solid(ShapeFix_Solid().SolidFromShell(shells[0]))
        if not solid.isValid():
            raise OrigamiError(f"{label}: OpenCASCADE reports an invalid solid")
        if abs(solid.Volume() - P.volume) > 1e-6 * max(abs(P.volume), 1e-300):
            raise OrigamiError(f"{label}: OpenCASCADE volume {solid.Volume():.9g} differs "
                               f"from the polyhedron's {P.volume:.9g}")
        out.append(solid)
    return out


def write_step(solids, path):
    """Write the polyhedra as one compound of solids to a STEP file (cadquery/OCP).

    Returns the number of solids written.
    """
    cq = _import_cadquery()
    cs = polyhedra_to_cadquery(solids)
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
