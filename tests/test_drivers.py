"""The drivers (walker.simulation.drivers, walker.simulation.session): an agent that chooses
the controller's gains walks the controller's trial, a tracked person who walks a simulated
trial's physical poses sees its virtual poses again, a tracked person's reset asks for the
policy's turn and ends when it is made; bad frames are refused with one line."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import box, env, make_world
from test_sim import FixedGains, trial

from walker.controllers import make_controller
from walker.errors import ConfigError
from walker.observation import Gains
from walker.resets import make_reset_policy
from walker.simulation.drivers import AgentActions, SimulatedWalker, TrackedPoses
from walker.simulation.frame import TRACE_COLUMNS
from walker.simulation.session import Session, start_trial
from walker.simulation.sim import BatchSimulation, SimOptions
from walker.types import Pose

COL = {name: i for i, name in enumerate(TRACE_COLUMNS)}


@pytest.fixture(scope="module")
def room():
    """10×10 physical room (walls at ±5), 40×40 empty virtual room."""
    return make_world(env(box(-5, -5, 5, 5).tolist()), env(box(-20, -20, 20, 20).tolist()))


def _sim(world, controller, *, driver=None, slots=1, trace=False):
    c = make_controller(controller) if isinstance(controller, str) else controller
    return BatchSimulation(world, c, make_reset_policy(c.default_reset), seed=0, n_slots=slots,
                           options=SimOptions(trace=trace), driver=driver)


def _row(r):
    row = r.row()
    row.pop("wall_time_s")
    return row


@pytest.mark.parametrize("controller", ["s2c", "apf", "vispoly"])
def test_an_agent_choosing_the_controllers_gains_walks_the_controllers_trials(controller):
    """Every trials.csv column but the wall time is the same when an agent gives, each frame,
    the gains the controller would have chosen (from a second instance of it, fed the same
    observation), for two trials in lockstep with resets."""
    world = make_world(env(box(-3, -3, 3, 3).tolist(), [box(0.5, 0.5, 1.5, 1.5).tolist()]),
                       env(box(-20, -20, 20, 20).tolist()))
    trials = [trial((-1.0, -1.0, 0.3), (0.0, 0.0, 0.3), [[6.0, 1.0], [2.0, 7.0]], 0),
              trial((1.8, -2.0, 2.0), (0.0, 0.0, 2.0), [[-5.0, 4.0], [3.0, 3.0]], 1)]
    expected = sorted(_sim(world, controller, slots=2).run_trials(trials), key=lambda r: r.path)
    assert sum(r.resets for r in expected) > 0
    agent = AgentActions()
    sim = _sim(world, controller, driver=agent, slots=2)
    mirror = make_controller(controller)
    mirror.bind(sim.world, sim.n_slots)
    for b in range(sim.n_slots):
        mirror.start_trial(b)
    session = Session(sim, trials)
    frames = 0
    while sim.live.any():
        g = mirror.decide(session.observe())  # the frame up to its decision
        out = session.frame(gains=Gains(rotation=g.rotation.copy(), translation=g.translation.copy(),
                                        curvature_rad_per_s=g.curvature_rad_per_s.copy()))
        frames += 1
        assert out.live.shape == (2,)
    got = sorted(session.end(), key=lambda r: r.path)
    assert [_row(r) for r in got] == [_row(r) for r in expected]
    assert frames == max(r.frames for r in expected)


def test_a_tracked_person_walking_a_simulated_trial_sees_its_virtual_poses(room):
    """The tracking driver's update is the inverse of the walker's: the physical poses of a
    traced trial with fixed gains (rotation 1.2, translation 0.9, curvature 0.1 rad/s), fed back
    one frame at a time, give the trial's virtual poses (to rounding)."""
    t = trial((0.0, -2.0, 0.0), (0.0, 0.0, 0.0), [[1.0, 0.0], [1.0, 1.5], [-0.5, 2.0]])
    [walked] = _sim(room, FixedGains(), trace=True).run_trials([t])
    assert walked.resets == 0 and walked.frames > 60
    sim = _sim(room, FixedGains(), driver=TrackedPoses())
    session = Session(sim, [start_trial(t.physical_start, t.virtual_start)])
    phys = walked.trace[:, [COL["phys_x"], COL["phys_y"], COL["phys_heading_rad"]]]
    virt = walked.trace[:, [COL["virt_x"], COL["virt_y"], COL["virt_heading_rad"]]]
    seen = np.array([session.frame(physical_pose=p[None]).virtual_pose[0] for p in phys])
    assert np.abs(seen[:, :2] - virt[:, :2]).max() < 1e-9
    turn = np.abs(np.vectorize(math.remainder)(seen[:, 2] - virt[:, 2], 2 * math.pi))
    assert turn.max() < 1e-9
    [r] = session.end()
    assert r.frames == walked.frames and r.resets == 0
    assert r.physical_distance_m == pytest.approx(walked.physical_distance_m, abs=1e-9)
    assert r.virtual_distance_m == pytest.approx(walked.virtual_distance_m, abs=1e-6)


@pytest.mark.parametrize("policy", ["r2c", "freeze"])
def test_a_tracked_reset_asks_for_the_policys_turn_and_ends_when_it_is_made(room, policy):
    """Walking at the wall starts a reset whose turn is the reset policy's physical turn toward
    the room's centre (a half turn here: R2C's 2:1 turn the long way round, 2π − π; the
    freeze-turn toward R2C's target the short way); turning it in steps of 5° ends the reset,
    and the virtual heading has turned a full circle for the 2:1 turn, not at all for the
    freeze-turn, while the virtual position held."""
    ctrl = make_controller("none")
    pol = make_reset_policy("r2c") if policy == "r2c" else make_reset_policy("freeze", toward="r2c")
    sim = BatchSimulation(room, ctrl, pol, seed=0, n_slots=1, driver=TrackedPoses())
    session = Session(sim, [start_trial(Pose(x_m=3.0, y_m=0.0, heading_rad=0.0),
                                        Pose(x_m=0.0, y_m=0.0, heading_rad=0.0))])
    x, h = 3.0, 0.0
    out = None
    for _ in range(40):  # walk +x toward the wall at x = 5, 0.05 m a frame
        x += 0.05
        out = session.frame(physical_pose=[[x, 0.0, h]])
        if out.reset_started[0]:
            break
    assert out.reset_started[0]
    nxt = session.frame(physical_pose=[[x, 0.0, h]])
    assert nxt.resetting[0]
    left = nxt.reset_turn_left_rad[0]
    v0 = nxt.virtual_pose[0].copy()
    target = math.pi  # R2C: toward the centre, behind the user
    assert abs(abs(left) - math.pi) < 1e-9
    step = math.copysign(math.radians(5.0), left)
    turned = 0.0
    virtual_turn = 0.0
    last_v = v0[2]
    while abs(turned) < abs(left) - 1e-12:
        d = step if abs(left - turned) > abs(step) else left - turned
        h += d
        turned += d
        out = session.frame(physical_pose=[[x, 0.0, h]])
        virtual_turn += math.remainder(out.virtual_pose[0, 2] - last_v, 2 * math.pi)
        last_v = out.virtual_pose[0, 2]
        assert out.virtual_pose[0, :2] == pytest.approx(v0[:2])  # the virtual position holds
    out = session.frame(physical_pose=[[x, 0.0, h]])
    assert not out.resetting[0]
    if sim.policy.execution == "freeze":
        assert virtual_turn == pytest.approx(0.0, abs=1e-9)
    else:
        assert abs(virtual_turn) == pytest.approx(2 * math.pi, abs=1e-6)
    assert math.cos(h - target) == pytest.approx(1.0)
    [r] = session.end()
    assert r.resets == 1 and r.reset_frames > 0


def test_a_tracked_step_into_a_wall_is_not_undone_but_resets(room):
    sim = _sim(room, "none", driver=TrackedPoses())
    session = Session(sim, [start_trial(Pose(x_m=4.6, y_m=0.0, heading_rad=0.0),
                                        Pose(x_m=0.0, y_m=0.0, heading_rad=0.0))])
    out = session.frame(physical_pose=[[4.9, 0.0, 0.0]])  # the body (0.25 m) overlaps the wall
    assert out.physical_pose[0] == pytest.approx([4.9, 0.0, 0.0])
    assert out.reset_started[0]
    [r] = session.end()
    assert r.undone_frames == 1 and r.resets == 1 and r.collision_frames == 1


def test_bad_frames_are_refused_with_one_line(room):
    sim = _sim(room, "none", driver=TrackedPoses())
    session = Session(sim, [start_trial(Pose(x_m=0.0, y_m=0.0, heading_rad=0.0),
                                        Pose(x_m=0.0, y_m=0.0, heading_rad=0.0))])
    with pytest.raises(ConfigError, match=r"physical_pose must have shape \(1, 3\)"):
        session.frame(physical_pose=[0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ConfigError, match="finite"):
        session.frame(physical_pose=[[math.nan, 0.0, 0.0]])
    with pytest.raises(ConfigError, match="needs physical_pose"):
        session.frame()
    agent = _sim(room, "none", driver=AgentActions())
    s2 = Session(agent, [trial((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), [[1.0, 0.0]])])
    with pytest.raises(ConfigError, match="needs gains"):
        s2.frame()
    with pytest.raises(ConfigError, match="gains.rotation must be finite"):
        s2.frame(gains=Gains(rotation=np.array([math.inf]), translation=np.ones(1),
                             curvature_rad_per_s=np.zeros(1)))
    with pytest.raises(ValueError, match="frame by frame"):
        next(iter(agent.run_trials([trial((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), [[1.0, 0.0]])])))
    with pytest.raises(ConfigError, match="holds 1 trials"):
        Session(_sim(room, "none", driver=AgentActions()), [trial((0, 0, 0), (0, 0, 0), [[1, 0]])] * 2)


def test_a_driver_and_plugins_are_checked_against_their_protocols(room):
    class Half:  # a controller that implements only part of the protocol
        name = "half"
        default_reset = "r2c"
        PARAMS = {}
        params = {}

        def bind(self, world, n_slots):
            pass

        def decide(self, obs):
            raise AssertionError

    with pytest.raises(ConfigError, match=r"controller 'Half' lacks .*start_trial.*compiled_state"):
        BatchSimulation(room, Half(), make_reset_policy("r2c"), seed=0, n_slots=1)
    with pytest.raises(ConfigError, match="not a walker driver"):
        _sim(room, "none", driver=object())
    assert type(_sim(room, "none").driver) is SimulatedWalker


@pytest.mark.parametrize("controller", ["arc", "vispoly"])
def test_a_tracked_session_decides_the_same_compiled_or_in_python(room, controller):
    """The tracking driver's gains are the controller's: a session deciding in the compiled
    loop (the default) and one deciding in Python (``SimOptions(fused=False)``) give the same
    virtual poses, gains and resets for a walk that meets the walls."""
    outs = []
    for fused in (True, False):
        c = make_controller(controller)
        sim = BatchSimulation(room, c, make_reset_policy(c.default_reset), seed=0, n_slots=1,
                              options=SimOptions(fused=fused), driver=TrackedPoses())
        session = Session(sim, [start_trial(Pose(x_m=0.0, y_m=-1.0, heading_rad=0.4),
                                            Pose(x_m=0.0, y_m=0.0, heading_rad=0.0))])
        x, y, h, rows = 0.0, -1.0, 0.4, []
        for _ in range(900):
            if sim.mode[0] == 1:
                h += math.copysign(min(abs(sim.turn_left[0, 0]), 0.05), sim.turn_left[0, 1])
            else:
                x, y = x + 0.03 * math.cos(h), y + 0.03 * math.sin(h)
            out = session.frame(physical_pose=[[x, y, h]])
            rows.append([*out.virtual_pose[0], sim.g_rot[0], sim.g_trans[0], sim.g_curv[0],
                         out.reset_started[0]])
        outs.append((np.array(rows), session.end()[0].resets))
    assert outs[0][1] == outs[1][1] > 0
    assert np.array_equal(outs[0][0], outs[1][0])
