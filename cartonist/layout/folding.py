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
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property, lru_cache, wraps
from typing import TypeVar

import numpy as np

from cartonist.errors import CartonistError
from cartonist.layout.pattern import Pattern
from cartonist.layout.plan import FoldStep
from cartonist.model.transforms import axes_rotations, hinge_axes

_T = TypeVar("_T")


def _shared(f: Callable[[FoldSequence], _T]) -> cached_property[_T]:
    """A cached property of a sequence that a board's pattern folding in its
    zero-thickness layout's steps shares with that layout's sequence (its
    :attr:`FoldSequence._twin`: the same steps and panel tree); ``f`` computes
    it where there is none."""
    name = f.__name__

    @wraps(f)
    def get(self: FoldSequence) -> _T:
        twin = self._twin
        return f(self) if twin is None else getattr(twin, name)

    return cached_property(get)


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
    @_shared
    def _tables(self) -> tuple[np.ndarray, np.ndarray]:
        """Per step (rows) and panel (columns): angle at step start and end
        (a board's pattern shares its zero-thickness layout's: the same steps)."""
        n = len(self.pattern.panels)
        cur = [0.0] * n  # (rows of plain floats, one array each at the end)
        starts, ends = [], []
        for st in self.steps:
            s = cur[:]
            e = cur[:]
            for r in st.rotations:
                s[r.panel] = r.start
                e[r.panel] = r.end
            starts.append(s)
            ends.append(e)
            cur = e
        return np.array(starts, float).reshape(-1, n), np.array(ends, float).reshape(-1, n)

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
        if self.n_steps == 0:
            n = len(self.pattern.panels)
            return np.zeros((len(ts), n)) if np.ndim(t) else np.zeros(n)
        out = self._angles(ts)
        return out if np.ndim(t) else out[0]

    def _angles(self, ts: np.ndarray, k: np.ndarray | None = None) -> np.ndarray:
        """:meth:`angles_at` of times ``ts`` (1-D, in range, at least one step), unchecked
        (``k``: each time's step, as computed here, when known)."""
        starts, ends = self._tables
        if k is None:
            k = np.minimum(np.floor(ts).astype(int), self.n_steps - 1)
        frac = (ts - k)[:, None]
        return starts[k] + (ends[k] - starts[k]) * frac

    # -- motions ---------------------------------------------------------
    @_shared
    def _panel_tree(self) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]], np.ndarray, np.ndarray,
                                   np.ndarray]:
        """The creased panels (indices); generation by generation from the
        root's children, the panels and their parents; and per panel its
        generation (the root's 0), its parent (the root: itself) and its place
        among the creased panels (the root: 0). A board's pattern folding in
        its zero-thickness layout's steps shares that layout's (the same tree)."""
        panels = self.pattern.panels
        n = len(panels)
        hinged = np.array([i for i, p in enumerate(panels) if p.parent is not None], int)
        gen, parent, axis = np.zeros(n, int), np.arange(n), np.zeros(n, int)
        levels: dict[int, list[int]] = {}
        for i, p in enumerate(panels):  # parents first
            if p.parent is not None:
                gen[i], parent[i] = gen[p.parent] + 1, p.parent
                levels.setdefault(int(gen[i]), []).append(i)
        order = [(np.array(levels[g]), parent[levels[g]]) for g in sorted(levels)]
        axis[hinged] = np.arange(len(hinged))
        return hinged, order, gen, parent, axis

    @cached_property
    def _tree(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
        """The creased panels (indices), their hinge axes (directions and points:
        each crease at the board's mid-plane, a flat fold's at a surface) and, generation by generation
        from the root's children, the panels and their parents."""
        hinged, order = self._panel_tree[:2]
        panels = self.pattern.panels
        v = self.pattern.vertices
        ends = np.array([panels[i].crease for i in hinged], int).reshape(-1, 2)
        dirs, points = hinge_axes(v[ends[:, 0]], v[ends[:, 1]], np.array(self.pattern.hinge_depths, float)[hinged])
        return hinged, dirs, points, order

    def motions_at(self, ts, frame: str = "box") -> np.ndarray:
        """Motions (K, P, 4, 4) of every panel at each time in ``ts``.

        ``frame="box"``: the root panel sits on its box face and the rest fold
        around it (``state_at(n_steps)`` is the closed carton of the audit).
        ``frame="flat"``: the same motion seen from the flat pattern's frame, so
        ``t = 0`` is the identity for every panel.

        Each panel's motion is its parent's times the rotation about its own
        crease; all creases turn at once, one generation of the panel tree
        after another. A panel that keeps its pose for a while (it does not
        move in a step, nor between steps) has its motion computed once there,
        the same to the bit.
        """
        ts = np.atleast_1d(np.asarray(ts, float))
        ang = self.angles_at(ts)
        return self._motions(ts, ang, frame, self._reuse(ts) if len(self._tree[0]) else None)

    def _motions(self, ts: np.ndarray, ang: np.ndarray, frame: str,
                 reuse: tuple[np.ndarray, np.ndarray] | None) -> np.ndarray:
        """:meth:`motions_at` of times ``ts`` at crease angles ``ang`` (theirs), given
        :meth:`_reuse` of ``ts`` (None without creased panels)."""
        k = len(ts)
        panels = self.pattern.panels
        root = self.pattern.root
        base = self.pattern.motions[root] if frame == "box" else np.eye(4)
        if frame not in ("box", "flat"):
            raise CartonistError("frame must be 'box' or 'flat'")
        hinged, dirs, points, order = self._tree
        if reuse is None:  # every motion computed
            out = np.empty((k, len(panels), 4, 4))
            out[:, root] = base
            if not len(hinged):
                return out
            rot = np.empty_like(out)
            rot[:, hinged] = axes_rotations(dirs, points, ang[:, hinged])
            for kids, parents in order:
                out[:, kids] = out[:, parents] @ rot[:, kids]
            return out
        need, source = reuse
        # the motions computed, root first, then generation by generation (each
        # panel's parent computed before it), and where each motion is among them
        gen, parent, axis = self._panel_tree[2:]
        tt, ii = np.nonzero(need)
        by = np.argsort(gen[ii], kind="stable")
        tt, ii = tt[by], ii[by]
        at = np.zeros((k, len(panels)), int)
        at[tt, ii] = np.arange(len(tt))
        at = np.where(need, at, at[source, np.arange(len(panels))])
        ends = np.searchsorted(gen[ii], np.arange(1, len(order) + 2))  # each generation's end
        done = np.empty((len(tt), 4, 4))
        done[:ends[0]] = base  # the root's
        up = at[tt, parent[ii]]
        rot = axes_rotations(dirs, points, ang[tt[ends[0]:], ii[ends[0]:]][None], axes=axis[ii[ends[0]:]])[0]
        for lo, hi in zip(ends[:-1].tolist(), ends[1:].tolist()):
            done[lo:hi] = done[up[lo:hi]] @ rot[lo - ends[0]:hi - ends[0]]
        return done[at]

    def _reuse(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Which motions at times ``ts`` :meth:`motions_at` computes, and where it
        copies the others from: ``need`` (K, P) and ``source`` (K, P, the index of
        a time whose motion of that panel is the same), or None to compute all.

        A panel that does not move in a step (nor its parents, see
        :attr:`moving_table`) keeps its angles all step long, and from one step
        to a later one when it does not move in either or between: its motion
        is the same to the bit, computed at the first time of the first such
        step among ``ts``, and copied."""
        n = self.n_steps
        if n == 0 or len(ts) < 2:
            return None
        step = np.minimum(np.floor(ts).astype(int), n - 1)
        if (step[1:] >= step[:-1]).all():  # sorted (as samples go): no sort needed
            first, of = _sorted_groups(step)
        else:
            _, first, of = np.unique(step, return_index=True, return_inverse=True)
        if len(first) == len(ts):
            return None
        anew, last = self._anew(step[first])
        return self._need(step, first, of, anew, last)

    def _anew(self, met: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For the steps ``met`` (ascending) of :meth:`_reuse`: which panels are
        computed anew at each (it moved there or since the one before), and
        the last of them where each panel was (both (len(met), P))."""
        moves = self._moves  # (steps + 1, P): how many steps each panel moved in, before each
        anew = moves[met + 1] - moves[np.concatenate((met[:1], met[:-1]))] > 0
        anew[0] = True
        last = np.maximum.accumulate(np.where(anew, np.arange(len(met))[:, None], 0), axis=0)
        return anew, last

    def _need(self, step: np.ndarray, first: np.ndarray, of: np.ndarray, anew: np.ndarray,
              last: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_reuse` of times in steps ``step``, the first time of each step
        met ``first``, each time's place among them ``of``, and :meth:`_anew`."""
        need = self.moving_table[step]
        need[first] |= anew
        return need, first[last][of]

    @_shared
    def _grid_anew(self) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_anew` of every step, as the sample grid meets them (shared as
        :attr:`moving_table` is)."""
        return self._anew(np.arange(self.n_steps))

    @_shared
    def _moves(self) -> np.ndarray:
        """Per step boundary (rows, 0 .. n_steps) and panel: the steps before it
        in which the panel moves (a running count of :attr:`moving_table`;
        shared as that is)."""
        table = self.moving_table
        out = np.zeros((len(table) + 1, table.shape[1]), int)
        np.cumsum(table, axis=0, out=out[1:])
        return out

    def samples(self, per_step: int = 6) -> tuple[np.ndarray, np.ndarray]:
        """Sample times (each step's start, ``per_step`` interior times and end)
        and the motions there, shape (T, P, 4, 4). Cached."""
        cache = self._sample_cache
        if per_step not in cache:
            if not self.n_steps:
                cache[per_step] = (self._sample_times(per_step), np.zeros((0, len(self.pattern.panels), 4, 4)))
            else:  # the grid's steps known: :meth:`_reuse` and :meth:`_angles` as they find them
                ts, step, first, of = _grid(self.n_steps, per_step)
                reuse = self._need(step, first, of, *self._grid_anew) if len(self._tree[0]) else None
                cache[per_step] = (ts.copy(), self._motions(ts, self._angles(ts, step), "box", reuse))
        return cache[per_step]

    def _sample_times(self, per_step: int) -> np.ndarray:
        return _grid(self.n_steps, per_step)[0].copy() if self.n_steps else np.zeros(0)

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

    @_shared
    def moving_table(self) -> np.ndarray:
        """Per step (rows) and panel (columns): does the panel's pose change in
        that step (see :meth:`moving`)? Read-only (a board's pattern shares its
        zero-thickness layout's: the same steps and panel tree)."""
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

    @cached_property
    def _twin(self) -> "FoldSequence | None":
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


@lru_cache(maxsize=256)
def _grid(n: int, per_step: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The sample times of ``n`` > 0 steps (each step's start, ``per_step``
    interior times and its end) and how :meth:`FoldSequence._reuse` groups
    them: each time's step (the floor: a step's end in the next step, the
    last step's in it), the first time in each step, each time's step again
    as its place among them. Read-only (kept: a handful of step counts)."""
    frac = np.arange(0, per_step + 2) / (per_step + 1)
    ts = (np.arange(n)[:, None] + frac[None]).ravel()
    step = np.minimum(np.floor(ts).astype(int), n - 1)
    first, of = _sorted_groups(step)
    assert (step[1:] >= step[:-1]).all() and len(first) == n and (of == step).all()
    for a in (ts, step, first, of):
        a.setflags(write=False)
    return ts, step, first, of


def _sorted_groups(step: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For steps ``step`` in ascending order: the first place of each step met,
    and each place's step as its place among them."""
    new = np.ones(len(step), bool)
    new[1:] = step[1:] != step[:-1]
    return np.nonzero(new)[0], np.cumsum(new) - 1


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
    same = seq._twin
    if same is not None and all(p.fold_angle == q.fold_angle for p, q in zip(same.pattern.panels, seq.pattern.panels)):
        return
    end = seq._angles(np.array([float(seq.n_steps)]))[0] if seq.n_steps else np.zeros(len(seq.pattern.panels))
    want = np.array([p.fold_angle if p.parent is not None else 0.0 for p in seq.pattern.panels])
    if not (end == want).all() and not np.allclose(end, want):  # (equal angles are close)
        bad = [seq.pattern.panels[i].name for i in np.nonzero(~np.isclose(end, want))[0]]
        raise AssertionError(f"folding sequence leaves creases unfolded: {bad}")


