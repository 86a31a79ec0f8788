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
    boards' printed sides meet."""

    panel: int  # the child panel of the crease
    start: np.ndarray  # 3D, on the parent's inside corner line
    end: np.ndarray
    section: np.ndarray  # (4, 3): parent inside, parent outside, child outside, child inside (at start)
    closed: bool
    valley: bool = False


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
        out.append(Bend(c, p_in, end, np.array([p_in, p_out, c_out, c_in]), closed, p.fold_angle < 0))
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
