"""Metrics (paper, section 3.2) against hand-computed values, and the registry."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cartonist import Design, Dims, MechanismSpec, build_pattern, synthesize
from cartonist.checks import metrics as M
from cartonist.checks.audit import audit
from cartonist.layout.folding import folding_sequence
from cartonist.model.board import ZERO_BOARD
from cartonist.model.transforms import hinge_rotation

HALF_PI = math.pi / 2


def panel_count(pattern) -> float:
    """A user metric for the registry tests: the number of panels."""
    return float(len(pattern.panels))


# -- the integrator -----------------------------------------------------------------
def _turn(a, b, degrees, n=5):
    return np.array([hinge_rotation(a, b, t) for t in np.linspace(0.0, degrees, n)])


@given(w=st.floats(0.5, 300), h=st.floats(0.5, 300), x0=st.floats(-500, 500), y0=st.floats(-500, 500),
       deg=st.floats(5, 180))
def test_rectangle_turning_about_an_edge_sweeps_theta_A_c(w, h, x0, y0, deg):
    # rectangle [x0, x0 + w] x [y0, y0 + h] turning about its bottom edge: c = h / 2
    rect = np.array([(x0, y0), (x0 + w, y0), (x0 + w, y0 + h), (x0, y0 + h)])
    want = math.radians(deg) * (w * h) * (h / 2)
    assert M.trajectory_integral(rect, _turn((x0 + w, y0), (x0, y0), deg, 9)) == pytest.approx(want, rel=1e-7)
    # 4 sub-steps (the default in the patterns): Romberg error grows as theta^6
    got = M.trajectory_integral(rect, _turn((x0 + w, y0), (x0, y0), deg, 5))
    assert got == pytest.approx(want, rel=1e-6 * (deg / 90) ** 6 + 1e-9)


def test_rectangle_90_degrees_exact_value():
    rect = np.array([(0, 0), (40, 0), (40, 10), (0, 10)], float)  # A = 400, c = 5
    assert M.trajectory_integral(rect, _turn((40, 0), (0, 0), 90)) == pytest.approx(HALF_PI * 400 * 5, rel=1e-6)
    # finer time sampling converges to the same value
    assert M.trajectory_integral(rect, _turn((40, 0), (0, 0), 90, 33)) == pytest.approx(HALF_PI * 2000, rel=1e-9)


def test_riding_panel_off_the_axis_and_a_non_convex_panel():
    # an L-shaped panel lying 7 mm beyond the axis (riding, coplanar): the
    # integrand is the distance to the axis, 7 + y
    L = np.array([(0, 0), (3, 0), (3, 1), (1, 1), (1, 2), (0, 2)], float) + [0, 7]
    got = M.trajectory_integral(L, _turn((10, 0), (-10, 0), 90))
    # area 4, y-moment of the L about y = 7: 3 * 0.5 + 1 * 1.5 = 3
    assert got == pytest.approx(HALF_PI * (7 * 4 + 3), rel=1e-6)


def test_quadrature_is_exact_for_quadratics():
    L = np.array([(0, 0), (3, 0), (3, 1), (1, 1), (1, 2), (0, 2)], float)
    for level in (0, 2):
        q, w = M.polygon_quadrature(L, level)
        assert w.sum() == pytest.approx(4.0, abs=1e-12)
        assert w @ q[:, 0] == pytest.approx(5.0, abs=1e-12)  # 4.5 + 0.5
        assert w @ (q[:, 1] ** 2) == pytest.approx(10 / 3, abs=1e-12)  # 1 + 7/3
        assert w @ (q[:, 0] * q[:, 1]) == pytest.approx(9 / 4 + 3 / 4, abs=1e-12)


def test_integrator_rejects_bad_input():
    sq = np.array([(0, 0), (1, 0), (1, 1), (0, 1)], float)
    with pytest.raises(ValueError):
        M.trajectory_integral(sq, _turn((1, 0), (0, 0), 90, 4))  # 3 intervals: not a power of two
    with pytest.raises(ValueError):
        M.polygon_quadrature(sq[:2])
    with pytest.raises(ValueError):
        M.folding_ease_steps(synthesize((120, 80, 50), seed=1), substeps=3)


# -- a hand-made design: a cross net, a 123-lock on top, four glue tabs --------------
L_, W_, H_ = 100.0, 60.0, 40.0
LOCK = {"foot_w": 10.0, "foot_d": 10.0, "tongue_hw": 15.0, "tongue_d": 12.0, "side_k": 20.0}


@pytest.fixture(scope="module")
def cross():
    lock = MechanismSpec("lock_123", "top", "front", tuple(LOCK.items()))
    tabs = [MechanismSpec("glue_tab", f, e, (("depth", 10.0), ("length", 30.0)))
            for f, e in (("front", "left"), ("front", "right"), ("rear", "left"), ("rear", "right"))]
    creases = (("bottom", "front"), ("bottom", "rear"), ("bottom", "left"), ("bottom", "right"), ("top", "rear"))
    # the paper's geometry (zero board, the first rules), which the numbers below are worked for
    d = Design(Dims(L_, W_, H_), creases, (lock, *tabs), board=ZERO_BOARD, rules=1)
    p = build_pattern(d)
    assert audit(p).ok
    return p


# By hand. The lock's four flaps tile the top (L x W) and add: two feet of
# 10 x 10 less a 4 mm chamfer (f = 0.4 * 10) each, 2 * (100 - 8) = 184, and a
# tongue 2 * (15 - 0.5) = 29 wide, 12 deep, less two 4.8 mm chamfers
# (0.4 * min(14.5, 12)): 348 - 4.8^2 = 324.96. Each tab is a trapezoid with
# parallel sides 40 (the seam) and 30, 10 deep: 350.
LOCK_OVERLAP = 184 + 324.96
TAB = 350.0
S_HAND = LOCK_OVERLAP + 4 * TAB  # 1908.96
AREA_HAND = 2 * (L_ * W_ + W_ * H_ + H_ * L_) + S_HAND  # 26708.96
# The flat layout: the bottom with the four walls round it; the side flaps
# (apex k = 20) stick out past left and right, the female (W/2 + foot 10) past
# front and the male (W/2 + tongue 12) past rear; the tabs sit in the corners.
AABB_HAND = (L_ + 2 * H_ + 2 * 20) * (W_ + 2 * H_ + (W_ / 2 + 10) + (W_ / 2 + 12))  # 220 * 222


def test_hand_made_design_W_and_S(cross):
    assert cross.area == pytest.approx(AREA_HAND, abs=1e-9)
    x0, y0, x1, y1 = M.flat_bounds(cross)
    assert (x1 - x0, y1 - y0) == pytest.approx((220.0, 222.0), abs=1e-9)
    assert M.material_efficiency(cross) == pytest.approx(AREA_HAND / AABB_HAND, abs=1e-12)
    assert M.material_efficiency(cross) == pytest.approx(26708.96 / 48840, abs=1e-12)
    assert M.stability(cross) == pytest.approx(S_HAND, abs=1e-9)
    assert M.mechanism_overlaps(cross) == pytest.approx([LOCK_OVERLAP, TAB, TAB, TAB, TAB], abs=1e-9)
    assert M.weakest_mechanism_stability(cross) == pytest.approx(LOCK_OVERLAP, abs=1e-9)
    assert M.evaluate(cross, ("efficiency", "stability", "weakest")) == pytest.approx(
        {"efficiency": AREA_HAND / AABB_HAND, "stability": S_HAND, "weakest": LOCK_OVERLAP})


def _steps_by_moving(p):
    seq = folding_sequence(p)
    e = M.folding_ease_steps(p, sequence=seq)
    return {frozenset(p.panels[i].name for i in seq.moving(k)): v for k, v in enumerate(e)}, seq, e


def test_hand_made_design_folding_ease_steps(cross):
    by, seq, e = _steps_by_moving(cross)
    # first moments (integral of the distance to the crease) by hand:
    tab = 10 ** 2 * (40 + 2 * 30) / 6  # trapezoid h^2 (a + 2b) / 6 = 1666.67
    side = (W_ * 20 / 2) * 20 / 3  # triangle: area 600, centroid k/3 from its base
    trap = 30 ** 2 * (100 + 2 * 60) / 6  # the lock's hip trapezoids: 33000
    foot = 100 * 35 - 8 * (40 - 4 / 3)  # 10 x 10 at y 30..40 less the chamfer at y ~ 38.67
    female = trap + 2 * foot
    male = trap + 29 * 12 * 36 - 2 * 11.52 * (42 - 4.8 / 3)
    wall = W_ * H_ * H_ / 2  # left wall about its crease: 2400 * 20
    riding_side = 600 * H_ + side  # the flat side flap rides 40 mm further out
    want = {
        frozenset({"glue_tab_front_left", "glue_tab_front_right"}): 2 * tab,
        frozenset({"glue_tab_rear_left", "glue_tab_rear_right"}): 2 * tab,
        frozenset({"left", "lock_side_left_top"}): wall + riding_side,
        frozenset({"right", "lock_side_right_top"}): wall + riding_side,
        frozenset({"lock_female_front_top"}): female,
        frozenset({"lock_side_left_top", "lock_side_right_top"}): 2 * side,
        frozenset({"lock_male_rear_top"}): male,
    }
    for moving, moment in want.items():
        assert by[moving] == pytest.approx(-HALF_PI * moment, rel=2e-6), sorted(moving)
    # the whole ease, and the weights per step kind
    kinds = M.folding_ease_by_kind(cross)
    assert sum(kinds.values()) == pytest.approx(float(e.sum()), rel=1e-12)
    assert kinds["glue_tab"] == pytest.approx(-HALF_PI * 4 * tab, rel=2e-6)
    assert kinds["lock_123"] == pytest.approx(-HALF_PI * (female + 2 * side + male), rel=2e-6)
    assert kinds["tuck_and_tongue"] == 0.0
    assert M.folding_ease(cross) == pytest.approx(float(e.sum()), rel=1e-12)
    w = {"trunk": 0.5, "glue_tab": 2.0, "lock_123": 0.0}
    assert M.folding_ease(cross, w) == pytest.approx(0.5 * kinds["trunk"] + 2 * kinds["glue_tab"], rel=1e-12)


def _reference_steps(p, level=3):
    """E_i from the exact arc lengths |dtheta| * distance-to-axis, no time sampling."""
    seq = folding_sequence(p)
    v = p.vertices
    out = []
    for k, stp in enumerate(seq.steps):
        mot = seq.motions_at(np.array([float(k)]), frame="flat")[0]
        turning = {r.panel: r for r in stp.rotations}
        total = 0.0
        for i in seq.moving(k):
            a = i
            while a not in turning:
                a = p.panels[a].parent
            ma = mot[a]
            # the hinge: the crease line at the board's mid-plane (depth 0 at caliper 0)
            c0, c1 = (ma[:3, :3] @ np.array([*v[c], -p.hinge_depths[a]]) + ma[:3, 3] for c in p.panels[a].crease)
            axis = (c1 - c0) / np.linalg.norm(c1 - c0)
            q, w = M.polygon_quadrature(p.panel_outline(i, 32), level)
            x = q @ mot[i][:3, :2].T + mot[i][:3, 3] - c0
            dist = np.linalg.norm(x - np.outer(x @ axis, axis), axis=1)
            total += math.radians(abs(turning[a].end - turning[a].start)) * float(w @ dist)
        out.append(-total)
    return np.array(out)


@pytest.mark.parametrize("seed", range(8))
def test_folding_ease_matches_an_exact_arc_reference(seed):
    # pure rotations about the creases: the zero-thickness model (a board adds level
    # offsets to the motions; its ease is checked against this one below)
    p = synthesize((120, 80, 50), seed=seed, board="zero")
    got = M.folding_ease_steps(p)
    ref = _reference_steps(p)
    assert got.shape == ref.shape and np.all(got <= 0)
    # riding panels that stand at 90 degrees make the integrand nonlinear: the
    # default quadrature stays within 1e-4 of a 64x finer one with exact arcs in time
    np.testing.assert_allclose(got, ref, rtol=1e-4, atol=1e-6 * abs(ref).max())
    assert M.folding_ease(p) == pytest.approx(ref.sum(), rel=1e-4)
    thick = synthesize((120, 80, 50), seed=seed)  # the same design on the default board
    if thick.design.mechanisms == p.design.mechanisms:
        assert M.folding_ease(thick) == pytest.approx(ref.sum(), rel=5e-3)


@pytest.mark.parametrize("seed", range(20))
def test_metric_identities_on_random_designs(seed):
    p = synthesize((120, 80, 50), seed=seed)
    over = M.mechanism_overlaps(p)
    assert sum(over) == pytest.approx(M.stability(p), abs=1e-6)
    opening = [o for o, m in zip(over, p.design.mechanisms) if m.type in ("tuck_and_tongue", "lock_123")]
    assert M.weakest_mechanism_stability(p) == pytest.approx(min(opening), abs=1e-9)
    assert 0 < M.material_efficiency(p) <= 1
    # exact bounds hold the sampled ones, within the arcs' chord error
    x0, y0, x1, y1 = M.flat_bounds(p)
    s0, t0, s1, t1 = p.bounds
    assert x0 <= s0 + 1e-9 and y0 <= t0 + 1e-9 and x1 >= s1 - 1e-9 and y1 >= t1 - 1e-9
    assert max(s0 - x0, t0 - y0, x1 - s1, y1 - t1) < 0.01


def test_exact_bounds_of_an_arc():
    # the tuck's rounded corners reach past their end points: a design with a
    # tongue has arcs on the outline's extremes
    for seed in range(60):
        p = synthesize((120, 80, 50), seed=seed)
        if any(any(pp.bulges) for pp in p.panels):
            break
    pts = np.vstack([p.panel_outline(i, 256) for i in range(len(p.panels))])
    fine = (pts[:, 0].min(), pts[:, 1].min(), pts[:, 0].max(), pts[:, 1].max())
    assert M.flat_bounds(p) == pytest.approx(fine, abs=1e-4)


def test_weights_are_validated():
    p = synthesize((120, 80, 50), seed=3)
    for bad in ({"tabs": 1.0}, {"trunk": -1.0}, {"trunk": float("nan")}, {"trunk": True}):
        with pytest.raises(ValueError):
            M.folding_ease(p, bad)
    with pytest.raises(TypeError):
        M.folding_ease(p, [("trunk", 1.0)])


# -- the registry ------------------------------------------------------------------------
def test_builtin_metrics_are_registered():
    assert set(M.DEFAULT_METRICS) <= set(M.metric_names())
    assert "weakest" in M.metric_names()
    assert M.get_metric("ease").uses_weights and M.get_metric("efficiency").higher_is_better


def test_register_a_metric_by_function_and_by_path():
    p = synthesize((120, 80, 50), seed=5)
    try:
        m = M.register_metric("panels_t", panel_count, description="panels")
        assert m.path == "tests.test_metrics:panel_count"
        assert M.evaluate(p, ("panels_t", "stability"))["panels_t"] == len(p.panels)
        with pytest.raises(ValueError, match="already registered"):
            M.register_metric("panels_t", panel_count)
        M.register_metric("panels_t", "tests.test_metrics:panel_count", higher_is_better=False, replace=True)
        assert not M.get_metric("panels_t").higher_is_better
        assert M.get_metric("panels_t")(p) == len(p.panels)
    finally:
        M.unregister_metric("panels_t")
    with pytest.raises(ValueError, match="unknown metric"):
        M.get_metric("panels_t")


@pytest.mark.parametrize("name", ["", "Efficiency", "1x", "a-b", "x" * 41, "ease_norm", None])
def test_bad_metric_names(name):
    with pytest.raises(ValueError):
        M.register_metric(name, panel_count)


@pytest.mark.parametrize("path", ["nomodule_xyz:f", "math:nothing_here", "math", "a:b:c", "math:pi"])
def test_bad_metric_paths(path):
    with pytest.raises(ValueError):
        M.register_metric("bad_path", path)
    assert "bad_path" not in M.metric_names()


def test_a_metric_must_return_a_finite_number():
    p = synthesize((120, 80, 50), seed=5)
    try:
        M.register_metric("nan_metric", lambda pat: float("nan"))
        M.register_metric("str_metric", lambda pat: "many")
        with pytest.raises(ValueError, match="finite"):
            M.evaluate(p, ("nan_metric",))
        with pytest.raises(ValueError, match="not a number"):
            M.evaluate(p, ("str_metric",))
    finally:
        M.unregister_metric("nan_metric")
        M.unregister_metric("str_metric")
