"""Render the SVG files of a laser kit (``io.kit.write_kit``) to PNG with matplotlib.

    python tools/render_kit_svg.py out/kit/sheet-1-front.svg docs/images/kit_front.png

Reads exactly what the kit writer emits — ``<path d="M … Z">`` (cut outlines), ``<path d="M …
M …">`` (engraved label strokes), ``<line>``, ``<circle>``, ``<text>`` in groups carrying the stroke/fill colour, under one ``scale()`` group — so the
picture shows the file's own coordinates, not a recomputation. (ImageMagick here has no SVG
renderer.)
"""
import argparse
import re
import sys
import xml.etree.ElementTree as ET

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

NS = "{http://www.w3.org/2000/svg}"


def _scale(el):
    m = re.search(r"scale\(([-\d.eE+]+)\)", el.get("transform", ""))
    return float(m.group(1)) if m else 1.0


def _translate(el):
    m = re.search(r"translate\(([-\d.eE+]+)[ ,]+([-\d.eE+]+)\)", el.get("transform", ""))
    return (float(m.group(1)), float(m.group(2))) if m else (0.0, 0.0)


def render(svg, png, dpi=150):
    root = ET.parse(svg).getroot()
    vb = [float(v) for v in root.get("viewBox").split()]
    w_mm = float(root.get("width").rstrip("m"))
    h_mm = float(root.get("height").rstrip("m"))
    k = vb[2] / w_mm
    fig = plt.figure(figsize=(w_mm / 25.4, h_mm / 25.4), dpi=dpi)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.set_xlim(0, w_mm)
    ax.set_ylim(h_mm, 0)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.add_patch(plt.Rectangle((0, 0), w_mm, h_mm, color="#f3ead8", zorder=0))

    def walk(el, s, style, o=(0.0, 0.0)):
        tx, ty = _translate(el)
        o = (o[0] + tx * s / k, o[1] + ty * s / k)
        s = s * _scale(el)
        style = dict(style)
        for key in ("stroke", "fill"):
            if el.get(key):
                style[key] = el.get(key)
        tag = el.tag.replace(NS, "")
        colour = style.get("stroke") if style.get("stroke", "none") != "none" else \
            style.get("fill", "#000000")
        u = s / k

        def X(v):
            return float(v) * u + o[0]

        def Y(v):
            return float(v) * u + o[1]
        if tag == "path":
            # subpaths: "M … Z" closed (cut outlines), "M … M …" open (engraved strokes)
            for sub in el.get("d").split("M")[1:]:
                pts = [(X(p.split(",")[0]), Y(p.split(",")[1]))
                       for p in re.findall(r"[-\d.eE+]+,[-\d.eE+]+", sub)]
                closed = "Z" in sub
                xs, ys = zip(*(pts + pts[:1] if closed else pts))
                if closed and style.get("fill", "none") not in ("none", ""):
                    ax.fill(xs, ys, color=style["fill"], lw=0)
                if style.get("stroke", "none") != "none":
                    ax.plot(xs, ys, color=colour, lw=0.6 if closed else 0.3)
        elif tag == "line":
            ax.plot([X(el.get("x1")), X(el.get("x2"))], [Y(el.get("y1")), Y(el.get("y2"))],
                    color=colour, lw=0.6)
        elif tag == "circle":
            ax.add_patch(plt.Circle((X(el.get("cx")), Y(el.get("cy"))),
                                    float(el.get("r")) * u, fill=False, color=colour, lw=0.6))
        elif tag == "rect":
            ax.add_patch(plt.Rectangle((X(el.get("x", 0)), Y(el.get("y", 0))),
                                       float(el.get("width")) * u, float(el.get("height")) * u,
                                       color=style.get("fill", "#ffffff"), lw=0))
        elif tag == "text":
            rot = re.search(r"rotate\(([-\d.eE+]+)", el.get("transform", ""))
            size_mm = float(el.get("font-size")) * u
            anchor = style.get("text-anchor", el.get("text-anchor", "start"))
            ax.text(X(el.get("x")), Y(el.get("y")), el.text or "",
                    rotation=-float(rot.group(1)) if rot else 0.0, rotation_mode="anchor",
                    fontsize=size_mm / 25.4 * 72, color=style.get("fill", "#000000"),
                    ha="center" if anchor == "middle" else "left",
                    va="center" if style.get("dominant-baseline") == "central" else "baseline",
                    family="monospace" if anchor == "middle" else "sans-serif")
        for key in ("text-anchor", "dominant-baseline"):
            if el.get(key):
                style[key] = el.get(key)
        for child in el:
            walk(child, s, style, o)

    walk(root, 1.0, {})
    fig.savefig(png, dpi=dpi)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="Render an SVG sheet or overview of a laser kit (export --kit) to PNG.")
    ap.add_argument("svg", help="the kit's SVG file (sheet-N-front.svg, overview.svg, …)")
    ap.add_argument("png", help="the picture to write (.png)")
    ap.add_argument("dpi", nargs="?", type=int, default=150,
                    help="resolution in dots per inch (default 150)")
    args = ap.parse_args(argv)
    try:
        render(args.svg, args.png, dpi=args.dpi)
    except (OSError, ET.ParseError, AttributeError, ValueError) as exc:
        print(f"error: {args.svg}: cannot render ({exc})", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
