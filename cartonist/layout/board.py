"""Board caliper in the geometry: the compensated dieline of any net.

The zero-thickness pattern of a design (every panel on its face of the
cavity, the box asked for) is turned into the pattern of a board of caliper
``t`` whose folded *inside* is that cavity. Five rules, applied to every
panel of every net and mechanism alike:

1. **Levels.** On each face the boards stack in the order the folding
   sequence brings them (:func:`cartonist.layout.stacking.stack_depths`,
   counting only boards that overlap). A board with ``k`` boards between it
   and the cavity has its inside surface ``k t`` out from the cavity face
   (:func:`board_levels`): a lid over its dust flaps is one board out, a wall
   over an inside glue lap too, a tongue over its lid two.
2. **Edges in cavity coordinates.** A panel keeps the cavity position of every
   edge inside its face (a tuck's sides, a dust flap's taper). An edge on a
   box edge ``f | g`` moves to the plane of ``g`` shifted out by ``e``:
   at a crease or slit, ``e`` is the level of the panel across, so the two
   inside surfaces meet at the *inside corner*; at a cut edge, ``e`` is as far
   as the boards across allow: flush with the outside of the outermost board
   there, but never into a board that reaches over this one (outer boards
   are placed first). Edges of one panel on one box edge share one line (the
   crease's, when the run has one), so no step of a caliper's size is cut.
3. **Bends.** A crease of fold angle ``a`` is a hinge about the crease line
   at the board's mid-plane; each side gets a strip of ``w = (t / 2) tan(a / 2)``
   beyond its inside corner (``t / 2`` at a square fold, as EngView's "a 90
   degree fold uses t/2 per side"), so the crease-to-crease size of a panel
   is its inside span plus ``t`` at two square creases. Folded, the two strips
   become the bend: a sector of inner radius 0 and outer radius ``t`` about
   the inside corner (:mod:`cartonist.kernel.boards`).
4. **Valleys.** At a valley (concave) crease, a step's riser on its tread,
   the board bends the other way: the printed sides meet at the outside
   corner and the bend is the sector about it. The same mid-plane hinge
   then ends each side's flat part ``2 w`` short of the inside corner (the
   cavity's reflex edge) before its strip ``w``, so a panel loses ``t``
   crease to crease at a square valley where it gains ``t`` at a square
   convex crease. A flap beside a valley stays on its parent's side of the
   valley's hinge line.
5. **Flat folds and closures** (a corner gusset). A crease folded flat (180
   degrees) turns about the surface its two sides fold onto, not the
   mid-plane, with no strip: the flap lies on its parent's board and the bend
   is a half-round of radius ``t`` beyond the crease. Its run is pulled back
   ``t`` inside the boards standing on the box edge, so that half-round stays
   clear of them, and the flap keeps to its parent's side of the parent's
   other creases. A closure crease (two panels that fold onto each other
   without hanging on each other: the fin's diagonal) is one line in the flat
   and, across the stack, in the closed carton: each side's edge moves out by
   half the flat gap their two crease chains leave; the bend is a half-round
   about the seam where the two boards touch. Both panels are cut square
   across the closure :data:`MIN_KNIFE` beyond the nearer of their ends at the
   corner where it begins (a relief, as dies have at a gusset's corner). Rigid
   boards cannot fold a thick gusset exactly: the outer layer wraps round the
   inner, so the flat points of the seam land ``5 t / sqrt(2)`` apart along it
   (at the least pull-backs); the model places the bend by the boards' end
   faces, and real board takes the difference up in the fin.

Laid out flat, each panel is its inside polygon shifted along the crease tree
(pure translations: every crease keeps its direction), with the strips added
on its creased runs; vertices shared by the two sides of a crease merge, and
where a crease's two sides end at different points the longer side is split
there (the rest is a cut). Folded, a panel turns about each crease's
mid-plane axis, so its inside surface lands on its face's plane at its level.

Pure numpy. ``t = 0`` returns the zero-thickness pattern itself.
"""

from __future__ import annotations

import gc
import math
from itertools import chain

import numpy as np

from cartonist.errors import CartonistError
from cartonist.layout.cavity import CLIP_MIN_ANGLE, clip_to_cavity, face_planes
from cartonist.layout.closures import close_closures, relieve_closures
from cartonist.layout.offset import clip_polygon, dot3, move_edges, moved_polygons, point_distance
from cartonist.layout.weld import on_unit_line, split_tees, unit_line, weld
from cartonist.model.board import crease_depth, is_flat_fold
from cartonist.model.frozen import frozen
from cartonist.model.transforms import apply, axes_rotations, hinge_axes

#: the shortest knife segment a die can have (mm)
MIN_KNIFE = 1.0

__all__ = ["CLIP_MIN_ANGLE", "CaliperError", "MIN_KNIFE", "board_levels", "compensate", "strip_width", "move_edges"]


class CaliperError(CartonistError):
    """A design whose geometry cannot (yet) be compensated for its board."""


def strip_width(t: float, angle_deg: float) -> float:
    """Half the flat length of a bend of fold angle ``angle_deg`` in board ``t``
    (none at a flat fold, which turns about a surface: rule 5)."""
    if is_flat_fold(angle_deg):
        return 0.0
    return 0.5 * t * math.tan(math.radians(abs(angle_deg)) / 2.0)


def board_levels(pattern, depth) -> tuple[int, ...]:
    """How many boards lie between each panel and the cavity (see the module doc),
    from the zero-thickness pattern's stack depths."""
    panels = pattern.panels
    top: dict[str, int] = {}
    for i, p in enumerate(panels):
        top[p.face] = max(top.get(p.face, 0), depth[i])
    return tuple(top[p.face] - depth[i] for i, p in enumerate(panels))


def compensate(pattern, caliper: float, depths):
    """The pattern of ``pattern``'s design in board of ``caliper`` mm (see the module doc).

    ``pattern`` is the design's zero-thickness layout, ``depths`` its stack
    depths (:attr:`~cartonist.layout.folding.FoldSequence.stack_depths`);
    ``caliper`` 0 returns it.

    The cyclic garbage collector is paused while it runs (it makes many small
    containers, none of them in a cycle): a collection in the middle of it would
    only walk them, and carry them into the older generations.

    Raises:
        CaliperError: for a crease that vanishes in so thick a board, or a panel
            left wholly outside the cavity.
    """
    t = float(caliper)
    if t == 0.0:
        return pattern
    collecting = gc.isenabled()
    gc.disable()
    try:
        return _compensate(pattern, t, depths)
    finally:
        if collecting:
            gc.enable()


def _compensate(pattern, t: float, depths):
    """:func:`compensate` in board ``t`` > 0."""
    from cartonist.layout.pattern import Pattern

    lay = _Layout(pattern, t, depths)
    V, loops, bulges = weld(lay.flat_pts, lay.flat_bulges, pattern.tol)
    from cartonist.layout.corners import chamfer_slivers, join_short_slits

    loops, bulges, V = chamfer_slivers(loops, bulges, V, MIN_KNIFE, pattern.tol)
    # a chamfer's new corner can land on a neighbour's edge beyond a crease's end
    # (a 123-lock flap beside its wall): split that edge there, so the two share
    # the piece as a slit instead of the outline running out and back along it
    loops, bulges = split_tees(V, loops, bulges, pattern.tol)
    join_short_slits(loops, bulges, V, [(c, p.parent, lay.crease_unit_line(c)) for c, p in enumerate(pattern.panels)
                                        if p.parent is not None], MIN_KNIFE, pattern.tol)
    used = sorted(set(chain.from_iterable(loops)))  # corners chamfered away leave unused vertices
    renum = [0] * len(V)
    for k, v in enumerate(used):
        renum[v] = k
    V = V[used]
    loops = [list(map(renum.__getitem__, lp)) for lp in loops]
    panels, strips = lay.creases(V, loops, bulges)
    motions = lay.motions(V, panels)
    xy = np.round(V, 9) + 0.0
    # Cut lines inside a panel (a tongue's slot) lie off every edge, so rule 2 keeps
    # their cavity position: they move with their panel's flat translation only.
    cuts = tuple(c.moved(lay.trans[c.panel]) for c in pattern.cuts)
    return Pattern(pattern.design, frozen(xy), tuple(panels), tuple(frozen(m) for m in motions),
                   pattern.layout_residual, caliper=t, levels=tuple(float(v) for v in lay.level),
                   strips=tuple(tuple(s) for s in strips), zero=pattern, cuts=cuts)


class _Layout:
    """Rules 1 to 5 of the module doc on the zero-thickness ``pattern``: levels,
    every edge's move, and each panel's flat polygon."""

    def __init__(self, pattern, t: float, depths) -> None:
        self.pattern, self.t = pattern, t
        self.tol = pattern.tol
        self.level = np.array(board_levels(pattern, depths), float) * t
        self.lv: list[float] = self.level.tolist()  # the same, as floats
        self.sizes = [len(p.vertices) for p in pattern.panels]
        self.all0 = pattern.vertices[[v for p in pattern.panels for v in p.vertices]]  # every panel's, in turn
        at = np.cumsum([0] + self.sizes).tolist()
        self.pts0 = [self.all0[a:b] for a, b in zip(at, at[1:])]  # each panel's polygon (as panel_points)
        all_xy = self.all0.tolist()
        self.xy0: list[list[list[float]]] = [all_xy[a:b] for a, b in zip(at, at[1:])]  # the same, as floats
        self.closed_of: dict[int, list[list[float]]] = {}  # per panel (as asked for), its closed corners
        self.face_planes = face_planes(pattern.solid, self.tol)
        self.planes = self.face_planes.planes  # (normal, d): n . x = d on face f
        self.normals = self.face_planes.normals  # as floats
        self.innermost: dict[str, float] = {}  # per face, the level of its innermost board
        for i, p in enumerate(pattern.panels):
            self.innermost[p.face] = min(self.innermost.get(p.face, self.lv[i]), self.lv[i])
        self.valleys = [c for c, p in enumerate(pattern.panels) if p.parent is not None and p.fold_angle < 0]
        self.strip = [strip_width(t, p.fold_angle) for p in pattern.panels]  # per panel, its crease's strip
        self._edges()
        self._runs()
        self._extensions()
        self._shifts()
        self._flat()

    # -- what each edge lies on ------------------------------------------------
    def _edges(self) -> None:
        pat = self.pattern
        self.other: dict[tuple[int, int], int] = {}  # (panel, edge) -> the panel across a shared edge
        shared: dict[tuple[int, int], list[tuple[int, int]]] = {}  # each edge, either way round -> (panel, edge)
        for i, p in enumerate(pat.panels):
            lp = p.vertices
            for k, (a, b) in enumerate(zip(lp, lp[1:] + lp[:1])):
                shared.setdefault((a, b) if a < b else (b, a), []).append((i, k))
        for owners in shared.values():
            if len(owners) == 2:
                (i, k), (j, q) = owners
                self.other[(i, k)], self.other[(j, q)] = j, i
        self.closure_panels = pat.closure_panels  # (panel, other_panel) of each closure crease
        self.crease_of: dict[tuple[int, int], int] = {}  # (panel, edge) -> the child panel of that crease
        for c, p in enumerate(pat.panels):
            if p.crease is not None:
                a, b = p.crease
                for i, k in shared.get((a, b) if a < b else (b, a), []):
                    self.crease_of[(i, k)] = c
        # per edge: its kind ("crease", "slit", "cut" or "inner") and the face g of its box edge f | g
        self.info: list[list[tuple[str, str | None]]] = []
        on_plane = self._on_planes()
        neighbours = self.face_planes.neighbours
        start = 0
        for i, p in enumerate(pat.panels):
            m = len(p.vertices)
            on_g: list[str | None] = [None] * m
            for g in neighbours[p.face]:
                both = on_plane[g][start:start + m]  # which edges have both ends on g's plane
                if any(both):
                    for kk in range(m):
                        if both[kk] and on_g[kk] is None:
                            on_g[kk] = g
            start += m
            row: list[tuple[str, str | None]] = []
            crease_of, other = self.crease_of, self.other
            for k in range(m):
                g = on_g[k]
                ik = (i, k)
                kind = ("crease" if ik in crease_of else "slit" if ik in other
                        else "cut" if g is not None else "inner")
                if g is None and kind in ("crease", "slit"):
                    across = pat.panels[other[ik]].face
                    g = None if across == p.face else across
                row.append((kind, g))
            self.info.append(row)

    def closed(self, i: int) -> list[list[float]]:
        """Panel ``i``'s closed corners (its motion applied to its zero-thickness polygon)."""
        got = self.closed_of.get(i)
        if got is None:
            got = self.closed_of[i] = apply(self.pattern.motions[i], self.pts0[i]).tolist()
        return got

    def _on_planes(self) -> dict[str, list[bool]]:
        """Per face, which edges (by their first corner, panel after panel) have both
        closed corners on its plane (within ``10 tol``): all planes in one product,
        kept where no corner lies near the limit (where two roundings could differ),
        else each plane as ``np.abs(corners @ n - d)`` has it."""
        # every panel's closed corners, panel after panel, elementwise (as apply's product
        # to within a few ulps, which the limits below keep from mattering)
        rot = np.array(self.pattern.motions, float)[np.repeat(np.arange(len(self.sizes)), self.sizes)]
        corners = rot[:, :3, 0] * self.all0[:, :1] + rot[:, :3, 1] * self.all0[:, 1:] + rot[:, :3, 3]
        nxt = np.arange(1, len(corners) + 1)
        at = 0
        for m in self.sizes:
            nxt[at + m - 1] = at
            at += m
        faces = self.face_planes.faces
        limit = 10 * self.tol
        far = np.abs(corners @ self.face_planes.normal_matrix - self.face_planes.offsets)
        if ((far > limit / 4) & (far < 4 * limit)).any():  # as each panel's closed corners have it, plane by plane
            corners = np.vstack([self.closed(i) for i in range(len(self.sizes))])
            far = np.array([np.abs(corners @ n - d) for n, d in (self.planes[f] for f in faces)]).T
        near = far <= limit
        return dict(zip(faces, (near & near[nxt]).T.tolist()))

    def _runs(self) -> None:
        """Runs: consecutive edges of one panel on one box edge."""
        self.runs: list[tuple[int, list[int], str]] = []  # (panel, edges, face across)
        self.run_faces: list[set[str]] = [set() for _ in self.info]  # per panel, the faces across its runs
        for i, row in enumerate(self.info):
            m = len(row)
            across = [g if kind != "inner" else None for kind, g in row]  # an inner edge lies on no box edge
            seen: set[int] = set()
            for k0 in range(m):
                g = across[k0]
                if k0 in seen or g is None:
                    continue
                start = k0
                while across[(start - 1) % m] == g and (start - 1) % m != k0:
                    start = (start - 1) % m
                ks: list[int] = []
                k = start
                while across[k] == g and len(ks) < m:  # round the whole loop at most
                    ks.append(k)
                    k = (k + 1) % m
                seen.update(ks)
                self.runs.append((i, ks, g))
                self.run_faces[i].add(g)

    def _extensions(self) -> None:
        """Rule 2: how far out each run's line lies (``e``) and its crease strip (``w``)."""
        pat, t, level, runs = self.pattern, self.t, self.lv, self.runs
        e_of = [0.0] * len(runs)
        w_of = [0.0] * len(runs)
        v_of = [0.0] * len(runs)  # a valley's pull-back: the flat part ends 2 w short of the inside corner
        fixed = [False] * len(runs)
        info, other, crease_of, panels = self.info, self.other, self.crease_of, pat.panels
        for r, (i, ks, g) in enumerate(runs):
            row = info[i]
            across = None  # the innermost level across the run's creases and slits
            kids = []  # the run's creases, by child
            for k in ks:
                kind = row[k][0]
                if kind == "crease" or kind == "slit":
                    e = level[other[(i, k)]]
                    if across is None or e < across:
                        across = e
                    if kind == "crease":
                        kids.append(crease_of[(i, k)])
            if across is not None:
                e_of[r] = across
                fixed[r] = True
                if kids:
                    angles = [panels[c].fold_angle for c in kids]
                    if all(is_flat_fold(a) for a in angles):  # rule 5: the bend stays inside the boards on g
                        e_of[r] = self.innermost.get(g, 0.0) - t
                    w_of[r] = max([self.strip[c] for c in kids])
                    if min(angles) < 0:  # rule 4: a valley
                        v_of[r] = 2.0 * w_of[r]
        if all(fixed):
            self.run_e, self.run_w, self.run_v = e_of, w_of, v_of
            return
        by_line: dict[frozenset, list[int]] = {}
        for r, (i, _ks, g) in enumerate(runs):
            by_line.setdefault(frozenset((panels[i].face, g)), []).append(r)
        ends: dict[int, tuple[list[float], list[float]]] = {}  # each run's closed end points, as asked for

        def end_points(r: int) -> tuple[list[float], list[float]]:
            got = ends.get(r)
            if got is None:
                i, ks, _g = runs[r]
                closed = self.closed(i)
                got = ends[r] = (closed[ks[0]], closed[(ks[-1] + 1) % len(closed)])
            return got

        def overlap(r: int, s: int) -> bool:
            (a0, a1), (b0, b1) = end_points(r), end_points(s)
            d = (a1[0] - a0[0], a1[1] - a0[1], a1[2] - a0[2])
            ell = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
            if ell <= self.tol:
                return False
            d = (d[0] / ell, d[1] / ell, d[2] / ell)
            ia = sorted((dot3(a0, d), dot3(a1, d)))
            ib = sorted((dot3(b0, d), dot3(b1, d)))
            return min(ia[1], ib[1]) - max(ia[0], ib[0]) > 10 * self.tol

        done = {r for r in range(len(runs)) if fixed[r]}
        for r in sorted((r for r in range(len(runs)) if not fixed[r]), key=lambda r: -level[runs[r][0]]):
            i, _ks, g = runs[r]
            boards = [s for s in by_line[frozenset((pat.panels[i].face, g))]
                      if runs[s][2] == pat.panels[i].face and overlap(r, s)]
            e = max((level[runs[s][0]] + t for s in boards), default=0.0)  # flush with the outermost
            for s in boards:
                reach = e_of[s] + (t if w_of[s] > 0 else 0.0)  # a creased run's bend reaches t out
                if s in done and reach > level[i] + 1e-9:
                    e = min(e, level[runs[s][0]])  # it reaches over this board: stop at its inside
            e_of[r] = e
            done.add(r)
        self.run_e, self.run_w, self.run_v = e_of, w_of, v_of

    def _shifts(self) -> None:
        """How far each edge moves in its panel's plane: to its inside line, and in the flat."""
        pat, level, runs, normals = self.pattern, self.lv, self.runs, self.normals
        s_in: list[list[float]] = [[0.0] * m for m in self.sizes]  # per panel and edge
        s_fl: list[list[float]] = [[0.0] * m for m in self.sizes]
        todo: list[tuple[int, int, int]] = []  # (panel, edge, run) of every edge on a run
        flat_out = []  # per such edge: its flat outward normal
        for r, (i, ks, _g) in enumerate(runs):
            pts = self.xy0[i]
            m = len(pts)
            for k in ks:
                (ax, ay), (bx, by) = pts[k], pts[(k + 1) % m]
                ell = math.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))
                todo.append((i, k, r))
                flat_out.append(((by - ay) / ell, -((bx - ax) / ell)))  # (uy, -ux)
        if todo:
            # the edges' outward normals in 3D, one 3x2 product each (its panel's flat -> closed linear part)
            mats = np.array([m[:3, :2] for m in pat.motions])[[i for i, _k, _r in todo]]
            out3 = np.matmul(mats, np.array(flat_out)[:, :, None])[:, :, 0].tolist()
            e_of, v_of, w_of = self.run_e, self.run_v, self.run_w
            for (i, k, r), o in zip(todo, out3):
                nf, ng = normals[pat.panels[i].face], normals[runs[r][2]]
                s = (e_of[r] - level[i] * dot3(nf, ng)) / dot3(ng, o) - v_of[r]
                s_in[i][k] = s
                s_fl[i][k] = s + w_of[r]
        self.inner_shift, self.flat_shift = s_in, s_fl

    def _flat(self) -> None:
        """Each panel's flat polygon: moved edges, then shifted along the crease tree."""
        self._translate()
        close_closures(self)  # rule 5 (nothing to do without closure creases)
        self.flat_pts, self.flat_bulges = [], []
        panels = self.pattern.panels
        moved = moved_polygons(self.all0, self.sizes, [p.bulges for p in panels], self.flat_shift, self.tol)
        moved = [self._clip(i, xy, bl) for i, (xy, bl) in enumerate(moved)]
        sizes = [len(xy) for xy, _bl in moved]
        # shifted along the crease tree, all at once (as each polygon's q + trans[i])
        flat = np.array([pt for xy, _bl in moved for pt in xy], float).reshape(-1, 2) + np.repeat(self.trans, sizes, 0)
        at = 0
        for i, ((_xy, bl), m) in enumerate(zip(moved, sizes)):
            q, bl = self._short_of_valleys(i, flat[at:at + m], bl)
            at += m
            self.flat_pts.append(q)
            self.flat_bulges.append(list(bl))
        relieve_closures(self, MIN_KNIFE)

    def _translate(self) -> None:
        """Each panel's flat translation along the crease tree, and its crease's flat line."""
        pat = self.pattern
        n = len(pat.panels)
        trans = [(0.0, 0.0)] * n
        first: dict[tuple[int, int], int] = {}  # (child, panel) -> the panel's first edge on the child's crease
        for (i, k), c in self.crease_of.items():
            if first.get((c, i), k) >= k:
                first[(c, i)] = k
        self.crease_line: dict[int, tuple[tuple[float, float], tuple[float, float]]] = {}  # a point, the direction
        for c, p in enumerate(pat.panels):
            if p.parent is None:
                continue
            par = p.parent
            kp, kc = first[(c, par)], first[(c, c)]  # the zero-thickness crease: its edge in the parent and in c
            m = len(self.pts0[par])
            (ax, ay), (bx, by) = self.xy0[par][kp], self.xy0[par][(kp + 1) % m]
            ell = math.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))
            ux, uy = (bx - ax) / ell, (by - ay) / ell
            nx, ny = uy, -ux  # out of the parent, into the child
            s = float(self.inner_shift[par][kp] + self.inner_shift[c][kc] + 2 * self.strip[c])
            tx, ty = trans[par]
            trans[c] = (tx + s * nx, ty + s * ny)
            f = float(self.flat_shift[par][kp])
            self.crease_line[c] = (((ax + bx) / 2 + tx + f * nx, (ay + by) / 2 + ty + f * ny), (ux, uy))
        self.trans = np.array(trans, float).reshape(n, 2)

    def _clip(self, i: int, xy: list, bulges: list[float]) -> tuple[list, list[float]]:
        """Panel ``i``'s moved polygon kept inside the cavity (:func:`clip_to_cavity`).

        Raises:
            CaliperError: when the clip leaves nothing of the panel.
        """
        xy, bulges, lost = clip_to_cavity(self, i, xy, bulges)
        if lost is not None:
            raise CaliperError(f"{self.pattern.panels[i].name} lies wholly outside the cavity across its edge with "
                               f"{lost} in a {self.t:g} mm board")
        return xy, bulges

    def _short_of_valleys(self, i: int, q: np.ndarray, bulges: list[float]):
        """Panel ``i``'s flat polygon kept on its parent's side of the hinge line of every
        valley crease of that parent but its own (rule 4): at a valley the parent's board
        ends short of the inside corner, and a flap hanging beside it (a glue tab at a
        stepped wall's notch) would otherwise run past the hinge into its neighbour's flap.
        A flat-folded flap (rule 5) keeps to its parent's side of every crease of that
        parent: it lies on the parent's board, which ends there."""
        pat = self.pattern
        par = pat.panels[i].parent
        if par is None or any(bulges):
            return q, bulges
        lines = self.valleys
        if is_flat_fold(pat.panels[i].fold_angle):
            lines = lines + [c for c in range(len(pat.panels)) if pat.panels[c].parent == par and c not in lines]
        for c in lines:
            if c == i or par not in (c, pat.panels[c].parent) or c not in self.crease_line:
                continue
            (mx, my), (ux, uy) = self.crease_line[c]
            a = np.array([uy, -ux])  # normal of the hinge line
            ref = (self.pts0[par] + self.trans[par]).mean(axis=0)
            if float((ref[0] - mx) * a[0] + (ref[1] - my) * a[1]) > 0:
                a = -a  # the parent's side is where a . (x - m) <= 0
            b = -float(a[0] * mx + a[1] * my)
            if float((q @ a).max() + b) <= 10 * self.tol:
                continue
            q, bulges = clip_polygon(q, a, b, self.tol)
        return q, bulges

    # -- the pattern's creases, strips and motions ---------------------------------------
    def crease_unit_line(self, c: int) -> tuple[float, float, float, float]:
        """The line of child ``c``'s crease in the flat (see :func:`unit_line`)."""
        (mx, my), (ux, uy) = self.crease_line[c]
        return unit_line((mx, my), (mx + ux, my + uy))

    def creases(self, V: np.ndarray, loops, bulges):
        """Panels with their new loops and creases (the longest shared edge on each
        crease's line), and per panel edge the strip that folds into a bend."""

        pat, t, tol = self.pattern, self.t, self.tol
        P = V.tolist()
        panels = []
        strips: list[list[float]] = [[0.0] * len(lp) for lp in loops]
        edge_index: dict[int, dict[tuple[int, int], int]] = {}  # per parent: its edges (either way round) -> k
        for c, p in enumerate(pat.panels):
            crease = None
            if p.parent is not None:
                lp, lc = loops[p.parent], loops[c]
                pe = edge_index.get(p.parent)
                if pe is None:
                    pe = edge_index[p.parent] = {}
                    for k, (a, b) in enumerate(zip(lp, lp[1:] + lp[:1])):
                        pe[(a, b) if a < b else (b, a)] = k
                line = self.crease_unit_line(c)
                best = None
                for k in range(len(lc)):
                    a, b = lc[k], lc[(k + 1) % len(lc)]
                    key = (a, b) if a < b else (b, a)
                    if key in pe and on_unit_line(P[a], P[b], line, tol):
                        ell = point_distance(P[a], P[b])
                        if best is None or ell > best[0]:
                            best = (ell, pe[key])
                if best is None:
                    raise CaliperError(f"{p.name}: its crease vanishes when compensated for a {t:g} mm board; "
                                       "use a thinner board or caliper 0")
                kp = best[1]
                crease = (lp[kp], lp[(kp + 1) % len(lp)])
                w = self.strip[c]
                (cax, cay), (cbx, cby) = P[crease[0]], P[crease[1]]
                h = math.hypot(cbx - cax, cby - cay)
                cdx, cdy = (cbx - cax) / h, (cby - cay) / h
                for j in (c, p.parent):  # every edge of either side on this crease's line folds into the bend
                    lj, bj, sj = loops[j], bulges[j], strips[j]
                    on = [abs((x - cax) * cdy - (y - cay) * cdx) <= tol for x, y in map(P.__getitem__, lj)]
                    m = len(on)
                    for kk in [kk for kk, o in enumerate(on) if o]:
                        if on[kk + 1 if kk + 1 < m else 0] and bj[kk] == 0.0:
                            sj[kk] = max(sj[kk], w)
            panels.append(type(p)(**{**vars(p), "vertices": tuple(loops[c]), "bulges": tuple(bulges[c]),
                                     "crease": crease}))  # as dataclasses.replace, without its per-field checks
        return panels, strips

    def motions(self, V: np.ndarray, panels) -> list[np.ndarray]:
        """Closed motions: the root at its level, every crease a hinge at the mid-plane."""
        pat, t = self.pattern, self.t
        root = pat.root
        m0 = np.array(pat.motions[root], float)
        base = m0.copy()
        base[:3, 3] = m0[:3, 3] + self.planes[pat.panels[root].face][0] * (self.level[root] + t)
        out: list[np.ndarray] = [np.eye(4)] * len(panels)
        out[root] = base
        hinged = [c for c, p in enumerate(panels) if p.parent is not None]
        depth = [crease_depth(t, panels[c].fold_angle) for c in hinged]  # a flat fold turns about a surface
        rot = dict(zip(hinged, _hinges(V, [panels[c] for c in hinged], depth)))
        for c, p in enumerate(panels):  # parents come first
            if p.parent is not None:
                out[c] = out[p.parent] @ rot[c]
        return out


def _hinges(V: np.ndarray, panels, depth) -> list[np.ndarray]:
    """Per panel of ``panels``, the rotation by its fold angle about its crease
    (a flat line of ``V``) at height -depth (one per panel; as ``HingeAxis.rotations``),
    all at once."""
    if not panels:
        return []
    ends = np.array([p.crease for p in panels], int).reshape(-1, 2)
    dirs, points = hinge_axes(V[ends[:, 0]], V[ends[:, 1]], depth)
    return list(axes_rotations(dirs, points, np.array([[p.fold_angle for p in panels]], float))[0])
