"""Folding: the sequence of rigid panel rotations, its states, and collisions.

The sequence follows the paper (section 3.2): a breadth-first traversal of the
panel tree rooted at the bottom face, refined per mechanism:

* gluing tabs and dust flaps fold (to 90 degrees) just before the face they
  hang on, so they ride into place with it, when their hinge is parallel to
  that face's own crease; otherwise riding along would sweep them sideways
  through the walls (the collision check finds this), so they fold just after
  the face stands (a bottom lid's dust flaps always ride in, sliding within the
  bottom's plane, so they end inside it);
* a tuck lid closes last: its tuck is first folded *past* square (90 + delta,
  see ``TuckAndTongue.tuck_overfold``) so its tip clears the wall it slides
  down, the lid closes over the dust flaps, then the tuck settles back to
  square against the inside of the wall;
* a tongue folds over the closed lid, after it;
* a 123-lock's flaps fold once every wall stands, in their interlocking
  order: female, the two sides, male.

Each step turns a set of panels about their own creases; the panels hanging
on them ride along. ``state_at(t)`` gives every panel's rigid motion for any
``t`` in ``[0, n_steps]``; a fractional ``t`` is part-way through a step (fold
angles interpolate linearly).

Beyond the paper, :func:`find_collision` samples the sequence and looks for
panels passing through each other. Panels that end up stacked on one box face
are separated by a small *layer offset* along their normals, in the order they
arrive (from outside or from inside), so flaps lying flat against a face are
not counted.
"""

from __future__ import annotations

import itertools
import math
import numbers
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .pattern import Pattern, as_pattern


@dataclass(frozen=True)
class Rotation:
    """Panel ``panel`` turns about its crease from ``start`` to ``end`` degrees."""

    panel: int
    start: float
    end: float


@dataclass(frozen=True)
class FoldStep:
    """One step of the folding sequence."""

    label: str
    kind: str  # "trunk" or a mechanism type ("glue_tab", "tuck_and_tongue", ...): weights key
    rotations: tuple[Rotation, ...]

    @property
    def panels(self) -> tuple[int, ...]:
        """The panels turning about their own creases in this step."""
        return tuple(r.panel for r in self.rotations)


@dataclass(frozen=True)
class Collision:
    """Two panels passing through each other while folding."""

    step: int
    t: float
    panels: tuple[str, str]
    label: str

    def __str__(self) -> str:
        return f"step {self.step + 1} ({self.label}), t = {self.t:.3f}: {self.panels[0]} passes through {self.panels[1]}"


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
        """Per step (rows) and panel (columns): angle at step start and end."""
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
            raise ValueError(f"fold time must be a number in [0, {n}], 'flat' or 'closed', got {t!r}")
        if isinstance(t, bool) or not isinstance(t, numbers.Real):
            raise ValueError(f"fold time must be a number in [0, {n}], got {t!r}")
        v = float(t)
        if not math.isfinite(v) or v < 0 or v > n:
            raise ValueError(f"fold time must lie in [0, {n}] (the design folds in {n} steps), got {t!r}")
        return v

    def angles_at(self, t) -> np.ndarray:
        """Crease angle of every panel (degrees) at times ``t`` (scalar or array)."""
        try:
            ts = np.atleast_1d(np.asarray(t, float))
        except (TypeError, ValueError):
            raise ValueError(f"fold times must be numbers in [0, {self.n_steps}], got {t!r}") from None
        if ts.ndim != 1 or ts.size == 0:
            raise ValueError(f"fold times must be a number or a non-empty 1-D sequence, got shape {ts.shape}")
        if np.any(~np.isfinite(ts)) or ts.min() < 0 or ts.max() > self.n_steps:
            raise ValueError(f"t must lie in [0, {self.n_steps}]")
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
    def _hinges(self):
        v = self.pattern.vertices
        return [None if p.crease is None else _HingeAxis(v[p.crease[0]], v[p.crease[1]]) for p in self.pattern.panels]

    def motions_at(self, ts, frame: str = "box") -> np.ndarray:
        """Motions (K, P, 4, 4) of every panel at each time in ``ts``.

        ``frame="box"``: the root panel sits on its box face and the rest fold
        around it (``state_at(n_steps)`` is the closed carton of the audit).
        ``frame="flat"``: the same motion seen from the flat pattern's frame, so
        ``t = 0`` is the identity for every panel.
        """
        ts = np.atleast_1d(np.asarray(ts, float))
        ang = self.angles_at(ts) if np.ndim(ts) else self.angles_at(ts)[None]
        k = len(ts)
        panels = self.pattern.panels
        out = np.empty((k, len(panels), 4, 4))
        root = self.pattern.root
        base = self.pattern.motions[root] if frame == "box" else np.eye(4)
        if frame not in ("box", "flat"):
            raise ValueError("frame must be 'box' or 'flat'")
        for i, p in enumerate(panels):  # panels are stored parents first
            if p.parent is None:
                out[:, i] = base
                continue
            out[:, i] = out[:, p.parent] @ self._hinges[i].rotations(ang[:, i])
        return out

    def samples(self, per_step: int = 6) -> tuple[np.ndarray, np.ndarray]:
        """Sample times (each step's start, ``per_step`` interior times and end)
        and the motions there, shape (T, P, 4, 4). Cached."""
        cache = self._sample_cache
        if per_step not in cache:
            frac = np.arange(0, per_step + 2) / (per_step + 1)
            ts = (np.arange(self.n_steps)[:, None] + frac[None]).ravel()
            cache[per_step] = (ts, self.motions_at(ts) if len(ts) else np.zeros((0, len(self.pattern.panels), 4, 4)))
        return cache[per_step]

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
            raise ValueError(f"step must be an index in [0, {self.n_steps}), got {step!r}")
        turning = set(self.steps[step].panels)
        out = set()
        for i, p in enumerate(self.pattern.panels):
            q: int | None = i
            while q is not None:
                if q in turning:
                    out.add(i)
                    break
                q = self.pattern.panels[q].parent
        return out

    # -- stacking --------------------------------------------------------
    @cached_property
    def layers(self) -> tuple[int, ...]:
        """Stacking order of each panel on its box face (0 = trunk face level).

        Negative layers lie outside the face, positive ones inside; panels that
        arrive from outside stack outwards, those arriving from inside inwards.
        """
        pat = self.pattern
        n = len(pat.panels)
        arrive = np.full(n, -1)  # last step in which each panel moves (-1: never)
        for k in range(self.n_steps):
            for i in self.moving(k):
                arrive[i] = k
        side = np.ones(n)  # > 0: arrives from outside its face plane
        movers = [i for i in range(n) if arrive[i] >= 0]
        if movers:
            per_step = 6
            _, mot = self.samples(per_step)
            for i in movers:
                before = mot[arrive[i] * (per_step + 2) + per_step, i]  # last sample before arrival
                m1 = pat.motions[i]
                c = pat.panel_outline(i, 4).mean(axis=0)
                outward = pat.solid.normal(pat.panels[i].face)
                side[i] = float((_apply(before, c[None]) - _apply(m1, c[None]))[0] @ outward)
                if abs(side[i]) <= pat.tol:  # slid in within the plane: free to stack where it works
                    side[i] = 1.0 if pat.panels[i].side == "outside" else -1.0
        stacks: dict[str, list[int]] = {}
        for i in sorted(range(n), key=lambda i: (arrive[i], not pat.panels[i].is_trunk, i)):
            st = stacks.setdefault(pat.panels[i].face, [])
            if side[i] > 0:
                st.append(i)  # from outside: over everything already there
            else:
                st.insert(0, i)  # from inside: under everything already there
        layer = [0] * n
        for st in stacks.values():
            ref = next((j for j, i in enumerate(st) if pat.panels[i].is_trunk), None)
            if ref is None:  # a 123-lock face: the first flap to arrive is the reference
                ref = st.index(min(st, key=lambda i: (arrive[i], i)))
            for j, i in enumerate(st):
                layer[i] = ref - j  # outward = negative
        return tuple(layer)

    @cached_property
    def stack_depths(self) -> tuple[int, ...]:
        """How many boards each panel lies out from (negative) or in from (positive)
        its face's reference level, counting only the panels that lie between and
        overlap it: :attr:`layers` in order, with no empty levels.

        Two glue tabs on different edges of the bottom both lie one board out,
        each flat on the bottom, where :attr:`layers` gives them 1 and 2. Board
        thickness (STEP solids, the 3D view) is laid out by these depths.
        """
        from .geometry.occ import overlapping_pairs
        from .outline import outline_area

        pat = self.pattern
        layers = self.layers
        depth = [0] * len(pat.panels)
        min_area = pat.tol * pat.dims.largest
        by_face: dict[str, list[int]] = {}
        for i, p in enumerate(pat.panels):
            by_face.setdefault(p.face, []).append(i)
        for face, members in by_face.items():
            if not pat.solid.has(face):
                continue
            origin, u, w, _ = pat.solid.frame(face)
            outlines = {}
            for i in members:  # each panel in its face's plane, counter-clockwise
                pts = _apply(pat.motions[i], pat.panel_outline(i, 8)) - origin
                xy = np.column_stack([pts @ u, pts @ w])
                zero = np.zeros(len(xy))
                outlines[i] = (xy if outline_area(xy, zero) >= 0 else xy[::-1], zero)
            for sign in (-1, 1):
                stack = sorted((i for i in members if layers[i] * sign > 0), key=lambda i: abs(layers[i]))
                pairs = [(stack[a], stack[b]) for b in range(len(stack)) for a in range(b)]
                over = {(i, j) for i, j, _ in overlapping_pairs(outlines, pairs, min_area)}
                for b, i in enumerate(stack):  # each on the deepest board beneath it that it overlaps
                    below = [abs(depth[j]) for j in stack[:b] if (j, i) in over]
                    depth[i] = sign * (1 + max(below, default=0))
        return tuple(depth)


def misplaced_panels(seq: FoldSequence) -> list[str]:
    """Panels that end on the wrong side of their face (e.g. a tuck outside its wall)."""
    out = []
    for i, p in enumerate(seq.pattern.panels):
        layer = seq.layers[i]
        if (p.side == "inside" and layer <= 0) or (p.side == "outside" and layer >= 0):
            out.append(f"{p.name} ends {'outside' if layer < 0 else 'level with'} {p.face}"
                       if p.side == "inside" else f"{p.name} ends under {p.face}")
    return out


class _HingeAxis:
    """A crease line in the flat, ready to give rotations about it."""

    __slots__ = ("kx", "kk", "p")

    def __init__(self, a, b) -> None:
        d = np.array([b[0] - a[0], b[1] - a[1], 0.0])
        d /= np.linalg.norm(d)
        self.kx = np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
        self.kk = self.kx @ self.kx
        self.p = np.array([a[0], a[1], 0.0])

    def rotations(self, angles_deg: np.ndarray) -> np.ndarray:
        """Batched 4x4 rotations (see :func:`cartonist.pattern.hinge_rotation`)."""
        t = np.radians(np.asarray(angles_deg, float))
        c, s = np.cos(t), np.sin(t)
        r = np.eye(3)[None] + s[:, None, None] * self.kx[None] + (1 - c)[:, None, None] * self.kk[None]
        m = np.zeros((len(t), 4, 4))
        m[:, :3, :3] = r
        m[:, :3, 3] = self.p - r @ self.p
        m[:, 3, 3] = 1.0
        return m


def hinge_rotations(a, b, angles_deg: np.ndarray) -> np.ndarray:
    """Batched 4x4 rotations about the flat line a -> b (see ``hinge_rotation``)."""
    return _HingeAxis(a, b).rotations(angles_deg)


def _apply(m: np.ndarray, pts2: np.ndarray) -> np.ndarray:
    return pts2 @ m[:3, :2].T + m[:3, 3]


def _mech_kind(pattern: Pattern, i: int) -> str:
    p = pattern.panels[i]
    return "trunk" if p.mechanism is None else pattern.design.mechanisms[p.mechanism].type


#: planning options tried for retargeted cartons, fewest changes first:
#: (top dust flaps just before their lid closes, split pieces fold before their
#: wall rises, the tongue leans out of the lid's way, the tuck folds further past square)
STRATEGIES = tuple(sorted(itertools.product((False, True), repeat=4), key=lambda s: (sum(s), s)))


def folding_sequence(pattern: Pattern) -> FoldSequence:
    """The folding sequence of ``pattern`` (deterministic).

    A cuboid design gets the default plan (synthesis rejects the rare design
    whose default plan collides). A retargeted design, whose faces may be split
    into pieces, gets the first of :data:`STRATEGIES` that folds without
    collisions, or the default plan when none does (the audit then reports it).
    The plan is computed once per pattern.
    """
    pattern = as_pattern(pattern)
    cache = pattern._derived
    if "folding" not in cache:
        cache["folding"] = _choose_plan(pattern)
    return cache["folding"]


def _choose_plan(pattern: Pattern) -> FoldSequence:
    source = getattr(pattern.design, "source", None)
    if source is None:
        return _plan(pattern)
    # reuse the cuboid source's plan: each panel rides in (or folds after its
    # face stands) as it did there; new panels (split pieces, strips) decide
    # by their own geometry
    from .pattern import _build

    src = _build(source)
    reuse = {src.panels[i].name: src.panels[i].parent is not None and _rides_in(src, i) for i in range(len(src.panels))}
    first = None
    for options in STRATEGIES:
        seq = _plan(pattern, *options, reuse=reuse)
        first = first or seq
        if find_collision(seq) is None and not misplaced_panels(seq):
            return seq
    return first


def _rides_in(pat: Pattern, i: int) -> bool:
    """Does mechanism panel i ride in folded with its face (rather than fold after it stands)?

    Yes when its hinge is parallel to its face's own crease, and for a bottom
    lid's dust flaps, which must slide in within the lid's plane to end inside.
    """
    panels = pat.panels
    host = panels[i].parent
    root = pat.root
    if panels[i].role == "dust_flap" and panels[i].face == panels[root].face:
        return True
    if panels[host].crease is None:
        return True
    v = pat.vertices
    a, b = (v[j] for j in panels[i].crease)
    c, d = (v[j] for j in panels[host].crease)
    u, w = b - a, d - c
    return abs(u[0] * w[1] - u[1] * w[0]) <= 1e-9 * np.linalg.norm(u) * np.linalg.norm(w)


def _plan(pattern: Pattern, late_dust_flaps: bool = False, early_pieces: bool = False,
          lean_tongue: bool = False, more_overfold: bool = False, reuse: dict | None = None) -> FoldSequence:
    """One folding plan; see :func:`folding_sequence`."""
    pat = pattern
    panels = pat.panels
    design = pat.design
    hosted: dict[int, list[int]] = {}
    for i, p in enumerate(panels):
        if p.parent is not None and not p.is_trunk:
            hosted.setdefault(p.parent, []).append(i)
    lid_of_mech = {}  # trunk panel index of each tuck lid -> mechanism index
    for mi, m in enumerate(design.mechanisms):
        if m.type == "tuck_and_tongue":
            lid = next(i for i, p in enumerate(panels) if p.is_trunk and p.face == m.face)
            lid_of_mech[lid] = mi

    def of_role(host: int, *roles: str) -> list[int]:
        return [i for i in hosted.get(host, []) if panels[i].role in roles]

    def names(ids) -> str:
        return ", ".join(panels[i].name for i in ids)

    steps: list[FoldStep] = []

    def add(label, kind, ids, start, end):
        if ids:
            steps.append(FoldStep(label, kind, tuple(Rotation(i, start, end) for i in ids)))

    root = pat.root

    def rides_in(i: int, host: int) -> bool:
        if reuse is not None and panels[i].name in reuse:
            return reuse[panels[i].name]
        return _rides_in(pat, i)

    def flaps_of(host: int, before: bool) -> None:
        """Tabs and dust flaps on ``host``: those whose hinge is parallel to the
        host's crease ride in folded (before=True); the others would sweep
        sideways through the walls, so they fold once the host stands."""
        when = "before" if before else "after"
        for role, kind, label in (("glue_tab", "glue_tab", "glue tab"), ("zigzag_tab", "glue_tab", "zig-zag tab"),
                                  ("dust_flap", "tuck_and_tongue", "dust flap")):
            ids = [i for i in of_role(host, role) if rides_in(i, host) == before
                   and not (late_dust_flaps and role == "dust_flap" and panels[i].face != panels[root].face)]
            if ids:  # one step per host and role, each panel to its own fold angle
                steps.append(FoldStep(f"{label} on {panels[host].name} ({when})", kind,
                                      tuple(Rotation(i, 0.0, panels[i].fold_angle) for i in ids)))

    def prefold(host: int) -> None:
        flaps_of(host, True)

    trunk = [i for i, p in enumerate(panels) if p.is_trunk]  # BFS order
    prefold(root)
    if root in lid_of_mech:  # a bottom lid: its tuck stands up before its wall arrives
        for i in of_role(root, "tuck"):
            add(f"tuck on {panels[root].name}", "tuck_and_tongue", [i], 0.0, panels[i].fold_angle)
    order = [i for i in trunk if i != root and i not in lid_of_mech] + [i for i in trunk if i != root and i in lid_of_mech]
    solid = pat.solid

    def piece_of_parent(i: int) -> bool:
        q = panels[i].parent
        return q is not None and solid.source_of(panels[q].face) == solid.source_of(panels[i].face)

    gussets = {}  # wall -> (wall A, wall B, triangle on A, triangle on B)
    for mi, m in enumerate(design.mechanisms):
        if m.type == "corner_gusset":
            tris = [i for i, p in enumerate(panels) if p.mechanism == mi]
            ta = next(i for i in tris if panels[panels[i].parent].name == m.face)
            tb = next(i for i in tris if i != ta)
            g = (panels[ta].parent, panels[tb].parent, ta, tb)
            gussets[g[0]] = gussets[g[1]] = g

    done: set[int] = set()
    for f in order:
        if f in done:
            continue
        if f in gussets:  # two walls rise together while their corner gusset buckles
            wa, wb, ta, tb = gussets[f]
            prefold(wa)
            prefold(wb)
            steps.extend(_gusset_steps(pat, wa, wb, ta, tb))
            flaps_of(wa, False)
            flaps_of(wb, False)
            done.update((wa, wb))
            continue
        if early_pieces:  # the pieces hanging on f (an L-step, a rounded corner) take shape first
            chain, todo = [], [i for i in order if panels[i].parent == f and piece_of_parent(i)]
            while todo:
                c = todo.pop(0)
                chain.append(c)
                todo.extend(i for i in order if panels[i].parent == c and piece_of_parent(i))
            for c in chain:
                prefold(c)
                add(f"fold {panels[c].name} (before {panels[f].name})", "trunk", [c], 0.0, panels[c].fold_angle)
                flaps_of(c, False)
                done.add(c)
        prefold(f)
        if f in lid_of_mech:
            if late_dust_flaps:  # the lid's dust flaps fold last, just before it closes
                flaps = [i for i, p in enumerate(panels) if p.role == "dust_flap" and p.mechanism == lid_of_mech[f]]
                if flaps:
                    steps.append(FoldStep(f"dust flaps under {panels[f].name}", "tuck_and_tongue",
                                          tuple(Rotation(i, 0.0, panels[i].fold_angle) for i in flaps)))
            spec = design.mechanisms[lid_of_mech[f]]
            delta = design.bind(spec).tuck_overfold(spec.param_dict) + (15.0 if more_overfold else 0.0)
            tuck = of_role(f, "tuck")
            square = panels[tuck[0]].fold_angle
            tongue = [i for i, p in enumerate(panels) if p.role == "tongue" and p.mechanism == lid_of_mech[f]]
            lean = -45.0 if lean_tongue and tongue else 0.0
            if lean:
                add(f"tongue leans out of {panels[f].name}'s way", "tuck_and_tongue", tongue, 0.0, lean)
            add(f"tuck on {panels[f].name} (past square)", "tuck_and_tongue", tuck, 0.0, square + delta)
            add(f"close {panels[f].name}", "trunk", [f], 0.0, panels[f].fold_angle)
            add(f"tuck into {panels[tuck[0]].face}", "tuck_and_tongue", tuck, square + delta, square)
            for i in tongue:
                add(f"tongue over {panels[f].name}", "tuck_and_tongue", [i], lean, panels[i].fold_angle)
        else:
            add(f"fold {panels[f].name}", "trunk", [f], 0.0, panels[f].fold_angle)
        flaps_of(f, False)
    if root in lid_of_mech:
        tongue = [i for i, p in enumerate(panels) if p.role == "tongue" and p.mechanism == lid_of_mech[root]]
        for i in tongue:
            add(f"tongue over {panels[root].name}", "tuck_and_tongue", [i], 0.0, panels[i].fold_angle)
    for mi, m in enumerate(design.mechanisms):
        if m.type != "lock_123":
            continue
        flaps = [i for i, p in enumerate(panels) if p.mechanism == mi]
        for role, label in (("lock_female", "female"), ("lock_side", "sides"), ("lock_male", "male")):
            ids = [i for i in flaps if panels[i].role == role]
            if ids:
                steps.append(FoldStep(f"123-lock {label} on {m.face}: {names(ids)}", "lock_123",
                                      tuple(Rotation(i, 0.0, panels[i].fold_angle) for i in ids)))
    seq = FoldSequence(pat, tuple(steps))
    _check_complete(seq)
    return seq


def _gusset_steps(pat: Pattern, wa: int, wb: int, ta: int, tb: int, parts: int = 6) -> list[FoldStep]:
    """Walls A and B rise together; the gusset's two triangles follow.

    Keeping the square's diagonal closed fixes the triangles' angles for each
    wall angle: they are solved (least squares) at ``parts`` wall angles and
    the steps interpolate between them, so the diagonal closes exactly at every
    step boundary. The square buckles outward into a fin, which a last step
    lays flat against A's outside, a rigid turn about the corner edge.
    """
    from scipy.optimize import least_squares

    from .pattern import hinge_rotation

    panels, v = pat.panels, pat.vertices
    apex = next(q for q in panels[ta].vertices if q in panels[tb].vertices and q not in panels[wa].vertices)

    def hinge(i, angle):
        a, b = panels[i].crease
        return hinge_rotation(v[a], v[b], angle)

    def gap(theta, al, ga):
        pa = (hinge(wa, theta) @ hinge(ta, al))[:3] @ np.array([*v[apex], 0.0, 1.0])
        pb = (hinge(wb, theta) @ hinge(tb, ga))[:3] @ np.array([*v[apex], 0.0, 1.0])
        return pa - pb

    wall = panels[wa].fold_angle
    labels = f"{panels[wa].name} and {panels[wb].name}"
    angles = [(0.0, 0.0, 0.0)]
    guess = np.array([-1.0, -1.0])
    for theta in np.linspace(0.0, wall, parts + 1)[1:]:
        fit = least_squares(lambda z: gap(theta, *z), guess, xtol=1e-12, ftol=1e-12)
        guess = fit.x
        angles.append((float(theta), float(fit.x[0]), float(fit.x[1])))
    out = []
    for k in range(parts):
        (t0, a0, g0), (t1, a1, g1) = angles[k], angles[k + 1]
        out.append(FoldStep(f"raise {labels}, the corner gusset buckles ({k + 1}/{parts})", "trunk", (
            Rotation(wa, t0, t1), Rotation(wb, t0, t1), Rotation(ta, a0, a1), Rotation(tb, g0, g1))))
    _, a_end, g_end = angles[-1]
    out.append(FoldStep(f"gusset flat against {panels[wa].name}", "corner_gusset", (
        Rotation(ta, a_end, panels[ta].fold_angle), Rotation(tb, g_end, panels[tb].fold_angle))))
    return out


def _check_complete(seq: FoldSequence) -> None:
    """Every crease reaches its closed angle (an internal invariant)."""
    end = seq.angles_at(seq.n_steps) if seq.n_steps else np.zeros(len(seq.pattern.panels))
    want = np.array([p.fold_angle if p.parent is not None else 0.0 for p in seq.pattern.panels])
    if not np.allclose(end, want):
        bad = [seq.pattern.panels[i].name for i in np.nonzero(~np.isclose(end, want))[0]]
        raise AssertionError(f"folding sequence leaves creases unfolded: {bad}")


# -- collision check -----------------------------------------------------------
def find_collision(seq: FoldSequence, samples_per_step: int = 6) -> Collision | None:
    """The first time two panels pass through each other, or None.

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
    passes wholly through the other. Panels joined by a crease are not compared.
    """
    pat = seq.pattern
    n = len(pat.panels)
    if n < 2 or not seq.steps:
        return None
    # a panel and its parent share a crease: the child passes through the
    # parent exactly when it turns beyond flat-folded (|angle| > 180 degrees)
    for k, st in enumerate(seq.steps):
        for r in st.rotations:
            if max(abs(r.start), abs(r.end)) > 180.0 + 1e-9 and pat.panels[r.panel].parent is not None:
                t = k + (min(1.0, (180.0 - abs(r.start)) / abs(r.end - r.start)) if abs(r.start) <= 180 else 0.0)
                return Collision(k, float(t), (pat.panels[r.panel].name, pat.panels[pat.panels[r.panel].parent].name), st.label)
    eps = 1e-4 * pat.dims.largest
    margin = eps / 4
    layers = seq.layers
    outlines = [inset(pat.panel_outline(i, 4), eps / 2) for i in range(n)]
    width = max(len(o) for o in outlines)
    local = np.zeros((n, width, 4))
    for i, o in enumerate(outlines):
        pad = np.vstack([o, np.repeat(o[-1:], width - len(o), axis=0)])  # repeats change no extremes
        local[i, :, :2] = pad
        # outward on the face is the panel's own +z, unless it was folded back over
        flip = 1.0 if float(pat.motions[i][:3, 2] @ pat.solid.normal(pat.panels[i].face)) >= 0 else -1.0
        local[i, :, 2] = -layers[i] * eps * flip
        local[i, :, 3] = 1.0
    related = np.eye(n, dtype=bool)
    for i, p in enumerate(pat.panels):
        if p.parent is not None:
            related[i, p.parent] = related[p.parent, i] = True
    for _, _, i, j in pat.closures:  # they share a (closure) crease too
        related[i, j] = related[j, i] = True
    # samples of step k: its start, interior times and its end (each start
    # repeats the previous end, so side flips across sample gaps are seen)
    per = samples_per_step + 2
    steps_n = seq.n_steps
    all_ts, mot = seq.samples(samples_per_step)  # (T,), (T, P, 4, 4)
    step_of = np.repeat(np.arange(steps_n), per)
    world = np.einsum("tpij,pnj->tpni", mot[:, :, :3, :], local)  # (T, P, W, 3)
    normal = mot[:, :, :3, 2]
    origin = world[:, :, 0]
    lo, hi = world.min(axis=2), world.max(axis=2)
    iu = np.triu_indices(n, 1)
    keep = ~related[iu]
    a_idx, b_idx = iu[0][keep], iu[1][keep]
    moving = np.zeros((steps_n, n), bool)
    for k in range(steps_n):
        moving[k, list(seq.moving(k))] = True
    active = (moving[:, a_idx] | moving[:, b_idx])[step_of]  # (T, Q)
    box = (np.minimum(hi[:, a_idx], hi[:, b_idx]) - np.maximum(lo[:, a_idx], lo[:, b_idx]) > -margin).all(axis=2)
    same_step = (step_of[:-1] == step_of[1:])[:, None]
    near = box.copy()  # plane sides are needed one sample either side of a box hit
    near[1:] |= box[:-1] & same_step
    near[:-1] |= box[1:] & same_step
    tt, qq = np.nonzero(near & active)
    shape = box.shape
    amax = np.zeros(shape)
    amin = np.zeros(shape)
    bmax = np.zeros(shape)
    bmin = np.zeros(shape)
    da_g = np.einsum("mwc,mc->mw", world[tt, a_idx[qq]] - origin[tt, b_idx[qq]][:, None], normal[tt, b_idx[qq]])
    db_g = np.einsum("mwc,mc->mw", world[tt, b_idx[qq]] - origin[tt, a_idx[qq]][:, None], normal[tt, a_idx[qq]])
    amax[tt, qq], amin[tt, qq] = da_g.max(axis=1), da_g.min(axis=1)
    bmax[tt, qq], bmin[tt, qq] = db_g.max(axis=1), db_g.min(axis=1)
    where = {(int(t), int(q)): j for j, (t, q) in enumerate(zip(tt, qq))}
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
    events = sorted([(int(t), 0, int(q)) for t, q in np.argwhere(straddle)]
                    + [(int(t) + 1, 1, int(q)) for t, q in np.argwhere(flips)])
    for t, kind, q in events:
        a, b = a_idx[q], b_idx[q]
        na, nb = len(outlines[a]), len(outlines[b])
        if kind == 0:
            j = where[(t, q)]
            sliver = 8 * eps * max(1, abs(layers[a]), abs(layers[b]))
            found = _overlap_on_cut_line(world[t, a, :na], world[t, b, :nb], da_g[j, :na], db_g[j, :nb],
                                         normal[t, a], normal[t, b], sliver)
        else:
            found = any(_overlap_seen_along(world[u, a, :na], world[u, b, :nb], normal[u, b]) for u in (t - 1, t))
        if found:
            k = int(step_of[t])
            first, second = (a, b) if moving[k, a] else (b, a)
            return Collision(k, float(all_ts[t]), (pat.panels[first].name, pat.panels[second].name), seq.steps[k].label)
    return None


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
