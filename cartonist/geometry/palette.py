"""Colours of carton panels by role, shared by STEP, the OCP viewer and pictures.

Kernel-free (plain tuples), so the picture renderer can use it without OCP.
Trunk faces are shades of kraft board; every mechanism role has its own hue.
"""

from __future__ import annotations

#: role -> (r, g, b), components in [0, 1]
ROLE_COLORS: dict[str, tuple[float, float, float]] = {
    # trunk faces: kraft board, one shade per face so the box reads in 3D
    "bottom": (0.776, 0.600, 0.392),
    "top": (0.870, 0.710, 0.490),
    "front": (0.894, 0.745, 0.525),
    "rear": (0.741, 0.565, 0.353),
    "left": (0.824, 0.651, 0.439),
    "right": (0.847, 0.682, 0.463),
    # mechanisms
    "glue_tab": (0.361, 0.616, 0.839),
    "zigzag_tab": (0.800, 0.741, 0.278),
    "dust_flap": (0.494, 0.741, 0.463),
    "tuck": (0.898, 0.494, 0.306),
    "tongue": (0.839, 0.369, 0.541),
    "lock_female": (0.596, 0.463, 0.820),
    "lock_male": (0.867, 0.384, 0.384),
    "lock_side": (0.298, 0.702, 0.663),
}

#: colour of a role not in :data:`ROLE_COLORS`
DEFAULT_COLOR: tuple[float, float, float] = (0.75, 0.75, 0.75)

#: outline (cut) and crease line colours for pictures
EDGE_COLOR: tuple[float, float, float] = (0.16, 0.12, 0.09)


def role_color(role: str) -> tuple[float, float, float]:
    """RGB colour (0..1) of a panel role."""
    return ROLE_COLORS.get(role, DEFAULT_COLOR)


def role_hex(role: str) -> str:
    """``#rrggbb`` colour of a panel role."""
    return "#" + "".join(f"{round(c * 255):02x}" for c in role_color(role))
