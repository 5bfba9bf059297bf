"""Write a laser-cut kit (:class:`freecad_origami.fabrication.kit.Kit`) into a folder.

Files (``N`` = sheet number from 1):

``sheet-N-front.dxf`` / ``.svg``
    The first pass, seen from the front: cut outlines (kerf-compensated closed polylines)
    and registration holes on CUT, valley scores/perforations on SCORE, labels on ENGRAVE
    as single-stroke paths (:mod:`freecad_origami.fabrication.kit.stroke_font`): open
    LWPOLYLINEs in the DXF, one ``<path>`` per label in the SVG.
``sheet-N-back.dxf`` / ``.svg`` (double-sided materials)
    The second pass after flipping the sheet left to right: mountain scores on SCORE,
    mirrored (x → W − x); the registration holes, already cut, on ALIGN (a tool layer to
    position the sheet, not to cut).
``cutlist.csv``
    One row per part and a TOTAL row (``fabrication.kit.cutlist``).
``overview.svg``
    An A4 landscape page: every sheet in miniature, the part count, cut, score and engrave
    lengths, the estimated cut time and the material utilisation; below it (the page
    growing by its height) the assembly steps in order (``fabrication.kit.assembly``).
``kit.json``
    The same summary as data, with the list of files, every label as text and the
    assembly steps (``assembly``).

Label text as metadata: a laser engraves paths, so the files carry no TEXT entities; a
consumer that wants the words reads them from ``kit.json`` (``labels``: text, part, panel,
neighbour, sheet, position, height, angle), from each label's ``<title>`` in the SVG, or
from the XDATA (application ``FREECAD_ORIGAMI``, one string) of each stroke in the DXF.

Writing a kit into a folder that holds an earlier one (its ``kit.json``) removes the sheet
files that kit listed and the new one does not write (an earlier kit of more sheets), in the
same transaction as the new files; no other file of the folder is touched.

DXF: R2010, millimetres, header extents the sheet; one explicit colour per entity (the
material's layer colours). SVG: width/height in mm, one user unit = 1 mm, y up turned into
SVG's y down (an SVG point is (x, H − y)), one group per layer. Every file is written
through :mod:`.atomic`, so inside a command's transaction all appear or none.
"""
from __future__ import annotations

import json
import math
import os
import re
from xml.sax.saxutils import escape

import numpy as np

from .atomic import atomic_write_text, remove_on_commit, transaction
from .dxf import save_dxf
from ..errors import FileFormatError
from ..fabrication.kit.stroke_font import CAP_RATIO, CHAR_WIDTH, text_strokes  # noqa: F401
from ..results import jsonable

__all__ = ["write_kit", "sheet_entities", "kit_files", "earlier_sheet_files", "overview_lines"]

#: text height of the engraved FRONT/BACK marks in the sheet's border (mm)
MARK_HEIGHT = 3.0
#: SVG user unit of the sheets in mm (fine units: readers that merge points closer than a few
#: user units, as Origami Simulator does, keep 0.1 mm perforation bridges apart)
USER_UNIT = 0.01
#: the text (SVG title, DXF XDATA) of a taped hinge's engraved mark
TAPE_TEXT = "TAPE"
#: DXF application id of the XDATA that names each engraved stroke's text
XDATA_APP = "FREECAD_ORIGAMI"


def sheet_entities(kit, sheet, side):
    """What a pass draws, in that pass's coordinates: dict with ``loops`` [(layer, (k, 2))],
    ``lines`` [(layer, (2, 2))], ``circles`` [(layer, x, y, r)], ``strokes`` [(layer, text,
    [(k, 2) polylines])] (one entry per label or mark)."""
    S = kit.sheets[sheet]
    W, H = S.width, S.height
    out = {"loops": [], "lines": [], "circles": [], "strokes": []}
    parts = [kit.parts[i] for i in S.parts]
    n = len(kit.sheets)
    if side == "front":
        for p in parts:
            for L in p.cut_loops:
                out["loops"].append(("CUT", L))
            for c in p.creases:
                if c.side == "front":
                    out["lines"] += [("SCORE", q) for q in c.pieces]
            for lab in p.labels:
                out["strokes"].append(("ENGRAVE", lab.text, lab.strokes()))
            for M in p.tape_marks:
                out["strokes"].append(("ENGRAVE", TAPE_TEXT, [M]))
        out["circles"] += [("CUT", x, y, r) for x, y, r in S.holes]
        mark = f"FRONT {sheet + 1}/{n} {kit.name} ({kit.material.name})"
    else:
        for p in parts:
            for c in p.creases:
                if c.side == "back":
                    out["lines"] += [("SCORE", S.mirror(q)) for q in c.pieces]
        out["circles"] += [("ALIGN", W - x, y, r) for x, y, r in S.holes]
        mark = f"BACK {sheet + 1}/{n} {kit.name}: flip the sheet left to right"
    from ..fabrication.kit.kit import BORDER, BORDER_SINGLE
    b = BORDER if kit.double_sided else BORDER_SINGLE
    h = min(MARK_HEIGHT, 0.6 * b)
    h = min(h, (W - 2 * b) / (CHAR_WIDTH * max(len(mark), 1)))   # the line fits the border
    out["strokes"].append(("ENGRAVE", mark, text_strokes(mark, np.array([W / 2, b / 2]), h,
                                                          0.0)))
    return out


def kit_files(kit):
    """The file names :func:`write_kit` writes, in order."""
    names = []
    for s in kit.sheets:
        sides = ("front", "back") if kit.double_sided else ("front",)
        for side in sides:
            names += [f"sheet-{s.index + 1}-{side}.dxf", f"sheet-{s.index + 1}-{side}.svg"]
    return names + ["cutlist.csv", "overview.svg", "kit.json"]


def _write_dxf(kit, sheet, side, path):
    import ezdxf
    S = kit.sheets[sheet]
    layers = kit.material.layers
    doc = ezdxf.new("R2010")
    doc.header["$MEASUREMENT"] = 1
    doc.units = ezdxf.units.MM
    for name, (aci, _rgb) in layers.items():
        doc.layers.add(name, color=int(aci))
    msp = doc.modelspace()
    ent = sheet_entities(kit, sheet, side)
    for layer, L in ent["loops"]:
        msp.add_lwpolyline([(float(x), float(y)) for x, y in L], format="xy", close=True,
                           dxfattribs={"layer": layer, "color": int(layers[layer][0])})
    for layer, (a, b) in ent["lines"]:
        msp.add_line((float(a[0]), float(a[1])), (float(b[0]), float(b[1])),
                     dxfattribs={"layer": layer, "color": int(layers[layer][0])})
    for layer, x, y, r in ent["circles"]:
        msp.add_circle((float(x), float(y)), float(r),
                       dxfattribs={"layer": layer, "color": int(layers[layer][0])})
    doc.appids.new(XDATA_APP)
    for layer, text, strokes in ent["strokes"]:
        for line in strokes:
            e = msp.add_lwpolyline([(float(x), float(y)) for x, y in line], format="xy",
                                   close=False,
                                   dxfattribs={"layer": layer, "color": int(layers[layer][0])})
            e.set_xdata(XDATA_APP, [(1000, text)])
    save_dxf(doc, msp, path, (0.0, 0.0), (float(S.width), float(S.height)))


def _n(x):
    return format(float(x), ".10g")


def _svg_sheet(kit, sheet, side):
    S = kit.sheets[sheet]
    W, H = S.width, S.height
    layers = kit.material.layers
    ent = sheet_entities(kit, sheet, side)
    groups = {name: [] for name in layers}

    def pt(p):
        return f"{_n(p[0])},{_n(H - p[1])}"
    for layer, L in ent["loops"]:
        groups[layer].append(f'<path d="M {" L ".join(pt(p) for p in L)} Z"/>')
    for layer, (a, b) in ent["lines"]:
        groups[layer].append(f'<line x1="{_n(a[0])}" y1="{_n(H - a[1])}" x2="{_n(b[0])}" '
                             f'y2="{_n(H - b[1])}"/>')
    for layer, x, y, r in ent["circles"]:
        groups[layer].append(f'<circle cx="{_n(x)}" cy="{_n(H - y)}" r="{_n(r)}"/>')
    for layer, text, strokes in ent["strokes"]:
        if strokes:
            d = " ".join("M " + " L ".join(pt(p) for p in line) for line in strokes)
            groups[layer].append(f'<path d="{d}"><title>{escape(text)}</title></path>')
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{_n(W)}mm" '
           f'height="{_n(H)}mm" viewBox="0 0 {_n(W / USER_UNIT)} {_n(H / USER_UNIT)}">',
           f"  <title>{escape(kit.name)}: sheet {sheet + 1} {side}</title>",
           f'  <g transform="scale({_n(1 / USER_UNIT)})">']
    for name, items in groups.items():
        if not items:
            continue
        colour = layers[name][1]
        style = f'fill="none" stroke="{colour}" stroke-width="0.1"'
        out.append(f'  <g id="{name}" {style}>')
        out += ["    " + it for it in items]
        out.append("  </g>")
    out += ["  </g>", "</svg>", ""]
    return "\n".join(out)


def overview_lines(kit):
    """The overview's text lines (also the command's and the dialog's words)."""
    s = kit.summary()
    scores = kit.material.crease != "separate"
    copies = (f" ({s['panels']} panels × {kit.n_copies} copies, every copy on the sheets)"
              if kit.n_copies > 1 else "")
    return [f"{kit.name} — {kit.material.label}",
            f"{s['sheets']} sheet(s) of {kit.sheet_size[0]:g} × {kit.sheet_size[1]:g} mm, "
            f"{s['parts']} part(s){copies}, {s['panels']} panels, {s['labels']} labels",
            f"cut {s['cut_length_mm'] / 1000:.2f} m, " + (
                f"score {s['score_length_mm'] / 1000:.2f} m (front "
                f"{s['score_front_mm'] / 1000:.2f}, back {s['score_back_mm'] / 1000:.2f}), "
                if scores else "") + f"engrave ≈ {s['engrave_length_mm'] / 1000:.2f} m",
            f"estimated laser time {s['cut_time_s'] / 60:.1f} min at cut "
            f"{kit.material.cut_speed:g}" + (f", score {kit.material.score_speed:g}"
                                             if scores else "") +
            f" mm/s; material used {100 * s['utilisation']:.0f} %",
            ("two passes per sheet: front, then flipped left to right onto the registration "
             "pins" if kit.double_sided else "one pass per sheet, each sheet cut once")]


#: the overview's assembly list: font size (mm), line pitch (mm), columns
STEP_FONT = 2.2
STEP_PITCH = 3.0
STEP_COLUMNS = 2


def _overview_svg(kit):
    W, H0 = 297.0, 210.0
    lines = overview_lines(kit)
    steps = [f"{st['step']}. {st['text']}" for st in kit.assembly]
    per_col = max(1, math.ceil(len(steps) / STEP_COLUMNS))
    # the assembly list below the sheets: the page grows by its height
    H = H0 + (10 + per_col * STEP_PITCH if steps else 0.0)
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{_n(W)}mm" '
           f'height="{_n(H)}mm" viewBox="0 0 {_n(W)} {_n(H)}">',
           f"  <title>{escape(kit.name)}: kit overview</title>",
           f'  <rect x="0" y="0" width="297" height="{_n(H)}" fill="#ffffff"/>',
           '  <g font-family="sans-serif" fill="#000000">']
    for i, t in enumerate(lines):
        out.append(f'    <text x="10" y="{_n(14 + 7 * i)}" font-size="{5 if i == 0 else 4}">'
                   f"{escape(t)}</text>")
    out.append("  </g>")
    # thumbnails in a grid below the text
    top = 14 + 7 * len(lines)
    n = len(kit.sheets)
    sw, sh = kit.sheet_size
    cols = max(1, math.ceil(math.sqrt(n * (W - 20) / (H0 - top - 10) * sh / sw)))
    rows = math.ceil(n / cols)
    cw, ch = (W - 20) / cols, (H0 - top - 10) / rows
    k = min((cw - 6) / sw, (ch - 10) / sh)
    colours = kit.material.layers
    for S in kit.sheets:
        r, c = divmod(S.index, cols)
        x0, y0 = 10 + c * cw, top + r * ch
        out.append(f'  <g transform="translate({_n(x0)} {_n(y0 + 6)}) scale({_n(k)})">')
        out.append(f'    <rect x="0" y="0" width="{_n(sw)}" height="{_n(sh)}" fill="#eeeeee" '
                   f'stroke="none"/>')
        # filled shapes only, no stroked lines: a picture, not a cutting file (SVG readers
        # that take stroked lines for creases, Origami Simulator's, see nothing to fold)
        ent = sheet_entities(kit, S.index, "front")
        for _layer, L in ent["loops"]:
            d = " L ".join(f"{_n(p[0])},{_n(sh - p[1])}" for p in L)
            out.append(f'    <path d="M {d} Z" fill="#c8a878" stroke="none"/>')
        w = 0.25 / k
        for p in (kit.parts[i] for i in S.parts):
            for cr in p.creases:
                a, b = cr.segment
                t = (b - a) / max(float(np.hypot(*(b - a))), w)
                nrm = np.array([-t[1], t[0]]) * w / 2
                Q = [a + nrm, b + nrm, b - nrm, a - nrm]
                col = colours["SCORE"][1] if cr.side == "front" else "#d02020"
                d = " L ".join(f"{_n(q[0])},{_n(sh - q[1])}" for q in Q)
                out.append(f'    <path d="M {d} Z" fill="{col}" stroke="none"/>')
        out.append("  </g>")
        out.append(f'  <text x="{_n(x0)}" y="{_n(y0 + 4)}" font-family="sans-serif" '
                   f'font-size="3.5">sheet {S.index + 1}: {len(S.parts)} part(s)</text>')
    if steps:
        out.append('  <g font-family="sans-serif" fill="#000000">')
        out.append(f'    <text x="10" y="{_n(H0 + 2)}" font-size="4">assembly, in order '
                   f'(numbers are the engraved panel labels)</text>')
        cw = (W - 20) / STEP_COLUMNS
        for i, t in enumerate(steps):
            c, r = divmod(i, per_col)
            out.append(f'    <text x="{_n(10 + c * cw)}" y="{_n(H0 + 8 + r * STEP_PITCH)}" '
                       f'font-size="{_n(STEP_FONT)}">{escape(t)}</text>')
        out.append("  </g>")
    out += ["</svg>", ""]
    return "\n".join(out)


#: the sheet files a kit writes (the only names an earlier kit.json may make us remove)
SHEET_FILE = re.compile(r"sheet-[0-9]+-(front|back)\.(dxf|svg)")
#: largest kit.json read back for its file list (bytes)
MAX_KIT_JSON_BYTES = 1 << 22


def earlier_sheet_files(directory):
    """The sheet files (``sheet-N-front.dxf`` …) listed by the ``kit.json`` of an earlier kit
    in ``directory`` that still exist; empty when there is none or it cannot be read (then
    nothing is removed)."""
    path = os.path.join(directory, "kit.json")
    try:
        if not os.path.isfile(path) or os.path.getsize(path) > MAX_KIT_JSON_BYTES:
            return []
        with open(path, encoding="utf-8") as fh:
            files = json.load(fh).get("files", [])
    except (OSError, UnicodeDecodeError, ValueError, AttributeError, RecursionError):
        return []
    if not isinstance(files, list):
        return []
    return [f for f in files if isinstance(f, str) and SHEET_FILE.fullmatch(f)
            and os.path.isfile(os.path.join(directory, f))]


def write_kit(kit, directory):
    """Write every file of ``kit`` into ``directory`` (created when its parent exists), all
    or none (one :func:`~.atomic.transaction`); the sheet files of an earlier, bigger kit
    there (:func:`earlier_sheet_files`) are removed with it.
    Returns ``{"directory", "files": [names], "summary": {...}, "removed": [names]}``, and
    sets ``kit.files`` and ``kit.removed`` to those lists."""
    from ..fabrication.kit.cutlist import cut_list_csv
    directory = os.fspath(directory)
    if os.path.exists(directory) and not os.path.isdir(directory):
        raise FileFormatError(f"{directory}: is a file, not a folder")
    parent = os.path.dirname(os.path.abspath(directory))
    if not os.path.isdir(parent):
        raise FileFormatError(f"{directory}: the folder {parent} does not exist")
    os.makedirs(directory, exist_ok=True)
    names = kit_files(kit)
    stale = sorted(set(earlier_sheet_files(directory)) - set(names))
    summary = kit.summary()
    data = {"summary": summary, "warnings": list(kit.warnings), "files": names,
            "material": kit.material.to_dict(), "assembly": kit.assembly,
            "labels": [{"text": lab.text, "part": p.name, "panel": lab.panel,
                        "neighbour": lab.neighbour, "sheet": p.sheet + 1,
                        "position_mm": lab.position, "height_mm": lab.height,
                        "angle_deg": lab.angle} for p in kit.parts for lab in p.labels],
            "parts": [{"name": p.name, "sheet": p.sheet + 1, "panels": p.panels,
                       "hinge_face": p.hinge_face, "gaps_mm": p.gaps,
                       "labels": len(p.labels), "missed_labels": p.missed_labels,
                       "split_hinges": [{"panels": list(h.panels), "join": h.join,
                                         "tab_panel": h.tab_panel} for h in p.split_hinges],
                       "tape_marks": [np.round(M, 4).tolist() for M in p.tape_marks]}
                      for p in kit.parts]}
    with transaction():
        for s in kit.sheets:
            sides = ("front", "back") if kit.double_sided else ("front",)
            for side in sides:
                base = os.path.join(directory, f"sheet-{s.index + 1}-{side}")
                _write_dxf(kit, s.index, side, base + ".dxf")
                atomic_write_text(base + ".svg", _svg_sheet(kit, s.index, side))
        atomic_write_text(os.path.join(directory, "cutlist.csv"), cut_list_csv(kit))
        atomic_write_text(os.path.join(directory, "overview.svg"), _overview_svg(kit))
        atomic_write_text(os.path.join(directory, "kit.json"),
                          json.dumps(jsonable(data), indent=1) + "\n")
        for name in stale:
            remove_on_commit(os.path.join(directory, name))
    kit.files, kit.removed = list(names), list(stale)
    return {"directory": directory, "files": names, "summary": summary, "removed": stale}
