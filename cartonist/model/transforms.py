"""Rigid transforms as 4x4 matrices: rotations about creases, frames, application.

One Rodrigues formula (:func:`rodrigues`) serves every rotation in the
package: the closed motions of a pattern, the folding sequence's states, the
hinge hierarchy of STEP assemblies and the pictures' camera.

>>> import numpy as np
>>> m = hinge_rotation((0, 0), (1, 0), 90)    # the child lies right of the axis, at -y
>>> (np.round(apply(m, [[0.0, -1.0]]), 12) + 0.0).tolist()   # and turns into the carton, to -z
[[0.0, 0.0, -1.0]]
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["apply", "rodrigues", "hinge_rotation", "hinge_rotations", "HingeAxis", "axes_rotations", "hinge_axes",
           "rotation_taking", "rx", "hinge_frame", "rigid_inverse"]


def rodrigues(axis, sin, cos) -> np.ndarray:
    """The rotation ``I + sin K + (1 - cos) K^2`` about unit ``axis`` (K its cross-product
    matrix): 3x3 for scalar ``sin`` and ``cos``, (..., 3, 3) for arrays of them."""
    k = np.asarray(axis, float)
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    s = np.asarray(sin, float)[..., None, None]
    c = np.asarray(cos, float)[..., None, None]
    return np.eye(3) + s * kx + (1 - c) * (kx @ kx)


class HingeAxis:
    """A crease line ``a -> b`` in the flat, giving rotations about it.

    With ``a -> b`` the parent's counter-clockwise direction along a crease,
    the child lies to the right of the axis, and a positive angle turns it
    towards -z: away from the printed side, into the carton. ``depth`` puts
    the axis that far below the printed side (a board's mid-plane).
    """

    __slots__ = ("direction", "point")

    def __init__(self, a, b, depth: float = 0.0) -> None:
        d = np.array([b[0] - a[0], b[1] - a[1], 0.0], float)
        self.direction = d / np.linalg.norm(d)
        self.point = np.array([a[0], a[1], -depth if depth else 0.0], float)

    def rotations(self, angles_deg) -> np.ndarray:
        """4x4 rotations (K, 4, 4) about the crease, one per angle."""
        t = np.radians(np.atleast_1d(np.asarray(angles_deg, float)))
        r = rodrigues(self.direction, np.sin(t), np.cos(t))
        m = np.zeros((len(r), 4, 4))
        m[:, :3, :3] = r
        m[:, :3, 3] = self.point - r @ self.point
        m[:, 3, 3] = 1.0
        return m


def hinge_axes(a, b, depth=0.0) -> tuple[np.ndarray, np.ndarray]:
    """The axes of the flat lines ``a[j] -> b[j]`` ((A, 2) each) at height
    ``-depth`` (one depth, or one per line): their directions and points (A, 3),
    as :class:`HingeAxis` holds them (to the bit), for :func:`axes_rotations`."""
    a = np.asarray(a, float).reshape(-1, 2)
    b = np.asarray(b, float).reshape(-1, 2)
    d = np.zeros((len(a), 3))
    d[:, :2] = b - a
    dd = d * d
    directions = d / np.sqrt((dd[:, 0] + dd[:, 1]) + dd[:, 2])[:, None]  # np.linalg.norm(d, axis=1): a short sum, in order
    points = np.zeros((len(a), 3))
    points[:, :2] = a
    dep = np.asarray(depth, float)
    points[:, 2] = 0.0 - dep  # -depth, but no -0.0
    return directions, points


def axes_rotations(directions: np.ndarray, points: np.ndarray, angles_deg: np.ndarray,
                   axes: np.ndarray | None = None) -> np.ndarray:
    """4x4 rotations (K, A, 4, 4) about ``A`` axes at once: axis ``j`` through
    ``points[j]`` along unit ``directions[j]`` (both (A, 3), as a
    :class:`HingeAxis` holds them), by ``angles_deg[:, j]`` (K, A). With
    ``axes`` (M,), column ``m`` of ``angles_deg`` (K, M) turns about axis
    ``axes[m]`` instead (any axis any number of times): (K, M, 4, 4).

    Column ``j`` is ``HingeAxis.rotations(angles_deg[:, j])`` to the bit: the
    same Rodrigues terms, elementwise, and the same small products per axis.
    """
    k = np.asarray(directions, float)
    pt = np.asarray(points, float)
    # each axis's cross-product matrix, gathered from (kx, ky, kz, 0) in one go: a
    # factor -1 negates exactly as unary minus does (a zero to -0.0 too), the
    # diagonal is +0.0
    # (C-ordered as the rest: the layout of an operand can change how a product sums)
    kx = (np.concatenate((k, np.zeros((len(k), 1))), axis=1).take(_CROSS_AT, axis=1) * _CROSS_SIGN).reshape(-1, 3, 3)
    kx2 = kx @ kx
    if axes is not None:
        kx, kx2, pt = kx[axes], kx2[axes], pt[axes]
    t = np.radians(np.asarray(angles_deg, float))
    s = np.sin(t)[..., None, None]
    c = np.cos(t)[..., None, None]
    r = s * kx  # (K, A, 3, 3): I + s K + (1 - c) K^2 in place (s K + I is the same sum as I + s K)
    r += np.eye(3)
    r += (1 - c) * kx2
    m = np.zeros(r.shape[:-2] + (4, 4))
    m[..., :3, :3] = r
    m[..., :3, 3] = pt - (r @ pt[:, :, None])[..., 0]
    m[..., 3, 3] = 1.0
    return m


#: where each entry of a cross-product matrix comes from in ``(kx, ky, kz, 0)``, and its sign
_CROSS_AT = np.array([3, 2, 1, 2, 3, 0, 1, 0, 3])
_CROSS_SIGN = np.array([1.0, -1.0, 1.0, 1.0, 1.0, -1.0, -1.0, 1.0, 1.0])


def hinge_rotations(a, b, angles_deg) -> np.ndarray:
    """Batched 4x4 rotations about the flat line ``a -> b`` (see :class:`HingeAxis`)."""
    return HingeAxis(a, b).rotations(angles_deg)


def hinge_rotation(a, b, angle_deg: float) -> np.ndarray:
    """The 4x4 rotation by ``angle_deg`` about the flat line ``a -> b`` (as
    :class:`HingeAxis`, for one angle)."""
    axis = HingeAxis(a, b)
    t = math.radians(angle_deg)
    r = rodrigues(axis.direction, math.sin(t), math.cos(t))
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = axis.point - r @ axis.point
    return m


def rotation_taking(n, target) -> np.ndarray:
    """The 3x3 rotation turning unit vector ``n`` onto unit vector ``target``
    (about their common normal; half a turn about x when they are opposite)."""
    n = np.asarray(n, float) / np.linalg.norm(n)
    target = np.asarray(target, float)
    c = float(n @ target)
    if c > 1 - 1e-12:
        return np.eye(3)
    if c < -1 + 1e-12:
        return np.diag([1.0, -1.0, -1.0])
    k = np.cross(n, target)
    s = float(np.linalg.norm(k))
    return rodrigues(k / s, s, c)


def apply(m: np.ndarray, pts2) -> np.ndarray:
    """Apply a 4x4 motion to flat 2D points ``(n, 2)``: their 3D images ``(n, 3)``."""
    pts2 = np.asarray(pts2, float)
    return pts2 @ m[:3, :2].T + m[:3, 3]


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
    """The inverse of a rigid 4x4 motion."""
    out = np.eye(4)
    out[:3, :3] = m[:3, :3].T
    out[:3, 3] = -m[:3, :3].T @ m[:3, 3]
    return out
