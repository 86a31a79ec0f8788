"""Synthesis: the five steps, determinism, variety, and the audit on random boxes."""

from collections import Counter

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cartonist import SynthesisError, synthesize
from cartonist.checks.audit import audit
from cartonist.design.design import Design
from cartonist.layout.build import build_pattern
from cartonist.make import synthesis as S
from cartonist.model.board import as_board
from cartonist.model.box import FACES, OPPOSITE, Dims, neighbours


def _steps(seed):
    rng = np.random.default_rng(seed)
    d1 = S.select_trunk(rng)
    d2 = S.add_opening_mechanisms(d1, rng)
    d3 = S.seal_with_gluing_tabs(d2, rng)
    d4 = S.label_orientation(d3, rng)
    return d1, d2, d3, d4, rng


def test_step1_picks_a_trunk():
    d1 = _steps(0)[0]
    assert 0 <= d1.net <= 10 and len(d1.creases) == 5 and d1.mechanisms == ()


@pytest.mark.parametrize("seed", range(40))
def test_steps_2_to_4(seed):
    d1, d2, d3, d4, _ = _steps(seed)
    degree = Counter(f for c in d1.creases for f in c)
    openings = d2.mechanisms
    assert 1 <= len(openings) <= 2
    for kind, face, edge in openings:
        assert degree[face] == 1  # exactly one inner edge
        if kind == "tuck_and_tongue":
            hinge = next(b if a == face else a for a, b in d1.creases if face in (a, b))
            assert edge == OPPOSITE[hinge]  # tuck opposite the hinge
    if len(openings) == 2:
        assert openings[1][1] == OPPOSITE[openings[0][1]]
    # step 3: every seam closed exactly once
    tree = {frozenset(c) for c in d1.creases}
    closed = Counter()
    for kind, face, edge in d3.mechanisms:
        closed.update(S._covered(d3.creases, (kind, face, edge)))
    seams = {frozenset((a, b)) for a in FACES for b in neighbours(a)} - tree
    seams |= {frozenset((f, w)) for k, f, _ in openings if k == "lock_123" for w in neighbours(f)}
    assert set(closed) == seams and set(closed.values()) == {1}
    # step 4: the tuck's lid is the top and its tongue wall the front
    tucks = [m for m in d4.mechanisms if m[0] == "tuck_and_tongue"]
    if tucks:
        assert ("tuck_and_tongue", "top", "front") in d4.mechanisms
    else:
        assert any(m[0] == "lock_123" and m[1] == "top" for m in d4.mechanisms)
    assert S.nets()[d4.net].index == d4.net
    from cartonist.model.nets import classify
    assert classify(d4.creases) == d4.net == d1.net  # labelling is a symmetry


def test_step5_returns_a_laid_out_pattern():
    *_, d4, rng = _steps(3)
    d5 = S.settle_sites(d4, Dims(120, 80, 50))  # rules 2: sites that need the sizes and the folding order
    # at caliper 0: a board's compensation may refuse a draw, which synthesize then redraws
    p = S.update_shape_parameters(d5, Dims(120, 80, 50), rng, board=as_board("zero"))
    assert p.layout_residual < 1e-9
    assert audit(p).ok


def test_settle_sites_hangs_each_tab_on_the_face_that_folds_first():
    for seed in range(20):
        *_, d4, _ = _steps(seed)
        dims = Dims(120, 80, 50)
        order = {f: i for i, f in enumerate(S.fold_order(d4.creases, d4.mechanisms))}
        inside, outside = S.settle_sites(d4, dims), S.settle_sites(d4, dims, lap="outside")
        for (kind, face, edge), (_, o_face, o_edge) in zip(inside.mechanisms, outside.mechanisms):
            if kind == "glue_tab":
                assert order[face] < order[edge] and (o_face, o_edge) == (edge, face)
            if kind == "lock_123":  # the female and male flaps on the long walls
                assert edge in ("front", "rear")


def test_deterministic_for_a_seed():
    a = synthesize((120, 80, 50), seed=42)
    b = synthesize((120, 80, 50), seed=42)
    assert a.design.to_json() == b.design.to_json()
    assert np.array_equal(a.vertices, b.vertices)
    assert synthesize((120, 80, 50), seed=43).design.to_json() != a.design.to_json()


def test_all_nets_both_openings_and_one_or_two_openings_occur():
    nets, kinds, counts = set(), set(), set()
    for seed in range(150):
        d = synthesize((120, 80, 50), seed=seed).design
        nets.add(d.net)
        opens = [m.type for m in d.mechanisms if m.type != "glue_tab"]
        kinds.update(opens)
        counts.add(len(opens))
    assert nets == set(range(11))
    assert kinds == {"tuck_and_tongue", "lock_123"}
    assert counts == {1, 2}


def test_pattern_is_immutable():
    p = synthesize((120, 80, 50), seed=1)
    with pytest.raises(ValueError):
        p.vertices[0, 0] = 5.0
    with pytest.raises(ValueError):
        p.motions[0][0, 0] = 5.0
    with pytest.raises(AttributeError):
        p.panels = ()


def test_loading_a_design_regenerates_identical_geometry():
    p = synthesize((150, 60, 90), seed=9)
    q = build_pattern(Design.from_json(p.design.to_json()))
    assert np.array_equal(p.vertices, q.vertices)
    assert [x.vertices for x in p.panels] == [x.vertices for x in q.panels]


def test_impossible_box_gives_a_clear_error_quickly():
    import time

    synthesize((120, 80, 50), seed=0)  # imports warm
    t = time.perf_counter()
    with pytest.raises(SynthesisError, match="no design can exist.*no opening fits"):
        synthesize((0.5, 0.5, 0.5), seed=0)
    with pytest.raises(SynthesisError, match="no design can exist.*1000:1"):
        synthesize((1e6, 1, 1), seed=0)
    assert time.perf_counter() - t < 2


@pytest.mark.parametrize("bad", [(0, 1, 1), (-1, 2, 3), (float("nan"), 1, 1), (float("inf"), 1, 1), ("a", 1, 1), (1, 2)])
def test_bad_dimensions_raise_value_error(bad):
    with pytest.raises(ValueError):
        synthesize(bad, seed=0)


def test_bad_seed_raises_value_error():
    with pytest.raises(ValueError):
        synthesize((100, 100, 100), seed=-1)


@given(
    st.floats(10, 1000), st.floats(10, 1000), st.floats(10, 1000),
    st.integers(0, 2**32 - 1),
)
def test_property_random_boxes_pass_the_audit(length, width, height, seed):
    p = synthesize((length, width, height), seed=seed)
    report = audit(p)
    assert report.ok, str(report)


def test_overlap_test_sees_an_arc_that_bulges_past_its_corners():
    """A half-round tab end reaches 5 mm above its corners' box; a panel standing
    there overlaps it, and the kernel's pair test must measure the pair (by OCC)
    rather than drop it on the corners' boxes."""
    import numpy as np

    from cartonist.kernel.occ import overlapping_pairs

    square = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    tab = (square, [0.0, 0.0, 1.0, 0.0])  # the top edge, (10, 10) -> (0, 10), a half circle about (5, 10)
    above = (np.array([[3.0, 11.0], [7.0, 11.0], [7.0, 13.0], [3.0, 13.0]]), [0.0] * 4)
    hits = overlapping_pairs([tab, above], [(0, 1)], 1e-6)
    assert [(i, j) for i, j, _ in hits] == [(0, 1)]
    assert hits[0][2] == pytest.approx(8.0, abs=1e-6)  # the 4 x 2 mm panel lies wholly inside the half disc
    far = (above[0] + [0.0, 4.0], above[1])  # 15 .. 17 mm up: beyond the arc's top (15 mm)
    assert overlapping_pairs([tab, far], [(0, 1)], 1e-6) == []


def test_the_layout_solve_agrees_with_the_sparse_route_and_takes_it_for_a_singular_system():
    """The Poisson solve with kept factors gives the sparse products' positions to
    the bit; a vertex no edge reaches (a singular Laplacian) gives NaN and a
    warning, as the sparse route does, not an exception."""
    from scipy.sparse.linalg import MatrixRankWarning

    from cartonist.layout import poisson

    rng = np.random.default_rng(3)
    edges = [(0, 1), (1, 2), (2, 0), (2, 3), (3, 4), (4, 1)]
    vectors = rng.normal(size=(len(edges), 2))
    ends = np.array(edges)
    xy, res = poisson.solve_positions(edges, vectors, 5)
    xy_sparse, res_sparse = poisson._solve_sparse(ends[:, 0], ends[:, 1], vectors, 5)
    assert np.array_equal(xy, xy_sparse) and res == res_sparse
    with pytest.warns(MatrixRankWarning):
        xy, res = poisson.solve_positions(edges, vectors, 6)  # vertex 5 on no edge
    assert np.isnan(xy[1:]).all() and np.isnan(res)
