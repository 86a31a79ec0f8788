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

from cartonist.layout.crossing import (
    chords_inside,
    crossed,
    flipped,
    overlap_on_cut_line,
    overlap_seen_along,
    padded,
    polygons_overlap,
    sides,
)
from cartonist.layout.offset import dot3
from cartonist.layout.sampled import SampledOutlines, placed_outline

if TYPE_CHECKING:  # pragma: no cover - types only
    from cartonist.layout.folding import FoldSequence

__all__ = ["Collision", "Contact", "collision_scan", "find_collision", "inset", "polygons_overlap"]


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
    flat, starts, sizes = _inset_flat([pat.panel_outline(i, 4) for i in range(n)], eps / 2)
    outlines = _split(flat, starts, sizes)
    # each panel's height: outward on the face is the panel's own +z, unless it was folded back over
    outward = {f: pat.solid.normal(f).tolist() for f in {p.face for p in pat.panels}}  # (as plain floats, once)
    flip = [1.0 if dot3(pat.motions[i][:3, 2].tolist(), outward[p.face]) >= 0 else -1.0 for i, p in enumerate(pat.panels)]
    z = np.array([-layers[i] * eps * flip[i] for i in range(n)])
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
    placed = SampledOutlines(mot, flat, starts, sizes, z, per, margin)  # outlines placed at the samples, as needed
    normal = mot[:, :, :3, 2]
    iu = _pairs(n)
    keep = ~related[iu]
    a_idx, b_idx = iu[0][keep], iu[1][keep]
    moving = seq.moving_table  # (steps, P)
    active_step = moving[:, a_idx] | moving[:, b_idx]  # (steps, Q)
    # the pairs' bounding boxes meet (only where the pair is active: nothing else is looked at),
    # (S, per) and (S, per - 1): per near step and pair, its samples
    ks, qs, meet = placed.boxes_meet(active_step, a_idx, b_idx, margin, spans=(0, 1) if corners else (0,))
    box = meet[0]
    near = box.copy()  # plane sides are needed one sample either side of a box hit
    near[:, 1:] |= box[:, :-1]
    near[:, :-1] |= box[:, 1:]
    if corners:  # and both samples where the boxes swept between them meet (a corner may pass between samples)
        near[:, 1:] |= meet[1]
        near[:, :-1] |= meet[1]
    # the rows: each sample and pair near, in order of sample and pair
    si, sj = np.nonzero(near)
    if not len(si):  # no pair ever near another: nothing crosses
        return None, ()
    key = (ks[si] * per + sj) * len(a_idx) + qs[si]
    order = np.argsort(key)
    row_key, box_hit = key[order], box[si[order], sj[order]]
    tt, qq = np.divmod(row_key, len(a_idx))
    # (their outlines are placed: every sample of a near step and pair was, for its boxes)
    # per row (t, q) of the near pairs: each panel's extreme distances to the other's plane
    wa_g, wb_g = placed.world(tt, a_idx[qq]), placed.world(tt, b_idx[qq])  # (M, W, 3)
    da_g = np.einsum("mwc,mc->mw", wa_g - wb_g[:, :1], normal[tt, b_idx[qq]])
    db_g = np.einsum("mwc,mc->mw", wb_g - wa_g[:, :1], normal[tt, a_idx[qq]])
    amax, amin = da_g.max(axis=1), da_g.min(axis=1)
    bmax, bmin = db_g.max(axis=1), db_g.min(axis=1)
    straddle = (amax > margin) & (amin < -margin) & (bmax > margin) & (bmin < -margin) & box_hit
    side_a, side_b = sides(amin, amax, margin), sides(bmin, bmax, margin)
    # each row's row at the sample before, in the same step (or none)
    prev = np.full(len(tt), -1)
    pos = np.searchsorted(row_key, row_key - len(a_idx))
    pos = np.minimum(pos, len(row_key) - 1)
    hit = row_key[pos] == row_key - len(a_idx)
    prev[hit] = pos[hit]
    ok = prev >= 0
    ok[ok] &= step_of[tt[ok] - 1] == step_of[tt[ok]]
    jj = np.nonzero(ok)[0]
    pj = prev[jj]
    # between two samples of a step, one panel went wholly from one side of the
    # other's plane to the other side while the other left its side too: they
    # passed through each other, if they overlap seen along the normal (a
    # swinging panel whose *plane* sweeps past a panel does not count)
    flips = jj[flipped(side_a[pj], side_a[jj], side_b[pj], side_b[jj])]
    # between two samples of a step, a corner of one went through the other's
    # plane inside the other (kind 3)
    corner_rows = jj[_corners_through(placed, da_g, db_g, tt, jj, pj, a_idx[qq[jj]], b_idx[qq[jj]], normal, margin)] \
        if corners else jj[:0]
    queue = [(t, kind, q) for kind, rows in ((0, np.nonzero(straddle)[0]), (1, flips), (3, corner_rows))
             for t, q in zip(tt[rows].tolist(), qq[rows].tolist())]
    heapq.heapify(queue)
    designed = _Designed(pat, outlines, z, mot, step_of, margin, eps, layers, seq, all_ts)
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
                found = overlap_on_cut_line(wa_g[j, :na], wb_g[j, :nb], da_g[j, :na], db_g[j, :nb],
                                             normal[t, a], normal[t, b], sliver)
            elif kind == 1:
                found = any(overlap_seen_along(placed.world(u, a)[:na], placed.world(u, b)[:nb], normal[u, b])
                            for u in (t - 1, t))
            else:  # a corner crossed between samples: where exactly, on finer samples
                found = designed.corner_refined(outlines[a], a, outlines[b], b, all_ts[t - 1], all_ts[t])
            if found:
                names = designed.zones_of(a, b)
                if names is not None:  # a designed contact, unless the rest of either crosses the other
                    if q not in scanned:
                        scanned.add(q)
                        hit = designed.scan(a, b, tt[qq == q])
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
        self._extents: dict[tuple[int, int], float] = {}  # the zones' widths
        self._cores: dict[tuple, list[np.ndarray]] = {}  # the outlines less zones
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
            self._accept[key] = [z for k, z in enumerate(self.zones[a]) if keys & set(z.zone.contact)
                                 and self._extent(a, k) <= z.zone.reach + tol]
        return self._accept[key]

    def _extent(self, a: int, k: int) -> float:
        """How wide zone ``k`` of panel ``a`` is on its outline (cached: pairs share it)."""
        if (a, k) not in self._extents:
            self._extents[a, k] = self.zones[a][k].extent(self.outlines[a])
        return self._extents[a, k]

    def zones_of(self, a: int, b: int) -> tuple[str, str] | None:
        """The names of the zones of ``a`` and ``b`` that accept each other, or None."""
        za = self._accepting(a, b)
        zb = self._accepting(b, a) if za else None
        if not za or not zb:
            return None
        return (za[0].zone.name, zb[0].zone.name)

    def core(self, a: int, b: int) -> list[np.ndarray]:
        """Panel ``a``'s (inset, flat) outline less its zones accepting ``b`` (cached
        by those zones)."""
        zones = self._accepting(a, b)
        key = (a, tuple(id(z) for z in zones))
        if key not in self._cores:
            parts = [self.outlines[a]]
            for z in zones:
                parts = [r for poly in parts for r in z.outside(poly)]
            self._cores[key] = parts
        return self._cores[key]

    def _refined_motions(self, t0: float, t1: float) -> np.ndarray:
        """Every panel's motions (REFINE + 1, P, 4, 4) at the fine samples
        between fold times ``t0`` and ``t1`` (cached: several pairs may need them)."""
        key = (float(t0), float(t1))
        if key not in self._fine:
            self._fine[key] = self.seq.motions_at(np.linspace(t0, t1, self.REFINE + 1))
        return self._fine[key]

    def scan(self, a: int, b: int, ts: np.ndarray) -> int | None:
        """The first sample at which ``a`` less its zones crosses ``b``, or ``a``
        crosses ``b`` less its zones, over samples ``ts`` (ascending: where the pair is near).

        Every such pair of outlines (a *body*) is looked at at once: each
        outline padded to one width with repeats of its last point."""
        bodies = [(ca, self.outlines[b]) for ca in self.core(a, b)] + [(self.outlines[a], cb) for cb in self.core(b, a)]
        if not len(ts) or not bodies:
            return None
        m = self.margin
        sizes = [(len(pa), len(pb)) for pa, pb in bodies]
        width = max(max(s) for s in sizes)
        count = len(bodies)
        ma, mb = self.mot[ts, a, :3, :], self.mot[ts, b, :3, :]
        na, nb = ma[:, :, 2].copy(), mb[:, :, 2].copy()  # (T, 3)
        # (2B, T, width, 3): the bodies' outlines of a, then of b, placed at the samples;
        # each side's points, its distances to the other's plane, the normal of that plane
        shape = (len(ts), count, width, 3)
        w = np.concatenate((
            placed_outline(ma, np.concatenate([padded(pa, width) for pa, _ in bodies]), self.z[a]).reshape(shape),
            placed_outline(mb, np.concatenate([padded(pb, width) for _, pb in bodies]), self.z[b]).reshape(shape)),
            axis=1).transpose(1, 0, 2, 3)
        other = np.concatenate((np.arange(count, 2 * count), np.arange(count)))  # the other side of each
        n = np.concatenate((np.broadcast_to(nb, (count,) + nb.shape), np.broadcast_to(na, (count,) + na.shape)))
        d = _distances(w, w[other, :, :1], n)  # (2B, T, width)
        side = sides(d.min(axis=2), d.max(axis=2), m)  # (2B, T)
        # consecutive samples of one step
        pair = np.zeros(len(ts), bool)
        pair[1:] = (np.diff(ts) == 1) & (self.step_of[ts[1:]] == self.step_of[ts[:-1]])
        # one went through the other's plane while the other left its side
        flip = np.zeros((count, len(ts)), bool)
        flip[:, 1:] = flipped(side[:count, :-1], side[:count, 1:], side[count:, :-1], side[count:, 1:])
        straddle = (side[:count] == 0) & (side[count:] == 0)
        # a corner of either crossed the other's plane inside it (the quick test of the chords)
        kk, xs = np.nonzero(_went(d, m) & pair)
        corner = np.zeros((2 * count, len(ts)), bool)
        if len(kk):
            inside = chords_inside(w[kk, xs - 1], w[kk, xs], d[kk, xs - 1], d[kk, xs], w[other[kk], xs], n[kk, xs], m)
            corner[kk[inside], xs[inside]] = True
        corner = corner[:count] | corner[count:]
        wa, wb, da, db = w[:count], w[count:], d[:count], d[count:]
        look = straddle | ((flip | corner) & pair)
        sliver = 8 * self.eps * max(1, abs(self.layers[a]), abs(self.layers[b]))
        for x in np.nonzero(look.any(axis=0))[0]:  # the first sample where a body crosses
            t = int(ts[x])
            for k in np.nonzero(look[:, x])[0]:
                (pa, pb), (sa, sb) = bodies[k], sizes[k]
                if straddle[k, x] and overlap_on_cut_line(wa[k, x, :sa], wb[k, x, :sb], da[k, x, :sa], db[k, x, :sb],
                                                          na[x], nb[x], sliver):
                    return t
                if not pair[x]:
                    continue
                if flip[k, x] and any(overlap_seen_along(wa[k, u, :sa], wb[k, u, :sb], nb[u]) for u in (x - 1, x)):
                    return t
                if corner[k, x] and self.times is not None \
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
        # both ways at once, each outline padded to one width
        width = max(len(pa), len(pb))
        wa, wb = padded(wa.transpose(1, 0, 2), width).transpose(1, 0, 2), padded(wb.transpose(1, 0, 2), width).transpose(1, 0, 2)
        da, db = padded(da.T, width).T, padded(db.T, width).T
        return bool(chords_inside(np.concatenate((wa[:-1], wb[:-1])), np.concatenate((wa[1:], wb[1:])),
                                  np.concatenate((da[:-1], db[:-1])), np.concatenate((da[1:], db[1:])),
                                  np.concatenate((wb[1:], wa[1:])), np.concatenate((nb[1:], na[1:])), self.margin).any())


def _distances(w: np.ndarray, origin: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Signed distances of points ``w`` (B, T, W, 3) to the planes through
    ``origin`` (B, T, 1, 3) of normals ``n`` (B, T, 3), summed as
    ``einsum("tnc,tc->tn")`` sums them for one body (contiguous operands)."""
    p = (w - origin) * n[:, :, None, :]
    return (p[..., 0] + p[..., 2]) + p[..., 1]


def _went(d: np.ndarray, m: float) -> np.ndarray:
    """Per body and sample (``d``: B, T, W): did a corner cross the plane (by more
    than ``m`` either side) since the sample before?"""
    out = np.zeros(d.shape[:2], bool)
    out[:, 1:] = crossed(d[:, :-1], d[:, 1:], m).any(axis=2)
    return out


def _corners_through(placed, da, db, tt, jj, pj, a, b, normal, margin) -> np.ndarray:
    """For rows ``jj`` (with previous rows ``pj``) of the near pairs: did a
    corner of panel ``a`` cross the plane of panel ``b`` inside it between the
    two samples, or one of ``b`` the plane of ``a``? (``da`` holds each row's
    corner distances of A to B's plane, ``db`` of B to A's.) Both ways are
    tested in one call."""
    out = np.zeros(len(jj), bool)
    if not len(jj):
        return out
    d = np.stack((da, db))  # (2, M, W): each way
    d0, d1 = d[:, pj], d[:, jj]
    way, r = np.nonzero(crossed(d0, d1, margin).any(axis=2))
    if len(r):
        p, q = np.where(way == 0, a[r], b[r]), np.where(way == 0, b[r], a[r])  # the corners' panel, the plane's
        t1 = tt[jj[r]]
        out[r[chords_inside(placed.world(t1 - 1, p), placed.world(t1, p), d0[way, r], d1[way, r],
                            placed.world(t1, q), normal[t1, q], margin)]] = True
    return out


def _split(flat: np.ndarray, starts: np.ndarray, sizes: np.ndarray) -> list[np.ndarray]:
    """The polygons of :func:`_inset_flat`, each a view of ``flat`` (as ``np.split`` cuts it)."""
    return [flat[s:s + k] for s, k in zip(starts.tolist(), sizes.tolist())]


def _inset_flat(outlines: list[np.ndarray], d: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`inset` of every polygon of ``outlines``, all at once (the same to
    the bit), one after another in one array, and where each starts and how
    many points it has."""
    sizes = np.array([len(o) for o in outlines])
    pts = np.concatenate(outlines)
    ends = np.cumsum(sizes)
    starts = ends - sizes
    nxt = np.arange(1, len(pts) + 1)  # each point's next and previous on its own polygon
    nxt[ends - 1] = starts
    prv = np.arange(-1, len(pts) - 1)
    prv[starts] = ends - 1
    e = pts[nxt] - pts
    e /= np.sqrt(e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1])[:, None]  # (sums of two terms: as .sum(axis=1))
    n_in = np.empty_like(e)  # left normals: inward for CCW
    n_in[:, 0], n_in[:, 1] = -e[:, 1], e[:, 0]
    n_prev = n_in[prv]
    denom = 1.0 + (n_in[:, 0] * n_prev[:, 0] + n_in[:, 1] * n_prev[:, 1])
    denom = np.maximum(denom, 0.2)  # limit the miter at sharp corners
    return pts + d * (n_in + n_prev) / denom[:, None], starts, sizes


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
