"""Where the lock zones of a pattern's panels lie in the flat.

A mechanism declares, on a panel, the parts that work at a lock
(:class:`cartonist.mechanisms.base.Zone`): a band of the panel measured inside
the plane of a box face in the closed carton. Through the panel's closed
motion that band is a strip of the flat plane, so the zone is the panel's flat
outline clipped by two half-planes, exactly, in the zero-thickness and the
caliper-compensated layouts alike. The collision check (designed contacts),
the stacking (pieces that lie under a neighbour) and the audit use it. Pure
numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from cartonist.layout.offset import clipped_points, point_distance
from cartonist.mechanisms.base import Zone

if TYPE_CHECKING:  # pragma: no cover - types only
    from cartonist.layout.pattern import Pattern

__all__ = ["PanelZone", "clip", "pattern_zones", "panel_keys"]


def clip(poly: np.ndarray, a: np.ndarray, b: float) -> np.ndarray:
    """The part of polygon ``poly`` (n, 2) where ``a . q + b >= 0``, without
    repeated points or spikes (an empty (0, 2) array when nothing is left).

    Sutherland-Hodgman, as :func:`cartonist.layout.offset.clipped_points` keeps
    ``-a . q - b <= 0`` (the same values negated, to the bit), a vertex within
    ``1e-9`` of the polygon's size of the line being on it. Worked in plain
    floats, term for term as numpy's elementwise arithmetic and its sums
    (:func:`_sum`) give them; only ``poly @ a`` is numpy's."""
    if len(poly) == 0:
        return poly
    poly = np.asarray(poly, float)
    xs, ys = poly[:, 0].tolist(), poly[:, 1].tolist()
    scale = max(1.0, max(map(abs, xs)), max(map(abs, ys)))
    tol = 1e-9 * scale
    out = clipped_points(poly, poly.tolist(), -a, -b, tol)
    res = []  # no repeated points (each compared with the one before it)
    before = out[-1] if out else None
    for p in out:
        if point_distance(p, before) > tol:
            res.append(p)
        before = p
    res = _drop_collinear(res, tol, scale)  # an edge on the line may double back: no spikes
    if len(res) < 3:
        return np.zeros((0, 2))
    area = 0.5 * _sum([p[0] * q[1] - q[0] * p[1] for p, q in zip(res, res[1:] + res[:1])])
    ptp = max(max(xs) - min(xs), max(ys) - min(ys))
    return np.array(res) if abs(area) > 1e-12 * max(1.0, ptp ** 2) else np.zeros((0, 2))


def _sum(v: list[float]) -> float:
    """``float(np.sum(v))`` to the bit: numpy's pairwise summation (eight
    running sums over blocks of up to 128 terms, halves above that)."""
    n = len(v)
    if n < 8:
        res = -0.0
        for x in v:
            res += x
        return res
    if n > 128:
        half = n // 2
        half -= half % 8
        return _sum(v[:half]) + _sum(v[half:])
    r = v[:8]
    i = 8
    while i < n - n % 8:
        for j in range(8):
            r[j] += v[i + j]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    for x in v[i:]:
        res += x
    return res


def _drop_collinear(pts: list, tol: float, reach: float) -> list:
    """The polygon without vertices on the line through their neighbours (which
    also removes an edge that doubles back along itself), the first such
    vertex after another.

    A vertex is on that line when the cross product of its two edges is at
    most ``tol`` times the longer edge (``np.hypot``, whose last bit
    ``math.hypot``'s may not match); twice the sums of the edges' coordinates
    bound that length from above, so a vertex off the line by more is let be
    without it. After a vertex goes, the look resumes at its neighbour before
    (the vertices before that keep their neighbours, so none of them goes).

    ``reach`` bounds the points' coordinates (``|x|, |y| <= reach``, all but
    rounding): an edge's sum is then at most ``4 reach``, so a cross product
    above ``16 tol reach`` fails the first test for certain, and its vertex is
    let be at once (the same answer, sooner)."""
    left = list(pts)
    skip = 16 * tol * reach
    k = 0
    while len(left) >= 3 and k < len(left):
        n = len(left)
        (ax, ay), (bx, by), (cx, cy) = left[k - 1], left[k], left[k + 1 - n]
        ux, uy, wx, wy = bx - ax, by - ay, cx - bx, cy - by
        cross = abs(ux * wy - uy * wx)
        if cross > skip:
            k += 1
        elif cross <= 2 * tol * max(abs(ux) + abs(uy), abs(wx) + abs(wy), tol) \
                and cross <= tol * max(float(np.hypot(ux, uy)), float(np.hypot(wx, wy)), tol):
            del left[k]
            k = max(k - 1, 0) if k < n - 1 else 0  # the last one gone: the first has a new neighbour
        else:
            k += 1
    return left


@dataclass(frozen=True)
class PanelZone:
    """A zone of panel ``panel``: ``depth(q) = a . q + b`` is how far flat point
    ``q`` lies inside the plane of the zone's face once closed."""

    panel: int
    zone: Zone
    a: np.ndarray
    b: float

    def depth(self, pts: np.ndarray) -> np.ndarray:
        return np.asarray(pts) @ self.a + self.b

    def inside(self, poly: np.ndarray) -> np.ndarray:
        """The part of flat polygon ``poly`` in the zone."""
        z = self.zone
        out = poly
        if math.isfinite(z.start):
            out = clip(out, self.a, self.b - z.start)
        if math.isfinite(z.end):
            out = clip(out, -self.a, z.end - self.b)
        return out

    def outside(self, poly: np.ndarray) -> list[np.ndarray]:
        """The parts of ``poly`` outside the zone (one or two polygons)."""
        z = self.zone
        parts = []
        if math.isfinite(z.start):
            parts.append(clip(poly, -self.a, z.start - self.b))
        if math.isfinite(z.end):
            parts.append(clip(poly, self.a, self.b - z.end))
        return [q for q in parts if len(q)]

    def extent(self, poly: np.ndarray) -> float:
        """How wide the zone's part of ``poly`` is across the face's plane (mm)."""
        part = self.inside(poly)
        if not len(part):
            return 0.0
        d = self.depth(part)
        return float(d.max() - d.min())


def panel_keys(pattern: "Pattern", i: int) -> set[str]:
    """The names a zone's ``contact`` or ``under`` may give panel ``i`` by: its role
    and, for a trunk panel, its face."""
    p = pattern.panels[i]
    return {p.role, p.face} if p.is_trunk else {p.role}


def pattern_zones(pattern: "Pattern") -> tuple[tuple[PanelZone, ...], ...]:
    """Per panel of ``pattern``, its zones (cached on the pattern)."""
    return pattern.cached("zones", lambda: _zones(pattern))


def _zones(pattern: "Pattern") -> tuple[tuple[PanelZone, ...], ...]:
    from cartonist.layout.pattern import MECHANISM_PANELS

    design = pattern.design
    solid = pattern.solid
    out: list[list[PanelZone]] = [[] for _ in pattern.panels]
    # the panel specs the layout was built from (a board's layout: its zero-thickness layout's)
    built = (pattern.zero or pattern).cached(
        MECHANISM_PANELS, lambda: tuple(design.bind(spec).panels(spec.param_dict) for spec in design.mechanisms))
    for mi in range(len(design.mechanisms)):
        ids = [i for i, p in enumerate(pattern.panels) if p.mechanism == mi]
        specs = built[mi]
        if len(ids) != len(specs):  # pragma: no cover - the pattern is built from these specs
            continue
        for i, ps in zip(ids, specs):
            m = pattern.motions[i]
            for z in ps.zones:
                if not solid.has(z.face):
                    continue
                origin, _, _, n = solid.frame(z.face)
                a = -(m[:3, :2].T @ n)
                b = float((origin - m[:3, 3]) @ n)
                out[i].append(PanelZone(i, z, a, b))
    return tuple(tuple(z) for z in out)
