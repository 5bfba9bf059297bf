"""The tier's own helpers on hand-made inputs (no consumer needed): the fold-angle sign, the SVG
reading and the alignment the other tests rely on."""
import numpy as np

import interop_support as S


def _hinge(angle_deg):
    """Two unit squares sharing the edge (0,0)–(0,1): face 0 at x ≤ 0 fixed, face 1 (x ≥ 0)
    turned up (+z, the side face 0's normal points to) by angle_deg for a valley."""
    a = np.radians(angle_deg)
    far = [np.cos(a), 0.0, np.sin(a)]
    X = [[0, 0, 0], [0, 1, 0], [-1, 1, 0], [-1, 0, 0], [far[0], 1, far[2]], [far[0], 0, far[2]]]
    # both counter-clockwise seen from +z when flat; face 0 runs 0→1, face 1 runs 1→0
    return {"vertices_coords": X, "faces_vertices": [[0, 1, 2, 3], [0, 5, 4, 1]],
            "edges_vertices": [[0, 1], [1, 2], [2, 3], [3, 0], [0, 5], [5, 4], [4, 1]],
            "edges_assignment": ["V", "B", "B", "B", "B", "B", "B"]}


def test_valley_is_positive_mountain_negative():
    for a in (10.0, 90.0, 150.0):
        up = S.geometric_fold_angles(_hinge(a))
        down = S.geometric_fold_angles(_hinge(-a))
        assert abs(up[0] - a) < 1e-9
        assert abs(down[0] + a) < 1e-9
        assert all(g is None for g in up[1:])
    assert abs(S.geometric_fold_angles(_hinge(0.0))[0]) < 1e-12


def test_svg_lines_with_transform_and_colours(tmp_path):
    svg = tmp_path / "t.svg"
    svg.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg"><g transform="translate(10,0) scale(2)" stroke="#f00">'
        '<line x1="0" y1="0" x2="1" y2="0"/><line x1="1" y1="0" x2="1" y2="1" stroke="#0000FF" '
        'opacity="0.5"/><line x1="1" y1="1" x2="0" y2="0" style="stroke:#000000"/></g></svg>')
    V, E, diag, others = S.drawn_graph(svg)
    assert not others and len(V) == 3 and len(E) == 3
    assert sorted(map(tuple, np.round(V, 9))) == [(10.0, 0.0), (12.0, 0.0), (12.0, 2.0)]
    assert [e[2] for e in E] == ["M", "V", "B"] and [e[3] for e in E] == [1.0, 0.5, 1.0]


def test_align_similar_finds_a_rotated_mirrored_scaled_copy():
    rng = np.random.default_rng(3)
    A = rng.random((30, 2)) * [3.0, 1.0]
    c, s = np.cos(0.7), np.sin(0.7)
    B = (A * [1, -1]) @ np.array([[c, -s], [s, c]]).T * 40.0 + [5.0, -2.0]
    perm = rng.permutation(30)
    m = S.align_similar(A, B[perm])
    assert m == list(perm)
    assert S.align_similar(A, B[perm] + rng.random((30, 2))).count(None) > 0
