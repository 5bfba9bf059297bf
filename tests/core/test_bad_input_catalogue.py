"""Catalogue of bad input through every command of the command line.

Each entry is one kind of bad input — a file, an argument or a value (NaN, inf, negative, zero,
huge, wrong type, special files, output = input, output in a missing folder, a failure half-way
through a command with several outputs). For each the command must

* exit with status 2 and print exactly one line starting with ``error:`` that names the problem
  (a fragment of the expected message is asserted),
* print no traceback,
* leave the working folder exactly as it was: no output created, a pre-existing output
  byte-identical, no temporary file left behind.

The commands run in-process through :func:`freecad_origami.cli.main` (an exception escaping is a
test failure, which is what a traceback would be); a few run as a real subprocess as well.
"""
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from freecad_origami.cli import main

ROOT = Path(__file__).resolve().parents[2]

SQUARE = {"vertices_coords": [[0, 0], [1, 0], [1, 1], [0, 1]],
          "faces_vertices": [[0, 1, 2], [0, 2, 3]],
          "edges_vertices": [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2]],
          "edges_assignment": ["B", "B", "B", "B", "V"],
          "edges_foldAngle": [0, 0, 0, 0, 180]}
SVG_HEAD = '<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10">'
SVG_SQUARE = (SVG_HEAD + '<polygon points="0,0 10,0 10,10 0,10" stroke="black" fill="none"/>'
              '<line x1="0" y1="0" x2="10" y2="10" stroke="red"/></svg>')
OBJ_SQUARE = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
LONG = "x" * 250        # a file name whose temporary is longer than NAME_MAX


def fold_with(**kw):
    d = json.loads(json.dumps(SQUARE))
    d.update(kw)
    return json.dumps(d)


def _nested_key(depth):
    return ('{"vertices_coords": [[0,0],[1,0],[1,1],[0,1]], "faces_vertices": [[0,1,2,3]], '
            '"custom:deep": ' + '{"a": ' * depth + "0" + "}" * depth + "}")


def _book(n):
    """n triangles on the one edge (v1, v2): a non-manifold 'book'."""
    lines = ["v 0 0 0", "v 0 0 1"]
    lines += [f"v {math.cos(2 * math.pi * i / n)!r} {math.sin(2 * math.pi * i / n)!r} 0.5"
              for i in range(n)]
    lines += [f"f 1 2 {i + 3}" for i in range(n)]
    return "\n".join(lines) + "\n"


#: files every case may use (name → text); ``pre.*`` are pre-existing outputs
FILES = {
    "cp.fold": json.dumps(SQUARE),
    "cp.svg": SVG_SQUARE,
    "cp.obj": OBJ_SQUARE + "f 1 2 3\nf 1 3 4\n",
    "pre.fold": '{"pre": "existing output"}\n',
    "pre.obj": "# existing output\n",
    "pre.dxf": "existing dxf\n",
    "pre.svg": "<svg/>\n",
    "pre.json": "{}\n",
    "empty.fold": "",
    "empty.obj": "",
    "empty.svg": "",
    "latin.fold": b"\xff\xfe\x00{".decode("latin-1"),
    "badjson.fold": '{"vertices_coords": [[0, 0],',
    "array.fold": "[1, 2, 3]",
    "deepkey.fold": _nested_key(500),
    "deepkey2.fold": _nested_key(5000),
    "deeparray.fold": ('{"vertices_coords": [[0,0],[1,0],[1,1]], "faces_vertices": [[0,1,2]], '
                       '"x": ' + "[" * 5000 + "]" * 5000 + "}"),
    "nested.svg": (SVG_HEAD + '<g transform="translate(0,0)">' * 1000
                   + '<polygon points="0,0 10,0 10,10 0,10" stroke="black" fill="none"/>'
                   + "</g>" * 1000 + "</svg>"),
    "overflow.svg": (SVG_HEAD + '<polygon points="0,0 1e308,0 1e308,1e308 0,1e308" '
                     'stroke="black" fill="none" transform="scale(10)"/></svg>'),
    "notxml.svg": "<svg><g></svg>",
    "html.svg": "<html><body/></html>",
    "nolines.svg": SVG_HEAD + '<circle cx="1" cy="1" r="1" stroke="black"/></svg>',
    "nanpath.svg": SVG_HEAD + '<path d="M 0 0 L nan 1 L 1 1 Z" stroke="black"/></svg>',
    "cp.txt": "hello",
    "noext": "hello",
    "nocoords.fold": json.dumps({"faces_vertices": [[0, 1, 2]]}),
    "nan.fold": fold_with(vertices_coords=[[0, 0], [1, 0], [1, 1], [0, 1]]).replace(
        "[1, 1]", "[NaN, 1]"),
    "inf.fold": fold_with().replace("[1, 1]", "[Infinity, 1]"),
    "strcoord.fold": fold_with(vertices_coords=[[0, 0], [1, 0], ["1", 1], [0, 1]]),
    "range.fold": fold_with(faces_vertices=[[0, 1, 7], [0, 2, 3]]),
    "repeat.fold": json.dumps({"vertices_coords": [[0, 0], [1, 0], [1, 1], [0, 1]],
                               "faces_vertices": [[0, 1, 1, 2]]}),
    "twocorner.fold": fold_with(faces_vertices=[[0, 1], [0, 2, 3]]),
    "zerolen.fold": json.dumps({"vertices_coords": [[0, 0], [1, 0], [1, 1], [0, 1], [1, 0]],
                                "faces_vertices": [[0, 1, 4, 2, 3]]}),
    "zerolen.obj": OBJ_SQUARE + "v 1 0 0\nf 1 2 5 3 4\n",
    "nonmanifold.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\n"
                       "f 1 2 3\nf 2 1 4\nf 1 2 5\n",
    "book.obj": _book(20_000),
    "index0.obj": OBJ_SQUARE + "f 0 1 2\n",
    "word.obj": "v 0 zero 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n",
    "nan.obj": "v 0 nan 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n",
    "letter.fold": fold_with(edges_assignment=["B", "B", "B", "B", "Q"]),
    "angle.fold": fold_with(edges_foldAngle=[0, 0, 0, 0, 1e9]),
    "cycle.fold": fold_with(file_frames=[{"frame_parent": 2, "frame_inherit": True},
                                         {"frame_parent": 1, "frame_inherit": True}]),
    "twopieces.fold": json.dumps({"vertices_coords": [[0, 0], [1, 0], [0, 1],
                                                      [5, 5], [6, 5], [5, 6]],
                                  "faces_vertices": [[0, 1, 2], [3, 4, 5]]}),
}

D = "pre.dxf"
# (id, argv, fragment of the error message (regex))
CASES = [
    # ---------------------------------------------------------------- files
    ("missing-file", ["info", "nope.fold"], r"nope\.fold: cannot read the file"),
    ("folder-input", ["info", "adir.fold"], r"adir\.fold: cannot read the file: it is a folder"),
    ("dev-zero", ["info", "zero.fold"], r"zero\.fold: .*character device"),
    ("dev-zero-analyze", ["analyze", "zero.svg"], r"zero\.svg: .*character device"),
    ("fifo", ["info", "fifo.fold"], r"fifo\.fold: .*FIFO"),
    ("fifo-obj", ["convert", "fifo.obj", "out.fold"], r"fifo\.obj: .*FIFO"),
    ("fifo-svg", ["export", "fifo.svg", "--dxf", "out.dxf"], r"fifo\.svg: .*FIFO"),
    ("empty-fold", ["info", "empty.fold"], r"empty\.fold: invalid JSON"),
    ("empty-obj", ["info", "empty.obj"], r"empty\.obj: no vertices"),
    ("empty-svg", ["info", "empty.svg"], r"empty\.svg: not a well-formed XML"),
    ("not-utf8", ["info", "latin.fold"], r"latin\.fold: not UTF-8"),
    ("bad-json", ["info", "badjson.fold"], r"badjson\.fold: invalid JSON at line 1"),
    ("json-array", ["info", "array.fold"], r"top level must be a JSON object"),
    ("deep-unknown-key", ["info", "deepkey.fold"], r"key 'custom:deep' nests .* 100 levels"),
    ("deep-unknown-key-convert", ["convert", "deepkey.fold", "out.fold"],
     r"key 'custom:deep' nests"),
    ("deep-arrays", ["info", "deeparray.fold"], r"deeparray\.fold: invalid JSON: .*nested too"),
    ("deep-unknown-key-5000", ["analyze", "deepkey2.fold"], r"deepkey2\.fold: .*nested too"),
    ("svg-1000-groups", ["export", "nested.svg", "--svg", "out.svg", "--fit", "100",
                         "--kerf", "150"],                # read (no RecursionError), then refused
     r"--kerf 150 mm is not smaller than the narrowest panel \(panel 0, about 100 mm"),
    ("svg-overflow-inf", ["info", "overflow.svg"], r"overflow\.svg: .*not finite"),
    ("svg-not-xml", ["info", "notxml.svg"], r"notxml\.svg: not a well-formed XML"),
    ("svg-html", ["info", "html.svg"], r"root element is <html>"),
    ("svg-no-lines", ["info", "nolines.svg"], r"nolines\.svg: no usable lines"),
    ("svg-nan-path", ["info", "nanpath.svg"], r"nanpath\.svg: .*path"),
    ("unknown-extension", ["info", "cp.txt"], r"cp\.txt: unknown file extension '\.txt'"),
    ("no-extension", ["info", "noext"], r"noext: unknown file extension"),
    ("fold-no-coords", ["info", "nocoords.fold"], r"missing key 'vertices_coords'"),
    ("fold-nan-coord", ["info", "nan.fold"], r"vertices_coords\[2\]\[0\] is not finite"),
    ("fold-inf-coord", ["info", "inf.fold"], r"vertices_coords\[2\]\[0\] is not finite"),
    ("fold-string-coord", ["info", "strcoord.fold"], r"vertices_coords\[2\]\[0\] must be a number"),
    ("face-index-range", ["info", "range.fold"], r"faces_vertices\[0\]\[2\] = 7 is out of range"),
    ("face-repeats-vertex", ["design", "--from", "repeat.fold", "--out", "out.fold"],
     r"repeat\.fold: frame 0: panel 0 repeats vertex 1"),
    ("face-two-corners", ["info", "twocorner.fold"], r"faces_vertices\[0\] has 2 vertices"),
    ("zero-length-edge-fold", ["export", "zerolen.fold", "--dxf", "out.dxf"],
     r"zerolen\.fold: frame 0: panel 0 has a zero-length side \(1, 4\)"),
    ("zero-length-edge-obj", ["analyze", "zerolen.obj"],
     r"zerolen\.obj: panel 0 has a zero-length side"),
    ("non-manifold-edge", ["info", "nonmanifold.obj"], r"non-manifold edge \(0, 1\)"),
    ("non-manifold-book", ["info", "book.obj"],
     r"shared by 20000 panels 0, 1, 2, 3, 4 and 19995 more$"),
    ("obj-index-0", ["info", "index0.obj"], r"index0\.obj: line 5: vertex index 0"),
    ("obj-word", ["info", "word.obj"], r"word\.obj: line 1: 'v': 'zero' is not a number"),
    ("obj-nan", ["info", "nan.obj"], r"nan\.obj: line 1: 'v': coordinate 'nan' is not finite"),
    ("bad-assignment", ["info", "letter.fold"], r"edges_assignment\[4\] = 'Q'"),
    ("huge-fold-angle", ["info", "angle.fold"], r"edges_foldAngle\[4\] = 1000000000\.0 is outside"),
    ("frame-cycle", ["info", "cycle.fold"], r"frame_parent cycle"),
    ("two-components", ["info", "twopieces.fold"], r"2 separate components"),
    ("frame-out-of-range", ["info", "cp.fold", "--frame", "5"], r"frame 5 requested"),
    ("frame-negative", ["info", "cp.fold", "--frame", "-1"], r"--frame must be 0 or more"),
    ("frame-svg", ["info", "cp.svg", "--frame", "1"], r"single frame"),
    # ------------------------------------------------------------ arguments
    ("no-command", [], r"required: command"),
    ("unknown-command", ["explode"], r"invalid choice: 'explode'"),
    ("info-no-file", ["info"], r"required: file"),
    ("unknown-option", ["info", "cp.fold", "--colour"], r"unrecognized arguments: --colour"),
    ("frame-not-int", ["info", "cp.fold", "--frame", "abc"], r"invalid int value: 'abc'"),
    ("convert-unknown-out", ["convert", "cp.fold", "out.txt"], r"cannot write '\.txt'"),
    ("convert-svg-out", ["convert", "cp.fold", "out.svg"], r"cannot write '\.svg'"),
    ("convert-out-is-in", ["convert", "cp.fold", "cp.fold"], r"cp\.fold: is the input file"),
    ("convert-out-is-in-via-path", ["convert", "cp.fold", "./adir.fold/../cp.fold"],
     r"is the input file"),
    ("convert-missing-folder", ["convert", "cp.fold", "no/such/out.fold"],
     r"the folder .*no/such does not exist"),
    ("convert-out-is-folder", ["convert", "cp.fold", "adir.fold"], r"adir\.fold: is a folder"),
    ("convert-empty-out", ["convert", "cp.fold", ""], r"output file name is empty"),
    ("design-nothing", ["design", "--out", "out.fold"], r"one of the arguments"),
    ("design-unknown-example", ["design", "--example", "nope", "--out", "out.fold"],
     r"unknown example 'nope'"),
    ("design-out-extension", ["design", "--example", "miura", "--out", "out.obj"],
     r"--out out\.obj: the file name must end with \.fold"),
    ("design-out-is-in", ["design", "--from", "cp.fold", "--out", "cp.fold"],
     r"is the input file"),
    ("design-reciprocal-missing-folder",
     ["design", "--example", "miura", "--out", "pre.fold", "--reciprocal", "no/r.obj"],
     r"--reciprocal no/r\.obj: the folder"),
    ("design-tensegrity-extension",
     ["design", "--example", "miura", "--out", "pre.fold", "--tensegrity", "t.txt"],
     r"--tensegrity t\.txt: the file name must end with \.json or \.csv"),
    ("design-fails-half-way",
     ["design", "--example", "miura", "--out", "pre.fold", "--reciprocal", LONG + ".obj"],
     r"cannot write the file"),
    ("fold-frames-zero", ["fold", "cp.fold", "--frames", "0", "--out", "out.fold"],
     r"--frames must be between 1 and 10000, got 0"),
    ("fold-frames-negative", ["fold", "cp.fold", "--frames", "-5", "--out", "out.fold"],
     r"--frames must be between 1 and 10000"),
    ("fold-frames-huge", ["fold", "cp.fold", "--frames", "1000000000", "--out", "out.fold"],
     r"--frames must be between 1 and 10000, got 1000000000"),
    ("fold-frames-float", ["fold", "cp.fold", "--frames", "2.5", "--out", "out.fold"],
     r"invalid int value: '2\.5'"),
    ("fold-to-nan", ["fold", "cp.fold", "--to", "nan", "--out", "out.fold"],
     r"--to must be a finite number, got nan"),
    ("fold-to-inf", ["fold", "cp.fold", "--to", "inf", "--out", "out.fold"],
     r"--to must be a finite number"),
    ("fold-to-huge", ["fold", "cp.fold", "--to", "1000", "--out", "out.fold"],
     r"--to must be between -180 and 180, got 1000"),
    ("fold-to-word", ["fold", "cp.fold", "--to", "ninety", "--out", "out.fold"],
     r"invalid float value: 'ninety'"),
    ("fold-no-out", ["fold", "cp.fold"], r"required: --out"),
    ("fold-out-missing-folder", ["fold", "cp.fold", "--out", "gone/o.fold"], r"does not exist"),
    ("fold-out-is-in", ["fold", "cp.fold", "--out", "cp.fold"], r"is the input file"),
    ("export-nothing", ["export", "cp.fold"], r"nothing to do"),
    ("export-kerf-negative", ["export", "cp.fold", "--dxf", D, "--kerf", "-1"],
     r"--kerf must be 0 or more, got -1"),
    ("export-kerf-nan", ["export", "cp.fold", "--dxf", D, "--kerf", "nan"],
     r"--kerf must be a finite number"),
    ("export-kerf-inf", ["export", "cp.fold", "--dxf", D, "--kerf", "inf"],
     r"--kerf must be a finite number"),
    ("export-kerf-wider-than-panels", ["export", "cp.fold", "--dxf", D, "--fit", "100",
                                       "--kerf", "80"],
     r"--kerf 80 mm is not smaller than the narrowest panel \(panel [01], about 58\.6 mm"),
    ("export-hinge-gap-wider-than-panels", ["export", "cp.fold", "--dxf", D,
                                            "--hinge-gap", "5"],
     r"--hinge-gap 5 mm is not smaller than the narrowest panel"),
    ("export-hinge-gap-negative", ["export", "cp.fold", "--dxf", D, "--hinge-gap", "-0.1"],
     r"--hinge-gap must be 0 or more"),
    ("export-fit-zero", ["export", "cp.fold", "--dxf", D, "--fit", "0"],
     r"--fit must be positive, got 0"),
    ("export-fit-negative", ["export", "cp.fold", "--dxf", D, "--fit", "-5"],
     r"--fit must be positive"),
    ("export-fit-nan", ["export", "cp.fold", "--dxf", D, "--fit", "nan"],
     r"--fit must be a finite number"),
    ("export-scale-zero", ["export", "cp.fold", "--svg", "pre.svg", "--scale", "0"],
     r"--scale must be positive"),
    ("export-scale-inf", ["export", "cp.fold", "--svg", "pre.svg", "--scale", "inf"],
     r"--scale must be a finite number"),
    ("export-scale-and-fit", ["export", "cp.fold", "--svg", "pre.svg", "--scale", "2",
                              "--fit", "100"], r"give --scale or --fit, not both"),
    ("export-laser-huge", ["export", "cp.fold", "--dxf", D, "--fit", "1e9", "--profile",
                           "laser"], r"laser profile would draw about .* crease dashes"),
    ("export-profile-unknown", ["export", "cp.fold", "--dxf", D, "--profile", "plasma"],
     r"invalid choice: 'plasma'"),
    ("export-thickness-zero", ["export", "cp.fold", "--step", "o.step", "--thickness", "0"],
     r"--thickness must be positive"),
    ("export-thickness-nan", ["export", "cp.fold", "--step", "o.step", "--thickness", "nan"],
     r"--thickness must be a finite number"),
    ("export-rho-max-huge", ["export", "cp.fold", "--step", "o.step", "--rho-max", "500"],
     r"--rho-max must be at most 180, got 500"),
    ("export-rho-max-zero", ["export", "cp.fold", "--step", "o.step", "--rho-max", "0"],
     r"--rho-max must be positive"),
    ("export-dxf-extension", ["export", "cp.fold", "--dxf", "cut.txt"],
     r"--dxf cut\.txt: the file name must end with \.dxf"),
    ("export-svg-out-is-in", ["export", "cp.svg", "--svg", "cp.svg"], r"is the input file"),
    ("export-dxf-missing-folder", ["export", "cp.fold", "--dxf", "none/cp.dxf"],
     r"the folder .*none does not exist"),
    ("export-fails-half-way", ["export", "cp.fold", "--dxf", D, "--svg", "pre.svg",
                               "--step", "out.step"],
     r"folds 180° to its valley side"),
    ("analyze-missing", ["analyze", "gone.fold"], r"gone\.fold: cannot read the file"),
    ("analyze-fifo", ["analyze", "fifo.fold"], r"FIFO"),
    ("demo-out-is-a-file", ["demo", "--out", "pre.json"], r"pre\.json"),
]


def _snapshot(folder):
    out = {}
    for p in sorted(Path(folder).rglob("*")):
        rel = str(p.relative_to(folder))
        if p.is_symlink():
            out[rel] = ("link", os.readlink(p))
        elif p.is_fifo():
            out[rel] = ("fifo",)
        elif p.is_dir():
            out[rel] = ("dir",)
        else:
            out[rel] = p.read_bytes()
    return out


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    d = tmp_path_factory.mktemp("catalogue")
    for name, text in FILES.items():
        (d / name).write_bytes(text.encode("latin-1") if name == "latin.fold" else
                               text.encode("utf-8"))
    (d / "adir.fold").mkdir()
    os.symlink("/dev/zero", d / "zero.fold")
    os.symlink("/dev/zero", d / "zero.svg")
    for name in ("fifo.fold", "fifo.obj", "fifo.svg"):
        os.mkfifo(d / name)
    return d


def test_catalogue_is_large_and_unique():
    ids = [c[0] for c in CASES]
    assert len(ids) == len(set(ids))
    assert len(ids) >= 60
    commands = {c[1][0] for c in CASES if c[1]}
    assert commands >= {"info", "convert", "design", "analyze", "fold", "export", "demo"}


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input(case, workdir, monkeypatch, capsys):
    name, argv, fragment = case
    import re
    monkeypatch.chdir(workdir)
    before = _snapshot(workdir)
    try:
        rc = main(list(argv))
    except SystemExit as exc:       # argparse
        rc = exc.code
    cap = capsys.readouterr()
    assert rc == 2, (rc, cap.out, cap.err)
    errors = [line for line in cap.err.splitlines() if line.startswith("error:")]
    assert len(errors) == 1, cap.err
    assert "Traceback" not in cap.err and "Traceback" not in cap.out
    assert re.search(fragment, errors[0]), errors[0]
    assert len(errors[0]) < 400, errors[0]
    assert _snapshot(workdir) == before, "the command changed the folder"


@pytest.mark.parametrize("argv, fragment", [
    (["info", "fifo.fold"], "FIFO"),
    (["fold", "cp.fold", "--frames", "1000000000", "--out", "o.fold"], "--frames"),
    (["info", "deepkey.fold"], "nests"),
    (["info", "--frame"], "expected one argument"),
])
def test_real_process_exit_status(argv, fragment, workdir):
    """The same promises seen from outside: exit status 2, one stderr line, no traceback."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    before = _snapshot(workdir)
    p = subprocess.run([sys.executable, "-m", "freecad_origami", *argv], cwd=workdir, env=env,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and fragment in lines[0], p.stderr
    assert p.stdout == ""
    assert _snapshot(workdir) == before
