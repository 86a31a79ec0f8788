"""The folding planner: the order of the folding steps (paper, section 3.2).

The sequence is a breadth-first traversal of the panel tree rooted at the
bottom face, refined by the mechanisms. The planner does the generic part:

* every *simple flap* (a panel whose :class:`~cartonist.mechanisms.Role` says
  ``flap=True``: gluing tabs, zig-zag teeth, dust flaps) folds to its angle
  with its host face: just before the host when the flap's hinge is parallel
  to the host's own crease, so it rides into place with it; otherwise riding
  along would sweep it sideways through the walls, so it folds just after the
  host stands. One step per host, role and moment;
* every trunk face folds in breadth-first order, the faces of mechanisms with
  ``fold_late`` (lids) last;
* with the ``early_pieces`` option, the pieces a retargeted face was split
  into fold before the face rises.

Everything else is asked of the mechanisms, through the hooks declared on
:class:`~cartonist.mechanisms.Mechanism`: steps at the start
(``plan_start``), the trunk faces a mechanism folds itself (``owned_faces``
and ``plan_fold``: a tuck lid's over-folded tuck, two walls rising together
with a corner gusset), steps at the end (``plan_end``: a 123-lock's flaps),
and exceptions to the flap rules (``folds_itself``, ``rides_in``).

A plan's *options* are flags the planner and the mechanisms read; retargeted
cartons try the combinations in :func:`strategies` order until one folds
without collisions.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from cartonist.mechanisms import Mechanism, mechanism_classes

if TYPE_CHECKING:  # pragma: no cover - types only
    from cartonist.layout.pattern import Pattern

#: the planner's own option: split pieces fold before their wall rises
EARLY_PIECES = "early_pieces"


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
    kind: str  # "trunk" or a mechanism class's step_kind: the folding-ease weights key
    rotations: tuple[Rotation, ...]

    @property
    def panels(self) -> tuple[int, ...]:
        """The panels turning about their own creases in this step."""
        return tuple(r.panel for r in self.rotations)




def plan_option_names() -> tuple[str, ...]:
    """Every option a plan may set: the planner's and the mechanisms', sorted."""
    names = {EARLY_PIECES}
    for cls in mechanism_classes():
        names.update(cls.plan_options)
    return tuple(sorted(names))


def strategies() -> tuple[dict[str, bool], ...]:
    """Every combination of plan options, fewest set first (then by name)."""
    names = plan_option_names()
    combos = sorted(itertools.product((False, True), repeat=len(names)), key=lambda s: (sum(s), s))
    return tuple(dict(zip(names, c)) for c in combos)


class Planner:
    """Builds one folding plan of ``pattern`` under ``options``.

    Mechanism hooks add steps through :meth:`add`, :meth:`fold_flaps` and
    :meth:`step`; :meth:`run` returns the steps in order.
    """

    def __init__(self, pattern: "Pattern", options: Mapping[str, bool] | None = None,
                 reuse: Mapping[str, bool] | None = None) -> None:
        self.pattern = pattern
        self.panels = pattern.panels
        self.design = pattern.design
        self.options = dict.fromkeys(plan_option_names(), False) | dict(options or {})
        self.reuse = reuse
        self.root = pattern.root
        self.steps: list[FoldStep] = []
        self.mechanisms: list[Mechanism] = [self.design.bind(m) for m in self.design.mechanisms]
        hosted: dict[int, list[int]] = {}
        for i, p in enumerate(self.panels):
            if p.parent is not None and not p.is_trunk:
                hosted.setdefault(p.parent, []).append(i)
        self.hosted = hosted

    # -- what the hooks read ---------------------------------------------------------
    def option(self, name: str) -> bool:
        return bool(self.options.get(name, False))

    def trunk_panel(self, face: str) -> int:
        """The trunk panel lying on ``face``."""
        return next(i for i, p in enumerate(self.panels) if p.is_trunk and p.face == face)

    def panels_of(self, mechanism: int, *roles: str) -> list[int]:
        """The panels of mechanism ``mechanism`` (of ``roles``, if given), in pattern order."""
        return [i for i, p in enumerate(self.panels) if p.mechanism == mechanism and (not roles or p.role in roles)]

    def on(self, host: int, *roles: str) -> list[int]:
        """Mechanism panels hanging on panel ``host`` (of ``roles``, if given)."""
        return [i for i in self.hosted.get(host, []) if not roles or self.panels[i].role in roles]

    def names(self, ids) -> str:
        return ", ".join(self.panels[i].name for i in ids)

    def mechanism_of(self, panel: int) -> Mechanism | None:
        m = self.panels[panel].mechanism
        return None if m is None else self.mechanisms[m]

    # -- adding steps -----------------------------------------------------------------
    def step(self, label: str, kind: str, rotations) -> None:
        """Append a step of ``(panel, start, end)`` rotations (nothing when empty)."""
        rot = tuple(Rotation(i, float(a), float(b)) for i, a, b in rotations)
        if rot:
            self.steps.append(FoldStep(label, kind, rot))

    def add(self, label: str, kind: str, ids, start: float, end: float) -> None:
        """Append a step turning every panel of ``ids`` from ``start`` to ``end`` degrees."""
        self.step(label, kind, [(i, start, end) for i in ids])

    def fold_to_angle(self, label: str, kind: str, ids) -> None:
        """Append a step folding every panel of ``ids`` from flat to its closed angle."""
        self.step(label, kind, [(i, 0.0, self.panels[i].fold_angle) for i in ids])

    def rides_in(self, i: int) -> bool:
        """Does simple flap ``i`` ride in folded with its host (rather than fold after it stands)?"""
        if self.reuse is not None and self.panels[i].name in self.reuse:
            return self.reuse[self.panels[i].name]
        mech = self.mechanism_of(i)
        said = mech.rides_in(self, i) if mech is not None else None
        if said is not None:
            return said
        return _hinge_parallel_to_host(self.pattern, i)

    def fold_flaps(self, host: int, before: bool) -> None:
        """The simple flaps on ``host`` that ride in (``before``) or fold once it stands
        (a role with no panel on ``host`` adds no step: it is not looked at)."""
        hosted = self.hosted.get(host)
        if not hosted:
            return
        when = "before" if before else "after"
        present = {self.panels[i].role for i in hosted}
        for role, label, kind in _flap_roles(mechanism_classes()):
            if role in present:
                ids = [i for i in self.on(host, role) if self.rides_in(i) == before and not self._folds_itself(i)]
                self.fold_to_angle(f"{label} on {self.panels[host].name} ({when})", kind, ids)  # (none: no step)

    def _folds_itself(self, i: int) -> bool:
        mech = self.mechanism_of(i)
        return mech is not None and mech.folds_itself(self, i)

    def prefold(self, host: int) -> None:
        self.fold_flaps(host, True)

    def fold_trunk(self, panel: int, label: str | None = None) -> None:
        """The generic fold of a trunk face: its riding flaps, the face, the flaps that follow."""
        self.prefold(panel)
        self.fold_to_angle(label or f"fold {self.panels[panel].name}", "trunk", [panel])
        self.fold_flaps(panel, False)

    # -- the plan ---------------------------------------------------------------------
    def run(self) -> list["FoldStep"]:
        panels, root = self.panels, self.root
        self.prefold(root)
        for mi, mech in enumerate(self.mechanisms):
            mech.plan_start(self, mi)
        owner: dict[int, tuple[int, Mechanism]] = {}
        for mi, mech in enumerate(self.mechanisms):
            for f in mech.owned_faces(self, mi):
                owner[f] = (mi, mech)
        trunk = [i for i, p in enumerate(panels) if p.is_trunk and i != root]  # breadth first
        late = [i for i in trunk if i in owner and owner[i][1].fold_late]
        order = [i for i in trunk if i not in late] + late
        done: set[int] = set()
        for f in order:
            if f in done:
                continue
            if f in owner and not owner[f][1].fold_late:  # e.g. walls rising together with a gusset
                mi, mech = owner[f]
                done.update(mech.plan_fold(self, mi, f))
                continue
            if self.option(EARLY_PIECES):  # the pieces hanging on f (an L-step, a rounded corner) first
                for c in self._pieces_on(f, order):
                    self.fold_trunk(c, f"fold {panels[c].name} (before {panels[f].name})")
                    done.add(c)
            if f in owner:
                mi, mech = owner[f]
                done.update(mech.plan_fold(self, mi, f))
            else:
                self.fold_trunk(f)
            done.add(f)
        for mi, mech in enumerate(self.mechanisms):
            mech.plan_end(self, mi)
        return self.steps

    def _pieces_on(self, f: int, order: list[int]) -> list[int]:
        """The pieces of ``f``'s box face hanging (in a chain) on ``f``, breadth first."""
        solid = self.pattern.solid
        panels = self.panels

        def piece_of_parent(i: int) -> bool:
            q = panels[i].parent
            return q is not None and solid.source_of(panels[q].face) == solid.source_of(panels[i].face)

        chain, todo = [], [i for i in order if panels[i].parent == f and piece_of_parent(i)]
        while todo:
            c = todo.pop(0)
            chain.append(c)
            todo.extend(i for i in order if panels[i].parent == c and piece_of_parent(i))
        return chain


@lru_cache(maxsize=8)
def _flap_roles(classes: tuple[type[Mechanism], ...]) -> tuple[tuple[str, str, str], ...]:
    """Every simple-flap role of ``classes`` (in their order and each class's):
    the role, its label and its class's step kind (kept per registry)."""
    return tuple((role, info.label, cls.step_kind) for cls in classes for role, info in cls.roles.items() if info.flap)


def _hinge_parallel_to_host(pattern: "Pattern", i: int) -> bool:
    """Is panel i's crease parallel to its host's own crease (or is the host the root)?"""
    panels = pattern.panels
    host = panels[i].parent
    own = panels[i].crease
    hosts = panels[host].crease if host is not None else None
    if own is None or hosts is None:
        return True
    (ax, ay), (bx, by), (cx, cy), (dx, dy) = pattern.vertices[[own[0], own[1], hosts[0], hosts[1]]].tolist()
    ux, uy, wx, wy = bx - ax, by - ay, dx - cx, dy - cy
    cross = abs(ux * wy - uy * wx)
    # the lengths in plain floats (np.linalg.norm's last bit may differ): decided
    # here unless too close to call, then as numpy decides it
    limit = 1e-9 * math.sqrt(ux * ux + uy * uy) * math.sqrt(wx * wx + wy * wy)
    if cross <= limit * (1 - 1e-12):
        return True
    if cross > limit * (1 + 1e-12):
        return False
    u, w = np.array([ux, uy]), np.array([wx, wy])
    return bool(cross <= 1e-9 * np.linalg.norm(u) * np.linalg.norm(w))


def riding_flaps(pattern: "Pattern") -> dict[str, bool]:
    """For every panel of ``pattern`` that hangs on another, whether it rides in
    (as :meth:`Planner.rides_in` decides under the default options): what a
    retargeted design reuses from its cuboid source."""
    planner = Planner(pattern)
    return {p.name: planner.rides_in(i) for i, p in enumerate(pattern.panels) if p.parent is not None}

