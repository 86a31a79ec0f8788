"""Welding a board layout's panel polygons into one vertex set.

The board compensation (:mod:`cartonist.layout.board`) moves each panel's
polygon by itself; :func:`weld` merges the vertices that land on one point and
splits every edge where another panel's vertex lies on it, and
:func:`split_tees` does the splitting again after the die cleanup has moved
corners. Pure numpy.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["on_line", "on_unit_line", "split_tees", "unit_line", "weld"]


def weld(flat_pts, flat_bulges, tol: float) -> tuple[np.ndarray, list[list[int]], list[list[float]]]:
    """One vertex per flat position; each edge split where another panel's vertex lies on it."""
    allp = np.vstack(flat_pts)
    keys = np.floor(allp / tol).astype(np.int64).tolist()
    ids_all: list[int] = []
    verts: list[tuple[float, float]] = []
    grid: dict[tuple[int, int], list[int]] = {}
    tol2 = tol * tol
    cells = grid.get
    for (x0, x1), (cx, cy) in zip(allp.tolist(), keys):
        found = -1  # the first vertex in the 3 x 3 cells about (cx, cy) within sqrt(tol2), or -1
        for dx, dy in _AROUND:
            for v in cells((cx + dx, cy + dy), ()):
                if (verts[v][0] - x0) ** 2 + (verts[v][1] - x1) ** 2 <= tol2:
                    found = v
                    break
            if found >= 0:
                break
        if found < 0:
            found = len(verts)
            verts.append((x0, x1))
            grid.setdefault((cx, cy), []).append(found)
        ids_all.append(found)
    V = np.array(verts)
    loops: list[list[int]] = []
    bulges: list[list[float]] = []
    start = 0
    for q, bl in zip(flat_pts, flat_bulges):
        ids = ids_all[start:start + len(q)]
        start += len(q)
        keep = [k for k in range(len(ids)) if ids[k] != ids[(k + 1) % len(ids)]]  # edges that merged away
        loops.append([ids[k] for k in keep])
        bulges.append([bl[k] for k in keep])
    return (V, *split_tees(V, loops, bulges, tol))


#: the 3 x 3 grid cells about a cell, in the order they are looked in
_AROUND = tuple((dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1))


def split_tees(V: np.ndarray, loops: list[list[int]], bulges: list[list[float]],
               tol: float) -> tuple[list[list[int]], list[list[float]]]:
    """Every straight edge split at each vertex of another loop lying inside it.

    A vertex lies inside an edge when it is within ``tol`` of the edge's line
    and more than ``tol`` from either end along it; only the vertices in the
    edge's bounding box (grown by twice ``tol``) can, so only those are measured."""
    flat_a = [v for lp in loops for v in lp]
    used = np.array(sorted(set(flat_a)))
    P = V[used]
    ea = np.array(flat_a)
    eb = np.array([v for lp in loops for v in lp[1:] + lp[:1]])
    straight = np.array([b for bl in bulges for b in bl]) == 0.0
    d = V[eb] - V[ea]
    ell = np.hypot(d[:, 0], d[:, 1])
    safe = np.where(ell > 0, ell, 1.0)
    edges = np.nonzero(straight & (ell > 2 * tol))[0]  # the edges that can be split
    lo = np.minimum(V[ea[edges]], V[eb[edges]]) - 2 * tol
    hi = np.maximum(V[ea[edges]], V[eb[edges]]) + 2 * tol
    x, y = P[None, :, 0], P[None, :, 1]
    near = (x >= lo[:, None, 0]) & (x <= hi[:, None, 0]) & (y >= lo[:, None, 1]) & (y <= hi[:, None, 1])
    rows, cols = np.nonzero(near)  # edge after edge, vertices in order
    e = edges[rows]
    rel = P[cols] - V[ea[e]]
    along = (rel[:, 0] * d[e, 0] + rel[:, 1] * d[e, 1]) / safe[e]
    off = np.abs(rel[:, 0] * d[e, 1] - rel[:, 1] * d[e, 0]) / safe[e]
    hit = (off <= tol) & (along > tol) & (along < ell[e] - tol)
    if not hit.any():
        return loops, bulges
    inside: dict[int, list[int]] = {}  # per edge split, its vertices in order along it
    e_sel = e[hit]
    order = np.lexsort((along[hit], e_sel))  # edge after edge, along each (stable: ties keep their order)
    for k, v in zip(e_sel[order].tolist(), used[cols[hit][order]].tolist()):
        inside.setdefault(k, []).append(v)
    out_loops, out_b = [], []
    k_all = 0
    split = sorted(inside)  # the edges split, in loop order
    at = 0
    for lp, bl in zip(loops, bulges):
        m = len(lp)
        if at == len(split) or split[at] >= k_all + m:  # no edge of this loop is split
            out_loops.append(list(lp))
            out_b.append(list(bl))
            k_all += m
            continue
        new_lp: list[int] = []
        new_b: list[float] = []
        for k in range(m):
            new_lp.append(lp[k])
            new_b.append(bl[k])
            for v in inside.get(k_all, ()):
                if v != lp[k] and v != lp[(k + 1) % m]:
                    new_lp.append(v)
                    new_b.append(0.0)
            k_all += 1
        while at < len(split) and split[at] < k_all:
            at += 1
        out_loops.append(new_lp)
        out_b.append(new_b)
    return out_loops, out_b


def on_line(p, q, a, b, tol: float) -> bool:
    """Do ``p`` and ``q`` both lie on the line through ``a`` and ``b``?"""
    return on_unit_line(p, q, unit_line(a, b), tol)


def unit_line(a, b) -> tuple[float, float, float, float]:
    """The line through 2D points ``a`` and ``b`` as ``(ax, ay, ux, uy)``: a point
    and the unit direction towards ``b`` (as ``(b - a) / np.linalg.norm(b - a)``,
    to the bit)."""
    ax, ay = float(a[0]), float(a[1])
    dx, dy = float(b[0]) - ax, float(b[1]) - ay
    ell = math.sqrt(dx * dx + dy * dy)
    return ax, ay, dx / ell, dy / ell


def on_unit_line(p, q, line: tuple[float, float, float, float], tol: float) -> bool:
    """Do ``p`` and ``q`` both lie within ``tol`` of ``line`` (see :func:`unit_line`)?"""
    ax, ay, ux, uy = line
    return (abs((p[0] - ax) * uy - (p[1] - ay) * ux) <= tol
            and abs((q[0] - ax) * uy - (q[1] - ay) * ux) <= tol)
