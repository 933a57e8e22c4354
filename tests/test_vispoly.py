"""Tests for controllers.vispoly (docs/model.md#vispoly): hand-computed slice choices in rooms whose
visibility polygons are their own corners, every paper-text option, agreement of the batch kernel
with explain_frame, moving obstacles, and short simulations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import box, env, make_world, moving
from hypothesis import given, settings
from hypothesis import strategies as st

from walker.controllers import CONTROLLERS, make_controller
from walker.controllers.vispoly import VisPoly, explain_frame
from walker.errors import ConfigError
from walker.geometry.visibility import visibility_polygon
from walker.observation import Observation
from walker.resets import make_reset_policy
from walker.simulation.sim import BatchSimulation
from walker.types import Pose

FULL = 1.0 / 7.5  # rad/s, the authors' 7.6394 °/s
TURN = math.pi / 40


def unit(deg):
    return np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])


@pytest.fixture(scope="module")
def corridor_x():
    """Physical x ∈ [-1, 9], y ∈ [-1, 1] (observer at 0: slice areas 9 (+x), 5, 1 (−x), 5);
    virtual 12 m square centred on the observer (four slices of area 36, mean length 8.485)."""
    return make_world(env(box(-1, -1, 9, 1)), env(box(-6, -6, 6, 6)), name="corridor-x")


@pytest.fixture(scope="module")
def corridor_y():
    """Physical x ∈ [-1, 1], y ∈ [-1, 9]: slice areas 5 (right, bisector (1, 4)), 9 (top,
    bisector exactly +y), 5 (left), 1 (bottom, bisector exactly −y); virtual as corridor_x."""
    return make_world(env(box(-1, -1, 1, 9)), env(box(-6, -6, 6, 6)), name="corridor-y")


def gains(world, phys, virt, delta, **params):
    ctrl = VisPoly(**params)
    ctrl.bind(world, 1)
    g = ctrl.decide(Observation.single(world, phys, virt, delta))
    return float(g.rotation[0]), float(g.translation[0]), float(g.curvature_rad_per_s[0])


def test_registered():
    assert CONTROLLERS["vispoly"] is VisPoly
    assert make_controller("vispoly").default_reset == "r2fd"


def test_polygons_are_the_visibility_polygons(corridor_x):
    ex = explain_frame(corridor_x, (0, 0, 0), (0, 0, 0))
    np.testing.assert_array_equal(ex.physical_polygon, visibility_polygon(corridor_x.physical, (0, 0)))
    np.testing.assert_array_equal(ex.virtual_polygon, visibility_polygon(corridor_x.virtual, (0, 0)))


def test_matches_area_among_eligible_slices(corridor_x):
    # heading 80°: eligible are +x (offset 80°, area 9) and top (offset 66°, area 5); the virtual
    # slice ahead has area 36, so +x (area 9) is the closest
    ex = explain_frame(corridor_x, Pose(x_m=0, y_m=0, heading_rad=math.radians(80)), (0, 0, 0))
    np.testing.assert_allclose(ex.steer_direction, [1, 0], atol=1e-12)
    np.testing.assert_allclose(ex.physical_slice, [[0, 0], [9, -1], [9, 1]])
    np.testing.assert_allclose(ex.virtual_slice, [[0, 0], [6, -6], [6, 6]])


def test_turn_gains_toward_and_away(corridor_x):
    h = math.radians(80)  # v_o = +x is to the right of the heading
    assert gains(corridor_x, (0, 0, h), (0, 0, 0), (0, 0, -TURN))[0] == 1.24
    assert gains(corridor_x, (0, 0, h), (0, 0, 0), (0, 0, TURN)) == (0.67, 1.0, 0.0)
    # parameters are honoured
    assert gains(corridor_x, (0, 0, h), (0, 0, 0), (0, 0, -TURN), toward_rotation_gain=1.1)[0] == 1.1


def test_walk_gains_forward_and_matched(corridor_x):
    h = math.radians(80)
    step = (0.05, 0.0, 0.0)
    rot, trans, curv = gains(corridor_x, (0, 0, h), (0, 0, 0), step)
    assert rot == 1.0 and curv == pytest.approx(-FULL)
    # forward (code): top slice ℓ = (√82 + √2)/2 = 5.23 over 8.49 → 0.62, clamped to 0.86
    assert trans == 0.86
    # matched (paper): ℓ(+x slice) = √82 = 9.055 over 6√2 = 8.485 → 1.067
    _, trans_m, _ = gains(corridor_x, (0, 0, h), (0, 0, 0), step, translation="matched")
    assert trans_m == pytest.approx(math.sqrt(82) / (6 * math.sqrt(2)))


def test_steering_left_curves_left(corridor_x):
    h = math.radians(-80)  # v_o = +x is now to the left
    _, _, curv = gains(corridor_x, (0, 0, h), (0, 0, 0), (0.05, 0.0, 0.0))
    assert curv == pytest.approx(FULL)
    assert gains(corridor_x, (0, 0, h), (0, 0, 0), (0, 0, TURN))[0] == 1.24


def test_target_straight_ahead_counts_as_left(corridor_x):
    _, _, curv = gains(corridor_x, (0, 0, 0), (0, 0, 0), (0.05, 0.0, 0.0))
    assert curv == pytest.approx(FULL)


def test_eligibility_inclusive_vs_strict(corridor_y):
    # heading +x: the top and bottom bisectors are at exactly 90°; inclusive (code) picks the top
    # slice (area 9 is closest to 36), strict (paper) leaves only the right slice (bisector (1, 4))
    ex = explain_frame(corridor_y, (0, 0, 0), (0, 0, 0))
    np.testing.assert_allclose(ex.steer_direction, [0, 1], atol=1e-12)
    ex = explain_frame(corridor_y, (0, 0, 0), (0, 0, 0), eligibility="strict")
    np.testing.assert_allclose(ex.steer_direction, np.array([1, 4]) / math.sqrt(17))


def test_angular_bisector(corridor_y):
    # right slice from (1, -1) at -45° to (1, 9) at 83.66°: angular bisector at 19.33°
    ex = explain_frame(corridor_y, (0, 0, 0), (0, 0, 0), eligibility="strict", bisector="angular")
    mid = 0.5 * (-45 + math.degrees(math.atan2(9, 1)))
    np.testing.assert_allclose(ex.steer_direction, unit(mid), atol=1e-12)


def test_all_slices_eligible_when_none_is_within_90_degrees():
    # observer 0.2 m above the bottom wall of a 10 m wide room; with a 70° slice threshold only
    # the 175° bottom slice survives, its bisector points at −y, 180° from the heading +y: the
    # code falls back to all slices rather than to none
    world = make_world(env(box(-5, -0.2, 5, 10)), env(box(-10, -10, 10, 10)), name="wall")
    for mode in ("inclusive", "strict"):
        ex = explain_frame(world, (0, 0, math.pi / 2), (0, 0, 0), min_slice_angle_deg=70.0,
                           eligibility=mode)
        np.testing.assert_allclose(ex.steer_direction, [0, -1], atol=1e-12)
    # with the default 1° threshold the top slice (bisector +y, area 50, closest to the virtual
    # 100) is eligible and chosen
    ex = explain_frame(world, (0, 0, math.pi / 2), (0, 0, 0))
    np.testing.assert_allclose(ex.steer_direction, [0, 1], atol=1e-12)


def test_no_slice_means_no_redirection():
    # four 90° corner slices, all dropped by a 179° threshold
    world = make_world(env(box(-1, -1, 1, 1)), env(box(-6, -6, 6, 6)), name="square-2")
    ex = explain_frame(world, (0, 0, 0), (0, 0, 0), min_slice_angle_deg=179.0)
    assert ex.physical_slice is None and ex.virtual_slice is None
    assert ex.rotation_gain == 1.0 and ex.translation_gain == 1.0 and ex.curvature_rad_per_s == 0.0


def test_narrow_merge_changes_the_chosen_slice():
    # a 1 cm obstacle edge at x = 4 seen under 0.14°: "drop" (code) skips it, so the slice chosen
    # at heading 0.2 rad is (5, 0)–(5, 5); "merge" (paper) joins the sliver (and the shadow edge
    # beside it) to that slice, which then starts below the x axis
    world = make_world(env(box(-5, -5, 5, 5), [box(4.0, -0.01, 4.5, 0.0)]),
                       env(box(-4, -4, 4, 4)), name="sliver")
    drop = explain_frame(world, (0, 0, 0.2), (0, 0, 0))
    merge = explain_frame(world, (0, 0, 0.2), (0, 0, 0), narrow="merge")
    np.testing.assert_array_equal(drop.physical_polygon, merge.physical_polygon)
    np.testing.assert_allclose(drop.physical_slice, [[0, 0], [5, 0], [5, 5]])
    np.testing.assert_allclose(merge.physical_slice[2], [5, 5])
    assert merge.physical_slice[1, 1] < 0 and 4 <= merge.physical_slice[1, 0] <= 5


def test_kernel_agrees_with_explain_frame(exp1_world):
    rng = np.random.default_rng(3)
    ctrl = VisPoly()
    ctrl.bind(exp1_world, 1)
    hits = 0
    for _ in range(60):
        p = (rng.uniform(-0.5, 0.5), rng.uniform(-5, 5), rng.uniform(-math.pi, math.pi))
        v = (rng.uniform(-10, 5), rng.uniform(-0.5, 0.5), rng.uniform(-math.pi, math.pi))
        step = (0.05 * math.cos(v[2]), 0.05 * math.sin(v[2]), 0.0)
        g = ctrl.decide(Observation.single(exp1_world, p, v, step))
        ex = explain_frame(exp1_world, p, v)
        assert g.translation[0] == ex.translation_gain
        assert g.curvature_rad_per_s[0] == ex.curvature_rad_per_s
        hits += ex.translation_gain != 1.0
    assert hits > 0


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([0.0, 0.5, math.pi / 2, 2.0, math.pi]),
                          st.sampled_from([-1, 1]), st.sampled_from([1.0, 2.0, 3.0]),
                          st.sampled_from([1.0, 4.0])), min_size=1, max_size=8),
       st.lists(st.tuples(st.sampled_from([0.0, 0.3, 1.0]), st.sampled_from([-1, 1]),
                          st.sampled_from([1.0, 2.5]), st.sampled_from([2.0, 5.0])),
                min_size=1, max_size=5),
       st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi),
       st.sampled_from([0.0, 1.0]), st.sampled_from([0.0, 1.0]), st.booleans())
def test_decision_needs_no_sorted_rows(phys, virt, theta_p, theta_v, strict, matched, turning):
    """The kernel hands decide_frame its rows in scan order with the offsets left out
    (slice_rows(lazy=True)); with ties in area and offset everywhere (equal bisectors, slices at
    exactly 90°), the decision equals the one on the rows with every offset, sorted stably."""
    from walker.controllers import vispoly as V
    from walker.geometry.visibility import SLICE_COLUMNS, slice_offset, sort_rows

    def rows(spec, theta, full):
        out = np.zeros((len(spec), SLICE_COLUMNS))
        for r, (offset, side, area, length) in enumerate(spec):
            out[r, 0] = r  # the row's identity
            out[r, V._BX] = math.cos(theta + side * offset)
            out[r, V._BY] = math.sin(theta + side * offset)
            out[r, V._OFFSET], out[r, V._AREA], out[r, V._LENGTH] = np.nan, area, length
            if full:
                slice_offset(out, r, math.cos(theta), math.sin(theta))
        if full:
            sort_rows(out, len(out), V._OFFSET)
        return out

    prm = V.VisPolyParams.of(VisPoly().params)._replace(strict_eligibility=bool(strict),
                                                         matched_translation=bool(matched))
    delta = np.array([0.0, 0.0, 0.1]) if turning else np.array([0.05, 0.0, 0.0])
    results = []
    for full in (False, True):
        ps, vs = rows(phys, theta_p, full), rows(virt, theta_v, full)
        res = np.empty(V._N_R)
        V.decide_frame(ps, len(ps), vs, len(vs), theta_p, theta_v, delta, prm, res)
        results.append((res[[V._R_ROT, V._R_TRANS, V._R_CURV, V._R_STEER_X, V._R_STEER_Y]],
                        ps[int(res[V._R_PHYS]), 0], vs[int(res[V._R_VIRT]), 0]))
    np.testing.assert_array_equal(results[0][0], results[1][0])
    assert results[0][1:] == results[1][1:]


def test_sort_rows_is_stable():
    from walker.geometry.visibility import sort_rows

    rows = np.array([[3.0, 0], [1.0, 1], [3.0, 2], [1.0, 3], [2.0, 4]])
    sort_rows(rows, 5, 0)
    assert rows[:, 1].tolist() == [1, 3, 4, 0, 2]


def test_moving_obstacle_enters_the_virtual_polygon():
    world = make_world(env(box(-5, -5, 5, 5)),
                       env(box(-6, -6, 6, 6), moving=[moving([[3, 0], [3, 1]])]), name="mov")
    near = explain_frame(world, (0, 0, 0), (0, 0, 0), virtual_moving=[[2.0, 0.0]])
    far = explain_frame(world, (0, 0, 0), (0, 0, 0), virtual_moving=[[-4.0, 4.0]])
    ahead_near = np.linalg.norm(near.virtual_slice[1:], axis=1).max()
    ahead_far = np.linalg.norm(far.virtual_slice[1:], axis=1).max()
    assert ahead_near < 2.0 < ahead_far


def test_bad_parameters():
    with pytest.raises(ConfigError, match="bisector"):
        VisPoly(bisector="median")
    with pytest.raises(ConfigError, match="must not exceed"):
        VisPoly(min_translation_gain=1.5)
    with pytest.raises(ValueError, match="bind"):
        VisPoly().decide(Observation.single(make_world(env(box(-5, -5, 5, 5)),
                                                       env(box(-5, -5, 5, 5))), (0, 0, 0),
                                            (0, 0, 0)))


@pytest.mark.parametrize("params", [{}, {"bisector": "angular", "translation": "matched",
                                         "eligibility": "strict", "narrow": "merge"}])
def test_short_simulation_beats_no_redirection(exp1_world, params):
    def resets(name, **kw):
        ctrl = make_controller(name, **kw)
        sim = BatchSimulation(exp1_world, ctrl, make_reset_policy("r2fd"), seed=0, n_slots=4)
        return [r.resets for r in sim.run(range(4))]

    vp = resets("vispoly", **params)
    none = resets("none")
    assert sum(vp) < sum(none)
