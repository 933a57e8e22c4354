"""Fixed start poses (``path.start``, docs/world-format.md#start) and the exact 2:1 turn
(docs/model.md#exact-turn): what OpenRDW's users set, read and walked as written."""

from __future__ import annotations

import math

import numpy as np
import pytest

import walker
from walker.errors import ConfigError, WorldError
from walker.files.worldfile import loads_world
from walker.simulation.frame import TRACE_COLUMNS

COL = {c: i for i, c in enumerate(TRACE_COLUMNS)}

ROOM = """\
schema: 1
physical:
  boundary: [[-5, -5], [5, -5], [5, 5], [-5, 5]]
  obstacles: [[[1, 1], [2, 1], [2, 2], [1, 2]]]
virtual:
  boundary: [[-10, -10], [10, -10], [10, 10], [-10, 10]]
"""


def world(path: str, extra: str = "", name: str = "w.yaml", tmp=None):
    return loads_world(ROOM + extra + "path:\n" + path, source=name, base_dir=tmp)


def first_poses(w, paths, **kw):
    out = []
    for r in walker.simulate(w, "none", paths=paths, seed=3, trace=True, **kw):
        p = r.trace[0, [COL["phys_x"], COL["phys_y"]]]
        v = r.trace[0, [COL["virt_x"], COL["virt_y"]]]
        out.append((r.user, tuple(np.round(p, 9)), tuple(np.round(v, 9))))
    return out


@pytest.mark.parametrize("model", ["waypoints", "straight", "orca"])
def test_one_start_for_every_path(model):
    extra = ""
    body = f"  model: {model}\n  start: {{physical: [-2, -3, 90], virtual: [0, 0, 0]}}\n"
    if model == "orca":
        body += "  rounds: 2\n"
        extra = ""
    if model == "straight":
        body += "  length_m: 8\n"
    w = world(body, extra)
    sim = walker.simulate(w, "none", paths=3, seed=3)
    assert all(r.status == "ok" for r in sim)
    from walker.paths import generate_trial

    for k in range(3):
        t = generate_trial(w, 3, k)
        assert (t.physical_start.x_m, t.physical_start.y_m) == (-2.0, -3.0)
        assert t.physical_start.heading_rad == pytest.approx(math.pi / 2)
        assert (t.virtual_start.x_m, t.virtual_start.y_m, t.virtual_start.heading_rad) == (0, 0, 0)


def test_a_list_gives_one_start_per_path_and_the_rest_are_drawn():
    w = world("  waypoints: 4\n  start: [{physical: [-2, -3, 0]}, {virtual: [4, 4, 0]}]\n")
    from walker.paths import generate_trial

    a, b = generate_trial(w, 0, 0), generate_trial(w, 0, 1)
    assert (a.physical_start.x_m, a.physical_start.y_m) == (-2.0, -3.0)
    assert (b.virtual_start.x_m, b.virtual_start.y_m) == (4.0, 4.0)
    assert (b.physical_start.x_m, b.physical_start.y_m) != (-2.0, -3.0)  # drawn
    with pytest.raises(ConfigError, match="path 2 has none: run at most 2 paths"):
        walker.simulate(w, "none", paths=3)


def test_the_command_line_refuses_more_paths_than_starts_before_running(tmp_path, capsys):
    from walker.cli import main

    f = tmp_path / "w.yaml"
    f.write_text(ROOM + "path:\n  waypoints: 4\n  start: [{physical: [-2, -3, 0]}]\n")
    assert main(["run", str(f), "--controller", "none", "--paths", "2", "--out",
                 str(tmp_path / "o"), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert "path.start lists 1 start pose (one per path); path 1 has none" in err
    assert not (tmp_path / "o" / "trials.csv").exists() or \
        len((tmp_path / "o" / "trials.csv").read_text().splitlines()) <= 1


def test_with_several_users_the_start_is_user_0s():
    w = world("  waypoints: 4\n  start: {physical: [-2, -3, 0]}\n")
    got = first_poses(w, 2, users=3)
    for user, p, _ in got:
        if user == 0:
            assert p == pytest.approx((-2.0, -3.0), abs=0.06)  # after the first frame's step
        else:
            assert np.hypot(p[0] + 2.0, p[1] + 3.0) > 1.0  # drawn, kept apart


@pytest.mark.parametrize(("body", "message"), [
    ("start: {physical: [4.8, 2, 90]}", "path.start.physical: (4.8, 2) is 0.2 m from a wall"),
    ("start: {physical: [1.5, 1.5, 0]}", "path.start.physical: (1.5, 1.5) is not in the physical"),
    ("start: {virtual: [30, 0, 0]}", "path.start.virtual: (30, 0) is not in the virtual"),
    ("start: {physical: [1, 2]}", "expected a pose [x, y, heading_deg] of three numbers"),
    ("start: {physical: [0, 0, north]}", "path.start.physical[2]: expected a number"),
    ("start: {phys: [0, 0, 0]}", "unknown key 'phys' (did you mean 'physical'?)"),
    ("start: []", "path.start: expected at least one start pose"),
    ("start: {}", "expected a physical or a virtual pose (or both)"),
    ("start: [{physical: [0, 0, 0]}, 3]", "path.start[1]: expected a mapping"),
    ("rng: c_rand\n  start: {physical: [0, 0, 0]}", "cannot be combined with rng 'c_rand'"),
])
def test_bad_start_poses_are_one_line(body, message):
    with pytest.raises(WorldError, match=None) as e:
        world(f"  {body}\n")
    assert message in str(e.value) and "\n" not in str(e.value)
    assert str(e.value).startswith("w.yaml:")


def test_a_fixed_virtual_start_from_which_an_openrdw_path_cannot_fit_is_an_error():
    w = world("  model: straight\n  length_m: 15\n  start: {virtual: [0, 0, 0]}\n")
    with pytest.raises(walker.SamplingError, match="fixed virtual start"):
        walker.simulate(w, "none", paths=1)


# --- the exact 2:1 turn ------------------------------------------------------------------------
@pytest.mark.parametrize("exact", [False, True])
def test_the_exact_two_one_turn_turns_a_full_half_turn(exact):
    # without the reset escape, which may turn a direction a degree or so (docs/model.md#escape)
    w = loads_world(ROOM + "path: {waypoints: 30}\nsimulation: {contact: centre, facing_normal: "
                    "line, reset_escape: false}\n", source="w.yaml")
    [r] = walker.simulate(w, "vispoly", paths=1, seed=0, reset="two_one",
                          reset_params={"exact": exact}, trace=True)
    mode, h = r.trace[:, COL["mode"]], r.trace[:, COL["phys_heading_rad"]]
    starts = np.flatnonzero(r.trace[:, COL["reset_started"]])
    assert len(starts) > 3
    for f in starts[:-1]:
        e = f + 1
        while mode[e] == 2:
            e += 1
        turned = math.remainder(h[e - 1] - h[f], 2 * math.pi)
        if exact:  # clockwise, a full 180° by the end of the reset frames
            assert abs(abs(turned) - math.pi) < 1e-7
            assert e - f == 82
        else:  # the last 4.5° are the controller's: the reset frames stop 2.25° short
            assert abs(abs(turned) - math.pi + math.radians(2.25)) < 1e-7
            assert e - f == 81
    assert r.reset_frames == r.resets * (82 if exact else 81)


def test_the_max_distance_to_the_centre_is_the_largest_frame_distance():
    w = walker.load_world(walker.bundled_world("exp2"))
    [r] = walker.simulate(w, "s2c", paths=1, seed=1, trace=True)
    cx, cy = w.physical.center
    d = np.hypot(r.trace[:, COL["phys_x"]] - cx, r.trace[:, COL["phys_y"]] - cy)
    assert r.max_distance_to_center_m == pytest.approx(d.max(), abs=1e-12)
    assert r.max_distance_to_center_m >= r.mean_distance_to_center_m
