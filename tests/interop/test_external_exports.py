"""Real files a designer brings and patterns the command line makes, written to every format
and opened by the consumers (session 7, branch eyes7).

Three files of ../shared/data/external (Origami Simulator's Miura-ori drawing, snapped; its
Huffman waterbomb drawing; the FOLD specification's diagonal crease pattern) and three
generated patterns (the flat waterbomb, the generalised Miura-ori folded to 120°, the eggbox)
go through ``convert`` (FOLD, OBJ) and ``export --fit 200`` (Origami Simulator SVG, laser and
ORIPA DXF, thick-panel STEP). Each claim the files make is re-checked by something that is not
our writer: Origami Simulator's importer (vertices, letters, target signs), the FOLD library and
Rabbit Ear (graph, Kawasaki/Maekawa on the flat-foldable ones), ezdxf (audit, units, size),
ORIPA's colour rules, cadquery (one valid closed solid per panel, the printed scale), and the
panels' own dihedrals against ``edges_foldAngle`` in folded FOLD files.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import interop_support as S

EXT = S.SHARED / "data" / "external"
FIT = 200.0
# name → (how the FOLD file is made, flat-foldable as written)
SOURCES = {
    "miura-ori": (["convert", EXT / "origami-simulator" / "miura-ori.svg", "{out}", "--snap"], True),
    "huffman": (["convert", EXT / "origami-simulator" / "huffmanWaterbomb.svg", "{out}"], False),
    "diagonal-cp": (["convert", EXT / "fold-spec" / "diagonal-cp.fold", "{out}"], True),
    "waterbomb": (["pattern", "waterbomb", "--out", "{out}"], True),
    "gmiura-120": (["pattern", "generalized-miura", "--fold", "120", "--out", "{out}"], False),
    "eggbox": (["pattern", "eggbox", "--out", "{out}"], False),
}
DEVELOPABLE = [n for n in SOURCES if n != "eggbox"]   # the eggbox has no flat pattern


def _cli(*args, cwd):
    p = subprocess.run([sys.executable, "-m", "freecad_origami", *map(str, args)], cwd=cwd,
                       capture_output=True, text=True, timeout=900,
                       env=dict(os.environ, PYTHONPATH=str(S.ROOT)))
    assert p.returncode == 0, f"freecad_origami {' '.join(map(str, args))}: {p.stdout}{p.stderr}"
    return p.stdout


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    if not EXT.is_dir():
        pytest.skip("../shared/data/external missing")
    d = tmp_path_factory.mktemp("external-exports")
    for name, (cmd, _) in SOURCES.items():
        fold = d / f"{name}.fold"
        _cli(*[str(fold) if a == "{out}" else a for a in cmd], cwd=d)
        _cli("convert", fold, d / f"{name}.obj", cwd=d)
        if name in DEVELOPABLE:
            _cli("export", fold, "--fit", FIT, "--svg", d / f"{name}.svg",
                 "--dxf", d / f"{name}-laser.dxf", "--profile", "laser", cwd=d)
            _cli("export", fold, "--fit", FIT, "--dxf", d / f"{name}-oripa.dxf",
                 "--profile", "oripa", cwd=d)
        flat = S.is_flat(json.loads(fold.read_text()))
        # a flat pattern's creases target ±180°: panels made for a fold limit of 170°
        out = _cli("export", fold, "--fit", FIT, "--thickness", 1, "--step", d / f"{name}.step",
                   *(["--rho-max", 170] if flat else []), "--json", cwd=d)
        (d / f"{name}-step.json").write_text(out.strip().splitlines()[-1])
    return d


def _fold(files, name):
    return json.loads((files / f"{name}.fold").read_text())


@pytest.fixture(scope="module")
def os_import(consumers, files):
    jobs = [{"file": str(files / f"{n}.svg"), "vertTol": 3} for n in DEVELOPABLE]
    return dict(zip(DEVELOPABLE, S.run_node(S.OS_TOOLS / "os_import.cjs", jobs, files, "os")))


@pytest.fixture(scope="module")
def fold_facts(consumers, files):
    jobs = [{"file": str(files / f"{n}.fold"), "layers": False, "fold_frames": False}
            for n in SOURCES]
    out = S.run_node(S.JS / "fold_consumers.cjs", jobs, files, "fold_consumers")
    return dict(zip(SOURCES, out))


@pytest.mark.parametrize("name", DEVELOPABLE)
def test_origami_simulator_reads_our_svg(name, files, os_import):
    """Every vertex kept, none merged; each mountain and valley driven to a non-zero target of
    its sign (mountain −), as many of each letter as the FOLD file has."""
    r = os_import[name]
    assert not r["errors"], r["errors"]
    # no vertex it had to take out again: collinear creases meeting at a vertex were split by
    # a false crossing (waterbomb, huffman at --fit 200: "1 redundant vertices found")
    redundant = [c for c in r.get("console", []) if "redundant vertices" in c]
    assert not redundant, redundant
    fold = _fold(files, name)
    assert r["model"]["vertices"] == len(fold["vertices_coords"])
    letters = fold["edges_assignment"]
    creases = [c for c in r["model"]["creases"] if c["assignment"] in "MV"]
    for k in "MV":
        assert sum(c["assignment"] == k for c in creases) == letters.count(k)
    bad = [c for c in creases if not c["target"] or (c["target"] < 0) != (c["assignment"] == "M")]
    assert not bad, bad[:3]


@pytest.mark.parametrize("name", list(SOURCES))
def test_fold_library_and_rabbit_ear(name, files, fold_facts):
    r = fold_facts[name]
    assert not r.get("error"), r.get("error")
    top = r["frames"][0]
    assert top["ear_summary"] == "valid"
    assert top["fold_loop_edges"] == 0 and top["fold_duplicate_edges"] == 0
    assert top["fold_merged_vertices"] == 0
    if top["flat"]:
        assert top["faces_clockwise"] == 0
    if SOURCES[name][1]:
        assert not top["ear_kawasaki_bad"] and not top["ear_maekawa_bad"]


@pytest.mark.parametrize("name", list(SOURCES))
def test_angles_and_letters_mean_the_geometry(name, files):
    """No null angle; M < 0 < V; in a folded file each angle is its panels' dihedral and each
    letter that dihedral's sign (computed here from the coordinates)."""
    fold = _fold(files, name)
    A, ang = fold["edges_assignment"], fold["edges_foldAngle"]
    assert None not in ang
    for a, t in zip(A, ang):
        if a == "M":
            assert t < 0
        elif a == "V":
            assert t > 0
    if not S.is_flat(fold):
        g = S.geometric_fold_angles(fold)
        pairs = [(gi, t, a) for gi, t, a in zip(g, ang, A) if gi is not None]
        assert pairs
        assert max(abs(gi - t) for gi, t, _ in pairs) < 1e-3
        assert all((gi < 0) == (a == "M") for gi, _, a in pairs if a in "MV" and abs(gi) > 1e-3)


@pytest.mark.parametrize("name", DEVELOPABLE)
def test_dxf_files_in_mm_at_the_fit(name, files):
    ezdxf = pytest.importorskip("ezdxf")
    from ezdxf import recover
    for profile in ("laser", "oripa"):
        doc, auditor = recover.readfile(str(files / f"{name}-{profile}.dxf"))
        assert not auditor.has_errors and not auditor.fixes
        audit = doc.audit()
        assert not audit.has_errors and not audit.fixes
        pts = []
        for e in doc.modelspace():
            if e.dxftype() == "LINE":
                pts += [tuple(e.dxf.start)[:2], tuple(e.dxf.end)[:2]]
            elif e.dxftype() == "LWPOLYLINE":
                pts += [tuple(p) for p in e.get_points("xy")]
        P = np.array(pts)
        longest = float(np.max(P.max(0) - P.min(0)))
        # the laser outline is kerf-compensated by 0 here: both profiles are exactly the fit
        assert abs(longest - FIT) < 1e-6 * FIT, (profile, longest)
        if profile == "laser":
            assert doc.header.get("$INSUNITS") == 4        # millimetres
        else:
            assert doc.dxfversion == "AC1009"
            fold = _fold(files, name)
            layers = [e.dxf.layer for e in doc.modelspace()]
            want = {"MountainLine": fold["edges_assignment"].count("M"),
                    "ValleyLine": fold["edges_assignment"].count("V"),
                    "CutLine": fold["edges_assignment"].count("B")}
            assert {k: layers.count(k) for k in want} == want
    del ezdxf


@pytest.mark.parametrize("name", list(SOURCES))
def test_step_one_closed_solid_per_panel_at_the_printed_scale(name, files):
    if not S.CI:
        pytest.importorskip("cadquery")
    import cadquery as cq
    shape = cq.importers.importStep(str(files / f"{name}.step"))
    solids = shape.solids().vals()
    fold = _fold(files, name)
    assert len(solids) == len(fold["faces_vertices"])
    assert all(s.isValid() and s.Volume() > 0 for s in solids)
    meta = json.loads((files / f"{name}-step.json").read_text())
    X = S.coords3(fold) * meta["scale"]
    box = X.max(0) - X.min(0)
    bb = cq.Compound.makeCompound(solids).BoundingBox()
    got = np.array([bb.xlen, bb.ylen, bb.zlen])
    # the panels are the model at the printed scale, grown by at most the thickness (1 mm)
    assert np.all(got >= box - 1e-6) and np.all(got <= box + 2.0 + 1e-6), (got, box)
