"""What every carton mechanism declares: parameters, ranges, constraints, panels.

A mechanism is bound to a *site* (the box face it belongs to, one of its
edges and the box dimensions). From the site it derives the ranges of its
parameters and its constraints ``C_i(x) >= 0``; from a parameter dict it
builds its panels, each an :class:`~cartonist.model.outline.Outline` in the local
frame of the trunk edge it hangs on:

* x runs along the host edge, from 0 to the edge length; the frame's origin is
  the edge's *end* corner in the host face's counter-clockwise order, so a
  counter-clockwise outline in this frame stays counter-clockwise in the flat;
* y points away from the host face (into the panel).

The points of an outline that lie on y = 0 are its base on the host edge; the
part of the base inside ``PanelSpec.hinge`` is the crease, the rest (if any) is
a slit cut along the crease line.

A mechanism is a plug-in: everything about it that depends on its type is
asked of its class, here declared with defaults:

* **identity**: ``type`` (the design.json name), ``label`` and
  ``description`` (for people), ``rank`` (its place wherever mechanisms are
  listed: synthesis choices, folding steps, descriptions), and ``roles``, one
  :class:`Role` per panel kind it makes (label, colour, whether it is a simple
  flap folded with its host);
* **synthesis**: ``synthesis`` (``"opening"``, ``"seal"`` or None for
  mechanisms only retargeting uses), :meth:`Mechanism.opening_edges` (where an
  opening sits on a leaf face), ``orients`` (its face is the top and its edge
  the front), :meth:`Mechanism.placement_problems`;
* **folding**: ``step_kind`` (the folding-ease weight key), the planner hooks
  :meth:`Mechanism.plan_start`, :meth:`Mechanism.owned_faces` /
  :meth:`Mechanism.plan_fold`, :meth:`Mechanism.plan_end`,
  :meth:`Mechanism.folds_itself`, :meth:`Mechanism.rides_in` and
  ``plan_options`` (see :mod:`cartonist.layout.plan`);
* **design spaces**: :meth:`Mechanism.topology_tag` and
  :meth:`Mechanism.fixed_parameters`;
* **retargeting**: ``seals`` (which seams it can close: ``"straight"``,
  ``"curved"`` or ``"corner"``), :meth:`Mechanism.retarget_problem` and
  :meth:`Mechanism.shrink`.

Subclasses in this package are found and registered automatically
(:mod:`cartonist.mechanisms`); :func:`cartonist.mechanisms.register_mechanism`
adds one from anywhere.
"""

from __future__ import annotations

import functools
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, Callable, ClassVar, Iterable, Mapping, TypeVar

import numpy as np

from cartonist.errors import CartonistError
from cartonist.model.box import Dims
from cartonist.model.outline import Outline
from cartonist.model.solid import Solid

_T = TypeVar("_T")

if TYPE_CHECKING:  # pragma: no cover - types only
    from cartonist.layout.plan import Planner


#: Smallest flap, tab or tooth (mm) a cutting table or die handles; panels
#: below it are not drawn, so very small boxes have no valid pattern.
MIN_FEATURE = 1.0

#: the geometry rules new designs are built with. Rules 1 are the
#: zero-thickness mechanisms of design.json version 1, kept so that those
#: files rebuild exactly; rules 2 add board caliper, locks and gluing-line
#: joints. A mechanism reads ``site.rules`` where its geometry differs.
RULES = 2


class ConstraintError(CartonistError):
    """Mechanism parameters outside their ranges or constraints."""


@dataclass(frozen=True)
class Role:
    """A kind of panel a mechanism makes.

    Attributes:
        label: the panel kind in words (``"glue tab"``), for step labels.
        color: RGB in [0, 1] for STEP parts, pictures and the explorer.
        flap: a simple flap, folded to its angle with its host face: before
            the host when its hinge is parallel to the host's crease (it rides
            in), else once the host stands. Other panels are folded by their
            mechanism's planner hooks.
    """

    label: str
    color: tuple[float, float, float]
    flap: bool = False


@dataclass(frozen=True)
class Param:
    """One shape parameter of a mechanism."""

    name: str
    symbol: str  # the paper's symbol (x0, x1, ...) or "" when the paper has none
    doc: str
    #: the first geometry rules (:data:`RULES`) with this parameter
    since: int = 1


#: how many (mechanism type, site) results each :func:`per_site` method keeps
PER_SITE_KEPT = 4096


def per_site(method: Callable[[Any], _T]) -> Callable[[Any], _T]:
    """A mechanism's method of no arguments, computed once per mechanism type and
    site (:class:`Site`) and kept on the instance too: synthesis binds the same few
    sites again and again, and each design binds its mechanisms afresh. What it
    returns is shared: read it, never change it."""
    store: dict = {}
    slot = "_per_site_" + method.__name__

    @functools.wraps(method)
    def get(self):
        got = self.__dict__.get(slot)
        if got is None:
            key = (type(self), self.site)
            got = store.get(key)
            if got is None:
                if len(store) >= PER_SITE_KEPT:
                    store.clear()
                got = store[key] = method(self)
            self.__dict__[slot] = got
        return got

    return get


@dataclass(frozen=True)
class Site:
    """Where a mechanism sits: ``face`` and its edge towards ``edge``.

    Measurements come from ``solid``, the target the carton closes onto (the
    L x W x H box when None): they are *inside* measurements, the cavity the
    carton must enclose. ``caliper`` is the board thickness in mm (clearances
    grow with it) and ``rules`` the geometry rules of the design (:data:`RULES`).
    """

    face: str
    edge: str
    dims: Dims
    solid: object | None = None
    caliper: float = 0.0
    rules: int = RULES

    @property
    def geometry(self):
        return self.solid if self.solid is not None else Solid.box(self.dims)

    def edge_length(self, face: str, neighbour: str) -> float:
        return self.geometry.edge_length(face, neighbour)

    def edge_depth(self, face: str, neighbour: str) -> float:
        """How far ``face`` reaches from its edge with ``neighbour``."""
        return self.geometry.edge_depth(face, neighbour)

    def edge_end_faces(self, face: str, neighbour: str):
        return self.geometry.edge_end_faces(face, neighbour)

    def wall(self, face: str, box_face: str) -> str:
        """The piece of ``box_face`` that borders ``face`` on the target.

        On a box this is ``box_face`` itself; on a retargeted solid whose wall
        was split (an L-shaped step) it is the piece along ``face``'s edge.
        """
        g = self.geometry
        if box_face in g.neighbours(face):
            return box_face
        for n in g.neighbours(face):
            if g.source_of(n) == box_face:
                return n
        return box_face


@dataclass(frozen=True)
class PanelSpec:
    """A panel of a mechanism, in the local frame of its host edge.

    Attributes:
        role: panel kind, written to FOLD as ``faces_cartonist:panel``.
        host: ``(face, neighbour)``, the trunk edge it hangs on.
        lands_on: the box face the panel lies on when the carton is closed.
        outline: counter-clockwise outline in the host-edge frame.
        hinge: the x interval of the crease along the host edge.
        fold_angle: dihedral fold of the crease in degrees (90: square).
        side: ``"inside"`` or ``"outside"`` when the panel only works on that
            side of the face it lands on (a tuck inside its wall, a tongue over
            its lid), else None.
    """

    role: str
    host: tuple[str, str]
    lands_on: str
    outline: Outline
    hinge: tuple[float, float]
    fold_angle: float = 90.0
    side: str | None = None
    shared_corner: int | None = None
    #: the parts of the panel that work at a lock (:class:`Zone`)
    zones: tuple["Zone", ...] = ()
    #: the index (among the mechanism's panels, an earlier one) of the panel this
    #: one hangs on instead of its host edge (a crash-lock's glue web on its flap).
    #: Its outline is in that panel's host-edge frame (``host`` is the same), its
    #: crease is its outline's first edge (points 0 -> 1), which must be an edge
    #: of that panel's outline, ``hinge`` is unused and ``fold_angle`` is the
    #: crease's closed fold.
    on: int | None = None


@dataclass(frozen=True)
class Zone:
    """A part of a panel that works at a lock: where it may touch another
    board while folding (a designed contact) or where, closed, it lies on the
    far side of boards it otherwise lies over (a tongue through its slot, a
    hook under the U's arm).

    The zone is the part of its panel whose *closed* points lie between
    ``start`` and ``end`` mm inside the plane of box face ``face`` (measured
    along that face's inward normal), so it is the same part of the board in
    the zero-thickness and the caliper-compensated layouts.

    Attributes:
        name: what the zone is, for messages (``"slit corner"``).
        face: the face whose plane the zone is measured from.
        start, end: the zone's band inside that plane (mm); ``end`` may be ``inf``.
        contact: panel roles (or trunk face names) the zone may touch or pass
            through while its panel or theirs folds. Contact is designed only
            where both boards' crossing parts lie in zones that name each
            other; anywhere else it is a collision.
        under: panel roles (or trunk face names) the zone lies *under*
            (inward of) in the closed carton, whatever the rest of its panel
            does: the over/under of a weave or a slot.
        reach: the most the zone may extend past ``start`` (mm): a contact
            zone larger than this is not accepted as a designed contact.
    """

    name: str
    face: str
    start: float
    end: float = math.inf
    contact: tuple[str, ...] = ()
    under: tuple[str, ...] = ()
    reach: float = math.inf


@dataclass(frozen=True)
class CutSpec:
    """A cut line inside a trunk face (a tongue's slot), not on any outline.

    ``points`` are in the frame of the trunk edge ``host = (face, neighbour)``
    (see :class:`PanelSpec`): x along the edge, y < 0 *into* ``face``. An open
    polyline unless ``closed``. Every format draws it as a cut
    (:attr:`cartonist.layout.pattern.Pattern.cuts`).
    """

    host: tuple[str, str]
    points: tuple[tuple[float, float], ...]
    closed: bool = False
    role: str = "slot"
    #: the role of the panel of this mechanism that passes through the cut when
    #: the carton is closed (a tongue through its slot), or ""
    through: str = ""


class Mechanism(ABC):
    """Base class of the mechanisms; subclasses live one per module.

    ``PanelSpec.shared_corner`` is the outline index of a corner that the
    mechanism's panels share although no crease joins them (a corner gusset's
    two triangles meet at the square's far corner).
    """

    #: identifier used in design.json
    type: ClassVar[str]
    #: the mechanism in words, and one line about it
    label: ClassVar[str] = ""
    description: ClassVar[str] = ""
    #: order among the mechanisms wherever they are listed or chosen from
    rank: ClassVar[int] = 100
    #: panel role -> how it looks and folds
    roles: ClassVar[Mapping[str, Role]] = {}
    #: True for opening mechanisms (tuck-and-tongue, 123-lock)
    opening: ClassVar[bool] = False
    #: what synthesis draws it as: "opening" (on a leaf face), "seal" (on an open seam) or None
    synthesis: ClassVar[str | None] = None
    #: its face is the top of the carton and its edge the front (paper, step 4)
    orients: ClassVar[bool] = False
    #: the seams retargeting may close with it: "straight", "curved" (a row of strips) or "corner"
    seals: ClassVar[str | None] = None
    #: the folding steps' kind: the key of the folding-ease weights (default: ``type``)
    step_kind: ClassVar[str] = ""
    #: its trunk faces fold after every other trunk face (lids)
    fold_late: ClassVar[bool] = False
    #: planning variants the folding planner may try, each a flag this class reads
    plan_options: ClassVar[tuple[str, ...]] = ()
    #: its panels are glued to the faces they land on (a gluing tab): a glue seam
    glues: ClassVar[bool] = False
    #: how the mechanism is assembled when it is not by hand: ``"crash_lock"``
    #: for a pre-glued bottom that folds flat with its tube (see
    #: :mod:`cartonist.checks.assembly`), else None
    assembly: ClassVar[str | None] = None
    #: declared parameters, in order
    PARAMS: ClassVar[tuple[Param, ...]]
    #: how many times :meth:`sample` redraws before giving up
    MAX_DRAWS: ClassVar[int] = 2000

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        if not cls.step_kind and "type" in vars(cls):
            cls.step_kind = cls.type

    def __init__(self, site: Site) -> None:
        self.site = site

    @classmethod
    def param_names(cls, rules: int = RULES) -> tuple[str, ...]:
        """The parameters a design with geometry ``rules`` gives this mechanism."""
        return tuple(q.name for q in cls.PARAMS if q.since <= rules)

    @per_site
    def _ranges(self) -> dict[str, tuple[float, float]]:
        """:meth:`ranges`, computed once per mechanism type and site (read it, never change it)."""
        return self.ranges()

    @per_site
    def _bounds(self) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
        """The ranges as :meth:`draw` draws from them: names, lower ends and widths."""
        r = self._ranges()
        lo = np.array([v[0] for v in r.values()])
        hi = np.array([v[1] for v in r.values()])
        return tuple(r), lo, hi - lo

    # -- declarations -------------------------------------------------
    @abstractmethod
    def ranges(self) -> dict[str, tuple[float, float]]:
        """Closed range ``(lo, hi)`` of every parameter at this site."""

    @abstractmethod
    def constraints(self, p: Mapping[str, float]) -> dict[str, float]:
        """Constraint values ``C_i(x)``; each must be ``>= 0``."""

    @abstractmethod
    def panels(self, p: Mapping[str, float]) -> tuple[PanelSpec, ...]:
        """The mechanism's panels for parameters ``p`` (assumed valid)."""

    @abstractmethod
    def seams(self) -> tuple[frozenset[str], ...]:
        """The sealing pairs (as face pairs) this mechanism closes."""

    def deleted_faces(self) -> tuple[str, ...]:
        """Trunk faces this mechanism replaces (the 123-lock's face)."""
        return ()

    def cuts(self, p: Mapping[str, float]) -> tuple[CutSpec, ...]:
        """Cut lines this mechanism adds inside trunk faces (a tongue's slot)."""
        return ()

    # -- sampling and checking ------------------------------------------
    def draw(self, rng: np.random.Generator) -> dict[str, float]:
        """One draw of every parameter, uniform in its range."""
        names, lo, span = self._bounds()
        return dict(zip(names, (lo + span * rng.random(len(lo))).tolist()))

    def sample(self, rng: np.random.Generator) -> dict[str, float]:
        """Parameters drawn in range and redrawn until the constraints hold.

        Raises:
            ConstraintError: when no valid draw is found in ``MAX_DRAWS``.
        """
        tol = 1e-9 * self.site.dims.largest
        empty = [k for k, (lo, hi) in self._ranges().items() if lo > hi + tol]
        if empty:
            raise ConstraintError(f"{self.type} on {self.site.face}/{self.site.edge}: "
                                  f"no room for {', '.join(empty)} (features below {MIN_FEATURE} mm)")
        for _ in range(self.MAX_DRAWS):
            p = self.draw(rng)
            if self._valid(p, tol):
                return p
        raise ConstraintError(f"{self.type} on {self.site.face}/{self.site.edge}: no valid parameters found")

    def _valid(self, p: Mapping[str, float], tol: float) -> bool:
        """Fast check for freshly drawn parameters (already in range)."""
        return all(v >= -tol for v in self.constraints(p).values())

    def violations(self, p: Mapping[str, float]) -> list[str]:
        """Human-readable list of what is wrong with ``p`` (empty if valid)."""
        names = list(self.param_names(self.site.rules))
        if set(p) != set(names):
            missing = sorted(set(names) - set(p))
            extra = sorted(set(p) - set(names))
            return [f"{self.type}: parameters must be exactly {names}" + (f"; missing {missing}" if missing else "")
                    + (f"; unknown {extra}" if extra else "")]
        out = []
        tol = 1e-9 * self.site.dims.largest
        for k, v in p.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                out.append(f"{self.type}.{k} must be a finite number, got {v!r}")
        if out:
            return out
        for k, (lo, hi) in self._ranges().items():
            if not (lo - tol <= p[k] <= hi + tol):
                out.append(f"{self.type}.{k} = {p[k]:g} is outside [{lo:g}, {hi:g}]")
        for name, value in self.constraints(p).items():
            if value < -tol:
                out.append(f"{self.type}: constraint {name} violated ({value:g} < 0)")
        return out

    def validate(self, p: Mapping[str, float]) -> None:
        bad = self.violations(p)
        if bad:
            raise ConstraintError("; ".join(bad))

    @property
    def where(self) -> str:
        """``type on face/edge``, for messages."""
        return f"{self.type} on {self.site.face}/{self.site.edge}"

    # -- synthesis rules ----------------------------------------------------
    @classmethod
    def opening_edges(cls, face: str, hinge: str) -> tuple[str, ...]:
        """Where an opening on leaf ``face`` (hinged to ``hinge``) may sit: the
        possible ``edge`` values of its site. Synthesis draws one uniformly."""
        return ()

    def placement_problems(self, creases: Iterable[frozenset[str]]) -> list[str]:
        """What is wrong with this site in a trunk of ``creases`` (beyond the
        generic rules: an opening on a leaf face, a seal not on a crease)."""
        return []

    # -- design spaces --------------------------------------------------------
    def topology_tag(self, p: Mapping[str, float]) -> str:
        """A mark added to the topology key for parameter choices that change
        the panels (a tuck with or without a tongue), or ''."""
        return ""

    def fixed_parameters(self, p: Mapping[str, float]) -> tuple[str, ...]:
        """Parameters that are part of the topology for ``p`` and must keep their
        value when the others are optimized or projected (a tongue's size when
        there is no tongue)."""
        return ()

    # -- folding plan (see cartonist.layout.plan) -----------------------------------
    def plan_start(self, plan: "Planner", index: int) -> None:
        """Steps before any trunk face folds (``index``: this mechanism in the design)."""

    def owned_faces(self, plan: "Planner", index: int) -> tuple[int, ...]:
        """Trunk panels this mechanism folds itself in :meth:`plan_fold`."""
        return ()

    def plan_fold(self, plan: "Planner", index: int, panel: int) -> tuple[int, ...]:
        """Fold owned trunk ``panel`` (and what hangs on it); the panels now folded."""
        raise NotImplementedError(f"{self.type} owns a face but does not fold it")

    def plan_end(self, plan: "Planner", index: int) -> None:
        """Steps once every trunk face is folded."""

    def folds_itself(self, plan: "Planner", panel: int) -> bool:
        """True when a simple flap of this mechanism is folded by its own hooks
        under the current plan options, not with its host."""
        return False

    def rides_in(self, plan: "Planner", panel: int) -> bool | None:
        """Whether a simple flap rides in folded with its host (True), folds
        after the host stands (False), or follows the hinge rule (None)."""
        return None

    def prefers_site(self) -> bool:
        """Whether synthesis should keep this site when another of
        :meth:`opening_edges` fits the box better (a 123-lock's flaps on the
        long walls); synthesis then takes one that prefers itself."""
        return True

    # -- gluing -------------------------------------------------------------------
    def lap(self, p: Mapping[str, float]) -> str:
        """Which side of the face it glues to a glued panel laps on: ``"inside"``
        (a manufacturer's joint, the default) or ``"outside"``."""
        return "inside"

    def with_lap(self, p: Mapping[str, float], lap: str) -> dict[str, float]:
        """``p`` with its glued panels lapping on ``lap``; unchanged when the
        mechanism glues nothing or its rules have no choice."""
        return dict(p)

    # -- checks -------------------------------------------------------------------
    def lock_checks(self, view) -> dict[str, list[str]]:
        """The mechanism's own checks of the closed carton, by check name: what
        is wrong (empty when it passes). ``view`` is a
        :class:`cartonist.checks.locks.LockView` of this mechanism in its
        pattern. The checks are those of the current rules (:data:`RULES`),
        whatever rules the design was made with, so older designs are told
        what they lack."""
        return {}

    # -- retargeting ----------------------------------------------------------
    def retarget_problem(self, target) -> str | None:
        """Why this mechanism cannot be carried over to ``target``, or None."""
        return None

    def shrink(self, p: Mapping[str, float], factor: float) -> dict[str, float]:
        """Parameters moved towards the lower bounds by ``factor`` (1 keeps
        them), for a retargeted panel that overlaps or leaves its face; fixed
        parameters keep their value."""
        ranges = self.ranges()
        fixed = set(self.fixed_parameters(p))
        return {k: v if k in fixed else ranges[k][0] + factor * (v - ranges[k][0]) for k, v in p.items()}


class SeamTab(Mechanism):
    """A flap on ``site.face``'s edge towards ``site.edge``, lying on ``site.edge``.

    The common ground of the gluing tabs: the seam they sit on, how far the
    partner face reaches from it, and the single seam they close.
    """

    opening = False

    @cached_property
    def seam_length(self) -> float:
        return self.site.edge_length(self.site.face, self.site.edge)

    @cached_property
    def partner_depth(self) -> float:
        return self.site.edge_depth(self.site.edge, self.site.face)

    def seams(self) -> tuple[frozenset[str], ...]:
        return (frozenset((self.site.face, self.site.edge)),)


def mirror_x(outline: Outline, length: float) -> Outline:
    """Mirror an outline about x = length / 2, keeping it counter-clockwise."""
    pts = [(length - x, y) for x, y in outline.points]
    n = len(pts)
    # reversing the order keeps the orientation; edge i (i -> i+1) becomes the
    # edge between the mirrored points in reverse, with the same bulge.
    rev_pts = [pts[(-i) % n] for i in range(n)]
    rev_bulges = [outline.bulges[(-i - 1) % n] for i in range(n)]
    return Outline(tuple(rev_pts), tuple(rev_bulges))


def clean(points, bulges, tol: float) -> Outline:
    """Drop consecutive duplicate points (and the zero-length edges between)."""
    pts: list[tuple[float, float]] = []
    bls: list[float] = []
    for pt, b in zip(points, bulges):
        if pts and math.dist(pts[-1], pt) <= tol:
            bls[-1] = b  # the zero-length edge goes; the next edge keeps its bulge
            continue
        pts.append(pt)
        bls.append(b)
    while len(pts) > 1 and math.dist(pts[0], pts[-1]) <= tol:
        pts.pop()
        bls.pop()
    return Outline(tuple(pts), tuple(bls))


def crossings(pts, f, g, at: float) -> list[tuple[float, float]]:
    """Where the closed polygon ``pts`` crosses the level ``f = at``: the intervals
    of ``g``, for per-point values ``f`` and ``g`` of two linear functions (a
    closed panel's distances from two faces' planes, say)."""
    n = len(pts)
    vals = []
    for k in range(n):
        a, b = f[k] - at, f[(k + 1) % n] - at
        if (a > 0) != (b > 0):
            w = a / (a - b)
            vals.append(float(g[k] + (g[(k + 1) % n] - g[k]) * w))
    vals.sort()
    return [(vals[j], vals[j + 1]) for j in range(0, len(vals) - 1, 2)]
