"""build123d views of Cartonist geometry (sketches, faces, assemblies)."""

from __future__ import annotations

import numpy as np
from build123d import Edge, Face, Vector, Wire

from ..outline import Outline, arc_midpoint


def outline_face(outline: Outline | tuple, bulges=None, z: float = 0.0) -> Face:
    """A build123d ``Face`` from an outline (points with DXF-style bulges)."""
    if isinstance(outline, Outline):
        pts, bls = np.array(outline.points), outline.bulges
    else:
        pts, bls = np.asarray(outline, float), bulges
    edges = []
    n = len(pts)
    for i in range(n):
        a, b = pts[i], pts[(i + 1) % n]
        va, vb = Vector(float(a[0]), float(a[1]), z), Vector(float(b[0]), float(b[1]), z)
        if bls[i]:
            m = arc_midpoint(a, b, float(bls[i]))
            edges.append(Edge.make_three_point_arc(va, Vector(float(m[0]), float(m[1]), z), vb))
        else:
            edges.append(Edge.make_line(va, vb))
    return Face(Wire(edges))
