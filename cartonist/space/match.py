"""One design returned by a design-space query (:meth:`cartonist.space.DesignSpace.query`)."""

from __future__ import annotations

from typing import Any

from cartonist.design.design import Design

__all__ = ["Match"]


# -- query results -------------------------------------------------------------
class Match:
    """One design returned by :meth:`DesignSpace.query`.

    Attributes:
        index: row in the space (None for a refined design, which is new).
        distance: weighted Euclidean distance to the target in normalized units.
        raw, normalized: every metric of the design, by name.
        target: the normalized target asked for.
        refined: True when :mod:`cartonist.space.refine` made the design.
        source: for a refined design, the index it started from.
        style: the standard style the design is, when the query returned one
            of the space's standards (:attr:`DesignSpace.standards`), else None.
    """

    __slots__ = ("_space", "index", "distance", "raw", "normalized", "target", "refined", "source", "_design",
                 "_pattern")

    def __init__(self, space, index, distance, raw, normalized, target, *, design=None, pattern=None,
                 refined=False, source=None) -> None:
        self._space = space
        self.index = index
        self.distance = distance
        self.raw = raw
        self.normalized = normalized
        self.target = target
        self.refined = refined
        self.source = source
        self._design = design
        self._pattern = pattern

    @property
    def style(self) -> str | None:
        return None if self.index is None else self._space.standard(self.index)

    @property
    def design(self) -> Design:
        if self._design is None:
            self._design = self._space.design(self.index)
        return self._design

    @property
    def pattern(self):
        if self._pattern is None:
            self._pattern = self._space.pattern(self.index) if self.index is not None else _build_checked(self.design)
        return self._pattern

    def to_dict(self) -> dict[str, Any]:
        """``{target, distance, standard, properties: {raw, normalized}, design}`` (JSON-ready;
        ``standard`` is the standard style's name or None)."""
        return {"target": dict(self.target), "distance": self.distance, "standard": self.style,
                "properties": {"raw": dict(self.raw), "normalized": dict(self.normalized)},
                "design": self.design.to_dict()}

    def __repr__(self) -> str:
        where = f"refined from {self.source}" if self.refined else f"index {self.index}"
        if self.style is not None:
            where += f", standard {self.style}"
        return f"Match({where}, distance {self.distance:.4g})"


def _build_checked(design: Design):
    from cartonist.layout.build import build_pattern

    return build_pattern(design)


