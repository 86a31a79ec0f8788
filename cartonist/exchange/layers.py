"""Line kinds of a dieline and how each maps to a layer, colour and line type."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class LineKind(Enum):
    """What a line does to the board."""

    CUT = "cut"
    CREASE = "crease"
    PERFORATION = "perforation"
    REVERSE_CREASE = "reverse_crease"


@dataclass(frozen=True)
class LayerStyle:
    """Layer name, RGB colour, DXF colour index (ACI) and line type."""

    name: str
    rgb: str  # "#rrggbb"
    aci: int
    linetype: str  # CONTINUOUS, DASHED, DASHDOT, DOT, ...


#: The default map: CUT red continuous, CREASE blue dashed.
DEFAULT_LAYERS: dict[LineKind, LayerStyle] = {
    LineKind.CUT: LayerStyle("CUT", "#ff0000", 1, "CONTINUOUS"),
    LineKind.CREASE: LayerStyle("CREASE", "#0000ff", 5, "DASHED"),
    LineKind.PERFORATION: LayerStyle("PERFORATION", "#00a000", 3, "DASHDOT"),
    LineKind.REVERSE_CREASE: LayerStyle("REVERSE_CREASE", "#ff00ff", 6, "DOT"),
}
