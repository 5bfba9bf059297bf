"""Readers and writers of the file formats origami users exchange.

:func:`read` and :func:`write` dispatch on the file extension (case-insensitive):

=========  ============================  ===========================
extension  read                          write
=========  ============================  ===========================
``.fold``  :func:`.fold.read_fold`       :func:`.fold.write_fold`
``.obj``   :func:`.obj.read_obj`         :func:`.obj.write_obj`
``.svg``   :func:`.svg.read_svg`         —
=========  ============================  ===========================

Submodules are imported lazily, so importing :mod:`freecad_origami.io` is cheap.
Every problem with a file raises :class:`~freecad_origami.errors.FileFormatError`.
"""
import os

from ..errors import FileFormatError
# the validator (cheap to import: numpy only at module level); ``io.check`` is the function
from .check import check  # noqa: E402,F401

#: extensions :func:`read` understands
READ_EXTENSIONS = (".fold", ".obj", ".svg")
#: extensions :func:`write` understands
WRITE_EXTENSIONS = (".fold", ".obj")


def _extension(path):
    try:
        p = os.fsdecode(os.fspath(path))
    except TypeError:
        raise FileFormatError(f"expected a file path, got {type(path).__name__}") from None
    return p, os.path.splitext(p)[1].lower()


def read(path, frame=None, *, snap=False):
    """Read a ``.fold``, ``.obj`` or ``.svg`` file as a Surface.

    ``frame`` selects a FOLD frame (0 = top level, ``k`` = ``file_frames[k-1]``); the
    other formats have one frame only, so ``frame`` must be None or 0 for them.
    ``snap`` (SVG only): make nearly flat-foldable vertices exactly flat-foldable
    (see :func:`.svg.read_svg`).
    """
    p, ext = _extension(path)
    if ext == ".fold":
        from .fold import read_fold
        return read_fold(p, frame=frame)
    if ext not in READ_EXTENSIONS:
        raise FileFormatError(f"{p}: unknown file extension {ext or '(none)'!r}; readable: "
                              f"{', '.join(READ_EXTENSIONS)}")
    if frame not in (None, 0):
        raise FileFormatError(f"{p}: {ext} files have a single frame, frame {frame!r} "
                              f"requested")
    if ext == ".obj":
        from .obj import read_obj
        return read_obj(p)
    from .svg import read_svg
    return read_svg(p, snap=snap)


def write(surface, path, **kw):
    """Write a Surface to a ``.fold`` or ``.obj`` file; keyword arguments go to the writer
    (:func:`.fold.write_fold`: ``frames``, ``extra``, ``frame_unit``;
    :func:`.obj.write_obj`: ``crease_pattern``). Returns what the writer returns (the
    FOLD dict for ``.fold``, None for ``.obj``)."""
    p, ext = _extension(path)
    if ext == ".fold":
        from .fold import write_fold
        return write_fold(surface, p, **kw)
    if ext == ".obj":
        from .obj import write_obj
        return write_obj(surface, p, **kw)
    raise FileFormatError(f"{p}: cannot write {ext or 'files without an extension'!r}; "
                          f"writable: {', '.join(WRITE_EXTENSIONS)}")
