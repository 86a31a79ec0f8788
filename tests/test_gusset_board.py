"""Flat folds and closure creases in a board: a corner gusset made in real board.

The gusset's triangle on wall A folds flat (180 degrees) onto A's outside and
the triangle on wall B turns round the corner onto it, so the fin is two
boards stacked on A. Rule 5 of :mod:`cartonist.layout.board`: a flat fold
turns about the board surface with a half-round bend, A ends ``t`` short of
the corner so that bend clears B, and the diagonal (a closure crease) is one
line in the flat and across the stack. The OCC board audit referees it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cartonist import synthesize
from cartonist.checks.audit import audit
from cartonist.checks.knives import knife_segments
from cartonist.kernel.boards import bend_shape, board_problems, volume
from cartonist.layout.board import MIN_KNIFE
from cartonist.layout.build import build_pattern
from cartonist.layout.folding import folding_sequence
from cartonist.layout.thick import bends, board_outline
from cartonist.make.retarget import RetargetError, Target, retarget
from cartonist.model.board import crease_depth
from cartonist.model.transforms import apply
from tests.test_valley_board import cli_retarget

DIMS = (120, 80, 50)
CORNER = Target(crease_corner=("front", "right"))
CORNERS = (("front", "right"), ("front", "left"), ("rear", "right"), ("rear", "left"))


def _gusset(caliper: float, seed: int = 7, corner=CORNER):
    return build_pattern(retarget(synthesize(DIMS, seed=seed, caliper=caliper).design, corner))


def test_a_flat_fold_turns_about_the_surface_its_sides_fold_onto():
    assert crease_depth(0.45, 90.0) == pytest.approx(0.225)  # the mid-plane
    assert crease_depth(0.45, -90.0) == pytest.approx(0.225)
    assert crease_depth(0.45, -180.0) == 0.0  # printed sides meet: the printed surface
    assert crease_depth(0.45, 180.0) == pytest.approx(0.45)  # the unprinted surface
    assert crease_depth(0.0, -180.0) == 0.0 and crease_depth(0.0, 90.0) == 0.0


@pytest.mark.parametrize("caliper", [0.3, 0.45, 1.5])
def test_a_corner_gusset_in_a_board_passes_the_board_audit(caliper):
    p = _gusset(caliper)
    t = caliper
    assert p.caliper == caliper and audit(p).ok
    assert board_problems(p) == []  # no shared volume, the cavity clear, every cavity face touched
    names = [q.name for q in p.panels]
    front, right = names.index("front"), names.index("right")
    ta, tb = names.index("gusset_front_right"), names.index("gusset_right_front")
    assert p.panels[ta].fold_angle == -180.0
    # the fin: the front's triangle on the front's outside, the right's on top of it
    assert p.level(front) == 0.0 and p.level(ta) == pytest.approx(t) and p.level(tb) == pytest.approx(2 * t)
    closed = {i: apply(p.motions[i], board_outline(p, i)[0]) for i in (front, right, ta, tb)}  # less strips
    assert np.allclose(closed[ta][:, 1], -t) and np.allclose(closed[tb][:, 1], -3 * t)  # printed sides
    # the front ends t short of the corner, so the half-round of its flat fold stays clear of the right
    assert closed[front][:, 0].max() == pytest.approx(120 - t)
    assert closed[ta][:, 0].max() == pytest.approx(120 - t)
    # the right wall reaches past the front plane round both layers it wraps (its inside at y = -2t)
    assert closed[right][:, 1].min() == pytest.approx(-2 * t)
    assert closed[tb][:, 0].max() <= 120 + 1e-9
    # the bends: the flat fold's and the diagonal's are half-discs of radius t, the right's a quarter
    by_panel: dict[int, list[float]] = {}
    for b in bends(p, np.asarray(p.motions, float), True):
        if b.panel in (ta, tb):
            length = float(np.linalg.norm(b.end - b.start))
            by_panel.setdefault(b.panel, []).append(volume(bend_shape(b, t)) / (math.pi * t * t / 2 * length))
    assert sorted(by_panel[ta]) == pytest.approx([1.0, 1.0], rel=1e-6)
    assert by_panel[tb] == pytest.approx([0.5], rel=1e-6)


@pytest.mark.parametrize("caliper", [0.3, 0.45, 1.5, 3.0])
def test_the_diagonal_is_one_line_in_the_flat_and_across_the_stack(caliper):
    p = _gusset(caliper)
    (a, b, i, j), = p.closures  # one closure crease, shared in the flat
    assert {p.panels[i].role, p.panels[j].role} == {"gusset"}
    seg_i = apply(p.motions[i], p.vertices[[a, b]])
    seg_j = apply(p.motions[j], p.vertices[[a, b]])
    along = (seg_i[1] - seg_i[0]) / np.linalg.norm(seg_i[1] - seg_i[0])
    assert np.allclose(np.abs(along), [math.sqrt(0.5), 0.0, math.sqrt(0.5)])  # the 45 degree diagonal
    for x in (*seg_i, *seg_j):  # all four ends on the line x + z = c
        assert x[0] + x[2] == pytest.approx(seg_i[0][0] + seg_i[0][2], abs=1e-6)
    # the rigid boards' seam: the flat points land 5 t / sqrt(2) apart along it (rule 5)
    glide = float((seg_j[0] - seg_i[0]) @ along)
    assert abs(glide) == pytest.approx(5 * caliper / math.sqrt(2), rel=1e-6)


@pytest.mark.parametrize("caliper", [0.3, 0.45, 1.5])
def test_the_gussets_corner_has_a_relief_and_no_short_knife(caliper):
    p = _gusset(caliper)
    (a, b, i, j), = p.closures
    assert min(k.length for k in knife_segments(p)) >= MIN_KNIFE - 1e-6
    # both triangles end on one straight cut square across the diagonal, at its end near the walls' corner
    d = p.vertices[b] - p.vertices[a]
    d /= np.linalg.norm(d)
    crease_ends = p.vertices[list(p.panels[i].crease + p.panels[j].crease)]
    end = min((a, b), key=lambda v: float(np.linalg.norm(crease_ends - p.vertices[v], axis=1).min()))
    directions = []
    for k in (i, j):
        loop = p.panels[k].vertices
        at = loop.index(end)
        for other in (loop[at - 1], loop[(at + 1) % len(loop)]):
            if {other, end} != {a, b}:
                u = p.vertices[other] - p.vertices[end]
                directions.append(u / np.linalg.norm(u))
                assert abs(float(u @ d)) <= 1e-6 * np.linalg.norm(u)  # square across the diagonal
    assert float(directions[0] @ directions[1]) == pytest.approx(-1.0)  # one line through the diagonal's end


def test_a_gusset_folds_in_a_board_without_collision():
    p = _gusset(1.5)
    seq = folding_sequence(p)
    from cartonist.layout.collide import find_collision

    assert find_collision(seq) is None  # the boards, with the flat fold turning about the surface
    # part-folded boards: the flat fold's bend is a sector about its hinge, never degenerate
    ta = [q.name for q in p.panels].index("gusset_front_right")
    flat_step = next(k for k, s in enumerate(seq.steps) if s.label.startswith("gusset flat"))
    for when in (flat_step + 0.5, flat_step + 1.0):
        bs = [b for b in bends(p, seq.state_at(when), False) if b.panel == ta]
        assert bs and all(volume(bend_shape(b, 1.5)) > 0 for b in bs)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 60), caliper=st.sampled_from([0.3, 0.5, 1.5]))
def test_every_gusset_that_retargets_at_caliper_0_does_in_a_board(seed, caliper):
    zero = synthesize(DIMS, seed=seed, caliper=0).design
    for corner in CORNERS:
        try:
            retarget(zero, Target(crease_corner=corner))
        except RetargetError:
            continue
        p = _gusset(caliper, seed, Target(crease_corner=corner))
        assert audit(p).ok and board_problems(p) == []


def test_cli_retargets_a_board_design_with_a_crease_corner(tmp_path, capsys):
    out, text = cli_retarget(tmp_path, capsys, 7, ["--crease-corner", "front,right"], "dxf,fold,step")
    assert "board audit: passes" in text and "closed by a crease" in text
    assert (out / "folded.step").stat().st_size > 0 and (out / "pattern.dxf").stat().st_size > 0
