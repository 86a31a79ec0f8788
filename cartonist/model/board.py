"""The board a carton is made of: its caliper (thickness) and grain.

Every design has a board (:class:`Board`). Its caliper ``t`` enters the
mechanisms' clearances and the compensated dieline (:mod:`cartonist.layout.board`),
so the folded carton's *inside* is the box asked for. A caliper of 0 is the
paper's zero-thickness model.

The named presets and where their values come from (README, "Board"):

=============  ========  ==========================================================
name           caliper   source
=============  ========  ==========================================================
``fbb-light``  0.35 mm   folding boxboard, low end of the 300-800 um range of most
                         cartonboard packaging (Printpark, "Cartonboard properties")
``fbb``        0.45 mm   folding boxboard, a common mid value of that range: the
                         default board
``fbb-heavy``  0.60 mm   folding boxboard, the heavy end used for larger cartons
``e-flute``    1.5 mm    E-flute corrugated, "about 1/16 inch" (Freeport Paper,
                         "B-flute vs E-flute"); 1.5 mm in a flute table (Accio)
``b-flute``    3.2 mm    B-flute corrugated, "about 1/8 inch" (Freeport Paper);
                         3.2 mm in the same flute table
``zero``       0 mm      the paper's zero-thickness model
=============  ========  ==========================================================
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any

from cartonist.errors import CartonistError

#: grain directions a board may record (None: not given)
GRAINS = ("length", "width", "height")
#: the thickest board accepted (mm): triple-wall corrugated is about 15 mm
MAX_CALIPER = 15.0


class BoardError(CartonistError):
    """A bad board: an unknown preset, a caliper out of range, a bad grain."""


@dataclass(frozen=True)
class Board:
    """A board: caliper in mm, optional grain direction and preset name.

    ``grain`` names the box dimension the board's machine direction runs
    along (``"length"``, ``"width"`` or ``"height"``), or None. It is recorded
    for the converter; the geometry does not depend on it.
    """

    caliper: float
    grain: str | None = None
    name: str | None = None

    def __post_init__(self) -> None:
        c = self.caliper
        if isinstance(c, bool) or not isinstance(c, numbers.Real) or not math.isfinite(c):
            raise BoardError(f"caliper must be a finite number of mm, got {c!r}")
        if not 0.0 <= float(c) <= MAX_CALIPER:
            raise BoardError(f"caliper must be between 0 and {MAX_CALIPER:g} mm, got {c!r}")
        object.__setattr__(self, "caliper", float(c))
        if self.grain is not None and self.grain not in GRAINS:
            raise BoardError(f"grain must be one of {', '.join(GRAINS)}, got {self.grain!r}")
        if self.name is not None and not isinstance(self.name, str):
            raise BoardError(f"board name must be text, got {self.name!r}")

    @property
    def t(self) -> float:
        return self.caliper

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "caliper": self.caliper, "grain": self.grain}

    @classmethod
    def from_dict(cls, data: Any) -> "Board":
        if not isinstance(data, dict) or set(data) - {"name", "caliper", "grain"} or "caliper" not in data:
            raise BoardError("board must be an object with caliper (mm) and optional name and grain")
        return cls(data["caliper"], data.get("grain"), data.get("name"))

    def describe(self) -> str:
        label = f"{self.name}, " if self.name else ""
        return f"{label}{self.caliper:g} mm"


#: named boards (see the module docstring for their sources)
PRESETS: dict[str, Board] = {
    "fbb-light": Board(0.35, name="fbb-light"),
    "fbb": Board(0.45, name="fbb"),
    "fbb-heavy": Board(0.6, name="fbb-heavy"),
    "e-flute": Board(1.5, name="e-flute"),
    "b-flute": Board(3.2, name="b-flute"),
    "zero": Board(0.0, name="zero"),
}

#: the board of a design that names none: a common folding boxboard
DEFAULT_BOARD = PRESETS["fbb"]
#: the board of a design.json written before boards existed (version 1)
ZERO_BOARD = Board(0.0)


def board_named(name: str) -> Board:
    """The preset ``name``, or BoardError listing the presets."""
    if not isinstance(name, str) or name not in PRESETS:
        raise BoardError(f"unknown board {name!r}; expected one of {', '.join(PRESETS)}")
    return PRESETS[name]


def as_board(board=None, *, caliper=None, grain: str | None = None) -> Board:
    """A :class:`Board` from API arguments: a Board, a preset name, or None
    (the default board), with ``caliper`` (mm) overriding its thickness."""
    if board is None:
        base = DEFAULT_BOARD
    elif isinstance(board, Board):
        base = board
    elif isinstance(board, str):
        base = board_named(board)
    else:
        raise TypeError(f"board must be a Board or a preset name, got {type(board).__name__}")
    if caliper is not None:
        base = Board(caliper, grain if grain is not None else base.grain,
                     base.name if base.caliper == caliper and board is not None else None)
    elif grain is not None:
        base = Board(base.caliper, grain, base.name)
    return base


#: a crease folded this far (degrees) or further is folded flat: its two sides lie on each other
FLAT_FOLD = 179.0


def is_flat_fold(angle_deg: float) -> bool:
    """Is a crease of fold angle ``angle_deg`` folded flat (a reverse fold, a gusset's fin)?"""
    return abs(angle_deg) >= FLAT_FOLD


def crease_depth(caliper: float, angle_deg: float) -> float:
    """How far below the printed side a crease of fold angle ``angle_deg`` turns in
    board ``caliper``: the mid-plane, but at a flat fold the surface the two sides
    fold onto (the printed side for a negative angle, where the printed sides meet;
    the unprinted side, ``caliper`` down, for a positive one), so that the folded
    flap lies on its parent's board and not half a board into it."""
    if not is_flat_fold(angle_deg):
        return caliper / 2.0
    return 0.0 if angle_deg < 0 else float(caliper)
