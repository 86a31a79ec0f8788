"""The folded carton as boards: one prism per panel and one bend per crease.

For a pattern laid out for a board of caliper ``t`` (:mod:`.board`), each
panel's board is its flat outline with the strip of every crease taken off
(:func:`board_outline`), ``t`` thick below the printed side, placed by the
panel's motion. Each crease adds a bend (:func:`bends`): closed, a sector of
radius ``t`` about the inside corner, between the two boards' end faces;
part-folded, the hull of those end faces (a strip when flat). Pure numpy;
:mod:`cartonist.kernel.boards` makes OCC solids of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cartonist.layout.board import move_edges
from cartonist.model.board import is_flat_fold

__all__ = ["Bend", "board_outline", "bends"]


def board_outline(pattern, i: int) -> tuple[np.ndarray, tuple[float, ...]]:
    """Panel ``i``'s board outline in the flat: its outline less its crease strips."""
    pts = pattern.panel_points(i)
    p = pattern.panels[i]
    if not pattern.strips:
        return pts, p.bulges
    return move_edges(pts, p.bulges, [-w for w in pattern.strips[i]], pattern.tol)


@dataclass(frozen=True)
class Bend:
    """A bend along a crease: its start and end on the crease axis, and its
    cross-section, given as the apex and the two outer points (a sector of
    radius ``t`` when ``closed``, else the quadrilateral of the two end faces).
    Closed, the sector is about the inside corner; at a ``valley`` crease
    (folded the other way) it is about the outside corner, where the two
    boards' printed sides meet. A flat fold turns about a surface (rule 5 of
    :mod:`.board`), so its parent's and child's outside points are one."""

    panel: int  # the child panel of the crease
    start: np.ndarray  # 3D, on the parent's inside corner line
    end: np.ndarray
    section: np.ndarray  # (4, 3): parent inside, parent outside, child outside, child inside (at start)
    closed: bool
    valley: bool = False
    #: a flat fold's: the unit direction in which its half-round bulges once its two
    #: sides lie on each other (the sector is then a half-disc about their seam)
    bulge: np.ndarray | None = None

    @property
    def on_surface(self) -> bool:
        """Does the crease turn about a board surface (a flat fold), its two outside points one?"""
        return bool(np.linalg.norm(self.section[1] - self.section[2]) <= 1e-9)


def bends(pattern, motions: np.ndarray, closed: bool) -> list[Bend]:
    """The bends of every crease under ``motions`` (P, 4, 4)."""
    t = pattern.caliper
    if t <= 0 or not pattern.strips:
        return []
    out = []
    v = pattern.vertices
    for c, p in enumerate(pattern.panels):
        if p.parent is None:
            continue
        if closed and p.fold_angle == 0.0:  # a crease closed flat (a crash-lock's glue web) bends nowhere
            continue
        par = p.parent
        a, b = p.crease
        pa, pb = v[a], v[b]
        d = (pb - pa) / np.linalg.norm(pb - pa)
        n_out = np.array([d[1], -d[0]])  # from the parent towards the child
        lp = pattern.panels[par].vertices
        kp = next(k for k in range(len(lp)) if {lp[k], lp[(k + 1) % len(lp)]} == {a, b})
        w = pattern.strips[par][kp]
        mp, mc = motions[par], motions[c]

        def at(m, xy, z):
            return m[:3, :3] @ np.array([xy[0], xy[1], z]) + m[:3, 3]

        # the bend spans what both boards keep along the crease (a corner where two creases meet is
        # the end of both bends, not shared by them)
        lo, hi = 0.0, float(np.linalg.norm(pb - pa))
        for j, side in ((par, -1.0), (c, 1.0)):
            ext = _extent_on(board_outline(pattern, j)[0], pa + side * w * n_out, d, pattern.tol)
            if ext is None:
                lo, hi = 1.0, 0.0
                break
            lo, hi = max(lo, ext[0]), min(hi, ext[1])
        if hi - lo <= pattern.tol:
            continue
        a0, b0 = pa + lo * d, pa + hi * d
        p_in = at(mp, a0 - w * n_out, -t)
        p_out = at(mp, a0 - w * n_out, 0.0)
        c_in = at(mc, a0 + w * n_out, -t)
        c_out = at(mc, a0 + w * n_out, 0.0)
        end = at(mp, b0 - w * n_out, -t)
        flat = is_flat_fold(p.fold_angle)
        if flat and p.fold_angle > 0:  # folded onto the unprinted side: the seam is there
            p_in, p_out, c_out, c_in = p_out, p_in, c_in, c_out
            end = at(mp, b0 - w * n_out, 0.0)
        bulge = mp[:3, :2] @ n_out if flat else None
        if flat and not closed and np.linalg.norm(c_in - p_in) <= pattern.tol:
            continue  # a flat fold still flat has no bend yet
        out.append(Bend(c, p_in, end, np.array([p_in, p_out, c_out, c_in]), closed, p.fold_angle < 0 or flat, bulge))
    out.extend(_closure_bends(pattern, motions) if closed else [])
    return out


def _closure_bends(pattern, motions: np.ndarray) -> list[Bend]:
    """The half-round bends of the closure creases (a gusset's diagonal), closed:
    the two panels lie stacked, and the bend joins their end faces about the
    seam where their boards touch, along the length both boards have there.

    The two boards hang on different parents, so the points of the seam that the
    flat joins lie a few calipers apart along it (rule 5 of :mod:`.board`): the
    bend is placed by the boards' closed end faces, not by those points."""
    t, v, out = pattern.caliper, pattern.vertices, []
    for a, b, i, j in pattern.closures:
        pa, pb = v[a], v[b]
        d = (pb - pa) / np.linalg.norm(pb - pa)
        lp = pattern.panels[i].vertices
        k = lp.index(a)
        n_out = (1.0 if lp[(k + 1) % len(lp)] == b else -1.0) * np.array([d[1], -d[0]])  # out of panel i
        along = motions[i][:3, :2] @ d  # the seam's closed direction
        faces, spans = [], []
        for q in (i, j):
            ext = _extent_on(board_outline(pattern, q)[0], pa, d, pattern.tol)
            if ext is None:
                break
            m = motions[q]
            at = [m[:3, :3] @ np.array([*(pa + s * d), z]) + m[:3, 3] for s in ext for z in (0.0, -t)]
            faces.append((at[0], at[1]))  # a point of each face's line: printed, unprinted
            spans.append(sorted((float(at[0] @ along), float(at[2] @ along))))
        if len(spans) < 2:
            continue
        lo, hi = max(spans[0][0], spans[1][0]), min(spans[0][1], spans[1][1])
        if hi - lo <= pattern.tol:
            continue

        def on(x, e, along=along):  # the point of the line through x along the seam at e
            return x + (e - float(x @ along)) * along

        gap, si, sj = min((float(np.linalg.norm(on(x, 0.0) - on(y, 0.0))), p, q)
                          for p, x in enumerate(faces[0]) for q, y in enumerate(faces[1]))
        if gap > 10 * pattern.tol:
            continue  # not stacked (a state the folding sequence only passes through)
        seam = on(faces[0][si], lo)
        section = np.array([on(faces[0][1 - si], lo), seam, seam, on(faces[1][1 - sj], lo)])
        out.append(Bend(i, seam, on(faces[0][si], hi), section, True, True, motions[i][:3, :2] @ n_out))
    return out


def _extent_on(outline: np.ndarray, origin: np.ndarray, d: np.ndarray, tol: float) -> tuple[float, float] | None:
    """Where ``outline``'s edges lying on the line ``origin + s d`` run: (min s, max s)."""
    rel = outline - origin
    off = np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0])
    s = rel @ d
    m = len(outline)
    hits = [(s[k], s[(k + 1) % m]) for k in range(m) if off[k] <= 10 * tol and off[(k + 1) % m] <= 10 * tol]
    if not hits:
        return None
    return float(min(min(h) for h in hits)), float(max(max(h) for h in hits))


def outside_size(pattern) -> tuple[float, float, float]:
    """The closed carton's outside size along x, y and z (mm): the box its
    boards fill; the inside size at caliper 0."""
    lo, hi = outside_bounds(pattern)
    size = hi - lo
    return float(size[0]), float(size[1]), float(size[2])


def outside_bounds(pattern) -> tuple[np.ndarray, np.ndarray]:
    """The corners ``(lo, hi)`` of the box the closed carton's boards fill, in
    the box frame (the inside is ``[0, L] x [0, W] x [0, H]``)."""
    t = pattern.caliper
    pts = []
    for i in range(len(pattern.panels)):
        m = np.asarray(pattern.motions[i], float)
        outline = board_outline(pattern, i)[0] if t > 0 else pattern.panel_points(i)
        for z in ((0.0, -t) if t > 0 else (0.0,)):
            pts.append(outline @ m[:3, :2].T + z * m[:3, 2] + m[:3, 3])
    allp = np.vstack(pts)
    return allp.min(axis=0), allp.max(axis=0)


def inside_offsets(pattern, i: int) -> np.ndarray:
    """Per vertex of panel ``i``, the flat move onto its board's inside outline:
    back across the strips of the creased edges beside it (zeros at caliper 0)."""
    pts = pattern.panel_points(i)
    n = len(pts)
    out = np.zeros((n, 2))
    if not pattern.strips:
        return out
    s = np.asarray(pattern.strips[i], float)
    d = np.roll(pts, -1, axis=0) - pts
    u = d / np.linalg.norm(d, axis=1)[:, None]
    nrm = np.column_stack([u[:, 1], -u[:, 0]])  # outward
    for k in range(n):
        a = (k - 1) % n
        if s[a] == 0 and s[k] == 0:
            continue
        cross = u[a, 0] * u[k, 1] - u[a, 1] * u[k, 0]
        pa = -s[a] * nrm[a]
        pb = -s[k] * nrm[k]
        if abs(cross) < 1e-9:
            out[k] = pa if s[a] >= s[k] else pb
            continue
        t = ((pb - pa)[0] * u[k, 1] - (pb - pa)[1] * u[k, 0]) / cross
        out[k] = pa + t * u[a]
    return out
