"""Die cleanup: no knife segment shorter than a steel rule can be bent to.

Compensating a dieline for board caliper shifts each panel's edges by a few
tenths of a millimetre, differently on each side of a crease, so where a
crease ends the two sides' corners no longer meet: the longer side's edge
runs on along the crease line for a fraction of a millimetre before the
knife turns. :func:`chamfer_slivers` removes every such sliver by cutting the
corner it ends at: the corner is replaced by a point ``c >= MIN_KNIFE`` along
the panel's other edge there, and the knife runs straight from the sliver's
far end to it. That only removes board (a corner triangle a fraction of a
millimetre wide), so nothing new can collide; where the other edge is a
crease, the crease stops ``c`` short of the corner, as dies commonly stop
creases short of corners.

Works on panel loops (vertex ids, counter-clockwise) and the vertex array
before a :class:`~cartonist.layout.pattern.Pattern` is made of them.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["chamfer_slivers", "short_runs"]


def short_runs(loops, bulges, V: np.ndarray, min_knife: float, tol: float):
    """Straight runs of boundary edges shorter than ``min_knife``: ``(panel, k0, k1, length)``,
    the run being edges ``k0 .. k1`` (inclusive, cyclic) of that panel's loop."""
    edges = _Index(loops).edges
    verts = [tuple(v) for v in np.asarray(V, float).tolist()]
    lengths: dict[tuple[int, int], float] = {}
    return [r for i in range(len(loops))
            for r in _loop_runs(i, loops[i], bulges[i], verts, edges, lengths, min_knife, tol)]


def _loop_runs(i: int, lp: list[int], bl: list[float], verts: list[tuple[float, float]], edges,
               lengths: dict[tuple[int, int], float], min_knife: float, tol: float) -> list[tuple[int, int, int, float]]:
    """:func:`short_runs` of loop ``i`` alone; ``edges`` lists the loops having
    each edge (an edge had once is a boundary edge, a cut), ``lengths`` keeps
    the edges' lengths (``np.hypot``'s) by their :func:`_edge_key` (the ones it
    lacks are added)."""
    m = len(lp)
    nxt = lp[1:] + lp[:1]
    short = min_knife - tol
    bnd = [False] * m  # straight boundary edges, with their lengths
    ell = [0.0] * m
    todo: list[tuple[int, tuple[int, int]]] = []  # boundary edges whose lengths are not known yet
    owners, known = edges.get, lengths.get
    any_short = False
    for k, (a, b, bulge) in enumerate(zip(lp, nxt, bl)):
        if bulge != 0.0:
            continue
        key = (a, b) if a < b else (b, a)
        if len(owners(key, ())) != 1:
            continue
        bnd[k] = True
        e = known(key)
        if e is None:
            todo.append((k, key))
        else:
            ell[k] = e
            any_short = any_short or e < short
    for k, key in todo:  # np.hypot is the same either way along the edge
        (ax, ay), (bx, by) = verts[lp[k]], verts[nxt[k]]
        lengths[key] = ell[k] = e = float(np.hypot(bx - ax, by - ay))
        any_short = any_short or e < short
    if not any_short:
        return []
    d: list[tuple[float, float]] = [(0.0, 0.0)] * m  # the boundary edges' vectors
    for k in range(m):
        if bnd[k]:
            (ax, ay), (bx, by) = verts[lp[k]], verts[nxt[k]]
            d[k] = (bx - ax, by - ay)
    cont = [False] * m  # edge k runs on straight into edge k + 1, both boundary
    for k in range(m):
        n = (k + 1) % m
        if bnd[k] and bnd[n]:
            (dx, dy), (ex, ey) = d[k], d[n]
            cont[k] = abs(dx * ey - dy * ex) <= tol * (ell[k] + ell[n]) and dx * ex + dy * ey > 0
    out = []
    seen: set[int] = set()
    for k in range(m):
        if not (bnd[k] and ell[k] < short):
            continue
        e0 = k
        while cont[(e0 - 1) % m] and (e0 - 1) % m != k:
            e0 = (e0 - 1) % m
        if e0 in seen:
            continue
        seen.add(e0)
        e1 = e0
        while cont[e1] and (e1 + 1) % m != e0:
            e1 = (e1 + 1) % m
        pa, pb = verts[lp[e0]], verts[lp[(e1 + 1) % m]]
        total = float(np.hypot(pb[0] - pa[0], pb[1] - pa[1]))
        if total < short:
            out.append((i, e0, e1, total))
    return out


def chamfer_slivers(loops: list[list[int]], bulges: list[list[float]], V: np.ndarray, min_knife: float,
                    tol: float, max_rounds: int = 20) -> tuple[list[list[int]], list[list[float]], np.ndarray]:
    """The loops with every short boundary run chamfered away where possible (see the module doc).

    Each round chamfers the shortest runs first, one per loop; a loop a chamfer
    changed is looked at again in the next round (only those: a chamfer adds
    vertices and changes no other loop's edges, so the others' runs stay)."""
    loops = [list(lp) for lp in loops]
    bulges = [list(b) for b in bulges]
    verts = [tuple(v) for v in np.asarray(V, float).tolist()]
    failed: set[tuple] = set()
    index = _Index(loops)
    per_loop: list[list[tuple[int, int, int, float]]] = [[] for _ in loops]
    stale = set(range(len(loops)))
    lengths = _edge_lengths(loops, V)
    for _ in range(max_rounds):
        index.refresh()
        for i in stale:
            per_loop[i] = _loop_runs(i, loops[i], bulges[i], verts, index.edges, lengths, min_knife, tol)
        runs = [r for rs in per_loop for r in rs if _key(loops, r) not in failed]
        if not runs:
            break
        touched: set[int] = set()
        for r in sorted(runs, key=lambda r: r[3]):
            i, k0, k1 = r[0], r[1], r[2]
            if i in touched:
                continue  # its loop changed this round: look again next round
            sizes = [len(lp) for lp in loops]
            if _chamfer(loops, bulges, verts, i, k0, k1, min_knife, tol, index):
                touched.update(j for j in range(len(loops)) if len(loops[j]) != sizes[j])
                touched.add(i)
                index.dirty |= touched
            else:
                failed.add(_key(loops, r))
        stale = touched
    return loops, bulges, np.array(verts)


def _edge_lengths(loops, V: np.ndarray) -> dict[tuple[int, int], float]:
    """Every edge's length by its :func:`_edge_key`, all at once (``np.hypot``'s,
    as :func:`_loop_runs` takes them, to the bit)."""
    ia = [v for lp in loops for v in lp]
    ib = [v for lp in loops for v in lp[1:] + lp[:1]]
    if not ia:
        return {}
    P = np.asarray(V, float)
    d = P[ib] - P[ia]
    return dict(zip([(a, b) if a < b else (b, a) for a, b in zip(ia, ib)], np.hypot(d[:, 0], d[:, 1]).tolist()))


def _key(loops, r) -> tuple:
    i, k0, k1 = r[0], r[1], r[2]
    lp = loops[i]
    return (i, lp[k0], lp[(k1 + 1) % len(lp)])


def _edge_key(a: int, b: int) -> tuple[int, int]:
    """The key of the edge between vertices ``a`` and ``b``, either way round."""
    return (a, b) if a < b else (b, a)


class _Index:
    """How many loops use each vertex, and which loops have each edge, for the
    loops as they were when last refreshed, corrected for the ``dirty`` loops
    changed since."""

    def __init__(self, loops) -> None:
        self.loops = loops
        self.sets: list[set[int]] = [set() for _ in loops]
        self.keys: list[list[tuple[int, int]]] = [[] for _ in loops]  # each loop's edges as indexed
        self.users: dict[int, int] = {}
        self.edges: dict[tuple[int, int], list[int]] = {}  # the loops having each edge (once per time)
        self.dirty: set[int] = set(range(len(loops)))
        self.refresh()

    def refresh(self) -> None:
        """Index the dirty loops as they are now (none is dirty after)."""
        users, edges = self.users, self.edges
        for j in sorted(self.dirty):
            for v in self.sets[j]:
                users[v] -= 1
            for key in self.keys[j]:
                edges[key].remove(j)
            lp = self.loops[j]
            self.sets[j] = set(lp)
            for v in self.sets[j]:
                users[v] = users.get(v, 0) + 1
            self.keys[j] = [(a, b) if a < b else (b, a) for a, b in zip(lp, lp[1:] + lp[:1])]  # as _edge_key
            for key in self.keys[j]:
                edges.setdefault(key, []).append(j)
        self.dirty = set()

    def count(self, v: int) -> int:
        """How many loops use vertex ``v`` now."""
        n = self.users.get(v, 0)
        for j in self.dirty:
            n += (v in self.loops[j]) - (v in self.sets[j])
        return n

    def sharing(self, a: int, b: int, i: int) -> list[int]:
        """The loops other than ``i`` that have the edge ``a-b`` now."""
        out = [j for j in self.edges.get(_edge_key(a, b), ()) if j != i and j not in self.dirty]
        out += [j for j in sorted(self.dirty) if j != i and _has_edge(self.loops[j], a, b)]
        return sorted(out)


def _chamfer(loops, bulges, verts, i: int, k0: int, k1: int, min_knife: float, tol: float,
             index: _Index | None = None) -> bool:
    """Chamfer the run of edges ``k0 .. k1`` of loop ``i`` (see the module doc), if
    it can be done; ``verts`` is a list of ``(x, y)`` the new corner is appended to."""
    lp = loops[i]
    m = len(lp)
    index = index if index is not None else _Index(loops)
    users = index.count
    inner = [lp[(k0 + j) % m] for j in range(1, ((k1 - k0) % m) + 1)]  # vertices inside the run
    if any(users(v) > 1 for v in inner):
        return False
    start, end = lp[k0], lp[(k1 + 1) % m]
    # try to cut the corner at the run's end (the panel's next edge), then at its start (its previous edge)
    for corner, far, adj_k, forward in ((end, start, (k1 + 1) % m, True), (start, end, (k0 - 1) % m, False)):
        a2 = lp[(adj_k + 1) % m] if forward else lp[adj_k]
        if bulges[i][adj_k] != 0.0:
            continue
        pa, pb, pf = verts[corner], verts[a2], verts[far]
        ell = _norm(pb[0] - pa[0], pb[1] - pa[1])
        u = ((pb[0] - pa[0]) / ell, (pb[1] - pa[1]) / ell)
        c = _reach(pa, u, pf, min_knife)
        if c is None or c >= ell - tol:
            continue
        reach = ell  # the straight run the adjacent edge starts, beyond a2 too
        step = 1 if forward else -1
        j = (adj_k + 1) % m if forward else adj_k
        for _ in range(m):
            nj = (j + step) % m
            q1, q0 = verts[lp[nj]], verts[lp[j]]
            dx, dy = q1[0] - q0[0], q1[1] - q0[1]
            if _norm(dx, dy) <= tol or abs(dx * u[1] - dy * u[0]) > tol or dx * u[0] + dy * u[1] <= 0:
                break
            reach += _norm(dx, dy)
            j = nj
        if reach - c < min_knife - tol:
            continue
        adj_shared = index.sharing(corner, a2, i)
        if users(corner) > 1 + len(adj_shared) or (users(corner) > 1 and not adj_shared):
            continue  # the corner is a vertex of other panels as well: leave it
        f = len(verts)
        verts.append((pa[0] + c * u[0], pa[1] + c * u[1]))
        # the panel: drop the run's inner vertices and the corner, insert f
        drop = set(inner) | {corner}
        new_lp, new_b = [], []
        for k in range(m):
            v = lp[k]
            if v in drop:
                if v == corner:
                    if forward:  # ... far -> f -> a2 ...
                        new_lp.append(f)
                        new_b.append(bulges[i][adj_k])
                    else:  # ... a2 -> f -> far ...
                        new_lp.append(f)
                        new_b.append(0.0)
                continue
            new_lp.append(v)
            new_b.append(bulges[i][k] if not (not forward and v == a2) else 0.0)
        loops[i], bulges[i] = new_lp, new_b
        for j in adj_shared:  # the panel across the corner's crease gets f on that edge
            other = loops[j]
            mm = len(other)
            for k in range(mm):
                if {other[k], other[(k + 1) % mm]} == {corner, a2}:
                    other.insert(k + 1, f)
                    bulges[j].insert(k + 1, 0.0)
                    break
        return True
    return False


def _norm(dx: float, dy: float) -> float:
    """``|(dx, dy)|`` as ``np.linalg.norm`` computes it (to the bit)."""
    return math.sqrt(dx * dx + dy * dy)


def _has_edge(lp, a: int, b: int) -> bool:
    if a not in lp or b not in lp:
        return False
    m = len(lp)
    for k in range(m):
        x, y = lp[k], lp[(k + 1) % m]
        if (x == a and y == b) or (x == b and y == a):
            return True
    return False


def _reach(pa, u, pf, min_knife: float) -> float | None:
    """The smallest c >= min_knife with |pa + c u - pf| >= min_knife."""
    wx, wy = pa[0] - pf[0], pa[1] - pf[1]
    # |w + c u|^2 = c^2 + 2 c (w.u) + |w|^2 >= k^2
    b = wx * u[0] + wy * u[1]
    disc = b * b - ((wx * wx + wy * wy) - min_knife ** 2)
    c = min_knife
    if disc > 0:
        c = max(c, -b + math.sqrt(disc))
    return c
