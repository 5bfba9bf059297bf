"""Tests of the planar-graph tools: faces of a planar graph, arrangement of segments."""
import json
import os
import time

import numpy as np
import pytest

from freecad_origami.core.planar import (arrange_segments, planar_faces, prune_dangling_edges,
                                         signed_area)
from freecad_origami.errors import InvalidSurfaceError

DATA = os.path.join(os.path.join(os.environ.get("ORIGAMI_SHARED", os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared")), "data", "external"), "origami-simulator")


def _canon(cycle):
    """A face cycle as a tuple starting at its smallest vertex (orientation kept)."""
    c = [int(v) for v in cycle]
    i = c.index(min(c))
    return tuple(c[i:] + c[:i])


def _face_set(faces):
    return {_canon(f) for f in faces}


# ------------------------------------------------------------------- planar_faces
def test_square_with_diagonal():
    P = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    E = [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2]]
    faces = planar_faces(P, E)
    assert _face_set(faces) == {(0, 1, 2), (0, 2, 3)}
    for f in faces:
        assert signed_area(P[f]) == pytest.approx(0.5)


def test_grid_faces_are_all_ccw_quads():
    n = 4
    ij = np.array([(i, j) for j in range(n + 1) for i in range(n + 1)], float)
    idx = lambda i, j: j * (n + 1) + i  # noqa: E731
    E = [[idx(i, j), idx(i + 1, j)] for j in range(n + 1) for i in range(n)] + \
        [[idx(i, j), idx(i, j + 1)] for j in range(n) for i in range(n + 1)]
    rng = np.random.default_rng(1)
    E = np.array(E)[rng.permutation(len(E))]      # order must not matter
    E[::3] = E[::3, ::-1]                          # nor edge direction
    faces = planar_faces(ij, E)
    assert len(faces) == n * n
    expected = {_canon([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)])
                for j in range(n) for i in range(n)}
    assert _face_set(faces) == expected
    assert all(signed_area(ij[f]) == pytest.approx(1.0) for f in faces)


def test_ring_with_hole_connected_by_corner_edges():
    # outer square 0-3, inner square 4-7, corners joined: 4 trapezoids + the inner square
    P = np.array([[0, 0], [4, 0], [4, 4], [0, 4], [1, 1], [3, 1], [3, 3], [1, 3]], float)
    E = [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4],
         [0, 4], [1, 5], [2, 6], [3, 7]]
    faces = planar_faces(P, E)
    assert _face_set(faces) == {(0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (0, 4, 7, 3),
                                (4, 5, 6, 7)}
    total = sum(signed_area(P[f]) for f in faces)
    assert total == pytest.approx(16.0)


def test_disconnected_hole_is_documented_behaviour():
    # inner square not connected: the outer face is returned whole, the inner one too
    P = np.array([[0, 0], [4, 0], [4, 4], [0, 4], [1, 1], [3, 1], [3, 3], [1, 3]], float)
    E = [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4]]
    faces = planar_faces(P, E)
    assert _face_set(faces) == {(0, 1, 2, 3), (4, 5, 6, 7)}


def test_dangling_edges_are_pruned():
    # square with diagonal + a spur inside (tree of two edges) + a spur outside
    P = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.7, 0.2], [0.8, 0.1], [2, 2]], float)
    E = [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 4], [4, 5], [2, 6]]
    faces, used = planar_faces(P, E, return_edges=True)
    assert _face_set(faces) == {(0, 1, 2), (0, 2, 3)}
    assert used.tolist() == [True] * 5 + [False] * 3


def test_bridge_between_two_squares_is_dropped():
    P = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [2, 0], [3, 0], [3, 1], [2, 1]], float)
    E = [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4], [1, 4]]
    faces, used = planar_faces(P, E, return_edges=True)
    assert _face_set(faces) == {(0, 1, 2, 3), (4, 5, 6, 7)}
    assert not used[8] and used[:8].all()
    # every face uses each edge at most once
    for f in faces:
        assert len(set(map(int, f))) == len(f)


def test_bridge_to_inner_hole_is_dropped():
    # inner triangle joined to the outer square by one edge (a bridge)
    P = np.array([[0, 0], [4, 0], [4, 4], [0, 4], [1, 1], [2, 1], [1.5, 2]], float)
    E = [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 4], [0, 4]]
    faces = planar_faces(P, E)
    assert _face_set(faces) == {(0, 1, 2, 3), (4, 5, 6)}


def test_duplicates_loops_and_bad_input():
    P = np.array([[0, 0], [1, 0], [0, 1]], float)
    faces = planar_faces(P, [[0, 1], [1, 0], [1, 2], [2, 0], [2, 2]])
    assert _face_set(faces) == {(0, 1, 2)}
    assert planar_faces(P, np.zeros((0, 2), int)) == []
    with pytest.raises(InvalidSurfaceError, match="edge 1"):
        planar_faces(P, [[0, 1], [1, 5]])


def test_prune_dangling_edges_keeps_cycles():
    E = np.array([[0, 1], [1, 2], [2, 0], [2, 3], [3, 4], [5, 6]])
    assert prune_dangling_edges(7, E).tolist() == [True, True, True, False, False, False]


def test_planar_faces_on_real_fold_file_matches_its_faces():
    d = json.load(open(os.path.join(DATA, "BoxPleatTessellation.fold")))
    X = np.array(d["vertices_coords"], float)[:, [0, 2]]   # the sheet lies in the xz plane
    E = np.array(d["edges_vertices"])
    faces = planar_faces(X, E)
    ref = d["faces_vertices"]
    assert len(faces) == len(ref) == 5625
    # same faces as vertex sets (the file's orientation is in 3D, ours is CCW in (x, z))
    assert {frozenset(map(int, f)) for f in faces} == {frozenset(f) for f in ref}
    assert all(signed_area(X[f]) > 0 for f in faces)


# ------------------------------------------------------------- arrange_segments
def test_crossing_x():
    S = np.array([[[0, 0], [2, 2]], [[0, 2], [2, 0]]], float)
    P, E, src = arrange_segments(S, 1e-9)
    assert len(P) == 5 and len(E) == 4
    centre = np.flatnonzero(np.all(np.isclose(P, [1, 1]), axis=1))
    assert len(centre) == 1
    assert np.bincount(E.ravel())[centre[0]] == 4
    assert sorted(src.tolist()) == [0, 0, 1, 1]
    assert (E[:, 0] < E[:, 1]).all()


def test_t_junction_and_near_miss():
    # vertical stem ending on a horizontal bar, and one ending 1e-7 short (within tol)
    S = np.array([[[0, 0], [4, 0]], [[1, 0], [1, 2]], [[3, 1e-7], [3, 2]]], float)
    P, E, src = arrange_segments(S, 1e-6)
    assert len(E) == 5
    # the stem's drawn end point (3, 1e-7) is kept (computed split points do not move it)
    low = P[np.argmin(np.linalg.norm(P - [3, 0], axis=1))]
    assert np.array_equal(low, [3, 1e-7])
    # the bar is split at x = 1 and x = 3 and keeps its source index
    bar = np.sort(P[E[src == 0]].reshape(-1, 2)[:, 0])
    assert np.allclose(np.unique(np.round(bar, 6)), [0, 1, 3, 4])
    assert np.sum(src == 0) == 3 and np.sum(src == 1) == 1 and np.sum(src == 2) == 1
    # the near-miss stem shares its lower vertex with the bar
    deg = np.bincount(E.ravel(), minlength=len(P))
    assert sorted(deg.tolist()) == [1, 1, 1, 1, 3, 3]


def test_overlapping_collinear_segments():
    # [0,2] and [1,3] overlap on [1,2]; a duplicate [3,2] reversed; a contained [0.5,0.7]
    S = np.array([[[0, 0], [2, 0]], [[1, 0], [3, 0]], [[3, 0], [2, 0]], [[0.5, 0], [0.7, 0]]],
                 float)
    P, E, src = arrange_segments(S, 1e-9)
    xs = np.sort(P[:, 0])
    assert np.allclose(xs, [0, 0.5, 0.7, 1, 2, 3])
    assert len(E) == 5          # 0-.5, .5-.7, .7-1, 1-2, 2-3: no duplicates
    got = {(round(P[u, 0], 9), round(P[v, 0], 9)) for u, v in E}
    got = {tuple(sorted(g)) for g in got}
    assert got == {(0, 0.5), (0.5, 0.7), (0.7, 1), (1, 2), (2, 3)}
    # lowest source wins: [1,2] is covered by 0 and 1 → 0; [2,3] by 1 and 2 → 1;
    # [.5,.7] by 0 and 3 → 0
    srcs = {tuple(sorted((round(P[u, 0], 9), round(P[v, 0], 9)))): int(s)
            for (u, v), s in zip(E, src)}
    assert srcs[(1, 2)] == 0 and srcs[(2, 3)] == 1 and srcs[(0.5, 0.7)] == 0


def test_near_duplicate_endpoints_are_merged_and_short_edges_dropped():
    tol = 1e-6
    S = np.array([[[0, 0], [1, 0]], [[1 + 4e-7, 3e-7], [1, 1]], [[1, 1], [0, 1 + 2e-7]],
                  [[0, 1], [0, 0]], [[0.5, 0.5], [0.5, 0.5 + 1e-7]]], float)
    P, E, src = arrange_segments(S, tol)
    assert len(P) == 4 and len(E) == 4
    assert 4 not in src.tolist()           # the zero-length segment is gone
    assert np.bincount(E.ravel()).tolist() == [2, 2, 2, 2]
    faces = planar_faces(P, E)
    assert len(faces) == 1 and signed_area(P[faces[0]]) == pytest.approx(1.0, abs=1e-6)
    # drawn end points win over computed points; (1,0) merges with (1+4e-7, 3e-7) → mean
    corner = P[np.argmin(np.linalg.norm(P - [1, 0], axis=1))]
    assert np.allclose(corner, [1 + 2e-7, 1.5e-7], atol=1e-12)


def test_crossing_through_an_existing_vertex_gives_one_vertex():
    # three lines through the origin: one vertex of degree 6
    S = np.array([[[-1, 0], [1, 0]], [[0, -1], [0, 1]], [[-1, -1], [1, 1]]], float)
    P, E, src = arrange_segments(S, 1e-9)
    assert len(P) == 7 and len(E) == 6
    assert np.bincount(E.ravel()).max() == 6


def test_arrangement_agrees_with_brute_force_on_random_lines():
    rng = np.random.default_rng(7)
    S = rng.random((40, 2, 2))
    P, E, src = arrange_segments(S, 1e-9)
    # brute force: count proper crossings of each pair
    n_cross = 0
    for i in range(len(S)):
        for j in range(i + 1, len(S)):
            p, r = S[i, 0], S[i, 1] - S[i, 0]
            q, s = S[j, 0], S[j, 1] - S[j, 0]
            den = r[0] * s[1] - r[1] * s[0]
            t = ((q - p)[0] * s[1] - (q - p)[1] * s[0]) / den
            u = ((q - p)[0] * r[1] - (q - p)[1] * r[0]) / den
            n_cross += (0 < t < 1) and (0 < u < 1)
    assert len(P) == 2 * len(S) + n_cross
    assert len(E) == len(S) + 2 * n_cross
    # edges do not cross any more: total length preserved
    L_in = np.linalg.norm(S[:, 1] - S[:, 0], axis=1).sum()
    L_out = np.linalg.norm(P[E[:, 1]] - P[E[:, 0]], axis=1).sum()
    assert L_out == pytest.approx(L_in, rel=1e-12)


def test_arrangement_speed_5000_segments():
    # 2500 horizontal + 2500 vertical unit segments of a grid drawn as pieces, plus
    # 100 long crossing lines: 5100 segments
    n = 50
    h = [[[i, j], [i + 1, j]] for j in range(n + 1) for i in range(n)]
    v = [[[i, j], [i, j + 1]] for i in range(n + 1) for j in range(n)]
    long_h = [[[0, j + 0.5], [n, j + 0.5]] for j in range(n)]
    long_v = [[[i + 0.5, 0], [i + 0.5, n]] for i in range(n)]
    S = np.array(h + v + long_h + long_v, float)
    assert len(S) >= 5000
    t0 = time.perf_counter()
    P, E, src = arrange_segments(S, 1e-6 * n)
    dt = time.perf_counter() - t0
    print(f"arrange_segments: {dt:.2f} s (speed is measured by benchmarks/run.py)")
    # (n+1)^2 grid vertices + crossings of long lines with grid lines (2 n (n+1))
    # and with each other (n^2)
    assert len(P) == (n + 1) ** 2 + 2 * n * (n + 1) + n * n
    faces = planar_faces(P, E)
    assert len(faces) == (2 * n) ** 2
    assert sum(signed_area(P[f]) for f in faces) == pytest.approx(n * n)


def test_bad_segments():
    with pytest.raises(InvalidSurfaceError):
        arrange_segments(np.zeros((3, 3)), 1e-6)
    with pytest.raises(InvalidSurfaceError, match="segment 1"):
        arrange_segments(np.array([[[0, 0], [1, 0]], [[0, np.nan], [1, 1]]]), 1e-6)
    P, E, src = arrange_segments(np.zeros((0, 2, 2)), 1e-6)
    assert len(P) == len(E) == len(src) == 0
