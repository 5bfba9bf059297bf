"""The command line's words: texts of :mod:`freecad_origami.cli` that translate the library's
(Python API) names into the command's options, and its quiet end on a closed pipe."""
from __future__ import annotations

import json
import re
import sys

from .errors import OrigamiError
from .results import jsonable


def _dump(obj):
    print(json.dumps(jsonable(obj)))


def modes_note(rep):
    """Beside ``first_order_modes`` when it is not the raw count: which count is which."""
    raw = rep.get("first_order_modes_raw")
    if not raw or raw == rep.get("first_order_modes"):
        return ""
    return (f" (of the {raw} raw first-order modes of the hinge model: the dimension of the "
            f"largest second-order branch, Eq. 9 at the flat vertices)")


def fold_hint(args):
    """What to try when a drawing does not fold as drawn: a drawing's few digits leave its
    vertices nearly (not exactly) flat-foldable, which ``--snap`` repairs; ``design --from``
    makes a first-order flexible form of it."""
    if args.snap:
        return f"; `design --from {args.file} --snap --out F.fold` makes a flexible form of it"
    return (f"; try `fold {args.file} --snap …` (makes nearly flat-foldable vertices exact) "
            f"or `design --from {args.file} --out F.fold`")


#: the command line's way to make a drawing exact, by the analysis's ``exact_by`` (the
#: continuation evidence names the problem, not a command)
EXACT_BY = {"snap": "`analyze {0} --snap` or `design --from {0} --out F.fold` make such a "
                    "drawing exact",
            "design": "`design --from {0} --out F.fold` does that"}


def exact_hint(rep, file):
    """The analysis report ``rep`` (a dict) of ``file`` with the command line's way to make
    the drawing exact added to its reason, when the evidence names one."""
    how = EXACT_BY.get((rep.get("continuation") or {}).get("exact_by"))
    if how and rep.get("reason"):
        rep["reason"] = f"{rep['reason']}; {how.format(file)}"
    return rep


def cli_words(text):
    """A folding text in the command line's words (``--to 150``, not ``to_degrees=+150°``);
    the Python API keeps its own names."""
    if not text:
        return text
    text = re.sub(r"to_degrees=([+-]?[0-9.eE+-]+)°", lambda m: f"--to {float(m.group(1)):g}",
                  text)
    return text.replace("(mirror=True folds the mirror image)",
                        "(the command line follows the file's M/V assignment; the mirror "
                        "image needs the Python API: simulate_folding(..., mirror=True))")


def refuse_null_fold(surface, args):
    """``fold --to A`` where the start already is at A (a flat sheet with ``--to 0``): every
    frame would be the start."""
    import numpy as np
    from .tolerances import FOLD_CLI_SAME_ANGLE_DEG
    if args.to is None:
        return
    rho = np.degrees(surface.fold_angles[surface.foldlines])
    if rho.size and np.all(np.abs(rho - args.to) <= FOLD_CLI_SAME_ANGLE_DEG):
        raise OrigamiError(f"fold: {args.file} already is at --to {args.to:g}° (every fold "
                           f"angle is {args.to:g}° at the start): nothing to fold; give a "
                           f"target angle away from the start, e.g. --to 150")


#: exit status when the reader of stdout went away (``… | head -1``): 128 + SIGPIPE, as the
#: shell reports a Unix tool killed by the signal
EXIT_BROKEN_PIPE = 141


def broken_pipe():
    """The reader of stdout closed the pipe: stop quietly, as Unix tools do. Python's recipe
    (the ``signal`` module's documentation): point stdout at devnull, so that the flush at
    exit does not raise again."""
    import os
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):   # stdout is not a file (a test's capture)
        pass
    return EXIT_BROKEN_PIPE
