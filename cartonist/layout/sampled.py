"""Panel outlines placed at the samples of a folding sequence, as the collision check needs them.

The collision check (:mod:`.collide`) looks at every pair of panels at every
sample of the folding, but only the few pairs whose bounding boxes meet need
their points: :class:`SampledOutlines` places a panel's outline at a sample
only when asked, and :meth:`SampledOutlines.boxes_meet` first bounds each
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


def _place(m: np.ndarray, x, y, z) -> list[np.ndarray]:
    """The three coordinates of points ``(x, y, z, 1)`` under motions ``m`` (..., 3, 4, 1)."""
    return [(m[..., c, 0, :] * x + m[..., c, 2, :] * z) + (m[..., c, 1, :] * y + m[..., c, 3, :]) for c in range(3)]


def placed_outline(mot: np.ndarray, poly: np.ndarray, z: float) -> np.ndarray:
    """Flat outline ``poly`` (n, 2), at local height ``z``, placed by motions
    ``mot`` (T, 3, 4): (T, n, 3), as ``einsum("tij,nj->tni")`` of its
    homogeneous points places it (to the bit)."""
    return np.stack(_place(mot[:, :, :, None], poly[:, 0], poly[:, 1], z), axis=-1)


class SampledOutlines:
    """Padded outlines ``local`` (P, W, 4: homogeneous flat points, each
    panel's at one height) under the motions ``mot`` (T, P, 4, 4) of a folding
    sequence sampled ``per`` times a step (T = steps x per), placed on demand.

    :attr:`world` (T, P, W, 3) holds the placed points of the samples and
    panels asked for by :meth:`ensure` (NaN elsewhere).
    """

    def __init__(self, mot: np.ndarray, local: np.ndarray, per: int, slack: float) -> None:
        self.mot = mot
        self.local = local
        self.per = per
        t, p, w = mot.shape[0], local.shape[0], local.shape[1]
        self.world = np.full((t, p, w, 3), np.nan)
        self.done = np.zeros((t, p), bool)
        self.lo = np.zeros((t, p, 3))  # the placed outlines' extremes, where done
        self.hi = np.zeros((t, p, 3))
        # each step's bounds of the placed flat bounding rectangles: a rectangle of
        # centre c and half sizes h goes to centre m c and half sizes |m_x| h_x + |m_y| h_y
        # (``slack``, far above any rounding, makes them bounds for certain)
        xy = local[:, :, :2]
        x0, y0 = xy[:, :, 0].min(axis=1)[None, :, None], xy[:, :, 1].min(axis=1)[None, :, None]
        x1, y1 = xy[:, :, 0].max(axis=1)[None, :, None], xy[:, :, 1].max(axis=1)[None, :, None]
        m = mot[:, :, :3, :]
        centre = m[..., 0] * ((x0 + x1) / 2) + m[..., 1] * ((y0 + y1) / 2) + m[..., 2] * local[None, :, :1, 2] + m[..., 3]
        half = np.abs(m[..., 0]) * ((x1 - x0) / 2) + np.abs(m[..., 1]) * ((y1 - y0) / 2) + slack
        steps = t // per
        self.step_lo = (centre - half).reshape(steps, per, p, 3).min(axis=1)  # (steps, P, 3)
        self.step_hi = (centre + half).reshape(steps, per, p, 3).max(axis=1)

    def ensure(self, ts: np.ndarray, ps: np.ndarray) -> None:
        """Place the outlines of panels ``ps`` at samples ``ts`` (pairwise), if not yet."""
        todo = ~self.done[ts, ps]
        if not todo.any():
            return
        key = np.unique(ts[todo] * self.done.shape[1] + ps[todo])
        t, p = np.divmod(key, self.done.shape[1])
        pts = self.local[p]
        coords = _place(self.mot[t, p, :3, :, None], pts[:, :, 0], pts[:, :, 1], pts[:, :, 2])
        self.world[t, p] = np.stack(coords, axis=-1)
        self.lo[t, p] = np.stack([c.min(axis=1) for c in coords], axis=-1)
        self.hi[t, p] = np.stack([c.max(axis=1) for c in coords], axis=-1)
        self.done[t, p] = True

    def steps_near(self, active: np.ndarray, a: np.ndarray, b: np.ndarray, margin: float) -> np.ndarray:
        """Per step and pair (``active``: steps x pairs, the pairs active in each
        step): may the two outlines' boxes meet in that step? (Where not, they lie
        apart for certain, all step long.)"""
        sl, sh = self.step_lo, self.step_hi
        return (np.minimum(sh[:, a], sh[:, b]) - np.maximum(sl[:, a], sl[:, b]) > -margin).all(axis=2) & active

    def boxes_meet(self, active: np.ndarray, a: np.ndarray, b: np.ndarray, margin: float,
                   span: int = 0, near: np.ndarray | None = None) -> np.ndarray:
        """Per sample ``t`` and pair ``q`` of panels ``a[q]``, ``b[q]`` active in
        its step (``active``: steps x pairs): do the bounding boxes of the two
        outlines, each over samples ``t .. t + span`` of one step, overlap by
        more than ``-margin`` along every axis? (T - span, Q); False where the
        pair is not active. ``near`` is :meth:`steps_near` of the same, when
        already known."""
        out = np.zeros((self.done.shape[0] - span, len(a)), bool)
        if near is None:
            near = self.steps_near(active, a, b, margin)
        ks, qs = np.nonzero(near)  # the rest lie apart for certain, all step long
        if not len(ks):
            return out
        j = np.arange(self.per - span)
        t0 = (ks[:, None] * self.per + j[None]).ravel()
        q = np.repeat(qs, len(j))
        t1, pa, pb = t0 + span, a[q], b[q]
        self.ensure(np.concatenate((t0, t1, t0, t1)), np.concatenate((pa, pa, pb, pb)))  # all at once
        lo, hi = self.lo, self.hi
        lo_a, hi_a = np.minimum(lo[t0, pa], lo[t1, pa]), np.maximum(hi[t0, pa], hi[t1, pa])
        lo_b, hi_b = np.minimum(lo[t0, pb], lo[t1, pb]), np.maximum(hi[t0, pb], hi[t1, pb])
        out[t0, q] = (np.minimum(hi_a, hi_b) - np.maximum(lo_a, lo_b) > -margin).all(axis=1)
        return out
