"""Link this checkout into FreeCAD's user Mod folder as ``Origami``.

Run it with FreeCAD's interpreter, so the Mod folder is the one FreeCAD uses (it depends on
HOME and, on 1.1, on the FreeCAD version)::

    freecadcmd tools/link_mod.py            # FreeCAD 0.20 / 1.x
    python3 tools/link_mod.py               # any Python that can import FreeCAD
                                            # (/usr/lib/freecad-python3/lib is tried)

The Mod folder is resolved with ``FreeCAD.getUserAppDataDir() + "Mod"``, never hard-coded.
Idempotent: a correct link is left alone, a wrong link is replaced; a real folder or file
named ``Origami`` is never touched (error), except a copy made by this script.

``ORIGAMI_MOD_INSTALL=copy`` installs a COPY of the checkout instead of a link, the way the
Addon Manager installs a workbench (its own folder in the Mod folder, no link back): the
files of the checkout without ``.git``, ``.venv``, ``out``, ``test-output`` and caches; a
previous copy (marked by a file ``.origami-mod-copy``) or link is replaced.

Output: one line ``ORIGAMI_MOD_PATH=<path>`` (FreeCAD 1.0 prints its banner *after* a
script's output, so callers look for the marker, never at the last line); with
``ORIGAMI_MOD_PATH_FILE=<file>`` the path is also written to that file.
Once linked, FreeCAD puts ``<Mod>/Origami`` on ``sys.path``, so ``import freecad_origami``
works inside FreeCAD and the workbench loads from ``Init.py`` / ``InitGui.py``.
Environment: ``ORIGAMI_LINK_NAME`` overrides the link name (default ``Origami``).
"""
import os
import sys

LINK_NAME = os.environ.get("ORIGAMI_LINK_NAME", "Origami")


def _checkout_dir():
    # __file__ is defined when run as a script by python3 and by freecadcmd 0.20/1.x;
    # fall back to the working directory's checkout otherwise
    try:
        here = os.path.abspath(__file__)
        return os.path.dirname(os.path.dirname(here))
    except NameError:
        return os.getcwd()


def _import_freecad():
    try:
        import FreeCAD  # noqa: F401
    except ImportError:
        for p in ("/usr/lib/freecad-python3/lib", "/usr/lib/freecad/lib",
                  "/usr/local/lib/freecad/lib"):
            if os.path.isdir(p) and p not in sys.path:
                sys.path.append(p)
        import FreeCAD  # noqa: F401
    return sys.modules["FreeCAD"]


def user_mod_dir(FreeCAD):
    """FreeCAD's user Mod folder (created if needed)."""
    mod = os.path.join(FreeCAD.getUserAppDataDir(), "Mod")
    os.makedirs(mod, exist_ok=True)
    return mod


def link(target=None, name=LINK_NAME):
    """Create or fix the symlink ``<user Mod>/<name>`` → ``target``; return its path."""
    FreeCAD = _import_freecad()
    target = os.path.realpath(target or _checkout_dir())
    if not os.path.isfile(os.path.join(target, "InitGui.py")):
        raise SystemExit(f"link_mod: {target} does not look like the checkout (no InitGui.py)")
    path = os.path.join(user_mod_dir(FreeCAD), name)
    if os.path.islink(path):
        if os.path.realpath(path) == target:
            return path
        os.unlink(path)  # wrong or dangling link
    elif os.path.isdir(path) and os.path.isfile(os.path.join(path, COPY_MARK)):
        import shutil
        shutil.rmtree(path)  # a copy made by copy(): replaced by the link
    elif os.path.exists(path):
        raise SystemExit(f"link_mod: {path} exists and is not a symlink; remove it first")
    os.symlink(target, path)
    return path


COPY_MARK = ".origami-mod-copy"
COPY_IGNORE = (".git", ".venv", "out", "test-output", "__pycache__", ".pytest_cache", "*.pyc",
               "*.egg-info")


def copy(target=None, name=LINK_NAME):
    """Install a copy of the checkout as ``<user Mod>/<name>`` (what the Addon Manager
    does); replace an earlier copy or a link; return its path."""
    import shutil
    FreeCAD = _import_freecad()
    target = os.path.realpath(target or _checkout_dir())
    if not os.path.isfile(os.path.join(target, "InitGui.py")):
        raise SystemExit(f"link_mod: {target} does not look like the checkout (no InitGui.py)")
    path = os.path.join(user_mod_dir(FreeCAD), name)
    if os.path.islink(path):
        os.unlink(path)
    elif os.path.isdir(path):
        if not os.path.isfile(os.path.join(path, COPY_MARK)):
            raise SystemExit(f"link_mod: {path} exists and is not a copy made by link_mod; "
                             f"remove it first")
        shutil.rmtree(path)
    elif os.path.exists(path):
        raise SystemExit(f"link_mod: {path} exists and is not a folder; remove it first")
    tmp = path + ".partial"
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(target, tmp, symlinks=True, ignore=shutil.ignore_patterns(*COPY_IGNORE))
    with open(os.path.join(tmp, COPY_MARK), "w") as fh:
        fh.write(target + "\n")
    os.rename(tmp, path)
    return path


def main():
    mode = os.environ.get("ORIGAMI_MOD_INSTALL", "link")
    if mode not in ("link", "copy"):
        raise SystemExit(f"link_mod: ORIGAMI_MOD_INSTALL must be link or copy, not {mode!r}")
    path = copy() if mode == "copy" else link()
    out = os.environ.get("ORIGAMI_MOD_PATH_FILE")
    if out:
        with open(out, "w") as fh:
            fh.write(path + "\n")
    print(f"ORIGAMI_MOD_PATH={path}")
    sys.stdout.flush()


# freecadcmd runs a script with __name__ == "__main__" (0.20) or the file's module name (1.x)
if __name__ in ("__main__", "link_mod"):
    main()
