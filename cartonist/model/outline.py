"""Planar outlines: polygons whose edges may be circular arcs.

An outline is a counter-clockwise list of points and, per edge i -> i+1, a
*bulge* (the DXF convention: tan of a quarter of the arc's sweep; positive
bulges bow to the right of the edge direction, i.e. outward for a
counter-clockwise outline, and 0 is a straight edge). Pure numpy, no kernel.

The arc of a bulged edge (:func:`arc_of`) and the exact box of a bulged path
(:func:`segment_bounds`, :func:`path_bounds`) live here, below both the
layout and the press-sheet code (:mod:`cartonist.sheet.arcs` re-exports them).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from cartonist.errors import CartonistError

QUARTER_BULGE = math.tan(math.pi / 8)  # bulge of a 90 degree arc

Point = tuple[float, float]


@dataclass(frozen=True)
class Outline:
    """A closed outline in some local 2D frame.

    >>> sq = Outline(((0, 0), (2, 0), (2, 2), (0, 2)))
    >>> round(sq.area, 9)
    4.0
    """

    points: tuple[tuple[float, float], ...]
    bulges: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        pts = tuple([(float(x), float(y)) for x, y in self.points])  # a list first: faster than a generator
        object.__setattr__(self, "points", pts)
        b = tuple([float(v) for v in self.bulges]) or (0.0,) * len(pts)
        if len(b) != len(pts):
            raise CartonistError("one bulge per edge is required")
        object.__setattr__(self, "bulges", b)

    @property
    def area(self) -> float:
        return outline_area(np.array(self.points), np.array(self.bulges))

    def sample(self, per_arc: int = 8) -> np.ndarray:
        """Points along the outline, arcs subdivided into ``per_arc`` chords."""
        return sample_outline(np.array(self.points), np.array(self.bulges), per_arc)


def segment_area(chord: float, bulge: float) -> float:
    """Signed area between a chord and its arc (positive for positive bulge)."""
    if bulge == 0.0:
        return 0.0
    theta = 4.0 * math.atan(abs(bulge))  # sweep angle
    r = chord / (2.0 * math.sin(theta / 2.0))
    return math.copysign(0.5 * r * r * (theta - math.sin(theta)), bulge)


def outline_area(points: np.ndarray, bulges: np.ndarray) -> float:
    """Area of a closed outline (positive when counter-clockwise)."""
    p = np.asarray(points, float)
    q = np.concatenate((p[1:], p[:1]))  # each edge's end (np.roll(p, -1, axis=0))
    area = 0.5 * float(np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]))
    for i in np.nonzero(bulges)[0]:
        chord = float(np.hypot(*(q[i] - p[i])))
        # A positive bulge bows to the right of the edge: outside a CCW outline.
        area += segment_area(chord, float(bulges[i]))
    return area


def arc_points(a, b, bulge: float, n: int) -> np.ndarray:
    """``n - 1`` interior points of the arc from ``a`` to ``b`` (excluding ends)."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    theta = 4.0 * math.atan(bulge)  # signed sweep, positive = counter-clockwise
    chord = b - a
    c = np.hypot(*chord)
    mid = (a + b) / 2
    # centre lies on the perpendicular bisector
    perp = np.array([-chord[1], chord[0]]) / c  # left normal
    r = c / (2 * math.sin(abs(theta) / 2))
    h = r * math.cos(theta / 2)
    centre = mid + perp * h * math.copysign(1.0, theta)
    a0 = math.atan2(a[1] - centre[1], a[0] - centre[0])
    ts = a0 + theta * np.arange(1, n) / n
    return centre + r * np.column_stack([np.cos(ts), np.sin(ts)])


class ArcGeometry(NamedTuple):
    """Centre, radius, start angle (radians) and signed sweep (radians) of an arc."""

    centre_x: float
    centre_y: float
    radius: float
    start_angle: float
    sweep: float


def arc_of(start: Point, end: Point, bulge: float) -> ArcGeometry:
    """The circle arc of the bulged segment ``start -> end`` (``bulge != 0``)."""
    if bulge == 0.0:
        raise ValueError("a straight segment has no arc")
    (start_x, start_y), (end_x, end_y) = start, end
    sweep = 4.0 * math.atan(bulge)
    delta_x, delta_y = end_x - start_x, end_y - start_y
    chord = math.hypot(delta_x, delta_y)
    if chord == 0.0:
        raise ValueError("an arc needs two distinct end points")
    radius = chord / (2.0 * math.sin(abs(sweep) / 2.0))
    # signed distance from the chord midpoint to the centre, along the left normal
    offset = radius * math.cos(sweep / 2.0) * math.copysign(1.0, sweep)
    centre_x = (start_x + end_x) / 2.0 - delta_y / chord * offset
    centre_y = (start_y + end_y) / 2.0 + delta_x / chord * offset
    start_angle = math.atan2(start_y - centre_y, start_x - centre_x)
    return ArcGeometry(centre_x, centre_y, radius, start_angle, sweep)


def segments(points: Sequence[Point], closed: bool) -> list[tuple[int, int]]:
    """Index pairs ``(i, j)`` of the segments of a path."""
    count = len(points)
    last = count if closed else count - 1
    return [(index, (index + 1) % count) for index in range(last)]


def segment_bounds(start: Point, end: Point, bulge: float) -> tuple[float, float, float, float]:
    """Exact ``(min_x, min_y, max_x, max_y)`` of one segment, arcs included."""
    xs = [start[0], end[0]]
    ys = [start[1], end[1]]
    if bulge != 0.0 and start != end:
        arc = arc_of(start, end, bulge)
        # the arc passes the axis extremes whose angle lies inside its sweep
        for quarter in range(-8, 9):
            angle = quarter * math.pi / 2.0
            progress = (angle - arc.start_angle) / arc.sweep
            if 0.0 < progress < 1.0:
                xs.append(arc.centre_x + arc.radius * math.cos(angle))
                ys.append(arc.centre_y + arc.radius * math.sin(angle))
    return min(xs), min(ys), max(xs), max(ys)


def path_bounds(
    points: Sequence[Point], bulges: Sequence[float], closed: bool
) -> tuple[float, float, float, float]:
    """Exact bounding box of a bulged path."""
    boxes = [segment_bounds(points[i], points[j], bulges[i]) for i, j in segments(points, closed)]
    if not boxes:
        x, y = points[0]
        return x, y, x, y
    return (
        min(box[0] for box in boxes),
        min(box[1] for box in boxes),
        max(box[2] for box in boxes),
        max(box[3] for box in boxes),
    )


def arc_midpoint(a, b, bulge: float) -> np.ndarray:
    """The point halfway along the arc from ``a`` to ``b``."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    chord = b - a
    # sagitta = bulge * chord / 2, to the right of the direction a -> b
    right = np.array([chord[1], -chord[0]])
    return (a + b) / 2 + right * (bulge / 2.0)


def sample_outline(points: np.ndarray, bulges: np.ndarray, per_arc: int = 8) -> np.ndarray:
    p = np.asarray(points, float)
    if not np.any(bulges):  # straight edges only: the corners themselves
        return p.copy()
    out = []
    n = len(p)
    for i in range(n):
        out.append(p[i])
        if bulges[i] != 0.0:
            out.extend(arc_points(p[i], p[(i + 1) % n], float(bulges[i]), per_arc))
    return np.array(out)


def rounded_corner(corner, before, after, radius: float):
    """Replace a convex corner by a tangent arc.

    Returns the two tangent points and the bulge for the arc between them,
    for a counter-clockwise outline going ``before -> corner -> after``.
    """
    c = np.asarray(corner, float)
    d1 = c - np.asarray(before, float)
    d2 = np.asarray(after, float) - c
    d1 /= np.hypot(*d1)
    d2 /= np.hypot(*d2)
    turn = math.atan2(d1[0] * d2[1] - d1[1] * d2[0], float(d1 @ d2))  # CCW turn angle
    t = radius * math.tan(abs(turn) / 2)
    p1 = c - d1 * t
    p2 = c + d2 * t
    # A left (CCW) turn of a CCW outline is convex; the arc bows outward (right).
    bulge = math.tan(abs(turn) / 4)
    return (float(p1[0]), float(p1[1])), (float(p2[0]), float(p2[1])), bulge if turn > 0 else -bulge


def is_simple(points: np.ndarray, tol: float) -> bool:
    """True when no two non-adjacent edges of the closed polyline meet."""
    p = np.asarray(points, float)
    n = len(p)
    if n < 3:
        return False
    a = p
    b = np.roll(p, -1, axis=0)
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue
            if _segments_touch(a[i], b[i], a[j], b[j], tol):
                return False
    # consecutive edges must not fold back on each other
    for i in range(n):
        d1 = b[i] - a[i]
        d2 = b[(i + 1) % n] - a[(i + 1) % n]
        cross = d1[0] * d2[1] - d1[1] * d2[0]
        if abs(cross) <= tol * (np.hypot(*d1) + np.hypot(*d2)) and d1 @ d2 < 0:
            return False
        if np.hypot(*d1) <= tol:
            return False
    return True


def _segments_touch(p1, p2, q1, q2, tol: float) -> bool:
    """True if the segments come within ``tol`` of each other."""
    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    o1, o2 = orient(p1, p2, q1), orient(p1, p2, q2)
    o3, o4 = orient(q1, q2, p1), orient(q1, q2, p2)
    if ((o1 > 0) != (o2 > 0)) and ((o3 > 0) != (o4 > 0)) and o1 and o2 and o3 and o4:
        return True
    return min(
        _point_segment(q1, p1, p2), _point_segment(q2, p1, p2),
        _point_segment(p1, q1, q2), _point_segment(p2, q1, q2),
    ) <= tol


def _point_segment(p, a, b) -> float:
    ab = b - a
    t = float(np.clip((p - a) @ ab / max(ab @ ab, 1e-300), 0.0, 1.0))
    return float(np.hypot(*(p - a - t * ab)))
