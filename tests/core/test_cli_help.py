"""Every option and positional of every command has a help text; the descriptions name
what the commands do (kits, fitting); the kit picture tool has a working --help."""
import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from freecad_origami.cli import build_parser

ROOT = Path(__file__).resolve().parents[2]


def _subparsers(parser):
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            return dict(a.choices)
    return {}


def _commands():
    return _subparsers(build_parser(pattern_parameters=True))


def test_every_command_is_listed():
    names = set(_commands())
    assert {"info", "convert", "design", "analyze", "fold", "export", "materials", "check",
            "demo", "pattern", "render"} <= names


@pytest.mark.parametrize("command", sorted(_commands()))
def test_every_option_has_a_help_text(command):
    sub = _commands()[command]
    missing = []
    for a in sub._actions:
        if isinstance(a, argparse._HelpAction):
            continue
        if a.help == argparse.SUPPRESS:
            # only the pattern parameters are hidden: `pattern KIND --describe` lists them
            assert command == "pattern" and a.dest.startswith("p_"), a.dest
            continue
        if not (a.help and a.help.strip()):
            missing.append("/".join(a.option_strings) or a.dest)
    assert missing == [], f"{command}: no help for {missing}"


def test_the_sub_parsers_help_lines_are_given():
    for a in build_parser()._actions:
        if isinstance(a, argparse._SubParsersAction):
            helps = {c.dest: c.help for c in a._choices_actions}
            assert all(h and h.strip() for h in helps.values()), helps


def test_export_help_names_the_kit_and_design_help_names_fitting():
    cmds = _commands()
    export = cmds["export"].format_help()
    first = export.split("\n\n")[1]         # the description paragraph
    assert "--kit" in first
    design = cmds["design"].format_help().split("\n\n")[1]
    assert "--target" in design and "fit" in design
    kerf = next(a for a in cmds["export"]._actions if a.dest == "kerf")
    assert "mm" in kerf.help


def test_render_kit_svg_help_and_a_bad_file(tmp_path):
    tool = str(ROOT / "tools" / "render_kit_svg.py")
    p = subprocess.run([sys.executable, tool, "--help"], capture_output=True, text=True)
    assert p.returncode == 0 and "png" in p.stdout and "Traceback" not in p.stderr
    p = subprocess.run([sys.executable, tool], capture_output=True, text=True)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    bad = tmp_path / "bad.svg"
    bad.write_text("not svg")
    p = subprocess.run([sys.executable, tool, str(bad), str(tmp_path / "x.png")],
                       capture_output=True, text=True)
    assert p.returncode == 2 and p.stderr.startswith("error:") and "Traceback" not in p.stderr
    assert not (tmp_path / "x.png").exists()
