"""Panel outlines placed at the samples of a folding sequence, as the collision check needs them.

The collision check (:mod:`.collide`) looks at every pair of panels at every
sample of the folding, but only the few pairs whose bounding boxes meet need
their points: :class:`SampledOutlines` places a panel's outline at a sample
only where it may be needed, and :meth:`SampledOutlines.boxes_meet` first bounds each
outline, all step long, by its flat bounding rectangle placed at the step's
samples (a rigid motion takes the rectangle to one holding the placed
outline), so only the pairs those bounds cannot tell apart are placed and
compared exactly.

Every point is computed as ``einsum`` computes ``m . (x, y, z, 1)`` (the four
terms summed as ``(m0 x + m2 z) + (m1 y + m3)``), so a point placed here is the
same to the bit as one of the full ``einsum("tpij,pnj->tpni")``, however few
are placed. Pure numpy.
"""

from __future__ import annotations

import numpy as np

__all__ = ["SampledOutlines", "placed_outline"]


def _place(m: np.ndarray, x: np.ndarray, y: np.ndarray, z) -> np.ndarray:
    """Points ``(x, y, z, 1)`` (``x``, ``y``: (..., n); ``z`` one height or as ``x``)
    under motions ``m`` (..., 3, 4): their coordinates (..., 3, n)."""
    m = m[..., None]
    x, y = x[..., None, :], y[..., None, :]
    if np.ndim(z):
        z = z[..., None, :]
    return (m[..., 0, :] * x + m[..., 2, :] * z) + (m[..., 1, :] * y + m[..., 3, :])


def placed_outline(mot: np.ndarray, poly: np.ndarray, z: float) -> np.ndarray:
    """Flat outline ``poly`` (n, 2), at local height ``z``, placed by motions
    ``mot`` (T, 3, 4): (T, n, 3), as ``einsum("tij,nj->tni")`` of its
    homogeneous points places it (to the bit)."""
    return np.ascontiguousarray(_place(mot, poly[:, 0], poly[:, 1], z).transpose(0, 2, 1))


class SampledOutlines:
    """The flat outlines of the panels (``flat``: their points, one outline
    after another, ``starts`` and ``sizes`` of each; panel ``i``'s at local
    height ``z[i]``) under the motions ``mot`` (T, P, 4, 4) of a folding
    sequence sampled ``per`` times a step (T = steps x per), placed where
    :meth:`boxes_meet` needs them.

    :meth:`world` gives the placed outlines (kept one row each, in
    :attr:`points`), each padded to the longest one's size with repeats of
    its last point (repeats change no extremes).
    """

    def __init__(self, mot: np.ndarray, flat: np.ndarray, starts: np.ndarray, sizes: np.ndarray, z: np.ndarray,
                 per: int, slack: float) -> None:
        self.mot = mot
        self.per = per
        t, p, w = mot.shape[0], len(starts), int(sizes.max())
        local = np.empty((p, w, 3))  # the padded flat points and their heights
        local[:, :, :2] = flat[starts[:, None] + np.minimum(np.arange(w)[None, :], sizes[:, None] - 1)]
        local[:, :, 2] = z[:, None]
        self.local = local
        self.points = np.zeros((0, w, 3))  # the placed outlines, in the order placed
        self.slot = np.full((t, p), -1)  # where each sample's panel is among them (-1: not placed)
        self.lo = np.zeros((t, p, 3))  # the placed outlines' extremes, where placed
        self.hi = np.zeros((t, p, 3))
        # each step's bounds of the placed flat bounding rectangles: a rectangle of
        # centre c and half sizes h goes to centre m c and half sizes |m_x| h_x + |m_y| h_y
        # (``slack``, far above any rounding, makes them bounds for certain)
        (x0, y0), (x1, y1) = np.minimum.reduceat(flat, starts).T, np.maximum.reduceat(flat, starts).T
        steps = t // per
        # (4, 3, per, steps, P): long rows, and the step's samples an outer axis (quick extremes)
        m = np.ascontiguousarray(mot[:, :, :3, :].reshape(steps, per, p, 3, 4).transpose(4, 3, 1, 0, 2))
        centre = m[0] * ((x0 + x1) / 2) + m[1] * ((y0 + y1) / 2) + m[2] * z + m[3]
        half = np.abs(m[0]) * ((x1 - x0) / 2) + np.abs(m[1]) * ((y1 - y0) / 2) + slack
        self.step_lo = (centre - half).min(axis=1)  # (3, steps, P)
        self.step_hi = (centre + half).max(axis=1)

    def _place_at(self, ts: np.ndarray, ps: np.ndarray) -> None:
        """Place the outlines of panels ``ps`` at samples ``ts`` (pairwise; once,
        by :meth:`boxes_meet`)."""
        panels = self.slot.shape[1]
        want = np.zeros(self.slot.size, bool)  # the samples and panels asked for
        want[ts * panels + ps] = True
        t, p = np.divmod(np.flatnonzero(want), panels)
        pts = self.local[p]
        placed = _place(self.mot[t, p, :3, :], pts[:, :, 0], pts[:, :, 1], pts[:, :, 2])  # (M, 3, W)
        self.slot[t, p] = np.arange(len(t))
        self.points = np.ascontiguousarray(placed.transpose(0, 2, 1))
        self.lo[t, p] = placed.min(axis=2)
        self.hi[t, p] = placed.max(axis=2)

    def world(self, ts, ps) -> np.ndarray:
        """The placed outlines (..., W, 3) of panels ``ps`` at samples ``ts``
        (indices or arrays of them, pairwise; placed by :meth:`boxes_meet`)."""
        return self.points[self.slot[ts, ps]]

    def steps_near(self, active: np.ndarray, a: np.ndarray, b: np.ndarray, margin: float) -> np.ndarray:
        """Per step and pair (``active``: steps x pairs, the pairs active in each
        step): may the two outlines' boxes meet in that step? (Where not, they lie
        apart for certain, all step long.)"""
        sl, sh = self.step_lo, self.step_hi  # (3, steps, P)
        ok = np.minimum(sh[:, :, a], sh[:, :, b]) - np.maximum(sl[:, :, a], sl[:, :, b]) > -margin
        return ok[0] & ok[1] & ok[2] & active

    def boxes_meet(self, active: np.ndarray, a: np.ndarray, b: np.ndarray, margin: float,
                   spans: tuple[int, ...] = (0,)) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...]]:
        """Where the bounding boxes of the outlines of panels ``a[q]`` and ``b[q]``
        meet, pair ``q`` being active in the step (``active``: steps x pairs).

        Returns the steps and pairs (``ks``, ``qs``, S each) where they may meet at
        all (:meth:`steps_near`: elsewhere they lie apart for certain, all step
        long) and, per span ``s`` of ``spans``, (S, per - s): do the boxes of the
        two outlines, each over samples ``j .. j + s`` of step ``ks[i]``, overlap
        by more than ``-margin`` along every axis? Every sample of those steps
        and pairs is placed, for :meth:`world` (called once: it places them once)."""
        per = self.per
        ks, qs = np.nonzero(self.steps_near(active, a, b, margin))
        if not len(ks):
            return ks, qs, tuple(np.zeros((0, per - s), bool) for s in spans)
        t = (ks[:, None] * per + np.arange(per)[None]).ravel()  # every sample of those steps
        q = np.repeat(qs, per)
        pa, pb = a[q], b[q]
        self._place_at(np.concatenate((t, t)), np.concatenate((pa, pb)))  # all at once
        shape = (len(ks), per, 3)
        lo_a, hi_a = self.lo[t, pa].reshape(shape), self.hi[t, pa].reshape(shape)
        lo_b, hi_b = self.lo[t, pb].reshape(shape), self.hi[t, pb].reshape(shape)
        outs = []
        for s in spans:
            w = per - s  # the windows of s + 1 samples in a step
            la, ha, lb, hb = lo_a[:, :w], hi_a[:, :w], lo_b[:, :w], hi_b[:, :w]
            for d in range(1, s + 1):
                la, ha = np.minimum(la, lo_a[:, d:w + d]), np.maximum(ha, hi_a[:, d:w + d])
                lb, hb = np.minimum(lb, lo_b[:, d:w + d]), np.maximum(hb, hi_b[:, d:w + d])
            outs.append(_all3(np.minimum(ha, hb) - np.maximum(la, lb) > -margin))
        return ks, qs, tuple(outs)


def _all3(ok: np.ndarray) -> np.ndarray:
    """``ok.all(axis=-1)`` of a last axis of three."""
    return ok[..., 0] & ok[..., 1] & ok[..., 2]
