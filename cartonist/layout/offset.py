"""Polygons with their edges moved: the offsets of board compensation.

:func:`move_edges` moves each edge of a counter-clockwise polygon outward by
its own amount (:mod:`cartonist.layout.board` moves a panel's edges to their
inside lines and out across its crease strips; :mod:`cartonist.layout.thick`
takes the strips back off), and :func:`clip_polygon` keeps the part of a
polygon on one side of a line. :func:`moved_edges` is :func:`move_edges` in
plain floats (a polygon has a handful of vertices, where numpy's per-call cost
would dominate), :func:`moved_polygons` does it for many polygons at once in
numpy, elementwise; either way the arithmetic is the same, term for term, so
the results are the same to the bit. :func:`exceeds` tells in plain floats
which side of a line a polygon reaches, where that is clear.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["clip_polygon", "clipped_points", "dot3", "exceeds", "move_edges", "moved_edges", "moved_polygons",
           "point_distance"]


def move_edges(points: np.ndarray, bulges, shifts, tol: float) -> tuple[np.ndarray, tuple[float, ...]]:
    """A counter-clockwise polygon with edge ``k`` moved outward by ``shifts[k]``.

    Each vertex is where its two moved edges meet; where two collinear edges
    move by different amounts a square step joins them (two vertices). An edge
    that its neighbours' moves overrun (it would turn back) is dropped and
    its neighbours meet instead. Arcs move with their chords.
    """
    pts = np.asarray(points, float)
    sh = [float(x) for x in shifts]
    if not any(sh):
        return pts.copy(), tuple(bulges)
    keep_p, keep_b = moved_edges(pts.tolist(), bulges, sh, tol)
    return np.array(keep_p), tuple(keep_b)


def moved_edges(xy: list, bulges, shifts: list[float], tol: float) -> tuple[list, list]:
    """:func:`move_edges` in plain floats: the polygon's points as ``[x, y]`` (or
    ``(x, y)``) pairs, its shifts as floats; the moved polygon's points as
    ``(x, y)`` and its bulges (the points and bulges as given when no edge moves)."""
    if not any(shifts):
        return [tuple(p) for p in xy], list(bulges)
    n = len(xy)
    # per edge: a point on the moved line (x, y), its direction (ux, uy), its shift,
    # its bulge and its original start (x0, y0)
    edges: list[tuple[float, float, float, float, float, float, float, float]] = []
    for k in range(n):
        x0, y0 = xy[k]
        x1, y1 = xy[k + 1] if k + 1 < n else xy[0]
        dx, dy = x1 - x0, y1 - y0
        ell = math.sqrt(dx * dx + dy * dy)
        ux, uy = dx / ell, dy / ell
        s = shifts[k]  # outward is the right of a CCW edge: (uy, -ux)
        edges.append((x0 + s * uy, y0 + s * -ux, ux, uy, s, float(bulges[k]), x0, y0))
    corners: list[tuple[tuple[float, float], ...]] = []
    for _ in range(n):
        corners = _corners(edges, tol)
        bad = None
        m = len(edges)
        for k in range(m):
            sx, sy = corners[k][-1]
            ex, ey = corners[k + 1 if k + 1 < m else 0][0]
            e = edges[k]
            if (ex - sx) * e[2] + (ey - sy) * e[3] < -tol and e[5] == 0.0:
                bad = k
                break
        if bad is None or m <= 3:
            break
        del edges[bad]
    keep_p: list[tuple[float, float]] = []
    keep_b: list[float] = []
    for pair, e in zip(corners, edges):
        # a step between collinear edges has two vertices; a vertex repeating the last
        # one gives the last one's edge its bulge (the empty edge between is dropped)
        for q, b in zip(pair, (0.0, e[5]) if len(pair) == 2 else (e[5],)):
            if keep_p and point_distance(keep_p[-1], q) <= tol:
                keep_b[-1] = b
            else:
                keep_p.append(q)
                keep_b.append(b)
    while len(keep_p) > 1 and point_distance(keep_p[0], keep_p[-1]) <= tol:
        keep_p.pop()
        keep_b.pop()
    return keep_p, keep_b


def moved_polygons(xy: np.ndarray, sizes: list[int], bulges: list, shifts: list,
                   tol: float) -> list[tuple[list, list]]:
    """:func:`moved_edges` of each polygon, ``xy`` holding their points one polygon
    after another (``sizes[j]`` of polygon ``j``, with ``bulges[j]`` and ``shifts[j]``).
    The plain case is done all at once in numpy, elementwise and so to the bit: every
    vertex where its two moved edges meet, collinear edges moving alike. A polygon
    whose moves take more (a step between collinear edges, an edge overrun, vertices
    that merge, or no edge moving) is left to :func:`moved_edges`."""
    n = sum(sizes)
    xy = np.asarray(xy, float).reshape(n, 2)
    sh = np.array([x for s in shifts for x in s], float)
    bl = np.array([float(b) for bs in bulges for b in bs], float)
    nxt = np.arange(1, n + 1)
    prv = np.arange(-1, n - 1)
    start = 0
    for m in sizes:
        if m:
            nxt[start + m - 1], prv[start] = start, start + m - 1
        start += m
    x0, y0 = xy[:, 0], xy[:, 1]
    dx, dy = x0[nxt] - x0, y0[nxt] - y0
    with np.errstate(divide="ignore", invalid="ignore"):
        ell = np.sqrt(dx * dx + dy * dy)
        ux, uy = dx / ell, dy / ell
        px, py = x0 + sh * uy, y0 + sh * -ux  # each edge's moved line: a point, the direction (ux, uy)
        # each vertex: where the edge before it (a) meets its edge
        apx, apy, aux, auy = px[prv], py[prv], ux[prv], uy[prv]
        cross = aux * uy - auy * ux
        s = ((px - apx) * uy - (py - apy) * ux) / cross
        along = (x0 - px) * ux + (y0 - py) * uy  # collinear: the vertex projected onto the moved line
        collinear = np.abs(cross) < 1e-9
        cx = np.where(collinear, px + along * ux, apx + s * aux)
        cy = np.where(collinear, py + along * uy, apy + s * auy)
        ncx, ncy = cx[nxt], cy[nxt]
        overrun = ((ncx - cx) * ux + (ncy - cy) * uy < -tol) & (bl == 0.0)
        ex, ey = cx - ncx, cy - ncy
        merge = np.sqrt(ex * ex + ey * ey) <= tol
    odd = ((collinear & (np.abs(sh[prv] - sh) > tol)) | overrun | merge | ~(ell > 0.0)).tolist()
    xs, ys, bs = cx.tolist(), cy.tolist(), bl.tolist()
    pts: list | None = None
    out = []
    start = 0
    for j, m in enumerate(sizes):
        stop = start + m
        if m < 3 or any(odd[start:stop]) or not any(shifts[j]):
            pts = xy.tolist() if pts is None else pts
            out.append(moved_edges(pts[start:stop], bulges[j], shifts[j], tol))
        else:
            out.append((list(zip(xs[start:stop], ys[start:stop])), bs[start:stop]))
        start = stop
    return out


def _corners(edges, tol: float) -> list[tuple[tuple[float, float], ...]]:
    """Per moved edge of :func:`moved_edges`, where it starts: where the one before it
    ends and it starts, one point, or two for a step between collinear edges."""
    out: list[tuple[tuple[float, float], ...]] = []
    pax, pay, uax, uay, sa = edges[-1][:5]
    for eb in edges:
        pbx, pby, ubx, uby, sb = eb[0], eb[1], eb[2], eb[3], eb[4]
        cross = uax * uby - uay * ubx
        if abs(cross) < 1e-9:
            # collinear: project eb's original start onto both moved lines
            qx, qy = eb[6], eb[7]
            sa_ = (qx - pax) * uax + (qy - pay) * uay
            sb_ = (qx - pbx) * ubx + (qy - pby) * uby
            qb = (pbx + sb_ * ubx, pby + sb_ * uby)
            out.append((qb,) if abs(sa - sb) <= tol else ((pax + sa_ * uax, pay + sa_ * uay), qb))
        else:
            s = ((pbx - pax) * uby - (pby - pay) * ubx) / cross
            out.append(((pax + s * uax, pay + s * uay),))
        pax, pay, uax, uay, sa = pbx, pby, ubx, uby, sb
    return out


def dot3(a, b) -> float:
    """``a . b`` of two 3-vectors, as numpy's ``a @ b`` computes it (to the bit)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def point_distance(p, q) -> float:
    """``|p - q|`` of two 2D points, as ``np.linalg.norm`` computes it (to the bit)."""
    dx, dy = p[0] - q[0], p[1] - q[1]
    return math.sqrt(dx * dx + dy * dy)


def clip_polygon(q: np.ndarray, a: np.ndarray, b: float, tol: float) -> tuple[np.ndarray, list[float]]:
    """The part of straight 2D polygon ``q`` where ``a . x + b <= 0``."""
    res = np.array(clipped_points(q, np.asarray(q, float).tolist(), a, b, tol), float).reshape(-1, 2)
    return res, [0.0] * len(res)


def clipped_points(q: np.ndarray, pts: list, a: np.ndarray, b: float, tol: float) -> list:
    """:func:`clip_polygon`'s points as pairs of floats, ``pts`` being ``q``'s (the
    side of the line each point is on is numpy's ``q @ a + b``)."""
    val = (q @ a + b).tolist()
    n = len(pts)
    out: list = []
    for k in range(n):
        v0, v1 = val[k], val[(k + 1) % n]
        if v0 <= tol:
            out.append(pts[k])
        if (v0 < -tol < tol < v1) or (v1 < -tol < tol < v0):
            (x0, y0), (x1, y1) = pts[k], pts[(k + 1) % n]
            r = v0 / (v0 - v1)  # numpy's p0 + (p1 - p0) * r, coordinate by coordinate
            out.append((x0 + (x1 - x0) * r, y0 + (y1 - y0) * r))
    return out


def exceeds(xy: list, a: tuple[float, float], b: float, limit: float, size: float | None = None) -> bool | None:
    """Does ``a . x + b`` exceed ``limit`` at a point of ``xy`` (pairs of floats)?

    The answer numpy's ``(q @ a + b).max() > limit`` gives (its matrix product
    may round differently), decided where the plain floats here are clear of
    ``limit`` by far more than the two roundings can differ, ``a`` too when it
    is a plain-float ``m.T @ n`` (of a rotation ``m`` and a unit ``n``); None
    where they are not. ``size`` is the largest ``|x| + |y|`` of the points
    (found when not given)."""
    a0, a1 = a
    if size is None:
        size = max([abs(x) + abs(y) for x, y in xy], default=0.0)
    hi = max([x * a0 + y * a1 for x, y in xy], default=-math.inf) + b
    margin = 1e-12 * (size * (1.0 + abs(a0) + abs(a1)) + abs(b))
    if hi > limit + margin:
        return True
    if hi <= limit - margin:
        return False
    return None
