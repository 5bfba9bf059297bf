"""Atomic file output, transactions of several outputs, and checks on input files.

Every writer of the package goes through :func:`atomic_path` (for libraries that write to a
file name, like ezdxf or cadquery) or :func:`atomic_write_text`. The temporary file lives in
the target's folder (so ``os.replace`` is atomic) and gets the permissions a plain ``open``
would give (``mkstemp`` alone makes it private, 0600).

Transactions
    Inside ``with transaction():`` (the command line opens one per command) a finished
    output is *staged*: its temporary file stays until the block ends without an exception,
    and only then are all staged files renamed onto their targets, one after the other. If
    the block fails, every staged temporary is removed and no target is touched, so the
    outputs of one command appear together or not at all. Writing the same path twice in
    one transaction keeps the last version. :func:`remove_on_commit` stages the removal of
    an old output the same way: done after the renames, only when the block succeeds.

Temporary names
    A temporary is named ``.NAME.<random>.origami-tmp`` beside ``NAME``. A run killed
    between writing and renaming leaves such a file behind; the next write of ``NAME``
    removes the leftovers of ``NAME`` that are older than :data:`STALE_SECONDS` (a younger
    one may belong to a run still in progress).

Input files
    :func:`check_input_file` refuses what is not a regular file (a folder, ``/dev/zero``, a
    FIFO, a socket) before a reader opens it: reading those never ends or fills memory.
"""
from __future__ import annotations

import contextlib
import os
import stat
import threading
import time

from ..errors import FileFormatError

#: suffix of every temporary this module creates
TMP_SUFFIX = ".origami-tmp"
#: a leftover temporary older than this (seconds) is removed by the next write of its target
STALE_SECONDS = 600.0
#: largest input file read (bytes); crease patterns are kilobytes to a few tens of megabytes
MAX_INPUT_BYTES = 1 << 30

_state = threading.local()


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _stack():
    if not hasattr(_state, "stack"):
        _state.stack = []
    return _state.stack


def _remove_stale(folder, base):
    """Remove ``.base.*.origami-tmp`` leftovers older than STALE_SECONDS."""
    import glob                      # writing only: reading a file does not pay for it
    now = time.time()
    stem = os.path.join(glob.escape(folder), glob.escape("." + base + "."))
    # this module's temporaries, and the ``.NAME.xxxxxxxx.tmp`` of its earlier versions
    for old in glob.glob(stem + "*" + TMP_SUFFIX) + glob.glob(stem + "?" * 8 + ".tmp"):
        with contextlib.suppress(OSError):
            if now - os.lstat(old).st_mtime > STALE_SECONDS:
                os.unlink(old)


def _check_target(path):
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise FileFormatError(f"{path}: cannot write the file: the folder {folder} does not "
                              f"exist")
    if os.path.isdir(path):
        raise FileFormatError(f"{path}: cannot write the file: it is a folder")
    return folder


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; on success it replaces ``path`` (at the end of
    the enclosing :func:`transaction`, if any), on any exception it is removed and ``path``
    is untouched."""
    path = os.fspath(path)
    folder = _check_target(path)
    base = os.path.basename(path)
    _remove_stale(folder, base)
    import tempfile                  # (with shutil, random, bz2, lzma): writing only
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix="." + base + ".", suffix=TMP_SUFFIX)
    except OSError as exc:
        raise FileFormatError(f"{path}: cannot write the file: {exc.strerror or exc}") from exc
    os.close(fd)
    stack = _stack()
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        if stack:
            stack[-1].append((tmp, path))
        else:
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


@contextlib.contextmanager
def transaction():
    """Stage every output written inside the block; rename them all when the block
    succeeds, remove them all when it raises (see the module docstring). Nested
    transactions join the outermost one."""
    stack = _stack()
    if stack:                    # nested: the outer transaction commits
        yield
        return
    staged = []
    stack.append(staged)
    try:
        yield
    except BaseException:
        stack.pop()
        for tmp, _ in staged:
            if tmp is not None:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
        raise
    stack.pop()
    last = {}
    for tmp, path in staged:     # the same target written twice: the last version wins
        prev = last.get(os.path.abspath(path))
        if prev is not None:
            with contextlib.suppress(OSError):
                os.unlink(prev)
        last[os.path.abspath(path)] = tmp
    # a removal staged by remove_on_commit (tmp None) that a later write replaced is dropped
    removals = [path for tmp, path in staged
                if tmp is None and last.get(os.path.abspath(path), 0) is None]
    staged = [(tmp, path) for tmp, path in staged if tmp is not None]
    todo = [(tmp, path) for tmp, path in staged if last.get(os.path.abspath(path)) == tmp]
    for i, (tmp, path) in enumerate(todo):
        try:
            os.replace(tmp, path)
        except OSError as exc:
            for t, _ in todo[i:]:
                with contextlib.suppress(OSError):
                    os.unlink(t)
            raise FileFormatError(f"{path}: cannot write the file: "
                                  f"{exc.strerror or exc}") from exc
    for path in removals:        # after every new file is in place
        try:
            os.unlink(path)
        except FileNotFoundError:
            pass
        except OSError as exc:
            raise FileFormatError(f"{path}: cannot remove the old file: "
                                  f"{exc.strerror or exc}") from exc


def remove_on_commit(path):
    """Remove the file ``path``: at the end of the enclosing :func:`transaction` if there is
    one (and only if it succeeds; a later write of ``path`` in it cancels the removal), else
    now. A missing file is no error."""
    path = os.fspath(path)
    stack = _stack()
    if stack:
        stack[-1].append((None, path))
        return
    with contextlib.suppress(FileNotFoundError):
        os.unlink(path)


def check_input_file(path, label=None, *, missing_ok=False):
    """Raise :class:`FileFormatError` unless ``path`` is an existing regular file of at most
    :data:`MAX_INPUT_BYTES` (symbolic links are followed). ``missing_ok``: a path that cannot
    be looked up passes (the caller's own open reports it)."""
    label = label or os.fspath(path)
    try:
        st = os.stat(path)
    except OSError as exc:
        if missing_ok:
            return None
        raise FileFormatError(f"{label}: cannot read the file: {exc.strerror or exc}") from None
    if stat.S_ISDIR(st.st_mode):
        raise FileFormatError(f"{label}: cannot read the file: it is a folder")
    if not stat.S_ISREG(st.st_mode):
        kind = ("a FIFO (named pipe)" if stat.S_ISFIFO(st.st_mode) else
                "a character device" if stat.S_ISCHR(st.st_mode) else
                "a block device" if stat.S_ISBLK(st.st_mode) else
                "a socket" if stat.S_ISSOCK(st.st_mode) else "a special file")
        raise FileFormatError(f"{label}: cannot read the file: it is {kind}, not a regular "
                              f"file")
    if st.st_size > MAX_INPUT_BYTES:
        raise FileFormatError(f"{label}: the file is {st.st_size / 2**20:.0f} MiB, larger "
                              f"than the {MAX_INPUT_BYTES >> 20} MiB this reader accepts")
    return st


def read_input_bytes(path, label=None):
    """The bytes of the input file ``path`` after :func:`check_input_file`; an unreadable
    file raises :class:`FileFormatError` naming ``label`` (default: the path)."""
    label = label or os.fspath(path)
    check_input_file(path, label)
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError as exc:
        raise FileFormatError(f"{label}: cannot read the file: {exc.strerror or exc}") from exc
