"""The cavity's face planes, as the board layout uses them, and panels kept inside them.

:func:`face_planes` gives a solid's face planes in the forms
:mod:`cartonist.layout.board` works with, kept per solid (a solid is
immutable, and the designs of one box share theirs). :func:`clip_to_cavity`
is the guard of rule 2 there: a panel's moved polygon kept inside the cavity
across every box edge it has no run on. It works on a board layout in the
making (``_Layout`` of :mod:`cartonist.layout.board`): its pattern, levels
(``lv``, ``innermost``) and the faces across each panel's runs (``run_faces``).
"""

from __future__ import annotations

import math
import weakref

import numpy as np

from cartonist.layout.offset import clipped_points, dot3, exceeds

#: a panel is not clipped against a neighbouring face's plane closer than this to its own (degrees)
CLIP_MIN_ANGLE = 30.0

__all__ = ["CLIP_MIN_ANGLE", "FacePlanes", "clip_to_cavity", "face_planes"]


class FacePlanes:
    """A solid's face planes: per face its plane ``(normal, d)`` (``n . x = d`` on
    it), the normal as floats and its neighbours; all planes at once
    (``normal_matrix``, 3 x faces, and ``offsets``); and the planes a panel on a
    face may be clipped at (:meth:`across`). ``tol`` is the patterns' tolerance."""

    def __init__(self, solid, tol: float) -> None:
        self.solid, self.tol = solid, tol
        self.planes = {f: solid.plane(f) for f in solid.names}
        self.normals = {f: tuple(n.tolist()) for f, (n, _d) in self.planes.items()}  # as floats
        self.neighbours = {f: solid.neighbours(f) for f in solid.names}
        self.faces = list(self.planes)
        self.normal_matrix = np.array([self.planes[f][0] for f in self.faces]).T
        self.offsets = np.array([self.planes[f][1] for f in self.faces])
        self._across: dict[str, list] = {}

    def across(self, face: str) -> list:
        """The planes of ``face``'s neighbours that :func:`clip_to_cavity` may clip
        its panels at: ``(g, normal, normal as floats, d, cos)`` of each face ``g``
        (in neighbour order) not within :data:`CLIP_MIN_ANGLE` of ``face`` whose
        plane bounds it (every corner of ``face`` on its inner side: not so for a
        non-convex face, an L-shaped side across a step's tread)."""
        got = self._across.get(face)
        if got is None:
            nf = self.normals[face]
            lim = math.cos(math.radians(CLIP_MIN_ANGLE))
            got = []
            for g in self.neighbours[face]:
                ng_f = self.normals[g]
                cos = dot3(ng_f, nf)
                if abs(cos) > lim:
                    continue
                if self.solid.reach_beyond(face, g) > 10 * self.tol:
                    continue  # g's plane does not bound this face (a stepped side's upper part lies beyond the tread's)
                ng, dg = self.planes[g]
                got.append((g, ng, ng_f, dg, cos))
            self._across[face] = got
        return got


_KEPT: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # solid -> its FacePlanes


def face_planes(solid, tol: float) -> FacePlanes:
    """The :class:`FacePlanes` of ``solid`` for tolerance ``tol`` (made once per solid)."""
    got = _KEPT.get(solid)
    if got is None or got.tol != tol:
        got = _KEPT[solid] = FacePlanes(solid, tol)
    return got


def clip_to_cavity(lay, i: int, xy: list, bulges: list[float]) -> tuple[list, list[float], str | None]:
    """Panel ``i``'s moved polygon (its points ``xy`` as pairs of floats, and so
    returned) kept inside the cavity across every box edge it has no run on: a
    corner that only touched such an edge (a 123-lock flap's, on a diagonal)
    would otherwise poke into the board standing there. The polygon, its bulges,
    and the face across the edge where the clip left nothing of the panel (the
    polygon then has fewer than 3 points), else None.

    The plane across is offset by the boards standing on it (the inside of the
    innermost), and a plane within :data:`CLIP_MIN_ANGLE` of the panel's own
    face is not clipped against: there the boards run on round a shallow bend
    (a rounded corner's strips) and a board or two of level moves the line by
    several millimetres, which would cut away a whole tooth.
    """
    if any(bulges):  # arcs are kept whole; they lie inside faces
        return xy, bulges, None
    pat = lay.pattern
    on = lay.run_faces[i]
    planes = [c for c in face_planes(pat.solid, lay.tol).across(pat.panels[i].face) if c[0] not in on]
    if not planes:
        return xy, bulges, None
    m = np.asarray(pat.motions[i], float)
    rows = m[:3].tolist()
    move = [r[3] for r in rows]
    limit = 10 * lay.tol
    size = max([abs(x) + abs(y) for x, y in xy], default=0.0)
    for g, ng, ng_f, dg, cos in planes:
        b = float(dot3(ng_f, move) - dg - lay.innermost.get(g, 0.0) + lay.lv[i] * cos)
        # the plane's normal in the panel's flat: m[:3, :2].T @ ng, here in plain floats
        n0, n1, n2 = ng_f
        a_f = (rows[0][0] * n0 + rows[1][0] * n1 + rows[2][0] * n2, rows[0][1] * n0 + rows[1][1] * n1 + rows[2][1] * n2)
        beyond = exceeds(xy, a_f, b, limit, size)
        a = None
        if beyond is None:  # too close to call in plain floats: as numpy has it
            a = m[:3, :2].T @ ng
            beyond = float((np.array(xy, float).reshape(-1, 2) @ a + b).max()) > limit
        if not beyond:
            continue
        if a is None:
            a = m[:3, :2].T @ ng
        xy = clipped_points(np.array(xy, float).reshape(-1, 2), xy, a, b, lay.tol)
        bulges = [0.0] * len(xy)
        if len(xy) < 3:
            return xy, bulges, g
        size = max([abs(x) + abs(y) for x, y in xy], default=0.0)
    return xy, bulges, None
