"""Flat self-overlap test: bounding-box pruning, then OCC booleans decide."""

from __future__ import annotations

import math

from cartonist.layout.faceclip import flat_vertices
from cartonist.layout.pattern import Pattern
from cartonist.model.outline import arc_of


def candidate_pairs(pattern: Pattern) -> list[tuple[int, int]]:
    """Panel pairs whose flat bounding boxes overlap with positive area.

    The boxes are those of the outlines with each arc sampled at 4 chords
    (:meth:`Pattern.panel_outline`). In plain floats: a straight panel's box
    is its corners'; an arc's samples lie within the box of the arc itself, so
    a panel with arcs has a box between its corners' and that (with a margin
    for rounding), and only a pair those bounds leave open is measured on the
    sampled outlines themselves. Min, max and the one subtraction per axis are
    exact in floats, so the answer is the same as numpy's on sampled outlines.
    """
    tol = pattern.tol
    n = len(pattern.panels)
    if not n:
        return []
    verts = flat_vertices(pattern)
    inner, outer = [], []  # per panel: box of its corners, and a box holding its samples too
    for p in pattern.panels:
        pts = [verts[v] for v in p.vertices]
        xs, ys = [q[0] for q in pts], [q[1] for q in pts]
        box = (min(xs), min(ys), max(xs), max(ys))
        inner.append(box)
        outer.append(_with_arcs(box, pts, p.bulges) if any(p.bulges) else box)
    order = sorted(range(n), key=lambda i: outer[i][0])
    exact: dict[int, tuple[float, float, float, float]] = {}
    out = []
    for a, i in enumerate(order):
        _, lo_y, hi_x, hi_y = outer[i]
        for j in order[a + 1:]:
            bj = outer[j]
            if hi_x - bj[0] <= tol:  # this and every later box start too far right
                break
            if min(hi_y, bj[3]) - max(lo_y, bj[1]) > tol and min(hi_x, bj[2]) - bj[0] > tol and (
                    _hit(inner[i], inner[j], tol) or _hit(_sampled_box(pattern, i, outer, inner, exact),
                                                          _sampled_box(pattern, j, outer, inner, exact), tol)):
                out.append((i, j) if i < j else (j, i))
    out.sort()
    return out


def _hit(a, b, tol: float) -> bool:
    """Do boxes ``a`` and ``b`` overlap by more than ``tol`` both ways (as numpy would say)?"""
    return min(a[2], b[2]) - max(a[0], b[0]) > tol and min(a[3], b[3]) - max(a[1], b[1]) > tol


def _sampled_box(pattern: Pattern, i: int, outer, inner, exact) -> tuple[float, float, float, float]:
    """Panel ``i``'s box of its sampled outline (the corners' when it is straight)."""
    if outer[i] is inner[i]:
        return inner[i]
    if i not in exact:
        pts = pattern.panel_outline(i, 4)
        lo, hi = pts.min(axis=0).tolist(), pts.max(axis=0).tolist()
        exact[i] = (lo[0], lo[1], hi[0], hi[1])
    return exact[i]


def _with_arcs(box, pts, bulges) -> tuple[float, float, float, float]:
    """``box`` (of the corners ``pts``) grown to hold every arc edge, with a
    margin far above the rounding of its sampled points."""
    x0, y0, x1, y1 = box
    n = len(pts)
    for k, bulge in enumerate(bulges):
        if not bulge:
            continue
        a, b = pts[k], pts[(k + 1) % n]
        if a == b:  # no chord to bulge
            continue
        ox, oy, r, a0, theta = arc_of(a, b, bulge)
        pad = 1e-9 * (abs(ox) + abs(oy) + r + 1.0)
        ends = [a, b]
        for q in range(4):  # the circle's extreme points that the arc sweeps (or nearly)
            turn = (q * math.pi / 2 - a0) * math.copysign(1.0, theta) % (2 * math.pi)
            if turn <= abs(theta) + 1e-6 or turn >= 2 * math.pi - 1e-6:
                ends.append((ox + r * math.cos(q * math.pi / 2), oy + r * math.sin(q * math.pi / 2)))
        x0, y0 = min(x0, *(e[0] - pad for e in ends)), min(y0, *(e[1] - pad for e in ends))
        x1, y1 = max(x1, *(e[0] + pad for e in ends)), max(y1, *(e[1] + pad for e in ends))
    return (x0, y0, x1, y1)


def flat_overlaps(pattern: Pattern) -> list[tuple[int, int, float]]:
    """Pairs of flat panels that overlap with positive area, per OCC.

    Every pair whose bounding boxes overlap is intersected with an OCC
    ``BRepAlgoAPI_Common``; an intersection larger than ``tol**2`` (tol being
    1e-6 of the largest box dimension) is an overlap.
    """
    candidates = candidate_pairs(pattern)
    if not candidates:  # the usual case: no two flat panels' boxes overlap
        return []
    from cartonist.kernel.occ import overlapping_pairs

    outlines = [(pattern.panel_points(i), pattern.panels[i].bulges) for i in range(len(pattern.panels))]
    min_area = max(pattern.tol ** 2, 1e-9 * pattern.dims.largest ** 2)
    return overlapping_pairs(outlines, candidates, min_area)
