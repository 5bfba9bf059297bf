"""Atomic file output: a file is either written whole or left as it was.

Every writer of the package goes through :func:`atomic_path` (for libraries that write to a
file name, like ezdxf or cadquery) or :func:`atomic_write_text`. The temporary file lives in
the target's folder (so ``os.replace`` is atomic) and gets the permissions a plain ``open``
would give (``mkstemp`` alone makes it private, 0600).
"""
from __future__ import annotations

import contextlib
import os
import tempfile

from ..errors import FileFormatError


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; on success it replaces ``path``, on any
    exception it is removed and ``path`` is untouched."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix="." + os.path.basename(path) + ".",
                                   suffix=".tmp")
    except OSError as exc:
        raise FileFormatError(f"{path}: cannot write the file: {exc.strerror or exc}") from exc
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
        tmp = None
    except OSError as exc:
        raise FileFormatError(f"{path}: cannot write the file: {exc.strerror or exc}") from exc
    finally:
        if tmp is not None and os.path.exists(tmp):
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def atomic_write_text(path, text):
    """Write ``text`` (UTF-8, ``\\n`` newlines) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
