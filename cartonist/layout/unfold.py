"""A solid's trunk faces unfolded flat along a crease tree, before the solve.

:func:`cartonist.layout.pattern.zero_pattern` lays a design's trunk faces out
flat by turning each about its crease with the face it hangs on, from the root
face out; the corners it gets are the start of its layout. They depend on the
solid and the tree alone, so they are kept.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from cartonist.model.frozen import frozen
from cartonist.model.transforms import hinge_rotation

__all__ = ["unfolded", "frame_motion"]


@lru_cache(maxsize=1024)
def unfolded(solid, chain: tuple[tuple[str, str | None], ...]) -> tuple[tuple[str, np.ndarray], ...]:
    """The trunk faces of ``solid`` unfolded flat along ``chain`` (each face with
    the face it hangs on, breadth first from the root): each face's corners in
    the flat before the solve, read-only. The same for every design of that
    trunk on that solid, so kept."""
    unfold: dict[str, np.ndarray] = {}
    motion: dict[str, np.ndarray] = {}  # per face, the motion taking its flat corners onto the solid
    for f, p in chain:
        if p is None:
            unfold[f] = solid.polygon_2d(f)
            motion[f] = frame_motion(solid, f, unfold[f][0])
            continue
        i = solid.edge_index(p, f)
        fp = unfold[p]
        a, b = fp[i], fp[(i + 1) % len(fp)]
        m = motion[f] = motion[p] @ hinge_rotation(a, b, solid.fold_angle(p, f))
        inv = np.linalg.inv(m)
        local = (solid.face(f) - m[:3, 3]) @ inv[:3, :3].T
        unfold[f] = local[:, :2]
    return tuple((f, frozen(unfold[f])) for f, _ in chain)


def frame_motion(solid, face: str, corner0_flat: np.ndarray) -> np.ndarray:
    """Motion taking a face laid flat in its own (u, v) frame onto the solid."""
    origin, u, v, n = solid.frame(face)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2] = u, v, n
    m[:3, 3] = origin - u * corner0_flat[0] - v * corner0_flat[1]
    return m

