"""Pattern synthesis, the paper's five steps (section 3.1), one function each.

1. :func:`select_trunk` picks one of the 11 nets at random (in a random
   placement on the cube, mirror images included);
2. :func:`add_opening_mechanisms` puts a tuck-and-tongue or a 123-lock on a
   face with exactly one crease, and sometimes a second one on the opposite
   face when that face also has exactly one crease;
3. :func:`seal_with_gluing_tabs` closes every remaining seam with a gluing tab
   on a randomly chosen side;
4. :func:`label_orientation` names the faces: the tuck's lid is the top and the
   tongue's wall the front (or, with only 123-locks, the lock's face is the top
   and a random neighbour the front);
5. :func:`update_shape_parameters` draws each mechanism's parameters in range
   until its constraints hold, lays the pattern out by the Poisson solve and
   rejects it when OCC finds overlapping flat panels, or (beyond the paper)
   when its folding sequence makes panels pass through each other.

:func:`synthesize` runs them with a seeded generator and retries a bounded
number of times.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .box import FACES, OPPOSITE, Dims, neighbours
from .design import Design, MechanismSpec
from .mechanisms import ConstraintError, Site, mechanism_class
from .nets import cube_symmetries, nets, proper_rotations
from .pattern import Pattern, _build

#: topology redraws before :func:`synthesize` gives up
MAX_TOPOLOGIES = 60
#: parameter redraws per topology
MAX_PARAMETER_DRAWS = 8


class SynthesisError(ValueError):
    """No valid pattern was found within the bounded number of tries."""


class Rejected(Exception):
    """A drawn pattern failed a check; the reason says which."""


@dataclass(frozen=True)
class Draft:
    """Topology under construction: a trunk and mechanisms without parameters.

    Faces are named after cube directions; until step 4 the names are only
    placeholders for positions on the cube.
    """

    net: int
    creases: tuple[tuple[str, str], ...]
    mechanisms: tuple[tuple[str, str, str], ...] = ()  # (type, face, edge)
    top: str | None = None


def _degree(creases, face) -> int:
    return sum(1 for c in creases if face in c)


def _partner(creases, face) -> str:
    return next(b if a == face else a for a, b in creases if face in (a, b))


# -- step 1 ----------------------------------------------------------------
def select_trunk(rng: np.random.Generator) -> Draft:
    """Step 1: a random net, placed on the cube by a random symmetry."""
    net = nets()[int(rng.integers(len(nets())))]
    sym = cube_symmetries()[int(rng.integers(48))]
    creases = tuple(tuple(sorted((sym[a], sym[b]), key=FACES.index)) for a, b in net.creases)
    return Draft(net.index, creases)


# -- step 2 ----------------------------------------------------------------
def _opening(creases, face: str, rng: np.random.Generator) -> tuple[str, str, str]:
    hinge = _partner(creases, face)
    if rng.random() < 0.5:
        return ("tuck_and_tongue", face, OPPOSITE[hinge])
    walls = neighbours(face)
    return ("lock_123", face, walls[int(rng.integers(4))])


def add_opening_mechanisms(draft: Draft, rng: np.random.Generator) -> Draft:
    """Step 2: one opening on a face with a single crease, maybe a second opposite."""
    leaves = [f for f in FACES if _degree(draft.creases, f) == 1]
    face = leaves[int(rng.integers(len(leaves)))]
    mechs = [_opening(draft.creases, face, rng)]
    other = OPPOSITE[face]
    if _degree(draft.creases, other) == 1 and rng.random() < 0.5:
        mechs.append(_opening(draft.creases, other, rng))
    return Draft(draft.net, draft.creases, tuple(mechs), face)


# -- step 3 ----------------------------------------------------------------
_TOPOLOGY_DIMS = Dims(1.0, 2.0, 3.0)  # seams depend on the faces only, not on sizes


def _covered(creases, mech) -> set[frozenset]:
    """The seams a (type, face, edge) mechanism closes, as its class declares them."""
    kind, face, edge = mech
    return set(mechanism_class(kind)(Site(face, edge, _TOPOLOGY_DIMS)).seams())


def seal_with_gluing_tabs(draft: Draft, rng: np.random.Generator) -> Draft:
    """Step 3: a gluing tab, on a random side, for every seam still open."""
    tree = {frozenset(c) for c in draft.creases}
    done: set[frozenset] = set()
    for m in draft.mechanisms:
        done |= _covered(draft.creases, m)
    mechs = list(draft.mechanisms)
    for i, a in enumerate(FACES):
        for b in FACES[i + 1:]:
            seam = frozenset((a, b))
            if OPPOSITE[a] == b or seam in tree or seam in done:
                continue
            face, edge = (a, b) if rng.random() < 0.5 else (b, a)
            mechs.append(("glue_tab", face, edge))
    return Draft(draft.net, draft.creases, tuple(mechs), draft.top)


# -- step 4 ----------------------------------------------------------------
def _rotation_taking(face_to_top: str, face_to_front: str) -> dict[str, str]:
    for r in proper_rotations():
        if r[face_to_top] == "top" and r[face_to_front] == "front":
            return r
    raise AssertionError("no rotation found")  # pragma: no cover


def label_orientation(draft: Draft, rng: np.random.Generator) -> Draft:
    """Step 4: top, bottom, front, rear, left and right, by the paper's rule."""
    tucks = [m for m in draft.mechanisms if m[0] == "tuck_and_tongue"]
    if tucks:
        top_mech = next((m for m in tucks if m[1] == draft.top), tucks[0])
        top, front = top_mech[1], top_mech[2]  # the tongue sits on the tuck-side wall
    else:
        top = draft.top
        walls = neighbours(top)
        front = walls[int(rng.integers(4))]
    r = _rotation_taking(top, front)
    creases = tuple(sorted((tuple(sorted((r[a], r[b]), key=FACES.index)) for a, b in draft.creases),
                           key=lambda c: (FACES.index(c[0]), FACES.index(c[1]))))
    mechs = tuple((t, r[f], r[e]) for t, f, e in draft.mechanisms)
    return Draft(draft.net, creases, mechs, "top")


# -- step 5 ----------------------------------------------------------------
def update_shape_parameters(draft: Draft, dims: Dims, rng: np.random.Generator, seed: int | None = None) -> Pattern:
    """Step 5: parameters in range until constraints hold, Poisson layout, overlap test.

    Raises:
        Rejected: when the laid-out pattern overlaps itself (or no parameters fit).
    """
    from .folding import find_collision, folding_sequence, misplaced_panels
    from .overlap import flat_overlaps

    specs = []
    for kind, face, edge in draft.mechanisms:
        spec = MechanismSpec(kind, face, edge)
        mech = spec.bind(dims)
        try:
            params = mech.sample(rng)
        except ConstraintError as e:
            raise Rejected(str(e)) from None
        specs.append(spec.with_params(params))
    design = Design(dims, draft.creases, tuple(specs), seed)
    pattern = _build(design)
    bad = flat_overlaps(pattern)
    if bad:
        i, j, a = bad[0]
        raise Rejected(f"flat panels {pattern.panels[i].name} and {pattern.panels[j].name} overlap by {a:.3g} mm^2")
    seq = folding_sequence(pattern)
    hit = find_collision(seq)
    if hit:
        raise Rejected(f"collision while folding: {hit}")
    wrong = misplaced_panels(seq)
    if wrong:
        raise Rejected("folding puts " + "; ".join(wrong))
    return pattern


def synthesize(dims, seed: int | None = None, *, max_topologies: int = MAX_TOPOLOGIES) -> Pattern:
    """A random valid carton pattern for inside dimensions ``dims``.

    Deterministic for a given ``seed``.

    Args:
        dims: :class:`~cartonist.box.Dims` or ``(length, width, height)`` in mm.
        seed: seed of the random generator (``None`` for fresh entropy).

    Raises:
        SynthesisError: no valid pattern within the bounded number of tries.

    >>> p = synthesize((120, 80, 50), seed=7)
    >>> p.design.dims.as_tuple()
    (120.0, 80.0, 50.0)
    """
    if not isinstance(dims, Dims):
        try:
            dims = Dims(*dims)
        except TypeError:
            raise ValueError("dims must be (length, width, height)") from None
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**63):
        raise ValueError(f"seed must be a non-negative integer below 2^63, got {seed!r}")
    if isinstance(max_topologies, bool) or not isinstance(max_topologies, (int, np.integer)) or max_topologies < 1:
        raise ValueError(f"max_topologies must be a positive integer, got {max_topologies!r}")
    rng = np.random.default_rng(seed)
    last = "no attempt made"
    for _ in range(max_topologies):
        draft = select_trunk(rng)
        draft = add_opening_mechanisms(draft, rng)
        draft = seal_with_gluing_tabs(draft, rng)
        draft = label_orientation(draft, rng)
        for _ in range(MAX_PARAMETER_DRAWS):
            try:
                return update_shape_parameters(draft, dims, rng, None if seed is None else int(seed))
            except Rejected as e:
                last = str(e)
    raise SynthesisError(f"no valid pattern found for a {dims} mm box in {max_topologies} topologies (last: {last})")
