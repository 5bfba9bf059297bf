"""What a first user found at the command line (session 7): options that change nothing,
library names in the command's errors, a fold back to flat, a time limit of 0, warnings that
went missing. Each test failed on the code before its fix."""
import json
import math
import warnings

import numpy as np
import pytest

from freecad_origami import cli, io
from freecad_origami.core.patterns import make_pattern


def _main(argv, capsys):
    rc = cli.main([str(a) for a in argv])
    o = capsys.readouterr()
    return rc, o.out, o.err


def _one_error(rc, err):
    assert rc == 2, (rc, err)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture
def miura(tmp_path):
    src = tmp_path / "miura.fold"
    io.write(make_pattern("miura"), src)
    return src


# ------------------------------------------------ 1. export options that would change nothing
@pytest.mark.parametrize("opts, out, shown", [
    (["--thickness", "2"], "svg", "--thickness 2"),
    (["--method", "offset"], "svg", "--method offset"),
    (["--side", "top"], "dxf", "--side top"),
    (["--hinge-gap", "0.01"], "svg", "--hinge-gap 0.01"),
    (["--allow-overlap"], "dxf", "--allow-overlap"),
    (["--rho-max", "170"], "svg", "--rho-max 170"),
    (["--profile", "laser"], "svg", "--profile laser"),
    (["--profile", "plain"], "kit", "--profile plain"),
    (["--net"], "step", "--net"),
    (["--net", "--tabs"], "kit", "--tabs"),
    (["--thickness", "2"], "kit", "--thickness 2"),
    (["--kerf", "0.01"], "kit", "--kerf 0.01"),
])
def test_export_options_that_change_nothing_are_refused(miura, tmp_path, capsys, opts, out,
                                                        shown):
    """Before: ``--thickness 2 --svg y.svg`` (and the others here) exited 0 and ignored the
    option; --kerf alone was refused. Now each is one error naming the option, what it acts
    on, and nothing is written."""
    target = tmp_path / ("kit" if out == "kit" else f"y.{out}")
    rc, stdout, err = _main(["export", miura, f"--{out}", target, *opts], capsys)
    line = _one_error(rc, err)
    assert line.startswith(f"error: export: {shown} changes nothing here: "), line
    assert "leave it out" in line, line
    assert not target.exists() and stdout == ""


def test_export_options_are_accepted_with_the_output_they_act_on(miura, tmp_path, capsys):
    """The same options beside their outputs: written, nothing refused (--tabs and --net
    act on the drawings, --profile and --kerf on a laser DXF)."""
    svg, dxf = tmp_path / "y.svg", tmp_path / "y.dxf"
    rc, out, err = _main(["export", miura, "--svg", svg, "--dxf", dxf, "--profile", "laser",
                          "--kerf", "0.01", "--fit", "100", "--net", "--tabs"], capsys)
    assert rc == 0 and err == "", err
    assert svg.stat().st_size > 0 and dxf.stat().st_size > 0
    # --net with --fit alone changes the scale: the net's drawing is what --fit measures
    rc, out, err = _main(["export", miura, "--svg", svg, "--fit", "100", "--json"], capsys)
    assert rc == 0, err
    assert json.loads(out)["scale"] > 0


def test_export_defaults_are_the_documented_ones(miura, tmp_path, capsys):
    """--thickness, --method and --profile have no parser default (so that a given one can
    be told from a missing one): the export still uses 1, tapered and plain."""
    args = cli.build_parser().parse_args(["export", str(miura), "--svg", "y.svg"])
    assert (args.thickness, args.method, args.profile) == (None, None, None)
    from freecad_origami.cli_export import _export_defaults
    _export_defaults(args)
    assert (args.thickness, args.method, args.profile) == (1.0, "tapered", "plain")


# ------------------------------------------------ 2. the CLI's options in the library's errors
def test_not_developable_export_names_net_not_the_python_function(tmp_path, capsys):
    """Before: "use fabrication.nets.net() for a net with cuts". The library says it in
    words; export adds its option."""
    from freecad_origami.errors import NotDevelopableError
    from freecad_origami.fabrication.unfold import unfold
    egg = make_pattern("eggbox")
    with pytest.raises(NotDevelopableError) as ei:
        unfold(egg)
    assert "net with cuts" in str(ei.value) and "fabrication." not in str(ei.value)
    assert "--" not in str(ei.value)
    src = tmp_path / "egg.fold"
    io.write(egg, src)
    rc, out, err = _main(["export", src, "--svg", tmp_path / "e.svg"], capsys)
    line = _one_error(rc, err)
    assert "give --net" in line and "fabrication." not in line, line
    assert not (tmp_path / "e.svg").exists()
    rc, out, err = _main(["export", src, "--svg", tmp_path / "e.svg", "--net"], capsys)
    assert rc == 0 and (tmp_path / "e.svg").stat().st_size > 0, err


def _square(tmp_path):
    """A unit square of two triangles (one crease, flat)."""
    from freecad_origami.core.surface import Surface
    p = tmp_path / "sq.fold"
    io.write(Surface([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]]), p)
    return p


def test_sheet_fit_errors_have_a_type_and_each_front_end_its_words(tmp_path, capsys):
    """A part larger than the sheet: the library raises SheetFitError in words (no option
    of one front end: the kit dialog showed "--sheet" and "--fit/--scale" as they were);
    the command line names its options."""
    from freecad_origami.errors import SheetFitError
    from freecad_origami.fabrication.kit import make_kit
    src = _square(tmp_path)
    with pytest.raises(SheetFitError) as ei:
        make_kit(io.read(src), "paper", (300, 200), scale=1000.0)
    msg = str(ei.value)
    assert "does not fit" in msg and "a larger sheet or a smaller scale" in msg, msg
    assert "--" not in msg, msg
    rc, out, err = _main(["export", src, "--kit", tmp_path / "kit", "--material", "paper",
                          "--sheet", "300x200", "--scale", "1000"], capsys)
    line = _one_error(rc, err)
    assert line.startswith("error: export --kit: ") and "does not fit" in line, line
    assert "--sheet" in line and "--fit/--scale" in line, line
    assert "a larger sheet or a smaller scale" not in line, line    # one wording
    assert ei.value.problem in line and "--" not in ei.value.problem
    assert not (tmp_path / "kit").exists()


def test_sheet_scale_words_are_the_librarys_own():
    from freecad_origami.errors import ParameterError
    from freecad_origami.fabrication.unfold import sheet_scale
    for kw in ({"fit": 100.0, "scale": 2.0}, {"fit": 100.0}):
        with pytest.raises(ParameterError) as ei:
            sheet_scale(0.0 if "scale" not in kw else 1.0, **kw)
        assert "--" not in str(ei.value) and "export" not in str(ei.value), str(ei.value)


# ------------------------------------------------ 3. one wording in the STEP refusal
def test_step_fold_range_refusal_has_one_wording(miura, tmp_path, capsys):
    """A flat Miura's creases fold 180° both ways: the refusal was the library's hint in
    words ("the offset method … or a smaller maximum fold angle reaches it") beside the
    command's ("-- no --method/--side reaches them … give --rho-max below 180"), the two
    contradicting each other. Now the problem and the command's own hint."""
    from freecad_origami.errors import FoldRangeError
    from freecad_origami.fabrication.thick import thick_panels
    with pytest.raises(FoldRangeError) as ei:
        thick_panels(io.read(miura), 1.0)
    assert "maximum fold angle" in str(ei.value) and "maximum" not in ei.value.problem
    out = tmp_path / "m.step"
    rc, stdout, err = _main(["export", miura, "--step", out], capsys)
    line = _one_error(rc, err)
    assert line.startswith(f"error: export --step: {ei.value.problem}; "), line
    assert "no --method/--side reaches it" in line and "--rho-max below 180" in line, line
    assert "maximum fold angle" not in line and "offset method" not in line, line
    assert not out.exists()


# ------------------------------------------------ 4. folding back to flat reaches its target
def test_fold_back_to_flat_is_a_success(tmp_path, capsys):
    """A generalised Miura folded to 120°, then folded back to 0: the flat end state has
    more first-order modes than the motion (a rank change AT the target). Before (session
    7): the CLI alone accepted the rank change, and its end frame was 0.0145° off flat. Now
    the simulation lands on the flat state and says so ("stopped: flat", one note, no
    warning): the end state written is flat (measured from the written file's panels)."""
    from freecad_origami.core.folding import simulate_folding
    s = make_pattern("generalized-miura")
    res = simulate_folding(s, to_degrees=120.0, frames=6)
    assert res.success
    src, out = tmp_path / "g120.fold", tmp_path / "g0.fold"
    io.write(s.with_vertices(res.frames[-1]), src)
    rc, stdout, err = _main(["fold", src, "--to", "0", "--frames", "6", "--out", out],
                            capsys)
    assert rc == 0, err
    assert "stopped: flat" in stdout, stdout
    assert not [ln for ln in stdout.splitlines() if ln.startswith("warning: ")], stdout
    notes = [ln for ln in stdout.splitlines() if ln.startswith("note: ")]
    assert len(notes) == 1 and "flat state" in notes[0], stdout
    assert "rank change" not in err, err
    frames = json.loads(out.read_text())["file_frames"]
    assert len(frames) == 6
    start, end = io.read(out, frame=0), io.read(out, frame=6)
    # measured on the file: every fold flat, the start folded, the panels rigid
    assert np.max(np.abs(end.fold_angles[end.foldlines])) < 1e-9
    assert np.max(np.abs(start.fold_angles[start.foldlines])) > math.radians(100.0)
    assert np.allclose(end.edge_lengths, start.edge_lengths, rtol=0, atol=1e-9)


def test_a_rank_change_on_the_way_still_stops(monkeypatch, tmp_path, capsys, miura):
    """Only a rank change at the last frame asked for is accepted: one before it stops the
    motion as before (the simulation is made to report a bifurcation at its third frame)."""
    from freecad_origami.core import folding
    real = folding.simulate_folding

    def stops_early(surface, **kw):
        res = real(surface, **kw)
        res.frames, res.fold_angles = res.frames[:3], res.fold_angles[:3]
        res.stopped_because, res.success = "bifurcation", False
        res.message = "rank change of the constraint Jacobian at driver angle 30° (1 → 2 modes)"
        res.warnings.append(res.message)
        return res

    monkeypatch.setattr(folding, "simulate_folding", stops_early)
    out = tmp_path / "m.fold"
    rc, stdout, err = _main(["fold", miura, "--to", "150", "--frames", "5", "--out", out],
                            capsys)
    line = _one_error(rc, err)
    assert "the motion stopped" in line and "bifurcation" in line, line
    assert not out.exists()


# ------------------------------------------------ 5. analyze --max-seconds must be a time
@pytest.mark.parametrize("value, words", [("0", "must be positive, got 0"),
                                          ("-1", "must be positive, got -1"),
                                          ("nan", "must be a finite number"),
                                          ("inf", "must be a finite number")])
def test_analyze_max_seconds_must_be_a_positive_time(miura, capsys, value, words):
    """Before: ``--max-seconds 0`` analysed for 0.05 s and said "undetermined" (exit 3)."""
    rc, out, err = _main(["analyze", miura, f"--max-seconds={value}"], capsys)
    line = _one_error(rc, err)
    assert line.startswith(f"error: --max-seconds {words}"), line
    assert out == ""


# ------------------------------------------------ 6. fold shows every warning, once
def test_fold_shows_warnings_the_result_does_not_carry(monkeypatch, tmp_path, capsys, miura):
    """A package warning raised during the simulation that is not one of the result's
    warnings was dropped; now it is one ``warning:`` line on stderr. The result's own
    warnings stay where they were (stdout), not repeated."""
    from freecad_origami.core import folding
    from freecad_origami.errors import OrigamiWarning
    real = folding.simulate_folding

    def with_news(surface, **kw):
        warnings.warn("news from inside the simulation", OrigamiWarning)
        res = real(surface, **kw)
        res.warnings.append("the result's own note")
        warnings.warn("the result's own note", OrigamiWarning)
        return res

    monkeypatch.setattr(folding, "simulate_folding", with_news)
    out = tmp_path / "m.fold"
    rc, stdout, err = _main(["fold", miura, "--to", "30", "--frames", "3", "--out", out],
                            capsys)
    assert rc == 0, err
    assert err.splitlines() == ["warning: news from inside the simulation"], err
    assert stdout.count("the result's own note") == 1, stdout


def test_sheet_size_errors_name_the_option_only_at_the_command_line(miura, tmp_path, capsys):
    """parse_sheet is also the kit dialog's (ORIGAMI_KIT_SHEET): it said "--sheet '3x'"."""
    from freecad_origami.errors import OrigamiError
    from freecad_origami.fabrication.kit import parse_sheet
    with pytest.raises(OrigamiError) as ei:
        parse_sheet("3x")
    assert "--" not in str(ei.value) and "sheet size '3x'" in str(ei.value)
    rc, out, err = _main(["export", miura, "--kit", tmp_path / "k", "--sheet", "3x"], capsys)
    assert _one_error(rc, err).startswith("error: --sheet: sheet size '3x': "), err


# ------------------------------------------------ 6. analyze --json when the time limit runs out
def test_analyze_json_still_prints_its_record_when_the_time_limit_runs_out(capsys):
    """Before: ``analyze F --json`` that gave up printed nothing on stdout (only the stderr line
    and exit 3), so a script reading the JSON got an empty document."""
    from conftest import SHARED
    path = SHARED / "data" / "external" / "origami-simulator" / "BoxPleatPyramid.fold"
    if not path.is_file():
        pytest.skip(f"{path} is missing")
    rc, out, err = _main(["analyze", path, "--max-seconds", "0.001", "--json"], capsys)
    assert rc == 3, (rc, err)
    rec = json.loads(out)
    assert rec["classification"] == "undetermined" and rec["success"] is False
    assert rec["undetermined_step"] and "gave up" in rec["message"]
    assert rec["max_seconds"] == 0.001
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("undetermined: ") and "Traceback" not in err
