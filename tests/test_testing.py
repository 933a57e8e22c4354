"""walker.testing: its trials are the engine's, its contacts pymunk's, its messages say what
touched what; bad input gets a clear error."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

import walker
import walker.testing as wt
from walker.simulation.frame import TRACE_COLUMNS
from walker.simulation.sim import RESULT_FIELDS

ROOM = wt.box_world(6.0, 6.0)


def _flags(run: wt.Walked) -> dict[int, dict[str, bool]]:
    """The trace's contact columns as the contact list says them."""
    out: dict[int, dict[str, bool]] = {}
    for c in run.contacts:
        f = out.setdefault(c.frame, dict.fromkeys(TRACE_COLUMNS[-5:], False))
        if c.space == "physical":
            f["contact_buffer"] = True
            if c.overlaps:
                key = "contact_body_moving" if c.kind in ("moving", "user") else "contact_body_static"
                f[key] = True
        else:
            f["contact_virtual_buffer"] = True
            f["contact_virtual_body"] |= c.overlaps
    return out


def _check_contacts_are_the_trace(run: wt.Walked) -> None:
    flags = _flags(run)
    none = dict.fromkeys(TRACE_COLUMNS[-5:], False)
    for row in run.trace:
        got = flags.get(int(row["frame"]), none)
        assert {k: bool(row[k]) for k in none} == got, int(row["frame"])


def test_a_walk_is_the_engines_trial():
    """The same start poses and entries walked by walker.testing and by walker.simulate give the
    same trial, column by column (wall time aside), and the same trace."""
    world = walker.load_world(walker.bundled_world("exp1"))
    ctrl, policy = walker.ControllerSpec(name="vispoly").build(world)
    trial = walker.BatchSimulation(world, ctrl, policy, seed=3).generate(2)
    run = wt.walk(world, wt.poses(trial.entries), physical=trial.physical_start,
                  virtual=trial.virtual_start, controller="vispoly")
    [ref] = walker.simulate(world, "vispoly", paths=[2], seed=3, trace=True)
    skip = {"wall_time_s", "path", "seed"}
    assert {f: getattr(run.trial, f) for f in RESULT_FIELDS if f not in skip} == \
        {f: getattr(ref, f) for f in RESULT_FIELDS if f not in skip}
    assert np.array_equal(np.column_stack([run.trace[c] for c in TRACE_COLUMNS]), ref.trace)
    assert len(run.resets) == ref.resets == len(ref.reset_events)
    assert [r.frame for r in run.resets] == [e.frame for e in ref.reset_events]
    _check_contacts_are_the_trace(run)


@settings(max_examples=25, deadline=None)
@given(w=st.floats(2.0, 8.0), d=st.floats(2.0, 8.0), fx=st.floats(-0.9, 0.9),
       fy=st.floats(-0.9, 0.9), h=st.floats(-math.pi, math.pi), dist=st.floats(0.0, 5.0),
       ang=st.floats(-4.0, 4.0))
def test_contacts_are_pymunks_and_agree_with_an_independent_distance(w, d, fx, fy, h, dist, ang):
    room = wt.box_world(w, d)
    user = room.user
    x, y = fx * (w / 2 - user.radius_m - 0.01), fy * (d / 2 - user.radius_m - 0.01)
    run = wt.walk(room, wt.forward(dist / 2), wt.turn(ang), wt.forward(dist / 2), wt.stand(1),
                  physical=(x, y, h), virtual=(0.0, 0.0, h))
    _check_contacts_are_the_trace(run)
    walls = shapely.LinearRing(room.physical.boundary)
    for row in run.trace:  # shapely's distance decides wherever it is not within 1e-9 of a radius
        clear = walls.distance(shapely.Point(row["phys_x"], row["phys_y"]))
        for radius, col in ((user.trigger_distance_m, "contact_buffer"),
                            (user.radius_m, "contact_body_static")):
            if abs(clear - radius) > 1e-9:
                assert bool(row[col]) == (clear < radius), (int(row["frame"]), col, clear)
    for r in run.resets:  # counted against the nearest wall
        p = shapely.Point(r.physical_pose.x_m, r.physical_pose.y_m)
        ring = room.physical.boundary
        dists = [shapely.LineString([ring[i], ring[(i + 1) % 4]]).distance(p) for i in range(4)]
        i = int(np.argmin(dists))
        assert r.trigger_kind == "wall"
        if sorted(dists)[1] - dists[i] > 1e-9:
            assert r.trigger == room.physical.describe_object(i)


def test_moves_make_the_frames_they_say():
    user = ROOM.user
    run = wt.walk(ROOM, wt.forward(0.52), wt.turn_deg(90), wt.stand(3), physical=(0, 0, 0))
    t = run.trace
    assert len(t) == 11 + 20 + 3  # 0.52 m at 0.05 m per frame; 90° at 4.5°; 3 frames still
    assert t["virt_x"][10] == pytest.approx(0.52) and t["virt_x"][9] == pytest.approx(0.5)
    assert t["virt_heading_rad"][30] == pytest.approx(math.pi / 2)
    assert list(t["mode"][31:]) == [3, 3, 3]
    v = wt.walk(ROOM, wt.velocities([(0.0, 1.0, 0.0)] * 10), physical=(0, 0, math.pi / 2))
    assert v.trace["phys_y"][-1] == pytest.approx(10 * user.timestep_s)
    assert v.trace["phys_x"][-1] == pytest.approx(0.0)


def test_identity_gains_move_the_physical_user_as_the_virtual_one():
    run = wt.walk(ROOM, wt.forward(1.0), wt.turn_deg(-90), wt.forward(1.0),
                  physical=(-1.0, 0.0, 0.0), virtual=(10.0, 20.0, math.pi / 2))
    t = run.trace
    assert (t["g_r"] == 1.0).all() and (t["g_t"] == 1.0).all()
    assert (t["phys_x"][-1], t["phys_y"][-1]) == pytest.approx((0.0, -1.0))
    assert (t["virt_x"][-1], t["virt_y"][-1]) == pytest.approx((11.0, 21.0))


def test_a_mover_in_the_virtual_world_is_a_virtual_contact_only():
    mover = wt.Mover(radius_m=0.5, track=[(1.0, 0.0)], virtual=True)
    run = wt.walk(ROOM, wt.forward(1.0), physical=(-2.0, 0.0, 0.0), virtual=(0.0, 0.0, 0.0),
                  movers=[mover])
    assert run.contacts_with(space="virtual", kind="moving")
    assert not run.contacts_with(space="physical")
    wt.assert_no_reset(run)
    with pytest.raises(AssertionError, match="moving obstacle 1 in the virtual world"):
        wt.assert_no_contact(run, space="virtual")


def test_a_user_inside_a_parked_cart_is_in_contact_at_once():
    cart = wt.Mover(radius_m=1.2, sides=4, track=[(0.0, 0.0)], name="cart")
    run = wt.walk(ROOM, wt.forward(0.1), physical=(0.0, 0.0, 0.0), movers=[cart])
    first = run.contacts_with(space="physical")[0]
    assert (first.frame, first.shape, first.obj) == (0, "centre", "moving obstacle 1 'cart'")
    assert wt.assert_reset(run, kind="moving").frame <= 1


def test_failure_messages_say_what_touched_what_where_and_when():
    run = wt.walk(ROOM, wt.forward(1.0), physical=(2.25, 0.0, 0.0))
    with pytest.raises(AssertionError, match=r"expected no reset; reset at frame 2 \(t = 0\.10 "
                       r"s\) at physical \(2\.400, 0\.000\) against wall 2 \(3, -3\)-\(3, 3\)"):
        wt.assert_no_reset(run)
    with pytest.raises(AssertionError, match=r"within 2 frames; the first came later"):
        wt.assert_reset(run, within_frames=2)
    with pytest.raises(AssertionError, match=r"buffer touched wall 2 .* physical world at frame 1"):
        wt.assert_no_contact(run, shape="buffer")
    with pytest.raises(AssertionError, match="expected a reset against a moving; none came"):
        wt.assert_reset(run, kind="moving")
    assert wt.assert_reset(run, within_frames=3).trigger_kind == "wall"
    wt.assert_no_contact(run)  # the body itself never touched the wall


@pytest.mark.parametrize("call, error", [
    (lambda: wt.walk(ROOM, physical=(0, 0, 0)), "at least one move"),
    (lambda: wt.walk(ROOM, wt.forward(0.0), physical=(0, 0, 0)), "make no frame"),
    (lambda: wt.walk(ROOM, wt.forward(1), physical=(0, 0)), r"physical: expected \(x_m"),
    (lambda: wt.walk(ROOM, wt.forward(1), physical=(0, math.nan, 0)), "finite"),
    (lambda: wt.walk(ROOM, "forward", physical=(0, 0, 0)), "move 0: expected"),
    (lambda: wt.forward(-1.0), "non-negative"),
    (lambda: wt.turn(math.inf), "finite"),
    (lambda: wt.stand(1.5), "non-negative integer"),
    (lambda: wt.poses([(0, 0)]), "3 numbers per frame"),
    (lambda: wt.velocities([]), "non-empty"),
    (lambda: wt.walk(ROOM, wt.forward(1), physical=(0, 0, 0), movers=[wt.Mover()]),
     "one of track"),
    (lambda: wt.walk(ROOM, wt.forward(1), physical=(0, 0, 0),
                     movers=[wt.Mover(track=[(0, 0)], sides=2)]), "sides"),
    (lambda: wt.walk(ROOM, wt.forward(1), physical=(0, 0, 0), controller=3), "controller"),
    (lambda: wt.walk(ROOM, wt.forward(1), physical=(0, 0, 0), controller="nonesuch"),
     "nonesuch"),
    (lambda: wt.box_world(0, 3), "width_m"),
    (lambda: wt.walk("exp4", wt.forward(1), physical=(0, 0, 0)), "moved by the orca path model"),
])
def test_bad_input_gets_a_clear_error(call, error):
    with pytest.raises((ValueError, TypeError, walker.WalkerError), match=error):
        call()


def test_controllers_by_name_class_and_instance_are_the_same():
    from walker.controllers import make_controller

    kw = dict(physical=(-2.0, 0.5, 0.3), virtual=(0.0, 0.0, 0.0))
    moves = (wt.forward(3.0), wt.turn_deg(120), wt.forward(2.0))
    by_name = wt.walk(ROOM, *moves, controller="s2c", **kw)
    cls = type(make_controller("s2c"))
    by_class = wt.walk(ROOM, *moves, controller=cls, **kw)
    by_instance = wt.walk(ROOM, *moves, controller=cls(), reset="two_one", **kw)
    for other in (by_class, by_instance):
        assert np.array_equal(other.trace, by_name.trace)
        assert other.resets == by_name.resets


def test_a_world_by_name_file_and_mapping(tmp_path):
    a = wt.world_of("exp1")
    b = wt.world_of(walker.bundled_world("exp1"))
    assert a.physical.n_segs == b.physical.n_segs and a.label == b.label
    w = wt.world_of({"schema": 1, "physical": {"boundary": [[0, 0], [4, 0], [4, 4], [0, 4]]},
                     "virtual": {"boundary": [[0, 0], [40, 0], [40, 40], [0, 40]]}})
    assert w.physical.bounds == (0.0, 0.0, 4.0, 4.0)


def test_the_pytest_plugin_loads_a_world_and_skips_without_one(tmp_path):
    (tmp_path / "test_lab.py").write_text(
        "import walker.testing as wt\n"
        "def test_pillar(walker_world, walker_walk):\n"
        "    run = walker_walk(walker_world, wt.forward(1.0), physical=(1.65, 2.65, 0.0))\n"
        "    assert wt.assert_reset(run).trigger == \"obstacle 'pillar'\"\n"
        "def test_box(walker_box, walker_walk):\n"
        "    wt.assert_no_reset(walker_walk(walker_box(4, 4), wt.forward(0.5), physical=(0, 0, 0)))\n")
    args = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_lab.py"]
    from pathlib import Path

    world = Path(__file__).resolve().parents[1] / "docs" / "tutorials" / "lab.yaml"
    with_world = subprocess.run([*args, "--walker-world", str(world)], cwd=tmp_path,
                                capture_output=True, text=True)
    assert "2 passed" in with_world.stdout, with_world.stdout + with_world.stderr
    without = subprocess.run(args + ["-rs"], cwd=tmp_path, capture_output=True, text=True)
    assert "1 passed, 1 skipped" in without.stdout, without.stdout
    assert "pytest --walker-world FILE" in without.stdout


def test_reset_events_of_a_traced_study_trial_match_its_counts():
    [r] = walker.simulate("worlds/exp4.yaml", "vispoly", paths=1, seed=2, trace=True)
    assert len(r.reset_events) == r.resets
    kinds = walker.load_world("worlds/exp4.yaml").physical.obj_kind
    static = sum(kinds[e.trigger] <= 1 for e in r.reset_events)
    assert static == r.resets_static
