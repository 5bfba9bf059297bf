"""Every pattern kind's claim (flat-foldable? rigid-foldable with DOF? only with bending?) is
checked here by computations that do not use the generators' formulas: sector angles and
letters of the built surface (Kawasaki, Maekawa, developability), the bar-and-joint rigidity
matrix (core/rigidity.py) and the rigid-folding simulation (core/folding.py), whose frames
are measured for panel congruence by pairwise distances."""
import warnings

import numpy as np
import pytest

from freecad_origami.core import patterns as P
from freecad_origami.core.folding import simulate_folding
from freecad_origami.core.rigidity import first_order_analysis
from freecad_origami.errors import InvalidSurfaceError, OrigamiError
from surface_checks import congruence_error as _congruence_error   # also imported from here

#: a second valid parameter set per kind, so no claim holds only for the defaults
OTHER = {
    "miura": dict(rows=3, columns=5, a=1.5, b=0.8, angle=50.0, fold=0.3),
    "generalized-miura": dict(rows=3, columns=4, angles=[60, 70, 62, 75, 66],
                              widths=[1, 1.3, 0.8, 1.1], heights=[1, 0.7, 1.2], fold=50.0),
    "eggbox": dict(rows=3, columns=5, a=1.2, b=0.9, hx=0.3, hy=0.5),
    "kresling": dict(sides=7, levels=3, twist=20.0, radius=1.2, height=0.6),
    "yoshimura": dict(sides=8, levels=3, radius=1.0, height=0.4),
    "prismatic-tube": dict(cells=5, a=1.2, b=1.0, angle=55.0, fold=0.35),
    "square-twist": dict(side=1.2, twist=30.0, size=3.5),
    "waterbomb": dict(rows=2, columns=3, fold=40.0),
    "resch-triangle": dict(rows=2, columns=4, a=1.5, fold=40.0),
}

#: why each kind claimed not flat-foldable is not: no flat crease pattern (a vertex's sector
#: angles do not add up to 360°), or developable and Kawasaki but letters that break Maekawa
NOT_FLAT_BECAUSE = {"eggbox": "not developable", "prismatic-tube": "not developable",
                    "resch-triangle": "Maekawa"}


def _cases():
    for kind in P.pattern_names():
        yield pytest.param(kind, {}, id=f"{kind}-default")
        yield pytest.param(kind, OTHER[kind], id=f"{kind}-other")


def test_every_kind_has_a_second_parameter_set():
    assert set(OTHER) == set(P.pattern_names())
    assert len(P.pattern_names()) == 9


def _crease_vertices(s):
    """Vertices where the flat-foldability conditions apply: interior vertices of a sheet;
    for a closed tube the inner ring vertices (the end polygons are not part of the sheet)."""
    side = s.metadata.get("side_vertices")
    return np.asarray(side if side is not None else s.interior_vertices, dtype=np.int64)


def _maekawa_ok(s, vertices):
    E = s.edges
    for v in vertices:
        at = (E[:, 0] == v) | (E[:, 1] == v)
        m = int((s.assignment[at] == "M").sum())
        vv = int((s.assignment[at] == "V").sum())
        if abs(m - vv) != 2:
            return False
    return True


def _folded_state(s):
    """A generic folded state: the surface itself if folded, else a simulated frame at about
    60° of the driver from flat."""
    if not s.is_flat:
        return s
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_folding(s, to_degrees=60.0, frames=2)
    assert len(res.frames) == 3, res.message
    return s.with_vertices(res.frames[-1])


@pytest.mark.parametrize("kind,params", list(_cases()))
def test_claim_flat_foldability(kind, params):
    s = P.make_pattern(kind, **params)
    claim = P.pattern_kind(kind).claim(params)
    vs = _crease_vertices(s)
    assert len(vs) > 0
    defect = float(np.abs(s.angle_defects[vs]).max())
    kawasaki = float(np.nanmax(s.kawasaki_error()[vs]))
    if claim.flat_foldable:
        assert defect <= 1e-9 and kawasaki <= 1e-9, (defect, kawasaki)
        if s.is_flat:                          # letters of a flat crease pattern: Maekawa
            assert _maekawa_ok(s, vs)
    elif NOT_FLAT_BECAUSE[kind] == "Maekawa":  # a crease pattern, but its letters break it
        assert defect <= 1e-9 and kawasaki <= 1e-9, (defect, kawasaki)
        assert not _maekawa_ok(s, vs)
    else:
        assert defect > 1e-3                   # not developable: no flat crease pattern


@pytest.mark.parametrize("kind,params", list(_cases()))
def test_claim_rigid_foldability(kind, params):
    s = P.make_pattern(kind, **params)
    claim = P.pattern_kind(kind).claim(params)
    if claim.rigid_foldable:
        folded = _folded_state(s)
        report = first_order_analysis(folded)
        if claim.dof is not None:
            assert report.first_order_modes == claim.dof, report.summary()
        else:
            assert report.first_order_modes >= claim.min_dof >= 2, report.summary()
        assert report.gap_ratio > 1e4
        # the motion exists: folding on from the folded state, panels stay congruent
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = simulate_folding(folded, frames=6)
        assert len(res.frames) == 7, res.message
        start = np.abs(folded.fold_angles[folded.foldlines]).max()
        reached = max(np.abs(np.radians(a)).max() for a in res.fold_angles)
        assert reached >= start + np.radians(30.0), (np.degrees(start), np.degrees(reached))
        assert max(res.residuals) <= 1e-10 * folded.scale
        assert _congruence_error(folded, res.frames) <= 1e-9
    elif s.is_flat:
        # from flat, no rigid motion follows the letters: the simulation warns that no
        # second-order branch matches them, and the motion it finds folds creases against them
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = simulate_folding(s, to_degrees=60.0, frames=3)
        assert any("no second-order branch matches" in str(w.message) for w in caught)
        fl = s.foldlines
        want = np.where(s.assignment[fl] == "V", 1.0, -1.0)
        rho = s.with_vertices(res.frames[-1]).fold_angles[fl]
        assert ((np.sign(rho) != want) & (np.abs(rho) > 1e-3)).any()
    else:
        assert claim.bending_only and claim.dof == 0
        report = first_order_analysis(s)
        assert report.first_order_modes == 0 and report.gap_ratio > 1e4, report.summary()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = simulate_folding(s, frames=4)
        assert not res.success and len(res.frames) <= 1


def test_a_flat_foldable_claim_is_refuted_by_the_check():
    """The checks can fail: a generalized Miura whose column angles are not mirrored
    (one vertex perturbed) breaks Kawasaki, and a Miura with a flipped crease breaks
    Maekawa."""
    s = P.make_pattern("generalized-miura")
    X = s.vertices.copy()
    v = int(s.interior_vertices[0])
    X[v, 0] += 0.05
    bent = s.with_vertices(X)
    assert np.nanmax(bent.kawasaki_error()[bent.interior_vertices]) > 1e-3
    m = P.make_pattern("miura")
    a = m.assignment.copy()
    e = int(m.foldlines[0])
    a[e] = "V" if a[e] == "M" else "M"
    assert not _maekawa_ok(m.with_edge_data(assignment=a), m.interior_vertices)


def test_fold_parameter_folds_rigidly_to_the_angle():
    flat = P.make_pattern("generalized-miura", rows=2, columns=3)
    folded = P.make_pattern("generalized-miura", rows=2, columns=3, fold=70.0)
    assert folded.n_vertices == flat.n_vertices and not folded.is_flat
    assert np.degrees(np.abs(folded.fold_angles[folded.foldlines])).max() == \
        pytest.approx(70.0, abs=0.5)
    assert _congruence_error(flat, [folded.vertices]) <= 1e-9   # same panels, folded


def test_record_and_parameters_survive():
    s = P.make_pattern("kresling", sides=5, height=0.7)
    rec = P.pattern_info(s)
    assert rec["kind"] == "kresling" and rec["parameters"]["sides"] == 5
    assert rec["parameters"]["height"] == 0.7 and rec["claim"]["bending_only"] is True
    assert s.n_vertices == 15 and s.n_panels == 2 * 5 * 2 + 2
    # a parameter changes the geometry
    t = P.make_pattern("kresling", sides=5, height=0.9)
    assert np.ptp(t.vertices[:, 2]) == pytest.approx(2 * 0.9)


def test_fold_record_round_trip(tmp_path):
    from freecad_origami import io
    s = P.make_pattern("miura", rows=2, columns=3, fold=0.2)
    path = tmp_path / "m.fold"
    io.write(s, str(path))
    back = io.read(str(path))
    rec = P.pattern_info(back)
    assert rec is not None and rec["kind"] == "miura" and rec["parameters"]["columns"] == 3
    np.testing.assert_allclose(back.vertices, s.vertices, atol=1e-12)


@pytest.mark.parametrize("kind,params,words", [
    ("miura", {"rows": 0}, "rows"),
    ("miura", {"rows": 2.5}, "integer"),
    ("miura", {"angle": 95}, "angle"),
    ("miura", {"fold": float("nan")}, "finite"),
    ("miura", {"fold": 1.0}, "fold"),
    ("miura", {"sides": 4}, "unknown parameter"),
    ("miura", {"a": "x"}, "number"),
    ("generalized-miura", {"angles": [60, 70]}, "angles"),
    ("kresling", {"sides": 6, "twist": 70}, "twist"),
    ("square-twist", {"size": 1.2}, "size"),
    ("nope", {}, "unknown pattern kind"),
])
def test_bad_parameters_raise_one_clear_error(kind, params, words):
    with pytest.raises(InvalidSurfaceError, match=words):
        P.make_pattern(kind, **params)


def test_parse_parameters_from_strings():
    v = P.parse_parameters("generalized-miura", [("rows", "2"), ("columns", "3"),
                                                 ("angles", "60,65,70,75")])
    assert v["rows"] == 2 and v["angles"] == (60.0, 65.0, 70.0, 75.0)
    with pytest.raises(OrigamiError, match="rows"):
        P.parse_parameters("miura", [("rows", "many")])
