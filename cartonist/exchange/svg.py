"""SVG dieline: 1 user unit = 1 mm, cut lines solid red, creases dashed blue.

Each line kind is an Inkscape layer (a ``<g>`` with ``inkscape:groupmode``),
so Inkscape and LightBurn show CUT and CREASE as separate layers. The flat
pattern is drawn as seen from the printed side, y up.
"""

from __future__ import annotations

import math
from xml.sax.saxutils import escape

from ..pattern import Pattern
from .lines import Path2D, crease_paths, cut_paths, label_positions

MARGIN = 5.0


def _fmt(x: float) -> str:
    s = f"{x:.4f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def _path_d(path: Path2D, height: float) -> str:
    def pt(p):
        return f"{_fmt(p[0] + MARGIN)},{_fmt(height - p[1] - MARGIN)}"

    pts = path.points
    parts = [f"M{pt(pts[0])}"]
    n = len(pts)
    segs = n if path.closed else n - 1
    for i in range(segs):
        a, b = pts[i], pts[(i + 1) % n]
        bulge = path.bulges[i]
        if bulge:
            chord = math.dist(a, b)
            theta = 4 * math.atan(abs(bulge))
            r = chord / (2 * math.sin(theta / 2))
            large = 1 if theta > math.pi else 0
            # y is flipped in SVG, so a counter-clockwise arc becomes clockwise.
            sweep = 0 if bulge > 0 else 1
            parts.append(f"A{_fmt(r)},{_fmt(r)} 0 {large} {sweep} {pt(b)}")
        elif i == segs - 1 and path.closed:
            break
        else:
            parts.append(f"L{pt(b)}")
    if path.closed:
        parts.append("Z")
    return " ".join(parts)


def svg_text(pattern: Pattern, labels: bool = True) -> str:
    """The SVG document as a string."""
    x0, y0, x1, y1 = pattern.bounds
    w = x1 + 2 * MARGIN
    h = y1 + 2 * MARGIN
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" '
        f'width="{_fmt(w)}mm" height="{_fmt(h)}mm" viewBox="0 0 {_fmt(w)} {_fmt(h)}">',
        f"<title>Cartonist dieline {escape(str(pattern.dims))} mm, net {pattern.design.net}</title>",
        '<g id="CUT" inkscape:groupmode="layer" inkscape:label="CUT" fill="none" stroke="#ff0000" stroke-width="0.1">',
    ]
    for p in cut_paths(pattern):
        out.append(f'<path d="{_path_d(p, h)}"/>')
    out.append("</g>")
    out.append('<g id="CREASE" inkscape:groupmode="layer" inkscape:label="CREASE" fill="none" stroke="#0000ff" '
               'stroke-width="0.1" stroke-dasharray="2,1">')
    for p in crease_paths(pattern):
        out.append(f'<path d="{_path_d(p, h)}"/>')
    out.append("</g>")
    if labels:
        size = max(2.0, min(8.0, pattern.dims.largest / 25))
        out.append(f'<g id="LABELS" inkscape:groupmode="layer" inkscape:label="LABELS" fill="#808080" '
                   f'font-family="sans-serif" font-size="{_fmt(size)}" text-anchor="middle">')
        for text, cx, cy in label_positions(pattern):
            out.append(f'<text x="{_fmt(cx + MARGIN)}" y="{_fmt(h - cy - MARGIN)}">{escape(text)}</text>')
        out.append("</g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"


def svg_bytes(pattern: Pattern, labels: bool = True) -> bytes:
    """The SVG dieline, UTF-8 encoded."""
    return svg_text(pattern, labels).encode("utf-8")
