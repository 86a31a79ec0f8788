"""Flat self-overlap test: bounding-box pruning, then OCC booleans decide."""

from __future__ import annotations

import numpy as np

from cartonist.layout.pattern import Pattern


def candidate_pairs(pattern: Pattern) -> list[tuple[int, int]]:
    """Panel pairs whose flat bounding boxes overlap with positive area."""
    tol = pattern.tol
    n = len(pattern.panels)
    if not n:
        return []
    outlines = [pattern.panel_outline(i, 4) for i in range(n)]
    starts = np.cumsum([0] + [len(o) for o in outlines[:-1]])
    pts = np.vstack(outlines)
    (lo_x, lo_y), (hi_x, hi_y) = np.minimum.reduceat(pts, starts).T, np.maximum.reduceat(pts, starts).T
    ox = np.minimum(hi_x[:, None], hi_x[None, :]) - np.maximum(lo_x[:, None], lo_x[None, :])
    oy = np.minimum(hi_y[:, None], hi_y[None, :]) - np.maximum(lo_y[:, None], lo_y[None, :])
    hit = (ox > tol) & (oy > tol)
    ii, jj = np.nonzero(np.triu(hit, 1))
    return list(zip(ii.tolist(), jj.tolist()))


def flat_overlaps(pattern: Pattern) -> list[tuple[int, int, float]]:
    """Pairs of flat panels that overlap with positive area, per OCC.

    Every pair whose bounding boxes overlap is intersected with an OCC
    ``BRepAlgoAPI_Common``; an intersection larger than ``tol**2`` (tol being
    1e-6 of the largest box dimension) is an overlap.
    """
    from cartonist.kernel.occ import overlapping_pairs

    candidates = candidate_pairs(pattern)
    if not candidates:  # the usual case: no two flat panels' boxes overlap
        return []
    outlines = [(pattern.panel_points(i), pattern.panels[i].bulges) for i in range(len(pattern.panels))]
    min_area = max(pattern.tol ** 2, 1e-9 * pattern.dims.largest ** 2)
    return overlapping_pairs(outlines, candidates, min_area)
