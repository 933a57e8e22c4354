"""Live rooms (walker.live, docs/live.md): the protocol's refusals, the room against the
simulation's tracked-pose session, the safety rules, several users, the server and its clients,
recording and replay, the command line. The browser page is tests/test_live_page.py."""

from __future__ import annotations

import asyncio
import json
import math
import subprocess
import sys

import numpy as np
import pytest

import walker.live as live
from walker.controllers import make_controller
from walker.errors import ConfigError
from walker.files.trace import read_trace
from walker.live.protocol import Join, Leave, PoseMessage, ProtocolError, parse_message
from walker.live.record import Recorder, replay
from walker.live.room import LiveRoom
from walker.live.server import LiveServer, ServerThread
from walker.resets import make_reset_policy
from walker.simulation.drivers import TrackedPoses
from walker.simulation.frame import TRACE_COLUMNS
from walker.simulation.session import Session, start_trial
from walker.simulation.sim import BatchSimulation, SimOptions
from walker.types import Pose

RATE = 90.0
DT = 1.0 / RATE


class Clock:
    """A clock the tests move by hand."""

    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    """A 10×10 room (walls at ±5) with a box, a 40×40 virtual room; written to a file, as
    ``walker serve`` reads it."""
    path = tmp_path_factory.mktemp("live") / "room.yaml"
    path.write_text(
        "schema: 1\nphysical:\n  boundary: [[-5, -5], [5, -5], [5, 5], [-5, 5]]\n"
        "  obstacles:\n    - [[2, 2], [2, 3], [3, 3], [3, 2]]\n"
        "virtual:\n  boundary: [[-20, -20], [20, -20], [20, 20], [-20, 20]]\n"
        "name: liveroom\n")
    from walker.files.worldfile import load_world
    return load_world(path)


def _join(user=0, x=0.0, y=0.0, h=0.0):
    return Join(user, None, x, y, h, 0.0)


def _walk(room, clock, u, x, y, h, seq):
    clock.t += DT
    return room.submit(u, PoseMessage(seq, clock.t, x, y, h))


# --- the protocol -------------------------------------------------------------------------------
@pytest.mark.parametrize("text, reason", [
    ("{bad", "not JSON"),
    ("[1, 2]", "a message is a JSON object, got list"),
    ('{"type": "hello"}', "unknown message type \"hello\""),
    ('{"type": "leave", "why": 1}', "leave message: unknown key 'why'"),
    ('{"type": "pose", "seq": 1, "t_s": 0, "x_m": 0, "y_m": 0}', "missing key 'heading_rad'"),
    ('{"type": "pose", "seq": 1.5, "t_s": 0, "x_m": 0, "y_m": 0, "heading_rad": 0}',
     "'seq' must be an integer"),
    ('{"type": "pose", "seq": 1, "t_s": 0, "x_m": "0", "y_m": 0, "heading_rad": 0}',
     "'x_m' must be a number"),
    ('{"type": "pose", "seq": 1, "t_s": 0, "x_m": NaN, "y_m": 0, "heading_rad": 0}',
     "'x_m' must be finite"),
    ('{"type": "pose", "seq": 1, "t_s": 0, "x_m": true, "y_m": 0, "heading_rad": 0}',
     "'x_m' must be a number"),
    ('{"type": "join", "v": 2, "user": 0, "x_m": 0, "y_m": 0, "heading_rad": 0}',
     "protocol version 2 is not served"),
    ('{"type": "join", "v": 1, "user": 0, "token": 5, "x_m": 0, "y_m": 0, "heading_rad": 0}',
     "'token' must be a string"),
    ("x" * 5000, "message of 5000 bytes is over the limit of 4096"),
    (b"\x00\x01", "binary messages are not part of protocol version 1"),
])
def test_a_bad_message_is_refused_with_its_reason(text, reason):
    with pytest.raises(ProtocolError, match=None) as e:
        parse_message(text, max_bytes=4096)
    assert reason in str(e.value)
    assert "\n" not in str(e.value)


def test_good_messages_parse():
    assert parse_message('{"type": "leave"}', max_bytes=100) == Leave()
    j = parse_message('{"type":"join","v":1,"user":2,"x_m":1,"y_m":2,"heading_rad":0.5}',
                      max_bytes=1000)
    assert j == Join(2, None, 1.0, 2.0, 0.5, 0.0)
    p = parse_message('{"type":"pose","seq":3,"t_s":1.5,"x_m":1,"y_m":2,"heading_rad":0.5}',
                      max_bytes=1000)
    assert p == PoseMessage(3, 1.5, 1.0, 2.0, 0.5)


# --- the room is the simulation's tracked session --------------------------------------------------
def test_the_room_answers_what_the_tracked_session_computes(world):
    """A person walking at 1.4 m/s into the wall and turning as the resets ask: every answer's
    virtual pose and gains equal the simulation's tracked-pose Session fed the same poses
    (ARC, a 2-user room with one user); the reset starts, is turned, ends ('done')."""
    clock = Clock()
    room = LiveRoom(world, "arc", users=2, clock=clock, settings={"rate_hz": RATE})
    sim = BatchSimulation(room.world, make_controller("arc"), make_reset_policy("r2fd"), seed=0,
                          n_slots=1, options=SimOptions(users=2), driver=TrackedPoses())
    start = Pose(x_m=0.0, y_m=-1.0, heading_rad=0.3)
    welcome = room.join(_join(0, start.x_m, start.y_m, start.heading_rad))
    assert welcome["virtual"] == {"x_m": 0.0, "y_m": -1.0, "heading_rad": 0.3}
    session = Session(sim, [[start_trial(start, start, 0), start_trial(
        Pose(x_m=-4.0, y_m=-4.0, heading_rad=0.0), start, 1)]])
    session.finish(1)  # only user 0 in the room
    x, y, h = start.x_m, start.y_m, start.heading_rad
    states, a = [], None
    for seq in range(1, 1500):
        if a is not None and a["safety"]["action"] == "reset":
            left = a["reset"]["turn_left_rad"]
            h += math.copysign(min(abs(left), math.pi / 2 * DT), left)
        else:
            x, y = x + 1.4 * DT * math.cos(h), y + 1.4 * DT * math.sin(h)
        assert _walk(room, clock, 0, x, y, h, seq) == []
        assert room.due()
        a = room.step()[0]
        out = session.frame(physical_pose=[[x, y, h], [0.0, 0.0, 0.0]])
        assert [a["virtual"][k] for k in ("x_m", "y_m", "heading_rad")] == out.virtual_pose[0].tolist()
        assert a["gains"]["rotation"] == sim.g_rot[0] and a["gains"]["translation"] == sim.g_trans[0]
        states.append(a["reset"]["state"])
        if states.count("done") >= 2:
            break
    assert states.count("start") >= 2 and states.count("done") >= 2
    i = states.index("start")
    assert states[i + 1] == "turning" and "done" in states[i:]
    [r] = room.close()
    assert r.resets == states.count("start")


def test_join_refuses_a_pose_outside_the_room_or_in_an_obstacle(world):
    room = LiveRoom(world, "s2c", users=1, clock=Clock())
    with pytest.raises(ProtocolError, match="outside the physical room"):
        room.join(_join(0, 7.0, 0.0))
    with pytest.raises(ProtocolError, match="inside a physical obstacle"):
        room.join(_join(0, 2.5, 2.5))
    with pytest.raises(ProtocolError, match="user 3 is not in this room"):
        room.join(_join(3))
    room.join(_join(0))
    with pytest.raises(ProtocolError, match="user 0 is already connected"):
        room.join(_join(0))


# --- the safety rules (docs/live.md#safety) ---------------------------------------------------------
def test_lost_tracking_stops_the_person_and_is_not_applied(world):
    clock = Clock()
    room = LiveRoom(world, "s2c", clock=clock)
    room.join(_join(0))
    _walk(room, clock, 0, 0.01, 0.0, 0.0, 1)
    assert room.step()[0]["safety"]["action"] == "go"
    _walk(room, clock, 0, 1.5, 0.0, 0.0, 2)  # a 1.5 m jump in one pose
    a = room.step()[0]
    assert a["safety"]["action"] == "stop" and "tracking jumped 1.49 m" in a["safety"]["reasons"][0]
    assert a["physical"]["x_m"] == 0.01  # held where it was
    _walk(room, clock, 0, 0.0, 0.0, 3.0, 3)  # a 172° turn in one pose
    a = room.step()[0]
    assert a["safety"]["action"] == "stop" and "tracking turned 172°" in a["safety"]["reasons"][0]
    _walk(room, clock, 0, 0.03, 0.0, 0.0, 4)  # tracking is back near the last good pose
    a = room.step()[0]
    assert a["safety"]["action"] == "go" and a["physical"]["x_m"] == 0.03


def test_a_pose_outside_the_room_or_in_an_obstacle_stops_and_is_held(world):
    clock = Clock()
    room = LiveRoom(world, "none", clock=clock, settings={"max_jump_m": 10.0})
    room.join(_join(0, 4.5, 0.0))
    _walk(room, clock, 0, 5.2, 0.0, 0.0, 1)
    a = room.step()[0]
    assert a["safety"]["action"] == "stop"
    assert "outside the physical room" in a["safety"]["reasons"][0]
    assert a["physical"]["x_m"] == 4.5
    _walk(room, clock, 0, 2.5, 2.5, 0.0, 2)
    a = room.step()[0]
    assert "inside a physical obstacle" in a["safety"]["reasons"][0]


def test_late_stale_and_out_of_order_poses(world):
    clock = Clock()
    room = LiveRoom(world, "s2c", clock=clock)
    room.join(_join(0))
    clock.t = 10.0
    assert room.submit(0, PoseMessage(1, 0.0, 0.0, 0.0, 0.0)) == []  # sets the clock offset
    room.step()
    clock.t = 10.0 + 0.2
    room.submit(0, PoseMessage(2, 0.01, 0.01, 0.0, 0.0))  # arrives 0.19 s later than it should
    a = room.step()[0]
    assert a["safety"]["action"] == "go" and a["warnings"][-1]["code"] == "late"
    clock.t = 10.0 + 1.0
    [stale] = room.submit(0, PoseMessage(3, 0.02, 0.02, 0.0, 0.0))  # 0.98 s old
    assert stale["status"] == "stale" and stale["safety"]["action"] == "stop"
    assert stale["physical"]["x_m"] == 0.01  # not applied
    [err] = room.submit(0, PoseMessage(3, 0.5, 0.0, 0.0, 0.0))
    assert err["type"] == "error" and "out of order" in err["reason"]
    [err] = room.submit(0, PoseMessage(9, 0.01, 0.0, 0.0, 0.0))
    assert err["type"] == "error" and "t_s 0.01 is not after 0.02" in err["reason"]


def test_a_server_that_falls_behind_tells_the_person_to_stop(world):
    clock = Clock()
    room = LiveRoom(world, "s2c", clock=clock)
    room.join(_join(0))
    room.submit(0, PoseMessage(1, clock.t, 0.0, 0.0, 0.0))
    clock.t += 0.2  # the pose waited 18 frame periods before the room stepped
    a = room.step()[0]
    assert a["safety"]["action"] == "stop" and "the server is behind" in a["safety"]["reasons"][0]


def test_a_newer_pose_replaces_one_the_room_has_not_stepped(world):
    clock = Clock()
    room = LiveRoom(world, "s2c", users=2, clock=clock)
    room.join(_join(0))
    room.join(_join(1, -3.0, -3.0))
    assert _walk(room, clock, 0, 0.01, 0.0, 0.0, 1) == []
    assert not room.due()  # user 1 has not sent yet, and no frame period has passed
    clock.t += DT / 2
    [skipped] = _walk(room, clock, 0, 0.02, 0.0, 0.0, 2)
    assert skipped == {"type": "skipped", "seq": 1,
                       "reason": "replaced by pose 2 before the room stepped"}
    assert room.due()  # the first pose has waited a frame period: user 1 is held
    answers = room.step()
    assert set(answers) == {0} and answers[0]["seq"] == 2


def test_a_disconnected_body_stays_then_leaves_and_can_resume(world):
    clock = Clock()
    room = LiveRoom(world, "s2c", users=2, clock=clock, settings={"linger_s": 2.0})
    room.join(_join(0))
    room.join(_join(1, -3.0, -3.0))
    room.disconnect(1)
    _walk(room, clock, 0, 0.01, 0.0, 0.0, 1)
    a = room.step()[0]
    assert [o["user"] for o in a["others"]] == [1]  # still in the room
    clock.t += 1.0
    assert room.expire() == []
    welcome = room.join(_join(1, 0.0, 0.0))  # back within the linger time
    assert welcome["resumed"] and welcome["physical"]["x_m"] == -3.0
    room.disconnect(1)
    clock.t += 2.5
    assert room.expire() == [1]
    _walk(room, clock, 0, 0.02, 0.0, 0.0, 2)
    assert room.step()[0]["others"] == []
    assert [r.user for r in room.results] == [1]
    assert not room.join(_join(1, -3.0, -3.0))["resumed"]  # a new trial


def test_each_user_is_a_body_for_the_other(world):
    """User 1 walks straight at user 0, who stands still: both reset at another user
    (resets_user) before the bodies touch, and see each other in ``others``."""
    clock = Clock()
    room = LiveRoom(world, "none", users=2, clock=clock)
    room.join(_join(0, 0.0, -3.0, math.pi / 2))
    room.join(_join(1, 0.0, 3.0, -math.pi / 2))
    y = 3.0
    for seq in range(1, 600):
        y -= 1.4 * DT
        _walk(room, clock, 0, 0.0, -3.0, math.pi / 2, seq)
        room.submit(1, PoseMessage(seq, clock.t, 0.0, y, -math.pi / 2))
        answers = room.step()
        assert answers[0]["others"][0]["user"] == 1
        if answers[1]["reset"]["state"] == "start":
            break
    assert answers[1]["reset"]["state"] == "start"
    assert y > -3.0 + 2 * room.world.user.radius_m  # before the bodies touch
    results = {r.user: r for r in room.close()}
    assert results[1].resets_user == 1 and results[0].resets_user == 1
    assert results[0].resets_static == results[1].resets_static == 0


def test_settings_are_checked(world):
    with pytest.raises(ConfigError, match="rate_hz"):
        LiveRoom(world, "s2c", settings={"rate_hz": 0})
    with pytest.raises(ConfigError, match="max_jump_m"):
        LiveRoom(world, "s2c", settings={"max_jum_m": 1})


# --- recording and replay -----------------------------------------------------------------------------
def _recorded_session(world, folder, clock):
    """Two users walking at each other and at walls, one leaving and joining again."""
    room = LiveRoom(world, "arc", users=2, clock=clock, recorder=Recorder(folder))
    room.join(_join(0, 0.0, -2.0, 0.2))
    room.join(_join(1, -3.0, 3.0, -0.5))
    p = {0: [0.0, -2.0, 0.2], 1: [-3.0, 3.0, -0.5]}
    last = {0: None, 1: None}
    for seq in range(1, 700):
        for u in (0, 1):
            a = last[u]
            x, y, h = p[u]
            if a is not None and a["safety"]["action"] == "reset":
                left = a["reset"]["turn_left_rad"]
                h += math.copysign(min(abs(left), math.pi / 2 * DT), left)
            else:
                x, y = x + 1.2 * DT * math.cos(h), y + 1.2 * DT * math.sin(h)
            p[u] = [x, y, h]
        clock.t += DT
        for u in (0, 1):
            if room.connected(u):
                room.submit(u, PoseMessage(seq, clock.t, *p[u]))
        answers = room.step()
        for u in answers:
            last[u] = answers[u]
        if seq == 300:
            room.leave(1)
        if seq == 400:
            room.join(_join(1, *p[1]))
            last[1] = None
    results = room.close()
    return room, results


def test_a_recorded_session_replays_every_decision_exactly(world, tmp_path):
    room, results = _recorded_session(world, tmp_path, Clock())
    folder = room.recorder.folder
    assert sorted(r.user for r in results) == [0, 1, 1]
    assert sum(r.resets for r in results) >= 2
    rows = (folder / "trials.csv").read_text().splitlines()
    assert len(rows) == 4
    assert len(list((folder / "traces").glob("*.csv"))) == 3
    rep = replay(folder, out=tmp_path / "again")
    assert rep.difference is None and rep.compared > 1000
    for path in (folder / "traces").glob("*.csv"):  # the traces, with their wall-clock times
        live_trace = read_trace(path)
        replayed = read_trace(tmp_path / "again" / "traces" / path.name)
        assert np.all(np.diff(live_trace["wall_time_s"]) >= 0)
        for name in TRACE_COLUMNS:
            assert np.array_equal(live_trace[name], replayed[name]), name
    assert [r.resets for r in rep.trials] == [r.resets for r in results]
    again = (tmp_path / "again" / "trials.csv").read_text().splitlines()
    strip = [",".join(c for i, c in enumerate(line.split(",")) if i != _wall_col(rows[0]))
             for line in rows]
    assert sorted(strip) == sorted(
        ",".join(c for i, c in enumerate(line.split(",")) if i != _wall_col(rows[0]))
        for line in again)


def _wall_col(header: str) -> int:
    return header.split(",").index("wall_time_s")


def test_replay_finds_a_changed_decision_and_survives_a_killed_server(world, tmp_path):
    room, _ = _recorded_session(world, tmp_path, Clock())
    folder = room.recorder.folder
    d = (folder / "decisions.csv").read_text().splitlines()
    cells = d[500].split(",")
    cells[5] = repr(float(cells[5]) + 1e-12)  # g_r of one frame
    (folder / "decisions.csv").write_text("\n".join(d[:500] + [",".join(cells)] + d[501:]) + "\n")
    rep = replay(folder)
    assert rep.difference is not None and "g_r recorded" in rep.difference
    # a server killed mid-frame: the inputs end in a torn line, no trials.csv was finished
    text = (folder / "inputs.csv").read_text()
    (folder / "inputs.csv").write_text(text[: len(text) // 2].rsplit("\n", 1)[0] + "\npose,3")
    (folder / "decisions.csv").write_text("\n".join(d) + "\n")
    rep = replay(folder, out=tmp_path / "kept")
    assert rep.difference is not None and "were not replayed" in rep.difference
    assert rep.frames > 100 and (tmp_path / "kept" / "trials.csv").exists()


def test_a_recording_that_fails_stops_and_the_room_goes_on(world, tmp_path, capsys):
    """A full disk mid-session: the recording stops, the room walks on, every answer from then
    on warns, the rows written before stay and replay."""
    clock = Clock()
    rec = Recorder(tmp_path)
    room = LiveRoom(world, "s2c", clock=clock, recorder=rec)
    room.join(_join(0))
    for seq in range(1, 30):
        _walk(room, clock, 0, 0.01 * seq, 0.0, 0.0, seq)
        assert room.step()[0]["warnings"] == []

    def full(*args):
        raise OSError(28, "No space left on device")

    rec.frame = full
    _walk(room, clock, 0, 0.30, 0.0, 0.0, 30)
    a = room.step()[0]
    assert a["safety"]["action"] == "go" and a["physical"]["x_m"] == 0.30
    assert a["warnings"][-1]["code"] == "recording_stopped"
    assert "No space left on device" in a["warnings"][-1]["detail"]
    assert "the recording stopped at frame 29" in capsys.readouterr().err
    _walk(room, clock, 0, 0.31, 0.0, 0.0, 31)
    assert room.step()[0]["warnings"][-1]["code"] == "recording_stopped"
    room.close()
    assert replay(rec.folder).frames == 29


def test_replay_refuses_what_is_not_a_session(tmp_path, world):
    with pytest.raises(ConfigError, match="no session.json"):
        replay(tmp_path)
    room, _ = _recorded_session(world, tmp_path / "rec", Clock())
    folder = room.recorder.folder
    info = json.loads((folder / "session.json").read_text())
    info["world_sha256"] = "0" * 64
    (folder / "session.json").write_text(json.dumps(info))
    with pytest.raises(ConfigError, match="changed since the session was recorded"):
        replay(folder)


# --- the server and its clients ---------------------------------------------------------------------
@pytest.fixture
def served(world):
    s = ServerThread(LiveRoom(world, "arc", users=2))
    yield s
    s.close()


def test_a_client_walks_into_a_wall_and_is_told_to_reset(served):
    with live.connect(served.url, user=0) as s:
        x, t = 0.0, 0.0
        for _ in range(400):
            x += 1.4 * DT
            t += DT
            a = s.step(x, -1.0, 0.0, t)
            if a.reset.state == "start":
                break
        assert a.reset.state == "start" and a.safety.action == "reset"
        assert abs(a.reset.turn_left_rad) > 1.0
        assert a.warnings and a.warnings[0]["code"] == "near_obstacle"
        assert s.welcome["room"]["physical"]["rings"][0][0] == [-5.0, -5.0]
        left = s.leave()
        assert left["resets"] == 1


def test_hostile_messages_get_an_error_and_the_room_goes_on(served):
    with live.connect(served.url, user=0, pose=(0.0, 0.0, 0.0)) as a, \
            live.connect(served.url, user=1, pose=(-3.0, -3.0, 0.0)) as b:
        assert "not JSON" in a.send_raw("{nope")["reason"]
        assert "over the limit of 16384" in a.send_raw("x" * 100_000)["reason"]
        assert "already joined" in a.send_raw(json.dumps(
            {"type": "join", "v": 1, "user": 0, "x_m": 0, "y_m": 0, "heading_rad": 0}))["reason"]
        for i in range(1, 20):
            assert b.step(-3.0 + 0.01 * i, -3.0, 0.0, i * DT).status == "ok"
            assert a.step(0.01 * i, 0.0, 0.0, i * DT).safety.action == "go"
    with pytest.raises(live.LiveError, match="user 5 is not in this room"):
        live.connect(served.url, user=5, pose=(0.0, 0.0, 0.0))


def test_the_async_client(served):
    async def walk():
        s = await live.connect_async(served.url, user=1, pose=(1.0, -2.0, 0.0))
        async with s:
            answers = [await s.step(1.0 + 0.01 * i, -2.0, 0.0, i * DT) for i in range(1, 30)]
        return answers

    answers = asyncio.run(walk())
    assert [a.seq for a in answers] == list(range(1, 30))
    assert answers[-1].physical.x_m == pytest.approx(1.29)


def test_a_token_is_required_off_loopback_and_checked(world):
    room = LiveRoom(world, "s2c")
    with pytest.raises(ConfigError, match="give --token"):
        LiveServer(room, "0.0.0.0", 0, None)
    s = ServerThread(room, token="sesame")
    try:
        with pytest.raises(live.LiveError, match="wrong or missing token"):
            live.connect(s.url, user=0, pose=(0.0, 0.0, 0.0))
        with live.connect(s.url, token="sesame", user=0, pose=(0.0, 0.0, 0.0)) as c:
            assert c.step(0.01, 0.0, 0.0, DT).status == "ok"
    finally:
        s.close()


def test_a_disconnected_client_resumes_its_trial(world):
    s = ServerThread(LiveRoom(world, "s2c", settings={"linger_s": 30.0}))
    try:
        c = live.connect(s.url, user=0, pose=(0.0, 0.0, 0.0))
        c.step(0.01, 0.0, 0.0, DT)
        c.close()
        with live.connect(s.url, user=0) as c2:
            a = c2.step(0.02, 0.0, 0.0, 2 * DT)
            assert c2.welcome["resumed"] and a.physical.x_m == 0.02
    finally:
        s.close()


# --- the command line -----------------------------------------------------------------------------------
def _walker(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "walker", *args], capture_output=True,
                          text=True, timeout=timeout)


def test_serve_on_a_port_in_use_is_one_line(world):
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        r = _walker("serve", str(world.source), "--controller", "s2c", "--port", str(port),
                    timeout=60)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [
        f"walker: error: walker serve: cannot listen on 127.0.0.1:{port}: address already in use"]


def test_serve_and_replay_from_the_command_line(world, tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "walker", "serve", str(world.source),
                             "--controller", "s2c", "--port", "0", "--record", str(tmp_path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert line.startswith(f"walker serve: {world.label}, s2c, 1 user(s) at 90 Hz on ws://")
        url = line.split(" on ")[1].split()[0]
        with live.connect(url, user=0, pose=(0.0, 0.0, 0.0)) as c:
            for i in range(1, 50):
                c.step(0.02 * i, 0.0, 0.0, i * DT)
    finally:
        proc.send_signal(2)
        _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert "1 trial(s) recorded" in err
    r = _walker("replay", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert "49 frames, 1 trial(s), 0 reset(s), 49 decisions compared: every decision equal" in r.stdout


@pytest.mark.parametrize("args, message", [
    (["serve", "nope.yaml", "--controller", "s2c"], "nope.yaml"),
    (["serve", "WORLD", "--controller", "nosuch"], "nosuch"),
    (["serve", "WORLD", "--controller", "s2c", "--set", "rate_hz=-1"], "rate_hz"),
    (["serve", "WORLD", "--controller", "s2c", "--host", "0.0.0.0"], "--token"),
    (["serve", "WORLD", "--controller", "s2c", "--port", "99999"], "port"),
    (["serve", "WORLD", "--controller", "s2c", "--users", "100000"], "--users must be 1 to"),
    (["serve", "WORLD", "--controller", "s2c", "--record", "/proc/nope"],
     "cannot record a live session there"),
    (["replay", "TMP"], "no recorded live session"),
])
def test_bad_serve_and_replay_input_is_one_line(world, tmp_path, args, message):
    args = [str(world.source) if a == "WORLD" else str(tmp_path) if a == "TMP" else a
            for a in args]
    r = _walker(*args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in r.stderr


def test_the_page_and_its_script_are_served(served):
    import urllib.request

    base = served.url.replace("ws://", "http://")
    with urllib.request.urlopen(base) as r:
        assert r.headers["Content-Type"].startswith("text/html") and b"walker live" in r.read()
    with urllib.request.urlopen(base + "app.js") as r:
        assert r.headers["Content-Type"].startswith("text/javascript")
    with urllib.request.urlopen(base + "room.json") as r:
        box = json.loads(r.read())["physical"]["rings"][1]
        assert sorted(map(tuple, box)) == [(2, 2), (2, 3), (3, 2), (3, 3)]
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(base + "secret.txt")
    assert e.value.code == 404



