"""OBJ reader/writer (Freeform Origami dialect): round trips, #e lines, vt, bad files."""
import os
import random
import warnings
from pathlib import Path

import numpy as np
import pytest

from freecad_origami.core.surface import Surface
from freecad_origami.errors import FileFormatError, InvalidSurfaceError, OrigamiWarning
from freecad_origami.io.fold import read_fold
from freecad_origami.io.obj import read_obj, write_obj


def _shared():
    env = os.environ.get("ORIGAMI_SHARED")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2].parent / "shared"


EXTERNAL = _shared() / "data" / "external"
needs_data = pytest.mark.skipif(not EXTERNAL.is_dir(),
                                reason=f"shared data not found at {EXTERNAL} (set ORIGAMI_SHARED)")

# Origami Simulator style: v / vt / f a/b / #e. The vt indices differ from the v indices
# on purpose (vt 1 belongs to v 4, …) and the second face uses negative (relative) indices,
# to check the corner-wise mapping.
SIM_OBJ = """#output from http://apps.amandaghassaei.com/OrigamiSimulator/
# 4vertices
v 0 0 0
v 1 0 0
v 1 1 0.25
v 0 1 0
# uv texture coords
vt 0 1
vt 0 0
vt 1 0
vt 0.5 0.5
vt 1 1
# 2 faces
f 1/2 2/3 4/1
f -3/-3 -2/5 -1/1
# 5 edges
#e 1 2 0 0
#e 2 3 0 0
#e 3 4 0 0
#e 4 1 0 0
#e 2 4 2 0
"""


def _write(tmp_path, text, name="m.obj"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _square():
    X = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    return Surface(X, [[0, 1, 3], [1, 2, 3]])


def test_read_origami_simulator_dialect(tmp_path):
    s = read_obj(_write(tmp_path, SIM_OBJ))
    assert s.n_vertices == 4 and s.n_panels == 2 and len(s.edges) == 5
    assert s.vertices[2].tolist() == [1, 1, 0.25]
    assert sorted(tuple(sorted(p.tolist())) for p in s.panels) == [(0, 1, 3), (1, 2, 3)]
    assert s.metadata["crease_pattern"].tolist() == [[0, 0], [1, 0], [1, 1], [0, 1]]
    e = s.edge_index(1, 3)
    assert s.assignment[e] == "V"
    assert np.isnan(s.fold_angle[e])  # Origami Simulator writes 0 = unknown
    assert (s.assignment[s.boundary_edges] == "B").all()
    assert (s.fold_angle[s.boundary_edges] == 0).all()


def test_out_of_range_corner(tmp_path):
    text = SIM_OBJ.replace("f 1/2 2/3 4/1", "f 1/2 2/3 5/1")
    with pytest.raises(FileFormatError, match=r"m\.obj: line 14: vertex index 5 is out of range"):
        read_obj(_write(tmp_path, text))
    text = SIM_OBJ.replace("f 1/2 2/3 4/1", "f 1/2 2/3 4/-6")
    with pytest.raises(FileFormatError, match=r"line 14: relative texture index -6"):
        read_obj(_write(tmp_path, text))


def test_obj_round_trip_with_edges_and_vt(tmp_path):
    s = _square()
    a = s.assignment.copy()
    f = s.fold_angle.copy()
    a[s.edge_index(1, 3)] = "M"
    f[s.edge_index(1, 3)] = -45.5
    f[s.boundary_edges] = 0.0
    s = s.with_edge_data(a, f)
    cp = np.array([[2, 2], [4, 2], [4, 3], [2, 3]], dtype=float)  # 2 × 1, normalised to 1 × 0.5
    p = tmp_path / "sq.obj"
    write_obj(s, p, crease_pattern=cp)
    text = p.read_text()
    assert "#e 2 4 3 -45.5" in text and "vt 1 0.5" in text and "f 1/1 2/2 4/4" in text
    t = read_obj(p)
    assert np.array_equal(t.vertices, s.vertices)
    assert all(np.array_equal(x, y) for x, y in zip(t.panels, s.panels))
    assert np.array_equal(t.edges, s.edges)
    assert np.array_equal(t.assignment, s.assignment)
    assert np.array_equal(t.fold_angle, s.fold_angle)
    assert t.metadata["crease_pattern"].tolist() == [[0, 0], [1, 0], [1, 0.5], [0, 0.5]]
    # the stored crease pattern is written again by default, unchanged
    q = tmp_path / "again.obj"
    write_obj(t, q)
    assert read_obj(q).metadata["crease_pattern"].tolist() == \
        t.metadata["crease_pattern"].tolist()
    assert [x.name for x in sorted(tmp_path.iterdir())] == ["again.obj", "sq.obj"]


def test_obj_sign_follows_type_and_letters_extension(tmp_path):
    s = _square()
    a = s.assignment.copy()
    a[s.edge_index(1, 3)] = "U"
    a[s.edge_index(0, 1)] = "C"
    s = s.with_edge_data(a)
    p = tmp_path / "u.obj"
    write_obj(s, p)
    text = p.read_text()
    assert "#e 2 4 1 0 U" in text and "#e 1 2 0 0 C" in text and "vt" not in text
    t = read_obj(p)
    assert np.array_equal(t.assignment, s.assignment)
    assert "crease_pattern" not in t.metadata
    # a valley given a negative angle is still a valley fold
    q = _write(tmp_path, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 4\nf 2 3 4\n"
                         "#e 2 4 2 -30\n#e\t1 2 0 0\n")
    t = read_obj(q)
    assert t.fold_angle[t.edge_index(1, 3)] == 30 and t.assignment[t.edge_index(1, 3)] == "V"
    assert t.fold_angle[t.edge_index(0, 1)] == 0


@needs_data
@pytest.mark.parametrize("name", ["fold-spec/squaretwist.fold", "fold-spec/box.fold",
                                  "origami-simulator/BoxPleatPyramid.fold"])
def test_obj_round_trip_real_models(tmp_path, name):
    s = read_fold(EXTERNAL / name)
    p = tmp_path / "m.obj"
    write_obj(s, p, crease_pattern=s.vertices[:, [0, 2]] * 3 + 1)
    t = read_obj(p)
    assert np.array_equal(t.vertices, s.vertices)
    assert [x.tolist() for x in t.panels] == [x.tolist() for x in s.panels]
    # written with the meaning of the geometry (issue 11: the box's letters contradict it)
    from freecad_origami.io.fold import meaningful_edge_data
    sa, sf = meaningful_edge_data(s)
    assert np.array_equal(t.assignment, sa)
    both = np.isfinite(sf) & np.isfinite(t.fold_angle)
    assert np.allclose(t.fold_angle[both], sf[both], rtol=0, atol=1e-9)
    mv = np.isin(sa, ["M", "V"]) & np.isfinite(sf) & (sf != 0)
    assert np.array_equal(np.isfinite(t.fold_angle[mv]), np.ones(mv.sum(), bool))
    cp = t.metadata["crease_pattern"]
    assert cp.min() == 0 and cp.max() == 1


def test_vt_without_face_references_maps_by_index(tmp_path):
    p = _write(tmp_path, "v 0 0 0\nv 2 0 0\nv 0 2 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1 2 3\n")
    assert read_obj(p).metadata["crease_pattern"].tolist() == [[0, 0], [1, 0], [0, 1]]
    p = _write(tmp_path, "v 0 0 0\nv 2 0 0\nv 0 2 0\nvt 0 0\nvt 1 0\nf 1 2 3\n")
    with pytest.warns(OrigamiWarning, match="2 vt lines for 3 vertices"):
        assert "crease_pattern" not in read_obj(p).metadata


def test_texture_seam_is_not_a_crease_pattern(tmp_path):
    text = ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n"
            "f 1/1 2/2 4/4\nf 2/5 3/3 4/4\n")
    with pytest.warns(OrigamiWarning, match="vertex 2 has two different vt"):
        s = read_obj(_write(tmp_path, text))
    assert "crease_pattern" not in s.metadata and s.n_panels == 2
    text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nf 1/1 2/2 3/3\nf 1 3 4\n"
    with pytest.warns(OrigamiWarning, match="vertex 4 has no vt"):
        assert "crease_pattern" not in read_obj(_write(tmp_path, text)).metadata


def test_obj_other_statements_ignored(tmp_path):
    text = ("mtllib x.mtl\no thing\ng group\ns off\nusemtl red\nv 0 0 0 1\nv 1 0 0 1\n"
            "v 0 1 0 1\nvn 0 0 1\nf 1//1 2//1 3//1\nl 1 2\n# comment\n#edge 1 2 3\n")
    s = read_obj(_write(tmp_path, text))
    assert s.n_panels == 1 and s.vertices.tolist() == [[0, 0, 0], [1, 0, 0], [0, 1, 0]]


BASE = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
OBJ_BAD = [
    ("no vertices", "f 1 2 3\n", "no vertices"),
    ("no faces", BASE, "no faces"),
    ("index zero", BASE + "f 0 1 2\n", "line 5: vertex index 0"),
    ("index range", BASE + "f 1 2 9\n", "line 5: vertex index 9 is out of range"),
    ("relative range", BASE + "f -5 1 2\n", "line 5: relative vertex index -5"),
    ("index text", BASE + "f 1 a 3\n", "line 5: vertex index 'a' is not an integer"),
    ("corner form", BASE + "f 1/1/1/1 2 3\n", "face corner '1/1/1/1'"),
    ("two corners", BASE + "f 1 2\n", "line 5: a face needs at least 3 corners"),
    ("tex range", BASE + "vt 0 0\nf 1/1 2/2 3/1\n", "line 6: texture index 2 is out of range"),
    ("coord text", "v 0 0 x\n" + BASE[8:] + "f 1 2 3\n", "line 1: 'v': 'x' is not a number"),
    ("coord nan", "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1: 'v': coordinate 'nan' is not finite"),
    ("coord few", "v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1: 'v' needs at least 3 numbers"),
    ("e type", BASE + "f 1 2 3 4\n#e 1 2 7 0\n", "line 6: '#e' type 7 is unknown"),
    ("e not edge", BASE + "f 1 2 3 4\n#e 1 3 2 0\n", r"line 6: #e 1 3: these vertices are not joined"),
    ("e range", BASE + "f 1 2 3 4\n#e 1 9 2 0\n", "#e vertex 9 is out of range"),
    ("e zero", BASE + "f 1 2 3 4\n#e 0 1 2 0\n", "indices start at 1"),
    ("e short", BASE + "f 1 2 3 4\n#e 1 2\n", "'#e' needs"),
    ("e text", BASE + "f 1 2 3 4\n#e 1 b 2 0\n", "must be integers"),
    ("e angle", BASE + "f 1 2 3 4\n#e 1 2 2 x\n", "angle 'x' is not a number"),
    ("e angle range", BASE + "f 1 2 3 4\n#e 1 2 2 400\n", "outside"),
    ("e letter", BASE + "f 1 2 3 4\n#e 1 2 2 0 Q\n", "assignment 'Q'"),
    ("e loop", BASE + "f 1 2 3 4\n#e 2 2 2 0\n", "joins a vertex to itself"),
    ("e duplicate", BASE + "f 1 2 3 4\n#e 1 2 0 0\n#e 2 1 0 0\n", "line 7: #e 2 1 repeats the edge of line 6"),
    ("face repeat", BASE + "f 1 2 2\n", "repeats vertex 1"),
    ("non-manifold", BASE + "v 1 0 1\nv 1 0 -1\nf 1 2 3\nf 2 1 5\nf 1 2 6\n", "non-manifold"),
    ("components", BASE + "v 5 5 0\nv 6 5 0\nv 5 6 0\nf 1 2 3\nf 5 6 7\n", "separate components"),
]


@pytest.mark.parametrize("name, text, match", OBJ_BAD, ids=[c[0] for c in OBJ_BAD])
def test_bad_obj(tmp_path, name, text, match):
    p = _write(tmp_path, text, "bad.obj")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(FileFormatError, match=match) as info:
            read_obj(p)
    assert str(p) in str(info.value)
    if name in ("non-manifold", "components", "face repeat"):
        assert isinstance(info.value.__cause__, InvalidSurfaceError)


def test_obj_unreadable(tmp_path):
    with pytest.raises(FileFormatError, match="cannot read"):
        read_obj(tmp_path / "nope.obj")
    p = tmp_path / "bin.obj"
    p.write_bytes(b"v 0 0 0\x00\x01")
    with pytest.raises(FileFormatError, match="not a text file"):
        read_obj(p)


def test_write_obj_bad_crease_pattern(tmp_path):
    s = _square()
    with pytest.raises(FileFormatError, match=r"\(4, 2\) array"):
        write_obj(s, tmp_path / "a.obj", crease_pattern=np.zeros((3, 2)))
    with pytest.raises(FileFormatError, match="row 2"):
        write_obj(s, tmp_path / "a.obj", crease_pattern=[[0, 0], [1, 0], [np.nan, 1], [0, 1]])
    with pytest.raises(FileFormatError, match="zero extent"):
        write_obj(s, tmp_path / "a.obj", crease_pattern=np.ones((4, 2)))
    with pytest.raises(FileFormatError, match="not a numeric"):
        write_obj(s, tmp_path / "a.obj", crease_pattern=[["a", "b"]] * 4)
    assert not list(tmp_path.iterdir())


def test_fuzz_obj_only_file_format_errors(tmp_path):
    rng = random.Random(7)
    base = SIM_OBJ
    p = tmp_path / "fuzz.obj"
    alphabet = "0123456789-./ vtfe#\n"
    loaded = 0
    for trial in range(400):
        t = list(base)
        for _ in range(rng.randint(1, 4)):
            i = rng.randrange(len(t))
            op = rng.random()
            if op < 0.4:
                del t[i]
            elif op < 0.8:
                t[i] = rng.choice(alphabet)
            else:
                t.insert(i, rng.choice(alphabet))
        p.write_text("".join(t))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                s = read_obj(p)
            except FileFormatError:
                continue
        loaded += 1
        assert isinstance(s, Surface)
    assert loaded > 0
