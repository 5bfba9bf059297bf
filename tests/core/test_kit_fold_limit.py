"""``export --kit --rho-max``: the fold limit reaches the kit (issue #18's leftovers).

A stiff material that cannot fold a crease as far as its target (3 mm acrylic, creases
folding flat to 180°) is one ``error:`` line naming the crease and ``--rho-max``, exit 2,
nothing written; with ``--rho-max 150`` every hinge gap in kit.json is one of the offset
rule's gaps for 150°, computed here from the rule (README "Laser-cut kits")."""
import json
import math

import pytest

from freecad_origami.cli import main
from freecad_origami.fabrication.kit import get_material


@pytest.fixture
def miura_fold(tmp_path):
    path = tmp_path / "miura.fold"
    assert main(["pattern", "miura", "--out", str(path)]) == 0
    return path


def test_acrylic_kit_of_a_flat_folding_pattern_is_refused_naming_rho_max(
        miura_fold, tmp_path, capsys):
    out = tmp_path / "kit"
    capsys.readouterr()
    assert main(["export", str(miura_fold), "--kit", str(out), "--material", "acrylic",
                 "--scale", "40"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")
    assert "cannot fold to 180°" in err[0] and "--rho-max" in err[0]
    assert "crease" in err[0] and "Traceback" not in err[0]
    assert not out.exists()


def test_rho_max_sets_the_fold_every_crease_of_the_kit_is_made_for(miura_fold, tmp_path):
    out = tmp_path / "kit"
    assert main(["export", str(miura_fold), "--kit", str(out), "--material", "acrylic",
                 "--scale", "40", "--rho-max", "150"]) == 0
    data = json.loads((out / "kit.json").read_text())
    m = get_material("acrylic")
    t, c = m.thickness, m.hinge_clearance
    rule = [0.0, c, c + t * math.tan(math.radians(150 / 2)),
            c + t * math.tan(math.radians(150 - 90))]
    gaps = [g for p in data["parts"] for g in p["gaps_mm"]]
    assert len(data["parts"]) == 16
    assert all(min(abs(g - r) for r in rule) < 1e-9 for g in gaps)
    assert max(gaps) == pytest.approx(rule[2], abs=1e-9)
    # a different limit gives different gaps: the option is not ignored
    out2 = tmp_path / "kit120"
    assert main(["export", str(miura_fold), "--kit", str(out2), "--material", "acrylic",
                 "--scale", "40", "--rho-max", "120"]) == 0
    gaps2 = [g for p in json.loads((out2 / "kit.json").read_text())["parts"]
             for g in p["gaps_mm"]]
    assert max(gaps2) == pytest.approx(c + t * math.tan(math.radians(60)), abs=1e-9)


def test_a_smaller_kit_prints_the_earlier_sheet_files_it_removed(miura_fold, tmp_path, capsys):
    out = tmp_path / "kit"
    args = ["export", str(miura_fold), "--kit", str(out), "--material", "plywood",
            "--rho-max", "150", "--scale", "40"]
    assert main(args + ["--sheet", "150x150"]) == 0
    n = json.loads((out / "kit.json").read_text())["summary"]["sheets"]
    assert n >= 2
    capsys.readouterr()
    assert main(args + ["--sheet", "600x400"]) == 0
    gone = [f"sheet-{i}-front.{e}" for i in range(2, n + 1) for e in ("dxf", "svg")]
    printed = capsys.readouterr().out
    assert f"removed {len(gone)} sheet file(s) of the earlier kit there: " \
           f"{', '.join(sorted(gone))}" in printed
    assert not any((out / g).exists() for g in gone)
