"""Stacking: which board lies on which, on every face of the closed carton.

Panels that end on the same face of the target are stacked in the order they
arrive there in the folding sequence: from outside over what is already
there, from inside under it (:func:`layers`). :func:`stack_depths` counts, for
each panel, only the boards that lie between it and the face and overlap it,
which is how board thickness is laid out (STEP solids, the 3D views). Pure
numpy but for the overlap tests of :func:`stack_depths` and
:func:`piece_depths`, which ask the kernel (:func:`stack_depths` first
decides in plain floats every pair it can prove, :mod:`.faceclip`).

**Weaves.** A rigid flat board lies wholly over or wholly under another, but
locks weave: a 123-lock's side flap lies over the female flap and hooks under
its foot; a tongue lies over its lid and its tip passes through the slot, under
it. The closed stacking therefore has *pieces* (:func:`piece_depths`): each
panel is split along the zones its mechanism declares with ``under``
(:class:`cartonist.mechanisms.base.Zone`), and such a piece is stacked just
under (inward of) the boards it names, pushing any other board that overlaps
it there one further in. Every piece has its own depth, and no two overlapping
pieces share one, so boards of any caliper can be laid out by pieces with no
shared volume. The folding itself stays rigid: a piece that ends under a
neighbour arrives with its panel, and the weave is the closed state's
(:func:`over_pairs` says which panel lies over which, where).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from cartonist.layout.faceclip import FaceOverlaps, face_outline, flat_points
from cartonist.model.transforms import apply

if TYPE_CHECKING:  # pragma: no cover - types only
    from cartonist.layout.folding import FoldSequence

__all__ = ["Piece", "layers", "stack_depths", "misplaced_panels", "piece_depths", "over_pairs"]


def layers(seq: "FoldSequence") -> tuple[int, ...]:
    """Stacking order of each panel on its box face (0 = trunk face level).

    Negative layers lie outside the face, positive ones inside; panels that
    arrive from outside stack outwards, those arriving from inside inwards.
    """
    pat = seq.pattern
    n = len(pat.panels)
    arrive = np.full(n, -1)  # last step in which each panel moves (-1: never)
    for k, row in enumerate(seq.moving_table):
        arrive[row] = k
    side = np.ones(n)  # > 0: arrives from outside its face plane
    movers = [i for i in range(n) if arrive[i] >= 0]
    if movers:
        per_step = 6
        at = sorted({int(arrive[i]) * (per_step + 2) + per_step for i in movers})  # last samples before arrival
        mot = dict(zip(at, seq.sample_motions(per_step, at)))
        for i in movers:
            before = mot[arrive[i] * (per_step + 2) + per_step][i]  # last sample before arrival
            m1 = pat.motions[i]
            outward = pat.solid.normal(pat.panels[i].face)
            # only the sign counts, and whether it is within tol of 0: first a quick float estimate,
            # at the centre of the sampled outline as floats give it (within err of numpy's)
            flat = flat_points(pat, i, 4)
            cx, cy = sum(q[0] for q in flat) / len(flat), sum(q[1] for q in flat) / len(flat)
            err = 1e-12 * (1.0 + max(abs(q[0]) + abs(q[1]) for q in flat))
            quick, bound = _quick_side_rows(np.asarray(before)[:3].tolist(), np.asarray(m1)[:3].tolist(),
                                            outward.tolist(), cx, cy)
            # numpy's centre moves the estimate by at most 7 err (rigid motions, unit normal), and the
            # rounding of either estimate is below 1e-4 bound (bound is 1e-9 of the terms' size)
            if abs(quick) > pat.tol + bound + 20.0 * err + 0.01 * bound:
                side[i] = quick
                continue
            c = pat.panel_outline(i, 4).mean(axis=0)  # too close to call in floats: numpy decides
            side[i] = float((apply(before, c[None]) - apply(m1, c[None]))[0] @ outward)
            if abs(side[i]) <= pat.tol:  # slid in within the plane: free to stack where it works
                side[i] = 1.0 if pat.panels[i].side == "outside" else -1.0
    stacks: dict[str, list[int]] = {}
    for i in sorted(range(n), key=lambda i: (arrive[i], not pat.panels[i].is_trunk, i)):
        st = stacks.setdefault(pat.panels[i].face, [])
        if side[i] > 0:
            st.append(i)  # from outside: over everything already there
        else:
            st.insert(0, i)  # from inside: under everything already there
    layer = [0] * n
    for st in stacks.values():
        ref = next((j for j, i in enumerate(st) if pat.panels[i].is_trunk), None)
        if ref is None:  # a 123-lock face: the first flap to arrive is the reference
            ref = st.index(min(st, key=lambda i: (arrive[i], i)))
        for j, i in enumerate(st):
            layer[i] = ref - j  # outward = negative
    return tuple(layer)


def _quick_side_rows(mb: list, ma: list, n: list, cx: float, cy: float) -> tuple[float, float]:
    """How far flat point ``(cx, cy)`` moves along unit normal ``n`` from motion
    ``mb`` to ``ma`` (their first three rows and the normal as lists), in plain
    floats, and a bound (far above) on how far that lies from the exact numpy
    value (whose sign :func:`layers` uses)."""
    d = sum(((mb[r][0] * cx + mb[r][1] * cy + mb[r][3]) - (ma[r][0] * cx + ma[r][1] * cy + ma[r][3])) * n[r]
            for r in range(3))
    size = abs(cx) + abs(cy) + max(abs(mb[r][3]) + abs(ma[r][3]) for r in range(3)) + 1.0
    return d, 1e-9 * size


def stack_depths(seq: "FoldSequence") -> tuple[int, ...]:
    """How many boards each panel lies out from (negative) or in from (positive)
    its face's reference level, counting only the panels that lie between and
    overlap it: :attr:`layers` in order, with no empty levels.

    Two glue tabs on different edges of the bottom both lie one board out,
    each flat on the bottom, where :attr:`layers` gives them 1 and 2. Board
    thickness (STEP solids, the 3D view) is laid out by these depths.
    """
    pat = seq.pattern
    layers = seq.layers
    depth = [0] * len(pat.panels)
    min_area = pat.tol * pat.dims.largest
    by_face: dict[str, list[int]] = {}
    for i, p in enumerate(pat.panels):
        by_face.setdefault(p.face, []).append(i)
    for face, members in by_face.items():
        if not pat.solid.has(face):
            continue
        stacks = {sign: sorted((i for i in members if layers[i] * sign > 0), key=lambda i: abs(layers[i]))
                  for sign in (-1, 1)}
        test = None
        for sign in (-1, 1):
            stack = stacks[sign]
            over: set[tuple[int, int]] = set()
            if len(stack) > 1:  # in the face's plane; the sure pairs in plain floats
                test = test or FaceOverlaps(pat, face, min_area)
                over = test.decide([(stack[a], stack[b]) for b in range(len(stack)) for a in range(b)])
            for b, i in enumerate(stack):  # each on the deepest board beneath it that it overlaps
                below = [abs(depth[j]) for j in stack[:b] if (j, i) in over]
                depth[i] = sign * (1 + max(below, default=0))
    return tuple(depth)


def misplaced_panels(seq: "FoldSequence") -> list[str]:
    """Panels that end on the wrong side of their face (e.g. a tuck outside its wall)."""
    out = []
    for i, p in enumerate(seq.pattern.panels):
        layer = seq.layers[i]
        if (p.side == "inside" and layer <= 0) or (p.side == "outside" and layer >= 0):
            out.append(f"{p.name} ends {'outside' if layer < 0 else 'level with'} {p.face}"
                       if p.side == "inside" else f"{p.name} ends under {p.face}")
    return out



@dataclass(frozen=True, eq=False)
class Piece:
    """A piece of panel ``panel`` in the closed carton: its flat outline
    (``outline``, sampled), the face it lies on, its depth in boards (as
    :func:`stack_depths`: negative out from the face's reference level,
    positive in) and the zone it is (``""`` for the panel's body)."""

    panel: int
    zone: str
    outline: np.ndarray
    face: str
    depth: int


def piece_depths(seq: "FoldSequence") -> tuple[Piece, ...]:
    """Every panel of the closed carton as pieces with their own depths (see
    the module docstring). A panel with no ``under`` zone is one piece, at
    its :func:`stack_depths` depth."""
    pat = seq.pattern
    return pat.cached("piece_depths", lambda: _piece_depths(seq))


def _piece_depths(seq: "FoldSequence") -> tuple[Piece, ...]:
    from cartonist.kernel.occ import overlapping_pairs
    from cartonist.layout.zones import panel_keys, pattern_zones

    pat = seq.pattern
    layers = seq.layers
    zones = pattern_zones(pat)
    min_area = pat.tol * min(pat.dims.as_tuple())  # a lip of a square mm counts on any box
    raw: list[tuple[int, str, np.ndarray, float]] = []  # panel, zone, flat outline, stacking order
    tucked: list[tuple[int, tuple[str, ...]]] = []  # index into raw, the boards it lies under
    for i in range(len(pat.panels)):
        body = [np.asarray(pat.panel_outline(i, 8))]
        for z in zones[i]:
            if not z.zone.under:
                continue
            part = z.inside(body[0]) if len(body) == 1 else np.zeros((0, 2))
            if not len(part):
                continue
            body = z.outside(body[0])
            tucked.append((len(raw), z.zone.under))
            raw.append((i, z.zone.name, part, float(layers[i])))
        raw.extend((i, "", b, float(layers[i])) for b in body)
    by_face: dict[str, list[int]] = {}
    for k, (i, *_rest) in enumerate(raw):
        by_face.setdefault(pat.panels[i].face, []).append(k)
    outlines: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for face, members in by_face.items():
        if not pat.solid.has(face):
            continue
        frame = pat.solid.frame(face)
        for k in members:
            i, _, poly, _ = raw[k]
            outlines[k] = face_outline(pat.motions[i], poly, frame)
    order = [r[3] for r in raw]
    for k, under in tucked:  # just inside the innermost board it lies under
        i = raw[k][0]
        face = pat.panels[i].face
        hosts = [m for m in by_face.get(face, []) if raw[m][0] != i and panel_keys(pat, raw[m][0]) & set(under)]
        over = {a if b == k else b for a, b, _ in overlapping_pairs(outlines, [(k, m) for m in hosts], min_area)} \
            if k in outlines else set()
        order[k] = max((order[m] for m in over), default=order[k]) + 0.5
    depth = [0] * len(raw)
    for members in by_face.values():
        for sign in (-1, 1):
            stack = sorted((k for k in members if order[k] * sign > 0), key=lambda k: (abs(order[k]), k))
            pairs = [(stack[a], stack[b]) for b in range(len(stack)) for a in range(b)]
            over_set = {(a, b) for a, b, _ in overlapping_pairs(outlines, [q for q in pairs if q[0] in outlines
                                                                          and q[1] in outlines], min_area)}
            for b, k in enumerate(stack):
                below = [abs(depth[j]) for j in stack[:b] if (j, k) in over_set and raw[j][0] != raw[k][0]]
                depth[k] = sign * (1 + max(below, default=0))
    return tuple(Piece(i, zone, poly, pat.panels[i].face, depth[k]) for k, (i, zone, poly, _) in enumerate(raw))


def over_pairs(seq: "FoldSequence") -> dict[tuple[int, int], float]:
    """Where one panel lies over another in the closed carton: ``(i, j) -> area``
    (mm2) of the pieces of ``i`` lying out from (over, seen from outside)
    overlapping pieces of ``j`` on the same face."""
    from cartonist.kernel.occ import overlapping_pairs

    pat = seq.pattern
    pieces = piece_depths(seq)
    min_area = pat.tol * min(pat.dims.as_tuple())  # a lip of a square mm counts on any box
    outlines = {}
    for k, pc in enumerate(pieces):
        if not pat.solid.has(pc.face):
            continue
        outlines[k] = face_outline(pat.motions[pc.panel], pc.outline, pat.solid.frame(pc.face))
    cands = [(a, b) for a in outlines for b in outlines if a < b and pieces[a].face == pieces[b].face
             and pieces[a].panel != pieces[b].panel]
    out: dict[tuple[int, int], float] = {}
    for a, b, area in overlapping_pairs(outlines, cands, min_area):
        pa, pb = pieces[a], pieces[b]
        if pa.depth == pb.depth:
            continue
        top, low = (pa, pb) if pa.depth < pb.depth else (pb, pa)
        key = (top.panel, low.panel)
        out[key] = out.get(key, 0.0) + area
    return out
