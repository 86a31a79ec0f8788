"""Rule 5 of :mod:`cartonist.layout.board` at closure creases: a corner gusset's diagonal.

A closure crease joins two panels that fold onto each other without hanging
on each other, so each comes to the flat by its own crease chain.
:func:`close_closures` makes their shared edge one line again, and
:func:`relieve_closures` cuts both square across it at the corner where it
begins. Both work on a board layout in the making (``_Layout`` of
:mod:`cartonist.layout.board`): its closure creases' panel pairs
``closure_panels`` (the pattern's :attr:`~cartonist.layout.pattern.Pattern.closure_panels`),
zero-thickness polygons ``pts0``, flat translations ``trans``, edge shifts and,
for the relief, its flat polygons. Pure numpy.
"""

from __future__ import annotations

import math

import numpy as np

from cartonist.layout.offset import clip_polygon

__all__ = ["close_closures", "closure_edges", "relieve_closures"]


def closure_edges(lay, i: int, j: int) -> tuple[int, int]:
    """The closure edge that panels ``i`` and ``j`` of layout ``lay`` share: its index in each."""
    ki = next(k for k in range(len(lay.pts0[i])) if lay.other.get((i, k)) == j and (i, k) not in lay.crease_of)
    kj = next(k for k in range(len(lay.pts0[j])) if lay.other.get((j, k)) == i and (j, k) not in lay.crease_of)
    return ki, kj


def close_closures(lay) -> None:
    """Rule 5: the two panels of a closure crease (a gusset's diagonal) hang on
    different parents, so their flat translations differ. Each moves the edge
    they share out by half the gap left between them: the edge is then one line
    in the flat, and in the closed carton, where the two lie stacked with the
    same outward side at that edge, one line seen across the stack."""
    for i, j in lay.closure_panels:
        ki, kj = closure_edges(lay, i, j)
        (ax, ay), (bx, by) = lay.pts0[i][ki].tolist(), lay.pts0[i][(ki + 1) % len(lay.pts0[i])].tolist()
        ell = math.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))
        nx, ny = (by - ay) / ell, -(bx - ax) / ell  # out of panel i
        pi = lay.pts0[i][ki] + lay.trans[i]
        pj = lay.pts0[j][kj] + lay.trans[j]
        gap = float((pj[0] - pi[0]) * nx + (pj[1] - pi[1]) * ny) - lay.flat_shift[i][ki] - lay.flat_shift[j][kj]
        for p, k in ((i, ki), (j, kj)):
            lay.flat_shift[p][k] += gap / 2
            lay.inner_shift[p][k] += gap / 2


def relieve_closures(lay, min_knife: float) -> None:
    """Rule 5: both panels of a closure crease cut square across it
    ``min_knife`` (the shortest knife piece) beyond the nearer of their two ends at the corner where
    their creases begin (a gusset's V, where the walls, the fin and the bottom
    meet): a relief, so the die has no sliver there."""
    pat = lay.pattern
    for i, j in lay.closure_panels:
        if any(lay.flat_bulges[i]) or any(lay.flat_bulges[j]):
            continue
        ki, _ = closure_edges(lay, i, j)
        p = pat.panels[i]
        m = len(p.vertices)
        edge = (p.vertices[ki], p.vertices[(ki + 1) % m])
        if p.crease is None or not set(edge) & set(p.crease):
            continue
        d = lay.pts0[i][(ki + 1) % m] - lay.pts0[i][ki]
        d = d / np.linalg.norm(d)
        e = d if edge[0] in p.crease else -d  # along the crease, away from the corner it begins at
        nrm = np.array([d[1], -d[0]])
        origin = lay.pts0[i][ki] + lay.trans[i] + lay.flat_shift[i][ki] * nrm
        reach = []
        for c in (i, j):
            q = lay.flat_pts[c]
            on = np.abs((q - origin) @ nrm) <= 10 * lay.tol
            if not on.any():
                break
            reach.append(float(((q[on] - origin) @ e).min()))
        if len(reach) < 2:
            continue
        b = float(origin @ e) + max(reach) + min_knife
        for c in (i, j):
            q = lay.flat_pts[c]
            if float((q @ -e).max() + b) > 10 * lay.tol:
                lay.flat_pts[c], lay.flat_bulges[c] = clip_polygon(q, -e, b, lay.tol)
