"""The flat pattern: an immutable, FOLD-shaped value built from a design.

Vertices are shared between panels only along creases (and slits), so a
vertex always folds to a single 3D point. Panels are counter-clockwise seen
from the printed (outside) side; positions come from a least-squares
(Poisson) solve of the edge vectors with one fixed vertex. Each panel carries
the rigid motion that takes it from the flat to the closed carton, composed
from rotations about the creases along the panel tree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from .box import FACES, Dims, edge_index, face_corners, face_frame, face_size
from .design import Design
from .outline import outline_area, sample_outline

_ROT = [np.array(m, dtype=float) for m in ([[1, 0], [0, 1]], [[0, -1], [1, 0]], [[-1, 0], [0, -1]], [[0, 1], [-1, 0]])]


def rot(q: int) -> np.ndarray:
    """Exact rotation by ``q`` quarter turns."""
    return _ROT[q % 4]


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
        parent: index of the panel it hangs on (None for the root).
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
class Pattern:
    """A flat carton pattern and its closed state.

    Build one with :func:`cartonist.synthesize` or :func:`build_pattern`.
    """

    design: Design
    vertices: np.ndarray  # (n, 2) flat positions, read-only
    panels: tuple[Panel, ...]
    motions: tuple[np.ndarray, ...]  # per panel, 4x4: flat (x, y, 0, 1) -> closed
    layout_residual: float

    @property
    def dims(self) -> Dims:
        return self.design.dims

    @property
    def tol(self) -> float:
        return 1e-6 * self.dims.largest

    @property
    def root(self) -> int:
        return next(i for i, p in enumerate(self.panels) if p.parent is None)

    def panel_points(self, i: int) -> np.ndarray:
        return self.vertices[list(self.panels[i].vertices)]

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
            cache[key] = _frozen(sample_outline(self.panel_points(i), np.array(self.panels[i].bulges), per_arc))
        return cache[key]

    @cached_property
    def _outline_cache(self) -> dict:
        return {}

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
        edge between two panels), ``"M"`` for a crease. ``bulge`` is relative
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
                kind = "M"
            else:
                kind = "C"
            out.append((a, b, kind, bulge, i, j))
        return tuple(out)

    def crease_segments(self) -> np.ndarray:
        """Flat crease segments, shape (k, 2, 2)."""
        segs = [(self.vertices[a], self.vertices[b]) for a, b, kind, *_ in self.edges if kind == "M"]
        return np.array(segs).reshape(-1, 2, 2)

    @cached_property
    def cut_loops(self) -> tuple[tuple[tuple[int, int, float], ...], ...]:
        """Closed loops of boundary edges ``(v0, v1, bulge)``, outer outline first.

        The outer outline is counter-clockwise; the pattern has no holes, so
        there is exactly one loop unless panels only touch at points.
        """
        nxt: dict[int, list[tuple[int, float]]] = {}
        for a, b, kind, bulge, i, j in self.edges:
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


def apply(m: np.ndarray, pts2: np.ndarray) -> np.ndarray:
    """Apply a 4x4 motion to flat 2D points."""
    pts2 = np.asarray(pts2, float)
    return pts2 @ m[:3, :2].T + m[:3, 3]


def hinge_rotation(a: np.ndarray, b: np.ndarray, angle_deg: float) -> np.ndarray:
    """4x4 rotation about the flat line through ``a`` and ``b`` (axis a -> b).

    With ``a -> b`` the parent's counter-clockwise direction along a crease,
    the child lies to the right of the axis, and a positive angle turns it
    towards -z: away from the printed side, into the carton.
    """
    d = np.array([b[0] - a[0], b[1] - a[1], 0.0])
    d /= np.linalg.norm(d)
    t = math.radians(angle_deg)
    c, s = math.cos(t), math.sin(t)
    k = np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
    r = np.eye(3) + s * k + (1 - c) * (k @ k)
    m = np.eye(4)
    m[:3, :3] = r
    p = np.array([a[0], a[1], 0.0])
    m[:3, 3] = p - r @ p
    return m


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.flags.writeable = False
    return a


def build_pattern(design: Design) -> Pattern:
    """Lay out ``design`` flat and compute its closed state.

    Raises:
        DesignError: if the design is invalid (see :meth:`Design.validate`).
    """
    design.validate()
    return _build(design)


def _build(design: Design) -> Pattern:
    dims = design.dims
    mechs = design.bound()
    deleted = {f for m in mechs for f in m.deleted_faces()}
    trunk = [f for f in FACES if f not in deleted]
    tree = [c for c in design.creases if not (set(c) & deleted)]
    root = "bottom" if "bottom" in trunk else next(
        g for c in design.creases for f, g in (c, c[::-1]) if f == "bottom"
    )
    adj: dict[str, list[str]] = {f: [] for f in trunk}
    for a, b in tree:
        adj[a].append(b)
        adj[b].append(a)

    # 1. quarter-turn orientation of each trunk face in the flat (BFS from root)
    quarter = {root: 0}
    parent_face: dict[str, str | None] = {root: None}
    order = [root]
    for f in order:
        for g in sorted(adj[f], key=FACES.index):
            if g in quarter:
                continue
            i, j = edge_index(f, g), edge_index(g, f)
            quarter[g] = (quarter[f] + i + 2 - j) % 4
            parent_face[g] = f
            order.append(g)

    # 2. vertex identities: corners, merged across creases
    vid: dict[tuple[str, int], int] = {}
    nverts = 0
    for f in order:
        for c in range(4):
            vid[(f, c)] = -1
    for f in order:
        p = parent_face[f]
        if p is not None:
            i, j = edge_index(p, f), edge_index(f, p)
            # p's edge i runs corner i -> i+1; f's edge j runs the other way
            vid[(f, j)] = vid[(p, (i + 1) % 4)]
            vid[(f, (j + 1) % 4)] = vid[(p, i)]
        for c in range(4):
            if vid[(f, c)] < 0:
                vid[(f, c)] = nverts
                nverts += 1

    # 3. mechanism panels in their host-edge frames
    tol = 1e-9 * dims.largest
    edge_points: dict[tuple[str, int], list[tuple[float, int]]] = {}
    vectors: list[tuple[int, int, np.ndarray]] = []
    mech_panels = []  # (spec index, PanelSpec, vertex ids, host face, host edge index, hinge ids)
    for mi, mech in enumerate(mechs):
        for spec in mech.panels(design.mechanisms[mi].param_dict):
            host, nb = spec.host
            k = edge_index(host, nb)
            ell = face_size(host, dims)[k % 2]
            r_local = rot(quarter[host] + k + 2)  # host-edge frame -> flat
            ids = []
            for x, y in spec.outline.points:
                if abs(y) <= tol:
                    lam = ell - x  # distance from corner k along the edge
                    if abs(lam) <= tol:
                        ids.append(vid[(host, k)])
                    elif abs(lam - ell) <= tol:
                        ids.append(vid[(host, (k + 1) % 4)])
                    else:
                        ids.append(nverts)
                        edge_points.setdefault((host, k), []).append((lam, nverts))
                        nverts += 1
                else:
                    ids.append(nverts)
                    nverts += 1
            pts = np.array(spec.outline.points)
            n = len(ids)
            for e in range(n):
                vectors.append((ids[e], ids[(e + 1) % n], r_local @ (pts[(e + 1) % n] - pts[e])))
            h0, h1 = spec.hinge
            def find(xv):
                best = min(((abs(x - xv), i) for (x, y), i in zip(spec.outline.points, ids) if abs(y) <= tol))
                if best[0] > 1e3 * tol:
                    raise AssertionError(f"{spec.role}: hinge end {xv} is not a base vertex")
                return best[1]
            # in the host's counter-clockwise order the edge runs x = ell -> 0
            crease = (find(h1), find(h0))
            mech_panels.append((mi, spec, tuple(ids), host, k, crease))

    # 4. trunk face edge vectors, through inserted points
    trunk_loops: dict[str, list[int]] = {}
    for f in order:
        su, sv = face_size(f, dims)
        loop = []
        for k in range(4):
            ell = su if k % 2 == 0 else sv
            d = rot(quarter[f] + k) @ np.array([1.0, 0.0])
            pts = [(0.0, vid[(f, k)])] + sorted(edge_points.get((f, k), [])) + [(ell, vid[(f, (k + 1) % 4)])]
            for (l0, i0), (l1, i1) in zip(pts, pts[1:]):
                vectors.append((i0, i1, d * (l1 - l0)))
            loop.extend(i for _, i in pts[:-1])
        trunk_loops[f] = loop

    # 5. Poisson solve: p_j - p_i = e_ij for every edge, p_0 fixed at the origin
    uniq: dict[tuple[int, int], np.ndarray] = {}
    for i, j, v in vectors:
        if (j, i) in uniq or (i, j) in uniq:
            continue
        uniq[(i, j)] = v
    m = len(uniq)
    rows = np.repeat(np.arange(m), 2)
    cols = np.array([[i, j] for i, j in uniq]).ravel()
    vals = np.tile([-1.0, 1.0], m)
    a = sp.csr_matrix((vals, (rows, cols)), shape=(m, nverts))
    rhs = np.array(list(uniq.values()))
    ared = a[:, 1:]
    lap = (ared.T @ ared).tocsc()
    sol = spsolve(lap, ared.T @ rhs)
    xy = np.vstack([np.zeros((1, 2)), np.asarray(sol).reshape(-1, 2)])
    residual = float(np.abs(a @ xy - rhs).max())
    xy -= xy.min(axis=0)
    xy = np.round(xy, 9) + 0.0

    # 6. panels, in tree order (trunk faces first, BFS), with closed motions
    panels: list[Panel] = []
    motions: list[np.ndarray] = []
    index_of: dict[str, int] = {}
    for f in order:
        p = parent_face[f]
        loop = trunk_loops[f]
        if p is None:
            mot = _root_motion(f, xy[vid[(f, 0)]], quarter[f], dims)
            crease = None
        else:
            i = edge_index(p, f)
            crease = (vid[(p, i)], vid[(p, (i + 1) % 4)])
            mot = motions[index_of[p]] @ hinge_rotation(xy[crease[0]], xy[crease[1]], 90.0)
        index_of[f] = len(panels)
        panels.append(Panel(f, f, f, None, tuple(loop), (0.0,) * len(loop),
                            None if p is None else index_of[p], crease, 0.0 if p is None else 90.0))
        motions.append(mot)
    counts: dict[str, int] = {}
    for mi, spec, ids, host, k, crease in mech_panels:
        name = f"{spec.role}_{spec.host[0]}_{spec.host[1]}"
        counts[name] = counts.get(name, 0) + 1
        if counts[name] > 1:
            name = f"{name}_{counts[name]}"
        par = index_of[host]
        mot = motions[par] @ hinge_rotation(xy[crease[0]], xy[crease[1]], spec.fold_angle)
        panels.append(Panel(name, spec.role, spec.lands_on, mi, ids, spec.outline.bulges, par, crease, spec.fold_angle, spec.side))
        motions.append(mot)
    # the host faces' loops must include the inserted base points: done in step 4
    return Pattern(design, _frozen(xy), tuple(panels), tuple(_frozen(mm) for mm in motions), residual)


def _root_motion(face: str, corner0_flat: np.ndarray, quarter: int, dims: Dims) -> np.ndarray:
    """Motion taking the root face from the flat onto its box face."""
    origin, u, v, n = face_frame(face, dims)
    back = rot(-quarter)  # flat direction -> face (s, t)
    lin = np.column_stack([u, v]) @ back
    m = np.eye(4)
    m[:3, :2] = lin
    m[:3, 2] = n
    m[:3, 3] = origin - lin @ corner0_flat
    return m


def face_rectangle(face: str, dims: Dims) -> np.ndarray:
    """Closed-state corners of a box face (re-exported for audits)."""
    return face_corners(face, dims)
