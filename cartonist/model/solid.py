"""The target solid a carton closes onto: named planar faces.

A cuboid box is the common case (:meth:`Solid.box`), but retargeted cartons
close onto other polyhedra: a frustum, a slanted top, an L-shaped step, a bowed
wall made of narrow strips. Each face is a planar polygon with its corners
counter-clockwise seen from outside. Two faces are neighbours when they share
an edge; an edge of a face with no neighbour is *free* (an open container's
rim).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache, wraps

import numpy as np

from cartonist.errors import CartonistError
from cartonist.model.box import FACES, Dims, face_corners
from cartonist.model.frozen import frozen_tree


def _memo(method):
    """Cache a method's results on the (immutable) solid, per argument tuple."""
    name = method.__name__

    @wraps(method)
    def cached(self, *args):
        store = self._memo_store
        key = (name, args)
        if key not in store:
            store[key] = frozen_tree(method(self, *args))
        return store[key]

    return cached


@dataclass(frozen=True, eq=False)
class Solid:
    """Named planar faces, each an (n, 3) array of corners, CCW from outside."""

    names: tuple[str, ...]
    corners: tuple[np.ndarray, ...]
    #: for split faces, the box face each came from (name -> original)
    origin: tuple[tuple[str, str], ...] = ()

    @staticmethod
    def box(dims: Dims) -> "Solid":
        """The cuboid [0, L] x [0, W] x [0, H] with the six box faces."""
        return _box(dims.as_tuple())

    # -- basic queries ---------------------------------------------------
    @cached_property
    def _memo_store(self) -> dict:
        return {}

    @cached_property
    def _index(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.names)}

    def face(self, name: str) -> np.ndarray:
        try:
            return self.corners[self._index[name]]
        except KeyError:
            raise CartonistError(f"the target has no face {name!r}") from None

    def has(self, name: str) -> bool:
        return name in self._index

    def source_of(self, name: str) -> str:
        """The box face a (possibly split) face came from."""
        return dict(self.origin).get(name, name)

    @cached_property
    def size(self) -> float:
        pts = np.vstack(self.corners)
        return float((pts.max(axis=0) - pts.min(axis=0)).max())

    @property
    def tol(self) -> float:
        return 1e-6 * self.size

    @cached_property
    def bbox(self) -> tuple[np.ndarray, np.ndarray]:
        pts = np.vstack(self.corners)
        return pts.min(axis=0), pts.max(axis=0)

    @_memo
    def normal(self, name: str) -> np.ndarray:
        """Outward unit normal (Newell's method)."""
        return _newell(self.face(name))

    @_memo
    def plane(self, name: str) -> tuple[np.ndarray, float]:
        """The plane of a face: its outward unit normal ``n`` and ``d = n . corner 0``."""
        n = self.normal(name)
        return n, float(n @ self.face(name)[0])

    @_memo
    def reach_beyond(self, name: str, other: str) -> float:
        """How far the face ``name`` reaches out beyond the plane of ``other`` (its
        corners' largest distance out from it; at most 0 when that plane bounds it)."""
        n, d = self.plane(other)
        return float((np.asarray(self.face(name), float) @ n).max() - d)

    @_memo
    def frame(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Origin (corner 0), u (along edge 0), v and outward normal of a face."""
        c = self.face(name)
        n = self.normal(name)
        u = c[1] - c[0]
        u = u / np.linalg.norm(u)
        return c[0], u, np.cross(n, u), n

    @_memo
    def polygon_2d(self, name: str) -> np.ndarray:
        """The face's corners in its own (u, v) frame."""
        o, u, v, _ = self.frame(name)
        rel = self.face(name) - o
        return np.column_stack([rel @ u, rel @ v])

    @cached_property
    def area(self) -> float:
        """Total surface area of the faces."""
        return float(sum(_area_3d(c) for c in self.corners))

    @_memo
    def face_area(self, name: str) -> float:
        return _area_3d(self.face(name))

    # -- adjacency -------------------------------------------------------
    @cached_property
    def _edges(self) -> dict[tuple[str, str], int]:
        """(face, neighbour) -> index i of the face's edge corner i -> i+1."""
        tol = 1e-9 * self.size
        out: dict[tuple[str, str], int] = {}
        for a, ca in zip(self.names, self.corners):
            for i in range(len(ca)):
                p, q = ca[i], ca[(i + 1) % len(ca)]
                for b, cb in zip(self.names, self.corners):
                    if b == a:
                        continue
                    for j in range(len(cb)):
                        r, s = cb[j], cb[(j + 1) % len(cb)]
                        if np.linalg.norm(p - s) <= tol and np.linalg.norm(q - r) <= tol:
                            if (a, b) in out:
                                raise CartonistError(f"faces {a} and {b} share more than one edge")
                            out[(a, b)] = i
        return out

    @_memo
    def neighbours(self, name: str) -> tuple[str, ...]:
        """Faces sharing an edge with ``name``, in the face's edge order."""
        pairs = sorted(((i, b) for (a, b), i in self._edges.items() if a == name))
        return tuple(b for _, b in pairs)

    @cached_property
    def adjacent_pairs(self) -> tuple[tuple[str, str], ...]:
        seen = []
        for (a, b) in self._edges:
            if self._index[a] < self._index[b]:
                seen.append((a, b))
        return tuple(sorted(seen, key=lambda p: (self._index[p[0]], self._index[p[1]])))

    def edge_index(self, face: str, neighbour: str) -> int:
        try:
            return self._edges[(face, neighbour)]
        except KeyError:
            raise CartonistError(f"{face} and {neighbour} do not share an edge") from None

    @_memo
    def edge(self, face: str, neighbour: str) -> tuple[np.ndarray, np.ndarray]:
        """The shared edge's 3D end points, in ``face``'s counter-clockwise order."""
        c = self.face(face)
        i = self.edge_index(face, neighbour)
        return c[i], c[(i + 1) % len(c)]

    @_memo
    def edge_length(self, face: str, neighbour: str) -> float:
        a, b = self.edge(face, neighbour)
        return float(np.linalg.norm(b - a))

    @_memo
    def edge_depth(self, face: str, neighbour: str) -> float:
        """How far ``face`` reaches from its edge with ``neighbour`` (in its plane)."""
        a, b = self.edge(face, neighbour)
        d = (b - a) / np.linalg.norm(b - a)
        inward = np.cross(self.normal(face), d)
        return float(((self.face(face) - a) @ inward).max())

    @_memo
    def edge_end_faces(self, face: str, neighbour: str) -> tuple[str | None, str | None]:
        """Third faces at the edge's two ends, in the hinge frame's x order.

        A panel hung on this edge uses a frame whose x axis runs from the edge's
        end corner (in ``face``'s counter-clockwise order) to its start; the
        first face returned touches x = 0, the second x = length.
        """
        a, b = self.edge(face, neighbour)
        tol = 1e-9 * self.size
        out = []
        for point in (b, a):
            hit = None
            for other, c in zip(self.names, self.corners):
                if other in (face, neighbour):
                    continue
                if (np.linalg.norm(c - point, axis=1) <= tol).any():
                    hit = other
                    break
            out.append(hit)
        return out[0], out[1]

    @_memo
    def dihedral(self, face: str, neighbour: str) -> float:
        """Interior angle between two neighbouring faces, in degrees (90 in a box)."""
        n1, n2 = self.normal(face), self.normal(neighbour)
        a, b = self.edge(face, neighbour)
        d = (b - a) / np.linalg.norm(b - a)
        # the angle between the faces measured inside the solid
        in1 = np.cross(n1, d)  # into face, from the edge
        in2 = -np.cross(n2, d)  # into neighbour (its edge runs the other way)
        cos = float(np.clip(in1 @ in2, -1.0, 1.0))
        ang = math.degrees(math.acos(cos))
        # concave (reflex) edges: the neighbour turns outward from face's plane
        if float(in2 @ n1) > 1e-12:
            ang = 360.0 - ang
        return ang

    @_memo
    def fold_angle(self, face: str, neighbour: str) -> float:
        """How far a panel turns at this edge when folded: 180 - interior angle."""
        return 180.0 - self.dihedral(face, neighbour)

    def contains_point_on_face(self, name: str, p: np.ndarray, tol: float) -> bool:
        o, u, v, n = self.frame(name)
        rel = p - o
        if abs(rel @ n) > tol:
            return False
        return point_in_polygon_tol(np.array([rel @ u, rel @ v]), self.polygon_2d(name), tol)


@lru_cache(maxsize=4096)
def _box(d: tuple[float, float, float]) -> Solid:
    dims = Dims(*d)
    return Solid(FACES, tuple(face_corners(f, dims) for f in FACES))


def _newell(c: np.ndarray) -> np.ndarray:
    n = np.zeros(3)
    for i in range(len(c)):
        p, q = c[i], c[(i + 1) % len(c)]
        n += np.array([(p[1] - q[1]) * (p[2] + q[2]), (p[2] - q[2]) * (p[0] + q[0]), (p[0] - q[0]) * (p[1] + q[1])])
    return n / np.linalg.norm(n)


def _area_3d(c: np.ndarray) -> float:
    n = np.zeros(3)
    for i in range(len(c)):
        n += np.cross(c[i], c[(i + 1) % len(c)])
    return float(np.linalg.norm(n) / 2)


def point_in_polygon_tol(p: np.ndarray, poly: np.ndarray, tol: float) -> bool:
    """Inside, or within ``tol`` of the boundary."""
    x, y = p
    inside = False
    n = len(poly)
    for i in range(n):
        (x0, y0), (x1, y1) = poly[i], poly[(i + 1) % n]
        # distance to the edge
        d = np.array([x1 - x0, y1 - y0])
        t = float(np.clip(((x - x0) * d[0] + (y - y0) * d[1]) / max(d @ d, 1e-300), 0, 1))
        if math.hypot(x - x0 - t * d[0], y - y0 - t * d[1]) <= tol:
            return True
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            inside = not inside
    return inside
