"""Polygons with their edges moved: the offsets of board compensation.

:func:`move_edges` moves each edge of a counter-clockwise polygon outward by
its own amount (:mod:`cartonist.layout.board` moves a panel's edges to their
inside lines and out across its crease strips; :mod:`cartonist.layout.thick`
takes the strips back off), and :func:`clip_polygon` keeps the part of a
polygon on one side of a line. :func:`move_edges` works in plain floats: a polygon has a handful of
vertices, where numpy's per-call cost would dominate; the arithmetic is
numpy's, term for term, so the results are the same to the bit.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["clip_polygon", "dot3", "move_edges", "point_distance"]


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
    xy = pts.tolist()
    n = len(xy)
    # per edge: a point on the moved line (x, y), its direction (ux, uy), its shift,
    # its bulge and its original start (x0, y0)
    edges: list[tuple[float, float, float, float, float, float, float, float]] = []
    for k in range(n):
        x0, y0 = xy[k]
        x1, y1 = xy[(k + 1) % n]
        dx, dy = x1 - x0, y1 - y0
        ell = math.sqrt(dx * dx + dy * dy)
        ux, uy = dx / ell, dy / ell
        s = sh[k]  # outward is the right of a CCW edge: (uy, -ux)
        edges.append((x0 + s * uy, y0 + s * -ux, ux, uy, s, float(bulges[k]), x0, y0))
    for _ in range(n):
        corners = [_meet(edges[k - 1], edges[k], tol) for k in range(len(edges))]
        bad = None
        for k in range(len(edges)):
            start = corners[k][-1]
            end = corners[(k + 1) % len(edges)][0]
            e = edges[k]
            if (end[0] - start[0]) * e[2] + (end[1] - start[1]) * e[3] < -tol and e[5] == 0.0:
                bad = k
                break
        if bad is None or len(edges) <= 3:
            break
        del edges[bad]
    keep_p: list[tuple[float, float]] = []
    keep_b: list[float] = []
    for k in range(len(edges)):
        pair = corners[k]
        if len(pair) == 2:  # a step between collinear edges
            _keep(keep_p, keep_b, pair[0], 0.0, tol)
        _keep(keep_p, keep_b, pair[-1], edges[k][5], tol)
    while len(keep_p) > 1 and point_distance(keep_p[0], keep_p[-1]) <= tol:
        keep_p.pop()
        keep_b.pop()
    return np.array(keep_p), tuple(keep_b)


def _keep(keep_p: list, keep_b: list, q: tuple[float, float], b: float, tol: float) -> None:
    """Append vertex ``q`` (its edge's bulge ``b``), or, when it repeats the last
    one, give the last one's edge that bulge (the empty edge between is dropped)."""
    if keep_p and point_distance(keep_p[-1], q) <= tol:
        keep_b[-1] = b
        return
    keep_p.append(q)
    keep_b.append(b)


def dot3(a, b) -> float:
    """``a . b`` of two 3-vectors, as numpy's ``a @ b`` computes it (to the bit)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def point_distance(p, q) -> float:
    """``|p - q|`` of two 2D points, as ``np.linalg.norm`` computes it (to the bit)."""
    dx, dy = p[0] - q[0], p[1] - q[1]
    return math.sqrt(dx * dx + dy * dy)


def _meet(ea, eb, tol: float) -> list[tuple[float, float]]:
    """Where moved edge ``ea`` ends and ``eb`` starts: one point, or two for a step."""
    pax, pay, uax, uay, sa = ea[0], ea[1], ea[2], ea[3], ea[4]
    pbx, pby, ubx, uby, sb = eb[0], eb[1], eb[2], eb[3], eb[4]
    cross = uax * uby - uay * ubx
    if abs(cross) < 1e-9:
        # collinear: project eb's original start onto both moved lines
        qx, qy = eb[6], eb[7]
        sa_ = (qx - pax) * uax + (qy - pay) * uay
        sb_ = (qx - pbx) * ubx + (qy - pby) * uby
        qb = (pbx + sb_ * ubx, pby + sb_ * uby)
        return [qb] if abs(sa - sb) <= tol else [(pax + sa_ * uax, pay + sa_ * uay), qb]
    s = ((pbx - pax) * uby - (pby - pay) * ubx) / cross
    return [(pax + s * uax, pay + s * uay)]


def clip_polygon(q: np.ndarray, a: np.ndarray, b: float, tol: float) -> tuple[np.ndarray, list[float]]:
    """The part of straight polygon ``q`` where ``a . x + b <= 0``."""
    out: list[np.ndarray] = []
    n = len(q)
    val = q @ a + b
    for k in range(n):
        p0, p1 = q[k], q[(k + 1) % n]
        v0, v1 = val[k], val[(k + 1) % n]
        if v0 <= tol:
            out.append(p0)
        if (v0 < -tol < tol < v1) or (v1 < -tol < tol < v0):
            out.append(p0 + (p1 - p0) * (v0 / (v0 - v1)))
    pts = np.array(out, float).reshape(-1, q.shape[1])
    return pts, [0.0] * len(pts)
