"""OCC booleans on flat outlines: overlap certificates and coverage areas.

Raw OCP calls (no build123d) keep each face to a fraction of a millisecond.
Outlines are 2D points with DXF-style bulges; arcs become true circular edges.
"""

from __future__ import annotations

import numpy as np
from OCP.BRepAlgoAPI import BRepAlgoAPI_Common, BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
from OCP.BRepGProp import BRepGProp
from OCP.GC import GC_MakeArcOfCircle
from OCP.gp import gp_Pnt
from OCP.GProp import GProp_GProps
from OCP.TopoDS import TopoDS_Shape
from OCP.TopTools import TopTools_ListOfShape

from cartonist.model.outline import arc_midpoint, path_bounds


def face_from_outline(points: np.ndarray, bulges) -> TopoDS_Shape:
    """A planar OCC face (z = 0) from a closed outline with bulges."""
    wire = BRepBuilderAPI_MakeWire()
    n = len(points)
    for i in range(n):
        a = points[i]
        b = points[(i + 1) % n]
        pa = gp_Pnt(float(a[0]), float(a[1]), 0.0)
        pb = gp_Pnt(float(b[0]), float(b[1]), 0.0)
        if bulges[i]:
            m = arc_midpoint(a, b, float(bulges[i]))
            arc = GC_MakeArcOfCircle(pa, gp_Pnt(float(m[0]), float(m[1]), 0.0), pb).Value()
            wire.Add(BRepBuilderAPI_MakeEdge(arc).Edge())
        else:
            wire.Add(BRepBuilderAPI_MakeEdge(pa, pb).Edge())
    return BRepBuilderAPI_MakeFace(wire.Wire(), True).Face()


def area(shape: TopoDS_Shape) -> float:
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(shape, props)
    return float(props.Mass())


def common_area(a: TopoDS_Shape, b: TopoDS_Shape) -> float:
    """Area of the intersection of two planar faces."""
    op = BRepAlgoAPI_Common(a, b)
    return area(op.Shape())


def union(faces: list[TopoDS_Shape]) -> TopoDS_Shape:
    """Fuse faces into one shape (general fuse of all arguments at once)."""
    if len(faces) == 1:
        return faces[0]
    args = TopTools_ListOfShape()
    args.Append(faces[0])
    tools = TopTools_ListOfShape()
    for f in faces[1:]:
        tools.Append(f)
    op = BRepAlgoAPI_Fuse()
    op.SetArguments(args)
    op.SetTools(tools)
    op.Build()
    return op.Shape()


def uncovered_area(target: TopoDS_Shape, faces: list[TopoDS_Shape]) -> float:
    """Area of ``target`` not covered by the union of ``faces``."""
    if not faces:
        return area(target)
    op = BRepAlgoAPI_Cut(target, union(faces))
    return area(op.Shape())


def overlapping_pairs(outlines, candidates, min_area: float) -> list[tuple[int, int, float]]:
    """Pairs among ``candidates`` whose faces share more than ``min_area``.

    Straight outlines (no bulges) are intersected as polygons (shapely, exact
    for polygons and some 20 times faster than an OCC boolean); an outline
    with arcs, or one shapely finds invalid, goes through OCC. Pairs whose
    bounding boxes (arcs included) are apart are not intersected at all.

    Args:
        outlines: per panel ``(points, bulges)``.
        candidates: index pairs to test.
        min_area: area below which a common part counts as touching.
    """
    faces: dict[int, TopoDS_Shape] = {}
    polys: dict[int, object] = {}
    boxes: dict[int, list[float]] = {}
    shapes: dict[int, tuple[np.ndarray, bool]] = {}  # per panel: its points as floats, and whether it has arcs
    out = []
    for i, j in candidates:
        for k in (i, j):
            if k not in boxes:
                pts, bulges = np.asarray(outlines[k][0], float), outlines[k][1]
                arcs = any(bulges)
                shapes[k] = (pts, arcs)
                boxes[k] = _outline_box(pts, bulges, arcs)
        bi, bj = boxes[i], boxes[j]
        if bi[0] > bj[2] or bj[0] > bi[2] or bi[1] > bj[3] or bj[1] > bi[3]:
            continue
        for k in (i, j):  # a polygon only for a straight panel whose box meets another's
            if k not in polys:
                pts, arcs = shapes[k]
                polys[k] = None if arcs else _polygon(pts)
        pi, pj = polys[i], polys[j]
        if pi is not None and pj is not None:
            a = float(pi.intersection(pj).area)  # type: ignore[attr-defined]
        else:
            for k in (i, j):
                if k not in faces:
                    faces[k] = face_from_outline(*outlines[k])
            a = common_area(faces[i], faces[j])
        if a > min_area:
            out.append((i, j, a))
    return out


def _outline_box(pts: np.ndarray, bulges, arcs: bool) -> list[float]:
    """``[xmin, ymin, xmax, ymax]`` of an outline: its corners' box, or when it
    has ``arcs``, its exact box (:func:`~cartonist.model.outline.path_bounds`)."""
    if arcs:
        return list(path_bounds(pts.tolist(), bulges, True))
    return np.concatenate([pts.min(axis=0), pts.max(axis=0)]).tolist()


def _polygon(points: np.ndarray):
    """A valid shapely polygon of a straight outline, or None (invalid)."""
    from shapely.geometry import Polygon

    poly = Polygon(points)
    return poly if poly.is_valid else None
