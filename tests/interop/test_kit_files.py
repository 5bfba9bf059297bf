"""A laser kit's files as other programs read them: ezdxf (recover + audit, units, layers),
the tier's own SVG reader (interop_support.svg_segments, transforms applied) and
freecad_origami's SVG reader (what Origami Simulator's palette makes of the lines) — the DXF
and the SVG of each pass must say the same thing, in millimetres."""
import os
import subprocess
import sys

import numpy as np
import pytest

import interop_support as S


@pytest.fixture(scope="module")
def kit_dir(tmp_path_factory):
    work = tmp_path_factory.mktemp("kit")
    env = dict(os.environ, PYTHONPATH=str(S.ROOT))
    for args in (["design", "--example", "snub-dodecahedron", "--out", "snub.fold"],
                 ["export", "snub.fold", "--net", "--kit", "kit", "--material", "cardstock",
                  "--sheet", "300x200"]):
        p = subprocess.run([sys.executable, "-m", "freecad_origami", *args], cwd=work,
                           capture_output=True, text=True, timeout=900, env=env)
        assert p.returncode == 0, p.stderr[-2000:]
    return work / "kit"


def _dxf_lines(path):
    ezdxf = pytest.importorskip("ezdxf") if not S.CI else __import__("ezdxf")
    from ezdxf import recover
    doc, auditor = recover.readfile(str(path))
    assert not auditor.has_errors
    assert not doc.audit().has_errors
    assert doc.header.get("$INSUNITS") == 4          # millimetres
    lines = [((e.dxf.start.x, e.dxf.start.y), (e.dxf.end.x, e.dxf.end.y), e.dxf.layer)
             for e in doc.modelspace().query("LINE")]
    layers = {layer.dxf.name: abs(layer.dxf.color) for layer in doc.layers}
    return doc, lines, layers


@pytest.mark.parametrize("side", ["front", "back"])
def test_dxf_and_svg_of_a_pass_agree(kit_dir, side):
    doc, lines, layers = _dxf_lines(kit_dir / f"sheet-1-{side}.dxf")
    assert {"CUT", "SCORE", "ENGRAVE", "ALIGN"} <= set(layers)
    assert layers["CUT"] == 1 and layers["SCORE"] == 5
    segs, others = S.svg_segments(kit_dir / f"sheet-1-{side}.svg")
    import xml.etree.ElementTree as ET
    root = ET.parse(kit_dir / f"sheet-1-{side}.svg").getroot()
    assert root.get("width") == "300mm" and root.get("height") == "200mm"
    vb = [float(v) for v in root.get("viewBox").split()]
    unit = 300.0 / vb[2]                         # mm per user unit
    # SVG lines back in DXF coordinates (mm, y up)
    svg = sorted(tuple(sorted([(round(p[0] * unit, 6), round(200 - p[1] * unit, 6)),
                               (round(q[0] * unit, 6), round(200 - q[1] * unit, 6))]))
                 for p, q, _letter, _op in segs)
    dxf = sorted(tuple(sorted([tuple(np.round(a, 6)), tuple(np.round(b, 6))]))
                 for a, b, layer in lines if layer == "SCORE")
    assert len(svg) == len(dxf) > 100
    diff = max(max(abs(u - v) for pu, pv in zip(s, d) for u, v in zip(pu, pv))
               for s, d in zip(svg, dxf))
    assert diff < 1e-5
    # scores are blue (valley colour) in the SVG: Origami Simulator's palette reads them as V
    assert {letter for *_x, letter, _op in segs} == {"V"}
    if side == "front":
        # cut outlines: one closed path per closed LWPOLYLINE; labels: one path per label
        # (its strokes as subpaths, its text as <title>), the strokes open LWPOLYLINEs whose
        # XDATA names the same texts
        ns = {"s": "http://www.w3.org/2000/svg"}
        polys = doc.modelspace().query("LWPOLYLINE")
        cut = root.findall(".//s:g[@id='CUT']/s:path", ns)
        assert len(cut) == sum(1 for e in polys if e.closed) == others.count("path") - len(
            root.findall(".//s:g[@id='ENGRAVE']/s:path", ns))
        svg_texts = sorted(p.find("s:title", ns).text
                           for p in root.findall(".//s:g[@id='ENGRAVE']/s:path", ns))
        dxf_texts = {e.get_xdata("FREECAD_ORIGAMI")[0][1] for e in polys if not e.closed}
        assert set(svg_texts) == dxf_texts and len(svg_texts) > 100
        assert all(e.dxf.layer == "ENGRAVE" for e in polys if not e.closed)
        n_sub = sum(p.get("d").count("M") for p in
                    root.findall(".//s:g[@id='ENGRAVE']/s:path", ns))
        assert n_sub == sum(1 for e in polys if not e.closed)
        assert others.count("circle") == 3
        assert not doc.modelspace().query("TEXT")


def test_svg_reader_of_the_package_reads_the_passes(kit_dir):
    import warnings
    from freecad_origami.io.svg import read_svg_segments
    for side in ("front", "back"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            segs, letters, _op, _where, _info = read_svg_segments(kit_dir / f"sheet-1-{side}.svg")
        assert len(segs) > 100 and np.isfinite(np.asarray(segs, float)).all()
