"""Rendering: frames, GIF files, the static plots and the ``walker render/plot/plot-world`` commands."""

from __future__ import annotations

import doctest
import sys
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import imageio.v3 as iio
import numpy as np
import pytest
from conftest import box, env, make_world

from walker.cli import main
from walker.errors import ConfigError, DependencyNotInstalled
from walker.pictures import gif, plot, render
from walker.pictures.render import COLOURS, PALETTE, FrameState, PanelState
from walker.simulation.experiment import ControllerSpec
from walker.simulation.frame import TRACE_COLUMNS
from walker.simulation.sim import BatchSimulation, SimOptions

ROOT = Path(__file__).resolve().parent.parent
COL = {c: i for i, c in enumerate(TRACE_COLUMNS)}

TINY_YAML = """\
schema: 1
name: tiny
physical:
  boundary: [[-3, -3], [3, -3], [3, 3], [-3, 3]]
  obstacles:
    - [[1, 1], [2, 1], [2, 2], [1, 2]]
virtual:
  boundary: [[-6, -6], [6, -6], [6, 6], [-6, 6]]
path: {waypoints: 4}
"""


@pytest.fixture(scope="module")
def tiny_world():
    """A 6×6 m physical room with one box, an empty 10×10 m virtual room."""
    return make_world(env(box(-3, -3, 3, 3).tolist(), [box(1, 1, 2, 2)]),
                      env(box(-5, -5, 5, 5).tolist()), name="tiny", waypoints=6)


@pytest.fixture(scope="module")
def tiny_walk(tiny_world):
    return render.record_walk(tiny_world, ControllerSpec(name="arc"), path=0, seed=3)


@pytest.fixture()
def tiny_file(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY_YAML)
    return path


def _pixel(frame, layout, space, xy):
    col, row = np.floor(layout.to_pixel(space, xy)).astype(int)
    return tuple(int(v) for v in frame[row, col])


def _near(frame, layout, space, xy, colour, radius_px=1):
    col, row = np.floor(layout.to_pixel(space, xy)).astype(int)
    patch = frame[row - radius_px:row + radius_px + 1, col - radius_px:col + radius_px + 1]
    return bool(np.all(patch == colour, axis=-1).any())


def _state(phys=(0.0, 0.0, 0.0), virt=(0.0, 0.0, 0.0), **kw):
    return FrameState(physical=PanelState(pose=np.array(phys)),
                      virtual=PanelState(pose=np.array(virt)), **kw)


# --- frames -------------------------------------------------------------------------------------
def test_user_and_wall_pixels(tiny_world):
    layout = render.make_layout(tiny_world, (400, 200))
    frame = render.draw_frame(layout, _state(phys=(-1.5, -1.0, 0.0), virt=(2.0, 3.0, np.pi / 2)))
    assert frame.shape == (200, 400, 3) and frame.dtype == np.uint8
    r = tiny_world.user.radius_m
    # the user's circle, away from the heading tick (which runs along the heading)
    assert _pixel(frame, layout, "physical", (-1.5, -1.0 + 0.5 * r)) == COLOURS["user"]
    assert _pixel(frame, layout, "virtual", (2.0 + 0.5 * r, 3.0)) == COLOURS["user"]
    # walls where the boundary is, in both panels; the box is filled
    assert _near(frame, layout, "physical", (-3.0, 0.0), COLOURS["wall"])
    assert _near(frame, layout, "physical", (0.0, 3.0), COLOURS["wall"])
    assert _near(frame, layout, "virtual", (5.0, -2.0), COLOURS["wall"])
    assert _pixel(frame, layout, "physical", (1.5, 1.5)) == COLOURS["obstacle"]
    # free space is white, outside the boundary is grey
    assert _pixel(frame, layout, "physical", (-2.0, 2.0)) == COLOURS["background"]
    assert _pixel(frame, layout, "physical", (-3.2, 0.0)) == COLOURS["outside"]
    # every pixel is a palette colour (so the GIF palette is exact)
    assert {tuple(c) for c in np.unique(frame.reshape(-1, 3), axis=0)} <= set(PALETTE)


def test_panels_share_one_scale(tiny_world):
    layout = render.make_layout(tiny_world, (600, 300))
    assert layout.physical.scale_px_per_m == layout.virtual.scale_px_per_m
    p0, p1 = layout.to_pixel("physical", [(-3, -3), (3, 3)])
    v0, v1 = layout.to_pixel("virtual", [(-5, -5), (5, 5)])
    assert p1[0] < v0[0]  # physical left of virtual, no overlap
    assert (p1 - p0)[0] == pytest.approx(0.6 * (v1 - v0)[0])  # 6 m vs 10 m
    assert 0 <= v0[0] and v1[0] <= 600 and v1[1] >= 0 and v0[1] <= layout.caption_top_px


def test_visibility_slice_and_reset_overlays(tiny_world):
    layout = render.make_layout(tiny_world, (400, 200), slices=True)
    poly = np.array([[-3, -3], [3, -3], [3, 3], [-3, 3]], dtype=float)
    tri = np.array([[0.0, 0.0], [3.0, -2.0], [3.0, 2.0]])
    state = FrameState(
        physical=PanelState(pose=np.array([-2.0, 0.0, 0.0]), polygon=poly, slice=tri,
                            reset_points=np.array([[-2.0, -2.0]]), steer_direction=np.array([0, 1])),
        virtual=PanelState(pose=np.array([0.0, 0.0, 0.0]), polygon=poly),
        caption="t = 1.0 s", resetting=True)
    frame = render.draw_frame(layout, state)
    assert _pixel(frame, layout, "physical", (2.0, 0.0)) == COLOURS["slice_fill"]
    assert _pixel(frame, layout, "physical", (-1.0, 2.5)) == COLOURS["physical_fill"]
    assert _pixel(frame, layout, "virtual", (-1.0, 2.5)) == COLOURS["virtual_fill"]
    assert _pixel(frame, layout, "virtual", (4.0, 4.0)) == COLOURS["background"]  # not visible
    assert _near(frame, layout, "physical", (-2.0, -2.0), COLOURS["reset_mark"])
    assert _near(frame, layout, "physical", (-2.0, 1.2), COLOURS["steer"])
    title = frame[: layout.font_px + 6, : layout.physical.width_px]
    assert np.all(title == COLOURS["reset_flag"], axis=-1).sum() > 50  # the RESET flag
    calm = render.draw_frame(layout, replace(state, resetting=False))
    assert not np.all(calm[: layout.font_px + 6] == COLOURS["reset_flag"], axis=-1).any()


def test_frame_state_from_trace(tiny_walk):
    trace = tiny_walk.result.trace
    assert tiny_walk.n_frames == tiny_walk.result.frames == len(trace)
    i = len(trace) // 2
    s = render.frame_state(tiny_walk, i, trail_from=0)
    assert np.array_equal(s.physical.pose, trace[i, [COL["phys_x"], COL["phys_y"], COL["phys_heading_rad"]]])
    assert len(s.physical.trail) == i + 1
    assert s.physical.polygon is not None and s.physical.polygon.shape[1] == 2
    n_resets = int(trace[: i + 1, COL["reset_started"]].sum())
    assert len(s.physical.reset_points) == n_resets
    assert f"resets {n_resets}" in s.caption and "g_r" in s.caption and "t = " in s.caption
    resetting = np.flatnonzero(trace[:, COL["mode"]] == 2)
    assert len(resetting) and render.frame_state(tiny_walk, int(resetting[0])).resetting


def test_explain_frame_overlay(tiny_walk):
    """A controller module's explain_frame (the Vis-Poly contract) is drawn: slices and arrow."""
    calls = []

    def explain(world, physical_pose, virtual_pose, *, physical_moving=None, virtual_moving=None,
                **params):
        calls.append(params)
        x, y = physical_pose.x_m, physical_pose.y_m
        return SimpleNamespace(physical_slice=np.array([[x, y], [x + 1, y - 0.5], [x + 1, y + 0.5]]),
                               virtual_slice=None, steer_direction=np.array([1.0, 0.0]))

    walk = replace(tiny_walk, explain=explain, params={"k": 1})
    i = int(np.flatnonzero(tiny_walk.result.trace[:, COL["mode"]] != 2)[5])
    s = render.frame_state(walk, i)
    assert calls == [{"k": 1}]
    assert s.physical.slice.shape == (3, 2) and s.virtual.slice is None
    layout = render.make_layout(walk.world, (400, 200), slices=True)
    frame = render.draw_frame(layout, s)
    x, y = s.physical.pose[:2]
    assert np.all(frame == COLOURS["slice_fill"], axis=-1).sum() > 5
    assert _near(frame, layout, "physical", (x + 0.95, y), COLOURS["steer"], radius_px=2)


def test_vispoly_overlay_when_registered(tiny_world):
    from walker.controllers import CONTROLLERS

    if "vispoly" not in CONTROLLERS:
        pytest.skip("controllers.vispoly is not registered yet")
    walk = render.record_walk(tiny_world, ControllerSpec(name="vispoly"), path=0, seed=3)
    assert walk.explain is not None
    rows = np.flatnonzero(walk.result.trace[:, COL["mode"]] != 2)[:40:4]
    states = [render.frame_state(walk, int(i)) for i in rows]
    assert any(s.virtual.slice is not None and s.physical.slice is not None for s in states)
    layout = render.make_layout(walk.world, (400, 200), slices=True)
    frames = [render.draw_frame(layout, s) for s in states]
    assert any(np.all(f == COLOURS["slice_fill"], axis=-1).sum() > 20 for f in frames)


def test_tracing_changes_no_result(square_world):
    from walker.controllers import make_controller
    from walker.resets import make_reset_policy

    def run(trace):
        ctrl = make_controller("arc")
        sim = BatchSimulation(square_world, ctrl, make_reset_policy(ctrl.default_reset), seed=5,
                              n_slots=2, options=SimOptions(trace=trace))
        return sorted(sim.run([0, 1, 2]), key=lambda r: r.path)

    plain, traced = run(False), run(True)
    for a, b in zip(plain, traced, strict=True):
        assert a.trace is None and b.trace is not None and len(b.trace) == b.frames
        assert {**a.row(), "wall_time_s": 0} == {**b.row(), "wall_time_s": 0}


# --- files --------------------------------------------------------------------------------------
def test_gif_frames_size_and_timing(tiny_walk, tmp_path):
    out = tmp_path / "clip.gif"
    info = render.render_walk(tiny_walk, out, start_frame=3, frames=12, stride=3, fps=8,
                              size=(320, 160))
    frames = iio.imread(out, index=None)
    assert frames.shape == (12, 160, 320, 3)
    assert info.frames == 12 and (info.width_px, info.height_px) == (320, 160)
    assert (info.first_frame, info.last_frame) == (3, 3 + 11 * 3)
    assert info.bytes == out.stat().st_size
    assert iio.immeta(out, index=0)["duration"] == 120  # 125 ms, in the GIF's 10 ms units
    assert not [p for p in tmp_path.iterdir() if p.name != "clip.gif"]  # no temporary left
    # the decoded GIF keeps the exact colours: the user is where the trace says
    layout = render.make_layout(tiny_walk.world, (320, 160))
    row = tiny_walk.result.trace[3]
    x, y, h = row[[COL["phys_x"], COL["phys_y"], COL["phys_heading_rad"]]]
    off = 0.5 * tiny_walk.world.user.radius_m * np.array([-np.sin(h), np.cos(h)])
    assert _pixel(frames[0], layout, "physical", (x + off[0], y + off[1])) in (
        COLOURS["user"], COLOURS["reset_flag"])


def test_gif_stops_at_end_of_trial(tiny_walk, tmp_path):
    n = tiny_walk.n_frames
    info = render.render_walk(tiny_walk, tmp_path / "end.gif", start_frame=n - 5, frames=50,
                              stride=2, size=(200, 100))
    assert info.frames == 3 and iio.imread(tmp_path / "end.gif", index=None).shape[0] == 3


def test_real_time_fps_is_the_default(tiny_walk, tmp_path):
    info = render.render_walk(tiny_walk, tmp_path / "rt.gif", frames=2, stride=4, size=(200, 100))
    assert info.fps == pytest.approx(1 / (tiny_walk.world.user.timestep_s * 4))


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"start_frame": 10**9}, "beyond the trial"),
    ({"stride": 0}, "stride must be an integer >= 1"),
    ({"fps": 0}, "fps must be a positive number"),
    ({"size": (10, 10)}, "size must be from"),
    ({"fps": 60}, "a GIF cannot play faster than 50 fps"),
])
def test_render_walk_bad_arguments(tiny_walk, tmp_path, kwargs, message):
    with pytest.raises(ConfigError, match=message):
        render.render_walk(tiny_walk, tmp_path / "x.gif", **kwargs)
    assert not list(tmp_path.iterdir())


def test_mp4_needs_the_plugin(tiny_walk, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import fails
    with pytest.raises(DependencyNotInstalled, match=r"pip install 'walker\[video\]'"):
        render.render_walk(tiny_walk, tmp_path / "x.mp4", frames=2)


def test_mp4_with_the_plugin(tiny_walk, tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    import imageio.v2 as iio2

    out = render.render_walk(tiny_walk, tmp_path / "x.mp4", frames=4, size=(330, 170)).path
    with iio2.get_reader(out) as reader:
        frames = list(reader.iter_data())
    assert len(frames) == 4 and frames[0].shape == (176, 336, 3)  # padded to 16-pixel blocks


def test_parse_size():
    assert render.parse_size("640x320") == (640, 320)
    assert render.parse_size("640X320") == (640, 320)
    for bad in ("640", "axb", "10x10", "640x-3"):
        with pytest.raises(ConfigError, match="size must be"):
            render.parse_size(bad)


def test_docstring_examples():
    # (pytest --doctest-modules runs every module's examples; these two must have some)
    for module in (render, gif):
        failed, attempted = doctest.testmod(module)
        assert attempted > 0 and failed == 0


def test_plot_walk_and_world(tiny_walk, tiny_world, tmp_path):
    out = plot.plot_walk(tiny_walk, tmp_path / "walk.png", dpi=60)
    img = iio.imread(out)
    assert img.ndim == 3 and img.shape[1] > img.shape[0] > 100
    out = plot.plot_world(tiny_world, tmp_path / "world.png", dpi=60)
    assert iio.imread(out).ndim == 3
    with pytest.raises(ConfigError, match="expected a file name ending in .png"):
        plot.plot_world(tiny_world, tmp_path / "world.gif")


# --- several users (docs/model.md#users) ---------------------------------------------------------
ONE_USER_FRAMES_SHA256 = "a551b3577743e7c8e55992cd99f20e6eb76232112d63c7a0afde2458f635c096"
"""Frames 0, 239, 478, 717 of ``tiny_walk`` at 400×200, as drawn before pictures of several users."""


@pytest.fixture(scope="module")
def walk3(tiny_world):
    return render.record_walk(tiny_world, ControllerSpec(name="arc"), path=0, seed=3,
                              options=SimOptions(users=3))


def _inside(frame, layout, space, pose, r):
    """The pixel half a radius beside the centre, away from the heading tick."""
    x, y, h = pose
    return _pixel(frame, layout, space, (x - 0.5 * r * np.sin(h), y + 0.5 * r * np.cos(h)))


def _phys(result, i):
    return result.trace[i, [COL["phys_x"], COL["phys_y"], COL["phys_heading_rad"]]]


def _apart(walk, i):
    """Are all users of ``walk`` in the room at row ``i``, their circles apart?"""
    if any(i >= len(r.trace) for r in walk.results):
        return False
    xy = np.array([_phys(r, i)[:2] for r in walk.results])
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
    return d[np.triu_indices(len(xy), 1)].min() > 2.5 * walk.world.user.radius_m


def test_one_user_is_drawn_as_before(tiny_walk, tiny_world):
    import hashlib

    assert tiny_walk.users == 1 and tiny_walk.results == (tiny_walk.result,)
    assert tiny_walk.world is tiny_world
    layout = render.make_layout(tiny_walk.world, (400, 200))
    n = tiny_walk.n_frames
    frames = list(render.iter_frames(tiny_walk, range(0, n, n // 4), layout=layout))
    assert hashlib.sha256(b"".join(f.tobytes() for f in frames)).hexdigest() == \
        ONE_USER_FRAMES_SHA256
    explicit = render.record_walk(tiny_world, ControllerSpec(name="arc"), path=0, seed=3,
                                  options=SimOptions(users=1))
    assert explicit.users == 1 and np.array_equal(explicit.result.trace, tiny_walk.result.trace)
    # a single user's GIF keeps its colour table: no colour of the other users in it
    others = {render.user_colours(u)[k] for u in range(1, 6) for k in (0, 1)}
    others.add(render.user_colours(0)[1])
    assert not others & set(render._ONE_USER_PALETTE)
    assert set(render._ONE_USER_PALETTE) | others == set(PALETTE)


def test_every_user_in_their_colour(walk3):
    assert walk3.users == 3 and walk3.user == 0 and [r.user for r in walk3.results] == [0, 1, 2]
    assert walk3.world.physical.n_users_bodies == 2
    fills = [render.user_colours(u)[0] for u in range(3)]
    assert fills[0] == COLOURS["user"] and len(set(fills)) == 3 and set(fills) <= set(PALETTE)
    i = next(i for i in range(60, walk3.n_frames, 7) if _apart(walk3, i))
    state = render.frame_state(walk3, i)
    assert [o.user for o in state.physical.others] == [1, 2] and not state.virtual.others
    assert "user 0 of 3" in state.caption
    layout = render.make_layout(walk3.world, (600, 300), users=3)
    frame = render.draw_frame(layout, state)
    r = walk3.world.user.radius_m
    for u, res in enumerate(walk3.results):
        assert _inside(frame, layout, "physical", _phys(res, i), r) == fills[u]
    virt = walk3.result.trace[i, [COL["virt_x"], COL["virt_y"], COL["virt_heading_rad"]]]
    assert _inside(frame, layout, "virtual", virt, r) == fills[0]
    colours = {tuple(c) for c in np.unique(frame.reshape(-1, 3), axis=0)}
    assert colours <= set(PALETTE) and render.user_colours(1)[1] in colours  # user 1's trail
    assert COLOURS["moving"] not in colours  # the bodies are drawn as users, not obstacles
    # the shown user's physical visibility polygon leaves the other users' bodies out
    from shapely.geometry import Point, Polygon

    seen = Polygon(state.physical.polygon)
    for res in walk3.results[1:]:
        assert not seen.contains(Point(*_phys(res, i)[:2]))


def test_finished_users_leave_the_picture(walk3):
    last = max(walk3.results, key=lambda r: r.frames)
    gone = min(walk3.results, key=lambda r: r.frames)
    assert gone.frames < last.frames
    walk = replace(walk3, result=last)
    i = gone.frames + (last.frames - gone.frames) // 2
    state = render.frame_state(walk, i)
    assert gone.user not in [o.user for o in state.physical.others]
    assert [o.user for o in state.physical.others] == [
        r.user for r in walk3.results if r is not last and r.frames > i]
    layout = render.make_layout(walk.world, (600, 300), users=3, user=last.user)
    frame = render.draw_frame(layout, state)
    left = _inside(frame, layout, "physical", _phys(gone, gone.frames - 1), walk.world.user.radius_m)
    assert left != render.user_colours(gone.user)[0]
    assert render.frame_state(walk, gone.frames - 1).physical.others  # still there before


def test_record_walk_checks_the_user(tiny_world):
    with pytest.raises(ConfigError, match=r"user 2 is not in the trial: it has 2 users \(0..1\)"):
        render.record_walk(tiny_world, ControllerSpec(name="arc"), path=0, seed=3,
                           options=SimOptions(users=2), user=2)


def test_plot_of_several_users(walk3, tmp_path):
    fig = plot.walk_figure(replace(walk3, result=walk3.results[1]))
    phys, virt = fig.axes[:2]
    assert {ln.get_label() for ln in phys.get_lines()} >= {f"user {u} physical path" for u in range(3)}
    assert "user 1 virtual path" in {ln.get_label() for ln in virt.get_lines()}
    assert not {"user 0 virtual path", "user 2 virtual path"} & {ln.get_label() for ln in virt.get_lines()}
    assert "user 1 of 3" in fig.get_suptitle()
    out = plot.plot_walk(walk3, tmp_path / "users.png", dpi=50)
    assert iio.imread(out).ndim == 3


def test_cli_render_shows_the_chosen_user(tiny_file, tmp_path, capsys):
    from walker.files.worldfile import load_world

    out = tmp_path / "two.gif"
    assert main(["render", str(tiny_file), "--controller", "arc", "--users", "2", "--user", "1",
                 "--frames", "3", "--stride", "2", "--size", "400x200", "--out", str(out)]) == 0
    assert "user 1 of 2" in capsys.readouterr().out
    frames = iio.imread(out, index=None)
    walk = render.record_walk(load_world(tiny_file), ControllerSpec(name="arc"), path=0, seed=0,
                              options=SimOptions(users=2), user=1)
    layout = render.make_layout(walk.world, (400, 200), users=2, user=1)
    for k, i in enumerate((0, 2, 4)):
        assert np.array_equal(frames[k], render.draw_frame(layout, render.frame_state(
            walk, i, trail_from=0)))
        virt = walk.result.trace[i, [COL["virt_x"], COL["virt_y"], COL["virt_heading_rad"]]]
        assert _inside(frames[k], layout, "virtual", virt, walk.world.user.radius_m) in (
            render.user_colours(1)[0], COLOURS["reset_flag"])
    v0 = walk.results[0].trace[0, [COL["virt_x"], COL["virt_y"], COL["virt_heading_rad"]]]
    assert _inside(frames[0], layout, "virtual", v0, walk.world.user.radius_m) != \
        render.user_colours(0)[0]  # user 0's virtual world is not shown
    assert main(["plot", str(tiny_file), "--controller", "arc", "--users", "2", "--user", "1",
                 "--out", str(tmp_path / "two.png"), "--dpi", "40"]) == 0
    assert "path 0 user 1 of 2" in capsys.readouterr().out
    assert main(["render", str(tiny_file), "--controller", "arc", "--users", "2", "--user", "2",
                 "--out", str(tmp_path / "no.gif")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "user 2 is not in the trial: it has 2 users (0..1)" in err[0]


# --- commands -----------------------------------------------------------------------------------
def test_cli_render_writes_gif(tiny_file, tmp_path, capsys):
    out = tmp_path / "media" / "tiny.gif"
    assert main(["render", str(tiny_file), "--controller", "arc", "--path", "1", "--seed", "2",
                 "--frames", "7", "--stride", "3", "--size", "240x120", "--fps", "5",
                 "--out", str(out)]) == 0
    assert iio.imread(out, index=None).shape == (7, 120, 240, 3)
    line = capsys.readouterr().out.strip()
    assert line.startswith(f"{out}: 7 frames 240x120 at 5 fps") and "MB" in line


def test_cli_plot_and_plot_world(tiny_file, tmp_path, capsys, monkeypatch):
    out = tmp_path / "walk.png"
    assert main(["plot", str(tiny_file), "--controller", "none", "--out", str(out),
                 "--dpi", "50"]) == 0
    assert iio.imread(out).ndim == 3
    assert main(["plot-world", str(tiny_file), "--out", str(tmp_path / "w.png"), "--dpi", "50"]) == 0
    assert iio.imread(tmp_path / "w.png").ndim == 3
    monkeypatch.chdir(tmp_path)
    assert main(["plot-world", str(tiny_file), "--dpi", "40"]) == 0  # default: ./tiny.png
    assert (tmp_path / "tiny.png").is_file()
    assert "tiny.png" in capsys.readouterr().out


@pytest.mark.parametrize(("command", "args", "out", "message"), [
    ("render", ["--controller", "arc", "--size", "big"], "o.gif",
     "argument --size: size must be WIDTHxHEIGHT"),
    ("render", ["--controller", "arc", "--size", "20x20"], "o.gif", "size must be from 160x80"),
    ("render", ["--controller", "vispolyy"], "o.gif", "unknown controller 'vispolyy'"),
    ("render", ["--controller", "arc", "--frames", "0"], "o.gif", "--frames: expected a positive integer"),
    ("render", ["--controller", "arc", "--fps", "-1"], "o.gif", "--fps: expected a positive number"),
    ("render", ["--controller", "arc", "--param", "gain=2"], "o.gif", "unknown parameter 'gain'"),
    ("render", ["--controller", "arc", "--reset", "r2d"], "o.gif", "unknown reset policy 'r2d'"),
    ("render", ["--controller", "arc", "--start-frame", "100000000"], "o.gif", "beyond the trial"),
    ("render", ["--controller", "arc"], "o.png", "expected a file name ending in .gif or .mp4"),
    ("plot", ["--controller", "nonee"], "o.png", "unknown controller 'nonee'"),
    ("plot", ["--controller", "none"], "o.gif", "expected a file name ending in .png"),
])
def test_cli_errors_are_one_line(tiny_file, tmp_path, capsys, command, args, out, message):
    code = main([command, str(tiny_file), *args, "--out", str(tmp_path / out)])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("walker: error: ") and message in err[0], err
    assert not list(tmp_path.glob("o.*"))


def test_cli_mp4_without_plugin(tiny_file, tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    code = main(["render", str(tiny_file), "--controller", "arc", "--out", str(tmp_path / "a.mp4")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "writing .mp4 needs imageio's ffmpeg plugin" in err[0]
    assert "pip install 'walker[video]'" in err[0]


def test_cli_missing_world(tmp_path, capsys):
    assert main(["plot-world", str(tmp_path / "nope.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such world file" in err[0] and "walker plot-world --help" in err[0]
