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
creases short of corners. :func:`join_short_slits` joins a piece too short to
cut that a panel and its parent share on their crease line to the piece beside it.

Works on panel loops (vertex ids, counter-clockwise) and the vertex array
before a :class:`~cartonist.layout.pattern.Pattern` is made of them.
"""

from __future__ import annotations

import math
from collections import Counter
from itertools import chain

import numpy as np

from cartonist.layout.offset import point_distance
from cartonist.layout.weld import on_unit_line

__all__ = ["chamfer_slivers", "join_short_slits", "short_runs"]


def short_runs(loops, bulges, V: np.ndarray, min_knife: float, tol: float):
    """Straight runs of boundary edges shorter than ``min_knife``: ``(panel, k0, k1, length)``,
    the run being edges ``k0 .. k1`` (inclusive, cyclic) of that panel's loop."""
    index = _Index(loops)
    verts = np.asarray(V, float).tolist()
    lengths = _edge_lengths(index.keys, V)
    return [r for i in range(len(loops))
            for r in _loop_runs(i, loops[i], bulges[i], index.keys[i], verts, index.edges, lengths, min_knife - tol,
                                tol)]


def _loop_runs(i: int, lp: list[int], bl: list[float], keys: list[tuple[int, int]], verts: list[tuple[float, float]],
               edges, lengths: dict[tuple[int, int], float], short: float,
               tol: float) -> list[tuple[int, int, int, float]]:
    """:func:`short_runs` of loop ``i`` alone, its runs shorter than ``short``; ``keys``
    are its edges' :func:`_edge_key`, ``edges`` lists the loops having each edge (an
    edge had once is a boundary edge, a cut), ``lengths`` has every edge's length
    (``np.hypot``'s) by its key."""
    ell = [lengths[key] for key in keys]
    if not ell or min(ell) >= short:
        return []  # no short edge at all, so no short run
    starts = [k for k, e in enumerate(ell) if e < short and bl[k] == 0.0 and len(edges[keys[k]]) == 1]
    if not starts:
        return []  # no short straight boundary edge
    m = len(lp)

    def bnd(k: int) -> bool:  # a straight boundary edge
        return bl[k] == 0.0 and len(edges[keys[k]]) == 1

    cont: dict[int, bool] = {}  # edge k runs on straight into edge k + 1, both boundary (as needed)

    def runs_on(k: int) -> bool:
        c = cont.get(k)
        if c is None:
            n = (k + 1) % m
            c = False
            if bnd(k) and bnd(n):
                (ax, ay), (bx, by), (cx, cy) = verts[lp[k]], verts[lp[n]], verts[lp[(n + 1) % m]]
                dx, dy, ex, ey = bx - ax, by - ay, cx - bx, cy - by
                c = abs(dx * ey - dy * ex) <= tol * (ell[k] + ell[n]) and dx * ex + dy * ey > 0
            cont[k] = c
        return c

    out = []
    seen: set[int] = set()
    for k in starts:
        e0 = k
        while runs_on((e0 - 1) % m) and (e0 - 1) % m != k:
            e0 = (e0 - 1) % m
        if e0 in seen:
            continue
        seen.add(e0)
        e1 = e0
        while runs_on(e1) and (e1 + 1) % m != e0:
            e1 = (e1 + 1) % m
        if e1 == e0:
            total = ell[e0]  # one edge: its own length (np.hypot's, as below)
        else:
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
    V = np.asarray(V, float)
    verts = V.tolist()  # [x, y] each; the new corners are appended as (x, y)
    failed: set[tuple] = set()
    index = _Index(loops)
    per_loop: list[list[tuple[int, int, int, float]]] = [[] for _ in loops]
    stale: set[int] | range = range(len(loops))
    lengths = _edge_lengths(index.keys, V)
    short = min_knife - tol
    for _ in range(max_rounds):
        index.refresh()
        _add_lengths(lengths, index.take_added(), verts)
        for i in stale:
            per_loop[i] = _loop_runs(i, loops[i], bulges[i], index.keys[i], verts, index.edges, lengths, short, tol)
        runs = [r for rs in per_loop for r in rs]
        if failed:
            runs = [r for r in runs if _key(loops, r) not in failed]
        if not runs:
            break
        touched: set[int] = set()
        for r in sorted(runs, key=lambda r: r[3]):
            i, k0, k1 = r[0], r[1], r[2]
            if i in touched:
                continue  # its loop changed this round: look again next round
            changed = _chamfer(loops, bulges, verts, i, k0, k1, min_knife, tol, index)
            if changed is None:
                failed.add(_key(loops, r))
            else:
                touched.update(changed)
        stale = touched
    return loops, bulges, np.concatenate([V, np.array(verts[len(V):], float).reshape(-1, 2)])


def _edge_lengths(keys: list[list[tuple[int, int]]], V: np.ndarray) -> dict[tuple[int, int], float]:
    """The length of every edge of ``keys`` (per loop, its edges' :func:`_edge_key`), by
    its key, all at once (``np.hypot``'s, as :func:`_loop_runs` takes them)."""
    flat = [key for ks in keys for key in ks]
    if not flat:
        return {}
    P = np.asarray(V, float)
    ends = np.fromiter(chain.from_iterable(flat), dtype=np.intp, count=2 * len(flat)).reshape(-1, 2)
    d = P[ends[:, 1]] - P[ends[:, 0]]
    return dict(zip(flat, np.hypot(d[:, 0], d[:, 1]).tolist()))


def _add_lengths(lengths: dict[tuple[int, int], float], keys: list[tuple[int, int]],
                 verts: list[tuple[float, float]]) -> None:
    """Add to ``lengths`` the edges of ``keys`` (:func:`_edge_key`'s) it lacks, all at
    once (``np.hypot``'s; the same either way along an edge)."""
    todo = [key for key in keys if key not in lengths]
    if not todo:
        return
    dx = [verts[b][0] - verts[a][0] for a, b in todo]
    dy = [verts[b][1] - verts[a][1] for a, b in todo]
    lengths.update(zip(todo, np.hypot(dx, dy).tolist()))


def _key(loops, r) -> tuple:
    i, k0, k1 = r[0], r[1], r[2]
    lp = loops[i]
    return (i, lp[k0], lp[(k1 + 1) % len(lp)])


def _edge_key(a: int, b: int) -> tuple[int, int]:
    """The key of the edge between vertices ``a`` and ``b``, either way round."""
    return (a, b) if a < b else (b, a)


class _Index:
    """How many loops use each vertex, and which loops have each edge, for the
    loops as they are (a chamfer re-indexes the loops it changes: :meth:`replaced`,
    :meth:`inserted`, or :meth:`changed` whole); ``dirty`` holds the loops changed
    since the last :meth:`refresh`."""

    def __init__(self, loops) -> None:
        self.loops = loops
        self.sets: list[set[int]] = [set(lp) for lp in loops]
        self.keys: list[list[tuple[int, int]]] = [  # each loop's edges as indexed (as _edge_key)
            [(a, b) if a < b else (b, a) for a, b in zip(lp, lp[1:] + lp[:1])] for lp in loops]
        self.key_sets: list[set[tuple[int, int]]] = [set(ks) for ks in self.keys]  # the same, as sets
        self.users: dict[int, int] = Counter(chain.from_iterable(self.sets))
        self.edges: dict[tuple[int, int], list[int]] = {}  # the loops having each edge (once per time)
        edges = self.edges
        for j, ks in enumerate(self.keys):
            for key in ks:
                edges.setdefault(key, []).append(j)
        self.dirty: set[int] = set()
        self.added: list[tuple[int, int]] = []  # the keys of the edges the loops have gained since take_added

    def refresh(self) -> None:
        """Start afresh: no loop is dirty."""
        self.dirty = set()

    def take_added(self) -> list[tuple[int, int]]:
        """The keys of the edges the loops have gained (some perhaps had before)
        since this was last asked."""
        added, self.added = self.added, []
        return added

    def changed(self, loops) -> None:
        """Index ``loops`` (their indices) as they are now, and count them dirty:
        only what changed in each is re-counted."""
        users, edges = self.users, self.edges
        for j in loops:
            lp = self.loops[j]
            now, was = set(lp), self.sets[j]
            for v in was - now:
                users[v] -= 1
            for v in now - was:
                users[v] = users.get(v, 0) + 1
            self.sets[j] = now
            keys = [(a, b) if a < b else (b, a) for a, b in zip(lp, lp[1:] + lp[:1])]  # as _edge_key
            key_set, old_keys, old_set = set(keys), self.keys[j], self.key_sets[j]
            if len(key_set) == len(keys) and len(old_set) == len(old_keys):  # each edge once, before and now
                for key in old_set - key_set:
                    edges[key].remove(j)
                for key in key_set - old_set:
                    edges.setdefault(key, []).append(j)
                    self.added.append(key)
            else:
                for key in old_keys:
                    edges[key].remove(j)
                for key in keys:
                    edges.setdefault(key, []).append(j)
                self.added += keys
            self.keys[j], self.key_sets[j] = keys, key_set
        self.dirty.update(loops)

    def replaced(self, j: int, gone: list[int], dropped: set[int], f: int) -> None:
        """Index loop ``j`` now that a chamfer has replaced its edges ``gone`` (their
        indices before) and vertices ``dropped`` by two edges meeting at vertex ``f``,
        new to it, and count it dirty."""
        keys, key_set, lp = self.keys[j], self.key_sets[j], self.loops[j]
        if len(key_set) != len(keys) or len(self.sets[j]) != len(keys) or len(lp) < 3 or len(set(gone)) != len(gone):
            self.changed([j])  # an edge or a vertex twice (or a loop all but replaced): index it whole
            return
        edges, users, verts = self.edges, self.users, self.sets[j]
        for k in gone:
            edges[keys[k]].remove(j)
            key_set.discard(keys[k])
        keys = self.keys[j] = [(a, b) if a < b else (b, a) for a, b in zip(lp, lp[1:] + lp[:1])]  # as _edge_key
        at = lp.index(f)
        for key in (keys[at - 1], keys[at]):
            edges.setdefault(key, []).append(j)
            key_set.add(key)
            self.added.append(key)
        for v in dropped:
            users[v] -= 1
            verts.discard(v)
        users[f] = users.get(f, 0) + 1
        verts.add(f)
        self.dirty.add(j)

    def inserted(self, j: int, k: int, f: int) -> None:
        """Index loop ``j`` now that vertex ``f``, new to it, has been inserted in its
        edge ``k``, and count it dirty."""
        keys, key_set = self.keys[j], self.key_sets[j]
        if len(key_set) != len(keys) or f in self.sets[j]:  # an edge twice: index it whole
            self.changed([j])
            return
        lp = self.loops[j]
        x, y = lp[k], lp[(k + 2) % len(lp)]
        old, kx, ky = keys[k], ((x, f) if x < f else (f, x)), ((f, y) if f < y else (y, f))
        keys[k] = kx
        keys.insert(k + 1, ky)
        key_set.discard(old)
        key_set.update((kx, ky))
        self.edges[old].remove(j)
        self.edges.setdefault(kx, []).append(j)
        self.edges.setdefault(ky, []).append(j)
        self.added += (kx, ky)
        self.sets[j].add(f)
        self.users[f] = self.users.get(f, 0) + 1
        self.dirty.add(j)

    def count(self, v: int) -> int:
        """How many loops use vertex ``v`` now."""
        return self.users.get(v, 0)

    def sharing(self, a: int, b: int, i: int) -> list[int]:
        """The loops other than ``i`` that have the edge ``a-b`` now (a dirty one
        once, however often it has the edge; a clean one once per time)."""
        owners = [j for j in self.edges.get(_edge_key(a, b), ()) if j != i]
        return sorted([j for j in owners if j not in self.dirty] + list({j for j in owners if j in self.dirty}))


def _chamfer(loops, bulges, verts, i: int, k0: int, k1: int, min_knife: float, tol: float,
             index: _Index | None = None) -> list[int] | None:
    """Chamfer the run of edges ``k0 .. k1`` of loop ``i`` (see the module doc), if
    it can be done; ``verts`` is a list of ``(x, y)`` the new corner is appended to,
    and ``index`` (of ``loops``, when given) is kept up to date. The loops it
    changed (``i`` first), or None when it cannot be done."""
    lp = loops[i]
    m = len(lp)
    index = index if index is not None else _Index(loops)
    users = index.count
    inner = [lp[(k0 + j) % m] for j in range(1, ((k1 - k0) % m) + 1)]  # vertices inside the run
    if any(users(v) > 1 for v in inner):
        return None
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
        first = k0 if forward else adj_k  # the edges replaced: the run's and the adjacent one, in order
        index.replaced(i, [(first + j) % m for j in range((k1 - k0) % m + 2)], drop, f)
        key = _edge_key(corner, a2)
        for j in adj_shared:  # the panel across the corner's crease gets f on that edge (its first one)
            if key in index.key_sets[j]:
                k = index.keys[j].index(key)
                loops[j].insert(k + 1, f)
                bulges[j].insert(k + 1, 0.0)
                index.inserted(j, k, f)
        return [i, *adj_shared]
    return None


def _norm(dx: float, dy: float) -> float:
    """``|(dx, dy)|`` as ``np.linalg.norm`` computes it (to the bit)."""
    return math.sqrt(dx * dx + dy * dy)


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


def join_short_slits(loops: list[list[int]], bulges: list[list[float]], V: np.ndarray, creases,
                     min_knife: float, tol: float) -> None:
    """Pieces shorter than a knife can cut (``min_knife``) that a panel and its
    parent share on their crease's line, where a glue tab's cut-back leaves its
    corner a few hundredths of a millimetre along the line, join the piece beside
    them (the crease, or a relief slit): their common vertex, which no other panel
    uses, leaves both loops (in place). ``creases`` lists ``(child, parent, line)``
    per crease, in the panels' order, ``line`` its flat line as
    :func:`~cartonist.layout.weld.unit_line` gives it."""
    P = np.asarray(V, float).tolist()
    users: dict[int, int] = {}  # how many loops use each vertex (counted when first asked)
    edge_sets: dict[int, set[tuple[int, int]]] = {}  # per parent: its loop's edges, until a joint leaves it
    for c, par, line in creases:
        while True:
            lp, lc = loops[par], loops[c]
            pe = edge_sets.get(par)
            if pe is None:
                pe = edge_sets[par] = {(a, b) if a < b else (b, a) for a, b in zip(lp, lp[1:] + lp[:1])}
            shared = [(a, b) for a, b, bl in zip(lc, lc[1:] + lc[:1], bulges[c])
                      if ((a, b) if a < b else (b, a)) in pe and bl == 0.0
                      and on_unit_line(P[a], P[b], line, tol)]
            if len(shared) < 2:
                break
            keys = {(a, b) if a < b else (b, a) for a, b in shared}
            joint = None  # the first end of a short piece that another piece has and no other panel
            for e in shared:
                if not point_distance(P[e[0]], P[e[1]]) < min_knife - tol:
                    continue
                if not users:
                    users = Counter(chain.from_iterable(map(set, loops)))
                v = next((v for f in shared if f != e for v in e if v in f and users.get(v) == 2), None)
                if v is not None and not _knife_goes_on(P, loops, (c, par), e, line, keys, tol):
                    joint = v
                    break
            if joint is None:
                break
            for j in (c, par):
                k = loops[j].index(joint)
                del loops[j][k]
                del bulges[j][k]
                edge_sets.pop(j, None)
            users[joint] = 0


def _knife_goes_on(P, loops, pair, e, line, shared_keys, tol: float) -> bool:
    """Does a cut edge of either panel of ``pair`` run on along the crease line
    from an end of piece ``e``? Then the piece is part of a straight knife
    run (which it lengthens) and stays a slit."""
    for j in pair:
        lp = loops[j]
        m = len(lp)
        for k in {q % m for q0, v in enumerate(lp) if v in e for q in (q0 - 1, q0)}:  # the edges at e's ends
            a, b = lp[k], lp[(k + 1) % m]
            if ((a, b) if a < b else (b, a)) not in shared_keys and on_unit_line(P[a], P[b], line, tol):
                return True
    return False
