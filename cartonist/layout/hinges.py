"""The hinge hierarchy of a carton: plain numpy, no kernel.

The panel tree becomes a tree of *hinge nodes*, one per crease. Node ``i``'s
local frame has the crease of panel ``i`` on its x axis (origin at the crease's
first vertex, x along the crease in the parent's counter-clockwise order, z the
flat pattern's printed-side normal), so folding that crease by ``angle`` is a
pure rotation ``Rx(angle)`` of the node about its local x axis. With

* ``F_i`` the hinge frame of panel ``i`` in flat coordinates (the root's is the
  identity),
* node ``i``'s location relative to its parent node
  ``F_parent^-1 @ F_i @ Rx(angle_i)``, the root node's location being the
  root panel's base motion,
* panel ``i``'s part placed at ``F_i^-1`` inside its node, its geometry drawn in
  flat coordinates,

the world pose of panel ``i`` is ``M_parent @ F_i Rx(angle_i) F_i^-1 =
M_parent @ hinge_rotation(a, b, angle_i)`` (for a board, about the crease at
its mid-plane, ``z = -caliper / 2``, or at a flat fold the surface it folds onto): exactly
:meth:`cartonist.layout.folding.FoldSequence.state_at`. :mod:`.assembly` builds this
tree in build123d, :mod:`cartonist.api.viewer` animates it one ``rx`` track per
crease.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from cartonist.errors import CartonistError
from cartonist.layout.folding import FoldSequence, folding_sequence
from cartonist.layout.pattern import Pattern
from cartonist.model.transforms import hinge_frame, rigid_inverse, rx

#: label of the assembly's root node
ROOT_LABEL = "carton"
#: suffix of a hinge node's label (the panel's own part keeps the bare name)
HINGE_SUFFIX = "_hinge"


def fold_time(seq: FoldSequence, t=None) -> float:
    """A fold time in ``[0, seq.n_steps]``: see :meth:`FoldSequence.fold_time`."""
    return seq.fold_time(t)


@dataclass(frozen=True, eq=False)
class HingeTree:
    """The hinge hierarchy of ``pattern`` (see the module docstring)."""

    pattern: Pattern

    @cached_property
    def sequence(self) -> FoldSequence:
        return folding_sequence(self.pattern)

    @cached_property
    def frames(self) -> tuple[np.ndarray, ...]:
        """``F_i`` per panel, in flat coordinates (identity for the root)."""
        v = self.pattern.vertices
        depths = self.pattern.hinge_depths  # a board's creases turn about its mid-plane (a flat fold's at a surface)
        out = []
        for p, depth in zip(self.pattern.panels, depths):
            f = np.eye(4) if p.crease is None else hinge_frame(v[p.crease[0]], v[p.crease[1]])
            if p.crease is not None and depth:
                f[2, 3] = -depth
            out.append(f)
        return tuple(out)

    @cached_property
    def children(self) -> tuple[tuple[int, ...], ...]:
        kids: list[list[int]] = [[] for _ in self.pattern.panels]
        for i, p in enumerate(self.pattern.panels):
            if p.parent is not None:
                kids[p.parent].append(i)
        return tuple(tuple(k) for k in kids)

    def base(self, frame: str = "box") -> np.ndarray:
        """Location of the root node: the root panel's box motion, or the identity."""
        if frame == "box":
            return np.array(self.pattern.motions[self.pattern.root])
        if frame == "flat":
            return np.eye(4)
        raise CartonistError("frame must be 'box' or 'flat'")

    def node_matrix(self, i: int, angle: float) -> np.ndarray:
        """Location of panel ``i``'s hinge node relative to its parent node."""
        p = self.pattern.panels[i].parent
        if p is None:
            raise CartonistError(f"{self.pattern.panels[i].name} is the root: it has no hinge")
        return rigid_inverse(self.frames[p]) @ self.frames[i] @ rx(angle)

    def part_matrix(self, i: int) -> np.ndarray:
        """Location of panel ``i``'s part inside its node (its geometry is in flat coordinates)."""
        return rigid_inverse(self.frames[i])

    def label(self, i: int) -> str:
        """Label of the node holding panel ``i``: the root label, or ``<name>_hinge``."""
        p = self.pattern.panels[i]
        return ROOT_LABEL if p.parent is None else p.name + HINGE_SUFFIX

    def node_path(self, i: int) -> str:
        """Viewer path of panel ``i``'s node, e.g. ``/carton/front_hinge/left_hinge``."""
        parts = []
        q: int | None = i
        while q is not None:
            parts.append(self.label(q))
            q = self.pattern.panels[q].parent
        return "/" + "/".join(reversed(parts))

    def part_path(self, i: int) -> str:
        """Viewer path of panel ``i``'s part, e.g. ``/carton/front_hinge/front``."""
        return f"{self.node_path(i)}/{self.pattern.panels[i].name}"

    def world(self, angles, frame: str = "box") -> np.ndarray:
        """World motion (P, 4, 4) of every panel for crease ``angles``, composed
        through the hierarchy (node locations, then each part's placement)."""
        pat = self.pattern
        nodes = np.empty((len(pat.panels), 4, 4))
        out = np.empty_like(nodes)
        for i, p in enumerate(pat.panels):  # parents first
            nodes[i] = self.base(frame) if p.parent is None else nodes[p.parent] @ self.node_matrix(i, angles[i])
            out[i] = nodes[i] @ self.part_matrix(i)
        return out


def layer_offsets(seq: FoldSequence, pitch: float, stack: bool = True) -> np.ndarray:
    """Per panel, the local z of its printed side: ``-depth * pitch`` (0 unstacked),
    with the depths of :attr:`FoldSequence.stack_depths`.

    The inside of the carton is local -z, so a panel at depth ``D > 0`` sits
    ``D * pitch`` further in and one at ``D < 0`` further out.
    """
    if not stack or pitch == 0:
        return np.zeros(len(seq.pattern.panels))
    return -np.asarray(seq.stack_depths, float) * pitch


