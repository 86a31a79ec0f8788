"""Carton mechanisms, one per module, found through a registry by type name."""

from __future__ import annotations

from .base import ConstraintError, Mechanism, PanelSpec, Param, Site
from .corner_gusset import CornerGusset
from .glue_tab import GlueTab
from .lock_123 import Lock123
from .tuck_and_tongue import TuckAndTongue
from .zigzag_tab import ZigzagTab

#: type name -> mechanism class
REGISTRY: dict[str, type[Mechanism]] = {cls.type: cls for cls in (TuckAndTongue, Lock123, GlueTab, ZigzagTab, CornerGusset)}

OPENING_TYPES: tuple[str, ...] = tuple(t for t, c in REGISTRY.items() if c.opening)


def mechanism_class(type_name: str) -> type[Mechanism]:
    try:
        return REGISTRY[type_name]
    except KeyError:
        raise ValueError(f"unknown mechanism type {type_name!r}; expected one of {sorted(REGISTRY)}") from None


__all__ = [
    "REGISTRY", "OPENING_TYPES", "mechanism_class", "Mechanism", "PanelSpec", "Param", "Site",
    "ConstraintError", "GlueTab", "Lock123", "TuckAndTongue", "ZigzagTab", "CornerGusset",
]
