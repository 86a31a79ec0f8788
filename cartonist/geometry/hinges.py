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
M_parent @ hinge_rotation(a, b, angle_i)``: exactly
:meth:`cartonist.folding.FoldSequence.state_at`. :mod:`.assembly` builds this
tree in build123d, :mod:`cartonist.viewer` animates it one ``rx`` track per
crease.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..folding import FoldSequence, folding_sequence
from ..pattern import Pattern

#: label of the assembly's root node
ROOT_LABEL = "carton"
#: suffix of a hinge node's label (the panel's own part keeps the bare name)
HINGE_SUFFIX = "_hinge"


def fold_time(seq: FoldSequence, t=None) -> float:
    """A fold time in ``[0, seq.n_steps]``: see :meth:`FoldSequence.fold_time`."""
    return seq.fold_time(t)


def rx(angle_deg: float) -> np.ndarray:
    """4x4 rotation by ``angle_deg`` about the x axis (right-handed)."""
    a = math.radians(angle_deg)
    c, s = math.cos(a), math.sin(a)
    m = np.eye(4)
    m[1, 1], m[1, 2], m[2, 1], m[2, 2] = c, -s, s, c
    return m


def hinge_frame(a, b) -> np.ndarray:
    """4x4 frame with origin ``a`` and x axis along the flat line ``a -> b``."""
    d = np.array([b[0] - a[0], b[1] - a[1]], float)
    d /= np.linalg.norm(d)
    m = np.eye(4)
    m[:2, 0] = d
    m[:2, 1] = (-d[1], d[0])
    m[:2, 3] = (a[0], a[1])
    return m


def rigid_inverse(m: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = m[:3, :3].T
    out[:3, 3] = -m[:3, :3].T @ m[:3, 3]
    return out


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
        return tuple(np.eye(4) if p.crease is None else hinge_frame(v[p.crease[0]], v[p.crease[1]])
                     for p in self.pattern.panels)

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
        raise ValueError("frame must be 'box' or 'flat'")

    def node_matrix(self, i: int, angle: float) -> np.ndarray:
        """Location of panel ``i``'s hinge node relative to its parent node."""
        p = self.pattern.panels[i].parent
        if p is None:
            raise ValueError(f"{self.pattern.panels[i].name} is the root: it has no hinge")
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


#: the thickest board accepted, as a fraction of the box's smallest dimension
MAX_THICKNESS_RATIO = 0.05
#: the thinnest board that makes solids (mm); tissue paper is about 0.02 mm, and
#: far thinner offsets fall below the kernel's tolerances
MIN_THICKNESS = 0.01


def max_thickness(pattern: Pattern) -> float:
    """The largest board thickness accepted for ``pattern`` (mm)."""
    d = pattern.dims
    return MAX_THICKNESS_RATIO * min(d.length, d.width, d.height)


def check_thickness(pattern: Pattern, thickness) -> float:
    """``thickness`` as a float, or ValueError unless finite, >= 0 and small next to the box."""
    if isinstance(thickness, bool) or not isinstance(thickness, (int, float, np.integer, np.floating)):
        raise ValueError(f"thickness must be a number of mm, got {thickness!r}")
    v = float(thickness)
    if not math.isfinite(v) or v < 0:
        raise ValueError(f"thickness must be a finite number >= 0 mm, got {thickness!r}")
    if 0 < v < MIN_THICKNESS:
        raise ValueError(f"thickness {v:g} mm is thinner than any board (at least {MIN_THICKNESS:g} mm; "
                         f"0 gives zero-thickness faces)")
    limit = max_thickness(pattern)
    if v > limit:
        raise ValueError(f"thickness {v:g} mm is too thick for a {pattern.dims} mm box "
                         f"(at most {limit:g} mm, {MAX_THICKNESS_RATIO:g} of its smallest side)")
    return v
