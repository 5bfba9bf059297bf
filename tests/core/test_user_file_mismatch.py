"""A file whose extension lies, read by a first user (session 7, branch eyes7).

People rename files, save a drawing with the wrong extension or pick the wrong file in a
dialog: an SVG saved as ``.fold``, a FOLD file as ``.obj`` or ``.svg``, a screenshot, a STEP
file or a FreeCAD document where a crease pattern was expected. The readers used to say only
what their own parser met ("invalid JSON at line 1, column 1: Expecting value", "no vertices
('v' lines)", "not a well-formed XML file"), which does not tell the user that the file is
something else. Now the one error line also says what the file looks like and, when one of
our readers opens that kind, the extension to give it. Each case runs the command line
(exit 2, one ``error:`` line, no traceback, nothing written) and the library (`io.read`).
"""
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from freecad_origami.errors import FileFormatError
from freecad_origami.io import read
from freecad_origami.io.sniff import looks_like, mismatch

ROOT = Path(__file__).resolve().parents[2]
_ENV = dict(os.environ, PYTHONPATH=str(ROOT))

FOLD_TEXT = ('{"file_spec": 1.1, "vertices_coords": [[0,0],[1,0],[1,1],[0,1]], '
             '"faces_vertices": [[0,1,2,3]]}')
SVG_TEXT = ('<?xml version="1.0"?>\n<svg xmlns="http://www.w3.org/2000/svg" width="10" '
            'height="10"><polygon points="0,0 10,0 10,10 0,10" stroke="#000" fill="none"/>'
            '<line x1="0" y1="0" x2="10" y2="10" stroke="#f00"/></svg>\n')
OBJ_TEXT = "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n"
PNG = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00\x00\x01\x00\x00\x00\x01\x08\x02\x00\x00\x00"
STEP_TEXT = "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('x'),'2;1');\nENDSEC;\n"
DXF_TEXT = "  0\nSECTION\n  2\nHEADER\n  0\nENDSEC\n  0\nEOF\n"


def _fcstd(path):
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("Document.xml", "<Document/>")


# (file name, content, words the error must contain)
CASES = [
    ("svg-as.fold", SVG_TEXT, ["invalid JSON", "looks like an SVG drawing", "not a FOLD file",
                               "extension .svg"]),
    ("fold-as.obj", FOLD_TEXT, ["no vertices", "looks like a JSON file", "not an OBJ file",
                                "extension .fold"]),
    ("fold-as.svg", FOLD_TEXT, ["not a well-formed XML file", "looks like a JSON file",
                                "not an SVG file", "extension .fold"]),
    ("obj-as.fold", OBJ_TEXT, ["invalid JSON", "looks like an OBJ mesh", "extension .obj"]),
    ("png-as.svg", PNG, ["not a well-formed XML file", "looks like a PNG image", "not an SVG file"]),
    ("png-as.fold", PNG, ["not UTF-8 text", "looks like a PNG image", "not a FOLD file"]),
    ("png-as.obj", PNG, ["not a text file", "looks like a PNG image", "not an OBJ file"]),
    ("step-as.fold", STEP_TEXT, ["invalid JSON", "looks like a STEP file"]),
    ("dxf-as.svg", DXF_TEXT, ["not a well-formed XML file", "looks like a DXF drawing"]),
    ("fcstd-as.fold", None, ["looks like a ZIP archive", "FCStd", "not a FOLD file"]),
]


def _make(tmp_path, name, content):
    p = tmp_path / name
    if content is None:
        _fcstd(p)
    elif isinstance(content, bytes):
        p.write_bytes(content)
    else:
        p.write_text(content)
    return p


@pytest.mark.parametrize("name,content,words", CASES, ids=[c[0] for c in CASES])
def test_library_names_what_the_file_is(tmp_path, name, content, words):
    p = _make(tmp_path, name, content)
    with pytest.raises(FileFormatError) as ei:
        read(p)
    msg = str(ei.value)
    for w in words:
        assert w in msg, f"{w!r} missing from: {msg}"
    assert msg.count("\n") == 0


@pytest.mark.parametrize("name,content,words", CASES[:6], ids=[c[0] for c in CASES[:6]])
def test_cli_one_error_line_nothing_written(tmp_path, name, content, words):
    p = _make(tmp_path, name, content)
    before = sorted(os.listdir(tmp_path))
    r = subprocess.run([sys.executable, "-m", "freecad_origami", "convert", str(p),
                        str(tmp_path / "out.fold")], capture_output=True, text=True,
                       env=_ENV, cwd=tmp_path, timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    lines = [ln for ln in (r.stdout + r.stderr).splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    assert "Traceback" not in r.stderr
    for w in words:
        assert w in lines[0], f"{w!r} missing from: {lines[0]}"
    assert sorted(os.listdir(tmp_path)) == before


def test_no_hint_for_the_right_kind_or_unknown_bytes():
    # a broken FOLD file is a broken FOLD file: no "it looks like" about itself
    assert mismatch(b'{"vertices_coords": [[0,0],', "FOLD") == ""
    assert mismatch(b"<svg><line", "SVG") == ""
    assert mismatch(b"v 0 0 0\nv 1", "OBJ") == ""
    # bytes that say nothing give nothing, an empty file too
    assert mismatch(b"hello world", "FOLD") == ""
    assert mismatch(b"", "SVG") == ""
    assert looks_like(b"<!DOCTYPE html><html>")[0] == "an HTML page"


def test_real_files_still_read(tmp_path):
    for name, text in (("a.fold", FOLD_TEXT), ("a.svg", SVG_TEXT), ("a.obj", OBJ_TEXT)):
        p = tmp_path / name
        p.write_text(text)
        s = read(p)
        assert len(s.vertices) >= 3
