"""DXF read back by ezdxf (audit, header extents, units; ORIPA's colour rules on the oripa
profile) and STEP read back by cadquery/OCP (valid closed solids, their count and size)."""
import json

import numpy as np
import pytest

import interop_support as S
from interop_support import DEMO_DXF, DEMO_STEP, EXPORT_DXF, EXPORT_STEP

DXFS = ["demo/" + f for f in DEMO_DXF] + EXPORT_DXF
STEPS = ["demo/" + f for f in DEMO_STEP] + EXPORT_STEP
# ORIPA classifies lines by colour: 1 or 10–39 mountain; 2, 5 or 140–199 valley; 3 or 60–129 cut
ORIPA = {"demo/fabrication/miura-oripa.dxf": "demo/designs/miura.fold",
         "demo/fabrication/curved-oripa.dxf": "demo/designs/curved.fold",
         "export/miura-oripa.dxf": "export/miura.fold"}


def _oripa_kind(aci):
    if aci == 1 or 10 <= aci <= 39:
        return "M"
    if aci in (2, 5) or 140 <= aci <= 199:
        return "V"
    if aci == 3 or 60 <= aci <= 129:
        return "B"
    return None


def _read_dxf(path):
    ezdxf = pytest.importorskip("ezdxf") if not S.CI else __import__("ezdxf")
    from ezdxf import recover
    doc, auditor = recover.readfile(str(path))
    return ezdxf, doc, auditor


@pytest.mark.parametrize("name", DXFS)
def test_dxf_audits_clean_in_mm(name, outputs):
    ezdxf, doc, auditor = _read_dxf(outputs / name)
    assert not auditor.has_errors, [str(e.message) for e in auditor.errors][:5]
    audit = doc.audit()
    assert not audit.has_errors and not audit.has_fixes, \
        [str(e.message) for e in list(audit.errors) + list(audit.fixes)][:5]
    if doc.dxfversion > "AC1009":   # R12 (the ORIPA profile) has no $INSUNITS
        assert doc.header.get("$INSUNITS") == 4
    msp = doc.modelspace()
    assert len(msp) > 0


@pytest.mark.parametrize("name", DXFS)
def test_dxf_header_extents_are_the_drawing(name, outputs):
    """$EXTMIN/$EXTMAX set to the drawing's bounding box (not ezdxf's ±1e20 placeholder)."""
    ezdxf, doc, _ = _read_dxf(outputs / name)
    from ezdxf import bbox
    box = bbox.extents(doc.modelspace())
    assert box.has_data
    xy = lambda v: np.array(tuple(v)[:2], float)  # noqa: E731
    lo = xy(doc.header.get("$EXTMIN", (1e20, 1e20, 1e20)))
    hi = xy(doc.header.get("$EXTMAX", (-1e20, -1e20, -1e20)))
    blo, bhi = xy(box.extmin), xy(box.extmax)
    size = float(np.max(bhi - blo))
    assert size > 0
    assert np.all(np.abs(lo - blo) < 1e-6 * size + 1e-9), f"$EXTMIN {lo}, the drawing starts at {blo}"
    assert np.all(np.abs(hi - bhi) < 1e-6 * size + 1e-9), f"$EXTMAX {hi}, the drawing ends at {bhi}"


@pytest.mark.parametrize("name", sorted(ORIPA))
def test_oripa_profile_lines_classify_as_the_design(name, outputs):
    """R12, LINE only; ORIPA's colour rules give as many mountain, valley and cut lines as the
    design has mountain, valley and boundary edges."""
    ezdxf, doc, _ = _read_dxf(outputs / name)
    assert doc.dxfversion == "AC1009"
    ents = list(doc.modelspace())
    assert {e.dxftype() for e in ents} == {"LINE"}
    kinds = [_oripa_kind(e.dxf.color if e.dxf.color not in (0, 256) else
                         doc.layers.get(e.dxf.layer).color) for e in ents]
    design = json.loads((outputs / ORIPA[name]).read_text())
    want = {k: design["edges_assignment"].count(k) for k in "MVB"}
    got = {k: kinds.count(k) for k in "MVB"}
    assert None not in kinds
    assert got == want


def _step_shape(path):
    if not S.CI:
        pytest.importorskip("cadquery")
    import cadquery as cq
    return cq.importers.importStep(str(path)).val()


def _free_edges(solid):
    from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer
    fb = ShapeAnalysis_FreeBounds(solid.wrapped, 1e-7, False, False)
    n = 0
    for comp in (fb.GetClosedWires(), fb.GetOpenWires()):
        ex = TopExp_Explorer(comp, TopAbs_EDGE)
        while ex.More():
            n += 1
            ex.Next()
    return n


def _check_solids(shape, n_expected):
    solids = shape.Solids()
    assert len(solids) == n_expected
    assert shape.isValid()
    for i, s in enumerate(solids):
        assert s.isValid(), f"solid {i} is not valid"
        assert _free_edges(s) == 0, f"solid {i} is not closed"
        assert s.Volume() > 0, f"solid {i} has volume {s.Volume()}"
    # panels do not interpenetrate (touching is allowed here; FreeCAD's check is stricter)
    vmin = min(s.Volume() for s in solids)
    bbs = [s.BoundingBox() for s in solids]
    for i in range(len(solids)):
        for j in range(i + 1, len(solids)):
            a, b = bbs[i], bbs[j]
            if a.xmax < b.xmin or b.xmax < a.xmin or a.ymax < b.ymin or b.ymax < a.ymin or \
                    a.zmax < b.zmin or b.zmax < a.zmin:
                continue
            common = solids[i].intersect(solids[j])
            assert common.Volume() < 1e-6 * vmin, f"solids {i} and {j} overlap by {common.Volume():.3g}"
    return solids


def test_demo_step_is_panels_at_the_sheets_scale(outputs):
    """The demo's thick Miura: one closed valid solid per panel (16), as big as the folded
    sheet whose crease pattern the demo cuts at 200 mm (issue 11: it was 3.4 mm across)."""
    shape = _step_shape(outputs / "demo/fabrication/miura-thick.step")
    design = json.loads((outputs / "demo/designs/miura.fold").read_text())
    _check_solids(shape, len(design["faces_vertices"]))
    bb = shape.BoundingBox()
    size = max(bb.xlen, bb.ylen, bb.zlen)
    assert 50.0 < size < 220.0, f"the thick panels are {size:.3g} mm across"


def test_exported_step_matches_the_folded_frame(outputs):
    """`export motion.fold --frame 3 --fit 200 --thickness 1.5 --step`: 16 closed solids whose
    bounding box is that of frame 3 at the printed scale, grown by at most the thickness."""
    shape = _step_shape(outputs / "export/miura-thick.step")
    _check_solids(shape, 16)
    info = json.loads((outputs / "export/miura-thick.json").read_text())
    k = float(info["scale"])
    frame = S.fold_frames(json.loads((outputs / "export/miura-motion.fold").read_text()))[3]
    X = S.coords3(frame) * k
    lo, hi = X.min(0), X.max(0)
    bb = shape.BoundingBox()
    got_lo = np.array([bb.xmin, bb.ymin, bb.zmin])
    got_hi = np.array([bb.xmax, bb.ymax, bb.zmax])
    t = 1.5
    # the solids contain the mid-surface up to the panels' taper, and stay within t of it
    assert np.all(got_lo <= lo + 0.05 * (hi - lo) + 1e-6) and np.all(got_hi >= hi - 0.05 * (hi - lo) - 1e-6)
    assert np.all(got_lo >= lo - 2 * t - 1e-6) and np.all(got_hi <= hi + 2 * t + 1e-6), \
        (got_lo, got_hi, lo, hi)
