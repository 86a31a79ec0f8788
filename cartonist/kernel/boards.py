"""OCC solids of a carton's boards and bends, and the board audit.

:func:`board_shapes` turns :mod:`cartonist.layout.thick` into OCC solids at
any fold state; :func:`board_problems` is the audit of the folded carton made
of them: no two solids share volume, the cavity (the box asked for) is clear
of every board, and every face of the cavity is touched by a board. Raw OCP,
as :mod:`.occ`.
"""

from __future__ import annotations

import numpy as np
from OCP.Bnd import Bnd_Box
from OCP.BRepAlgoAPI import BRepAlgoAPI_Common
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepBuilderAPI import (
    BRepBuilderAPI_MakeEdge,
    BRepBuilderAPI_MakeFace,
    BRepBuilderAPI_MakePolygon,
    BRepBuilderAPI_MakeWire,
    BRepBuilderAPI_Sewing,
    BRepBuilderAPI_Transform,
)
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepGProp import BRepGProp
from OCP.BRepPrimAPI import BRepPrimAPI_MakePrism
from OCP.GC import GC_MakeArcOfCircle
from OCP.gp import gp_Pnt, gp_Trsf, gp_Vec
from OCP.GProp import GProp_GProps
from OCP.ShapeFix import ShapeFix_Solid
from OCP.TopAbs import TopAbs_SHELL
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Shape

from cartonist.kernel.occ import face_from_outline
from cartonist.layout.thick import Bend, bends, board_outline

__all__ = ["board_shapes", "board_problems", "bend_shape", "volume"]


def _trsf(m: np.ndarray) -> gp_Trsf:
    tr = gp_Trsf()
    tr.SetValues(*(float(x) for x in np.asarray(m)[:3, :].ravel()))
    return tr


def _pnt(p) -> gp_Pnt:
    return gp_Pnt(float(p[0]), float(p[1]), float(p[2]))


def volume(shape: TopoDS_Shape) -> float:
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props)
    return float(props.Mass())


def _board(pattern, i: int, m: np.ndarray) -> TopoDS_Shape:
    pts, bulges = board_outline(pattern, i)
    face = face_from_outline(pts, bulges)
    prism = BRepPrimAPI_MakePrism(face, gp_Vec(0.0, 0.0, -pattern.caliper)).Shape()
    return BRepBuilderAPI_Transform(prism, _trsf(m), True).Shape()


def bend_shape(b: Bend, t: float) -> TopoDS_Shape:
    """An OCC solid of bend ``b`` in board ``t``."""
    p_in, p_out, c_out, c_in = b.section
    if b.closed or b.on_surface:  # part-folded, a flat fold's bend is the sector about its hinge too
        apex, p_out, c_out = (p_out, p_in, c_in) if b.valley else (p_in, p_out, c_out)
        d1, d2 = p_out - apex, c_out - apex
        mid = d1 / np.linalg.norm(d1) + d2 / np.linalg.norm(d2)
        if np.linalg.norm(mid) < 1e-6 and b.bulge is not None:  # a half-round: its two sides opposite
            mid = b.bulge
        mid = apex + t * mid / np.linalg.norm(mid)
        wire = BRepBuilderAPI_MakeWire()
        wire.Add(BRepBuilderAPI_MakeEdge(_pnt(apex), _pnt(p_out)).Edge())
        arc = GC_MakeArcOfCircle(_pnt(p_out), _pnt(mid), _pnt(c_out)).Value()
        wire.Add(BRepBuilderAPI_MakeEdge(arc).Edge())
        wire.Add(BRepBuilderAPI_MakeEdge(_pnt(c_out), _pnt(apex)).Edge())
        face = BRepBuilderAPI_MakeFace(wire.Wire(), True).Face()
    else:
        poly = BRepBuilderAPI_MakePolygon()
        for q in (p_in, p_out, c_out, c_in):
            poly.Add(_pnt(q))
        poly.Close()
        face = BRepBuilderAPI_MakeFace(poly.Wire(), True).Face()
    d = b.end - b.start
    return BRepPrimAPI_MakePrism(face, gp_Vec(float(d[0]), float(d[1]), float(d[2]))).Shape()


def board_shapes(pattern, motions: np.ndarray | None = None, closed: bool = True) -> list[tuple[str, TopoDS_Shape]]:
    """Every board and bend as ``(name, solid)`` under ``motions`` (default:
    the closed carton). ``closed`` draws bends as sectors (the folded state)."""
    mot = np.array(pattern.motions if motions is None else motions, float)
    out = [(p.name, _board(pattern, i, mot[i])) for i, p in enumerate(pattern.panels)]
    for b in bends(pattern, mot, closed):
        out.append((f"bend_{pattern.panels[b.panel].name}", bend_shape(b, pattern.caliper)))
    return out


def _bbox(shape: TopoDS_Shape) -> np.ndarray:
    box = Bnd_Box()
    BRepBndLib.Add_s(shape, box)
    return np.array(box.Get())


def _cavity(solid, open_faces) -> TopoDS_Shape:
    sew = BRepBuilderAPI_Sewing(1e-7 * solid.size)
    for name in solid.names:
        poly = BRepBuilderAPI_MakePolygon()
        for c in solid.face(name):
            poly.Add(_pnt(c))
        poly.Close()
        sew.Add(BRepBuilderAPI_MakeFace(poly.Wire(), True).Face())
    sew.Perform()
    shell = TopoDS.Shell_s(TopExp_Explorer(sew.SewedShape(), TopAbs_SHELL).Current())
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeSolid

    fix = ShapeFix_Solid(BRepBuilderAPI_MakeSolid(shell).Solid())
    fix.Perform()
    return fix.Solid()


def _face(corners) -> TopoDS_Shape:
    poly = BRepBuilderAPI_MakePolygon()
    for c in corners:
        poly.Add(_pnt(c))
    poly.Close()
    return BRepBuilderAPI_MakeFace(poly.Wire(), True).Face()


def board_problems(pattern, touch: float = 1e-3, share: float = 1e-6) -> list[str]:
    """The board audit of the folded carton (empty when it passes).

    * no two solids (boards and bends) share more than ``share`` x the
      cavity's volume;
    * the cavity is clear of every solid (same bound);
    * every closed face of the cavity has a board within ``touch`` mm.
    """
    from OCP.BRepCheck import BRepCheck_Analyzer

    shapes = board_shapes(pattern)
    solid = pattern.solid
    out = [f"{name} is not a valid solid" for name, s in shapes if not BRepCheck_Analyzer(s).IsValid()]
    cavity = _cavity(solid, pattern.design.open_faces)
    cav_vol = abs(volume(cavity))
    limit = share * cav_vol
    boxes = [_bbox(s) for _, s in shapes]
    eps = 1e-9 * solid.size
    for a in range(len(shapes)):
        for b in range(a + 1, len(shapes)):
            ba, bb = boxes[a], boxes[b]
            if np.any(ba[3:] < bb[:3] - eps) or np.any(bb[3:] < ba[:3] - eps):
                continue
            v = volume(BRepAlgoAPI_Common(shapes[a][1], shapes[b][1]).Shape())
            if v > limit:
                out.append(f"{shapes[a][0]} and {shapes[b][0]} share {v:.3g} mm^3")
    lo, hi = solid.bbox
    for name, s in shapes:
        bx = _bbox(s)
        if np.any(bx[3:] < lo - eps) or np.any(hi < bx[:3] - eps):
            continue
        v = volume(BRepAlgoAPI_Common(cavity, s).Shape())
        if v > limit:
            out.append(f"{name} enters the cavity by {v:.3g} mm^3")
    for f in solid.names:
        if f in pattern.design.open_faces:
            continue
        face = _face(solid.face(f))
        best = min(_distance(face, s) for _, s in shapes)
        if best > touch:
            out.append(f"no board within {touch:g} mm of the cavity's {f} (nearest {best:.3g} mm)")
    return out


def _distance(a: TopoDS_Shape, b: TopoDS_Shape) -> float:
    d = BRepExtrema_DistShapeShape(a, b)
    d.Perform()
    return float(d.Value()) if d.IsDone() else float("inf")
