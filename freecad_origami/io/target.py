"""Read a fitting target (a CAD face) from a STEP or BREP file, headless.

:func:`read_target` tessellates the file's faces with cadquery / OCP (the optional ``step``
extra; never used inside FreeCAD, where the workbench tessellates a Part face itself) into one
:class:`~freecad_origami.core.targets.MeshTarget`. The chord error asked of the tessellation
is ``tolerances.TARGET_FILE_TESSELLATION_REL`` × the bounding-box diagonal of all the faces
read (one value for the whole target, so a tiny fillet face is not meshed by its own size),
and the faces are meshed scaled to a diagonal of ``tolerances.TARGET_MESH_SCALE`` (the mesher
is not scale invariant: a 0.01-radius sphere asked for its chord error at its own scale does
not finish). A target needing more than ``tolerances.TARGET_MAX_TRIANGLES`` triangles is
refused with one error naming the face where the budget ran out. The chord tolerance used
(in the file's units) is the target's ``mesh_tolerance``.
"""
from __future__ import annotations

import contextlib
import os
import sys

import numpy as np

from .. import tolerances as tol
from ..errors import FileFormatError, OrigamiError

__all__ = ["read_target", "TARGET_EXTENSIONS"]

#: extensions :func:`read_target` understands
TARGET_EXTENSIONS = (".step", ".stp", ".brep", ".brp")


def _cadquery():
    try:
        import cadquery as cq
    except ImportError as exc:
        raise OrigamiError("reading a STEP/BREP target needs the optional package cadquery "
                           "(pip install cadquery, the 'step' extra); inside FreeCAD select "
                           "the face instead") from exc
    return cq


@contextlib.contextmanager
def _quiet_kernel():
    """OpenCASCADE's STEP reader prints its parse errors on the process's own stdout; the
    command line reports one ``error:`` line instead, so hide the kernel's output."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved + [null]:
            os.close(fd)


def _faces(path, ext):
    cq = _cadquery()
    try:
        with _quiet_kernel():
            if ext in (".step", ".stp"):
                shapes = cq.importers.importStep(str(path)).vals()
            else:
                shapes = cq.importers.importBrep(str(path)).vals()
    except Exception as exc:           # OCP raises its own types for unreadable files
        raise FileFormatError(f"{path}: cannot read {ext[1:].upper()}: "
                              f"{str(exc).strip() or type(exc).__name__}") from None
    faces = []
    for s in shapes:
        if hasattr(s, "Faces"):
            faces.extend(s.Faces())
    return faces


def read_target(path, face=None):
    """A :class:`~freecad_origami.core.targets.MeshTarget` from the faces of a STEP/BREP file.

    ``face``: None (all faces, in the file's order, together) or the index N (0-based) of one
    face. A file that cannot be read, holds no face or has no face N raises one
    :class:`~freecad_origami.errors.FileFormatError` naming the problem."""
    from ..core.targets import MeshTarget
    p = os.fspath(path)
    ext = os.path.splitext(p)[1].lower()
    if ext not in TARGET_EXTENSIONS:
        raise FileFormatError(f"{p}: a target must be a STEP or BREP file "
                              f"({', '.join(TARGET_EXTENSIONS)}), not {ext or '(no extension)'!r}")
    if not os.path.isfile(p):
        raise FileFormatError(f"{p}: no such file")
    faces = _faces(p, ext)
    if not faces:
        raise FileFormatError(f"{p}: the file holds no face to fit to")
    if face is not None:
        if isinstance(face, bool) or not isinstance(face, (int, np.integer)):
            raise FileFormatError(f"{p}: the face index must be an integer, got {face!r}")
        if not 0 <= int(face) < len(faces):
            raise FileFormatError(f"{p}: face {int(face)} asked for, the file has "
                                  f"{len(faces)} face{'s' if len(faces) != 1 else ''} "
                                  f"(0..{len(faces) - 1})")
        faces = [faces[int(face)]]
    lo, hi = _bounds(faces)
    size = float(np.linalg.norm(hi - lo))
    if not size > 0:
        raise FileFormatError(f"{p}: the file's faces have no area to fit to")
    # meshed at a fixed scale (k), the chord error relative to the whole target
    k = tol.TARGET_MESH_SCALE / size
    deflection = tol.TARGET_FILE_TESSELLATION_REL * tol.TARGET_MESH_SCALE
    verts, tris, n = [], [], 0
    for i, f in enumerate(faces):
        index = i if face is None else int(face)
        try:
            vs, ts = _mesh(f.scale(k), deflection)
        except Exception as exc:
            raise FileFormatError(f"{p}: face {index} could not be tessellated: {exc}") from None
        if not len(ts):
            continue
        count = sum(len(t) for t in tris) + len(ts)
        if count > tol.TARGET_MAX_TRIANGLES:
            raise FileFormatError(
                f"{p}: the target face {index} is too finely curved for a mesh of at most "
                f"{tol.TARGET_MAX_TRIANGLES:,} triangles (the target needs {count:,} or more "
                f"at a chord tolerance of {deflection / k:.3g}); choose fewer faces with "
                f"--target-face or simplify the part")
        verts.append(vs / k)
        tris.append(ts + n)
        n += len(vs)
    if not tris:
        raise FileFormatError(f"{p}: the file's faces have no area to fit to")
    name = os.path.basename(p) + ("" if face is None else f" face {int(face)}")
    try:
        target = MeshTarget(np.concatenate(verts), np.concatenate(tris), name=name)
    except OrigamiError as exc:
        raise FileFormatError(f"{p}: {exc}") from None
    target.mesh_tolerance = deflection / k
    return target


def _bounds(faces):
    """(low, high) corners of the faces' joint bounding box."""
    boxes = [f.BoundingBox() for f in faces]
    lo = np.min([[b.xmin, b.ymin, b.zmin] for b in boxes], axis=0)
    hi = np.max([[b.xmax, b.ymax, b.zmax] for b in boxes], axis=0)
    return lo, hi


def _mesh(face, deflection):
    """``(vertices (n, 3), triangles (m, 3))`` of a cadquery face meshed with the ABSOLUTE
    chord error ``deflection`` (cadquery's own ``tessellate`` asks OpenCASCADE for a
    deflection relative to each edge's size, which made the error grow with the face's
    size squared)."""
    from OCP.BRepMesh import BRepMesh_IncrementalMesh
    BRepMesh_IncrementalMesh(face.wrapped, deflection, False, tol.TARGET_TESSELLATION_ANGLE)
    vs, ts = face.tessellate(deflection, tol.TARGET_TESSELLATION_ANGLE)   # reads that mesh
    V = np.array([[v.x, v.y, v.z] for v in vs], dtype=float).reshape(-1, 3)
    return V, np.asarray(ts, dtype=np.int64).reshape(-1, 3)
