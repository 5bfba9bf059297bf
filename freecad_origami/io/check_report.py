"""What :func:`freecad_origami.io.check.check` reports: :class:`Problem`, :class:`CheckReport`, and
the vocabulary of the checks (codes that only warn, FOLD key names)."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..results import Result


#: Origami Simulator's importer merges vertices closer than this many SVG user units
OS_MERGE_UNITS = 3.0
#: keys of the FOLD 1.2 specification
FOLD_KEYS = frozenset({
    "file_spec", "file_creator", "file_author", "file_title", "file_description",
    "file_classes", "file_frames",
    "frame_author", "frame_title", "frame_description", "frame_classes", "frame_attributes",
    "frame_unit", "frame_parent", "frame_inherit",
    "vertices_coords", "vertices_vertices", "vertices_edges", "vertices_faces",
    "edges_vertices", "edges_faces", "edges_assignment", "edges_foldAngle", "edges_length",
    "edges_orders", "faces_vertices", "faces_edges", "faces_faces", "faces_orders",
    "faceOrders", "edgeOrders"})
_LETTERS = set("BMVFUCJ")
#: codes reported as warnings (legal, suspicious): do not fail the check
WARNING_CODES = frozenset({"keys-custom", "kawasaki", "maekawa", "spec-missing", "svg-faces"})


@dataclass
class Problem:
    """One problem: a short ``code``, the ``frame`` (FOLD frame index, None for the file),
    the element (``kind`` 'vertex', 'edge', 'face', 'key', 'file' and its ``index``) and a
    sentence ``message`` naming it. ``severity`` 'warning' marks what is legal but
    suspicious (a key without a namespace, a ±180° target at a vertex that cannot fold
    flat): reported, without failing the check."""
    code: str
    message: str
    frame: int = None
    kind: str = "file"
    index: object = None
    severity: str = "problem"

    def __str__(self):
        where = "" if self.frame is None else f"frame {self.frame}: "
        return f"{where}{self.message}"

    def to_dict(self):
        return {"code": self.code, "severity": self.severity, "frame": self.frame,
                "kind": self.kind, "index": self.index, "message": self.message}


@dataclass(kw_only=True)
class CheckReport(Result):
    """What :func:`check` found. ``ok`` (and the :class:`~freecad_origami.results.Result`'s
    ``success``) is True when ``problems`` is empty; ``warnings`` are the problems of severity
    'warning' (legal, suspicious); ``notes`` are facts about the file that are not problems
    (frame count, what was checked); ``message`` is the first line of :meth:`text`. The JSON
    (:meth:`to_dict`) is the ``check --json`` format, unchanged since before the Result
    base."""
    path: str
    format: str
    problems: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    frames: int = 1

    @property
    def ok(self):
        return not self.problems

    def _split(self):
        allp = self.problems + self.warnings
        self.problems = [p for p in allp if p.severity != "warning"]
        self.warnings = [p for p in allp if p.severity == "warning"]
        self.success = self.ok
        self.message = self._headline()
        return self

    def _headline(self):
        return (f"{self.path}: {self.format}, {self.frames} frame(s), "
                f"{len(self.problems)} problem(s), {len(self.warnings)} warning(s)")

    def codes(self):
        """{code: count} of the problems."""
        out = {}
        for p in self.problems:
            out[p.code] = out.get(p.code, 0) + 1
        return out

    def to_dict(self):
        return {"path": self.path, "format": self.format, "ok": self.ok,
                "frames": self.frames, "counts": self.codes(),
                "problems": [p.to_dict() for p in self.problems],
                "warnings": [p.to_dict() for p in self.warnings], "notes": list(self.notes)}

    def text(self, limit=20):
        """Human-readable lines: at most ``limit`` problems per code."""
        lines = [self._headline()]
        shown, total = {}, {}
        for p in self.problems + self.warnings:
            key = (p.severity, p.code)
            total[key] = total.get(key, 0) + 1
            if total[key] <= limit:
                tag = p.code if p.severity != "warning" else f"warning: {p.code}"
                lines.append(f"  [{tag}] {p}")
        for (sev, code), n in total.items():
            if n > limit:
                lines.append(f"  [{code}] … and {n - limit} more")
        return "\n".join(lines)


class _Sink:
    def __init__(self):
        self.problems = []

    def add(self, code, message, frame=None, kind="file", index=None):
        sev = "warning" if code in WARNING_CODES else "problem"
        self.problems.append(Problem(code, message, frame, kind, index, sev))
