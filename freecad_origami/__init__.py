"""freecad-origami: design of infinitesimally and finitely flexible origami.

The math layers (``core``, ``io``, ``fabrication``) never import FreeCAD; the
FreeCAD layers (``app``, ``gui``) are thin shells around them.
"""
import os

__version__ = "0.1.0"

#: folder of this package; FreeCAD's Init files take paths from here (``__file__``
#: is undefined inside Init.py / InitGui.py)
PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))
#: the checkout / Mod folder holding Init.py, InitGui.py and resources/
ROOT_DIR = os.path.dirname(PACKAGE_DIR)
RESOURCES_DIR = os.path.join(ROOT_DIR, "resources")
if not os.path.isdir(RESOURCES_DIR):  # installed as a wheel: resources ship inside the package
    RESOURCES_DIR = os.path.join(PACKAGE_DIR, "resources")
ICONS_DIR = os.path.join(RESOURCES_DIR, "icons")

from .errors import (  # noqa: E402
    OrigamiError, InvalidSurfaceError, FileFormatError, SolverError, OrigamiWarning,
)
