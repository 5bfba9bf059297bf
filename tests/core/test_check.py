"""``check`` finds each interoperability problem of issue 11 on files the project wrote before
the fixes (fixtures in data/check/, written by the demo of commit ef078f5), and nothing on what
it writes now."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from freecad_origami import io
from freecad_origami.io.check import check, OS_MERGE_UNITS
from freecad_origami.errors import FileFormatError

DATA = os.path.join(os.path.dirname(__file__), "data", "check")


def fx(name):
    return os.path.join(DATA, name)


def problems(rep, code):
    return [p for p in rep.problems if p.code == code]


# ----------------------------------------------------------------- the old files, one by one
def test_mirrored_motion_found():
    """Item 1: the curved motion's frame has every crease's angle against its inherited letter."""
    rep = check(fx("curved-motion.fold"))
    sign = [p for p in problems(rep, "angle-sign") if p.frame == 1]
    geo = [p for p in problems(rep, "letter-geometry") if p.frame == 1]
    d = json.load(open(fx("curved-motion.fold")))
    n_creases = sum(a in "MV" for a in d["edges_assignment"])
    assert n_creases == 104
    assert len(sign) == n_creases and len(geo) == n_creases
    assert 3 in {p.index for p in geo}


def test_flat_pattern_without_targets_found():
    """Item 2: -0.0 on every crease of the flat Miura; the SVG's opacity 0."""
    rep = check(fx("miura-design.fold"))
    assert len(problems(rep, "angle-sign")) == 24          # 14 M + 10 V, all -0
    svg = check(fx("miura-cp.svg"))
    assert len(problems(svg, "angle-sign")) == 24
    assert all("opacity 0" in p.message for p in problems(svg, "angle-sign"))


def test_null_border_angles_found():
    """Item 3."""
    rep = check(fx("miura-design.fold"))
    nulls = problems(rep, "angle-null")
    assert len(nulls) == 16 and all("(B)" in p.message for p in nulls)


def test_stale_angles_found():
    """Item 4: tube.fold keeps the example's angles after the design moved the vertices."""
    rep = check(fx("tube-design.fold"))
    stale = problems(rep, "angle-geometry")
    assert len(stale) == 30
    worst = max(float(p.message.split("off by ")[1].rstrip("°)")) for p in stale)
    assert 40 < worst < 50


def test_letters_against_geometry_found():
    """Item 5: 30 convex "V" edges on the snub example, 8 reflex "M" on the tower, and the
    freeform design's self-intersection."""
    assert len(problems(check(fx("snub-example.fold")), "letter-geometry")) == 30
    assert len(problems(check(fx("tower-design.fold")), "letter-geometry")) == 8
    rep = check(fx("snub-freeform-design.fold"))
    assert problems(rep, "crossing")
    flipped = problems(rep, "letter-geometry")
    assert len(flipped) == 1 and "-17" in flipped[0].message     # V at about -172°


def test_net_outline_and_vertex_merge_found():
    """Items 6 and 7: the net's outline in cut green, and vertices closer than Origami
    Simulator's 3-unit merge (1 user unit = 1 mm)."""
    rep = check(fx("snub-net.svg"))
    assert problems(rep, "outline-cut")
    assert len(problems(rep, "os-merge")) >= 20


def test_dxf_extents_found():
    """Item 8: $EXTMIN/$EXTMAX left at ±1e20."""
    rep = check(fx("miura-oripa.dxf"))
    ext = problems(rep, "dxf-extents")
    assert len(ext) == 1 and "1e+20" in ext[0].message


def test_missing_face_edge_keys_found():
    """Item 10."""
    rep = check(fx("miura-design.fold"))
    keys = {p.index for p in problems(rep, "topology-missing")}
    assert keys == {"faces_edges", "edges_faces"}


# ----------------------------------------------------------------- structure, synthetic
def _square():
    return {"file_spec": 1.1, "vertices_coords": [[0, 0], [1, 0], [1, 1], [0, 1]],
            "edges_vertices": [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2]],
            "edges_assignment": ["B", "B", "B", "B", "V"],
            "edges_foldAngle": [0, 0, 0, 0, 90],
            "faces_vertices": [[0, 1, 2], [0, 2, 3]],
            "faces_edges": [[0, 1, 4], [4, 2, 3]],
            "edges_faces": [[0, None], [0, None], [1, None], [1, None], [1, 0]]}


def test_clean_square_passes_and_each_defect_is_named():
    assert check(_square()).ok
    d = _square()
    d["faces_vertices"][1] = [0, 3, 2]          # clockwise
    d["faces_edges"][1] = [3, 2, 4]
    rep = check(d)
    assert [p.index for p in problems(rep, "orientation")] == [1]
    d = _square()
    d["edges_vertices"][4] = [0, 7]
    assert problems(check(d), "structure")[0].index == 4
    d = _square()
    d["edges_foldAngle"][4] = 200
    assert problems(check(d), "angle-range")[0].index == 4
    d = _square()
    d["edges_assignment"][4] = "M"
    assert problems(check(d), "angle-sign")[0].index == 4
    d = _square()
    d["faces_edges"][0] = [0, 1, 2]
    assert problems(check(d), "topology")[0].index == 0
    d = _square()
    d["file_frames"] = [{"frame_parent": 5, "frame_inherit": True}]
    assert problems(check(d), "frames")
    d = _square()
    d["file_frames"] = [{"frame_parent": 1, "frame_inherit": True}]
    assert any("itself" in p.message for p in problems(check(d), "frames"))
    d = _square()
    d["edges_assignment"][4] = "C"
    assert problems(check(d), "spec")                 # C needs 1.2
    d = _square()
    d["foo"] = 1
    rep = check(d)
    assert rep.ok and rep.warnings[0].code == "keys-custom"


def test_folded_frame_angle_against_geometry():
    d = _square()
    d["vertices_coords"] = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    # fold face 1 (0, 2, 3) up about the diagonal by 90°: vertex 3 moves to the +z side
    c = np.array([0.5, 0.5, 0.0])
    p3 = np.array([0.0, 1.0, 0.0]) - c
    axis = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    perp = p3 - (p3 @ axis) * axis
    up = np.cross(axis, perp)
    d["vertices_coords"][3] = (c + (p3 @ axis) * axis + up).tolist()
    rep = check(d)
    geo = problems(rep, "angle-geometry") + problems(rep, "letter-geometry")
    # the written +90 is either right or off by 180 - one of the two signs must be flagged
    d2 = json.loads(json.dumps(d))
    d2["edges_foldAngle"][4] = -90
    d2["edges_assignment"][4] = "M"
    rep2 = check(d2)
    geo2 = problems(rep2, "angle-geometry") + problems(rep2, "letter-geometry")
    assert (len(geo) == 0) != (len(geo2) == 0)
    d3 = json.loads(json.dumps(d))
    d3["edges_foldAngle"][4] = 89.99
    assert problems(check(d3), "angle-geometry") or problems(check(d3), "letter-geometry")


def test_kawasaki_and_maekawa_on_a_claimed_flat_fold():
    # a degree-4 vertex at the centre, sectors 80/100/100/80: not flat-foldable
    ang = np.radians([0, 80, 180, 260])
    centre = [0.0, 0.0]
    far = [[2 * np.cos(a), 2 * np.sin(a)] for a in ang]
    # a quad-free fan: triangles centre-far[i]-far[i+1]
    X = [centre] + far
    faces = [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]]
    edges = [[0, 1], [0, 2], [0, 3], [0, 4], [1, 2], [2, 3], [3, 4], [4, 1]]
    d = {"file_spec": 1.1, "vertices_coords": X, "edges_vertices": edges,
         "edges_assignment": ["M", "V", "V", "V", "B", "B", "B", "B"],
         "edges_foldAngle": [-180, 180, 180, 180, 0, 0, 0, 0], "faces_vertices": faces}
    rep = check(d)
    assert [w.index for w in rep.warnings if w.code == "kawasaki"] == [0]
    assert not [w for w in rep.warnings if w.code == "maekawa"]     # 1 M, 3 V: Maekawa holds
    d["edges_assignment"][:4] = ["M", "M", "V", "V"]
    d["edges_foldAngle"][:4] = [-180, -180, 180, 180]
    assert [w.index for w in check(d).warnings if w.code == "maekawa"] == [0]
    d["edges_foldAngle"][:4] = [-90, -90, 90, 90]    # no claim of flat folding
    assert not [w for w in check(d).warnings if w.code in ("kawasaki", "maekawa")]


def test_unreadable_is_an_error(tmp_path):
    p = tmp_path / "bad.fold"
    p.write_text("{not json")
    with pytest.raises(FileFormatError):
        check(p)
    with pytest.raises(FileFormatError):
        check(tmp_path / "x.stl")


def test_cli_exit_codes(tmp_path):
    def run(*a):
        return subprocess.run([sys.executable, "-m", "freecad_origami", "check", *a],
                              capture_output=True, text=True)
    r = run(fx("tube-design.fold"))
    assert r.returncode == 1 and "angle-geometry" in r.stdout
    good = tmp_path / "sq.fold"
    good.write_text(json.dumps(_square()))
    r = run(str(good), "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["ok"] is True
    bad = tmp_path / "bad.fold"
    bad.write_text("[")
    r = run(str(bad))
    assert r.returncode == 2 and r.stderr.startswith("error: ") and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_flat_key_frame_without_flat_foldability_takes_the_motion_target():
    """A flat pattern that does not fold flat (here a Miura whose letters break Maekawa at
    no vertex, but written with targets unknown and no flat-foldability claim possible) gets
    the motion's last state as its target, never null."""
    import warnings
    from freecad_origami.core import generators as G
    from freecad_origami.core.folding import simulate_folding
    from freecad_origami.io.fold import write_fold
    surf = G.miura(3, 3)
    # a non-flat-foldable sector layout: perturb one interior vertex in the plane
    X = surf.vertices.copy()
    v = int(surf.interior_vertices[0])
    X[v, :2] += 0.05 * surf.scale
    bent = surf.with_vertices(X)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_folding(surf, to_degrees=100.0, frames=3, check_rank=False)
    # the bent flat surface is not flat-foldable at v: no ±180 claim there
    d = write_fold(bent.with_edge_data(fold_angle=np.full(len(bent.edges), np.nan)),
                   frames=[bent.with_vertices(X + (res.frames[-1] - surf.vertices))])
    ang = d["edges_foldAngle"]
    assert None not in ang
    mv = [i for i, a in enumerate(d["edges_assignment"]) if a in "MV"]
    assert all(ang[i] != 0 for i in mv)
    assert any(abs(abs(ang[i]) - 180) > 1 for i in mv)      # some target from the motion


def test_check_step_finds_touching_panels_and_passes_a_hinge_gap(tmp_path):
    """Issue 11 item 9: with hinge gap 0 the thick panels touch along every hinge (FreeCAD's
    shape check: SelfIntersect on the compound); `check` reads the STEP file and says so, and
    the default gap (5 % of the thickness) gives a clean file."""
    pytest.importorskip("cadquery", reason="cadquery (optional) is not installed")
    from freecad_origami.core.recipes import design_example
    from freecad_origami.fabrication.thick import thick_panels
    from freecad_origami.io.step import write_step
    from freecad_origami.io.check import check
    d = design_example("miura-folded")
    s = d.surface
    touching, apart = tmp_path / "touching.step", tmp_path / "apart.step"
    write_step(thick_panels(s, 0.05, rho_max=170, hinge_gap=0.0), touching)
    write_step(thick_panels(s, 0.05, rho_max=170, hinge_gap=None), apart)
    bad = check(touching)
    assert bad.format == "STEP" and not bad.ok
    n_hinges = len(s.foldlines)
    assert bad.codes().get("step-touch", 0) >= min(20, n_hinges), bad.text()
    good = check(apart)
    assert good.ok, good.text()
    assert any("solid(s), bounding box" in n for n in good.notes)


def test_check_refuses_special_files_and_deep_nesting_like_the_readers(tmp_path):
    """`check` read FOLD files itself: a FIFO made it wait for ever and a 100,000-deep array
    escaped as a RecursionError traceback. It now goes through the readers' guards."""
    fifo = tmp_path / "pipe.fold"
    os.mkfifo(fifo)
    deep = tmp_path / "deep.fold"
    deep.write_text("[" * 100_000)
    for path, words in ((fifo, "regular file"), (deep, "nested too deeply")):
        with pytest.raises(FileFormatError, match=words):
            check(path)
    p = subprocess.run([sys.executable, "-m", "freecad_origami", "check", str(deep)],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert [ln for ln in p.stderr.splitlines() if ln.startswith("error:")]


def _old_check_json(rep):
    """The ``check --json`` object as the CheckReport before the Result base wrote it (keys
    and their order): the reference the report's JSON must keep."""
    counts = {}
    for p in rep.problems:
        counts[p.code] = counts.get(p.code, 0) + 1
    probs = [{"code": p.code, "severity": p.severity, "frame": p.frame, "kind": p.kind,
              "index": p.index, "message": p.message} for p in rep.problems]
    warns = [{"code": p.code, "severity": p.severity, "frame": p.frame, "kind": p.kind,
              "index": p.index, "message": p.message} for p in rep.warnings]
    return {"path": rep.path, "format": rep.format, "ok": not rep.problems,
            "frames": rep.frames, "counts": counts, "problems": probs, "warnings": warns,
            "notes": list(rep.notes)}


def test_check_report_is_a_result_with_the_same_json(tmp_path):
    """CheckReport derives from results.Result (success = ok, message = the headline) and
    its JSON — to_dict(), jsonable() and ``check --json`` — is the one it always wrote."""
    from freecad_origami.io.check import CheckReport
    from freecad_origami.results import Result, jsonable
    from freecad_origami.core import generators as g
    clean = tmp_path / "miura.fold"
    io.write(g.miura(3, 3, H=0.5), str(clean))
    paths = [fx(n) for n in sorted(os.listdir(DATA))] + [str(clean)]
    assert len(paths) >= 9
    seen_ok = set()
    for name in paths:
        rep = check(name)
        assert isinstance(rep, CheckReport) and isinstance(rep, Result)
        assert rep.success is rep.ok and rep.message == rep.text().splitlines()[0]
        want = json.dumps(_old_check_json(rep), indent=1)
        assert json.dumps(rep.to_dict(), indent=1) == want, name
        assert json.dumps(jsonable(rep), indent=1) == want, name
        seen_ok.add(rep.ok)
    assert seen_ok == {True, False}          # clean and failing reports both compared
    p = subprocess.run([sys.executable, "-m", "freecad_origami", "check", fx("tube-design.fold"),
                        "--json"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 1 and p.stdout == json.dumps(
        _old_check_json(check(fx("tube-design.fold"))), indent=1) + "\n"
