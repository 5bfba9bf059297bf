"""STEP export of the thick-panel and hinge solids: cadquery round trip, FreeCAD Part.

* cadquery tests run in the venv (cadquery is optional: they skip when it is missing).
* FreeCAD tests need FreeCAD's Part, i.e. Debian's /usr/bin/python3 with numpy 1.x and
  /usr/lib/freecad-python3/lib; they run in-process under that interpreter
  (``/usr/bin/python3 -m pytest tests/core/test_step.py``) and, from the venv, through a
  subprocess of /usr/bin/python3 (cross-check of the cadquery-written file).
"""
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from freecad_origami.core.surface import Surface
from freecad_origami.fabrication.thick import thick_panels
from freecad_origami.fabrication.hinges import knuckle_hinges, membrane_hinges

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
SYSTEM_PY = "/usr/bin/python3"
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def miura_surface(H, nx=3, ny=3, a=1.0, b=1.0, gamma=np.radians(60.0)):
    L = np.sqrt(a * a - H * H)
    S = a * b * np.cos(gamma) / L
    W = np.sqrt(b * b - S * S)
    X = np.array([[i * L + (j % 2) * S, j * W, (i % 2) * H]
                  for j in range(ny + 1) for i in range(nx + 1)], dtype=float)
    vid = lambda i, j: j * (nx + 1) + i
    P = [[vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)]
         for j in range(ny) for i in range(nx)]
    return Surface(X, P, name="miura")


def sheet_2x2():
    X = np.array([[i, j, 0.0] for j in range(3) for i in range(3)])
    return Surface(X, [[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]])


def cases():
    folded = miura_surface(0.6)
    return {
        "sheet": thick_panels(sheet_2x2(), 0.1, rho_max=90).solids,
        "miura": thick_panels(folded, 0.05, rho_max=120, hinge_gap=0.01).solids,
        "hinges": [p.solid for p in knuckle_hinges(folded, 0.04, pin_radius=0.015,
                                                    sides=10, clearance=0.005)]
                  + [p.solid for p in membrane_hinges(folded, 0.1, 0.01)],
    }


# ------------------------------------------------------------------ cadquery
def _cadquery():
    return pytest.importorskip("cadquery", reason="cadquery (optional) is not installed")


@pytest.mark.parametrize("case", ["sheet", "miura", "hinges"])
def test_cadquery_step_round_trip(case, tmp_path):
    _cadquery()
    from freecad_origami.io.step import write_step, read_step_solids
    solids = cases()[case]
    assert all(s.check() == [] for s in solids)
    path = tmp_path / f"{case}.step"
    assert write_step(solids, path) == len(solids)
    info = read_step_solids(path)
    assert len(info) == len(solids)
    assert all(valid and closed for _, valid, closed in info)
    vols = np.array([v for v, _, _ in info])
    want = np.array([s.volume for s in solids])
    assert vols.sum() == pytest.approx(want.sum(), rel=1e-6)
    np.testing.assert_allclose(np.sort(vols), np.sort(want), rtol=1e-6)


def test_cadquery_rejects_open_polyhedron(tmp_path):
    _cadquery()
    from freecad_origami.errors import OrigamiError
    from freecad_origami.fabrication.polyhedron import Polyhedron
    from freecad_origami.io.step import write_step
    good = cases()["sheet"][0]
    broken = Polyhedron(good.vertices, good.faces[:-1], name="open panel")
    with pytest.raises(OrigamiError, match="open panel"):
        write_step([broken], tmp_path / "x.step")


def test_thickpanels_object_accepted(tmp_path):
    _cadquery()
    from freecad_origami.io.step import write_step, read_step_volumes
    tp = thick_panels(sheet_2x2(), 0.1)
    assert write_step(tp, tmp_path / "tp.step") == 4
    assert sum(read_step_volumes(tmp_path / "tp.step")) == pytest.approx(tp.total_volume,
                                                                         rel=1e-9)


# ------------------------------------------------------------------ FreeCAD
def _freecad_available_here():
    if not os.path.exists(os.path.join(FREECAD_LIB, "FreeCAD.so")):
        return False, f"FreeCAD's lib is not installed ({FREECAD_LIB})"
    if int(np.__version__.split(".")[0]) >= 2:
        return False, ("FreeCAD's Part runs on Debian's /usr/bin/python3 (numpy 1.x); this "
                       "interpreter has numpy 2 — run `/usr/bin/python3 -m pytest "
                       "tests/core/test_step.py` (the venv covers it through a subprocess)")
    return True, ""


def _import_part():
    ok, why = _freecad_available_here()
    if not ok:
        pytest.skip(why)
    if FREECAD_LIB not in sys.path:
        sys.path.append(FREECAD_LIB)
    try:
        import FreeCAD  # noqa: F401
        import Part  # noqa: F401
    except ImportError as exc:
        pytest.skip(f"FreeCAD cannot be imported here: {exc}")


@pytest.mark.parametrize("case", ["sheet", "miura", "hinges"])
def test_freecad_part_round_trip_in_process(case, tmp_path):
    _import_part()
    from freecad_origami.app.part_step import (polyhedra_to_part_shapes, write_step_freecad,
                                         read_step_volumes_freecad)
    solids = cases()[case]
    shapes = polyhedra_to_part_shapes(solids)
    assert len(shapes) == len(solids) and all(s.isValid() for s in shapes)
    np.testing.assert_allclose([s.Volume for s in shapes], [s.volume for s in solids],
                               rtol=1e-9)
    path = tmp_path / f"{case}.step"
    assert write_step_freecad(solids, path) == len(solids)
    vols = read_step_volumes_freecad(path)
    assert len(vols) == len(solids)
    assert sum(vols) == pytest.approx(sum(s.volume for s in solids), rel=1e-6)


_FC_SCRIPT = textwrap.dedent("""
    import json, sys
    sys.path.append({lib!r})
    sys.path.insert(0, {root!r})
    import FreeCAD, Part
    out = {{}}
    for path in sys.argv[1:]:
        shape = Part.Shape()
        shape.read(path)
        out[path] = [[s.Volume, s.isValid(), all(sh.isClosed() for sh in s.Shells)]
                     for s in shape.Solids]
    print(json.dumps(out))
""")


def test_cadquery_file_reimports_in_freecad(tmp_path):
    """The file written by cadquery in the venv, read by FreeCAD's Part (system python)."""
    _cadquery()
    if not (os.path.exists(SYSTEM_PY) and os.path.exists(os.path.join(FREECAD_LIB,
                                                                      "FreeCAD.so"))):
        pytest.skip("FreeCAD (Debian package, /usr/bin/python3) is not installed")
    from freecad_origami.io.step import write_step
    paths, want = [], {}
    for case, solids in cases().items():
        p = str(tmp_path / f"{case}.step")
        write_step(solids, p)
        paths.append(p)
        want[p] = [s.volume for s in solids]
    script = _FC_SCRIPT.format(lib=FREECAD_LIB, root=ROOT)
    res = subprocess.run([SYSTEM_PY, "-c", script] + paths, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    got = json.loads(res.stdout.strip().splitlines()[-1])
    for p in paths:
        info = got[p]
        assert len(info) == len(want[p])
        assert all(valid and closed for _, valid, closed in info)
        assert sum(v for v, _, _ in info) == pytest.approx(sum(want[p]), rel=1e-6)


def _box_with_a_gap(gap):
    """A unit cube whose top face uses its own copy of corner 4, moved by ``gap``: the edges
    at that corner have no opposite face (an open shell with a crack ``gap`` wide)."""
    from freecad_origami.fabrication.polyhedron import Polyhedron
    X = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                  [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], dtype=float)
    faces = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6],
             [3, 0, 4, 7]]
    X = np.vstack([X, X[4] + [gap, 0.0, 0.0]])
    faces[1] = [8, 5, 6, 7]
    return Polyhedron(X, faces, name="box with a gap")


@pytest.mark.parametrize("gap", [1e-7, 1e-6, 1e-3])
def test_cadquery_refuses_a_shell_with_a_gap_the_sewing_would_close(gap, tmp_path):
    """The sewing tolerances (1e-7, 1e-5 of the size) and the vertex merge (1e-6) used to
    close a crack of that width and write the open box as a closed solid."""
    _cadquery()
    from freecad_origami.errors import OrigamiError
    from freecad_origami.io.step import write_step
    path = tmp_path / "open-box.step"
    with pytest.raises(OrigamiError, match=r"box with a gap: .*not form a closed shell.*"
                                           r"no opposite face"):
        write_step([_box_with_a_gap(gap)], path)
    assert not path.exists()


def test_cadquery_duplicate_vertices_at_rounding_are_one(tmp_path):
    """A copy of a corner within the data's precision (1e-9 of the size: rounding) is the
    same vertex: the box is closed and written, with the cube's volume."""
    _cadquery()
    from freecad_origami.io.step import write_step, read_step_solids
    path = tmp_path / "box.step"
    assert write_step([_box_with_a_gap(1e-12)], path) == 1
    (vol, valid, closed), = read_step_solids(path)
    assert valid and closed and vol == pytest.approx(1.0, rel=1e-9)
