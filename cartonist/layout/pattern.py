"""The flat pattern: an immutable, FOLD-shaped value built from a design.

Vertices are shared between panels only along creases (and slits), so a
vertex always folds to a single 3D point. Panels are counter-clockwise seen
from the printed (outside) side; positions come from a least-squares
(Poisson) solve of the edge vectors with one fixed vertex. Each panel carries
the rigid motion that takes it from the flat to the closed carton, composed
from rotations about the creases along the panel tree.

Cut lines inside a panel that lie on no outline (a tongue's slot, declared by
a mechanism as a :class:`~cartonist.mechanisms.base.CutSpec`) are
:attr:`Pattern.cuts`: :class:`InnerCut` polylines in the same flat
coordinates, each in the panel it lies in. Every format draws them as cuts
(:func:`cartonist.exchange.lines.cut_paths`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any

import numpy as np

from cartonist.design.design import Design
from cartonist.layout.poisson import solve_positions
from cartonist.layout.unfold import frame_motion, unfolded
from cartonist.model.board import crease_depth
from cartonist.model.box import Dims
from cartonist.model.frozen import frozen
from cartonist.model.outline import outline_area, sample_outline
from cartonist.model.transforms import apply, axes_rotations, hinge_axes

#: the :meth:`Pattern.cached` key of the mechanisms' panel specs a zero-thickness layout was built from
MECHANISM_PANELS = "mechanism_panels"


@dataclass(frozen=True)
class Panel:
    """One panel of the flat pattern.

    Attributes:
        name: unique name (``front``, ``glue_tab_left_front``, ...).
        role: panel kind (``front``, ``tuck``, ``dust_flap``, ``glue_tab``, ...).
        face: the box face the panel lies on when closed.
        mechanism: index into ``design.mechanisms``, or None for trunk faces.
        vertices: vertex indices, counter-clockwise.
        bulges: arc bulge of each edge ``vertices[i] -> vertices[i+1]``.
        parent: index of the panel it hangs on (None for the root); always a
            lower index: a pattern's panels come in tree order, each after its parent.
        crease: ``(a, b)`` vertex indices of the crease, in the parent's order.
        fold_angle: dihedral fold of the crease when closed, in degrees.
        side: ``"inside"``/``"outside"`` when the panel must end on that side of
            its face (see :class:`~cartonist.mechanisms.PanelSpec`).
    """

    name: str
    role: str
    face: str
    mechanism: int | None
    vertices: tuple[int, ...]
    bulges: tuple[float, ...]
    parent: int | None
    crease: tuple[int, int] | None
    fold_angle: float
    side: str | None = None

    @property
    def is_trunk(self) -> bool:
        return self.mechanism is None


@dataclass(frozen=True, eq=False)
class InnerCut:
    """A cut line inside one panel, on no panel's outline (a tongue's slot).

    Attributes:
        points: flat polyline, shape (k, 2), mm, read-only.
        panel: the index of the panel it lies in.
        mechanism: the index (into ``design.mechanisms``) of the mechanism that declares it.
        role: what it is (``"slot"``).
        closed: a closed loop (a hole) rather than an open polyline.
        through: the role of the panel that passes through it closed (``"tongue"``), or "".
    """

    points: np.ndarray
    panel: int
    mechanism: int
    role: str = "slot"
    closed: bool = False
    through: str = ""

    def moved(self, offset) -> "InnerCut":
        """The same cut translated in the flat by ``offset`` (its panel's move
        when the pattern is compensated for a board)."""
        return replace(self, points=frozen(np.round(np.asarray(self.points, float) + np.asarray(offset, float), 9) + 0.0))

    def closed_points(self, pattern: "Pattern") -> np.ndarray:
        """The cut in the closed carton (3D), on its panel's printed side."""
        return apply(pattern.motions[self.panel], self.points)


@dataclass(frozen=True, eq=False)
class Pattern:
    """A flat carton pattern and its closed state.

    Build one with :func:`cartonist.synthesize` or :func:`cartonist.layout.build.build_pattern`.
    """

    design: Design
    vertices: np.ndarray  # (n, 2) flat positions, read-only
    panels: tuple[Panel, ...]
    motions: tuple[np.ndarray, ...]  # per panel, 4x4: flat (x, y, 0, 1) -> closed
    layout_residual: float
    #: board caliper the pattern is laid out for (mm); 0 for the zero-thickness model
    caliper: float = 0.0
    #: per panel, how far its board's inside surface lies out from its face of the cavity (mm)
    levels: tuple[float, ...] = ()
    #: per panel and edge, the flat strip of a crease that folds into its bend (mm; 0 elsewhere)
    strips: tuple[tuple[float, ...], ...] = ()
    #: the zero-thickness pattern this one compensates (None when this is it)
    zero: "Pattern | None" = None
    #: cut lines inside panels, on no outline (a tongue's slot; see :class:`InnerCut`)
    cuts: tuple[InnerCut, ...] = ()

    @cached_property
    def hinge_depths(self) -> tuple[float, ...]:
        """Per panel, how far below the printed side its crease turns: the board's
        mid-plane, or a surface at a flat fold (:func:`~cartonist.model.board.crease_depth`)."""
        return tuple(crease_depth(self.caliper, p.fold_angle) for p in self.panels)

    def level(self, i: int) -> float:
        """Panel ``i``'s inside surface, out from its face of the cavity (mm)."""
        return self.levels[i] if self.levels else 0.0

    @property
    def dims(self) -> Dims:
        return self.design.dims

    @property
    def solid(self):
        """The target the carton closes onto (the box for cuboid designs)."""
        return self.design.solid

    @cached_property
    def tol(self) -> float:
        return 1e-6 * self.solid.size

    @property
    def root(self) -> int:
        return next(i for i, p in enumerate(self.panels) if p.parent is None)

    def panel_points(self, i: int) -> np.ndarray:
        """Panel ``i``'s corners in the flat, a fresh (k, 2) array."""
        return self.vertices.take(self.panels[i].vertices, axis=0)  # as vertices[list(...)], a third of the cost

    def panel_area(self, i: int) -> float:
        p = self.panels[i]
        return outline_area(self.panel_points(i), np.array(p.bulges))

    @cached_property
    def area(self) -> float:
        """Area of the flat pattern (sum of panel areas; they do not overlap)."""
        return float(sum(self.panel_area(i) for i in range(len(self.panels))))

    def panel_outline(self, i: int, per_arc: int = 8) -> np.ndarray:
        """Flat outline points of panel ``i`` with arcs sampled (read-only, cached)."""
        key = (i, per_arc)
        cache = self._outline_cache
        if key not in cache:
            bulges = self.panels[i].bulges
            pts = self.panel_points(i)  # a fresh array: the corners themselves when the edges are straight
            cache[key] = frozen(sample_outline(pts, np.array(bulges), per_arc) if any(bulges) else pts)
        return cache[key]

    @cached_property
    def _outline_cache(self) -> dict:
        return {}

    @cached_property
    def _derived(self) -> dict:
        return {}

    def cached(self, key: str, compute):
        """``compute()`` once per pattern under ``key`` (e.g. its folding plan).

        The pattern is immutable, so anything computed from it alone may be
        kept with it; this is the one way to do so from outside the class.
        """
        store = self._derived
        if key not in store:
            store[key] = compute()
        return store[key]

    @cached_property
    def bounds(self) -> tuple[float, float, float, float]:
        """Flat bounding box (xmin, ymin, xmax, ymax), arcs included."""
        pts = np.vstack([self.panel_outline(i, 16) for i in range(len(self.panels))])
        return (float(pts[:, 0].min()), float(pts[:, 1].min()), float(pts[:, 0].max()), float(pts[:, 1].max()))

    def closed_points(self, i: int, per_arc: int = 8) -> np.ndarray:
        """Panel ``i``'s outline in the closed carton (3D)."""
        return apply(self.motions[i], self.panel_outline(i, per_arc))

    # -- edges, FOLD-style ------------------------------------------------
    @cached_property
    def edges(self) -> tuple[tuple[int, int, str, float, int, int], ...]:
        """Unique edges as ``(v0, v1, assignment, bulge, panel, other_panel)``.

        ``assignment`` is ``"B"`` for the outer cut, ``"C"`` for a slit (a cut
        edge between two panels), ``"M"`` for a crease folding away from the
        printed side and ``"V"`` for a reverse crease (a concave edge). ``bulge`` is relative
        to ``v0 -> v1`` and ``other_panel`` is -1 for boundary edges.
        """
        creases = {}
        for i, p in enumerate(self.panels):
            if p.crease is not None:
                creases[frozenset(p.crease)] = i
        seen: dict[frozenset, list] = {}
        order = []
        for i, p in enumerate(self.panels):
            n = len(p.vertices)
            for k in range(n):
                a, b = p.vertices[k], p.vertices[(k + 1) % n]
                key = frozenset((a, b))
                if key in seen:
                    seen[key][5] = i
                    continue
                seen[key] = [a, b, None, p.bulges[k], i, -1]
                order.append(key)
        out = []
        for key in order:
            a, b, _, bulge, i, j = seen[key]
            if j < 0:
                kind = "B"
            elif key in creases:
                kind = "M" if self.panels[creases[key]].fold_angle >= 0 else "V"
            elif self.panels[i].parent == j or self.panels[j].parent == i:
                kind = "C"  # a slit along a crease line
            else:  # a closure crease between panels that do not hang on each other
                kind = "M" if self.closure_angle(i, a, b) >= 0 else "V"
            out.append((a, b, kind, bulge, i, j))
        return tuple(out)

    def closure_angle(self, i: int, a: int, b: int) -> float:
        """Fold angle (degrees) of the closure crease a-b of panel ``i``.

        The angle the other panel sharing the edge turns, relative to panel
        ``i``, about the edge taken in ``i``'s counter-clockwise order;
        positive folds away from the printed side, as for ordinary creases.
        """
        other = next(j for j, p in enumerate(self.panels) if j != i and a in p.vertices and b in p.vertices)
        lp = self.panels[i].vertices
        k = lp.index(a)
        u, w = (a, b) if lp[(k + 1) % len(lp)] == b else (b, a)
        rel = np.linalg.inv(self.motions[i]) @ self.motions[other]
        axis = np.array([*(self.vertices[w] - self.vertices[u]), 0.0])
        axis /= np.linalg.norm(axis)
        r = rel[:3, :3]
        angle = math.degrees(math.atan2(float(axis @ np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])) / 2,
                                        (np.trace(r) - 1) / 2))
        return angle if abs(abs(angle) - 180.0) > 1e-6 else 180.0

    @cached_property
    def closures(self) -> tuple[tuple[int, int, int, int], ...]:
        """Closure creases as ``(v0, v1, panel, other_panel)``: creases between
        panels that do not hang on each other (a corner gusset's diagonal)."""
        return tuple((a, b, i, j) for a, b, kind, _, i, j in self.edges
                     if j >= 0 and kind in "MV" and self.panels[i].parent != j and self.panels[j].parent != i)

    @cached_property
    def closure_panels(self) -> tuple[tuple[int, int], ...]:
        """``(panel, other_panel)`` of each of :attr:`closures`, in order, found
        without their fold angles: an edge two panels share that is no crease
        or slit between a panel and its parent is one."""
        first: dict[tuple[int, int], int] = {}
        last: dict[tuple[int, int], int] = {}
        for i, p in enumerate(self.panels):
            n = len(p.vertices)
            for k in range(n):
                a, b = p.vertices[k], p.vertices[(k + 1) % n]
                key = (a, b) if a < b else (b, a)
                if key in first:
                    last[key] = i
                else:
                    first[key] = i
        panels = self.panels
        return tuple((i, last[key]) for key, i in first.items()
                     if key in last and panels[i].parent != last[key] and panels[last[key]].parent != i)

    def crease_segments(self) -> np.ndarray:
        """Flat crease segments, shape (k, 2, 2)."""
        segs = [(self.vertices[a], self.vertices[b]) for a, b, kind, *_ in self.edges if kind in "MV"]
        return np.array(segs).reshape(-1, 2, 2)

    @cached_property
    def cut_loops(self) -> tuple[tuple[tuple[int, int, float], ...], ...]:
        """Closed loops of boundary edges ``(v0, v1, bulge)``, outer outline first.

        The outer outline is counter-clockwise; the pattern has no holes, so
        there is exactly one loop unless panels only touch at points.
        """
        nxt: dict[int, list[tuple[int, float]]] = {}
        for a, b, kind, bulge, i, _j in self.edges:
            if kind != "B":
                continue
            # orient along the owning panel's counter-clockwise order
            p = self.panels[i]
            n = len(p.vertices)
            k = next(k for k in range(n) if {p.vertices[k], p.vertices[(k + 1) % n]} == {a, b})
            if p.vertices[k] == a:
                nxt.setdefault(a, []).append((b, bulge))
            else:
                nxt.setdefault(b, []).append((a, -bulge))
        loops = []
        used: set[tuple[int, int]] = set()
        for start in sorted(nxt):
            for b0, bl0 in nxt[start]:
                if (start, b0) in used:
                    continue
                loop = []
                a, b, bl = start, b0, bl0
                while (a, b) not in used:
                    used.add((a, b))
                    loop.append((a, b, bl))
                    cands = [c for c in nxt.get(b, []) if (b, c[0]) not in used]
                    if not cands:
                        break
                    a, (b, bl) = b, cands[0]
                loops.append(tuple(loop))
        loops.sort(key=lambda lp: -abs(_loop_area(self.vertices, lp)))
        return tuple(loops)

    @cached_property
    def slits(self) -> tuple[tuple[int, int], ...]:
        """Internal cut edges (between two panels, not creases)."""
        return tuple((a, b) for a, b, kind, *_ in self.edges if kind == "C")


def _loop_area(vertices, loop) -> float:
    pts = np.array([vertices[a] for a, _, _ in loop])
    return outline_area(pts, np.array([bl for _, _, bl in loop]))


def zero_pattern(design: Design, check: bool = True) -> Pattern:
    """Lay out ``design`` flat at zero thickness and compute its closed state:
    unfold its solid along the crease tree and hang the mechanisms on it.
    (:func:`cartonist.layout.build.build_pattern` then compensates it for the
    design's board.)

    ``check=False`` skips :meth:`Design.validate`, for designs whose parameters
    are being drawn or projected and are checked by the caller (synthesis,
    retargeting, refinement).

    Raises:
        TypeError: not a Design.
        DesignError: if the design is invalid (see :meth:`Design.validate`).
    """
    if not isinstance(design, Design):
        raise TypeError(f"expected a cartonist Design, got {type(design).__name__}")
    if check:
        design.validate()
    solid = design.solid
    mechs = design.bound()
    deleted = {f for m in mechs for f in m.deleted_faces()} | set(design.open_faces)
    trunk = [f for f in solid.names if f not in deleted]
    tree = [c for c in design.creases if not (set(c) & deleted)]
    root = design.root_face
    adj: dict[str, list[str]] = {f: [] for f in trunk}
    for a, b in tree:
        adj[a].append(b)
        adj[b].append(a)
    rank = {f: i for i, f in enumerate(solid.names)}

    # 1. unfold the trunk faces, breadth first from the root
    parent_face: dict[str, str | None] = {root: None}
    order = [root]
    for f in order:
        for g in sorted(adj[f], key=rank.__getitem__):
            if g not in parent_face:
                parent_face[g] = f
                order.append(g)
    if len(order) != len(trunk):
        raise AssertionError("the crease tree does not reach every face")  # validated earlier
    unfold = dict(unfolded(solid, tuple((f, parent_face[f]) for f in order)))  # face -> flat corners

    # 2. vertex identities: corners, merged across creases
    vid: dict[tuple[str, int], int] = {}
    nverts = 0
    for f in order:
        k = len(unfold[f])
        p = parent_face[f]
        if p is not None:
            i, j = solid.edge_index(p, f), solid.edge_index(f, p)
            kp = len(unfold[p])
            # p's edge i runs corner i -> i+1; f's edge j runs the other way
            vid[(f, j)] = vid[(p, (i + 1) % kp)]
            vid[(f, (j + 1) % k)] = vid[(p, i)]
        for c in range(k):
            if (f, c) not in vid:
                vid[(f, c)] = nverts
                nverts += 1

    # 3. mechanism panels in their host-edge frames
    tol = 1e-9 * solid.size
    edge_points: dict[tuple[str, int], list[tuple[float, int]]] = {}
    vectors: list[tuple[int, int, Any]] = []  # each edge's flat vector (x, y)
    # (mechanism index, PanelSpec, vertex ids, host face, crease ids, fold angle)
    mech_panels: list[tuple[int, Any, tuple[int, ...], str, tuple[int, int], float]] = []
    mech_specs = tuple(mech.panels(design.mechanisms[mi].param_dict) for mi, mech in enumerate(mechs))
    corners_of = {f: unfold[f].tolist() for f in order}  # plain floats: the same arithmetic, without numpy scalars
    for mi in range(len(mechs)):
        shared = None  # a corner a mechanism's panels share without a crease (a gusset's apex)
        spec_ids: list[tuple[Any, list[int]]] = []  # this mechanism's panels so far, for PanelSpec.on
        for spec in mech_specs[mi]:
            host, nb = spec.host
            k = solid.edge_index(host, nb)
            fh = corners_of[host]
            kk = len(fh)
            ea, eb = fh[k], fh[(k + 1) % kk]
            ell = math.sqrt((eb[0] - ea[0]) * (eb[0] - ea[0]) + (eb[1] - ea[1]) * (eb[1] - ea[1]))  # |eb - ea|
            xa0, xa1 = (ea[0] - eb[0]) / ell, (ea[1] - eb[1]) / ell  # frame x: from the edge's end corner to its start
            r_local = np.array([[xa0, -xa1], [xa1, xa0]])  # host-edge frame -> flat
            ids: list[int] = []
            # a panel on another of the mechanism's panels (PanelSpec.on) shares its points with it
            common = {} if spec.on is None else dict(zip(spec_ids[spec.on][0].outline.points, spec_ids[spec.on][1]))
            for x, y in spec.outline.points:
                same = None if not common else next(
                    (i for (ox, oy), i in common.items() if abs(x - ox) <= tol and abs(y - oy) <= tol), None)
                if same is not None:
                    ids.append(same)
                elif abs(y) <= tol:
                    lam = ell - x  # distance from corner k along the edge
                    if abs(lam) <= tol:
                        ids.append(vid[(host, k)])
                    elif abs(lam - ell) <= tol:
                        ids.append(vid[(host, (k + 1) % kk)])
                    else:
                        ids.append(nverts)
                        edge_points.setdefault((host, k), []).append((lam, nverts))
                        nverts += 1
                else:
                    ids.append(nverts)
                    nverts += 1
            spec_ids.append((spec, ids))
            if spec.shared_corner is not None:
                k_shared = spec.shared_corner
                if shared is None:
                    shared = ids[k_shared]
                else:
                    nverts -= 1 if ids[k_shared] == nverts - 1 else 0
                    ids[k_shared] = shared
            pts = spec.outline.points
            n = len(ids)
            edge_steps = np.array([(x1 - x0, y1 - y0) for (x0, y0), (x1, y1) in zip(pts, pts[1:] + pts[:1])])
            steps = np.matmul(r_local, edge_steps[:, :, None])  # r_local broadcast
            flat_steps = steps[:, :, 0].tolist()
            for e in range(n):  # each edge's vector in the flat (one 2x2 product each, as r_local @ v)
                vectors.append((ids[e], ids[(e + 1) % n], flat_steps[e]))

            if spec.on is not None:  # its crease is its first edge, the other way round in its parent
                mech_panels.append((mi, spec, tuple(ids), host, (ids[1], ids[0]), spec.fold_angle))
                continue
            base = [(x, i) for (x, y), i in zip(spec.outline.points, ids) if abs(y) <= tol]  # on the host edge

            def find(xv, spec=spec, base=base):
                best = min((abs(x - xv), i) for x, i in base)
                if best[0] > 1e3 * tol:
                    raise AssertionError(f"{spec.role}: hinge end {xv} is not a base vertex")
                return best[1]

            h0, h1 = spec.hinge
            # in the host's counter-clockwise order the edge runs x = ell -> 0
            angle = solid.fold_angle(host, spec.lands_on) if spec.lands_on == nb else spec.fold_angle
            mech_panels.append((mi, spec, tuple(ids), host, (find(h1), find(h0)), angle))

    # 4. trunk face edge vectors, through inserted points
    trunk_loops: dict[str, list[int]] = {}
    for f in order:
        corners = corners_of[f]
        kf = len(corners)
        loop: list[int] = []
        for k in range(kf):
            (ax, ay), (bx, by) = corners[k], corners[(k + 1) % kf]
            ell = math.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))  # |b - a|
            dx, dy = (bx - ax) / ell, (by - ay) / ell
            stops = [(0.0, vid[(f, k)])] + sorted(edge_points.get((f, k), [])) + [(ell, vid[(f, (k + 1) % kf)])]
            for (l0, i0), (l1, i1) in zip(stops, stops[1:]):
                vectors.append((i0, i1, (dx * (l1 - l0), dy * (l1 - l0))))
            loop.extend(i for _, i in stops[:-1])
        trunk_loops[f] = loop

    # 5. Poisson solve: p_j - p_i = e_ij for every edge, p_0 fixed at the origin
    seen: set[tuple[int, int]] = set()  # each edge once, either way round: the first seen keeps its vector
    edges: list[tuple[int, int]] = []
    edge_vectors: list[Any] = []
    for i, j, v in vectors:
        key = (i, j) if i < j else (j, i)
        if key not in seen:
            seen.add(key)
            edges.append((i, j))
            edge_vectors.append(v)
    xy, residual = solve_positions(edges, np.array(edge_vectors), nverts)
    xy -= xy.min(axis=0)
    xy = np.round(xy, 9) + 0.0

    # 6. panels, in tree order (trunk faces first, breadth first), with closed motions
    panels: list[Panel] = []
    index_of: dict[str, int] = {}
    for f in order:
        p = parent_face[f]
        loop = trunk_loops[f]
        crease, angle = None, 0.0
        if p is not None:
            i = solid.edge_index(p, f)
            crease = (vid[(p, i)], vid[(p, (i + 1) % len(unfold[p]))])
            angle = solid.fold_angle(p, f)
        index_of[f] = len(panels)
        panels.append(Panel(f, solid.source_of(f), f, None, tuple(loop), (0.0,) * len(loop),
                            None if p is None else index_of[p], crease, angle))
    counts: dict[str, int] = {}
    first_of: dict[int, int] = {}  # mechanism index -> the pattern index of its first panel
    for mi, spec, vertex_ids, host, crease, angle in mech_panels:
        name = f"{spec.role}_{spec.host[0]}_{spec.host[1]}"
        counts[name] = counts.get(name, 0) + 1
        if counts[name] > 1:
            name = f"{name}_{counts[name]}"
        first_of.setdefault(mi, len(panels))
        par = index_of[host] if spec.on is None else first_of[mi] + spec.on
        panels.append(Panel(name, spec.role, spec.lands_on, mi, vertex_ids, spec.outline.bulges, par, crease, angle,
                            spec.side))
    # closed motions: the root on its face, each panel its parent's times the turn about its crease
    hinged = [k for k, pn in enumerate(panels) if pn.parent is not None]
    ends = np.array([panels[k].crease for k in hinged], int).reshape(-1, 2)
    dirs, points = hinge_axes(xy[ends[:, 0]], xy[ends[:, 1]])
    turns = dict(zip(hinged, axes_rotations(dirs, points, np.array([[panels[k].fold_angle for k in hinged]]))[0]))
    motions: list[np.ndarray] = []
    for k, pn in enumerate(panels):  # parents first
        motions.append(frame_motion(solid, pn.face, xy[vid[(pn.face, 0)]]) if pn.parent is None
                       else motions[pn.parent] @ turns[k])
    cuts = _inner_cuts(mechs, design, solid, unfold, vid, xy, index_of)
    pattern = Pattern(design, frozen(xy), tuple(panels), tuple(frozen(mm) for mm in motions), residual, cuts=cuts)
    pattern.cached(MECHANISM_PANELS, lambda: mech_specs)  # kept for its zones, and its board layouts' zones
    return pattern


def _inner_cuts(mechs, design: Design, solid, unfold, vid, xy: np.ndarray, index_of) -> tuple[InnerCut, ...]:
    """The mechanisms' cut lines (:meth:`~cartonist.mechanisms.Mechanism.cuts`) in the flat.

    A :class:`~cartonist.mechanisms.base.CutSpec` is given in the frame of its
    host edge, as a panel is: x from the edge's end corner (in the face's
    counter-clockwise order) towards its start, y away from the face, so y < 0
    lies inside it. The edge's corners are taken from the solved layout.
    """
    out: list[InnerCut] = []
    for mi, mech in enumerate(mechs):
        for spec in mech.cuts(design.mechanisms[mi].param_dict):
            face, nb = spec.host
            if face not in index_of:
                raise AssertionError(f"{mech.where}: a cut in {face}, which is not a trunk face")
            k = solid.edge_index(face, nb)
            ea = xy[vid[(face, k)]]
            eb = xy[vid[(face, (k + 1) % len(unfold[face]))]]
            length = float(np.linalg.norm(ea - eb))
            (ax, ay), (bx, by) = ea.tolist(), eb.tolist()
            ux, uy = (ax - bx) / length, (ay - by) / length  # the x axis; y is (-uy, ux), out of the face
            # eb + px x + py y, term for term in plain floats
            pts = np.array([((bx + px * ux) + py * -uy, (by + px * uy) + py * ux) for px, py in spec.points])
            out.append(InnerCut(frozen(np.round(pts, 9) + 0.0), index_of[face], mi, spec.role, spec.closed,
                                spec.through))
    return tuple(out)
