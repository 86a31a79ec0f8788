"""The plain-float overlap decisions of :class:`cartonist.layout.faceclip.FaceOverlaps`
against the kernel's (:func:`cartonist.kernel.occ.overlapping_pairs`) on the
panels that end on one face of synthesized designs."""

from __future__ import annotations

from collections import Counter

import pytest

from cartonist import synthesize
from cartonist.kernel.occ import overlapping_pairs
from cartonist.layout.faceclip import FaceOverlaps

#: designs whose faces hold flaps sharing large parts, boxes apart, and (150 x 60 x 60 at
#: calipers 0 and 0.45, 300 x 200 x 100 at 1.5) pairs whose boxes meet but whose overlap
#: is too small to count
DESIGNS = [((120, 80, 50), 0), ((120, 80, 50), 1), ((60, 60, 60), 2), ((150, 60, 60), 1), ((150, 60, 60), 6),
           ((300, 200, 100), 12)]


def _face_pairs(pattern) -> dict[str, list[tuple[int, int]]]:
    """Every pair of panels ending on each face (with two or more) of ``pattern``'s target."""
    faces: dict[str, list[int]] = {}
    for i, panel in enumerate(pattern.panels):
        faces.setdefault(panel.face, []).append(i)
    return {face: [(a, b) for k, a in enumerate(members) for b in members[k + 1:]]
            for face, members in faces.items() if pattern.solid.has(face) and len(members) > 1}


def _boxes_meet(a, b) -> bool:
    (ax0, ay0), (ax1, ay1) = a.min(axis=0), a.max(axis=0)
    (bx0, by0), (bx1, by1) = b.min(axis=0), b.max(axis=0)
    return ax0 <= bx1 and bx0 <= ax1 and ay0 <= by1 and by0 <= ay1


@pytest.mark.parametrize("caliper", [0.0, 0.45, 1.5])
def test_float_overlap_decisions_are_the_kernels(caliper: float) -> None:
    decided: Counter[str] = Counter()
    for dims, seed in DESIGNS:
        pattern = synthesize(dims, seed=seed, caliper=caliper)
        min_area = pattern.tol * pattern.dims.largest  # as stack_depths asks
        for face, pairs in _face_pairs(pattern).items():
            test = FaceOverlaps(pattern, face, min_area)
            outlines = {k: test.outline(k) for pair in pairs for k in pair}
            kernel = {(i, j) for i, j, _ in overlapping_pairs(outlines, pairs, min_area)}
            for i, j in pairs:
                for a, b in ((i, j), (j, i)):  # each way round: the clipper, or the fan, is the other outline
                    quick = test.quick(a, b)
                    if quick is None:
                        continue  # left to the kernel
                    where = f"{dims} seed {seed}, {face}: {pattern.panels[a].name} / {pattern.panels[b].name}"
                    assert quick == ((i, j) in kernel), where
                    meet = _boxes_meet(outlines[a][0], outlines[b][0])
                    decided["overlap" if quick else "clipped apart" if meet else "boxes apart"] += 1
            assert test.decide(pairs) == kernel
    # every kind of float answer was given, so a wrong sign in any of them shows
    assert decided["overlap"] >= 20 and decided["boxes apart"] >= 10 and decided["clipped apart"] >= 1, decided
