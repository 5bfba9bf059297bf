"""``python -m freecad_origami …`` — the command line (see :mod:`freecad_origami.cli`)."""
import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
