"""Folding: the sequence of rigid panel rotations and its states.

The order of the steps is the planner's (:mod:`.plan`, the paper's
section 3.2 refined per mechanism). Each step turns a set of panels about
their own creases; the panels hanging on them ride along. ``state_at(t)``
gives every panel's rigid motion for any ``t`` in ``[0, n_steps]``; a
fractional ``t`` is part-way through a step (fold angles interpolate
linearly). The stacking of panels on each face is :mod:`.stacking`; the
collision check while folding is :mod:`.collide`.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from cartonist.errors import CartonistError
from cartonist.layout.pattern import Pattern
from cartonist.layout.plan import FoldStep
from cartonist.model.transforms import axes_rotations, hinge_axes


@dataclass(frozen=True, eq=False)
class FoldSequence:
    """The folding sequence of a pattern.

    >>> from cartonist import synthesize
    >>> seq = folding_sequence(synthesize((120, 80, 50), seed=7))
    >>> import numpy as np
    >>> closed = seq.state_at(seq.n_steps)
    >>> bool(np.allclose(closed, np.array(seq.pattern.motions)))
    True
    """

    pattern: Pattern
    steps: tuple[FoldStep, ...]

    @property
    def n_steps(self) -> int:
        return len(self.steps)

    # -- angles ----------------------------------------------------------
    @cached_property
    def _tables(self) -> tuple[np.ndarray, np.ndarray]:
        """Per step (rows) and panel (columns): angle at step start and end
        (a board's pattern shares its zero-thickness layout's: the same steps)."""
        same = self._same_steps_as_zero()
        if same is not None:
            return same._tables
        n = len(self.pattern.panels)
        cur = np.zeros(n)
        starts, ends = [], []
        for st in self.steps:
            s = cur.copy()
            e = cur.copy()
            for r in st.rotations:
                s[r.panel] = r.start
                e[r.panel] = r.end
            starts.append(s)
            ends.append(e)
            cur = e
        return np.array(starts).reshape(-1, n), np.array(ends).reshape(-1, n)

    def fold_time(self, t=None) -> float:
        """A fold time in ``[0, n_steps]`` from ``None``/``"closed"``, ``"flat"`` or a number.

        Raises:
            ValueError: not a finite number in range, or an unknown name.
        """
        n = self.n_steps
        if t is None:
            return float(n)
        if isinstance(t, str):
            key = t.strip().lower()
            if key in ("closed", "folded", "end"):
                return float(n)
            if key in ("flat", "start"):
                return 0.0
            raise CartonistError(f"fold time must be a number in [0, {n}], 'flat' or 'closed', got {t!r}")
        if isinstance(t, bool) or not isinstance(t, numbers.Real):
            raise TypeError(f"fold time must be a number in [0, {n}], got {t!r}")
        v = float(t)
        if not math.isfinite(v) or v < 0 or v > n:
            raise CartonistError(f"fold time must lie in [0, {n}] (the design folds in {n} steps), got {t!r}")
        return v

    def angles_at(self, t) -> np.ndarray:
        """Crease angle of every panel (degrees) at times ``t`` (scalar or array)."""
        try:
            ts = np.atleast_1d(np.asarray(t, float))
        except (TypeError, ValueError):
            raise CartonistError(f"fold times must be numbers in [0, {self.n_steps}], got {t!r}") from None
        if ts.ndim != 1 or ts.size == 0:
            raise CartonistError(f"fold times must be a number or a non-empty 1-D sequence, got shape {ts.shape}")
        if np.any(~np.isfinite(ts)) or ts.min() < 0 or ts.max() > self.n_steps:
            raise CartonistError(f"t must lie in [0, {self.n_steps}]")
        starts, ends = self._tables
        n = len(self.pattern.panels)
        if self.n_steps == 0:
            return np.zeros((len(ts), n)) if np.ndim(t) else np.zeros(n)
        k = np.minimum(np.floor(ts).astype(int), self.n_steps - 1)
        frac = (ts - k)[:, None]
        out = starts[k] + (ends[k] - starts[k]) * frac
        return out if np.ndim(t) else out[0]

    # -- motions ---------------------------------------------------------
    @cached_property
    def _tree(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
        """The creased panels (indices), their hinge axes (directions and points:
        each crease at the board's mid-plane, a flat fold's at a surface) and, generation by generation
        from the root's children, the panels and their parents."""
        panels = self.pattern.panels
        hinged = [i for i, p in enumerate(panels) if p.parent is not None]
        v = self.pattern.vertices
        ends = np.array([panels[i].crease for i in hinged], int).reshape(-1, 2)
        dirs, points = hinge_axes(v[ends[:, 0]], v[ends[:, 1]],
                                   np.array(self.pattern.hinge_depths, float)[np.array(hinged, int)])
        gen: dict[int, int] = {}
        levels: dict[int, list[int]] = {}
        for i, p in enumerate(panels):  # parents first
            gen[i] = 0 if p.parent is None else gen[p.parent] + 1
            if p.parent is not None:
                levels.setdefault(gen[i], []).append(i)
        order = [(np.array(levels[g]), np.array([panels[i].parent for i in levels[g]])) for g in sorted(levels)]
        return np.array(hinged, int), dirs, points, order

    def motions_at(self, ts, frame: str = "box") -> np.ndarray:
        """Motions (K, P, 4, 4) of every panel at each time in ``ts``.

        ``frame="box"``: the root panel sits on its box face and the rest fold
        around it (``state_at(n_steps)`` is the closed carton of the audit).
        ``frame="flat"``: the same motion seen from the flat pattern's frame, so
        ``t = 0`` is the identity for every panel.

        Each panel's motion is its parent's times the rotation about its own
        crease; all creases turn at once, one generation of the panel tree
        after another.
        """
        ts = np.atleast_1d(np.asarray(ts, float))
        ang = self.angles_at(ts) if np.ndim(ts) else self.angles_at(ts)[None]
        k = len(ts)
        panels = self.pattern.panels
        out = np.empty((k, len(panels), 4, 4))
        root = self.pattern.root
        base = self.pattern.motions[root] if frame == "box" else np.eye(4)
        if frame not in ("box", "flat"):
            raise CartonistError("frame must be 'box' or 'flat'")
        out[:, root] = base
        hinged, dirs, points, order = self._tree
        if len(hinged):
            rot = np.empty_like(out)
            rot[:, hinged] = axes_rotations(dirs, points, ang[:, hinged])
            for kids, parents in order:
                out[:, kids] = out[:, parents] @ rot[:, kids]
        return out

    def samples(self, per_step: int = 6) -> tuple[np.ndarray, np.ndarray]:
        """Sample times (each step's start, ``per_step`` interior times and end)
        and the motions there, shape (T, P, 4, 4). Cached."""
        cache = self._sample_cache
        if per_step not in cache:
            ts = self._sample_times(per_step)
            cache[per_step] = (ts, self.motions_at(ts) if len(ts) else np.zeros((0, len(self.pattern.panels), 4, 4)))
        return cache[per_step]

    def _sample_times(self, per_step: int) -> np.ndarray:
        frac = np.arange(0, per_step + 2) / (per_step + 1)
        return (np.arange(self.n_steps)[:, None] + frac[None]).ravel()

    def sample_motions(self, per_step: int, index) -> np.ndarray:
        """The motions (len(index), P, 4, 4) at samples ``index`` of
        :meth:`samples`, the same to the bit, without computing the others
        when those are not cached yet."""
        index = np.asarray(index, int)
        if per_step in self._sample_cache:
            return self._sample_cache[per_step][1][index]
        return self.motions_at(self._sample_times(per_step)[index])

    @cached_property
    def _sample_cache(self) -> dict:
        return {}

    def state_at(self, t: float | str, frame: str = "box") -> np.ndarray:
        """Motions (P, 4, 4) of every panel at time ``t`` (a number in
        ``[0, n_steps]``, ``"flat"`` or ``"closed"``)."""
        return self.motions_at(np.array([self.fold_time(t)]), frame)[0]

    def moving(self, step: int) -> set[int]:
        """Panels whose pose changes during ``step`` (rotating or riding)."""
        if isinstance(step, bool) or not isinstance(step, numbers.Integral) or not 0 <= step < self.n_steps:
            raise CartonistError(f"step must be an index in [0, {self.n_steps}), got {step!r}")
        return set(np.nonzero(self.moving_table[step])[0].tolist())

    @cached_property
    def moving_table(self) -> np.ndarray:
        """Per step (rows) and panel (columns): does the panel's pose change in
        that step (see :meth:`moving`)? Read-only (a board's pattern shares its
        zero-thickness layout's: the same steps and panel tree)."""
        same = self._same_steps_as_zero()
        if same is not None:
            return same.moving_table
        panels = self.pattern.panels
        out = np.zeros((self.n_steps, len(panels)), bool)
        for k, st in enumerate(self.steps):
            turning = set(st.panels)
            row = [False] * len(panels)
            for i, p in enumerate(panels):  # parents first: a panel rides with its parent
                row[i] = i in turning or (p.parent is not None and row[p.parent])
            out[k] = row
        out.setflags(write=False)
        return out

    def _same_steps_as_zero(self) -> "FoldSequence | None":
        """The zero-thickness layout's sequence when this one folds a board's
        pattern in its very steps, with the same panel tree; else None."""
        zero = self.pattern.zero
        if zero is None:
            return None
        seq = folding_sequence(zero)
        if seq.steps is not self.steps or len(zero.panels) != len(self.pattern.panels) \
                or any(p.parent != q.parent for p, q in zip(zero.panels, self.pattern.panels)):
            return None
        return seq

    # -- stacking --------------------------------------------------------
    @cached_property
    def layers(self) -> tuple[int, ...]:
        """Stacking order of each panel on its face (see :func:`cartonist.layout.stacking.layers`)."""
        from cartonist.layout.stacking import layers

        zero = self.pattern.zero
        return folding_sequence(zero).layers if zero is not None else layers(self)

    @cached_property
    def stack_depths(self) -> tuple[int, ...]:
        """Boards each panel lies out from or in from its face (see
        :func:`cartonist.layout.stacking.stack_depths`)."""
        from cartonist.layout.stacking import stack_depths

        zero = self.pattern.zero
        return folding_sequence(zero).stack_depths if zero is not None else stack_depths(self)


def folding_sequence(pattern: Pattern) -> FoldSequence:
    """The folding sequence of ``pattern`` (deterministic; computed once per pattern).

    A cuboid design gets the default plan (synthesis rejects the rare design
    whose default plan collides). A retargeted design, whose faces may be split
    into pieces, reuses its cuboid source's choices of which flaps ride in and
    gets the first of :func:`cartonist.layout.plan.strategies` that folds
    without collisions, or the default plan when none does (the audit then
    reports it).
    """
    if not isinstance(pattern, Pattern):
        inner = getattr(pattern, "pattern", None)  # a Carton
        if not isinstance(inner, Pattern):
            raise TypeError(f"expected a cartonist Pattern or Carton, got {type(pattern).__name__}")
        pattern = inner
    zero = pattern.zero
    if zero is not None:  # a board's pattern folds in the steps of its zero-thickness layout
        return pattern.cached("folding", lambda: _sequence(pattern, folding_sequence(zero).steps))
    return pattern.cached("folding", lambda: _choose_plan(pattern))


def _choose_plan(pattern: Pattern) -> FoldSequence:
    from cartonist.layout.collide import find_collision
    from cartonist.layout.pattern import zero_pattern
    from cartonist.layout.plan import Planner, riding_flaps, strategies
    from cartonist.layout.stacking import misplaced_panels

    source = pattern.design.source
    if source is None:
        return _sequence(pattern, Planner(pattern).run())
    reuse = riding_flaps(zero_pattern(source, check=False))
    first = None
    for options in strategies():
        seq = _sequence(pattern, Planner(pattern, options, reuse).run())
        first = first or seq
        if find_collision(seq) is None and not misplaced_panels(seq):
            return seq
    assert first is not None
    return first


def _sequence(pattern: Pattern, steps) -> FoldSequence:
    seq = FoldSequence(pattern, tuple(steps))
    _check_complete(seq)
    return seq


def _check_complete(seq: FoldSequence) -> None:
    """Every crease reaches its closed angle (an internal invariant; checked once
    for a board's pattern folding in its zero-thickness layout's steps, to the
    same closed angles)."""
    same = seq._same_steps_as_zero()
    if same is not None and all(p.fold_angle == q.fold_angle for p, q in zip(same.pattern.panels, seq.pattern.panels)):
        return
    end = seq.angles_at(seq.n_steps) if seq.n_steps else np.zeros(len(seq.pattern.panels))
    want = np.array([p.fold_angle if p.parent is not None else 0.0 for p in seq.pattern.panels])
    if not (end == want).all() and not np.allclose(end, want):  # (equal angles are close)
        bad = [seq.pattern.panels[i].name for i in np.nonzero(~np.isclose(end, want))[0]]
        raise AssertionError(f"folding sequence leaves creases unfolded: {bad}")


