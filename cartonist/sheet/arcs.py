"""Bulged polylines: arcs, lengths, areas, exact bounds and chord sampling.

Contract: pure numpy/math, no shapely, no solver. A path is a sequence of
points with one bulge per segment (segment ``i`` runs from point ``i`` to
point ``i + 1``, the last one back to point 0 when the path is closed). A
bulge follows the DXF convention: ``tan(sweep / 4)``, positive for an arc
turning counter-clockwise, which bows to the *right* of the segment
direction (outward for a counter-clockwise loop); 0 is a straight segment.

Sampling comes in two flavours:

* ``conservative=False`` puts every sample *on* the arc, so each chord is
  within ``tolerance`` of the arc (used for drawing and for the check);
* ``conservative=True`` replaces an arc bowing outward of a
  counter-clockwise loop by tangent segments (a circumscribed polyline that
  stays within ``tolerance`` outside the arc) and keeps on-arc chords for an
  arc bowing inward. The polygon then contains the exact region, which is
  what a collision-based solver must be given.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

# the arc of a bulged segment and exact bounds live with the planar outlines (no shapely there),
# so that the layout can use them; re-exported here for the press-sheet code
from cartonist.model.outline import ArcGeometry as ArcGeometry
from cartonist.model.outline import Point as Point
from cartonist.model.outline import arc_of as arc_of
from cartonist.model.outline import path_bounds as path_bounds
from cartonist.model.outline import segment_bounds as segment_bounds
from cartonist.model.outline import segments as segments

#: default chordal tolerance (mm) of the polygons given to the solver
SOLVER_TOLERANCE = 0.05
#: an arc sampled with this tolerance is never split into steps above 90 degrees
_MAX_STEP = math.pi / 2

FloatArray = NDArray[np.float64]


def segment_length(start: Point, end: Point, bulge: float) -> float:
    """Length of one segment, an arc measured along the arc."""
    chord = math.dist(start, end)
    if bulge == 0.0 or chord == 0.0:
        return chord
    sweep = 4.0 * math.atan(abs(bulge))
    return chord / (2.0 * math.sin(sweep / 2.0)) * sweep


def path_length(points: Sequence[Point], bulges: Sequence[float], closed: bool) -> float:
    """Length of a bulged path."""
    return sum(segment_length(points[i], points[j], bulges[i]) for i, j in segments(points, closed))


def loop_area(points: Sequence[Point], bulges: Sequence[float]) -> float:
    """Signed area of a closed bulged loop (positive when counter-clockwise).

    The polygon of the vertices (shoelace) plus, for each arc, the circular
    segment between chord and arc: added for a positive bulge, removed for a
    negative one.
    """
    area = 0.0
    for i, j in segments(points, True):
        (start_x, start_y), (end_x, end_y) = points[i], points[j]
        area += 0.5 * (start_x * end_y - end_x * start_y)
        bulge = bulges[i]
        if bulge != 0.0:
            arc = arc_of(points[i], points[j], bulge)
            sweep = abs(arc.sweep)
            area += math.copysign(0.5 * arc.radius**2 * (sweep - math.sin(sweep)), bulge)
    return area


def _step_count(radius: float, sweep: float, tolerance: float, circumscribed: bool) -> int:
    """Number of equal steps so that the chord (or tangent) error is within tolerance."""
    if circumscribed:
        max_step = 2.0 * math.acos(radius / (radius + tolerance))
    else:
        max_step = 2.0 * math.acos(max(-1.0, 1.0 - tolerance / radius))
    max_step = min(max(max_step, 1e-6), _MAX_STEP)
    return max(1, math.ceil(abs(sweep) / max_step - 1e-9))


def sample_segment(
    start: Point, end: Point, bulge: float, tolerance: float, *, circumscribed: bool = False
) -> list[Point]:
    """Points from ``start`` (included) to ``end`` (excluded) along one segment.

    A straight segment gives only ``start``. An arc gives on-arc points, or
    with ``circumscribed`` the corners of tangent segments that stay outside
    the arc by at most ``tolerance``.
    """
    if bulge == 0.0 or start == end:
        return [start]
    arc = arc_of(start, end, bulge)
    steps = _step_count(arc.radius, arc.sweep, tolerance, circumscribed)
    step = arc.sweep / steps
    if circumscribed:
        # corners where the tangents at consecutive sample angles meet
        reach = arc.radius / math.cos(step / 2.0)
        angles = arc.start_angle + step * (np.arange(steps) + 0.5)
        corners = [
            (arc.centre_x + reach * math.cos(angle), arc.centre_y + reach * math.sin(angle))
            for angle in angles
        ]
        return [start, *corners]
    angles = arc.start_angle + step * np.arange(1, steps)
    inner = [
        (arc.centre_x + arc.radius * math.cos(angle), arc.centre_y + arc.radius * math.sin(angle))
        for angle in angles
    ]
    return [start, *inner]


def sample_path(
    points: Sequence[Point],
    bulges: Sequence[float],
    closed: bool,
    tolerance: float = SOLVER_TOLERANCE,
    *,
    conservative: bool = False,
) -> FloatArray:
    """A bulged path as an ``(m, 2)`` array of polyline points.

    ``tolerance`` is the chordal tolerance in mm. For a closed path the first
    point is not repeated at the end. With ``conservative`` (meant for a
    counter-clockwise closed loop) arcs bowing outward (positive bulge) are
    circumscribed and arcs bowing inward are sampled on the arc, so the
    polygon contains the exact region and is within ``tolerance`` of it.
    """
    if tolerance <= 0.0 or not math.isfinite(tolerance):
        raise ValueError(f"the chordal tolerance must be a positive number, not {tolerance}")
    sampled: list[Point] = []
    for i, j in segments(points, closed):
        bulge = bulges[i]
        sampled.extend(
            sample_segment(points[i], points[j], bulge, tolerance, circumscribed=conservative and bulge > 0.0)
        )
    if not closed:
        sampled.append(points[-1])
    return np.asarray(sampled, dtype=float).reshape(-1, 2)


def rotation_matrix(degrees: float) -> FloatArray:
    """The 2x2 counter-clockwise rotation, exact for multiples of 90 degrees."""
    quarter = degrees / 90.0
    if abs(quarter - round(quarter)) < 1e-12:
        cosine, sine = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[round(quarter) % 4]
    else:
        radians = math.radians(degrees)
        cosine, sine = math.cos(radians), math.sin(radians)
    return np.array([[cosine, -sine], [sine, cosine]])


def transform_points(points: FloatArray, degrees: float, dx: float, dy: float) -> FloatArray:
    """Rotate ``points`` about the origin by ``degrees``, then translate by ``(dx, dy)``."""
    return np.asarray(points, dtype=float) @ rotation_matrix(degrees).T + np.array([dx, dy])
