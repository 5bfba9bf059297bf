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
import os
import warnings

from ..errors import FileFormatError
from .. import tolerances as tol
from .atomic import check_input_file
from .check_report import OS_MERGE_UNITS, FOLD_KEYS, Problem, CheckReport  # noqa: F401
# the checks themselves (check_fold, check_formats) are imported by check(): ``io`` imports
# this module, and reading a file (the ``info`` command) needs none of them

__all__ = ["check", "CheckReport", "Problem", "OS_MERGE_UNITS", "FOLD_KEYS"]


# ============================================================================ entry point
def check(source, *, angle_tol_degrees=tol.CHECK_ANGLE_DEG, kawasaki_tol_degrees=0.01,
          planarity_rel=tol.CHECK_PLANARITY_REL):
    """Check a file (``.fold``, ``.obj``, ``.svg``), a parsed FOLD dict or a Surface.

    A Surface is checked as the FOLD file :func:`~freecad_origami.io.fold.write_fold` would
    write for it. Returns a :class:`CheckReport`; raises
    :class:`~freecad_origami.errors.FileFormatError` when the input cannot be read at all.
    """
    from ..core.surface import Surface
    from . import fold as fold_io
    from .check_fold import _check_fold_data
    from .check_formats import _check_obj, _check_svg, _check_dxf, _check_step
    opts = dict(angle_tol=float(angle_tol_degrees), kaw_tol=float(kawasaki_tol_degrees),
                plan_rel=float(planarity_rel))
    if isinstance(source, Surface):
        from .fold_write import write_fold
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
