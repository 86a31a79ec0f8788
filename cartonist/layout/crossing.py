"""Crossing tests of placed panel outlines, for the collision check (:mod:`.collide`).

Each test looks at two flat polygons placed in space (a panel's outline at
one sample of the folding): do their parts across each other's planes
overlap (:func:`overlap_on_cut_line`), do they overlap seen along a normal
(:func:`overlap_seen_along`), did a corner of one go through the other between
two samples (:func:`chords_inside`)? Pure numpy; the small ones in plain
floats, term for term as numpy's elementwise arithmetic (and its sums in
order, as a dot product of three terms and a sum along a short axis go)
gives them, so that either way gives the same bits.

An outline may be padded with repeats of its last point (to stack outlines of
different sizes): a repeat adds a corner that crosses where the last does and
an edge of no length, so :func:`chords_inside` and the tests of
:mod:`.collide` on extremes find what they find without it.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["chords_inside", "crossed", "flipped", "overlap_on_cut_line", "overlap_seen_along", "padded",
           "polygons_overlap", "sides"]


def padded(pts: np.ndarray, width: int) -> np.ndarray:
    """Points ``pts`` (n, ...) padded to ``width`` with repeats of the last one."""
    return pts if len(pts) == width else pts[np.minimum(np.arange(width), len(pts) - 1)]


def crossed(d0: np.ndarray, d1: np.ndarray, margin: float) -> np.ndarray:
    """Elementwise: did a point at distance ``d0``, then ``d1``, from a plane go
    through it (from more than ``margin`` on one side to more on the other)?"""
    return (np.minimum(d0, d1) < -margin) & (np.maximum(d0, d1) > margin)


def sides(lo: np.ndarray, hi: np.ndarray, margin: float) -> np.ndarray:
    """The side of a plane a polygon lies on, from its points' least and greatest
    distances ``lo``, ``hi`` to it: 1 or -1 wholly on one side (by more than
    ``margin``), else 0."""
    return np.where(lo > margin, 1, np.where(hi < -margin, -1, 0))


def flipped(sa0: np.ndarray, sa1: np.ndarray, sb0: np.ndarray, sb1: np.ndarray) -> np.ndarray:
    """Between two samples, did polygon A go wholly from one side of B's plane to
    the other while B left its side of A's, or the other way round? (``sa0``,
    ``sa1``: A's :func:`sides` of B's plane at the two samples; ``sb0``,
    ``sb1``: B's of A's.)"""
    return ((sa0 * sa1 < 0) & (sb0 != 0) & (sb1 != sb0)) | ((sb0 * sb1 < 0) & (sa0 != 0) & (sa1 != sa0))


def chords_inside(p0, p1, d0, d1, q, n, margin) -> np.ndarray:
    """Per row: did a corner of P, from ``p0`` to ``p1`` (R, W, 3), with
    distances ``d0``, ``d1`` to Q's plane, cross it inside polygon Q (R, Wq, 3,
    normal ``n``)? The crossing point is interpolated along the corner's chord.

    Only the corners that crossed the plane are tested (each on its own, so
    which others crossed changes nothing, nor do the other rows)."""
    out = np.zeros(len(d0), bool)
    rr, pp = np.nonzero(crossed(d0, d1, margin))  # the corners through the plane
    if not len(rr):
        return out
    c0, c1 = d0[rr, pp], d1[rr, pp]
    a = p0[rr, pp]
    cross = a + (p1[rr, pp] - a) * (c0 / (c0 - c1))[:, None]
    qs = q[rr]
    ns = n[rr]
    # Q's frame in its plane: e1 along its first edge, e2 = n x e1 (as np.cross computes it)
    e1 = qs[:, 1] - qs[:, 0]
    e1 = e1 - _dot(e1, ns)[:, None] * ns
    norm = np.sqrt(_dot(e1, e1))  # np.linalg.norm(e1, axis=1)
    e1 = e1 / np.where(norm > 0, norm, 1.0)[:, None]
    e2 = ns[:, _YZX] * e1[:, _ZXY] - ns[:, _ZXY] * e1[:, _YZX]
    # Q's points, its first again (closing it) and the crossing point, in that frame
    rel = np.concatenate((qs, qs[:, :1], cross[:, None]), axis=1) - qs[:, :1]
    px, py = _dot(rel, e1[:, None]), _dot(rel, e2[:, None])  # (corners, Wq + 2)
    y = py[:, -1:]
    x0, y0, x1, y1 = px[:, :-2], py[:, :-2], px[:, 1:-1], py[:, 1:-1]  # each edge's start and end
    cond = (y0 > y) != (y1 > y)  # (corners, Wq): the edges the ray from the point meets
    xc = x0 + np.divide((y - y0) * (x1 - x0), y1 - y0, out=np.zeros(cond.shape), where=cond)
    out[rr[np.logical_xor.reduce(cond & (px[:, -1:] < xc), axis=1)]] = True  # met an odd number of times
    return out


_YZX, _ZXY = np.array([1, 2, 0]), np.array([2, 0, 1])


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``(u * v).sum(axis=-1)`` of 3-vectors, to the bit (numpy sums a short axis in order)."""
    w = u * v
    return (w[..., 0] + w[..., 1]) + w[..., 2]


def _intervals(pts: np.ndarray, dist: np.ndarray, u: np.ndarray) -> list[tuple[float, float]]:
    """Where the closed polygon ``pts`` crosses a plane (signed distances
    ``dist``), as intervals of the parameter ``x . u`` along the cut line
    (``x . u`` is numpy's)."""
    d = dist.tolist()
    n = len(d)
    cross = [k for k in range(n) if (d[k] > 0) != (d[k + 1 - n] > 0)]
    if not cross:
        return []
    p = pts.tolist()
    at = []
    for k in cross:
        (x0, y0, z0), (x1, y1, z1) = p[k], p[k + 1 - n]
        w = d[k] / (d[k] - d[k + 1 - n])
        at.append([x0 + (x1 - x0) * w, y0 + (y1 - y0) * w, z0 + (z1 - z0) * w])
    s = sorted((np.array(at) @ u).tolist())
    return [(s[j], s[j + 1]) for j in range(0, len(s) - 1, 2)]


def overlap_on_cut_line(pa, pb, da, db, na, nb, sliver: float) -> bool:
    """Do the parts of A and B (placed outlines ``pa``, ``pb``, normals ``na``,
    ``nb``, distances ``da`` of A's points to B's plane and ``db`` of B's to A's)
    that cross each other's planes overlap by more than ``sliver``?"""
    (a0, a1, a2), (b0, b1, b2) = na.tolist(), nb.tolist()
    u = (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)  # np.cross(na, nb)
    norm = math.sqrt((u[0] * u[0] + u[1] * u[1]) + u[2] * u[2])  # np.linalg.norm(u): a dot product, in order
    if norm < 1e-9:
        return False  # parallel planes never cross transversally
    along = np.array([u[0] / norm, u[1] / norm, u[2] / norm])
    on_a = _intervals(pa, da, along)
    on_b = _intervals(pb, db, along) if on_a else []
    return any(min(a1, b1) - max(a0, b0) > sliver for a0, a1 in on_a for b0, b1 in on_b)


def overlap_seen_along(pa: np.ndarray, pb: np.ndarray, n: np.ndarray) -> bool:
    """Do polygons A and B overlap when projected along ``n`` (B's normal)?"""
    e1 = pb[1] - pb[0]
    e1 = e1 - (e1 @ n) * n
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    a2 = np.column_stack([(pa - pb[0]) @ e1, (pa - pb[0]) @ e2])
    b2 = np.column_stack([(pb - pb[0]) @ e1, (pb - pb[0]) @ e2])
    return polygons_overlap(a2, b2)


def polygons_overlap(p: np.ndarray, q: np.ndarray) -> bool:
    """True when two simple 2D polygons share interior points."""
    if (p.max(axis=0) < q.min(axis=0)).any() or (q.max(axis=0) < p.min(axis=0)).any():
        return False
    if _inside(p, q).any() or _inside(q, p).any():
        return True
    a0, a1 = p, np.roll(p, -1, axis=0)
    b0, b1 = q, np.roll(q, -1, axis=0)
    da = a1 - a0
    db = b1 - b0
    cross = da[:, None, 0] * db[None, :, 1] - da[:, None, 1] * db[None, :, 0]
    w = b0[None] - a0[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (w[..., 0] * db[None, :, 1] - w[..., 1] * db[None, :, 0]) / cross
        t = (w[..., 0] * da[:, None, 1] - w[..., 1] * da[:, None, 0]) / cross
    return bool(((s > 0) & (s < 1) & (t > 0) & (t < 1)).any())


def _inside(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd point-in-polygon test for many points."""
    x, y = pts[:, 0:1], pts[:, 1:2]
    x0, y0 = poly[:, 0][None], poly[:, 1][None]
    x1, y1 = np.roll(poly[:, 0], -1)[None], np.roll(poly[:, 1], -1)[None]
    cond = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return (cond & (x < xc)).sum(axis=1) % 2 == 1
