"""The fabrication commands of the Origami workbench.

Each command is a thin GUI shell around a plain function that tests and macros can call:

* ``Origami_ThickPanels`` → :func:`make_thick_panels` (an ``OrigamiThickPanels`` on the
  selected surface or design)
* ``Origami_CreasePattern`` → :func:`make_crease_pattern` (an ``OrigamiCreasePattern``:
  the unfolded pattern of a developable disk, else a net)
* ``Origami_Export`` → :func:`export_object` (DXF plain / laser / ORIPA, SVG, FOLD, STEP;
  through ``app.api.export``, STEP by FreeCAD's Part, never cadquery)
* ``Origami_ExportKit`` → :func:`export_kit_object` (a laser-cut kit: sheets, cut list,
  overview; :func:`freecad_origami.app.api.export_kit`), options from :class:`KitDialog`
* ``Origami_Fold`` → :func:`open_fold` (the Fold task panel, :mod:`.fold_taskpanel`)

"""
from __future__ import annotations

import math
import os
import warnings

import FreeCAD
import FreeCADGui

from ...errors import OrigamiError, FoldRangeError, OverlappingSolidsError, SheetFitError
from ...app.feature import transaction
from ...app.topology import is_surface_like as _is_surface_like, surface_of
from .. import thick_viewprovider  # noqa: F401  (registers the view-provider factories)
from .. import preferences
from . import base
from .base import fit_view, hide as _hide

#: export formats: (filter text, extension, DXF profile)
EXPORT_FORMATS = (
    ("DXF crease pattern, plain layers (*.dxf)", ".dxf", "plain"),
    ("DXF crease pattern for laser cutting (*.dxf)", ".dxf", "laser"),
    ("DXF crease pattern for ORIPA (*.dxf)", ".dxf", "oripa"),
    ("SVG crease pattern, Origami Simulator colours (*.svg)", ".svg", None),
    ("FOLD (*.fold)", ".fold", None),
    ("STEP solids (*.step *.stp)", ".step", None),
)


# ------------------------------------------------------------------ selection
def selected_source():
    """The first selected surface-like object (OrigamiSurface, OrigamiDesign), or None."""
    for obj in FreeCADGui.Selection.getSelection():
        if _is_surface_like(obj):
            return obj
    return None


def _exportable(obj):
    from ...app.crease_pattern_object import is_crease_pattern_object
    return obj is not None and (_is_surface_like(obj) or is_crease_pattern_object(obj)
                                or hasattr(obj, "Shape"))


def _source_or_selection(source):
    if source is None:
        source = selected_source()
    if source is None:
        raise OrigamiError("select an origami surface (or design) first")
    return source


# -------------------------------------------------------------- thick panels
#: the fallback RhoMax (degrees) of a design whose own range thick panels cannot reach:
#: its current largest fold angle plus STEP (rounded up to STEP), within [LOW, reach − STEP]
FALLBACK_RHO_STEP, FALLBACK_RHO_LOW = 10.0, 120.0


def _fallback_rho(surface, reach=None):
    """A tapered RhoMax for a design whose own range reaches 180° (flat-folded targets):
    the current largest fold angle plus 10°, at least 120°, at most 10° below what the panels
    can reach (``reach``, degrees; 180 when unknown)."""
    import numpy as np
    step = FALLBACK_RHO_STEP
    top = (180.0 if reach is None else float(reach)) - step
    fl = surface.foldlines
    cur = float(np.degrees(np.abs(surface.fold_angles[fl])).max()) if len(fl) else 0.0
    return float(min(top, max(FALLBACK_RHO_LOW, step * math.ceil(cur / step) + step)))


def make_thick_panels(source=None, doc=None, thickness=None, method="tapered", rho_max=None,
                      hinge_gap=None, kerf=0.0, hinges="none", hinge_size=0.0):
    """Add an ``OrigamiThickPanels`` on ``source`` (default: the selection) as one undoable
    step; hides the source in the GUI. Returns the new object.

    ``rho_max`` None: the design's own fold range when thick panels can reach it, else
    (e.g. flat-folded targets of ±180°) :func:`_fallback_rho`, with a note in the report view.
    """
    from ...app import thick_object
    source = _source_or_selection(source)
    doc = doc or source.Document
    surface = surface_of(source)
    if thickness is None and preferences.get_float("DefaultThickness") > 0:
        thickness = preferences.get_float("DefaultThickness")  # Edit → Preferences → Origami
    if not kerf and preferences.get_float("DefaultKerf") > 0:
        kerf = preferences.get_float("DefaultKerf")
    rho = 0.0 if rho_max is None else float(rho_max)
    if rho_max is None:  # why not the design's own range: a trial that raises says so
        # a trial build: no app function builds thick panels without adding an object
        from ...fabrication.thick import thick_panels
        t = thickness if thickness is not None else thick_object.default_thickness(surface)
        try:
            thick_panels(surface, 0.5 * t if method == "tapered" else t, method=method,
                         side="both" if method == "tapered" else "auto")
        except FoldRangeError as exc:
            rho = _fallback_rho(surface, exc.max_fold_degrees)
            FreeCAD.Console.PrintMessage(
                f"Origami: the fold range of '{source.Label}' reaches 180 deg (flat-folded), "
                f"which thick {method} panels cannot; RhoMax set to {rho:g} deg\n")
    with transaction(doc, "Thick panels"):
        obj = thick_object.make_thick_panels(
            doc, source, thickness=thickness, method=method, rho_max=rho,
            hinge_gap=hinge_gap, kerf=kerf, hinges=hinges, hinge_size=hinge_size)
        _hide(source)
    return obj


# ------------------------------------------------------------ crease pattern
def make_crease_pattern(source=None, doc=None, mode=None, tabs=False, tab_width=0.0):
    """Add an ``OrigamiCreasePattern`` of ``source`` (default: the selection) as one
    undoable step. ``mode`` None: ``"unfold"`` when the surface unfolds in one piece, else
    ``"net"``. Returns the new object."""
    from ...app import crease_pattern_object as cpo
    source = _source_or_selection(source)
    doc = doc or source.Document
    if mode is None:
        from ...fabrication.unfold import unfold  # the mode test; no app function has it
        try:
            unfold(surface_of(source))
            mode = "unfold"
        except OrigamiError:
            mode = "net"
    with transaction(doc, "Crease pattern"):
        obj = cpo.make_crease_pattern(doc, source, mode=mode, tabs=tabs, tab_width=tab_width)
    fit_view(doc)
    return obj


# -------------------------------------------------------------------- export
def export_object(obj, path, profile="plain", frames=None, fit=None, scale=None,
                  overlap=None):
    """Export ``obj`` to ``path`` by extension; returns a summary dict. One call of
    :func:`freecad_origami.app.api.export` (the one export path; STEP through FreeCAD's Part,
    atomically): DXF (``profile`` plain / laser / oripa) and SVG crease patterns in mm
    (``fit``: the longest side in mm, the preference ``SheetSize`` in the Export command;
    ``scale``: a factor; neither: 1 model unit = 1 mm), FOLD (``frames``: an optional motion)
    and STEP (``overlap``: None refuses thick panels that touch or overlap, "warn" writes
    them, see :func:`freecad_origami.app.api.export`)."""
    from ...app.api import export
    extra = {} if overlap is None else {"overlap": overlap}
    return export(obj, path, profile=profile, frames=frames, fit=fit, scale=scale, **extra)


def sheet_question(obj, ext):
    """The Export command's sheet-size question for writing ``obj`` as ``ext``, or "" when
    the sheet size does not apply. A DXF/SVG crease pattern and the STEP of thick panels
    are scaled alike (the longest side of the source's crease pattern), the thickness,
    hinge gap and kerf kept in mm: the parts printed from the STEP match those cut from the
    DXF exported at the same sheet size."""
    from ...app.thick_object import is_thick_object
    if ext in (".dxf", ".svg"):
        return ("Sheet size: longest side of the pattern in mm (0 = 1 model unit per mm). "
                "Thick panels exported as STEP at the same sheet size match its parts")
    if ext in (".step", ".stp") and is_thick_object(obj):
        return ("Sheet size: longest side of the source's crease pattern in mm, as for its "
                "DXF/SVG (0 = 1 model unit per mm): the panels are scaled with it, "
                "Thickness, HingeGap and Kerf stay in mm, so they match the parts of a DXF "
                "exported at the same sheet size")
    return ""


def _write_anyway(exc):
    """The Export command's choice on panels that touch or overlap (``exc``, an
    OverlappingSolidsError): with dialogs, a question ("Write anyway" or not, default not);
    without, the environment variable ``ORIGAMI_EXPORT_ALLOW_OVERLAP=1``. False: the refusal
    is reported as it is and nothing is written."""
    if not base._dialogs():
        return os.environ.get("ORIGAMI_EXPORT_ALLOW_OVERLAP", "") not in ("", "0")
    _, _, QtWidgets = base._qt()
    box = QtWidgets.QMessageBox
    text = (f"{exc}\n\nA printer or CNC would fuse these panels. Write the STEP file "
            f"anyway?")
    answer = box.question(FreeCADGui.getMainWindow(), "Origami: Export", text,
                          box.Yes | box.No, box.No)
    return answer == box.Yes


# ----------------------------------------------------------------------- kit
#: the kit dialog's first values when none is remembered: material, sheet W × H (mm)
KIT_DEFAULT_MATERIAL = "cardstock"
KIT_DEFAULT_SHEET = (600.0, 400.0)
#: the smallest sheet side the dialog offers (mm); smaller sheets are refused by the kit
KIT_MIN_SHEET = 1.0
#: the scales (mm per model unit) the dialog offers when the kit does not fill the sheet
KIT_MIN_SCALE, KIT_MAX_SCALE = 0.0001, 10000.0


def export_kit_object(obj, directory, material=KIT_DEFAULT_MATERIAL, sheet=KIT_DEFAULT_SHEET,
                      net=False, fit_sheet=True, rho=None, scale=1.0, materials_file=None,
                      fit_mm=None):
    """Write the laser-cut kit of ``obj`` (a surface, design or fold state) into
    ``directory`` through :func:`freecad_origami.app.api.export_kit`; returns the
    :class:`~freecad_origami.fabrication.kit.Kit` (with ``removed``: the sheet files of an
    earlier kit there that this one replaced). ``net`` True: always a net; False: one
    piece when the surface develops, else a net. ``fit_sheet``: the largest part fills the
    sheet, else ``fit_mm`` (when > 0: the design scaled so that its flat pattern's largest
    extent is ``fit_mm`` mm, as ``export --kit --fit MM``) or ``scale`` mm per model unit.
    ``rho`` (degrees, None or 0: each crease's own
    fold): the fold every crease is made for. ``materials_file``: a JSON file of materials
    beside the presets. Every file or none is written; a fold the material cannot reach
    is one :class:`~freecad_origami.errors.FoldRangeError` saying which fold limit to set."""
    from ...app import api
    if obj is None or not _is_surface_like(obj):
        raise OrigamiError("select an origami surface, design or fold state to make a kit of")
    directory = os.fspath(directory or "").strip()
    if not directory:
        raise OrigamiError("choose the folder the kit is written to")
    rho = float(rho) if rho else None
    if rho is not None and not (math.isfinite(rho) and 0 < rho <= 180):
        raise OrigamiError(f"fold limit {rho:g}°: must be in (0, 180] degrees")
    scale = float(scale)
    fit_mm = float(fit_mm) if fit_mm else None
    if fit_mm is not None and not (math.isfinite(fit_mm) and fit_mm > 0):
        raise OrigamiError(f"fit {fit_mm:g} mm: the largest extent must be > 0 mm")
    if not fit_sheet and fit_mm is not None:
        scale = fit_scale(obj, fit_mm, net)
    if not fit_sheet and not (math.isfinite(scale) and scale > 0):
        raise OrigamiError(f"scale {scale:g} mm per model unit: must be > 0")
    try:
        return api.export_kit(obj, directory, material=material, sheet=tuple(sheet),
                              net=True if net else None, fit_sheet=bool(fit_sheet),
                              scale=1.0 if fit_sheet else scale, rho=rho,
                              materials_file=materials_file or None)
    except SheetFitError as exc:     # the library's words, the dialog's fields
        raise SheetFitError(f"{exc.problem}: choose a larger Sheet, or a smaller Scale or "
                            f"Fit largest extent", problem=exc.problem) from None
    except FoldRangeError as exc:
        limit = exc.max_fold_degrees
        if limit is not None:
            hint = (f"set the Fold limit below {limit:g}° (every crease is then made for "
                    f"that fold), or choose a material that folds further")
        else:
            hint = "set a lower Fold limit, or make the panels larger (Scale)"
        raise FoldRangeError(f"{exc} — {hint}", max_fold_degrees=limit) from None


def fit_scale(obj, fit_mm, net=False):
    """mm per model unit that make the largest extent of ``obj``'s flat pattern ``fit_mm``
    mm (the longest side of its drawing, as ``export --kit --fit MM`` measures it): the net
    with tabs when ``net`` or when the surface does not unfold in one piece."""
    from ...app.topology import surface_of
    from ...fabrication.nets import net as make_net
    from ...fabrication.unfold import NotDevelopableError, as_drawing, drawing_extent, \
        sheet_scale
    surface = surface_of(obj)
    drawing = None
    if not net:
        try:
            drawing = as_drawing(surface)
        except NotDevelopableError:
            drawing = None
    if drawing is None:
        drawing = as_drawing(make_net(surface, tabs=True))
    return float(sheet_scale(drawing_extent(drawing), fit=fit_mm))


def kit_message(kit, directory):
    """The one message that reports a written kit."""
    from ...io.kit import kit_files
    s = kit.summary()
    text = (f"Wrote {len(kit_files(kit))} files to {directory}:\n"
            f"{s['sheets']} sheet(s) of {s['sheet_mm'][0]:g} × {s['sheet_mm'][1]:g} mm "
            f"({kit.material.label}), {s['parts']} part(s), {s['panels']} panels\n"
            f"material used {100 * s['utilisation']:.0f} %, cut {s['cut_length_mm'] / 1000:.2f} m, "
            f"score {s['score_length_mm'] / 1000:.2f} m, about {s['cut_time_s'] / 60:.1f} min "
            f"of laser time\nscale {s['scale']:.4g} mm per model unit"
            f"{'; two passes per sheet (front, then flipped)' if s['double_sided'] else ''}")
    removed = list(getattr(kit, "removed", None) or [])
    if removed:
        text += (f"\nremoved {len(removed)} sheet file(s) of the earlier kit there: "
                 f"{', '.join(removed)}")
    return text + "".join(f"\nnote: {w}" for w in kit.warnings)


class KitDialog:
    """The options of a kit, the same as ``export --kit``'s: material (the presets and a
    materials file's, with thickness), the materials file, sheet width × height in mm, the
    fold limit ρ (``--rho-max``; 0: each crease's own fold), net on/off, fit to the sheet
    or a scale in mm per model unit (``--scale``), output folder. ``QtWidgets`` is the
    module the widgets come from (tests pass their own)."""

    def __init__(self, QtWidgets, parent=None, folder="", material=KIT_DEFAULT_MATERIAL,
                 sheet=KIT_DEFAULT_SHEET, net=False, fit_sheet=True, rho=0.0, scale=1.0,
                 materials_file="", fit_mm=0.0):
        from ...fabrication.kit.kit import MAX_SHEET
        self.QtWidgets = W = QtWidgets
        self.dialog = d = W.QDialog(parent)
        d.setObjectName("OrigamiKitDialog")
        d.setWindowTitle("Export laser-cut kit")
        form = W.QFormLayout(d)
        self.material = W.QComboBox(d)
        self.material.setObjectName("Material")
        form.addRow("Material", self.material)
        self.about = W.QLabel(d)
        self.about.setObjectName("MaterialInfo")
        self.about.setWordWrap(True)
        form.addRow("", self.about)
        self.materials_file, _ = self._path_row(
            form, "Materials file", "MaterialsFile", materials_file or "", self._browse_materials)
        self.materials_file.setPlaceholderText("none: the presets")
        self.width, self.height = W.QDoubleSpinBox(d), W.QDoubleSpinBox(d)
        for box, name, v in ((self.width, "SheetWidth", sheet[0]),
                             (self.height, "SheetHeight", sheet[1])):
            box.setObjectName(name)
            box.setRange(KIT_MIN_SHEET, MAX_SHEET)
            box.setDecimals(1)
            box.setSuffix(" mm")
            box.setValue(float(v))
        form.addRow("Sheet width", self.width)
        form.addRow("Sheet height", self.height)
        self.rho = W.QDoubleSpinBox(d)
        self.rho.setObjectName("FoldLimit")
        self.rho.setRange(0.0, 180.0)
        self.rho.setDecimals(1)
        self.rho.setSuffix(" °")
        self.rho.setSpecialValueText("each crease's own fold")
        self.rho.setToolTip("The fold every crease is made for (perforation, hinge gaps); "
                            "a stiff material that cannot fold a crease as far as the design "
                            "does needs a limit here")
        self.rho.setValue(float(rho or 0.0))
        form.addRow("Fold limit", self.rho)
        self.net = W.QCheckBox("Always a net (else one piece when the surface unfolds flat)", d)
        self.net.setObjectName("Net")
        self.net.setChecked(bool(net))
        form.addRow("", self.net)
        self.fit = W.QCheckBox("Scale the largest part to fill the sheet (else the scale "
                               "below)", d)
        self.fit.setObjectName("FitSheet")
        self.fit.setChecked(bool(fit_sheet))
        form.addRow("", self.fit)
        self.scale = W.QDoubleSpinBox(d)
        self.scale.setObjectName("Scale")
        self.scale.setRange(KIT_MIN_SCALE, KIT_MAX_SCALE)
        self.scale.setDecimals(4)
        self.scale.setSuffix(" mm per model unit")
        self.scale.setValue(float(scale or 1.0))
        self.fit_mm = W.QDoubleSpinBox(d)
        self.fit_mm.setObjectName("FitMM")
        self.fit_mm.setRange(0.0, MAX_SHEET)
        self.fit_mm.setDecimals(1)
        self.fit_mm.setSuffix(" mm")
        self.fit_mm.setSpecialValueText("off: the scale below")
        self.fit_mm.setToolTip("Scale the design so that its flat pattern's largest extent is "
                               "this many mm (export --kit --fit MM); 0: the scale below")
        self.fit_mm.setValue(float(fit_mm or 0.0))
        form.addRow("Fit largest extent", self.fit_mm)
        form.addRow("Scale", self.scale)
        self.folder, _ = self._path_row(form, "Output folder", "Folder", folder, self._browse)
        buttons = W.QDialogButtonBox(W.QDialogButtonBox.Ok | W.QDialogButtonBox.Cancel, d)
        buttons.setObjectName("Buttons")
        buttons.accepted.connect(d.accept)
        buttons.rejected.connect(d.reject)
        form.addRow(buttons)
        self.materials = {}
        self._load_materials(material)
        self.material.currentIndexChanged.connect(self._show_material)
        self.materials_file.editingFinished.connect(self._reload_materials)
        self.fit.toggled.connect(self._enable_size)
        self.fit_mm.valueChanged.connect(self._enable_size)
        self._enable_size()
        self._show_material()

    def _enable_size(self, *_):
        """Fill the sheet, else a largest extent in mm, else the scale: only the one in
        use can be edited."""
        fill = self.fit.isChecked()
        self.fit_mm.setDisabled(fill)
        self.scale.setDisabled(fill or self.fit_mm.value() > 0)

    def _path_row(self, form, label, name, text, browse_fn):
        W = self.QtWidgets
        row = W.QHBoxLayout()
        edit = W.QLineEdit(self.dialog)
        edit.setObjectName(name)
        edit.setText(text)
        browse = W.QPushButton("Browse…", self.dialog)
        browse.setObjectName("Browse" if name == "Folder" else "Browse" + name)
        browse.clicked.connect(browse_fn)
        row.addWidget(edit)
        row.addWidget(browse)
        form.addRow(label, row)
        return edit, browse

    def _load_materials(self, keep=None):
        """Fill the material list from the presets and the materials file; a file that
        cannot be read leaves the presets and says why (OK then refuses it)."""
        from ...fabrication.kit import load_materials
        keep = keep or self.material.currentData()
        path = self.materials_file.text().strip() or None
        self.materials_error = ""
        try:
            self.materials = load_materials(path) if path else load_materials()
        except OrigamiError as exc:
            from ...fabrication.kit.materials import PRESETS
            self.materials_error = str(exc)
            self.materials = dict(PRESETS)
        self.material.blockSignals(True)
        self.material.clear()
        for m in self.materials.values():
            self.material.addItem(f"{m.name}, {m.thickness:g} mm", m.name)
        names = list(self.materials)
        self.material.setCurrentIndex(names.index(keep) if keep in names else 0)
        self.material.blockSignals(False)

    def _reload_materials(self):
        self._load_materials()
        self._show_material()

    def _show_material(self, *_):
        if self.materials_error:
            self.about.setText(f"materials file: {self.materials_error}")
            return
        m = self.materials[self.material.currentData()]
        how = ("two passes: front, then flipped" if m.double_sided and m.crease != "separate"
               else "one pass")
        crease = {"separate": "separate panels, " + (m.hinge or "hinged"),
                  "perforate": "perforated creases", "score": "scored creases"}[m.crease]
        self.about.setText(f"{m.label}\nthickness {m.thickness:g} mm, kerf {m.kerf:g} mm, "
                           f"{crease}, folds at most {m.max_fold:g}°; {how}")

    def _browse(self):
        path = self.QtWidgets.QFileDialog.getExistingDirectory(
            self.dialog, "Kit folder", self.folder.text() or os.path.expanduser("~"))
        if path:
            self.folder.setText(path)

    def _browse_materials(self):
        path, _ = self.QtWidgets.QFileDialog.getOpenFileName(
            self.dialog, "Materials file", self.materials_file.text() or
            os.path.expanduser("~"), "JSON materials (*.json);;All files (*)")
        if path:
            self.materials_file.setText(path)
            self._reload_materials()

    def values(self):
        """The options as :func:`export_kit_object` keywords plus ``directory``."""
        return {"directory": self.folder.text().strip(),
                "material": self.material.currentData(),
                "sheet": (float(self.width.value()), float(self.height.value())),
                "net": bool(self.net.isChecked()), "fit_sheet": bool(self.fit.isChecked()),
                "rho": float(self.rho.value()) or None, "scale": float(self.scale.value()),
                "fit_mm": float(self.fit_mm.value()) or None,
                "materials_file": self.materials_file.text().strip() or None}

    def ask(self):
        """Show the dialog (modal); its :meth:`values`, or None on Cancel."""
        run = getattr(self.dialog, "exec_", None) or self.dialog.exec
        accepted = run()
        return self.values() if accepted else None


def _kit_options_from_environment():
    """The kit options without dialogs (``ORIGAMI_NO_DIALOGS``, macros' tests):
    ORIGAMI_KIT_DIR, ORIGAMI_KIT_MATERIAL, ORIGAMI_KIT_SHEET (``600x400``), ORIGAMI_KIT_NET
    (1 = always a net), ORIGAMI_KIT_FIT (0 = ORIGAMI_KIT_SCALE mm per model unit, default
    1), ORIGAMI_KIT_FIT_MM (with ORIGAMI_KIT_FIT=0: the largest extent in mm),
    ORIGAMI_KIT_RHO (the fold limit, degrees), ORIGAMI_KIT_MATERIALS (a materials file);
    None without a folder."""
    from ...fabrication.kit import parse_sheet
    folder = os.environ.get("ORIGAMI_KIT_DIR")
    if not folder:
        return None
    env = os.environ.get

    def number(name, default):
        text = env(name) or default
        try:
            return float(text)
        except ValueError:
            raise OrigamiError(f"{name}={text!r}: not a number") from None
    return {"directory": folder,
            "material": env("ORIGAMI_KIT_MATERIAL", KIT_DEFAULT_MATERIAL),
            "sheet": parse_sheet(env("ORIGAMI_KIT_SHEET", "600x400")),
            "net": env("ORIGAMI_KIT_NET", "0") == "1",
            "fit_sheet": env("ORIGAMI_KIT_FIT", "1") != "0",
            "rho": number("ORIGAMI_KIT_RHO", "0") or None,
            "scale": number("ORIGAMI_KIT_SCALE", "1"),
            "fit_mm": number("ORIGAMI_KIT_FIT_MM", "0") or None,
            "materials_file": env("ORIGAMI_KIT_MATERIALS") or None}


# ---------------------------------------------------------------------- fold
def open_fold(source=None, frames=24, motion=None):
    """Open the Fold task panel on ``source`` (default: the selection); returns it."""
    from ..fold_taskpanel import open_fold_panel
    source = _source_or_selection(source)
    return open_fold_panel(source, frames=frames, motion=motion)


# ------------------------------------------------------------------ commands
class _Command(base._Command):
    """The fabrication commands act on a selected origami surface."""

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None and selected_source() is not None


class ThickPanelsCommand(_Command):
    name = "Origami_ThickPanels"
    icon = "Origami_ThickPanels.svg"
    menu = "&Thick panels"
    tooltip = ("Make thick-panel solids (tapered or offset, optional hinges) from the "
               "selected origami surface; they follow later changes of the surface")

    def run(self):
        make_thick_panels()


class CreasePatternCommand(_Command):
    name = "Origami_CreasePattern"
    icon = "Origami_CreasePattern.svg"
    menu = "&Crease pattern"
    tooltip = ("Unfold the selected origami surface into its 2D crease pattern (a net with "
               "cuts when it does not unfold in one piece), drawn beside it")

    def run(self):
        make_crease_pattern()


class ExportCommand(_Command):
    name = "Origami_Export"
    icon = "Origami_Export.svg"
    menu = "&Export..."
    tooltip = ("Export the selected object: crease pattern as DXF (plain, laser, ORIPA) or "
               "SVG, surface as FOLD, solids as STEP")

    def IsActive(self):
        sel = FreeCADGui.Selection.getSelection() if FreeCAD.ActiveDocument else []
        return any(_exportable(o) for o in sel)

    def run(self):
        sel = [o for o in FreeCADGui.Selection.getSelection() if _exportable(o)]
        if not sel:
            raise OrigamiError("select an object to export")
        obj = sel[0]
        if not base._dialogs():
            path = os.environ.get("ORIGAMI_EXPORT_PATH")
            if not path:
                FreeCAD.Console.PrintWarning(
                    "Origami: Export: dialogs are off (ORIGAMI_NO_DIALOGS) and "
                    "ORIGAMI_EXPORT_PATH is not set; nothing written\n")
                return
            profile = os.environ.get("ORIGAMI_EXPORT_PROFILE", "plain")
            fit = float(os.environ.get("ORIGAMI_EXPORT_FIT") or preferences.get_float(
                "SheetSize"))
        else:
            _, _, QtWidgets = base._qt()
            params = FreeCAD.ParamGet(base.PARAMS)
            start = params.GetString("LastExportDir", os.path.expanduser("~"))
            filters = ";;".join(f for f, _e, _p in EXPORT_FORMATS)
            path, chosen = QtWidgets.QFileDialog.getSaveFileName(
                FreeCADGui.getMainWindow(), "Export origami", os.path.join(start, obj.Label),
                filters)
            if not path:
                return
            params.SetString("LastExportDir", os.path.dirname(path))
            fmt = next((f for f in EXPORT_FORMATS if f[0] == chosen), None)
            if fmt is not None and not os.path.splitext(path)[1]:
                path += fmt[1]
            profile = fmt[2] if fmt is not None and fmt[2] else "plain"
            fit = preferences.get_float("SheetSize")
            question = sheet_question(obj, os.path.splitext(path)[1].lower())
            if question:
                fit, ok = QtWidgets.QInputDialog.getDouble(
                    FreeCADGui.getMainWindow(), "Export origami", question, fit, 0.0,
                    100000.0, 1)
                if not ok:
                    return
        ext = os.path.splitext(path)[1].lower()
        fit = fit if fit > 0 and sheet_question(obj, ext) else None
        try:
            res = export_object(obj, path, profile=profile, fit=fit)
        except OverlappingSolidsError as exc:
            if not _write_anyway(exc):
                raise
            with warnings.catch_warnings():           # said once, here, in the report view
                warnings.simplefilter("ignore")
                res = export_object(obj, path, profile=profile, fit=fit, overlap="warn")
            FreeCAD.Console.PrintWarning(f"Origami: Export: written although "
                                         f"{len(exc.pairs)} pair(s) of panels touch or "
                                         f"overlap\n")
        note = (f" (scale {res['scale']:.4g} mm per model unit)"
                if res.get("scale", 1.0) != 1.0 else "")
        FreeCAD.Console.PrintMessage(f"Origami: exported '{obj.Label}' to {res['path']}"
                                     f"{note}\n")


class ExportKitCommand(_Command):
    name = "Origami_ExportKit"
    icon = "Origami_ExportKit.svg"
    menu = "Export laser-cut &kit..."
    tooltip = ("Write a laser-cut kit of the selected surface, design or fold state: sheets "
               "of a chosen size (front and back passes), labels, cut list and overview")

    def run(self):
        obj = _source_or_selection(None)
        params = FreeCAD.ParamGet(base.PARAMS)
        if not base._dialogs():
            opts = _kit_options_from_environment()
            if opts is None:
                FreeCAD.Console.PrintWarning(
                    "Origami: Export laser-cut kit: dialogs are off (ORIGAMI_NO_DIALOGS) and "
                    "ORIGAMI_KIT_DIR is not set; nothing written\n")
                return
        else:
            _, _, QtWidgets = base._qt()
            dlg = KitDialog(
                QtWidgets, FreeCADGui.getMainWindow(),
                folder=params.GetString("LastKitDir", ""),
                material=params.GetString("KitMaterial", KIT_DEFAULT_MATERIAL),
                sheet=(params.GetFloat("KitSheetWidth", KIT_DEFAULT_SHEET[0]),
                       params.GetFloat("KitSheetHeight", KIT_DEFAULT_SHEET[1])),
                net=params.GetBool("KitNet", False), fit_sheet=params.GetBool("KitFit", True),
                rho=params.GetFloat("KitFoldLimit", 0.0),
                scale=params.GetFloat("KitScale", 1.0),
                materials_file=params.GetString("KitMaterialsFile", ""),
                fit_mm=params.GetFloat("KitFitMM", 0.0))
            opts = dlg.ask()
            if opts is None:
                return
            params.SetString("LastKitDir", opts["directory"])
            params.SetString("KitMaterial", opts["material"])
            params.SetFloat("KitSheetWidth", opts["sheet"][0])
            params.SetFloat("KitSheetHeight", opts["sheet"][1])
            params.SetBool("KitNet", opts["net"])
            params.SetBool("KitFit", opts["fit_sheet"])
            params.SetFloat("KitFoldLimit", opts["rho"] or 0.0)
            params.SetFloat("KitScale", opts["scale"])
            params.SetFloat("KitFitMM", opts["fit_mm"] or 0.0)
            params.SetString("KitMaterialsFile", opts["materials_file"] or "")
        directory = opts.pop("directory")
        kit = export_kit_object(obj, directory, **opts)
        text = kit_message(kit, directory)
        FreeCAD.Console.PrintMessage(f"Origami: kit of '{obj.Label}': {text}\n")
        if base._dialogs():
            _, _, QtWidgets = base._qt()
            QtWidgets.QMessageBox.information(FreeCADGui.getMainWindow(),
                                              "Origami: Export laser-cut kit", text)


class FoldCommand(_Command):
    name = "Origami_Fold"
    icon = "Origami_Fold.svg"
    menu = "&Fold..."
    tooltip = ("Scrub or play the simulated rigid folding motion of the selected surface; "
               "optionally apply the shown state")

    def IsActive(self):
        return (super().IsActive() and not FreeCADGui.Control.activeDialog())

    def run(self):
        open_fold()


COMMAND_CLASSES = (ThickPanelsCommand, CreasePatternCommand, ExportCommand,
                   ExportKitCommand, FoldCommand)
#: command names, in toolbar order
COMMANDS = [c.name for c in COMMAND_CLASSES]


def register():
    """Register the commands with FreeCADGui (idempotent)."""
    base.register_classes(COMMAND_CLASSES)
