"""Corner gusset: a box corner closed by a folding crease instead of a tab.

The paper's Fig. 16(a): where two walls A and B rise from the same face, the
flat pattern keeps the square between their side edges (side = the walls'
height H) instead of cutting it away. As the walls rise the square buckles
outward along its diagonal into a fin; the fin is then laid flat against the
outside of wall A as a double-layer triangle: no glue, and the corner is sealed.

The square is two triangles: ``gusset`` on A's side edge, which ends folded
back 180 degrees onto A's outside (a reverse fold), and ``gusset`` on B's side
edge, which turns 90 degrees into A's plane; they meet along the diagonal, a
*closure* crease (the two panels do not hang on each other). While the walls
rise, the triangles' angles follow from keeping the diagonal closed (see
:func:`cartonist.folding.folding_sequence`). Laying the fin against A's inside
instead would sweep it through wall B.

No shape parameters: the square is fixed by the walls. The constraint is that
the folded triangle (legs H) fits on wall A.
"""

from __future__ import annotations

from functools import cached_property
from typing import Mapping

from ..outline import Outline
from .base import Mechanism, PanelSpec


class CornerGusset(Mechanism):
    """A gusset closing the corner between ``site.face`` (A) and ``site.edge`` (B)."""

    type = "corner_gusset"
    opening = False
    PARAMS = ()

    @cached_property
    def height(self) -> float:
        return self.site.edge_length(self.site.face, self.site.edge)

    def ranges(self) -> dict[str, tuple[float, float]]:
        return {}

    def constraints(self, p: Mapping[str, float]) -> dict[str, float]:
        a, b = self.site.face, self.site.edge
        return {
            "walls share the corner's height": self.site.edge_length(b, a) - self.height
            if abs(self.site.edge_length(b, a) - self.height) > 1e-9 * self.site.dims.largest else 0.0,
            "folded triangle fits on wall A": self.site.edge_depth(a, b) - self.height,
        }

    def _triangle(self, wall: str, other: str) -> Outline:
        """Half the square on ``wall``'s side edge: base on the edge, right
        angle at the wall's top corner, apex above it (the square's far corner)."""
        h = self.height
        at0, _ = self.site.edge_end_faces(wall, other)
        top = h if at0 == "bottom" else 0.0  # the corner V sits at the bottom end
        return Outline(((0.0, 0.0), (h, 0.0), (top, h)))

    def panels(self, p: Mapping[str, float]) -> tuple[PanelSpec, ...]:
        a, b = self.site.face, self.site.edge
        h = self.height
        return (
            PanelSpec("gusset", (a, b), a, self._triangle(a, b), (0.0, h), fold_angle=-180.0, side="outside"),
            PanelSpec("gusset", (b, a), a, self._triangle(b, a), (0.0, h), side="outside"),
        )

    @staticmethod
    def apex() -> int:
        """Index of the shared far corner in each triangle's outline."""
        return 2

    def seams(self) -> tuple[frozenset[str], ...]:
        return (frozenset((self.site.face, self.site.edge)),)
