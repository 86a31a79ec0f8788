"""A solid's trunk faces unfolded flat along a crease tree, before the solve.

:func:`cartonist.layout.pattern.zero_pattern` lays a design's trunk faces out
flat by turning each about its crease with the face it hangs on, from the root
face out; the corners it gets are the start of its layout. They depend on the
solid and the tree alone, and each face's on its path from the root alone, so
both are kept.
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
    paths: dict[str, tuple[str, ...]] = {}
    out = []
    for f, p in chain:
        paths[f] = (f,) if p is None else paths[p] + (f,)
        out.append((f, _unfolded_face(solid, paths[f])[1]))
    return tuple(out)


@lru_cache(maxsize=4096)
def _unfolded_face(solid, path: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """The last face of ``path`` (faces of ``solid`` from the root, each hanging
    on the one before) unfolded flat along it: the motion taking its flat
    corners onto the solid, and those corners (read-only). A face's unfolding
    depends on its path alone, which many trunks share, so each is kept."""
    f = path[-1]
    if len(path) == 1:
        corners = solid.polygon_2d(f)
        return frozen(frame_motion(solid, f, corners[0])), frozen(corners)
    p = path[-2]
    motion_p, fp = _unfolded_face(solid, path[:-1])
    i = solid.edge_index(p, f)
    a, b = fp[i], fp[(i + 1) % len(fp)]
    m = motion_p @ hinge_rotation(a, b, solid.fold_angle(p, f))
    inv = np.linalg.inv(m)
    local = (solid.face(f) - m[:3, 3]) @ inv[:3, :3].T
    return frozen(m), frozen(local[:, :2])


def frame_motion(solid, face: str, corner0_flat: np.ndarray) -> np.ndarray:
    """Motion taking a face laid flat in its own (u, v) frame onto the solid."""
    origin, u, v, n = solid.frame(face)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2] = u, v, n
    m[:3, 3] = origin - u * corner0_flat[0] - v * corner0_flat[1]
    return m

