"""The Surface model: derived topology, geometry and validation."""
import math
import warnings

import numpy as np
import pytest

from freecad_origami.core.surface import Surface
from freecad_origami.errors import InvalidSurfaceError, OrigamiWarning

CUBE_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
CUBE_F = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]


def grid(n=4, m=None):
    m = m or n
    V = [(i, j) for j in range(m) for i in range(n)]
    F = [(j * n + i, j * n + i + 1, (j + 1) * n + i + 1, (j + 1) * n + i)
         for j in range(m - 1) for i in range(n - 1)]
    return V, F


def test_cube_topology_and_outward_orientation():
    # flip two faces on input: orientation must be repaired and made outward
    F = [CUBE_F[0][::-1]] + CUBE_F[1:]
    F[3] = F[3][::-1]
    s = Surface(CUBE_V, F)
    assert s.kind == "closed"
    assert s.euler_characteristic == 2
    assert len(s.edges) == 12 and len(s.foldlines) == 12 and len(s.boundary_edges) == 0
    assert len(s.interior_vertices) == 8 and s.boundary_loops == [] and s.holes == []
    centre = np.array([0.5, 0.5, 0.5])
    outward = np.einsum("ij,ij->i", s.panel_normals, s.panel_centroids - centre)
    assert np.all(outward > 0.49)
    # each edge: one half-edge in each direction
    assert np.all(s.edge_panels >= 0)
    np.testing.assert_allclose(s.vertex_angle_sums, 1.5 * np.pi)
    np.testing.assert_allclose(s.panel_areas, 1.0)
    # convex closed polyhedron seen from outside: all folds are mountains, -90 degrees
    np.testing.assert_allclose(s.fold_angles, -np.pi / 2)


def test_grid_disk():
    V, F = grid(4)
    s = Surface(V, F)
    assert s.kind == "disk" and s.euler_characteristic == 1
    assert s.vertices.shape == (16, 3) and np.all(s.vertices[:, 2] == 0)
    assert len(s.edges) == 24 and len(s.foldlines) == 12 and len(s.boundary_edges) == 12
    assert sorted(s.interior_vertices.tolist()) == [5, 6, 9, 10]
    assert len(s.boundary_loops) == 1 and len(s.boundary_loops[0]) == 12
    assert s.holes == []
    assert np.array_equal(s.outer_boundary, s.boundary_loops[0])
    assert s.is_flat
    # the normals point to +z for a flat sheet
    np.testing.assert_allclose(s.panel_normals, [[0, 0, 1]] * 9)
    # fans: interior vertices have 4 corners, CCW; sector angles pi/2
    for v in s.interior_vertices:
        fan = s.vertex_fans[v]
        assert len(fan) == 4
        assert np.allclose(s.sector_angles[fan], np.pi / 2)
        # consecutive corners are CCW: the outgoing edge directions turn by +90 degrees
        X = s.vertices
        d = [X[s.halfedges[h, 1]] - X[v] for h in fan]
        for a, b in zip(d, d[1:] + d[:1]):
            assert np.cross(a, b)[2] > 0
    np.testing.assert_allclose(s.vertex_angle_sums[s.interior_vertices], 2 * np.pi)
    np.testing.assert_allclose(s.kawasaki_error()[s.interior_vertices], 0, atol=1e-12)
    assert np.all(np.isnan(np.delete(s.kawasaki_error(), s.interior_vertices)))
    assert np.all(s.assignment[s.boundary_edges] == "B")
    assert np.all(s.assignment[s.foldlines] == "U")


def test_annulus_has_one_hole():
    V, F = grid(4)
    s = Surface(V, [f for k, f in enumerate(F) if k != 4])
    assert s.kind == "disk with holes"
    assert len(s.boundary_loops) == 2 and len(s.holes) == 1
    assert sorted(s.holes[0].tolist()) == [5, 6, 9, 10]
    assert len(s.outer_boundary) == 12
    assert len(s.interior_vertices) == 0
    assert s.euler_characteristic == 0


def test_square_tube_kind():
    V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
    s = Surface(V, CUBE_F[2:])
    assert s.kind == "disk with holes"
    assert len(s.boundary_loops) == 2 and len(s.holes) == 1
    assert len(s.foldlines) == 4


def test_valley_fold_sign():
    # two triangles hinged on the y axis, both wings raised towards +z: a valley (FOLD: positive)
    a = math.radians(30)
    V = [(0, 0, 0), (0, 1, 0), (-math.cos(a), 0.5, math.sin(a)), (math.cos(a), 0.5, math.sin(a))]
    s = Surface(V, [(0, 2, 1), (0, 1, 3)])
    e = s.edge_index(0, 1)
    assert s.foldlines.tolist() == [e]
    # normals (after orientation) point up-ish
    assert np.all(s.panel_normals[:, 2] > 0)
    assert s.fold_angles[e] == pytest.approx(2 * a)
    # mirror through z: a mountain
    W = np.array(V) * [1, 1, -1]
    m = Surface(W, [(0, 2, 1), (0, 1, 3)])
    assert m.fold_angles[m.edge_index(0, 1)] == pytest.approx(-2 * a)


def test_planarity_error_and_sector_angles_nonconvex():
    # an L-shaped planar hexagon (reflex corner) and a warped quad
    L = Surface([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], [(0, 1, 2, 3, 4, 5)])
    assert L.planarity_error[0] < 1e-15
    assert L.vertex_angle_sums.sum() == pytest.approx(4 * np.pi)  # (n-2)·pi for a hexagon
    assert np.isclose(L.sector_angles, 1.5 * np.pi).sum() == 1
    warped = Surface([(0, 0, 0), (1, 0, 0.1), (1, 1, 0), (0, 1, 0.1)], [(0, 1, 2, 3)])
    assert warped.planarity_error[0] == pytest.approx(0.05, rel=1e-6)


def test_with_vertices_shares_topology_and_checks_shape():
    V, F = grid(3)
    s = Surface(V, F, assignment={(1, 4): "M", (3, 4): "V"})
    _ = s.foldlines, s.vertex_fans
    t = s.with_vertices(s.vertices + [0, 0, 1])
    assert t.__dict__["foldlines"] is s.__dict__["foldlines"]
    assert t.assignment[t.edge_index(1, 4)] == "M" and t.assignment[t.edge_index(3, 4)] == "V"
    np.testing.assert_allclose(t.vertices[:, 2], 1)
    with pytest.raises(InvalidSurfaceError, match="expected 9 vertices"):
        s.with_vertices(np.zeros((3, 3)))
    # read-only views
    with pytest.raises(ValueError):
        s.vertices[0, 0] = 5


def test_edge_data_arrays_and_errors():
    V, F = grid(3)
    s = Surface(V, F)
    a = s.assignment.copy()
    a[s.foldlines] = "V"
    t = s.with_edge_data(assignment=a, fold_angle=np.where(a == "V", 90.0, np.nan))
    assert (t.assignment == "V").sum() == 4
    assert np.nansum(t.fold_angle) == 360
    with pytest.raises(InvalidSurfaceError, match="unknown assignment 'X'"):
        Surface(V, F, assignment={(1, 4): "X"})
    with pytest.raises(InvalidSurfaceError, match=r"\(0, 4\), which is not an edge"):
        Surface(V, F, assignment={(0, 4): "M"})
    with pytest.raises(InvalidSurfaceError, match="12 edges"):
        Surface(V, F, fold_angle=[1.0, 2.0])


@pytest.mark.parametrize("vertices, panels, message", [
    ([(0, 0), (1, 0), (0, 1)], [(0, 1, 3)], "panel 0 refers to vertex 3, out of range"),
    ([(0, 0), (1, 0), (0, 1)], [(0, 1, 1)], "panel 0 repeats vertex 1"),
    ([(0, 0), (1, 0), (0, 1)], [(0, 1)], "panel 0 has 2 vertices"),
    ([(0, 0), (1, 0), (2, 0)], [(0, 1, 2)], "panel 0 is degenerate"),
    ([(0, 0), (1, 0), (np.nan, 1)], [(0, 1, 2)], "vertex 2 has a non-finite coordinate"),
    ([(0, 0), (1, 0), (np.inf, 1)], [(0, 1, 2)], "vertex 2 has a non-finite coordinate"),
    ([(0, 0, 0, 0)], [(0, 0, 0)], "V × 2 or V × 3"),
    ([(0, 0), (1, 0), (0, 1)], [], "no panels"),
    ([(0, 0), (1, 0), (0, 1)], [(0, 1, "a")], "integer vertex indices"),
    ([(0, 0), (1, 0), (0, 1), (5, 5), (6, 5), (5, 6)], [(0, 1, 2), (3, 4, 5)],
     "2 separate components"),
    # three triangles on one edge
    ([(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1)], [(0, 1, 2), (1, 0, 3), (0, 1, 4)],
     r"non-manifold edge \(0, 1\): shared by 3 panels"),
    # bow-tie: two triangles sharing only vertex 0
    ([(0, 0), (1, 0), (1, 1), (-1, 0), (-1, -1)], [(0, 1, 2), (0, 3, 4)], "components"),
])
def test_validation_names_the_problem(vertices, panels, message):
    with pytest.raises(InvalidSurfaceError, match=message):
        Surface(vertices, panels)


def test_non_orientable_moebius_strip():
    # a Möbius strip of 5 quads
    n = 5
    V, F = [], []
    for k in range(n):
        t = 2 * np.pi * k / n
        for s in (-0.3, 0.3):
            r = 1 + s * np.cos(t / 2)
            V.append((r * np.cos(t), r * np.sin(t), s * np.sin(t / 2)))
    for k in range(n):
        a, b = 2 * k, 2 * k + 1
        if k < n - 1:
            c, d = 2 * k + 3, 2 * k + 2
        else:  # the half twist: join to the first rung swapped
            c, d = 0, 1
        F.append((a, b, c, d))
    with pytest.raises(InvalidSurfaceError, match="not orientable"):
        Surface(V, F)


def test_bowtie_vertex_is_non_manifold():
    # two fans at vertex 0 joined through a path of panels elsewhere: a pinched vertex
    V = np.random.default_rng(1).normal(size=(7, 3))
    F = [(0, 1, 2), (2, 1, 5), (2, 5, 6), (6, 5, 4), (0, 4, 6)]
    with pytest.raises(InvalidSurfaceError, match="non-manifold vertex 0"):
        Surface(V, F)


def test_unused_vertex_warns():
    with pytest.warns(OrigamiWarning, match="1 unused vertices"):
        s = Surface([(0, 0), (1, 0), (0, 1), (9, 9)], [(0, 1, 2)])
    assert s.used_vertices.tolist() == [True, True, True, False]
    assert s.interior_vertices.tolist() == []


def test_topology_summary_is_json_ready():
    import json
    V, F = grid(3)
    s = Surface(V, F, name="grid")
    d = json.loads(json.dumps(s.topology_summary()))
    for key in ("vertices", "faces", "edges", "foldlines", "interior_vertices", "boundary_loops",
                "holes", "kind", "euler_characteristic"):
        assert key in d
    assert d["faces"] == 4 and d["interior_vertices"] == 1 and d["kind"] == "disk"


def test_large_grid_is_fast_enough_to_build():
    # topology must be vectorised: a 100 x 100 grid (10,000 vertices) builds in well under seconds
    V, F = grid(100)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = Surface(V, F)
    assert len(s.interior_vertices) == 98 * 98
    assert len(s.foldlines) == 2 * 99 * 98
