"""The FreeCAD part of the demo: run with ``freecadcmd scripts/demo_freecad.py`` (headless).

Builds one document from the library's examples through the workbench's document objects —
a designed shaky snub dodecahedron, a folded Miura with its thick panels and its crease
pattern — recomputes it, saves ``$ORIGAMI_DEMO_OUT/origami-demo.FCStd`` and prints one JSON line.
"""
import json
import os
import sys

root = os.environ["ORIGAMI_ROOT"]
out = os.environ["ORIGAMI_DEMO_OUT"]
if root not in sys.path:
    sys.path.insert(0, root)

import FreeCAD  # noqa: E402

from freecad_origami.core.generators import make_example  # noqa: E402
from freecad_origami.app.surface_object import make_surface_object  # noqa: E402
from freecad_origami.app.design_object import make_design_object, solve  # noqa: E402
from freecad_origami.app.thick_object import make_thick_panels  # noqa: E402
from freecad_origami.app.crease_pattern_object import make_crease_pattern  # noqa: E402

result = {}
try:
    doc = FreeCAD.newDocument("OrigamiDemo")
    snub = make_surface_object(doc, make_example("snub-dodecahedron"), name="Snub")
    design = make_design_object(doc, base=snub, name="ShakySnub")
    solve(design)
    miura = make_surface_object(doc, make_example("miura-folded"), name="MiuraFolded")
    thick = make_thick_panels(doc, miura, thickness=0.04, rho_max=150.0)
    cp = make_crease_pattern(doc, miura)
    doc.recompute()
    bad = [o.Name for o in doc.Objects if "Invalid" in o.State]
    path = os.path.join(out, "origami-demo.FCStd")
    doc.saveAs(path)
    result = {"file": path, "objects": [o.Name for o in doc.Objects], "invalid": bad,
              "design_residual": float(design.Residual), "thick_solids": int(thick.NumSolids)}
    FreeCAD.closeDocument(doc.Name)
except Exception as exc:  # reported to the demo, which lists it as a failure
    result = {"error": f"{type(exc).__name__}: {exc}"}
print("ORIGAMI_DEMO " + json.dumps(result))
sys.stdout.flush()
os._exit(0)
