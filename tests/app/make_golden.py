"""Write the golden .FCStd of the current schema (run once per release, keep the old ones):

    freecadcmd tests/app/make_golden.py      (with the checkout linked as a Mod)

The file holds three OrigamiSurface objects; test_app.TestGoldenFiles opens every file in
tests/app/golden/ and checks that the objects restore, migrate and recompute.
"""
import os

import FreeCAD

from freecad_origami.app.surface_object import SCHEMA_VERSION, make_surface_object
from freecad_origami.core.examples_basic import miura_ori


def main():
    import freecad_origami
    here = os.environ.get("ORIGAMI_GOLDEN_DIR") or os.path.join(
        os.path.realpath(freecad_origami.ROOT_DIR), "tests", "app", "golden")
    version = ".".join(FreeCAD.Version()[:2])
    path = os.path.join(here, f"surface_schema{SCHEMA_VERSION}_freecad{version}.FCStd")
    doc = FreeCAD.newDocument("Golden")
    make_surface_object(doc, miura_ori(4, 4), name="Flat")
    make_surface_object(doc, miura_ori(4, 4, fold=0.5, name="Folded"), name="Folded")
    o = make_surface_object(doc, miura_ori(2, 3, a=10, b=15, angle=70, name="Small"),
                            name="Small")
    o.SourceFile = ""
    doc.recompute()
    doc.saveAs(path)
    FreeCAD.closeDocument(doc.Name)
    print(path)


if __name__ in ("__main__", "make_golden"):
    main()
