"""Command line: ``python -m freecad_origami <command> …`` (also the ``freecad-origami`` script).

Commands
--------
info FILE [--json] [--frame K]   topology of a FOLD, OBJ or SVG file
convert IN OUT [--frame K]       FOLD/OBJ/SVG in, FOLD/OBJ out
demo [--out DIR]                 the main job: every built-in example and shared data file

Every error the package raises on purpose (:class:`~freecad_origami.errors.OrigamiError`) is
printed as one line ``error: …`` and gives exit status 2; nothing is left half-written.
"""
from __future__ import annotations

import argparse
import json
import sys
import warnings

from .errors import OrigamiError


def _cmd_info(args):
    from . import io
    surface = io.read(args.file, frame=args.frame)
    info = surface.topology_summary()
    info["file"] = args.file
    if args.json:
        print(json.dumps(info))
    else:
        for k, v in info.items():
            print(f"{k:>22}: {v}")
    return 0


def _cmd_convert(args):
    from . import io
    surface = io.read(args.input, frame=args.frame)
    io.write(surface, args.output)
    print(f"wrote {args.output} ({surface.n_vertices} vertices, {surface.n_panels} panels)")
    return 0


def _cmd_demo(args):
    from .demo import run_demo
    return run_demo(args.out, shared=args.shared)


def build_parser():
    p = argparse.ArgumentParser(
        prog="freecad-origami",
        description="Design flexible origami with reciprocal figures (Tachi's method).")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("info", help="print the topology of a surface file")
    s.add_argument("file")
    s.add_argument("--json", action="store_true", help="one JSON object on stdout")
    s.add_argument("--frame", type=int, default=None, help="FOLD frame index (0 = top level)")
    s.set_defaults(func=_cmd_info)

    s = sub.add_parser("convert", help="convert between FOLD, OBJ and SVG (SVG read only)")
    s.add_argument("input")
    s.add_argument("output")
    s.add_argument("--frame", type=int, default=None)
    s.set_defaults(func=_cmd_convert)

    s = sub.add_parser("demo", help="run the demo pipeline on the built-in examples")
    s.add_argument("--out", default="out/demo", help="output folder (created)")
    s.add_argument("--shared", default=None,
                   help="the shared data folder (default: $ORIGAMI_SHARED or ../shared)")
    s.set_defaults(func=_cmd_demo)
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            return args.func(args)
    except OrigamiError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
