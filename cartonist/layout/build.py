"""A design's pattern: its zero-thickness layout, compensated for its board.

:func:`build_pattern` is the one way from a :class:`~cartonist.design.design.Design`
to the :class:`~cartonist.layout.pattern.Pattern` every check, picture and
format uses: :func:`~cartonist.layout.pattern.zero_pattern` lays the design
out at zero thickness, its folding sequence gives how the boards stack, and
:func:`~cartonist.layout.board.compensate` lays it out again for the board's
caliper (nothing changes at caliper 0).
"""

from __future__ import annotations

from cartonist.design.design import Design
from cartonist.layout.board import compensate
from cartonist.layout.folding import folding_sequence
from cartonist.layout.pattern import Pattern, zero_pattern

__all__ = ["build_pattern", "as_pattern", "for_board"]


def build_pattern(design: Design, check: bool = True, board: bool = True) -> Pattern:
    """Lay out ``design`` flat and compute its closed state, for its board.

    ``check=False`` skips :meth:`Design.validate`, for designs whose parameters
    are being drawn or projected and are checked by the caller (synthesis,
    retargeting, refinement). ``board=False`` gives the zero-thickness layout
    whatever the caliper.

    Raises:
        TypeError: not a Design.
        DesignError: if the design is invalid (see :meth:`Design.validate`).
        CaliperError: geometry the board cannot make (a crease that vanishes
            in so thick a board; see :mod:`cartonist.layout.board`).
    """
    zero = zero_pattern(design, check)
    return for_board(zero) if board else zero


def for_board(zero: Pattern) -> Pattern:
    """The zero-thickness ``zero`` laid out for its design's board."""
    t = zero.design.caliper
    if t == 0.0:
        return zero
    return compensate(zero, t, folding_sequence(zero).stack_depths)


def as_pattern(obj) -> Pattern:
    """``obj`` as a :class:`Pattern`: a pattern itself, a ``Carton``'s pattern, or
    a :class:`~cartonist.design.design.Design` built by :func:`build_pattern`.

    Raises:
        TypeError: anything else.
    """
    if isinstance(obj, Pattern):
        return obj
    inner = getattr(obj, "pattern", None)  # a Carton
    if isinstance(inner, Pattern):
        return inner
    if isinstance(obj, Design):
        return build_pattern(obj)
    raise TypeError(f"expected a cartonist Pattern, Carton or Design, got {type(obj).__name__}")
