"""What a file that a reader cannot read really is, from its first bytes.

A reader is chosen by the file's extension; a file whose extension lies (an SVG saved as
``.fold``, a FOLD file saved as ``.obj``, a screenshot or a FreeCAD document renamed) fails in
that reader with a message about JSON, XML or OBJ lines that does not tell the user what went
wrong. :func:`mismatch` gives the sentence to append to such a message: what the bytes look
like and the extension that would open them. It only looks at the start of the file and never
raises.
"""

#: how many bytes are looked at (a BOM, an XML prolog and comments fit in this)
HEAD_BYTES = 4096

# (magic prefix, what it is, kind: always None, no reader of surfaces opens these)
_MAGIC = (
    (b"\x89PNG\r\n\x1a\n", "a PNG image", None),
    (b"\xff\xd8\xff", "a JPEG image", None),
    (b"GIF87a", "a GIF image", None),
    (b"GIF89a", "a GIF image", None),
    (b"%PDF-", "a PDF document", None),
    (b"PK\x03\x04", "a ZIP archive (a FreeCAD .FCStd document is one)", None),
    (b"\x1f\x8b", "a gzip-compressed file", None),
    (b"ISO-10303-21", "a STEP file", None),
)

#: the extension that opens a kind with the surface readers (info, convert, design --from)
_EXT = {"FOLD": ".fold", "SVG": ".svg", "OBJ": ".obj"}
_A = {"SVG": "an", "OBJ": "an"}


def head_of(path):
    """The first :data:`HEAD_BYTES` bytes of ``path`` (b"" when it cannot be read)."""
    try:
        with open(path, "rb") as fh:
            return fh.read(HEAD_BYTES)
    except OSError:
        return b""


def looks_like(head):
    """``(description, kind)`` of what the bytes ``head`` start like, or ``(None, None)``.

    ``kind`` is "FOLD", "SVG", "OBJ" or "DXF" for the formats this project reads, else None."""
    if not head:
        return None, None
    for magic, what, ext in _MAGIC:
        if head.startswith(magic):
            return what, ext
    text = head.decode("latin-1")
    s = text.lstrip("\ufeff\xef\xbb\xbf \t\r\n")
    if s.startswith("{"):
        return "a JSON file (a FOLD file is JSON)", "FOLD"
    if s.startswith("<"):
        low = s[:HEAD_BYTES].lower()
        if "<svg" in low:
            return "an SVG drawing", "SVG"
        if "<html" in low or "<!doctype html" in low:
            return "an HTML page", None
        return "an XML file", None
    lines = [ln.strip() for ln in s.splitlines()[:40] if ln.strip()]
    if len(lines) >= 2 and lines[0] == "0" and lines[1] in ("SECTION", "$ACADVER"):
        return "a DXF drawing", "DXF"
    if lines and lines[0].lower().startswith("solid"):
        return "an STL mesh", None
    if any(ln.startswith(("v ", "f ")) for ln in lines if not ln.startswith("#")):
        return "an OBJ mesh", "OBJ"
    return None, None


def mismatch(head, expected):
    """`` — it looks like <what>, not a <expected> file[: rename it to <ext>]`` for the
    message of a reader of format ``expected`` ("FOLD", "SVG", "OBJ") that could not read a
    file starting with ``head``; "" when the bytes say nothing or say ``expected``."""
    what, kind = looks_like(head)
    if what is None or kind == expected:
        return ""
    out = f" — it looks like {what}, not {_A.get(expected, 'a')} {expected} file"
    ext = _EXT.get(kind)
    if ext is not None:
        out += f" (give it the extension {ext})"
    return out
