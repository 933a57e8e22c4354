"""Several users in one physical room (docs/model.md#users): each user's body is a moving
obstacle in the others' physical worlds, users walk in lockstep, one row per user per trial."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import box, env, make_world

import walker
from walker.cli import main
from walker.geometry.forces import messinger_force
from walker.geometry.visibility import visibility_kernel
from walker.observation import Observation
from walker.paths import TrialPath, expand_waypoints, generate_group, generate_trial
from walker.resets import make_reset_policy
from walker.simulation.experiment import Study, read_trials, run_study
from walker.simulation.frame import TRACE_COLUMNS
from walker.simulation.sim import BatchSimulation, SimOptions
from walker.types import Pose
from walker.world import ObjectKind

COL = {c: i for i, c in enumerate(TRACE_COLUMNS)}
DELTA = math.pi / 40
SQUARE = "worlds/empty-square.yaml"


@pytest.fixture(scope="module")
def room():
    """An empty 10×10 m physical room and a 40×40 m virtual room."""
    return make_world(env(box(-5, -5, 5, 5).tolist()), env(box(-20, -20, 20, 20).tolist()))


def _walk(phys, target, user=0):
    """A straight physical-and-virtual walk from pose ``phys`` to ``target`` (virtual = same)."""
    start = Pose(x_m=phys[0], y_m=phys[1], heading_rad=phys[2])
    entries = expand_waypoints(start, np.array([target], dtype=float), step_m=0.05,
                               turn_step_rad=DELTA)
    return TrialPath(path_index=0, physical_start=start, virtual_start=start, entries=entries,
                     user=user)


def _run(world, group, controller="none", reset="r2fd", **opts):
    sim = BatchSimulation(world, walker.make_controller(controller), make_reset_policy(reset),
                          seed=0, n_slots=1, options=SimOptions(trace=True, users=len(group),
                                                                **opts))
    return sim, sorted(sim.run_trials([group]), key=lambda r: r.user)


# --- one user is what it always was ----------------------------------------------------------------
def test_one_user_walks_exactly_what_a_single_user_walked():
    world = walker.load_world("worlds/exp1.yaml")
    a = walker.simulate(world, "arc", paths=[0, 5], seed=3)
    b = walker.simulate(world, "arc", paths=[0, 5], seed=3, users=1)
    def rows(results):
        return [{k: v for k, v in r.row().items() if k != "wall_time_s"} for r in results]

    assert rows(a) == rows(b)
    assert [(r.users, r.user) for r in a] == [(1, 0), (1, 0)]
    group = generate_group(world, 3, 5, 3)
    single = generate_trial(world, 3, 5)
    assert group[0].physical_start == single.physical_start
    assert np.array_equal(group[0].entries, single.entries)
    assert [t.user for t in group] == [0, 1, 2]


def test_starts_keep_the_users_apart():
    world = walker.load_world("worlds/exp2.yaml")
    need = world.user.trigger_distance_m + world.user.radius_m
    for k in range(20):
        xy = np.array([[t.physical_start.x_m, t.physical_start.y_m]
                       for t in generate_group(world, 0, k, 4)])
        d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
        assert d[np.triu_indices(4, 1)].min() > need, k


# --- the others are obstacles to everything ----------------------------------------------------------
def test_two_users_walking_toward_each_other_reset_before_their_bodies_meet(room):
    _, (a, b) = _run(room, [_walk((-3.0, 0.0, 0.0), (4.0, 0.0)),
                            _walk((3.0, 0.0, math.pi), (-4.0, 0.0), user=1)])
    assert a.status == b.status == "ok"
    assert a.resets_user >= 1 and b.resets_user >= 1
    n = min(len(a.trace), len(b.trace))
    gap = np.hypot(a.trace[:n, COL["phys_x"]] - b.trace[:n, COL["phys_x"]],
                   a.trace[:n, COL["phys_y"]] - b.trace[:n, COL["phys_y"]])
    assert gap.min() > 2 * room.user.radius_m  # the bodies never overlap
    assert a.collisions == b.collisions == 0


def test_a_user_in_front_of_another_is_in_their_visibility_polygon(room):
    sim = BatchSimulation(room, walker.make_controller("none"), make_reset_policy("r2fd"),
                          seed=0, n_slots=1, options=SimOptions(users=2))
    sim._load_next(0, iter([[_walk((-3.0, 0.0, 0.0), (4.0, 0.0)),
                             _walk((0.0, 0.0, math.pi), (-1.0, 0.0), user=1)]]))
    obs = sim.obs
    env_ = obs.physical.env
    assert env_.obj_kind[-1] == ObjectKind.USER and env_.n_users_bodies == 1
    assert obs.others_pose[0, 0, :2].tolist() == [0.0, 0.0] and obs.others_present[0, 0]
    out = np.empty((4096, 2))
    k = visibility_kernel(-3.0, 0.0, obs.physical.segs[0], env_.n_segs, env_.n_static_segs, out)
    ring = out[:k]
    ahead = ring[np.abs(ring[:, 1]) < 0.3]
    assert len(ahead) and np.abs(ahead[:, 0]).max() < 0.6  # the polygon stops at the body


def test_a_user_who_has_finished_leaves_the_room(room):
    sim, (a, b) = _run(room, [_walk((-3.0, 2.0, 0.0), (-2.0, 2.0)),
                              _walk((3.0, -2.0, math.pi), (-3.0, -2.0), user=1)])
    assert a.frames < b.frames and a.status == b.status == "ok"
    body = sim.pm.centres[1, sim.first_body]  # user 1's view of user 0, at the end
    assert body[0] > 500 and not sim.others_present[1, 0]


def test_determinism_with_any_number_of_workers(tmp_path):
    study = Study(worlds=("worlds/exp2.yaml",), controllers=(walker.ControllerSpec(name="arc"),),
                  paths=3, seed=1, users=(2,))

    def rows(out, workers, slots):
        return [{k: v for k, v in r.items() if k != "wall_time_s"}
                for r in run_study(study, tmp_path / out, workers=workers, slots=slots)]

    one = rows("a", 1, 3)
    assert len(one) == 6 and [r["user"] for r in one] == ["0", "1"] * 3
    assert one == rows("b", 2, 1)
    for r in one:
        assert int(r["resets"]) == sum(int(r[k]) for k in ("resets_static", "resets_moving",
                                                           "resets_user"))


@pytest.mark.parametrize("world", ["worlds/pedestrian.yaml", "worlds/exp4.yaml"])
def test_pedestrians_and_orca_crowds_with_several_users(world):
    results = walker.simulate(world, "vispoly", paths=2, seed=2, users=3)
    assert len(results) == 6 and all(r.status == "ok" for r in results)
    assert all(r.resets_user > 0 for r in results)
    if "pedestrian" in world:
        assert sum(r.resets_moving for r in results) > 0


# --- the multi-user baseline ------------------------------------------------------------------------
def test_messinger_force_by_hand():
    # one 1 m wall piece from (0, -0.5) to (0, 0.5), free space on its left (x < 0); the user at
    # (-2, 0): d = (-2, 0), force C·1·d̂/2^λ toward -x
    segs = np.array([[0.0, -0.5, 0.0, 0.5]])
    none = np.zeros((0, 3)), np.zeros(0, dtype=np.bool_)
    fx, fy = messinger_force(-2.0, 0.0, 0.0, segs, 1, *none, 0.00897, 2.656, 3.091, 1.0)
    assert fx == pytest.approx(-0.00897 / 2.0**2.656) and fy == pytest.approx(0.0, abs=1e-15)
    # behind the wall (its solid side): no force
    assert messinger_force(2.0, 0.0, 0.0, segs, 1, *none, 0.00897, 2.656, 3.091, 1.0) == (0, 0)
    # another user 2 m ahead, facing me: k = 1, force 1/2^γ away from them
    other = np.array([[2.0, 0.0, math.pi]]), np.array([True])
    fx, fy = messinger_force(0.0, 0.0, 0.0, segs[:0], 0, *other, 0.00897, 2.656, 3.091, 1.0)
    assert fx == pytest.approx(-1 / 2.0**3.091)
    # both facing away from each other: k = clamp01(-1) = 0
    other = np.array([[2.0, 0.0, 0.0]]), np.array([True])
    assert messinger_force(0.0, 0.0, math.pi, segs[:0], 0, *other, 0.00897, 2.656, 3.091,
                           1.0) == (0, 0)


def test_apf_reset_faces_away_from_the_near_wall(room):
    pol = make_reset_policy("apf")
    pol.bind(room, 1)
    obs = Observation.single(room, (4.4, 0.0, 0.0), (0.0, 0.0, 0.0))
    [d] = pol.directions(obs, np.array([0]))
    assert math.degrees(math.atan2(d[1], d[0])) == pytest.approx(180.0, abs=1e-6)


def test_messinger_apf_runs_with_users_and_resets_with_apf():
    results = walker.simulate(SQUARE, "messinger_apf", paths=2, seed=0, users=3)
    assert all(r.status == "ok" and r.reset_policy == "apf" for r in results)
    single = walker.simulate(SQUARE, "messinger_apf", paths=2, seed=0)
    assert sum(r.resets for r in single) < sum(r.resets for r in results if r.user == 0)


# --- results per user ---------------------------------------------------------------------------------
def test_compare_sweeps_the_number_of_users(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["compare", SQUARE, "--controllers", "arc,messinger_apf", "--users", "1,2",
                 "--paths", "2", "--workers", "1", "--out", str(out)]) == 0
    rows = read_trials(out / "trials.csv")
    assert len(rows) == 2 * 2 * (1 + 2)  # controllers × paths × users over both sweep points
    text = (out / "users.md").read_text()
    assert "| arc |" in text and "| 1 user | 2 users |" in text
    assert (out / "users-empty-square.png").stat().st_size > 0
    report = (out / "report.md").read_text()
    assert "# empty-square, 2 users: arc, messinger_apf" in report
    stats = json.loads((out / "stats.json").read_text())
    assert [s["users"] for s in stats] == [1, 2]


def test_a_study_file_sweeps_users_and_bad_counts_are_one_line(tmp_path, capsys):
    study = tmp_path / "study.yaml"
    study.write_text(f"schema: 1\nworlds: [{walker.bundled_world('empty-square')}]\n"
                     "controllers: [arc]\nusers: [1, 3]\npaths: 1\n")
    assert main(["experiment", str(study), "--workers", "1", "--out", str(tmp_path / "o")]) == 0
    rows = read_trials(tmp_path / "o" / "trials.csv")
    assert sorted((r["users"], r["user"]) for r in rows) == [("1", "0"), ("3", "0"), ("3", "1"),
                                                             ("3", "2")]
    capsys.readouterr()
    for bad in ("0", "1,1", "two"):
        assert main(["run", SQUARE, "--controller", "arc", "--users", bad, "--out",
                     str(tmp_path / "x")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--users" in err
