"""One small error hierarchy for the whole package.

Every message names the offending element ("panel 12 repeats vertex 4"),
so a user can find it in the file or the model.
"""


class OrigamiError(Exception):
    """Base class of every error this package raises on purpose."""


class InvalidSurfaceError(OrigamiError, ValueError):
    """The vertices and panels do not form a valid polyhedral surface."""


class FileFormatError(OrigamiError, ValueError):
    """A file could not be read or written: malformed, missing data, wrong types.

    The message says what is wrong and where (file, key, index).
    """


class SolverError(OrigamiError, RuntimeError):
    """A solve or a drag step did not converge or cannot be satisfied."""


class OrigamiWarning(UserWarning):
    """Something suspicious that does not stop the computation (e.g. an unused vertex)."""


class FoldRangeError(InvalidSurfaceError):
    """A part cannot reach the fold angle asked of it (e.g. thick panels at ρ_max ≥ 180°).

    ``max_fold_degrees`` is the largest fold angle the part can reach, or None when
    unknown, so callers can fall back by type rather than by the message's text.
    ``problem`` is the message without its hint of what to change (the message itself when
    it has none), so that a front end can give its own hint in its own words instead.
    """

    def __init__(self, message, max_fold_degrees=None, *, problem=None):
        super().__init__(message)
        self.max_fold_degrees = max_fold_degrees
        self.problem = message if problem is None else problem


class _ReportName(type):
    """Metaclass whose classes print as "Origami" (see :class:`RecomputeError`)."""

    def __str__(cls):
        return "Origami"


class RecomputeError(OrigamiError, metaclass=_ReportName):
    """An expected problem found while FreeCAD recomputes an Origami object (a bad value typed
    into the property editor, a source that changed): ``Feature.execute`` raises it so that
    FreeCAD marks the object invalid. FreeCAD reports an exception out of ``execute`` as
    ``<type>: <message>``; this class prints as "Origami", so the report view reads
    ``Origami: <message>`` — the project's one-line format (``app/feature.py`` keeps the
    traceback out). ``cause`` is the original error."""

    def __init__(self, message, cause=None):
        super().__init__(message)
        self.cause = cause

class AnalysisGaveUp(SolverError):
    """The analysis stopped at a step because its time limit (``max_seconds``) ran out; the
    message names the step and what had been done (``.step``)."""

    def __init__(self, step, message):
        super().__init__(message)
        self.step = step


class DesignError(OrigamiError, ValueError):
    """Invalid design input: wrong variable vector size, unknown option, bad weights."""


class NotDevelopableError(InvalidSurfaceError):
    """The surface cannot be unfolded into the plane without stretching or a cut.

    ``finding`` is what was measured (the worst vertex and its angle defect, or the closure
    error) without the message's prefix and advice, so that a front end can quote it in its
    own sentence; the message itself when none was given."""

    def __init__(self, message, *, finding=None):
        super().__init__(message)
        self.finding = message if finding is None else finding


class ParameterError(OrigamiError, ValueError):
    """An option of a computation is out of its range or unknown (e.g. a negative tab
    width of a net); the message names the option and the value."""


class NoPanelsError(FileFormatError):
    """A mesh file holds no faces (e.g. an OBJ of lines only: a reciprocal figure, a graph),
    so it is not a surface; readers of line drawings catch this type."""


class FoldingSimulationError(SolverError):
    """The rigid folding simulation could not take a step from the given state (its
    corrector did not converge): the state may be flexible to first order only. The Fold
    state command catches this type to say what a designer can do."""


class OverlappingSolidsError(OrigamiError):
    """Two solids to be written (thick panels, e.g. folded flat onto each other) touch or
    overlap: a printer or CNC would fuse them. ``.pairs`` lists ``(i, j, distance)`` of the
    solids, the first pair named in the message."""

    def __init__(self, message, pairs=()):
        super().__init__(message)
        self.pairs = list(pairs)


class SheetFitError(OrigamiError):
    """A part of a kit (or one panel with its tabs) does not fit on the sheet: a larger sheet
    or a smaller scale fits it. The message says so in words; each front end names its own
    fields (the command line ``--sheet`` and ``--fit/--scale``, the kit dialog its Sheet and
    Scale); ``problem`` is the message without its hint, for them to add theirs."""

    def __init__(self, message, *, problem=None):
        super().__init__(message)
        self.problem = message if problem is None else problem


class FlatFitError(DesignError):
    """A flat state was given to a fit: it cannot bend onto a target face until it is
    folded. The message says so in words; each front end names its own way of folding it
    (the command line ``fold``, FreeCAD's pattern ``Fold`` property); ``problem`` is the
    message without its hint, for them to add theirs."""

    def __init__(self, message, *, problem=None):
        super().__init__(message)
        self.problem = message if problem is None else problem


class KitScaleError(OrigamiError):
    """A kit at a scale its material cannot make: a panel side shorter than the material's
    smallest buildable side (``fabrication.kit.materials.Material.min_side``: the uncut
    corner clearance at both ends plus one perforation cut or the minimum feature).
    ``problem`` is the message without its hint; ``factor`` how many times larger the scale
    must be (>= 1); ``min_scale`` the smallest scale that works (mm per model unit);
    ``min_sheet`` with a kit fitted to its sheet, about the smallest sheet (W, H) mm that
    works, else None."""

    def __init__(self, message, *, problem=None, factor=1.0, min_scale=None,
                 min_sheet=None):
        super().__init__(message)
        self.problem = message if problem is None else problem
        self.factor = float(factor)
        self.min_scale = min_scale
        self.min_sheet = min_sheet
