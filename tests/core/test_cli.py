"""The command line, run as a user runs it: ``python -m freecad_origami …`` in a subprocess."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHARED = Path(os.environ.get("ORIGAMI_SHARED", ROOT.parent / "shared"))
EXTERNAL = SHARED / "data" / "external"

REQUIRED_KEYS = ("vertices", "faces", "edges", "foldlines", "interior_vertices", "boundary_loops",
                 "holes", "kind", "euler_characteristic")


def run(*args, check=True):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.run([sys.executable, "-m", "freecad_origami", *map(str, args)],
                       capture_output=True, text=True, env=env, cwd=ROOT, timeout=300)
    if check and p.returncode != 0:
        raise AssertionError(f"exit {p.returncode}\nstdout:{p.stdout}\nstderr:{p.stderr}")
    return p


@pytest.mark.parametrize("rel", [
    "fold-spec/box.fold",
    "fold-spec/squaretwist.fold",
    "origami-simulator/miura-ori.svg",
    "origami-simulator/BoxPleatPyramid.fold",
])
def test_info_json(rel):
    p = run("info", EXTERNAL / rel, "--json")
    lines = [l for l in p.stdout.splitlines() if l.strip()]
    assert len(lines) == 1, p.stdout
    info = json.loads(lines[0])
    for k in REQUIRED_KEYS:
        assert k in info, k
    assert info["vertices"] > 0 and info["faces"] > 0
    # Euler's formula from the reported counts (all vertices used in these files)
    assert info["euler_characteristic"] == info["vertices"] - info["edges"] + info["faces"]
    # foldlines + boundary edges = edges
    assert info["foldlines"] + info["boundary_edges"] == info["edges"]


def test_info_counts_of_a_known_file():
    # box.fold: an open box crease pattern; the counts must be those of the planar graph
    info = json.loads(run("info", EXTERNAL / "fold-spec/box.fold", "--json").stdout)
    assert info["kind"] == "disk"
    assert info["boundary_loops"] == 1 and info["holes"] == 0


def test_convert_fold_obj_roundtrip(tmp_path):
    src = EXTERNAL / "fold-spec/squaretwist.fold"
    obj = tmp_path / "sq.obj"
    back = tmp_path / "sq.fold"
    run("convert", src, obj)
    run("convert", obj, back)
    a = json.loads(run("info", src, "--json").stdout)
    b = json.loads(run("info", back, "--json").stdout)
    for k in REQUIRED_KEYS:
        assert a[k] == b[k], k
    assert a["assignments"] == b["assignments"]


def test_convert_svg_to_fold(tmp_path):
    out = tmp_path / "miura.fold"
    run("convert", EXTERNAL / "origami-simulator/miura-ori.svg", out)
    data = json.loads(out.read_text())
    assert len(data["vertices_coords"]) > 0 and len(data["faces_vertices"]) > 0
    assert set(data["edges_assignment"]) >= {"M", "V", "B"}


def test_bad_input_gives_one_clear_line(tmp_path):
    bad = tmp_path / "broken.fold"
    bad.write_text("{ not json")
    p = run("info", bad, "--json", check=False)
    assert p.returncode == 2
    assert p.stderr.startswith("error: ") and "broken.fold" in p.stderr
    assert "Traceback" not in p.stderr
    missing = run("info", tmp_path / "nope.fold", check=False)
    assert missing.returncode == 2 and "Traceback" not in missing.stderr
    unknown = tmp_path / "x.stl"
    unknown.write_text("solid x")
    p = run("info", unknown, check=False)
    assert p.returncode == 2 and "Traceback" not in p.stderr


def test_demo_writes_outputs(tmp_path):
    out = tmp_path / "demo"
    p = run("demo", "--out", out)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["failures"] == []
    n_external = len([f for f in EXTERNAL.rglob("*") if f.suffix in (".fold", ".svg", ".obj")])
    externals = [r for r in summary["surfaces"] if r["source"] == "external"]
    assert len(externals) == n_external
    for r in summary["surfaces"]:
        for o in r["outputs"]:
            assert (out / o).stat().st_size > 0
    assert "failures" in p.stdout
    # the cut sheets are made to be cut: longest side 200 mm, no ezdxf warnings on the way
    import ezdxf
    from ezdxf import bbox
    for name in ("miura-laser.dxf", "curved-laser.dxf", "snub-dodecahedron-net.dxf"):
        size = bbox.extents(ezdxf.readfile(out / "fabrication" / name).modelspace()).size
        assert abs(max(size.x, size.y) - 200.0) < 1e-6, name
    assert "INSUNITS" not in p.stdout + p.stderr
    # issue 11: every file the demo writes means what it says
    from freecad_origami.io.check import check
    checked, bad = 0, {}
    for f in sorted(out.rglob("*")):
        if f.suffix.lower() in (".fold", ".obj", ".svg", ".dxf"):
            rep = check(f)
            checked += 1
            if not rep.ok:
                bad[str(f.relative_to(out))] = rep.text(3)
    assert checked >= 80 and not bad, "\n".join(bad.values())
    # motions follow the design's assignment: every frame's letters are the key frame's
    for name in ("miura", "curved"):
        d = json.loads((out / "motions" / f"{name}-motion.fold").read_text())
        key = d["edges_assignment"]
        assert all(abs(a) == 180.0 for a, l in zip(d["edges_foldAngle"], key) if l in "MV")
        for fr in d["file_frames"]:
            assert [l for l in fr["edges_assignment"] if l in "MV"] == \
                [l for l in key if l in "MV"], name
            assert "frame_description" not in fr
    # issue 17: the 10 x 10 Miura fitted to the cylinder patch and the saddle, with pictures;
    # the distances re-measured here on the exact patches, the flexibility by the bar-and-joint
    # check, not by the fitting code
    from freecad_origami import io as origami_io
    from freecad_origami.core.patterns import make_pattern
    from freecad_origami.core.rigidity import first_order_analysis
    from freecad_origami.core.targets import cylinder_over, saddle_over
    flat = make_pattern("miura", rows=10, columns=10, fold=0.5)
    for name, over in (("cylinder", cylinder_over), ("saddle", saddle_over)):
        f = out / "fits" / f"miura-on-{name}.fold"
        fit = json.loads(f.read_text())["file_origami:design"]["fit"]
        assert fit["success"] and fit["residual"] <= 1e-10, name
        s = origami_io.read(f)
        exact = over(flat)
        d = exact.distances(s.panel_centroids)
        assert d.max() <= 0.02 * fit["target_size"], name
        assert abs(d.max() - fit["max_distance"]) <= 2e-3 * fit["target_size"], name
        assert first_order_analysis(s).first_order_modes >= 1, name
        assert (out / "pictures" / f"fit-miura-on-{name}.png").stat().st_size > 10_000
    # the thick panels' STEP at the cut sheets' scale (was 3.4 mm across)
    if (out / "fabrication" / "miura-thick.step").exists():
        import importlib.util
        if importlib.util.find_spec("cadquery") is not None:
            import cadquery as cq
            bb = cq.importers.importStep(str(out / "fabrication" / "miura-thick.step")).val() \
                .BoundingBox()
            assert 50.0 < max(bb.xlen, bb.ylen, bb.zlen) <= 200.0 + 1e-6
            # valid, closed panels, no two touching (the hinge gap)
            rep = check(out / "fabrication" / "miura-thick.step")
            assert rep.ok, rep.text(3)


# ------------------------------------------------------------------ design / analyze / fold / export
def test_design_example_writes_weights_reciprocal_and_tensegrity(tmp_path):
    out, rec, ten = tmp_path / "snub.fold", tmp_path / "snub-recip.obj", tmp_path / "snub-t.json"
    p = run("design", "--example", "snub-dodecahedron", "--out", out, "--reciprocal", rec,
            "--tensegrity", ten, "--json")
    summary = json.loads(p.stdout)
    assert summary["success"] and summary["first_order_modes"] == 1
    assert summary["equilibrium_residual"] <= 1e-10
    data = json.loads(out.read_text())
    w = data["edges_origami:weight"]
    assert len(w) == len(data["edges_vertices"]) == 150 and all(x is not None for x in w)
    assert min(abs(x) for x in w) > 0
    assert data["file_origami:design"]["reciprocal_closure_error"] <= 1e-9
    frame = data["file_frames"][-1]
    assert frame["frame_title"] == "reciprocal figure" and len(frame["vertices_coords"]) == 92
    lines = rec.read_text().splitlines()
    assert sum(l.startswith("v ") for l in lines) == 92
    assert sum(l.startswith("l ") for l in lines) == 150
    t = json.loads(ten.read_text())
    assert len(t["members"]) == 150 and {m["kind"] for m in t["members"]} == {"cable", "strut"}
    # the written design reads back as the same surface, and analyze calls it shaky
    a = json.loads(run("analyze", out, "--json").stdout)
    for k in ("first_order_modes", "self_stresses", "dof", "classification", "singular_values"):
        assert k in a
    assert a["first_order_modes"] == 1 and a["classification"] == "infinitesimal"
    assert a["dof"] == 0


def test_design_from_file(tmp_path):
    from freecad_origami import io
    from freecad_origami.core.generators import make_example
    src = tmp_path / "tube.fold"
    io.write(make_example("tube"), src)
    out = tmp_path / "tube-designed.fold"
    summary = json.loads(run("design", "--from", src, "--out", out, "--json").stdout)
    assert summary["success"] and summary["equilibrium_residual"] <= 1e-10
    info = json.loads(run("info", out, "--json").stdout)
    assert info["holes"] == 1 and info["kind"] == "disk with holes"


def test_design_failure_is_one_clear_line(tmp_path):
    p = run("design", "--example", "snub-dodecahedron-convex", "--out", tmp_path / "x.fold",
            check=False)
    assert p.returncode == 2 and p.stderr.startswith("error: ") and "Traceback" not in p.stderr
    assert not (tmp_path / "x.fold").exists()
    p = run("design", "--example", "no-such-thing", "--out", tmp_path / "y.fold", check=False)
    assert p.returncode == 2 and "snub-dodecahedron" in p.stderr  # lists the valid names


def test_analyze_folded_miura_is_finite(tmp_path):
    from freecad_origami import io
    from freecad_origami.core.generators import make_example
    src = tmp_path / "miura-folded.fold"
    io.write(make_example("miura-folded"), src)
    a = json.loads(run("analyze", src, "--json").stdout)
    assert a["classification"] == "finite" and a["dof"] == 1


def test_fold_and_export(tmp_path):
    from freecad_origami import io
    from freecad_origami.core.generators import make_example
    src = tmp_path / "miura.fold"
    io.write(make_example("miura-folded"), src)
    out = tmp_path / "motion.fold"
    info = json.loads(run("fold", src, "--to", 120, "--frames", 6, "--out", out, "--json").stdout)
    assert info["success"] and info["max_residual"] <= 1e-8
    data = json.loads(out.read_text())
    assert len(data["file_frames"]) >= 5
    frames = io.fold.read_fold_frames(out)
    assert len(frames) == len(data["file_frames"]) + 1
    dxf, svg = tmp_path / "cp.dxf", tmp_path / "cp.svg"
    run("export", src, "--dxf", dxf, "--svg", svg, "--profile", "laser", "--kerf", "0.1")
    from freecad_origami.io.dxf import read_crease_dxf
    d = read_crease_dxf(dxf)
    assert d["insunits"] == 4 and d["lines"]
    back = io.read(svg)
    assert back.n_panels == make_example("miura-folded").n_panels


def test_export_fit_and_scale_set_the_sheet_size_in_mm(tmp_path):
    """--fit 300: the longest side of the cut sheet is 300 mm (read back with ezdxf, and in the
    SVG's width/height); --scale multiplies every length; both at once is refused."""
    import ezdxf
    from ezdxf import bbox
    from freecad_origami import io
    from freecad_origami.core.generators import make_example
    from freecad_origami.fabrication.unfold import as_drawing, unfold
    src = tmp_path / "miura.fold"
    io.write(make_example("miura-folded"), src)
    x0, y0, x1, y1 = as_drawing(unfold(io.read(src))).bounds()
    dxf, svg = tmp_path / "fit.dxf", tmp_path / "fit.svg"
    out = json.loads(run("export", src, "--dxf", dxf, "--svg", svg, "--fit", 300,
                         "--json").stdout)
    k = 300.0 / max(x1 - x0, y1 - y0)
    assert abs(out["scale"] - k) < 1e-9 * k
    size = bbox.extents(ezdxf.readfile(dxf).modelspace()).size
    assert abs(max(size.x, size.y) - 300.0) < 1e-6
    assert abs(min(size.x, size.y) - k * min(x1 - x0, y1 - y0)) < 1e-6
    import xml.etree.ElementTree as ET
    root = ET.parse(svg).getroot()
    assert root.get("width").endswith("mm")
    assert float(root.get("width")[:-2]) > 300.0         # the sheet plus its margin
    dxf2 = tmp_path / "scaled.dxf"
    run("export", src, "--dxf", dxf2, "--scale", 10)
    size2 = bbox.extents(ezdxf.readfile(dxf2).modelspace()).size
    assert abs(size2.x - 10 * (x1 - x0)) < 1e-6 and abs(size2.y - 10 * (y1 - y0)) < 1e-6
    p = run("export", src, "--dxf", tmp_path / "x.dxf", "--scale", 2, "--fit", 100, check=False)
    assert p.returncode == 2 and "not both" in p.stderr and not (tmp_path / "x.dxf").exists()
    p = run("export", src, "--dxf", tmp_path / "y.dxf", "--scale", -1, check=False)
    assert p.returncode == 2 and "positive" in p.stderr and not (tmp_path / "y.dxf").exists()
