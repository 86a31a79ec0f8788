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

import math
from dataclasses import replace

import numpy as np

from cartonist.errors import CartonistError
from cartonist.layout.closures import close_closures, relieve_closures
from cartonist.layout.offset import clip_polygon, dot3, move_edges, point_distance
from cartonist.layout.weld import on_unit_line, split_tees, unit_line, weld
from cartonist.model.board import crease_depth, is_flat_fold
from cartonist.model.frozen import frozen
from cartonist.model.transforms import apply, axes_rotations, hinge_axes

#: the shortest knife segment a die can have (mm)
MIN_KNIFE = 1.0
#: a panel is not clipped against a neighbouring face's plane closer than this to its own (degrees)
CLIP_MIN_ANGLE = 30.0

__all__ = ["CaliperError", "MIN_KNIFE", "board_levels", "compensate", "strip_width", "move_edges"]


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

    Raises:
        CaliperError: for a crease that vanishes in so thick a board, or a panel
            left wholly outside the cavity.
    """
    from cartonist.layout.pattern import Pattern

    t = float(caliper)
    if t == 0.0:
        return pattern
    lay = _Layout(pattern, t, depths)
    V, loops, bulges = weld(lay.flat_pts, lay.flat_bulges, pattern.tol)
    from cartonist.layout.corners import chamfer_slivers

    loops, bulges, V = chamfer_slivers(loops, bulges, V, MIN_KNIFE, pattern.tol)
    # a chamfer's new corner can land on a neighbour's edge beyond a crease's end
    # (a 123-lock flap beside its wall): split that edge there, so the two share
    # the piece as a slit instead of the outline running out and back along it
    loops, bulges = split_tees(V, loops, bulges, pattern.tol)
    lay.join_short_slits(V, loops, bulges)
    used = sorted({v for lp in loops for v in lp})  # corners chamfered away leave unused vertices
    renum = {v: k for k, v in enumerate(used)}
    V = V[used]
    loops = [[renum[v] for v in lp] for lp in loops]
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
        self.pts0 = [pattern.panel_points(i) for i in range(len(pattern.panels))]
        self.closed = [apply(pattern.motions[i], self.pts0[i]) for i in range(len(pattern.panels))]
        solid = pattern.solid
        self.planes = {f: solid.plane(f) for f in solid.names}  # (normal, d): n . x = d on face f
        self.normals = {f: tuple(n.tolist()) for f, (n, _d) in self.planes.items()}  # as floats
        self.innermost: dict[str, float] = {}  # per face, the level of its innermost board
        for i, p in enumerate(pattern.panels):
            self.innermost[p.face] = min(self.innermost.get(p.face, self.level[i]), self.level[i])
        self.valleys = [c for c, p in enumerate(pattern.panels) if p.parent is not None and p.fold_angle < 0]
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
        self.crease_of: dict[tuple[int, int], int] = {}  # (panel, edge) -> the child panel of that crease
        for c, p in enumerate(pat.panels):
            if p.crease is not None:
                a, b = p.crease
                for i, k in shared.get((a, b) if a < b else (b, a), []):
                    self.crease_of[(i, k)] = c
        # per edge: its kind ("crease", "slit", "cut" or "inner") and the face g of its box edge f | g
        self.info: list[list[tuple[str, str | None]]] = []
        corners = np.vstack(self.closed)  # every panel's closed corners, panel after panel
        near_of = {f: (np.abs(corners @ n - d) <= 10 * self.tol).tolist() for f, (n, d) in self.planes.items()}
        start = 0
        for i, p in enumerate(pat.panels):
            m = len(p.vertices)
            on_g: list[str | None] = [None] * m
            for g in pat.solid.neighbours(p.face):
                near = near_of[g][start:start + m]  # which corners lie on g's plane
                for kk in range(m):
                    if near[kk] and near[(kk + 1) % m] and on_g[kk] is None:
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

    def _runs(self) -> None:
        """Runs: consecutive edges of one panel on one box edge."""
        self.runs: list[tuple[int, list[int], str]] = []  # (panel, edges, face across)
        self.run_of: dict[tuple[int, int], int] = {}
        self.run_faces: list[set[str]] = [set() for _ in self.info]  # per panel, the faces across its runs
        for i, row in enumerate(self.info):
            m = len(row)

            def on(k: int, g: str, row=row) -> bool:
                return row[k][1] == g and row[k][0] != "inner"

            seen: set[int] = set()
            for k0 in range(m):
                g = row[k0][1]
                if k0 in seen or g is None or row[k0][0] == "inner":
                    continue
                start = k0
                while on((start - 1) % m, g) and (start - 1) % m != k0:
                    start = (start - 1) % m
                ks: list[int] = []
                k = start
                while on(k, g) and k not in ks:
                    ks.append(k)
                    k = (k + 1) % m
                seen.update(ks)
                self.run_of.update({(i, kk): len(self.runs) for kk in ks})
                self.runs.append((i, ks, g))
                self.run_faces[i].add(g)

    def _extensions(self) -> None:
        """Rule 2: how far out each run's line lies (``e``) and its crease strip (``w``)."""
        pat, t, level, runs = self.pattern, self.t, self.level, self.runs
        e_of = [0.0] * len(runs)
        w_of = [0.0] * len(runs)
        v_of = [0.0] * len(runs)  # a valley's pull-back: the flat part ends 2 w short of the inside corner
        fixed = [False] * len(runs)
        for r, (i, ks, g) in enumerate(runs):
            creased = [k for k in ks if self.info[i][k][0] in ("crease", "slit")]
            if creased:
                e_of[r] = min(level[self.other[(i, k)]] for k in creased)
                fixed[r] = True
                angles = [pat.panels[self.crease_of[(i, k)]].fold_angle for k in ks if (i, k) in self.crease_of]
                if angles and all(is_flat_fold(a) for a in angles):  # rule 5: the bend stays inside the boards on g
                    e_of[r] = self.innermost.get(g, 0.0) - t
                w_of[r] = max((strip_width(t, a) for a in angles), default=0.0)
                if angles and min(angles) < 0:  # rule 4: a valley
                    v_of[r] = 2.0 * w_of[r]
        by_line: dict[frozenset, list[int]] = {}
        for r, (i, _ks, g) in enumerate(runs):
            by_line.setdefault(frozenset((pat.panels[i].face, g)), []).append(r)
        closed = [c.tolist() for c in self.closed]
        # each run's closed end points
        ends = [(closed[i][ks[0]], closed[i][(ks[-1] + 1) % len(closed[i])]) for i, ks, _g in runs]

        def overlap(r: int, s: int) -> bool:
            (a0, a1), (b0, b1) = ends[r], ends[s]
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
        pat, level = self.pattern, self.level.tolist()
        self.inner_shift: list[np.ndarray] = []
        self.flat_shift: list[np.ndarray] = []
        todo: list[tuple[int, int, int]] = []  # (panel, edge, run) of every edge on a run
        owner, flat_out = [], []  # per such edge: its panel, its flat outward normal
        run_of = self.run_of
        for i in range(len(pat.panels)):
            pts = self.pts0[i].tolist()
            m = len(pts)
            for k in range(m):
                r = run_of.get((i, k))
                if r is None:
                    continue
                (ax, ay), (bx, by) = pts[k], pts[(k + 1) % m]
                ell = math.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))
                ux, uy = (bx - ax) / ell, (by - ay) / ell
                todo.append((i, k, r))
                owner.append(i)
                flat_out.append((uy, -ux))
        # the edges' outward normals in 3D, one 3x2 product each (its panel's flat -> closed linear part)
        out3: list = []
        if todo:
            mats = np.array([m[:3, :2] for m in pat.motions])[owner]
            out3 = np.matmul(mats, np.array(flat_out)[:, :, None])[:, :, 0].tolist()
        s_in = [[0.0] * len(p.vertices) for p in pat.panels]
        s_fl = [[0.0] * len(p.vertices) for p in pat.panels]
        for (i, k, r), o in zip(todo, out3):
            g = self.info[i][k][1]
            assert g is not None
            nf, ng = self.normals[pat.panels[i].face], self.normals[g]
            s_in[i][k] = (self.run_e[r] - level[i] * dot3(nf, ng)) / dot3(ng, o) - self.run_v[r]
            s_fl[i][k] = s_in[i][k] + self.run_w[r]
        self.inner_shift = [np.array(x) for x in s_in]
        self.flat_shift = [np.array(x) for x in s_fl]

    def _crease_edge0(self, c: int) -> tuple[int, int]:
        """The zero-thickness crease of child ``c``: its edge index in the parent and in ``c``."""
        pat = self.pattern
        par = pat.panels[c].parent
        kp = next(k for k in range(len(pat.panels[par].vertices)) if self.crease_of.get((par, k)) == c)
        kc = next(k for k in range(len(pat.panels[c].vertices)) if self.crease_of.get((c, k)) == c)
        return kp, kc

    def _flat(self) -> None:
        """Each panel's flat polygon: moved edges, then shifted along the crease tree."""
        self._translate()
        close_closures(self)  # rule 5 (nothing to do without closure creases)
        self.flat_pts, self.flat_bulges = [], []
        for i, p in enumerate(self.pattern.panels):
            q, bl = move_edges(self.pts0[i], p.bulges, self.flat_shift[i], self.tol)
            q, bl = self._clip(i, q, list(bl))
            q, bl = self._short_of_valleys(i, q + self.trans[i], bl)
            self.flat_pts.append(q)
            self.flat_bulges.append(list(bl))
        relieve_closures(self, MIN_KNIFE)

    def _translate(self) -> None:
        """Each panel's flat translation along the crease tree, and its crease's flat line."""
        pat, t = self.pattern, self.t
        n = len(pat.panels)
        trans = [(0.0, 0.0)] * n
        self.crease_line: dict[int, tuple[tuple[float, float], tuple[float, float]]] = {}  # a point, the direction
        for c, p in enumerate(pat.panels):
            if p.parent is None:
                continue
            par = p.parent
            kp, kc = self._crease_edge0(c)
            m = len(self.pts0[par])
            (ax, ay), (bx, by) = self.pts0[par][kp].tolist(), self.pts0[par][(kp + 1) % m].tolist()
            ell = math.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))
            ux, uy = (bx - ax) / ell, (by - ay) / ell
            nx, ny = uy, -ux  # out of the parent, into the child
            w = strip_width(t, p.fold_angle)
            s = float(self.inner_shift[par][kp] + self.inner_shift[c][kc] + 2 * w)
            tx, ty = trans[par]
            trans[c] = (tx + s * nx, ty + s * ny)
            f = float(self.flat_shift[par][kp])
            self.crease_line[c] = (((ax + bx) / 2 + tx + f * nx, (ay + by) / 2 + ty + f * ny), (ux, uy))
        self.trans = np.array(trans, float).reshape(n, 2)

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

    def _clip(self, i: int, q: np.ndarray, bulges: list[float]):
        """Panel ``i``'s moved polygon kept inside the cavity across every box edge it has
        no run on: a corner that only touched such an edge (a 123-lock flap's, on a
        diagonal) would otherwise poke into the board standing there.

        The plane across is offset by the boards standing on it (the inside of the
        innermost), and a plane within :data:`CLIP_MIN_ANGLE` of the panel's own
        face is not clipped against: there the boards run on round a shallow bend
        (a rounded corner's strips) and a board or two of level moves the line by
        several millimetres, which would cut away a whole tooth.

        Raises:
            CaliperError: when the clip leaves nothing of the panel.
        """
        pat = self.pattern
        face = pat.panels[i].face
        on = self.run_faces[i]
        m = np.asarray(pat.motions[i], float)
        nf = self.normals[face]
        for g in pat.solid.neighbours(face):
            if g in on:
                continue
            ng, dg = self.planes[g]
            ng_f = self.normals[g]
            cos = dot3(ng_f, nf)
            if abs(cos) > math.cos(math.radians(CLIP_MIN_ANGLE)):
                continue
            if not self._bounds(face, g):
                continue  # g's plane does not bound this face (a stepped side's upper part lies beyond the tread's)
            across = self.innermost.get(g, 0.0)
            a = m[:3, :2].T @ ng
            b = float(dot3(ng_f, m[:3, 3].tolist()) - dg - across + self.level[i] * cos)
            side = q @ a + b
            if side.max() <= 10 * self.tol:
                continue
            if any(bulges):  # arcs are kept whole; they lie inside faces
                continue
            q, bulges = clip_polygon(q, a, b, self.tol)
            if len(q) < 3:
                raise CaliperError(f"{pat.panels[i].name} lies wholly outside the cavity across its edge with {g} "
                                   f"in a {self.t:g} mm board")
        return q, bulges

    def _bounds(self, face: str, g: str) -> bool:
        """Does the plane of ``g`` bound ``face`` (every corner of ``face`` on its inner side)?
        Not so for a non-convex face: an L-shaped side across a step's tread."""
        return self.pattern.solid.reach_beyond(face, g) <= 10 * self.tol

    # -- the pattern's creases, strips and motions ---------------------------------------
    def join_short_slits(self, V: np.ndarray, loops, bulges) -> None:
        """Pieces shorter than a knife can cut (:data:`MIN_KNIFE`) that a panel and
        its parent share on their crease's line, where a glue tab's cut-back
        leaves its corner a few hundredths of a millimetre along the line, join
        the piece beside them (the crease, or a relief slit): their common
        vertex, which no other panel uses, leaves both loops (in place)."""
        pat, tol = self.pattern, self.tol
        P = V.tolist()
        users: dict[int, int] = {}
        for lp in loops:
            for v in set(lp):
                users[v] = users.get(v, 0) + 1
        edge_sets: dict[int, set[tuple[int, int]]] = {}  # per parent: its loop's edges, until a joint leaves it
        for c, p in enumerate(pat.panels):
            if p.parent is None:
                continue
            line = self._crease_unit_line(c)
            while True:
                lp, lc = loops[p.parent], loops[c]
                pe = edge_sets.get(p.parent)
                if pe is None:
                    pe = edge_sets[p.parent] = {(a, b) if a < b else (b, a) for a, b in zip(lp, lp[1:] + lp[:1])}
                shared = [(a, b) for a, b, bl in zip(lc, lc[1:] + lc[:1], bulges[c])
                          if ((a, b) if a < b else (b, a)) in pe and bl == 0.0
                          and on_unit_line(P[a], P[b], line, tol)]
                if len(shared) < 2:
                    break
                ell = {e: point_distance(P[e[0]], P[e[1]]) for e in shared}
                keys = {(a, b) if a < b else (b, a) for a, b in shared}
                joint = next((v for e in shared if ell[e] < MIN_KNIFE - tol and not self._knife_goes_on(
                              P, loops, (c, p.parent), e, line, keys)
                              for f in shared if f != e for v in e if v in f and users.get(v) == 2), None)
                if joint is None:
                    break
                for j in (c, p.parent):
                    k = loops[j].index(joint)
                    del loops[j][k]
                    del bulges[j][k]
                    edge_sets.pop(j, None)
                users[joint] = 0

    def _crease_unit_line(self, c: int) -> tuple[float, float, float, float]:
        """The line of child ``c``'s crease in the flat (see :func:`unit_line`)."""
        (mx, my), (ux, uy) = self.crease_line[c]
        return unit_line((mx, my), (mx + ux, my + uy))

    def _knife_goes_on(self, P, loops, pair, e, line, shared_keys) -> bool:
        """Does a cut edge of either panel of ``pair`` run on along the crease line
        from an end of piece ``e``? Then the piece is part of a straight knife
        run (which it lengthens) and stays a slit."""
        for j in pair:
            lp = loops[j]
            m = len(lp)
            for k in range(m):
                a, b = lp[k], lp[(k + 1) % m]
                if ((a, b) if a < b else (b, a)) in shared_keys or not ({a, b} & set(e)):
                    continue
                if on_unit_line(P[a], P[b], line, self.tol):
                    return True
        return False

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
                line = self._crease_unit_line(c)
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
                w = strip_width(t, p.fold_angle)
                (cax, cay), (cbx, cby) = P[crease[0]], P[crease[1]]
                h = math.hypot(cbx - cax, cby - cay)
                cdx, cdy = (cbx - cax) / h, (cby - cay) / h
                for j in (c, p.parent):  # every edge of either side on this crease's line folds into the bend
                    lj, bj, sj = loops[j], bulges[j], strips[j]
                    on = [abs((P[v][0] - cax) * cdy - (P[v][1] - cay) * cdx) <= tol for v in lj]
                    for kk, (o0, o1) in enumerate(zip(on, on[1:] + on[:1])):
                        if o0 and o1 and bj[kk] == 0.0:
                            sj[kk] = max(sj[kk], w)
            panels.append(replace(p, vertices=tuple(loops[c]), bulges=tuple(bulges[c]), crease=crease))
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
