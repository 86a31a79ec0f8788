"""The collision check while folding: do two panels pass through each other?

:func:`find_collision` samples a folding sequence and looks for panels
crossing each other's planes where their crossing segments overlap, or one
passing wholly through the other between two samples. Panels stacked on one
face are offset by their layers (:mod:`.stacking`), so flaps lying flat
against a face are not counted. Pure numpy.

**Designed contacts.** Rigid boards cannot flex, but a carton's locks work by
boards that do, locally: a tuck slides past the dust-flap shoulders it then
catches. A mechanism declares those parts as *zones*
(:class:`cartonist.mechanisms.base.Zone`, laid out by :mod:`.zones`): a band
of a panel, bounded in size, naming the panel roles it may touch. When two
panels cross, the crossing is a designed contact only if it stays inside a
zone of each that names the other: the check is run again with each panel's
zones cut away (``A`` less its zones against ``B``, and ``A`` against ``B``
less its zones) and finds nothing. Anything else, a crossing that reaches
beyond either zone, a pair that does not name each other, a zone wider than
its declared ``reach``, is a collision. :func:`collision_scan` also returns the
designed contacts it let pass.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from cartonist.layout.offset import dot3
from cartonist.layout.sampled import SampledOutlines, placed_outline

if TYPE_CHECKING:  # pragma: no cover - types only
    from cartonist.layout.folding import FoldSequence

__all__ = ["Collision", "Contact", "collision_scan", "find_collision", "inset", "inset_all", "polygons_overlap"]


@dataclass(frozen=True)
class Collision:
    """Two panels passing through each other while folding."""

    step: int
    t: float
    panels: tuple[str, str]
    label: str
    #: ``"corner"`` when a corner went through a face between two samples (the
    #: finer test of rules 2), else ``""``
    how: str = ""

    def __str__(self) -> str:
        return f"step {self.step + 1} ({self.label}), t = {self.t:.3f}: {self.panels[0]} passes through {self.panels[1]}"



@dataclass(frozen=True)
class Contact:
    """A designed contact: panels ``panels`` (indices) crossed within their zones in ``step``."""

    step: int
    panels: tuple[int, int]
    zones: tuple[str, str]


def find_collision(seq: "FoldSequence", samples_per_step: int = 6, corners: bool | None = None) -> Collision | None:
    """The first time two panels pass through each other, or None.

    Crossings inside the zones of designed contacts do not count (see the
    module docstring and :func:`collision_scan`).
    Each step is sampled at ``samples_per_step`` interior times and at its end.
    Each panel is offset along its own normal by its layer (see
    :attr:`FoldSequence.layers`) times ``eps = 1e-4`` of the largest box
    dimension, so flaps stacked on a face are parallel, not coplanar, and is
    inset by ``eps / 2``, so a stacked flap cannot slip unseen under the edge of
    a panel standing on that face. Two panels collide when each crosses the
    other's plane by more than ``eps / 4`` and their crossing segments overlap
    by more than ``8 eps`` times the deeper of their layers on the line where
    the planes meet (less is the sliver where two tapered flaps stacked on
    neighbouring faces meet at a corner), or when between two samples one
    passes wholly through the other, or a corner of one goes through the
    other's face. Panels joined by a crease are not compared.
    """
    return _scan(seq, samples_per_step, corners, False)[0]


def collision_scan(seq: "FoldSequence", samples_per_step: int = 6,
                   corners: bool | None = None) -> tuple[Collision | None, tuple[Contact, ...]]:
    """The first collision (or None) and the designed contacts met before it.

    ``corners`` adds the test of corners going through faces between samples
    (rules 2); by default it is made for designs of rules 2 and later, so a
    design of rules 1 folds, and chooses its plan, as it always did."""
    return _scan(seq, samples_per_step, corners, True)


def _scan(seq: "FoldSequence", samples_per_step: int, corners: bool | None,
          all_contacts: bool) -> tuple[Collision | None, tuple[Contact, ...]]:
    """:func:`collision_scan`; without ``all_contacts`` the crossings of a
    designed pair after its scan are not looked at (they can only be more
    contacts of that pair, never a collision), so the contacts may be fewer."""
    pat = seq.pattern
    if corners is None:
        corners = pat.design.rules >= 2
    n = len(pat.panels)
    contacts: list[Contact] = []
    if n < 2 or not seq.steps:
        return None, ()
    # a panel and its parent share a crease: the child passes through the
    # parent exactly when it turns beyond flat-folded (|angle| > 180 degrees)
    for k, st in enumerate(seq.steps):
        for r in st.rotations:
            parent = pat.panels[r.panel].parent
            if max(abs(r.start), abs(r.end)) > 180.0 + 1e-9 and parent is not None:
                t = k + (min(1.0, (180.0 - abs(r.start)) / abs(r.end - r.start)) if abs(r.start) <= 180 else 0.0)
                return Collision(k, float(t), (pat.panels[r.panel].name, pat.panels[parent].name), st.label), ()
    eps = 1e-4 * pat.dims.largest
    margin = eps / 4
    layers = seq.layers
    outlines = inset_all([pat.panel_outline(i, 4) for i in range(n)], eps / 2)
    sizes = [len(o) for o in outlines]
    width = max(sizes)
    local = np.zeros((n, width, 4))
    # each outline padded to the width with its last point (repeats change no extremes)
    first = np.cumsum([0] + sizes[:-1])
    pad = first[:, None] + np.minimum(np.arange(width)[None, :], np.array(sizes)[:, None] - 1)
    local[:, :, :2] = np.concatenate(outlines)[pad]
    # outward on the face is the panel's own +z, unless it was folded back over
    flip = [1.0 if dot3(pat.motions[i][:3, 2].tolist(), pat.solid.normal(pat.panels[i].face).tolist()) >= 0 else -1.0
            for i in range(n)]
    local[:, :, 2] = np.array([-layers[i] * eps * flip[i] for i in range(n)])[:, None]
    local[:, :, 3] = 1.0
    related = np.eye(n, dtype=bool)
    for i, p in enumerate(pat.panels):
        if p.parent is not None:
            related[i, p.parent] = related[p.parent, i] = True
    for i, j in pat.closure_panels:  # they share a (closure) crease too
        related[i, j] = related[j, i] = True
    # samples of step k: its start, interior times and its end (each start
    # repeats the previous end, so side flips across sample gaps are seen)
    per = samples_per_step + 2
    steps_n = seq.n_steps
    all_ts, mot = seq.samples(samples_per_step)  # (T,), (T, P, 4, 4)
    step_of = np.repeat(np.arange(steps_n), per)
    placed = SampledOutlines(mot, local, per, margin)  # outlines placed at the samples, as needed
    world = placed.world  # (T, P, W, 3)
    normal = mot[:, :, :3, 2]
    origin = world[:, :, 0]
    iu = _pairs(n)
    keep = ~related[iu]
    a_idx, b_idx = iu[0][keep], iu[1][keep]
    moving = seq.moving_table  # (steps, P)
    active_step = moving[:, a_idx] | moving[:, b_idx]  # (steps, Q)
    active = active_step[step_of]  # (T, Q)
    # the pairs' bounding boxes meet (only where the pair is active: nothing else is looked at)
    step_near = placed.steps_near(active_step, a_idx, b_idx, margin)
    box = placed.boxes_meet(active_step, a_idx, b_idx, margin, near=step_near)
    same_step = (step_of[:-1] == step_of[1:])[:, None]
    near = box.copy()  # plane sides are needed one sample either side of a box hit
    near[1:] |= box[:-1] & same_step
    near[:-1] |= box[1:] & same_step
    if corners:  # and both samples where the boxes swept between them meet (a corner may pass between samples)
        swept = placed.boxes_meet(active_step, a_idx, b_idx, margin, span=1, near=step_near)
        near[1:] |= swept
        near[:-1] |= swept
    tt, qq = np.nonzero(near & active)
    placed.ensure(np.concatenate((tt, tt)), np.concatenate((a_idx[qq], b_idx[qq])))
    shape = box.shape
    amax = np.zeros(shape)
    amin = np.zeros(shape)
    bmax = np.zeros(shape)
    bmin = np.zeros(shape)
    da_g = np.einsum("mwc,mc->mw", world[tt, a_idx[qq]] - origin[tt, b_idx[qq]][:, None], normal[tt, b_idx[qq]])
    db_g = np.einsum("mwc,mc->mw", world[tt, b_idx[qq]] - origin[tt, a_idx[qq]][:, None], normal[tt, a_idx[qq]])
    amax[tt, qq], amin[tt, qq] = da_g.max(axis=1), da_g.min(axis=1)
    bmax[tt, qq], bmin[tt, qq] = db_g.max(axis=1), db_g.min(axis=1)
    row_key = tt * len(a_idx) + qq  # ascending (np.nonzero goes row after row): where each (t, q) is
    straddle = (amax > margin) & (amin < -margin) & (bmax > margin) & (bmin < -margin) & box & active
    # between two samples of a step, one panel went wholly from one side of the
    # other's plane to the other side while the other left its side too: they
    # passed through each other, if they overlap seen along the normal (a
    # swinging panel whose *plane* sweeps past a panel does not count)
    side_a = np.where(amin > margin, 1, np.where(amax < -margin, -1, 0))
    side_b = np.where(bmin > margin, 1, np.where(bmax < -margin, -1, 0))
    flip_a = side_a[:-1] * side_a[1:] < 0
    flip_b = side_b[:-1] * side_b[1:] < 0
    left_a = (side_a[:-1] != 0) & (side_a[1:] != side_a[:-1])
    left_b = (side_b[:-1] != 0) & (side_b[1:] != side_b[:-1])
    flips = ((flip_a & left_b) | (flip_b & left_a)) & same_step & active[1:]
    # between two samples of a step, a corner of one went through the other's
    # plane inside the other (kind 3)
    prev = np.full(len(tt), -1)
    if len(tt):
        key = tt * len(a_idx) + qq  # (t, q) -> its row j, for the previous sample's row
        order = np.argsort(key)
        pos = np.searchsorted(key[order], key - len(a_idx))
        pos = np.minimum(pos, len(key) - 1)
        hit = key[order][pos] == key - len(a_idx)
        prev[hit] = order[pos[hit]]
    ok = (prev >= 0) & (tt > 0)
    ok[ok] &= same_step[tt[ok] - 1, 0]
    jj = np.nonzero(ok)[0]
    pj = prev[jj]
    corner_rows = jj[_corners_through(world, da_g, tt, jj, pj, a_idx[qq[jj]], b_idx[qq[jj]], normal, margin)
                     | _corners_through(world, db_g, tt, jj, pj, b_idx[qq[jj]], a_idx[qq[jj]], normal, margin)] \
        if corners else jj[:0]
    events = sorted([(int(t), 0, int(q)) for t, q in np.argwhere(straddle)]
                    + [(int(t) + 1, 1, int(q)) for t, q in np.argwhere(flips)]
                    + [(int(tt[j]), 3, int(qq[j])) for j in corner_rows])
    designed = _Designed(pat, outlines, local[:, 0, 2], mot, step_of, margin, eps, layers, seq, all_ts)
    queue = [(t, kind, q) for t, kind, q in events]
    heapq.heapify(queue)
    scanned: set[int] = set()
    while queue:
        t, kind, q = heapq.heappop(queue)
        a, b = a_idx[q], b_idx[q]
        k = int(step_of[t])
        if kind == 2:  # a designed pair whose parts outside their zones cross
            found = True
        elif not all_contacts and q in scanned:
            continue  # a designed pair already scanned: its crossings are contacts
        else:
            na, nb = len(outlines[a]), len(outlines[b])
            sliver = 8 * eps * max(1, abs(layers[a]), abs(layers[b]))
            if kind == 0:
                j = int(np.searchsorted(row_key, t * len(a_idx) + q))
                found = _overlap_on_cut_line(world[t, a, :na], world[t, b, :nb], da_g[j, :na], db_g[j, :nb],
                                             normal[t, a], normal[t, b], sliver)
            elif kind == 1:
                found = any(_overlap_seen_along(world[u, a, :na], world[u, b, :nb], normal[u, b]) for u in (t - 1, t))
            else:  # a corner crossed between samples: where exactly, on finer samples
                found = designed.corner_refined(outlines[a], a, outlines[b], b, all_ts[t - 1], all_ts[t])
            if found:
                names = designed.zones_of(a, b)
                if names is not None:  # a designed contact, unless the rest of either crosses the other
                    if q not in scanned:
                        scanned.add(q)
                        hit = designed.scan(a, b, near[:, q] & active[:, q])
                        if hit is not None:
                            heapq.heappush(queue, (max(hit, t), 2, q))
                    contact = Contact(k, (int(a), int(b)), names)
                    if contact not in contacts:
                        contacts.append(contact)
                    continue
        if found:
            first, second = (a, b) if moving[k, a] else (b, a)
            return (Collision(k, float(all_ts[t]), (pat.panels[first].name, pat.panels[second].name),
                              seq.steps[k].label, "corner" if kind == 3 else ""), tuple(contacts))
    return None, tuple(contacts)


@lru_cache(maxsize=64)
def _pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``np.triu_indices(n, 1)``, read-only (kept: patterns have a handful of sizes)."""
    iu = np.triu_indices(n, 1)
    for a in iu:
        a.setflags(write=False)
    return iu


class _Designed:
    """The zones of a pattern that allow designed contacts, and the collision
    check of a pair with its zones cut away."""

    def __init__(self, pat, outlines: list[np.ndarray], z_offsets: np.ndarray, mot: np.ndarray, step_of: np.ndarray,
                 margin: float, eps: float, layers, seq=None, times=None) -> None:
        self.pat = pat
        self.seq = seq
        self.times = times
        self.outlines = outlines
        self.z = z_offsets
        self.mot = mot
        self.step_of = step_of
        self.margin = margin
        self.eps = eps
        self.layers = layers
        self._zones = None
        self._accept: dict[tuple[int, int], list] = {}
        self._fine: dict[tuple[float, float], np.ndarray] = {}

    @property
    def zones(self):
        if self._zones is None:
            from cartonist.layout.zones import pattern_zones

            self._zones = pattern_zones(self.pat)
        return self._zones

    def _accepting(self, a: int, b: int):
        key = (a, b)
        if key not in self._accept:
            from cartonist.layout.zones import panel_keys

            keys = panel_keys(self.pat, b)
            tol = self.pat.tol
            self._accept[key] = [z for z in self.zones[a] if keys & set(z.zone.contact)
                                 and z.extent(self.outlines[a]) <= z.zone.reach + tol]
        return self._accept[key]

    def zones_of(self, a: int, b: int) -> tuple[str, str] | None:
        """The names of the zones of ``a`` and ``b`` that accept each other, or None."""
        za, zb = self._accepting(a, b), self._accepting(b, a)
        if not za or not zb:
            return None
        return (za[0].zone.name, zb[0].zone.name)

    def core(self, a: int, b: int) -> list[np.ndarray]:
        """Panel ``a``'s (inset, flat) outline less its zones accepting ``b``."""
        parts = [self.outlines[a]]
        for z in self._accepting(a, b):
            parts = [r for poly in parts for r in z.outside(poly)]
        return parts

    def _refined_motions(self, t0: float, t1: float) -> np.ndarray:
        """Every panel's motions (REFINE + 1, P, 4, 4) at the fine samples
        between fold times ``t0`` and ``t1`` (cached: several pairs may need them)."""
        key = (float(t0), float(t1))
        if key not in self._fine:
            self._fine[key] = self.seq.motions_at(np.linspace(t0, t1, self.REFINE + 1))
        return self._fine[key]

    def _world(self, poly: np.ndarray, i: int, ts: np.ndarray) -> np.ndarray:
        return placed_outline(self.mot[ts, i, :3, :], poly, self.z[i])

    def scan(self, a: int, b: int, active: np.ndarray) -> int | None:
        """The first sample at which ``a`` less its zones crosses ``b``, or ``a``
        crosses ``b`` less its zones, over the samples where the pair is active."""
        ts = np.nonzero(active)[0]
        if not len(ts):
            return None
        sliver = 8 * self.eps * max(1, abs(self.layers[a]), abs(self.layers[b]))
        first = None
        bodies = [(ca, self.outlines[b]) for ca in self.core(a, b)] + [(self.outlines[a], cb) for cb in self.core(b, a)]
        for pa, pb in bodies:
            hit = self._scan_pair(pa, a, pb, b, ts, sliver)
            if hit is not None and (first is None or hit < first):
                first = hit
        return first

    def _scan_pair(self, pa, a, pb, b, ts, sliver) -> int | None:
        wa, wb = self._world(pa, a, ts), self._world(pb, b, ts)
        na, nb = self.mot[ts, a, :3, 2], self.mot[ts, b, :3, 2]
        da = np.einsum("tnc,tc->tn", wa - wb[:, :1], nb)
        db = np.einsum("tnc,tc->tn", wb - wa[:, :1], na)
        m = self.margin
        side_a = np.where(da.min(axis=1) > m, 1, np.where(da.max(axis=1) < -m, -1, 0))
        side_b = np.where(db.min(axis=1) > m, 1, np.where(db.max(axis=1) < -m, -1, 0))
        # consecutive samples of one step
        pair = np.zeros(len(ts), bool)
        pair[1:] = (np.diff(ts) == 1) & (self.step_of[ts[1:]] == self.step_of[ts[:-1]])

        def went(d):
            out = np.zeros(len(ts), bool)
            out[1:] = (((d[:-1] > m) & (d[1:] < -m)) | ((d[:-1] < -m) & (d[1:] > m))).any(axis=1)
            return out

        flip_a = np.zeros(len(ts), bool)
        flip_b = np.zeros(len(ts), bool)
        flip_a[1:] = (side_a[:-1] * side_a[1:] < 0) & (side_b[:-1] != 0) & (side_b[1:] != side_b[:-1])
        flip_b[1:] = (side_b[:-1] * side_b[1:] < 0) & (side_a[:-1] != 0) & (side_a[1:] != side_a[:-1])
        straddle = (side_a == 0) & (side_b == 0)
        corner_a, corner_b = went(da) & pair, went(db) & pair
        for c, (wp, dp, wq, nq) in ((corner_a, (wa, da, wb, nb)), (corner_b, (wb, db, wa, na))):
            xs = np.nonzero(c)[0]
            if len(xs):  # the chords' crossings inside the other: a quick test, refined below
                c[xs] = _chords_inside(wp[xs - 1], wp[xs], dp[xs - 1], dp[xs], wq[xs], nq[xs], m)
        for x in np.nonzero(straddle | ((flip_a | flip_b | corner_a | corner_b) & pair))[0]:
            t = int(ts[x])
            if straddle[x] and _overlap_on_cut_line(wa[x], wb[x], da[x], db[x], na[x], nb[x], sliver):
                return t
            if not pair[x]:
                continue
            if (flip_a[x] or flip_b[x]) and any(_overlap_seen_along(wa[u], wb[u], nb[u]) for u in (x - 1, x)):
                return t
            if (corner_a[x] or corner_b[x]) and self.times is not None \
                    and self.corner_refined(pa, a, pb, b, self.times[t - 1], self.times[t]):
                return t
        return None

    #: sub-samples a step between two samples is cut into to find where a corner crossed
    REFINE = 16

    def corner_refined(self, pa: np.ndarray, a: int, pb: np.ndarray, b: int, t0: float, t1: float) -> bool:
        """Did a corner of (flat, inset) outline ``pa`` of panel ``a`` cross the
        plane of ``pb`` of panel ``b`` inside it, or the other way round, between
        fold times ``t0`` and ``t1``? Sampled finely enough that the chord of a
        corner's arc between sub-samples stands for the arc (a crossing found on
        the samples' chords alone may be a chord's error)."""
        fine = self._refined_motions(t0, t1)
        ma, mb = fine[:, a, :3, :], fine[:, b, :3, :]
        wa, wb = placed_outline(ma, pa, self.z[a]), placed_outline(mb, pb, self.z[b])
        na, nb = ma[:, :, 2], mb[:, :, 2]
        da = np.einsum("tnc,tc->tn", wa - wb[:, :1], nb)
        db = np.einsum("tnc,tc->tn", wb - wa[:, :1], na)
        m = self.margin
        return bool(_chords_inside(wa[:-1], wa[1:], da[:-1], da[1:], wb[1:], nb[1:], m).any()
                    or _chords_inside(wb[:-1], wb[1:], db[:-1], db[1:], wa[1:], na[1:], m).any())


def _corners_through(world, d, tt, jj, pj, p_idx, q_idx, normal, margin) -> np.ndarray:
    """For rows ``jj`` (with previous rows ``pj``) of the near pairs: did a
    corner of panel ``p_idx`` cross the plane of panel ``q_idx`` inside it
    between the two samples? (``d`` holds each row's corner distances of P to
    Q's plane.)"""
    if not len(jj):
        return np.zeros(0, bool)
    d0, d1 = d[pj], d[jj]
    went = ((d0 > margin) & (d1 < -margin)) | ((d0 < -margin) & (d1 > margin))
    rows = np.nonzero(went.any(axis=1))[0]
    out = np.zeros(len(jj), bool)
    if len(rows):
        t1 = tt[jj[rows]]
        out[rows] = _chords_inside(world[t1 - 1, p_idx[rows]], world[t1, p_idx[rows]], d0[rows], d1[rows],
                                   world[t1, q_idx[rows]], normal[t1, q_idx[rows]], margin)
    return out


def _chords_inside(p0, p1, d0, d1, q, n, margin) -> np.ndarray:
    """Per row: did a corner of P, from ``p0`` to ``p1`` (R, W, 3), with
    distances ``d0``, ``d1`` to Q's plane, cross it inside polygon Q (R, Wq, 3,
    normal ``n``)? The crossing point is interpolated along the corner's chord.

    Only the corners that crossed the plane are tested (each on its own, so
    which others crossed changes nothing)."""
    went = ((d0 > margin) & (d1 < -margin)) | ((d0 < -margin) & (d1 > margin))
    out = np.zeros(len(went), bool)
    rr, pp = np.nonzero(went)  # the corners that went through the plane
    if not len(rr):
        return out
    first = np.ones(len(rr), bool)  # rr comes sorted: its rows, and each corner's
    first[1:] = rr[1:] != rr[:-1]
    rows, inv = rr[first], np.cumsum(first) - 1
    c0, c1 = d0[rr, pp], d1[rr, pp]
    w = (c0 / (c0 - c1))[:, None]
    a, b = p0[rr, pp], p1[rr, pp]
    cross = a + (b - a) * w
    qs, ns = q[rows], n[rows]
    e1 = qs[:, 1] - qs[:, 0]
    e1 = e1 - (e1 * ns).sum(axis=1)[:, None] * ns
    norm = np.linalg.norm(e1, axis=1)
    e1 = e1 / np.where(norm > 0, norm, 1.0)[:, None]
    e2 = np.empty_like(e1)  # n x e1, as np.cross computes it
    e2[:, 0] = ns[:, 1] * e1[:, 2] - ns[:, 2] * e1[:, 1]
    e2[:, 1] = ns[:, 2] * e1[:, 0] - ns[:, 0] * e1[:, 2]
    e2[:, 2] = ns[:, 0] * e1[:, 1] - ns[:, 1] * e1[:, 0]
    rel_q = qs - qs[:, :1]
    qx, qy = (rel_q * e1[:, None]).sum(axis=2), (rel_q * e2[:, None]).sum(axis=2)  # (rows, Wq)
    qx1 = np.concatenate([qx[:, 1:], qx[:, :1]], axis=1)  # each edge's end
    qy1 = np.concatenate([qy[:, 1:], qy[:, :1]], axis=1)
    rel_p = cross - qs[inv, 0]
    px, py = (rel_p * e1[inv]).sum(axis=1), (rel_p * e2[inv]).sum(axis=1)  # per corner
    y = py[:, None]
    qx, qy, qx1, qy1 = qx[inv], qy[inv], qx1[inv], qy1[inv]
    cond = (qy > y) != (qy1 > y)  # (corners, Wq)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = qx + (y - qy) * (qx1 - qx) / (qy1 - qy)
    inside = (cond & (px[:, None] < xc)).sum(axis=1) % 2 == 1
    out[rr[inside]] = True
    return out


def inset_all(outlines: list[np.ndarray], d: float) -> list[np.ndarray]:
    """:func:`inset` of every polygon of ``outlines``, all at once (the same to the bit)."""
    sizes = [len(o) for o in outlines]
    pts = np.vstack(outlines)
    start = np.repeat(np.cumsum([0] + sizes[:-1]), sizes)
    k = np.arange(len(pts)) - start
    size = np.repeat(sizes, sizes)
    e = pts[start + (k + 1) % size] - pts
    e /= np.sqrt((e * e).sum(axis=1))[:, None]
    n_in = np.empty_like(e)  # left normals: inward for CCW
    n_in[:, 0], n_in[:, 1] = -e[:, 1], e[:, 0]
    n_prev = n_in[start + (k - 1) % size]
    denom = 1.0 + (n_in * n_prev).sum(axis=1)
    denom = np.maximum(denom, 0.2)  # limit the miter at sharp corners
    out = pts + d * (n_in + n_prev) / denom[:, None]
    ends = np.cumsum(sizes).tolist()
    return [out[e - s:e] for s, e in zip(sizes, ends)]  # as np.split cuts it


def inset(pts: np.ndarray, d: float) -> np.ndarray:
    """The counter-clockwise polygon ``pts`` with every edge moved inward by ``d``."""
    e = np.empty_like(pts)
    e[:-1] = pts[1:] - pts[:-1]
    e[-1] = pts[0] - pts[-1]
    e /= np.sqrt((e * e).sum(axis=1))[:, None]
    n_in = np.empty_like(e)  # left normals: inward for CCW
    n_in[:, 0], n_in[:, 1] = -e[:, 1], e[:, 0]
    n_prev = np.empty_like(n_in)
    n_prev[1:], n_prev[0] = n_in[:-1], n_in[-1]
    denom = 1.0 + (n_in * n_prev).sum(axis=1)
    denom = np.maximum(denom, 0.2)  # limit the miter at sharp corners
    return pts + d * (n_in + n_prev) / denom[:, None]


def _intervals(pts: np.ndarray, dist: np.ndarray, u: np.ndarray) -> list[tuple[float, float]]:
    """Where the closed polygon ``pts`` crosses a plane (signed distances
    ``dist``), as intervals of the parameter ``x . u`` along the cut line."""
    nxt = np.roll(np.arange(len(pts)), -1)
    d0, d1 = dist, dist[nxt]
    cross = (d0 > 0) != (d1 > 0)
    if not cross.any():
        return []
    i = np.nonzero(cross)[0]
    w = d0[i] / (d0[i] - d1[i])
    p = pts[i] + (pts[nxt[i]] - pts[i]) * w[:, None]
    s = np.sort(p @ u)
    return [(s[j], s[j + 1]) for j in range(0, len(s) - 1, 2)]


def _overlap_seen_along(pa: np.ndarray, pb: np.ndarray, n: np.ndarray) -> bool:
    """Do polygons A and B overlap when projected along ``n`` (B's normal)?"""
    e1 = pb[1] - pb[0]
    e1 = e1 - (e1 @ n) * n
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    a2 = np.column_stack([(pa - pb[0]) @ e1, (pa - pb[0]) @ e2])
    b2 = np.column_stack([(pb - pb[0]) @ e1, (pb - pb[0]) @ e2])
    return polygons_overlap(a2, b2)


def polygons_overlap(p: np.ndarray, q: np.ndarray) -> bool:
    """True when two simple 2D polygons share interior points."""
    if (p.max(axis=0) < q.min(axis=0)).any() or (q.max(axis=0) < p.min(axis=0)).any():
        return False
    if _inside(p, q).any() or _inside(q, p).any():
        return True
    a0, a1 = p, np.roll(p, -1, axis=0)
    b0, b1 = q, np.roll(q, -1, axis=0)
    da = a1 - a0
    db = b1 - b0
    cross = da[:, None, 0] * db[None, :, 1] - da[:, None, 1] * db[None, :, 0]
    w = b0[None] - a0[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (w[..., 0] * db[None, :, 1] - w[..., 1] * db[None, :, 0]) / cross
        t = (w[..., 0] * da[:, None, 1] - w[..., 1] * da[:, None, 0]) / cross
    return bool(((s > 0) & (s < 1) & (t > 0) & (t < 1)).any())


def _inside(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd point-in-polygon test for many points."""
    x, y = pts[:, 0:1], pts[:, 1:2]
    x0, y0 = poly[:, 0][None], poly[:, 1][None]
    x1, y1 = np.roll(poly[:, 0], -1)[None], np.roll(poly[:, 1], -1)[None]
    cond = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return (cond & (x < xc)).sum(axis=1) % 2 == 1


def _overlap_on_cut_line(pa, pb, da, db, na, nb, sliver: float) -> bool:
    """Do the parts of A and B that cross each other's planes overlap?"""
    u = np.cross(na, nb)
    norm = np.linalg.norm(u)
    if norm < 1e-9:
        return False  # parallel planes never cross transversally
    u /= norm
    for a0, a1 in _intervals(pa, da, u):
        for b0, b1 in _intervals(pb, db, u):
            if min(a1, b1) - max(a0, b0) > sliver:
                return True
    return False
