"""Quick overlap decisions for panels lying on one face, in plain floats.

:func:`cartonist.layout.stacking.stack_depths` only asks whether two panels on
a face share more than ``min_area``; the kernel answers that with shapely
(:func:`cartonist.kernel.occ.overlapping_pairs`) on each panel's sampled
outline mapped into the face frame. Most pairs are far from the threshold
either way: their boxes lie apart, or two flaps (glue tabs, lock flaps) share
a large part. :class:`FaceOverlaps` decides such pairs from its own float copy
of the same outlines, and leaves to the kernel every pair it cannot prove:

* its outlines lie within ``err`` (per coordinate) of the kernel's, which are
  numpy's arithmetic on the same points in another order (a few ulps apart),
  ``err`` being some hundred times that;
* boxes apart by more than ``2 err``: the kernel's boxes are apart too, and it
  never intersects the pair;
* else both outlines must be certified simple, robustly (so that the
  kernel's polygons, within ``err``, are simple too, hence valid for shapely,
  which then intersects them): convex, every turn's cross product clear of
  what moving the corners by ``err`` can change and turning once around
  (collinear corners allowed), or star-shaped from a point, every fan
  triangle clear in the same way. The overlap is then clipped
  (Sutherland-Hodgman, exact for a simple subject in a convex clipper): one
  outline in the other, or in each fan triangle of the other, which tile it.
  That area differs from shapely's by far less than a guard band (moving the
  boundary by ``err``, collinear corners' dents, rounding, GEOS snapping), and
  only outside half to twice ``min_area`` (widened by that band) is the
  decision taken here; it is then the kernel's.

Everything else (outlines not certified, areas in the band) goes to the kernel
with the very outlines it always had, so the answers are the same.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from cartonist.model.outline import arc_of, outline_area
from cartonist.model.transforms import apply

if TYPE_CHECKING:  # pragma: no cover - types only
    from cartonist.layout.pattern import Pattern

__all__ = ["FaceOverlaps", "face_outline", "flat_vertices", "flat_points"]

#: outline points of each arc, as :func:`stack_depths` samples them
PER_ARC = 8


def flat_vertices(pattern: "Pattern") -> tuple[tuple[float, float], ...]:
    """``pattern.vertices`` as plain floats (computed once per pattern)."""
    return pattern.cached("flat_vertex_floats", lambda: tuple(map(tuple, pattern.vertices.tolist())))


def flat_points(pattern: "Pattern", i: int, per_arc: int = PER_ARC) -> list[tuple[float, float]]:
    """Panel ``i``'s flat outline with arcs sampled, in plain floats: the points
    of ``pattern.panel_outline(i, per_arc)`` to within rounding (the arc
    points come from the same formulas, :func:`~cartonist.model.outline.arc_of`
    in ``math`` rather than numpy)."""
    p = pattern.panels[i]
    verts = flat_vertices(pattern)
    corners = [verts[v] for v in p.vertices]
    if not any(p.bulges):
        return [(x, y) for x, y in corners]
    out: list[tuple[float, float]] = []
    n = len(corners)
    for k in range(n):
        out.append(corners[k])
        bulge = float(p.bulges[k])
        if bulge == 0.0:
            continue
        ox, oy, r, a0, theta = arc_of(corners[k], corners[(k + 1) % n], bulge)
        out.extend((ox + r * math.cos(a0 + theta * j / per_arc), oy + r * math.sin(a0 + theta * j / per_arc))
                   for j in range(1, per_arc))
    return out


def face_outline(motion: np.ndarray, flat: np.ndarray,
                 frame: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Flat points ``flat`` moved by ``motion`` into a face's ``frame`` (its origin
    and axes u, w: :meth:`cartonist.model.solid.Solid.frame`), counter-clockwise
    and with no bulges: an outline for :func:`~cartonist.kernel.occ.overlapping_pairs`."""
    origin, u, w, _ = frame
    pts = apply(motion, flat) - origin
    xy = np.column_stack([pts @ u, pts @ w])
    zero = np.zeros(len(xy))
    return (xy if outline_area(xy, zero) >= 0 else xy[::-1], zero)


def _signed_area(pts: list[tuple[float, float]]) -> float:
    s = 0.0
    px, py = pts[-1]
    for x, y in pts:
        s += px * y - x * py
        px, py = x, y
    return 0.5 * s


def _slack(err: float, lu: float, lv: float) -> float:
    """How far moving each corner by ``err`` (per coordinate) can change the
    cross product of two edges ``u``, ``v`` (``lu``, ``lv`` their 1-norms):
    it moves them by ``2 err`` per coordinate; then rounding."""
    return 2.0 * (2.0 * err * (lu + lv) + 8.0 * err * err + 1e-15 * lu * lv)


def _convex(pts: list[tuple[float, float]], err: float) -> float | None:
    """For ``pts`` counter-clockwise: None unless every outline within ``err``
    of it per coordinate is convex, turning once around (then simple), with
    each corner a turn clear of ``err`` or straight on (collinear points, where
    the outline may dent by rounding); else a bound on the area by which
    clipping with such an outline's edges' half-planes can miss it (those
    dents, extended across the outline)."""
    if len(pts) < 3:
        return None
    total, dents = 0.0, 0.0
    (ax, ay), (bx, by) = pts[-2], pts[-1]
    for cx, cy in pts:
        ux, uy, vx, vy = bx - ax, by - ay, cx - bx, cy - by
        cross = ux * vy - uy * vx
        lu, lv = abs(ux) + abs(uy), abs(vx) + abs(vy)
        slack = _slack(err, lu, lv)
        if cross > slack:
            total += math.atan2(cross, ux * vx + uy * vy)  # a turn in (0, pi)
        elif cross < -slack or ux * vx + uy * vy <= slack or lu * lv == 0.0:
            return None  # a reflex corner, a spike, or too close to call
        else:  # straight on: the sine of the dent's angle is at most 2 slack / (|u| |v|)
            dents += 2.0 * slack / (lu * lv)
        ax, ay, bx, by = bx, by, cx, cy
    if abs(total - 2.0 * math.pi) >= 1.0:
        return None
    if dents:
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        span = (max(xs) - min(xs)) + (max(ys) - min(ys))
        dents *= 4.0 * span * span  # |u| |v| >= lu lv / 2; each dent's wedge both ways across
    return dents


def _fan(pts: list[tuple[float, float]], err: float) -> list[list[tuple[float, float]]] | None:
    """For ``pts`` counter-clockwise: triangles (counter-clockwise) that tile it,
    a fan from a point it is star-shaped from (its corners' mean, or one of its
    corners), such that every outline within ``err`` of it per coordinate is
    star-shaped from there too, hence simple; None when no such point is found.

    Each fan triangle is clear of what moving its corners by ``err`` can change,
    and the fan's angles add up to one turn (from inside) or less (from a
    corner), so the outline winds once around that point, crossing no ray
    from it twice."""
    n = len(pts)
    if n < 3:
        return None
    mx, my = sum(p[0] for p in pts) / n, sum(p[1] for p in pts) / n
    for start in range(-1, n):
        if start < 0:
            ox, oy, ring = mx, my, pts + pts[:1]
        else:
            (ox, oy), ring = pts[start], pts[start + 1:] + pts[:start]
        fan, total = [], 0.0
        for (ax, ay), (bx, by) in zip(ring, ring[1:]):
            ux, uy, vx, vy = ax - ox, ay - oy, bx - ox, by - oy
            cross = ux * vy - uy * vx
            lu, lv = abs(ux) + abs(uy), abs(vx) + abs(vy)
            if cross <= _slack(err, lu, lv):
                break
            total += math.atan2(cross, ux * vx + uy * vy)
            fan.append([(ox, oy), (ax, ay), (bx, by)])
        else:
            if (abs(total - 2.0 * math.pi) < 1.0) if start < 0 else (total < 2.0 * math.pi - 1e-6):
                return fan
    return None


def _clip_area(subject: list[tuple[float, float]], clipper: list[tuple[float, float]]) -> float:
    """Area of ``subject`` inside the convex counter-clockwise ``clipper``
    (Sutherland-Hodgman; ``subject`` counter-clockwise and simple)."""
    out = subject
    ax, ay = clipper[-1]
    for bx, by in clipper:
        if not out:
            return 0.0
        ex, ey = bx - ax, by - ay
        poly, out = out, []
        px, py = poly[-1]
        ps = ex * (py - ay) - ey * (px - ax)
        for qx, qy in poly:
            qs = ex * (qy - ay) - ey * (qx - ax)
            if (qs >= 0.0) != (ps >= 0.0):
                t = ps / (ps - qs)
                out.append((px + t * (qx - px), py + t * (qy - py)))
            if qs >= 0.0:
                out.append((qx, qy))
            px, py, ps = qx, qy, qs
        ax, ay = bx, by
    return _signed_area(out) if len(out) >= 3 else 0.0


class FaceOverlaps:
    """Which panels on face ``face`` of ``pattern``'s target share more than
    ``min_area`` (see the module docstring): :meth:`decide` the pairs."""

    def __init__(self, pattern: "Pattern", face: str, min_area: float):
        self.pattern = pattern
        self.min_area = min_area
        self.frame = pattern.solid.frame(face)
        self._frame = [np.asarray(a).tolist() for a in self.frame[:3]]
        self._approx: dict[int, tuple[list[tuple[float, float]], float, tuple[float, float, float, float]]] = {}
        self._perimeter: dict[int, float] = {}
        self._convex_cache: dict[int, float | None] = {}
        self._fan_cache: dict[int, list[list[tuple[float, float]]] | None] = {}

    def _panel(self, i: int) -> tuple[list[tuple[float, float]], float, tuple[float, float, float, float]]:
        """Panel ``i``'s outline in the face frame (counter-clockwise, plain
        floats), its error bound and its box."""
        got = self._approx.get(i)
        if got is None:
            (o0, o1, o2), (u0, u1, u2), (w0, w1, w2) = self._frame
            (m00, m01, _, m03), (m10, m11, _, m13), (m20, m21, _, m23), _ = self.pattern.motions[i].tolist()
            t0, t1, t2 = m03 - o0, m13 - o1, m23 - o2
            # the face-frame coordinates as one affine map of the flat points
            ax, bx, cx = u0 * m00 + u1 * m10 + u2 * m20, u0 * m01 + u1 * m11 + u2 * m21, u0 * t0 + u1 * t1 + u2 * t2
            ay, by, cy = w0 * m00 + w1 * m10 + w2 * m20, w0 * m01 + w1 * m11 + w2 * m21, w0 * t0 + w1 * t1 + w2 * t2
            flat = flat_points(self.pattern, i)
            pts = [(ax * x + bx * y + cx, ay * x + by * y + cy) for x, y in flat]
            if _signed_area(pts) < 0:
                pts.reverse()
            xs, ys = [p[0] for p in pts], [p[1] for p in pts]
            box = (min(xs), min(ys), max(xs), max(ys))
            fxs, fys = [p[0] for p in flat], [p[1] for p in flat]
            size = (max(-box[0], box[2], -box[1], box[3]) + max(-min(fxs), max(fxs)) + max(-min(fys), max(fys))
                    + abs(m03) + abs(m13) + abs(m23) + abs(o0) + abs(o1) + abs(o2) + 1.0)
            got = (pts, 1e-12 * size, box)  # err: far above numpy's rounding of the same map, term by term
            self._approx[i] = got
        return got

    def _length(self, i: int) -> float:
        """The perimeter of panel ``i``'s outline (computed once)."""
        if i not in self._perimeter:
            pts = self._panel(i)[0]
            self._perimeter[i] = sum(math.hypot(x - px, y - py) for (px, py), (x, y) in zip(pts[-1:] + pts[:-1], pts))
        return self._perimeter[i]

    def _convex(self, i: int) -> float | None:
        """:func:`_convex` of panel ``i``'s outline (computed once)."""
        if i not in self._convex_cache:
            pts, err, *_ = self._panel(i)
            self._convex_cache[i] = _convex(pts, err)
        return self._convex_cache[i]

    def _fan(self, i: int) -> list[list[tuple[float, float]]] | None:
        """:func:`_fan` of panel ``i``'s outline (computed once)."""
        if i not in self._fan_cache:
            pts, err, *_ = self._panel(i)
            self._fan_cache[i] = _fan(pts, err)
        return self._fan_cache[i]

    def quick(self, i: int, j: int) -> bool | None:
        """Whether ``i`` and ``j`` overlap by more than ``min_area`` when that is
        sure, else None (the kernel decides)."""
        pi, ei, bi = self._panel(i)
        pj, ej, bj = self._panel(j)
        gap = 2.0 * (ei + ej)
        if bi[0] > bj[2] + gap or bj[0] > bi[2] + gap or bi[1] > bj[3] + gap or bj[1] > bi[3] + gap:
            return False  # the kernel's boxes are apart too
        size = max(abs(v) for v in (*bi, *bj)) + 1.0
        li, lj = self._length(i), self._length(j)
        band = 1e-8 * size * (li + lj) + 1e-12 * size * size + 4.0 * (ei + ej) * (li + lj)
        di, dj = self._convex(i), self._convex(j)
        if di is not None and dj is not None:
            area = _clip_area(pj, pi)
            band += di
        else:  # both simple (star-shaped): one's fan triangles clip the other, area by area
            fi = self._fan(i) if dj is not None or self._fan(j) is not None else None
            if fi is None:
                return None
            area, band = 0.0, band + 1e-12 * size * size * len(fi)
            for tri in fi:
                area += _clip_area(pj, tri)
                if area >= 2.0 * self.min_area + band:
                    return True
        if area >= 2.0 * self.min_area + band:
            return True
        if area <= 0.5 * self.min_area - band:
            return False
        return None

    def outline(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Panel ``i``'s outline in the face frame as the kernel gets it (numpy,
        counter-clockwise, no bulges): what :func:`stack_depths` always used."""
        return face_outline(self.pattern.motions[i], self.pattern.panel_outline(i, PER_ARC), self.frame)

    def decide(self, pairs: list[tuple[int, int]]) -> set[tuple[int, int]]:
        """The pairs among ``pairs`` that overlap by more than ``min_area``."""
        over, rest = set(), []
        for i, j in pairs:
            got = self.quick(i, j)
            if got is None:
                rest.append((i, j))
            elif got:
                over.add((i, j))
        if rest:
            from cartonist.kernel.occ import overlapping_pairs

            outlines = {k: self.outline(k) for pair in rest for k in pair}
            over.update((i, j) for i, j, _ in overlapping_pairs(outlines, rest, self.min_area))
        return over
