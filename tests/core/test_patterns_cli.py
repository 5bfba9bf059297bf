"""`pattern KIND --param value … --out F.fold`, `pattern --list`, bad parameters."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from freecad_origami import io
from freecad_origami.cli import main
from freecad_origami.core.patterns import pattern_info, pattern_names


def _run(*argv):
    r = subprocess.run([sys.executable, "-m", "freecad_origami", *argv], capture_output=True,
                       text=True, timeout=120)
    return r.returncode, r.stdout, r.stderr


def test_list_prints_one_kind_a_line(capsys):
    assert main(["pattern", "--list"]) == 0
    assert capsys.readouterr().out.split("\n")[:-1] == pattern_names()


def test_pattern_writes_fold_with_its_parameters(tmp_path, capsys):
    out = tmp_path / "k.fold"
    assert main(["pattern", "kresling", "--sides", "5", "--levels", "3", "--height", "0.5",
                 "--out", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["vertices"] == 20 and info["claim"]["bending_only"] is True
    s = io.read(str(out))
    assert s.n_vertices == 20 and s.n_panels == 2 * 5 * 3 + 2
    assert np.ptp(s.vertices[:, 2]) == pytest.approx(1.5)
    assert pattern_info(s)["parameters"]["sides"] == 5


def test_list_parameters_from_the_command_line(tmp_path):
    out = tmp_path / "g.obj"
    assert main(["pattern", "generalized-miura", "--rows", "2", "--columns", "3",
                 "--angles", "60,65,70,75", "--widths", "1 2 1", "--out", str(out)]) == 0
    s = io.read(str(out))
    assert s.n_panels == 6


@pytest.mark.parametrize("argv,words", [
    (["pattern", "miura", "--rows", "0"], "rows"),
    (["pattern", "miura", "--rows", "two"], "rows"),
    (["pattern", "miura", "--angle", "nan"], "angle"),
    (["pattern", "miura", "--sides", "4"], "unknown parameter"),
    (["pattern", "hexagon"], "unknown pattern kind"),
    (["pattern", "miura", "--angles", "60,70"], "unknown parameter"),
    (["pattern", "generalized-miura", "--angles", "60,70"], "angles"),
    (["pattern", "miura", "--out", "x.step"], ".fold or .obj"),
    (["pattern", "miura"], "--out"),
    (["pattern"], "KIND"),
])
def test_bad_parameters_one_error_line_exit_2(tmp_path, argv, words):
    argv = list(argv)
    if "--out" not in argv and argv[1:2] != [] and "--out" not in words:
        argv += ["--out", str(tmp_path / "p.fold")]
    elif "--out" in argv:
        argv[argv.index("--out") + 1] = str(tmp_path / argv[argv.index("--out") + 1])
    code, out, err = _run(*argv)
    lines = [ln for ln in err.strip().split("\n") if ln]
    assert code == 2, (code, out, err)
    assert len(lines) == 1 and lines[0].startswith("error:") and words in lines[0], err
    assert "Traceback" not in err
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("kind", pattern_names())
def test_analyze_shows_the_claim_beside_the_verdict(kind, tmp_path, capsys):
    """`analyze` of a pattern file: the claim of its FOLD record beside the independent
    verdict, and whether they agree (the rigid-foldable claims with their DOF exactly or at
    least; the tubes rigid; the square twist's letter claim is not decided by it)."""
    out = tmp_path / f"{kind}.fold"
    assert main(["pattern", kind, "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["analyze", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    p = rep["pattern"]
    assert p["kind"] == kind and p["claim_text"].startswith(kind + ": ")
    claim = p["claim"]
    if claim["rigid_foldable"]:
        assert rep["classification"] == "finite"
        assert (rep["dof"] == claim["dof"]) if claim["dof"] is not None \
            else rep["dof"] >= claim["min_dof"]
        assert p["claim_agrees"] is True
    elif rep["flat"]:
        assert p["claim_agrees"] is None
    else:
        assert rep["classification"] in ("rigid", "infinitesimal")
        assert p["claim_agrees"] is True
    assert main(["analyze", str(out)]) == 0
    text = capsys.readouterr().out
    assert f"claim: {p['claim_text']}" in text
    assert "claim check: " + ("agrees" if p["claim_agrees"] else "not decided") in text


def test_analyze_says_when_a_claim_disagrees(tmp_path, capsys):
    """The check can fail: a Kresling file whose record claims a 1-DOF rigid folding."""
    out = tmp_path / "k.fold"
    assert main(["pattern", "kresling", "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    data["freecad_origami:pattern"]["claim"].update(rigid_foldable=True, bending_only=False,
                                                    dof=1)
    out.write_text(json.dumps(data))
    capsys.readouterr()
    assert main(["analyze", str(out)]) == 0
    text = capsys.readouterr().out
    assert "classification: rigid" in text
    assert "claim check: DISAGREES with the verdict" in text


def test_resch_triangle_from_the_command_line(tmp_path, capsys):
    """The kind is reachable by either spelling; the FOLD file has the flat pattern's
    topology (2 × 2 stars: 23 vertices, 30 triangles, 12 valleys) and its claim."""
    assert "resch-triangle" in pattern_names()
    out = tmp_path / "r.fold"
    assert main(["pattern", "resch_triangle", "--rows", "2", "--columns", "2", "--fold", "0",
                 "--out", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["vertices"] == 23 and info["claim"]["rigid_foldable"] is True
    assert info["claim"]["dof"] == 14 - 3 and info["claim"]["flat_foldable"] is False
    s = io.read(str(out))
    assert s.n_vertices == 23 and s.n_panels == 30 and s.is_flat
    assert list(s.assignment).count("V") == 12
    assert pattern_info(s)["kind"] == "resch-triangle"
