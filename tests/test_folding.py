"""Folding sequence: order, rigid states, shared creases, collisions."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cartonist import synthesize
from cartonist.layout.collide import find_collision
from cartonist.layout.folding import FoldSequence, folding_sequence
from cartonist.layout.plan import FoldStep, Rotation
from cartonist.layout.stacking import misplaced_panels
from cartonist.model.transforms import apply


def _first(pred, dims=(120, 80, 50)):
    for s in range(200):
        p = synthesize(dims, seed=s)
        if pred(p):
            return p
    raise AssertionError("no such design in 200 seeds")


def _step_of(seq, panel):
    """Index of the step in which ``panel`` turns about its own crease (last one)."""
    return max(k for k, s in enumerate(seq.steps) if panel in s.panels)


def test_t0_is_flat_and_end_is_the_audited_closed_state():
    p = synthesize((120, 80, 50), seed=7)
    seq = folding_sequence(p)
    assert np.allclose(seq.state_at(0, frame="flat"), np.eye(4))
    root = p.motions[p.root]
    assert np.allclose(seq.state_at(0), root)  # flat pattern, placed by the root's motion
    assert np.allclose(seq.state_at(seq.n_steps), np.array(p.motions))
    with pytest.raises(ValueError):
        seq.state_at(seq.n_steps + 0.5)
    with pytest.raises(ValueError):
        seq.state_at(-0.1)


def test_fractional_t_is_part_way_through_a_step():
    p = synthesize((120, 80, 50), seed=7)
    seq = folding_sequence(p)
    k = next(k for k, s in enumerate(seq.steps) if s.kind == "trunk")
    r = seq.steps[k].rotations[0]
    half = seq.angles_at(k + 0.5)[r.panel]
    assert np.isclose(half, (r.start + r.end) / 2)
    assert np.isclose(seq.angles_at(k)[r.panel], r.start) and np.isclose(seq.angles_at(k + 1)[r.panel], r.end)


def test_breadth_first_from_the_bottom_with_mechanism_refinements():
    p = _first(lambda q: any(m.type == "tuck_and_tongue" and m.face == "top" for m in q.design.mechanisms))
    seq = folding_sequence(p)
    names = [x.name for x in p.panels]
    assert p.panels[p.root].name == "bottom"
    trunk_steps = [s for s in seq.steps if s.kind == "trunk"]
    assert all(len(s.rotations) == 1 for s in trunk_steps)
    order = [names[s.rotations[0].panel] for s in trunk_steps]
    depth = {}
    for x in p.panels:
        if x.is_trunk:
            depth[x.name] = 0 if x.parent is None else depth[p.panels[x.parent].name] + 1
    non_lids = [f for f in order if f != "top"]
    assert [depth[f] for f in non_lids] == sorted(depth[f] for f in non_lids)  # breadth first
    assert order[-1] == "top"  # the lid closes last
    top = names.index("top")
    tuck = next(i for i, x in enumerate(p.panels) if x.role == "tuck" and x.face == "front")
    lid_step = _step_of(seq, top)
    v = p.vertices
    for i, x in enumerate(p.panels):
        if x.role in ("glue_tab", "dust_flap") and x.parent != p.root:
            host = p.panels[x.parent]
            u = v[x.crease[1]] - v[x.crease[0]]
            w = v[host.crease[1]] - v[host.crease[0]]
            parallel = abs(u[0] * w[1] - u[1] * w[0]) < 1e-9 * np.linalg.norm(u) * np.linalg.norm(w)
            if parallel:  # rides in folded, before the face it hangs on
                assert _step_of(seq, i) < _step_of(seq, x.parent)
            elif x.face != "bottom":  # would sweep sideways: folds once its face stands
                assert _step_of(seq, i) > _step_of(seq, x.parent)
        if x.role == "dust_flap" and x.face == "top":
            assert _step_of(seq, i) < lid_step  # before the lid closes over them
        if x.role == "tongue":
            assert _step_of(seq, i) > lid_step  # over the closed lid
    first_tuck = min(k for k, s in enumerate(seq.steps) if tuck in s.panels)
    assert first_tuck < lid_step < _step_of(seq, tuck)
    over = seq.steps[first_tuck].rotations[0]
    assert over.end > 90  # past square while the lid swings in
    assert seq.layers[tuck] > 0 and all(seq.layers[i] > 0 for i, x in enumerate(p.panels) if x.role == "dust_flap")


def test_123_lock_flaps_fold_in_interlocking_order():
    p = _first(lambda q: any(m.type == "lock_123" for m in q.design.mechanisms))
    seq = folding_sequence(p)
    roles = [s.rotations[0].panel for s in seq.steps if s.kind == "lock_123"]
    kinds = [p.panels[i].role for i in roles]
    first = kinds[:3]
    assert first == ["lock_female", "lock_side", "lock_male"]
    lock_steps = [k for k, s in enumerate(seq.steps) if s.kind == "lock_123"]
    walls = [k for k, s in enumerate(seq.steps) if s.kind == "trunk"]
    assert min(lock_steps) > max(walls)  # once every wall stands


def _check_states(p):
    seq = folding_sequence(p)
    ts = np.linspace(0, seq.n_steps, 4 * seq.n_steps + 1)
    mot = seq.motions_at(ts)
    v = p.vertices
    for k in range(len(ts)):
        for i, x in enumerate(p.panels):
            m = mot[k, i]
            r = m[:3, :3]
            assert np.allclose(r.T @ r, np.eye(3), atol=1e-9) and np.isclose(np.linalg.det(r), 1)
            pts = apply(m, p.panel_points(i))
            flat = p.panel_points(i)
            # rigid: all pairwise distances (so area and every edge) are kept
            d3 = np.linalg.norm(pts[:, None] - pts[None], axis=2)
            d2 = np.linalg.norm(flat[:, None] - flat[None], axis=2)
            assert np.allclose(d3, d2, atol=1e-7)
            if x.parent is not None:
                a, b = x.crease
                # the hinge: the crease line at the board's mid-plane (the printed side at caliper 0)
                axis = np.column_stack([v[[a, b]], np.full(2, -p.hinge_depths[i])])
                mine = axis @ m[:3, :3].T + m[:3, 3]
                par = mot[k, x.parent]
                theirs = axis @ par[:3, :3].T + par[:3, 3]
                assert np.allclose(mine, theirs, atol=1e-7)  # the crease is shared at every t
                assert np.isclose(np.linalg.norm(mine[1] - mine[0]), np.linalg.norm(v[b] - v[a]))
    assert np.allclose(mot[-1], np.array(p.motions))


@settings(max_examples=40)
@given(st.floats(10, 1000), st.floats(10, 1000), st.floats(10, 1000), st.integers(0, 2**32 - 1))
def test_property_every_state_is_rigid_and_keeps_creases(length, width, height, seed):
    _check_states(synthesize((length, width, height), seed=seed))


@settings(max_examples=60)
@given(st.floats(10, 1000), st.floats(10, 1000), st.floats(10, 1000), st.integers(0, 2**32 - 1))
def test_property_synthesized_designs_fold_without_collisions(length, width, height, seed):
    seq = folding_sequence(synthesize((length, width, height), seed=seed))
    assert find_collision(seq) is None
    assert misplaced_panels(seq) == []


def _tuck_design():
    # caliper 0: a hand-made sequence is folded on the very pattern it is given
    # (a compensated pattern stacks by its zero-thickness layout's own plan)
    for s in range(200):
        p = synthesize((120, 80, 50), seed=s, board="zero")
        if any(m.type == "tuck_and_tongue" and m.face == "top" for m in p.design.mechanisms):
            return p
    raise AssertionError("no such design in 200 seeds")


def test_collision_check_catches_a_tuck_folded_flat_under_its_lid():
    """Hand-built bad sequence: the tuck lies flat under the lid while it closes,
    so it has to pass through the dust flaps; then it swings down."""
    p = _tuck_design()
    seq = folding_sequence(p)
    steps = []
    for s in seq.steps:
        if "past square" in s.label:
            steps.append(FoldStep("tuck flat under lid", s.kind, tuple(Rotation(r.panel, 0.0, 179.0) for r in s.rotations)))
        elif s.label.startswith("tuck into"):
            steps.append(FoldStep(s.label, s.kind, tuple(Rotation(r.panel, 179.0, 90.0) for r in s.rotations)))
        else:
            steps.append(s)
    hit = find_collision(FoldSequence(p, tuple(steps)))
    assert hit is not None
    assert hit.panels[0].startswith("tuck") and hit.panels[1].startswith("dust_flap")
    assert seq.steps[hit.step].label.startswith("close top")
    assert find_collision(seq) is None


def test_collision_check_catches_a_wall_swung_through_a_standing_wall():
    """Hand-built bad sequence: a wall folds 270 degrees the wrong way round,
    sweeping through the box."""
    p = synthesize((120, 80, 50), seed=2)
    seq = folding_sequence(p)
    k = next(k for k, s in enumerate(seq.steps) if s.kind == "trunk")
    bad = list(seq.steps)
    r = bad[k].rotations[0]
    bad[k] = FoldStep("wrong way", "trunk", (Rotation(r.panel, 0.0, -270.0),))
    hit = find_collision(FoldSequence(p, tuple(bad)))
    assert hit is not None and hit.step == k
    assert hit.panels == (p.panels[r.panel].name, p.panels[p.panels[r.panel].parent].name)
    assert np.isclose(hit.t, k + 180 / 270)


def test_square_tuck_ends_outside_its_wall_and_is_reported():
    p = _tuck_design()
    seq = folding_sequence(p)
    steps = []
    for s in seq.steps:
        if "past square" in s.label:
            steps.append(FoldStep("tuck square", s.kind, tuple(Rotation(r.panel, 0.0, 90.0) for r in s.rotations)))
        elif not s.label.startswith("tuck into"):
            steps.append(s)
    bad = FoldSequence(p, tuple(steps))
    # a deep tuck swings out and ends outside its wall; a shallow one (rules 2
    # tucks are at most as deep as the dust flaps' shoulders allow) cuts
    # through the wall on its way in: either way the sequence is refused
    outside = any(w.startswith("tuck_top_front ends outside front") for w in misplaced_panels(bad))
    hit = find_collision(bad)
    assert outside or (hit is not None and hit.panels[0].startswith("tuck") and "front" in hit.panels[1]), (outside, hit)


def test_audit_lists_the_folding_checks():
    from cartonist.checks.audit import audit

    names = {c.name for c in audit(synthesize((120, 80, 50), seed=4)).checks}
    assert "folding: no two panels pass through each other" in names
    assert "folding: tucks and dust flaps end inside, tongues outside" in names
