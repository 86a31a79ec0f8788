"""Line kinds of a dieline and the pattern's drawable geometry, format-neutral."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..pattern import Pattern


@dataclass(frozen=True)
class Path2D:
    """A polyline with bulges (``bulges[i]`` on segment i -> i+1)."""

    points: tuple[tuple[float, float], ...]
    bulges: tuple[float, ...]
    closed: bool


def cut_paths(pattern: Pattern) -> list[Path2D]:
    """Cut lines: the closed outer outline(s), then slits as open paths."""
    v = pattern.vertices
    out = []
    for loop in pattern.cut_loops:
        pts = tuple((float(v[a][0]), float(v[a][1])) for a, _, _ in loop)
        out.append(Path2D(pts, tuple(b for _, _, b in loop), True))
    for a, b in pattern.slits:
        out.append(Path2D(((float(v[a][0]), float(v[a][1])), (float(v[b][0]), float(v[b][1]))), (0.0,), False))
    return out


def crease_paths(pattern: Pattern) -> list[Path2D]:
    """Crease lines as two-point paths, in a stable order."""
    v = pattern.vertices
    segs = []
    for a, b, kind, *_ in pattern.edges:
        if kind == "M":
            p, q = (float(v[a][0]), float(v[a][1])), (float(v[b][0]), float(v[b][1]))
            segs.append(tuple(sorted((p, q))))
    segs.sort()
    return [Path2D(s, (0.0,), False) for s in segs]


def label_positions(pattern: Pattern) -> list[tuple[str, float, float]]:
    """One label per panel (its role), at the panel's area centroid."""
    out = []
    for i, p in enumerate(pattern.panels):
        pts = pattern.panel_outline(i, 4)
        q = np.roll(pts, -1, axis=0)
        cross = pts[:, 0] * q[:, 1] - q[:, 0] * pts[:, 1]
        a = cross.sum() / 2
        cx = ((pts[:, 0] + q[:, 0]) * cross).sum() / (6 * a)
        cy = ((pts[:, 1] + q[:, 1]) * cross).sum() / (6 * a)
        out.append((p.role.replace("_", " "), float(cx), float(cy)))
    return out
