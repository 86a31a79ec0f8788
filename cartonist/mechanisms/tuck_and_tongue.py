"""Tuck-and-tongue: a lid with a tuck, two dust flaps and an optional tongue.

The site is the lid face (a trunk face with exactly one crease, its hinge) and
the edge opposite that hinge, where the tuck hangs. With the hinge wall P, the
tuck-side wall O and the two side walls S1, S2, the panels are:

* **tuck** on the lid's edge towards O; it lands on the inside of O. Its
  corners are rounded and a short slit on each side of its crease lets it
  lock behind the dust-flap shoulders;
* two **dust flaps** on the side walls' edges towards the lid; they land under
  the lid. On the tuck side each has a straight shoulder, a 45 degree chamfer
  and a 15 degree taper; on the hinge side a 20 degree taper;
* **tongue** (absent when x4 = 0) on O's edge towards the lid: a rounded lock
  flap that folds over the closed lid.

Paper, Appendix (Fig. A.18), with d0 the lid width (tuck edge), d1 the lid
depth and d2 the height of wall O; this module's reading of the seven
parameters, each within the paper's range:

==========  ======  ===========================================  ===========
name        symbol  meaning                                      paper range
==========  ======  ===========================================  ===========
tuck_width  x0      width of the tuck                            [0, d0]
tuck_depth  x1      depth of the tuck down wall O                [0, d2]
dust_length x2      length of each dust flap's crease            [0, d1]
dust_depth  x3      reach of each dust flap under the lid        [0, d0]
tongue_width x4     width of the tongue (0: plain tuck end)      [0, d0]
tongue_depth x5     reach of the tongue over the lid             [0, d1]
tongue_radius x6    corner radius of the tongue                  [0, d2]
==========  ======  ===========================================  ===========

with x5 = x6 = 0 when x4 = 0. Extra constraints (documented equivalents of the
missing figure): the dust flaps clear each other (x3 < d0 / 2), the tuck is no
deeper than the lid (so it swings in under it), the tongue's radius fits it,
each dust flap keeps a free tip edge, and the dust flaps' relief on the tuck
side is wider than the band in which the tuck enters the box while the lid
closes (see :meth:`TuckAndTongue.tuck_path`), so rigid panels fold without
passing through each other.

Those are rules 1 (design.json version 1), kept so old files rebuild exactly.
Rules 2 (new designs) make the closure lock; with caliper ``t`` and
``g = 0.5 + t`` (the tuck clearance):

* the tuck is ``2 g`` to ``2 (g + 2)`` narrower than the lid and its depth range
  is ``t`` shallower;
* the dust flaps' crease stops ``front_relief`` short of the tuck wall and at
  least ``r = max(g, 1 + t)`` short of the hinge wall (``dust_length`` is the
  crease on the shorter side wall; where a retargeted lid's side edges differ, a
  rounded corner's shortened wall say, the longer wall's flap is longer by the
  difference, so both keep the same reliefs); the front relief lies in
  ``[r, r + 1]``, so the tuck fits in front of the shoulders
  with play and they close the lid corners; the flaps cover at least 85% of
  their edge (less only where two 1 mm reliefs leave less);
* **slit lock** (``slit_lock`` = 1): the tuck's crease starts ``s`` from the
  lid's side edge, ``s >= shoulder + chamfer + 1`` and ``s - clearance >=
  front relief + 1``, so each shoulder sits under its slit; the tuck slides
  past the shoulders while the lid closes (a designed contact, :class:`Zone`)
  and is caught behind them;
* **friction lock** (``friction_lock`` = 1, on by default where there is no
  slit lock): the tuck is full width for a short nub at each end of its
  crease, flush with the lid's side edges, so it presses on the side walls;
* **tongue lock**: the tongue hangs on the tuck wall (the paper's edge e_k,
  which meets the tuck's edge e_j) and folds over the lid; the lid has a slot
  (:class:`CutSpec`) ``tongue_width + 2 g`` long, ``tongue_depth -
  tongue_insert`` from the lid's front edge; the tongue's last
  ``tongue_insert`` mm pass through it and two barbs, each ``g + 1`` wider than
  the tongue, hold it there. The part through the slot keeps clear of the dust
  flaps under the lid.
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import TYPE_CHECKING, Iterable, Mapping

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - types only
    from cartonist.layout.plan import Planner

from cartonist.mechanisms.base import MIN_FEATURE, Mechanism, PanelSpec, Param, Role, Zone, clean, mirror_x, per_site
from cartonist.mechanisms.tongue_lock import FRONT_TAPER, REAR_TAPER, TongueLock
from cartonist.model.box import OPPOSITE, neighbours
from cartonist.model.outline import QUARTER_BULGE, Outline

_PHI = np.linspace(0.0, math.pi / 2, 181)[1:]  # lid angles from closed, for the tuck's path

#: rules 2: the dust flaps cover at least this fraction of their edge
COVERAGE = 0.85



class TuckAndTongue(TongueLock, Mechanism):
    """Tuck-and-tongue on lid ``site.face``; the tuck hangs towards ``site.edge``."""

    type = "tuck_and_tongue"
    label = "tuck-and-tongue"
    description = "a lid with a tuck, two dust flaps and an optional tongue"
    rank = 30
    roles = {
        "dust_flap": Role("dust flap", (0.494, 0.741, 0.463), flap=True),
        "tuck": Role("tuck", (0.898, 0.494, 0.306)),
        "tongue": Role("tongue", (0.839, 0.369, 0.541)),
    }
    opening = True
    synthesis = "opening"
    orients = True
    fold_late = True
    #: planning variants for retargeted cartons: the lid's dust flaps fold just
    #: before it closes, the tongue leans out of the lid's way, the tuck folds
    #: 15 degrees further past square
    plan_options = ("late_dust_flaps", "lean_tongue", "more_overfold")
    TONGUE = ("tongue_width", "tongue_depth", "tongue_radius")
    PARAMS = (
        Param("tuck_width", "x0", "width of the tuck (mm)"),
        Param("tuck_depth", "x1", "depth of the tuck (mm)"),
        Param("dust_length", "x2", "crease length of each dust flap (mm)"),
        Param("dust_depth", "x3", "reach of each dust flap under the lid (mm)"),
        Param("tongue_width", "x4", "width of the tongue; 0 for a plain tuck end (mm)"),
        Param("tongue_depth", "x5", "reach of the tongue over the lid (mm)"),
        Param("tongue_radius", "x6", "corner radius of the tongue (mm)"),
        Param("front_relief", "", "gap between the tuck wall and each dust flap's crease (mm)", since=2),
        Param("slit_lock", "", "1: slits let the tuck lock behind the dust-flap shoulders; 0: none", since=2),
        Param("friction_lock", "", "1: a nub at each end of the tuck's crease presses on the side walls", since=2),
        Param("tongue_insert", "", "how far the tongue reaches past its slot; 0 without a tongue (mm)", since=2),
    )
    #: rules 2 switches: part of the topology, kept by optimizers
    SWITCHES = ("slit_lock", "friction_lock")

    # -- site geometry ---------------------------------------------------
    @cached_property
    def lid(self) -> str:
        return self.site.face

    @cached_property
    def tuck_wall(self) -> str:
        return self.site.wall(self.lid, self.site.edge)

    @cached_property
    def hinge_wall(self) -> str:
        return self.site.wall(self.lid, OPPOSITE[self.site.edge])

    @cached_property
    def side_walls(self) -> tuple[str, str]:
        s = [self.site.wall(self.lid, f) for f in neighbours(self.lid)
             if f not in (self.site.edge, OPPOSITE[self.site.edge])]
        return s[0], s[1]

    @cached_property
    def d0(self) -> float:
        return self.site.edge_length(self.lid, self.tuck_wall)

    @cached_property
    def d1(self) -> float:
        return self.site.edge_depth(self.lid, self.tuck_wall)

    @cached_property
    def d2(self) -> float:
        return self.site.edge_depth(self.tuck_wall, self.lid)

    # -- derived details -------------------------------------------------
    @property
    def v2(self) -> bool:
        """Rules 2 or later: the locking geometry."""
        return self.site.rules >= 2

    @property
    def gap(self) -> float:
        """Rules 2: the tuck clearance per side, 0.5 mm + caliper."""
        return 0.5 + self.site.caliper

    @property
    def min_relief(self) -> float:
        """Rules 2: the least relief at either end of a dust flap's crease: the
        tuck clearance, and at least a 1 mm knife once the board moves the wall's
        edge by its caliper."""
        return max(self.gap, MIN_FEATURE + self.site.caliper)

    def _clearance(self, p) -> float:
        return (self.d0 - p["tuck_width"]) / 2

    def _shoulder(self, p) -> float:
        if self.v2:
            return min(6.35, max(MIN_FEATURE, 0.25 * p["dust_depth"]))
        return min(6.35, 0.25 * p["dust_depth"])

    def _chamfer(self, p) -> float:
        if self.v2:
            return min(3.0, max(MIN_FEATURE, 0.12 * p["dust_depth"]))
        return min(3.0, 0.1 * p["dust_depth"])

    def _slit(self, p) -> float:
        """Distance from the lid's side edge to where the tuck's crease starts."""
        c = self._clearance(p)
        if self.v2:
            if p["slit_lock"] < 0.5:
                return 0.0 if p["friction_lock"] >= 0.5 else c
            return max(self._shoulder(p) + self._chamfer(p) + 1.0, c + p["front_relief"] + 1.0,
                       self._shoulder(p) + 2.0)
        return max(c, min(self._shoulder(p) + 2.0, 0.15 * self.d0))

    def lock_zone(self, p) -> float:
        """Rules 2: how far from each side wall the tuck may slide past a dust-flap shoulder."""
        return self._shoulder(p) + self._chamfer(p) + 1.0

    def _nub(self, p) -> tuple[float, float]:
        """Rules 2 friction nub: its length down the tuck from the crease, and the step back to the clearance."""
        return min(4.0, max(MIN_FEATURE, 0.15 * p["tuck_depth"])), max(self._clearance(p), MIN_FEATURE)

    def _rear_relief(self, p, ell: float) -> float:
        return ell - p["front_relief"] - self.dust_crease(p, ell)

    def dust_crease(self, p, ell: float) -> float:
        """Rules 2: the crease length of the dust flap on a side wall whose edge is
        ``ell`` long: ``dust_length`` on the shorter side wall, and longer by the
        difference on a longer one, so both flaps keep the same reliefs (the two
        are equal on a box)."""
        extra = ell - min(self.side_lengths)
        return p["dust_length"] + (extra if extra > 1e-9 * self.site.dims.largest else 0.0)

    def coverage(self, ell: float) -> float:
        """Rules 2: the least fraction of its edge a dust flap covers."""
        return min(COVERAGE, 1.0 - 2 * self.min_relief / ell) if ell > 0 else COVERAGE

    @cached_property
    def side_lengths(self) -> tuple[float, float]:
        """Lengths of the side walls' edges the dust flaps hang on (d1 on a box)."""
        a, b = self.side_walls
        return self.site.edge_length(a, self.lid), self.site.edge_length(b, self.lid)

    def _relief(self, p, wall_length: float | None = None) -> float:
        """Gap at each end of a dust flap's crease (rules 2: at its tuck end); the
        smallest over both walls by default."""
        if self.v2:
            return p["front_relief"]
        ell = min(self.side_lengths) if wall_length is None else wall_length
        return (ell - p["dust_length"]) / 2

    # -- folding ---------------------------------------------------------
    @cached_property
    def tuck_lean(self) -> float:
        """Degrees the tuck wall leans in over the cavity from square to the lid
        (0 on a box, a frustum's lean on a frustum; negative when it leans out)."""
        lean = self.site.geometry.dihedral(self.lid, self.tuck_wall) - 90.0
        return 0.0 if abs(lean) < 1e-9 else lean  # a box's square walls give exactly today's numbers

    def tuck_overfold(self, p) -> float:
        """Degrees past square the tuck is folded while the lid closes.

        Rigid panels cannot flex, so the tuck is pre-folded to 90 + delta with
        delta = atan(tuck depth / lid depth) + 3 degrees; its tip then stays
        inside the wall while the lid swings shut, and it settles back to
        square afterwards. A wall that leans in (:attr:`tuck_lean`) meets the
        closing tuck that much sooner, so delta grows by the lean: measured
        from the lid, the tuck swings down as it does beside a square wall.
        """
        return math.degrees(math.atan2(p["tuck_depth"], self.d1)) + 3.0 + max(0.0, self.tuck_lean)

    def tuck_path(self, p) -> tuple[float, float]:
        """Where the over-folded tuck crosses the lid plane while the lid closes.

        Returns ``(nearest, farthest)``: the least distance inside the tuck
        wall's plane of the tuck below the lid plane, and the farthest the
        tuck crosses the lid plane from the wall, over the lid angles at which
        the tuck reaches below it. The dust flaps must keep clear of the band
        up to ``farthest`` and ``nearest`` must not be negative (the tuck would
        cut the wall). The wall may lean (:attr:`tuck_lean`): with the lid
        open by phi, its front edge is ``b (cos lean - cos(phi - lean))``
        inside the wall's plane.
        """
        t, b = p["tuck_depth"], self.d1
        delta = math.radians(self.tuck_overfold(p))
        lean = math.radians(self.tuck_lean)
        phi = _PHI
        ca = np.cos(delta - lean - phi)  # the tuck's slope down from the lid plane
        s = b * np.sin(phi) / np.where(ca > 1e-9, ca, np.nan)
        ok = np.isfinite(s) & (s <= t)
        if not ok.any():
            return 0.0, 0.0
        yc = b * (1 - np.cos(phi)) + b * np.sin(phi) * np.tan(delta - lean - phi)  # along the lid plane
        # the tip, while below the plane, and the crossing, inside the (leaning) wall's plane
        tip = b * (np.cos(lean) - np.cos(phi - lean)) + t * np.sin(delta - phi)
        below = b * np.sin(phi) < t * ca
        cross = yc * np.cos(lean)
        return float(min(cross[ok].min(), tip[below].min() if below.any() else 0.0)), float(yc[ok].max())

    # -- plug-in rules -----------------------------------------------------
    @classmethod
    def opening_edges(cls, face: str, hinge: str) -> tuple[str, ...]:
        """The tuck hangs on the edge opposite the lid's hinge."""
        return (OPPOSITE[hinge],)

    def placement_problems(self, creases: Iterable[frozenset[str]]) -> list[str]:
        hinge = OPPOSITE[self.site.edge]
        if frozenset((self.lid, hinge)) not in set(creases):
            return [f"the lid's hinge (towards {hinge}) must be its crease"]
        return []

    def topology_tag(self, p: Mapping[str, float]) -> str:
        tag = "+tongue" if p.get("tongue_width", 0.0) > 0 else ""
        if "slit_lock" in p:
            tag += ("+slit" if p["slit_lock"] >= 0.5 else "") + ("+nub" if p["friction_lock"] >= 0.5 else "")
        return tag

    def fixed_parameters(self, p: Mapping[str, float]) -> tuple[str, ...]:
        switches = self.SWITCHES if "slit_lock" in p else ()
        tongue = (*self.TONGUE, "tongue_insert") if "tongue_insert" in p else self.TONGUE
        return (tongue if p.get("tongue_width", 0.0) <= 0 else ()) + switches

    def _lid_panel(self, plan: "Planner") -> int:
        return plan.trunk_panel(self.lid)

    def plan_start(self, plan: "Planner", index: int) -> None:
        if self._lid_panel(plan) == plan.root:  # a bottom lid: its tuck stands up before its wall arrives
            for i in plan.panels_of(index, "tuck"):
                plan.fold_to_angle(f"tuck on {plan.panels[plan.root].name}", self.step_kind, [i])

    def owned_faces(self, plan: "Planner", index: int) -> tuple[int, ...]:
        lid = self._lid_panel(plan)
        return () if lid == plan.root else (lid,)

    def plan_fold(self, plan: "Planner", index: int, panel: int) -> tuple[int, ...]:
        """The lid closes last: its tuck is folded past square (:meth:`tuck_overfold`)
        so its tip clears the wall it slides down, the lid closes over the dust
        flaps, the tuck settles back to square, and the tongue folds over the lid."""
        panels, kind = plan.panels, self.step_kind
        name = panels[panel].name
        plan.prefold(panel)
        if plan.option("late_dust_flaps"):  # the lid's dust flaps fold last, just before it closes
            plan.fold_to_angle(f"dust flaps under {name}", kind, plan.panels_of(index, "dust_flap"))
        params = plan.design.mechanisms[index].param_dict
        delta = self.tuck_overfold(params) + (15.0 if plan.option("more_overfold") else 0.0)
        tuck = plan.on(panel, "tuck")
        square = panels[tuck[0]].fold_angle
        tongue = plan.panels_of(index, "tongue")
        lean = -45.0 if plan.option("lean_tongue") and tongue else 0.0
        if lean:
            plan.add(f"tongue leans out of {name}'s way", kind, tongue, 0.0, lean)
        plan.add(f"tuck on {name} (past square)", kind, tuck, 0.0, square + delta)
        plan.add(f"close {name}", "trunk", [panel], 0.0, panels[panel].fold_angle)
        plan.add(f"tuck into {panels[tuck[0]].face}", kind, tuck, square + delta, square)
        for i in tongue:
            plan.add(f"tongue over {name}", kind, [i], lean, panels[i].fold_angle)
        plan.fold_flaps(panel, False)
        return (panel,)

    def plan_end(self, plan: "Planner", index: int) -> None:
        if self._lid_panel(plan) == plan.root:
            for i in plan.panels_of(index, "tongue"):
                plan.fold_to_angle(f"tongue over {plan.panels[plan.root].name}", self.step_kind, [i])

    def folds_itself(self, plan: "Planner", panel: int) -> bool:
        p = plan.panels[panel]
        return p.role == "dust_flap" and plan.option("late_dust_flaps") and p.face != plan.panels[plan.root].face

    def rides_in(self, plan: "Planner", panel: int) -> bool | None:
        # a bottom lid's dust flaps slide in within the lid's plane, so they end inside it
        p = plan.panels[panel]
        return True if p.role == "dust_flap" and p.face == plan.panels[plan.root].face else None

    # -- declarations ----------------------------------------------------
    def ranges(self) -> dict[str, tuple[float, float]]:
        d0, d1, d2 = self.d0, self.d1, self.d2
        m = min(d1, d2)
        ell = min(self.side_lengths)
        if not self.v2:
            return {
                "tuck_width": (d0 - 2 * min(3.0, 0.1 * d0), d0 - 2 * min(0.5, 0.02 * d0)),
                "tuck_depth": (max(MIN_FEATURE, min(10.0, 0.25 * m)), min(0.8 * m, 40.0)),
                "dust_length": (0.5 * ell, ell - 2 * min(1.5, 0.05 * ell)),
                "dust_depth": (max(MIN_FEATURE, min(8.0, 0.2 * d0)), 0.5 * d0 - min(1.0, 0.02 * d0)),
                "tongue_width": (0.0, 0.7 * d0),
                "tongue_depth": (0.0, 0.5 * d1),
                "tongue_radius": (0.0, min(0.35 * d0, 0.5 * d1, d2)),
            }
        g, t, rmin = self.gap, self.site.caliper, self.min_relief
        deep = min(0.8 * m, 40.0) - t
        return {
            "tuck_width": (d0 - 2 * (g + min(2.0, 0.05 * d0)), d0 - 2 * g),
            "tuck_depth": (min(max(MIN_FEATURE, min(10.0, 0.25 * m)), deep), deep),
            "dust_length": (self.coverage(ell) * ell, ell - 2 * rmin),
            "dust_depth": (max(3.5, min(8.0, 0.2 * d0)), 0.5 * d0 - min(1.0, 0.02 * d0)),
            "tongue_width": (0.0, 0.7 * d0),
            "tongue_depth": (0.0, 0.5 * d1),
            "tongue_radius": (0.0, min(0.35 * d0, 0.5 * d1, d2)),
            "front_relief": (rmin, max(rmin, min(rmin + 1.0, (1 - self.coverage(ell)) * ell - rmin))),
            "slit_lock": (0.0, 1.0),
            "friction_lock": (0.0, 1.0),
            "tongue_insert": (0.0, 0.25 * d1),
        }

    @cached_property
    def slit_fits(self) -> bool:
        """Rules 2: whether the lid is wide enough for a slit lock (the tuck's
        crease still longer than half the lid with the smallest dust flaps)."""
        r = self._ranges()
        p = {"dust_depth": r["dust_depth"][0], "tuck_width": r["tuck_width"][1], "front_relief": r["front_relief"][0],
             "slit_lock": 1.0, "friction_lock": 0.0}
        return self.d0 - 2 * self._slit(p) >= 0.5 * self.d0 + 1e-6 * self.d0

    def draw(self, rng):
        p = super().draw(rng)
        if rng.random() < 0.5:  # "sometimes a tongue": a plain tuck end otherwise
            p["tongue_width"] = p["tongue_depth"] = p["tongue_radius"] = 0.0
            if self.v2:
                p["tongue_insert"] = 0.0
        else:
            lo = 0.2 * self.d0
            p["tongue_width"] = float(lo + (p["tongue_width"] / (0.7 * self.d0)) * (0.7 * self.d0 - lo))
        if self.v2:  # the slit lock where it fits, else the friction lock
            p["slit_lock"] = 1.0 if self.slit_fits else 0.0
            p["friction_lock"] = 1.0 - p["slit_lock"]
            if p["tongue_width"] > 0:
                self._draw_tongue(p, rng)
        return p

    def _swing(self, p, far: float) -> float:
        """How far the tuck's swing stays within what the dust flaps allow (>= 0 holds)."""
        if not self.v2:
            return self._relief(p) - far - min(0.5, 0.02 * self.d1)
        # the tuck may slide past the shoulders (a designed contact), no further
        return p["front_relief"] + self._chamfer(p) - far

    def constraints(self, p: Mapping[str, float]) -> dict[str, float]:
        near, far = self.tuck_path(p)
        key = "tuck passes the dust flaps at their shoulders only" if self.v2 else "tuck swings in clear of the dust flaps"
        out = {key: self._swing(p, far), "tuck tip stays inside the wall": near}
        out.update(self._plain_constraints(p))
        return out

    def _valid(self, p: Mapping[str, float], tol: float) -> bool:
        # the tuck's path is the costly part: only drawn parameters that meet the rest get there
        if any(v < -tol for v in self._plain_constraints(p).values()):
            return False
        near, far = self.tuck_path(p)
        return self._swing(p, far) >= -tol and near >= -tol

    def _plain_constraints(self, p: Mapping[str, float]) -> dict[str, float]:
        """Every constraint but the two on the tuck's path."""
        d0, d1 = self.d0, self.d1
        x3 = p["dust_depth"]
        sh, ch = self._shoulder(p), self._chamfer(p)
        r = self._relief(p)
        front = r + ch + (x3 - sh - ch) * FRONT_TAPER
        has_tongue = p["tongue_width"] > 0
        ell = min(self.side_lengths)
        if self.v2:
            rear = min(self._rear_relief(p, e) for e in self.side_lengths) + x3 * REAR_TAPER
            tip = max(MIN_FEATURE, 0.1 * ell)
        else:
            rear = r + x3 * REAR_TAPER
            tip = 0.1 * ell
        out = {
            "dust flaps clear each other": 0.5 * d0 - x3 - 1e-3 * d0,
            "tuck no deeper than the lid": d1 - p["tuck_depth"],
            "dust flap keeps a tip": (ell - front - rear) - tip,
        }
        if not self.v2 or p["slit_lock"] >= 0.5:
            out["tuck crease longer than half the lid"] = (d0 - 2 * self._slit(p)) - 0.5 * d0
        if self.v2:
            out.update(self._lock_constraints(p))
        if has_tongue and self.v2:
            out["tongue wide enough"] = p["tongue_width"] - 0.2 * d0
            out["tongue radius fits width"] = 0.45 * p["tongue_width"] - p["tongue_radius"]
            out.update(self._tongue_constraints(p))
        elif has_tongue:
            out["tongue wide enough"] = p["tongue_width"] - 0.2 * d0
            out["tongue deep enough"] = p["tongue_depth"] - max(MIN_FEATURE, min(3.0, 0.1 * d1))
            out["tongue radius fits width"] = 0.45 * p["tongue_width"] - p["tongue_radius"]
            out["tongue radius fits depth"] = 0.9 * p["tongue_depth"] - p["tongue_radius"]
        else:
            out["x5 = 0 if x4 = 0"] = -abs(p["tongue_depth"])
            out["x6 = 0 if x4 = 0"] = -abs(p["tongue_radius"])
            if self.v2:
                out["no insert without a tongue"] = -abs(p["tongue_insert"])
        return out

    def _lock_constraints(self, p: Mapping[str, float]) -> dict[str, float]:
        """Rules 2: the reliefs, the switches and the knife lengths of tuck and dust flaps."""
        t_depth, rt = p["tuck_depth"], self._tuck_radius(p)
        out = {
            "hinge-side relief >= 0.5 mm + caliper": min(self._rear_relief(p, e) for e in self.side_lengths)
            - self.min_relief,
            "dust flap's taper at least 1 mm": p["dust_depth"] - self._shoulder(p) - self._chamfer(p) - MIN_FEATURE,
            "slit_lock is 0 or 1": -min(abs(p["slit_lock"]), abs(1.0 - p["slit_lock"])),
            "friction_lock is 0 or 1": -min(abs(p["friction_lock"]), abs(1.0 - p["friction_lock"])),
            "tuck corner arcs at least 1 mm": rt * math.pi / 2 - MIN_FEATURE,
        }
        if p["friction_lock"] >= 0.5:
            n_len, step = self._nub(p)
            out["friction nubs fit the tuck's sides"] = t_depth - rt - n_len - step - MIN_FEATURE
        else:
            out["tuck's sides at least 1 mm"] = t_depth - rt - MIN_FEATURE
            if p["slit_lock"] < 0.5:  # the lid's edge beside the tuck is a knife of its own
                out["1 mm of lid edge beside the tuck"] = self._clearance(p) - MIN_FEATURE
        return out

    def seams(self) -> tuple[frozenset[str], ...]:
        return tuple(frozenset((self.lid, w)) for w in (self.tuck_wall, *self.side_walls))

    def panels(self, p: Mapping[str, float]) -> tuple[PanelSpec, ...]:
        tol = 1e-9 * self.site.dims.largest
        out = [self._tuck_panel(p, tol)]
        # dust flaps: on each side wall's edge towards the lid, local x along that edge
        x3 = p["dust_depth"]
        sh, ch = self._shoulder(p), self._chamfer(p)
        for wall, ell in zip(self.side_walls, self.side_lengths):
            r = self._relief(p, ell)
            r_rear = self._rear_relief(p, ell) if self.v2 else r
            tip_front = r + ch + (x3 - sh - ch) * FRONT_TAPER
            tip_rear = ell - r_rear - x3 * REAR_TAPER
            # canonical form: the tuck side at x = 0
            flap = Outline(((r, 0.0), (ell - r_rear, 0.0), (tip_rear, x3), (tip_front, x3), (r + ch, sh + ch), (r, sh)))
            x0_face, _ = self.site.edge_end_faces(wall, self.lid)
            mirrored = x0_face == self.hinge_wall
            local = mirror_x(flap, ell) if mirrored else flap
            hinge = (r_rear, ell - r) if mirrored else (r, ell - r_rear)
            # the shoulder, and the board's play beyond it, may flex as the tuck slides past
            zones = (Zone("shoulder", self.tuck_wall, -math.inf, r + ch + self.gap, contact=("tuck",),
                          reach=ch + self.gap + 1.0),) if self.v2 else ()
            out.append(PanelSpec("dust_flap", (wall, self.lid), self.lid, local, hinge, side="inside", zones=zones))
        # tongue: on the tuck wall's edge towards the lid, over the closed lid
        w = p["tongue_width"]
        if w > 0:
            out.append(self._tongue_panel(p, tol))
        return tuple(out)

    def _tuck_panel(self, p: Mapping[str, float], tol: float) -> PanelSpec:
        """The tuck, on the lid's edge towards the tuck wall, local x in [0, d0]."""
        d0 = self.d0
        c = self._clearance(p)
        s = self._slit(p)
        t = p["tuck_depth"]
        rt = self._tuck_radius(p)
        arc = QUARTER_BULGE if rt > 0 else 0.0
        if self.v2 and p["friction_lock"] >= 0.5:  # full width for a nub at each end of the crease
            n_len, step = self._nub(p)
            pts = [(0.0, 0.0), (s, 0.0), (d0 - s, 0.0), (d0, 0.0), (d0, n_len), (d0 - c, n_len + step),
                   (d0 - c, t - rt), (d0 - c - rt, t), (c + rt, t), (c, t - rt), (c, n_len + step), (0.0, n_len)]
            bulges = [0.0] * 6 + [arc, 0.0, arc, 0.0, 0.0, 0.0]
        else:
            pts = [(c, 0.0), (s, 0.0), (d0 - s, 0.0), (d0 - c, 0.0), (d0 - c, t - rt),
                   (d0 - c - rt, t), (c + rt, t), (c, t - rt)]
            bulges = [0.0, 0.0, 0.0, 0.0, arc, 0.0, arc, 0.0]
        tuck = clean(pts, bulges, tol)
        zones: tuple[Zone, ...] = ()
        if self.v2:
            zones = tuple(Zone("tuck end", wall, -math.inf, z, contact=("dust_flap",), reach=z + 1.0)
                          for wall, z in zip(self.side_walls, self._tuck_end_zones(p)))
        return PanelSpec("tuck", (self.lid, self.tuck_wall), self.tuck_wall, tuck, (s, d0 - s), side="inside",
                         zones=zones)

    def _tuck_end_zones(self, p: Mapping[str, float]) -> tuple[float, float]:
        """Rules 2: per side wall, how far from its plane the closed tuck's end may
        touch a dust flap: :meth:`lock_zone`, plus how much farther from that plane
        the tuck's tip lies than its crease where the side wall leans in over the
        tuck (0 on a box), so the band reaches the tip as beside a square wall."""
        z = self.lock_zone(p)
        out = [z + p["tuck_depth"] * drift if drift > 1e-9 else z for drift in self._drifts()]
        return out[0], out[1]

    @per_site
    def _drifts(self) -> tuple[float, ...]:
        """Per side wall, how many mm farther from its plane the closed tuck lies per mm down it."""
        geometry = self.site.geometry
        a, b = geometry.edge(self.tuck_wall, self.lid)
        down = np.cross(geometry.normal(self.tuck_wall), (b - a) / np.linalg.norm(b - a))  # the closed tuck, away from the lid
        return tuple(-float(down @ geometry.normal(wall)) for wall in self.side_walls)

    def _tongue_panel(self, p: Mapping[str, float], tol: float) -> PanelSpec:
        """The tongue, on the tuck wall's edge towards the lid, over the closed lid."""
        w = p["tongue_width"]
        m = (self.d0 - w) / 2
        dt = p["tongue_depth"]
        rr = p["tongue_radius"]
        b = QUARTER_BULGE if rr > 0 else 0.0
        if not self.v2:
            tongue = clean(
                [(m, 0.0), (m + w, 0.0), (m + w, dt - rr), (m + w - rr, dt), (m + rr, dt), (m, dt - rr)],
                [0.0, 0.0, b, 0.0, b, 0.0],
                tol,
            )
            return PanelSpec("tongue", (self.tuck_wall, self.lid), self.lid, tongue, (m, m + w), side="outside")
        return self._barbed_tongue(p, tol)

    # -- checks ----------------------------------------------------------
    def lock_checks(self, view) -> dict[str, list[str]]:
        from cartonist.mechanisms.tuck_checks import tuck_checks

        return tuck_checks(self, view)
