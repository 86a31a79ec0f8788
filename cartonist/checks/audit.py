"""The audit every design must pass: design, flat, closed, folding and lock checks.

``audit(pattern)`` returns an :class:`AuditReport`; ``report.ok`` is True when
every check passes. The tolerance is relative: 1e-6 of the largest box
dimension for lengths, its square for areas.

Each check belongs to the geometry rules that introduced it
(:attr:`Check.since`; :data:`cartonist.mechanisms.RULES`). Every check runs
on every design, but a design is judged (``ok``) by the checks of the rules it
was made with: a design.json version 1 file (rules 1) still passes, and
:attr:`AuditReport.newer_failures` lists what it fails under today's rules and
why, without rewriting it. The rules 2 checks: each lock engages (each
mechanism's :meth:`~cartonist.mechanisms.Mechanism.lock_checks`, and every
tongue through its slot), glue laps lie inside unless asked outside, and no
knife segment is shorter than 1 mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cartonist.layout.build import as_pattern
from cartonist.layout.pattern import Pattern
from cartonist.mechanisms import RULES
from cartonist.model.outline import is_simple
from cartonist.model.transforms import apply


@dataclass(frozen=True)
class Check:
    name: str
    ok: bool
    detail: str = ""
    #: the geometry rules that introduced the check
    since: int = 1


@dataclass(frozen=True)
class AuditReport:
    checks: tuple[Check, ...]
    #: the rules the audited design was made with: the checks it is judged by
    rules: int = RULES

    @property
    def ok(self) -> bool:
        """Every check of the design's rules passes."""
        return all(c.ok for c in self.checks if c.since <= self.rules)

    @property
    def failed(self) -> tuple[Check, ...]:
        """The failed checks of the design's rules."""
        return tuple(c for c in self.checks if not c.ok and c.since <= self.rules)

    @property
    def newer_failures(self) -> tuple[Check, ...]:
        """The checks of rules newer than the design's that it fails: what an
        older design lacks today."""
        return tuple(c for c in self.checks if not c.ok and c.since > self.rules)

    @property
    def ok_today(self) -> bool:
        """Every check passes, today's rules included."""
        return all(c.ok for c in self.checks)

    @property
    def failure_summary(self) -> str:
        """The failed checks on one line: ``name (detail); ...``."""
        return "; ".join(f"{c.name} ({c.detail})" for c in self.failed)

    def __str__(self) -> str:
        def mark(c: Check) -> str:
            if c.ok:
                return "PASS"
            return "FAIL" if c.since <= self.rules else f"FAIL (rules {c.since})"

        return "\n".join(f"{mark(c)}  {c.name}" + (f": {c.detail}" if c.detail else "") for c in self.checks)


def _check(name: str, problems: list[str], since: int = 1) -> Check:
    return Check(name, not problems, "; ".join(problems[:5]) + (f" (+{len(problems) - 5} more)" if len(problems) > 5 else ""),
                 since)


def check_design(pattern: Pattern) -> list[Check]:
    probs = pattern.design.problems()
    seams = [p for p in probs if p.startswith("seam") or "opening" in p]
    other = [p for p in probs if p not in seams]
    return [_check("design: parameters in range and constraints hold", other),
            _check("seams: every sealing pair closed by exactly one mechanism, one opening at least", seams)]


def check_flat(pattern: Pattern) -> list[Check]:
    from cartonist.layout.overlap import flat_overlaps

    tol = pattern.tol
    out = []
    simple = [p.name for i, p in enumerate(pattern.panels) if not is_simple(pattern.panel_outline(i, 8), tol)]
    ccw = [p.name for i, p in enumerate(pattern.panels) if pattern.panel_area(i) <= tol * tol]
    out.append(_check("flat: panels are simple polygons", simple))
    out.append(_check("flat: panels are counter-clockwise from the printed side", ccw))
    overlaps = [f"{pattern.panels[i].name} & {pattern.panels[j].name} ({a:.3g} mm2)" for i, j, a in flat_overlaps(pattern)]
    out.append(_check("flat: no two panels overlap (OCC)", overlaps))
    out.append(_check("flat: Poisson layout is consistent",
                      [] if pattern.layout_residual <= tol else [f"residual {pattern.layout_residual:.3g} mm"]))
    # adjacency: parent and child share exactly their crease (plus slits on its line)
    loops = [p.vertices for p in pattern.panels]
    edge_sets = [{frozenset((lp[k], lp[(k + 1) % len(lp)])) for k in range(len(lp))} for lp in loops]
    bad = []
    v = pattern.vertices
    for i, p in enumerate(pattern.panels):
        if p.parent is None or p.crease is None:
            continue
        a, b = p.crease
        par = loops[p.parent]
        own = loops[i]
        if not any(par[k] == a and par[(k + 1) % len(par)] == b for k in range(len(par))):
            bad.append(f"{p.name}: crease is not an edge of {pattern.panels[p.parent].name}")
        if not any(own[k] == b and own[(k + 1) % len(own)] == a for k in range(len(own))):
            bad.append(f"{p.name}: crease is not one of its own edges")
    for i in range(len(loops)):
        for j in range(i + 1, len(loops)):
            common = edge_sets[i] & edge_sets[j]
            if not common:
                continue
            pi, pj = pattern.panels[i], pattern.panels[j]
            if pi.parent == j or pj.parent == i:
                child = pi if pi.parent == j else pj
                assert child.crease is not None  # it hangs on the other
                a, b = child.crease
                d = v[b] - v[a]
                d = d / np.hypot(*d)
                for e in common:
                    if e == frozenset(child.crease):
                        continue
                    for w in e:  # a slit must lie on the crease line
                        off = v[w] - v[a]
                        if abs(off[0] * d[1] - off[1] * d[0]) > tol:
                            bad.append(f"{pi.name} & {pj.name} share an edge off their crease")
            elif not any({i, j} == {c[2], c[3]} for c in pattern.closures):
                bad.append(f"{pi.name} & {pj.name} share an edge but no crease")
    out.append(_check("flat: adjacent panels share exactly their crease", bad))
    return out


def check_closed(pattern: Pattern) -> list[Check]:
    from cartonist.kernel.occ import area as occ_area
    from cartonist.kernel.occ import face_from_outline, uncovered_area

    solid = pattern.solid
    tol = pattern.tol
    off_face, orient, rigid = [], [], []
    per_face: dict[str, list[int]] = {f: [] for f in solid.names}
    all_pts = []
    for i, p in enumerate(pattern.panels):
        m = pattern.motions[i]
        r = m[:3, :3]
        if np.abs(r.T @ r - np.eye(3)).max() > 1e-9 or abs(np.linalg.det(r) - 1) > 1e-9:
            rigid.append(p.name)
        if not solid.has(p.face):
            off_face.append(f"{p.name} (on {p.face}, which the target lacks)")
            continue
        origin, u, w, n = solid.frame(p.face)
        if np.abs(r[:, 2] - n * _printed_sign(pattern, i)).max() > 1e-9:
            orient.append(p.name)
        pts = apply(m, pattern.panel_outline(i, 16))
        all_pts.append(pts)
        if not all(solid.contains_point_on_face(p.face, q, tol) for q in pts):
            off_face.append(f"{p.name} (on {p.face})")
        per_face[p.face].append(i)
    out = [
        _check("closed: panel motions are rigid", rigid),
        _check("closed: every panel lies on its target face, inside its outline", off_face),
        _check("closed: printed side of every panel faces outward (unless folded back over)", orient),
    ]
    trunk_bad = []
    for i, p in enumerate(pattern.panels):
        if not p.is_trunk or not solid.has(p.face):
            continue
        got = apply(pattern.motions[i], pattern.panel_points(i))
        want = solid.face(p.face)
        if (any(np.linalg.norm(got - c, axis=1).min() > tol for c in want)
                or any(np.linalg.norm(want - g, axis=1).min() > tol and not solid.contains_point_on_face(p.face, g, tol)
                       for g in got)):
            trunk_bad.append(p.name)
    out.append(_check("closed: each trunk face coincides with its target face", trunk_bad))
    open_closures = []
    for a, b, i, j in pattern.closures:
        seg_i = apply(pattern.motions[i], pattern.vertices[[a, b]])
        seg_j = apply(pattern.motions[j], pattern.vertices[[a, b]])
        rel = seg_j - seg_i
        if pattern.caliper > 0:  # stacked boards: the two edges on one line across the stack, 2 t apart at most
            along = (seg_i[1] - seg_i[0]) / np.linalg.norm(seg_i[1] - seg_i[0])
            normal = np.asarray(pattern.motions[i], float)[:3, 2]
            off = rel @ normal
            rel = rel - np.outer(rel @ along, along) - np.outer(off, normal)  # what is left within the faces' plane
            is_open = np.abs(off).max() > 2 * pattern.caliper + tol
        else:
            is_open = False
        if is_open or np.abs(rel).max() > tol:
            open_closures.append(f"{pattern.panels[i].name} / {pattern.panels[j].name}")
    out.append(_check("closed: closure creases (panels joined without hanging on each other) meet", open_closures))
    uncovered = []
    for f in solid.names:
        if f in pattern.design.open_faces:
            continue  # an open container: only the faces that remain are checked
        origin, u, w, n = solid.frame(f)
        target = face_from_outline(solid.polygon_2d(f), (0,) * len(solid.face(f)))
        faces = []
        for i in per_face[f]:
            pts3 = apply(pattern.motions[i], pattern.panel_points(i)) - origin
            faces.append(face_from_outline(np.column_stack([pts3 @ u, pts3 @ w]), pattern.panels[i].bulges))
        gap = uncovered_area(target, faces)
        if gap > max(tol * tol, 1e-9 * solid.size ** 2):
            uncovered.append(f"{f}: {gap:.3g} mm2 uncovered of {occ_area(target):.6g}")
    out.append(_check("closed: the panels on each face cover it completely", uncovered))
    lo_want, hi_want = solid.bbox
    if pattern.design.open_faces:  # the rim of an open container bounds it
        kept = [c for f, c in zip(solid.names, solid.corners) if f not in pattern.design.open_faces]
        lo_want, hi_want = np.vstack(kept).min(axis=0), np.vstack(kept).max(axis=0)
    pts = np.vstack(all_pts) if all_pts else np.zeros((1, 3))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    size = " x ".join(f"{x:g}" for x in np.round(hi_want - lo_want, 6))
    bbox = [] if (np.abs(lo - lo_want).max() <= tol and np.abs(hi - hi_want).max() <= tol) else [
        f"folded bounding box {np.round(lo, 6).tolist()}..{np.round(hi, 6).tolist()}"]
    out.append(_check(f"closed: folded bounding box is {size} mm", bbox))
    return out


def _printed_sign(pattern: Pattern, i: int) -> int:
    """+1 when panel i shows its printed side outward, -1 when a fold of 180
    degrees on its way from the root turned it over (a gusset laid back flat)."""
    sign = 1
    p = pattern.panels[i]
    while p.parent is not None:
        if abs(abs(p.fold_angle) - 180.0) < 1e-9:
            sign = -sign
        p = pattern.panels[p.parent]
    return sign


def check_folding(pattern: Pattern, contacts: list | None = None) -> list[Check]:
    """The folding sequence is collision-free and puts every panel where it works.

    ``contacts``, when given, receives the designed contacts the collision
    check let pass."""
    from cartonist.layout.collide import collision_scan
    from cartonist.layout.folding import folding_sequence
    from cartonist.layout.stacking import misplaced_panels

    seq = folding_sequence(pattern)
    hit, met = collision_scan(seq)  # as the design's rules test it
    if contacts is not None:
        contacts.extend(met)
    fine = hit if pattern.design.rules >= 2 else collision_scan(seq, corners=True)[0]
    corner = [str(fine)] if fine is not None and fine.how == "corner" else []
    return [
        _check("folding: no two panels pass through each other", [str(hit)] if hit else []),
        _check("folding: no corner of a board passes through another between samples", corner, 2),
        _check("folding: tucks and dust flaps end inside, tongues outside", misplaced_panels(seq)),
    ]


def check_locks(pattern: Pattern, contacts=()) -> list[Check]:
    """Rules 2 checks: every mechanism's own lock checks, tongues through their
    slots, glue laps inside unless asked outside, no knife shorter than 1 mm."""
    from cartonist.checks.knives import MIN_KNIFE, short_knives
    from cartonist.checks.locks import LockView, slot_checks
    from cartonist.layout.folding import folding_sequence

    named: dict[str, list[str]] = {}
    slots: list[str] = []
    laps: list[str] = []
    has_slots = False
    geometry = pattern.zero if pattern.zero is not None else pattern
    seq = folding_sequence(geometry)
    for index in range(len(pattern.design.mechanisms)):
        view = LockView(pattern, index, contacts)
        for name, problems in view.mech.lock_checks(view).items():
            named.setdefault(name, []).extend(problems)
        if any(c.through for c in view.mech.cuts(view.params)) or any(c.through for c in view.cuts):
            has_slots = True
            slots.extend(slot_checks(view))
        if view.mech.glues:
            want = view.mech.lap(view.params)
            for i, _ in view.panels():
                layer = seq.layers[i]
                if (want == "inside") != (layer > 0):
                    laps.append(f"{view.name(i)} laps {'inside' if layer > 0 else 'outside'} {pattern.panels[i].face}")
    out = [_check(name, problems, 2) for name, problems in named.items()]
    if has_slots:
        out.append(_check("slots: each closed tongue passes through its slot, with play, and a barb holds it", slots, 2))
    out.append(_check("glue: laps lie inside the face they glue to (outside only when asked)", laps, 2))
    short = short_knives(pattern)
    out.append(_check(f"die: no knife segment shorter than {MIN_KNIFE:g} mm",
                      [f"{k.kind} of {k.length:.2f} mm at ({k.start[0]:.1f}, {k.start[1]:.1f})" for k in
                       sorted(short, key=lambda k: k.length)], 2))
    return out


def audit(pattern: Pattern) -> AuditReport:
    """Run every check on ``pattern``.

    >>> from cartonist import synthesize
    >>> audit(synthesize((120, 80, 50), seed=1)).ok
    True
    """
    pattern = as_pattern(pattern)
    contacts: list = []
    cavity = pattern.zero if pattern.zero is not None else pattern  # the closed checks are of the cavity
    checks = check_design(pattern) + check_flat(pattern) + check_closed(cavity) + check_folding(pattern, contacts)
    return AuditReport(tuple(checks + check_locks(pattern, contacts)), pattern.design.rules)
