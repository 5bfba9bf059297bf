"""Material presets for laser-cut kits, and a user file that overrides or extends them.

A :class:`Material` says how a sheet of it becomes a kit:

* ``crease`` — *score vs cut*: ``"score"`` (a continuous line at low power that does not
  go through), ``"perforate"`` (through-cuts of ``cut`` mm separated by uncut ``skip`` mm),
  or ``"separate"`` (stiff sheet: every panel is its own part, joined after cutting by a
  hinge of fabric or tape; the cut files then carry the hinge gaps).
* perforation as a function of the fold angle ρ (degrees, the largest fold the crease must
  reach): the cut length, the skip length and the corner clearance (the length kept uncut
  at both ends of a crease, so a vertex where several creases meet does not tear) are each
  interpolated linearly between their values at ρ = 0° and ρ = 180°. A crease that folds
  further gets longer cuts and shorter bridges, and more room at its corners, where the
  folded material bunches up.
* ``double_sided`` — a valley is scored on the face it folds towards (the front, seen from
  the panels' normal side) and a mountain on the other face, so the sheet is cut in two
  passes, the second one flipped. Materials scored through the sheet's whole thickness, or
  cut into separate panels, need one pass.
* hinge gaps of ``"separate"`` materials (mm per side of a crease), for a fold ρ, a sheet
  of thickness t and the rule ``panel_rule``:

  - ``"tapered"``: the hinge lies in the mid-plane, material t = thickness/2 on both sides
    (e.g. fabric laminated between two sheets): every crease needs t·tan(|ρ|/2) per side;
  - ``"face"``: a tape or fabric hinge on one face of a single sheet, all panels on the
    same side of it; ``"offset"``: offset panels, each on the side away from which it
    folds. For both, per side of a crease: t·tan(|ρ|/2) when both panels have material on
    the side the crease folds towards, t·tan(max(0, |ρ| − 90°)) for the one panel that has
    when only one does, 0 when neither does — in the cross-section a straight-cut edge
    pulled back by d from the hinge clears the other panel exactly at that d (the same
    rule the bevels of ``fabrication.thick`` follow);
  - plus ``hinge_clearance`` on every crease side (room for the hinge material to bend).
* the smallest panel side a folding material can make (``min_side``, mm): the uncut
  corner clearance at 0° at both ends of a crease plus the larger of ``min_feature`` (the
  shortest score, cut or bridge the material keeps: below it the card tears or the score
  wanders) and, when perforated, one perforation cut at 0°. A kit whose shortest panel side
  is below it is refused, naming the scale (or sheet) that works; stiff materials have
  their hinge-gap rule instead.
* ``kerf`` (the cut outlines are offset by kerf/2 away from the part), ``spacing`` between
  parts on a sheet, speeds for the cut-time estimate, and the laser layer colours
  (AutoCAD colour index for DXF, RGB for SVG).

User file: JSON ``{"materials": {NAME: {field: value, …}, …}}``. An entry whose NAME is a
preset changes only the fields it gives; a new NAME starts from ``"base"`` (a preset name,
default ``"cardstock"``). The file is :func:`load_materials` ``(path)``, else the file named
by the environment variable ``ORIGAMI_MATERIALS``.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import stat
from dataclasses import dataclass, field

from ...errors import FileFormatError, FoldRangeError, OrigamiError

__all__ = ["Material", "PRESETS", "LAYER_COLOURS", "load_materials", "get_material",
           "materials_table", "MATERIALS_ENV"]

#: largest user materials file read (bytes): a table of materials is a few kilobytes
MAX_MATERIALS_BYTES = 1 << 20
#: environment variable naming a user materials file
MATERIALS_ENV = "ORIGAMI_MATERIALS"

#: default laser layers: name -> (AutoCAD colour index, SVG colour). CUT goes through the
#: sheet; SCORE is a score or a perforation (its own power/speed setting); ENGRAVE the
#: labels (grey: a colour no crease-pattern reader takes for a fold or a cut, so the engraved
#: strokes are not read as creases); ALIGN the registration marks on the back pass (not cut)
LAYER_COLOURS = {"CUT": (1, "#ff0000"), "SCORE": (5, "#0000ff"), "ENGRAVE": (8, "#808080"),
                 "ALIGN": (6, "#ff00ff")}

_CREASE_MODES = ("score", "perforate", "separate")
_PANEL_RULES = ("", "tapered", "face", "offset")


@dataclass(frozen=True)
class Material:
    """One material (see the module docstring); lengths in mm, speeds in mm/s."""
    name: str
    label: str
    thickness: float
    kerf: float
    crease: str = "perforate"
    double_sided: bool = True
    #: perforation cut and skip lengths at ρ = 0° and at ρ = 180°
    perf_cut: tuple = (2.0, 4.0)
    perf_skip: tuple = (2.0, 1.0)
    #: uncut length at both ends of a crease at ρ = 0° and at ρ = 180°
    corner_clearance: tuple = (0.5, 1.5)
    panel_rule: str = ""
    hinge: str = ""
    hinge_clearance: float = 0.0
    #: the largest fold a crease of this material may be asked (degrees)
    max_fold: float = 180.0
    spacing: float = 2.0
    cut_speed: float = 20.0
    score_speed: float = 60.0
    engrave_speed: float = 100.0
    #: seconds per pierce (each cut or scored piece starts one)
    pierce_time: float = 0.05
    label_height: float = 3.0
    #: shortest score, cut or uncut bridge the material keeps (mm); see :meth:`min_side`
    min_feature: float = 1.0
    layers: dict = field(default_factory=lambda: dict(LAYER_COLOURS))

    # ---------------------------------------------------------------- fold-dependent
    def _lerp(self, pair, rho):
        a = min(abs(float(rho)), 180.0) / 180.0
        return float(pair[0]) + (float(pair[1]) - float(pair[0])) * a

    def perforation(self, rho):
        """(cut, skip) lengths in mm for a crease folding to ``rho`` degrees."""
        return self._lerp(self.perf_cut, rho), self._lerp(self.perf_skip, rho)

    def clearance(self, rho):
        """Uncut length (mm) at both ends of a crease folding to ``rho`` degrees."""
        return self._lerp(self.corner_clearance, rho)

    def min_side(self):
        """The shortest panel side (mm) a kit of this folding material can make: 2 ×
        corner clearance at 0° + max(min_feature, perforation cut at 0° when perforated)."""
        cut = self.perforation(0.0)[0] if self.crease == "perforate" else 0.0
        return 2.0 * self.clearance(0.0) + max(self.min_feature, cut)

    def hinge_gap(self, rho, material_f=True, material_g=True, *, where="crease"):
        """Gap (mm) of the panel f on its side of a crease folding by ``rho`` degrees;
        ``material_f`` / ``material_g``: whether f / its neighbour g has material on the
        side the crease folds towards (always both for ``"tapered"``)."""
        r = abs(float(rho))
        if r > self.max_fold or (r >= 180.0 and material_f and material_g):
            raise FoldRangeError(
                f"{where}: {self.label} cannot fold to {r:.4g}° (at most {self.max_fold:g}°"
                f"{' with material on the inside of the fold' if r >= 180 else ''})",
                max_fold_degrees=min(self.max_fold, 180.0))
        if self.panel_rule == "tapered":
            t = 0.5 * self.thickness
            d = t * math.tan(math.radians(r) / 2.0)
        else:
            t = self.thickness
            if material_f and material_g:
                d = t * math.tan(math.radians(r) / 2.0)
            elif material_f:
                d = t * math.tan(math.radians(max(0.0, r - 90.0)))
            else:
                d = 0.0
        return d + self.hinge_clearance

    def to_dict(self):
        return dataclasses.asdict(self)


#: the presets (defaults a maker adjusts to their machine in a user file)
PRESETS = {
    "paper": Material(
        "paper", "paper 0.2 mm (80–120 g/m²)", thickness=0.2, kerf=0.08, crease="score",
        perf_cut=(0.0, 0.0), perf_skip=(0.0, 0.0), corner_clearance=(0.3, 0.8),
        spacing=1.5, cut_speed=60.0, score_speed=150.0, label_height=2.0, min_feature=1.0),
    "cardstock": Material(
        "cardstock", "cardstock 0.5 mm (250–300 g/m²)", thickness=0.5, kerf=0.12,
        crease="perforate", perf_cut=(1.5, 4.0), perf_skip=(2.5, 1.0),
        corner_clearance=(0.6, 1.8), spacing=2.0, cut_speed=25.0, score_speed=40.0,
        label_height=2.5, min_feature=1.5),
    "polypropylene": Material(
        "polypropylene", "polypropylene 0.5 mm", thickness=0.5, kerf=0.15, crease="score",
        perf_cut=(0.0, 0.0), perf_skip=(0.0, 0.0), corner_clearance=(0.8, 2.0),
        spacing=2.0, cut_speed=15.0, score_speed=50.0, label_height=2.5, min_feature=1.5),
    "plywood": Material(
        "plywood", "plywood / MDF 3 mm, tape or fabric hinge glued on one face",
        thickness=3.0, kerf=0.2, crease="separate", double_sided=False, panel_rule="face",
        hinge="tape or fabric glued on one face", hinge_clearance=0.3, max_fold=175.0,
        spacing=3.0, cut_speed=8.0, score_speed=8.0, engrave_speed=150.0, pierce_time=0.2,
        label_height=4.0),
    "plywood-sandwich": Material(
        "plywood-sandwich", "plywood / MDF 2 × 1.5 mm with fabric laminated between",
        thickness=3.0, kerf=0.2, crease="separate", double_sided=False,
        panel_rule="tapered", hinge="fabric between two 1.5 mm sheets (cut each part twice)",
        hinge_clearance=0.3, max_fold=175.0, spacing=3.0, cut_speed=12.0, score_speed=12.0,
        engrave_speed=150.0, pierce_time=0.2, label_height=4.0),
    "acrylic": Material(
        "acrylic", "acrylic 3 mm, offset panels on a tape hinge", thickness=3.0, kerf=0.15,
        crease="separate", double_sided=False, panel_rule="offset",
        hinge="tape; each panel on the side away from which it folds", hinge_clearance=0.2,
        max_fold=180.0, spacing=3.0, cut_speed=6.0, score_speed=6.0, engrave_speed=120.0,
        pierce_time=0.3, label_height=4.0),
}
PRESETS["mdf"] = dataclasses.replace(PRESETS["plywood"], name="mdf",
                                     label="MDF 3 mm, tape or fabric hinge glued on one face")

_NUMBER_FIELDS = {f.name for f in dataclasses.fields(Material)
                  if f.type in ("float", float)}
_PAIR_FIELDS = ("perf_cut", "perf_skip", "corner_clearance")


def _validate(m, where):
    for name in _NUMBER_FIELDS:
        v = getattr(m, name)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                or v < 0:
            raise FileFormatError(f"{where}: {name} must be a number ≥ 0, got {v!r}")
    if not m.thickness > 0:
        raise FileFormatError(f"{where}: thickness must be positive, got {m.thickness!r}")
    for name in ("cut_speed", "score_speed", "engrave_speed", "label_height"):
        if not getattr(m, name) > 0:
            raise FileFormatError(f"{where}: {name} must be positive")
    for name in _PAIR_FIELDS:
        v = getattr(m, name)
        if not (isinstance(v, (list, tuple)) and len(v) == 2 and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                and x >= 0 for x in v)):
            raise FileFormatError(f"{where}: {name} must be two numbers ≥ 0 (at 0° and at "
                                  f"180°), got {v!r}")
    if m.crease == "perforate" and not (min(m.perf_cut) > 0 and min(m.perf_skip) > 0):
        raise FileFormatError(f"{where}: a perforated material needs cut and skip lengths > 0")
    if m.crease not in _CREASE_MODES:
        raise FileFormatError(f"{where}: crease must be one of {', '.join(_CREASE_MODES)}, "
                              f"got {m.crease!r}")
    if m.panel_rule not in _PANEL_RULES or (m.crease == "separate") != bool(m.panel_rule):
        raise FileFormatError(f"{where}: panel_rule must be tapered, face or offset for a "
                              f"'separate' material and empty otherwise, got {m.panel_rule!r}")
    if not isinstance(m.layers, dict) or set(m.layers) != set(LAYER_COLOURS):
        raise FileFormatError(f"{where}: layers must give {', '.join(LAYER_COLOURS)}")
    return m


def load_materials(path=None):
    """The presets updated by the user file ``path`` (else ``$ORIGAMI_MATERIALS``, if set).

    Raises :class:`~freecad_origami.errors.FileFormatError` naming the file and the entry
    for a file that cannot be read or a value that is wrong."""
    table = dict(PRESETS)
    path = path if path is not None else os.environ.get(MATERIALS_ENV) or None
    if path is None:
        return table
    try:        # a regular file of sane size (a FIFO or /dev/zero would hang the read)
        st = os.stat(path)
    except OSError as exc:
        raise FileFormatError(f"{path}: cannot read the materials file: "
                              f"{exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode) or st.st_size > MAX_MATERIALS_BYTES:
        raise FileFormatError(f"{path}: the materials file must be a regular JSON file of at "
                              f"most {MAX_MATERIALS_BYTES // 1024} KiB")
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise FileFormatError(f"{path}: not a readable JSON materials file: {exc}") from None
    entries = data.get("materials") if isinstance(data, dict) else None
    if not isinstance(entries, dict):
        raise FileFormatError(f"{path}: expected {{\"materials\": {{NAME: {{…}}}}}}")
    names = {f.name for f in dataclasses.fields(Material)}
    for name, entry in entries.items():
        where = f"{path}: material {name!r}"
        if not isinstance(entry, dict):
            raise FileFormatError(f"{where}: expected an object of fields")
        entry = dict(entry)
        base = entry.pop("base", None)
        if name in table and base is None:
            start = table[name]
        else:
            base = base or "cardstock"
            if base not in table:
                raise FileFormatError(f"{where}: unknown base material {base!r}")
            start = table[base]
        unknown = sorted(set(entry) - names)
        if unknown:
            raise FileFormatError(f"{where}: unknown field(s) {', '.join(unknown)}")
        for k in _PAIR_FIELDS:
            if isinstance(entry.get(k), list):
                entry[k] = tuple(entry[k])
        if "layers" in entry and isinstance(entry["layers"], dict):
            lay = dict(start.layers)
            for lname, v in entry["layers"].items():
                if lname not in lay or not (isinstance(v, (list, tuple)) and len(v) == 2):
                    raise FileFormatError(f"{where}: layers.{lname}: expected one of "
                                          f"{', '.join(LAYER_COLOURS)} as [ACI, \"#rrggbb\"]")
                lay[lname] = (int(v[0]), str(v[1]))
            entry["layers"] = lay
        entry.setdefault("label", start.label if name == start.name else name)
        table[name] = _validate(dataclasses.replace(start, name=name, **entry), where)
    return table


def get_material(material, path=None):
    """A :class:`Material` from a Material or a name (presets and the user file)."""
    if isinstance(material, Material):
        return _validate(material, f"material {material.name!r}")
    table = load_materials(path)
    if material not in table:
        raise OrigamiError(f"unknown material {material!r}: choose one of "
                           f"{', '.join(sorted(table))} (or add it to a materials file)")
    return table[material]


def materials_table(path=None):
    """The text the ``materials`` command prints: one block per material."""
    rows = []
    for m in load_materials(path).values():
        c0, s0 = m.perforation(0)
        c9, s9 = m.perforation(90)
        c18, s18 = m.perforation(180)
        rows.append(f"{m.name}: {m.label}")
        rows.append(f"    thickness {m.thickness:g} mm, kerf {m.kerf:g} mm, crease: {m.crease}, "
                    f"{'two passes (front, back flipped)' if m.double_sided else 'one pass'}")
        if m.crease == "perforate":
            rows.append(f"    perforation cut/skip at 0° {c0:.3g}/{s0:.3g}, 90° {c9:.3g}/{s9:.3g}, "
                        f"180° {c18:.3g}/{s18:.3g} mm")
        if m.crease != "separate":
            rows.append(f"    corner clearance {m.clearance(0):.3g} mm at 0°, "
                        f"{m.clearance(90):.3g} at 90°, {m.clearance(180):.3g} at 180°; "
                        f"panel sides of at least {m.min_side():.3g} mm")
        else:
            g90 = m.hinge_gap(90.0)
            rows.append(f"    hinge: {m.hinge}; rule {m.panel_rule}: gap {g90:.3g} mm per side "
                        f"at 90° with material inside the fold (+{m.hinge_clearance:g} "
                        f"clearance included), folds to at most {m.max_fold:g}°")
        rows.append(f"    speeds cut {m.cut_speed:g}, score {m.score_speed:g}, engrave "
                    f"{m.engrave_speed:g} mm/s; layers " +
                    ", ".join(f"{k} {v[1]} (ACI {v[0]})" for k, v in m.layers.items()))
    return "\n".join(rows)
