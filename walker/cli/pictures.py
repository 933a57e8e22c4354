"""``walker render``, ``walker plot`` and ``walker plot-world``: parsers and commands.

Argument parsing only: the work is done by :mod:`walker.pictures.render`, :mod:`walker.pictures.gif` and
:mod:`walker.pictures.plot`. The output's format is checked before anything is simulated, so a
``.mp4`` without imageio's ffmpeg plugin fails at once, in one line.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

__all__ = ["add_parsers", "COMMANDS"]


def _size(text: str) -> tuple[int, int]:
    from walker.errors import ConfigError
    from walker.pictures.render import parse_size

    try:
        return parse_size(text)
    except ConfigError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _fps(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def _add_trial_options(p: argparse.ArgumentParser) -> None:
    from walker.cli.args import _world_file, add_trial_options

    p.add_argument("world", type=_world_file, metavar="WORLD", help="world file (YAML)")
    add_trial_options(p, multi=False, one_path=True)


def add_parsers(sub) -> None:
    """Add the rendering subcommands to the ``walker`` subparsers ``sub``."""
    from walker.cli.args import _out_path, _positive_int, _seed
    from walker.pictures.render import DEFAULT_SIZE

    p = sub.add_parser("render", help="animate one walk: physical and virtual panels (GIF/MP4)",
                       description="Simulate one path and animate it off-screen: the physical "
                       "and the virtual world side by side, visibility polygons and slices where "
                       "the controller explains them. With --users N every user is drawn in the "
                       "physical room in their own colour, and the virtual world is user K's "
                       "(--user K).")
    p._sub = "render"
    _add_trial_options(p)
    p.add_argument("--out", type=_out_path, required=True,
                   help="output file: .gif, or .mp4 (needs the 'video' extra)")
    p.add_argument("--start-frame", type=_seed, default=0,
                   help="first simulation frame drawn (default: %(default)s)")
    p.add_argument("--frames", type=_positive_int, default=300,
                   help="frames in the clip, fewer if the path ends (default: %(default)s)")
    p.add_argument("--stride", type=_positive_int, default=2,
                   help="draw every K-th simulation frame (default: %(default)s)")
    p.add_argument("--fps", type=_fps, default=None,
                   help="playback frames per second (default: real time, 1 / (timestep × stride))")
    p.add_argument("--size", type=_size, default=DEFAULT_SIZE, metavar="WxH",
                   help=f"frame size in pixels (default: {DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]})")

    p = sub.add_parser("plot", help="picture of one whole walk: both trails and the resets",
                       description="Simulate one path and draw it whole: the physical and the "
                       "virtual trail, every reset, the start and the end (PNG, SVG or PDF); with "
                       "--users N every user's physical trail and user K's virtual one (--user K).")
    p._sub = "plot"
    _add_trial_options(p)
    p.add_argument("--out", type=_out_path, required=True, help="output file (.png, .svg or .pdf)")
    p.add_argument("--dpi", type=_positive_int, default=150, help="resolution (default: %(default)s)")

    p = sub.add_parser("plot-world", help="preview a world file: both environments (PNG)",
                       description="Draw both environments of a world file: walls, obstacles, "
                       "moving obstacles and their tracks, the room's centre.")
    p._sub = "plot-world"
    from walker.cli.args import _world_file

    p.add_argument("world", type=_world_file, metavar="WORLD", help="world file (YAML)")
    p.add_argument("--out", type=_out_path, default=None,
                   help="output file (.png, .svg or .pdf; default: WORLD-STEM.png in the current folder)")
    p.add_argument("--dpi", type=_positive_int, default=150, help="resolution (default: %(default)s)")


def _record(args):
    """Load the world and simulate the requested trial with tracing on."""
    from walker.cli.args import check_streams, check_world_settings, controller_specs, sim_options
    from walker.files.worldfile import load_world
    from walker.pictures.render import record_walk

    world = load_world(args.world)
    check_world_settings(world)
    check_streams([world], args.rng, args.seed)
    [spec] = controller_specs([args.controller], args.param, args.reset, args.reset_param)
    return record_walk(world, spec, path=args.path, seed=args.seed, options=sim_options(args),
                       user=args.user)


def _cmd_render(args) -> int:
    from walker.pictures import gif
    from walker.pictures.render import render_walk

    gif.check_output(args.out)  # before simulating: a bad suffix or a missing plugin fails now
    t0 = time.perf_counter()
    walk = _record(args)
    t1 = time.perf_counter()
    info = render_walk(walk, args.out, start_frame=args.start_frame, frames=args.frames,
                       stride=args.stride, fps=args.fps, size=args.size)
    t2 = time.perf_counter()
    r = walk.result
    slices = "" if walk.explain else " (no slices: the controller has no explain_frame)"
    who = f"user {r.user} of {r.users}: " if walk.users > 1 else ""
    print(f"{info.path}: {info.frames} frames {info.width_px}x{info.height_px} at {info.fps:g} fps, "
          f"t {info.first_time_s:.1f}-{info.last_time_s:.1f} s, {info.resets_shown} resets shown, "
          f"{info.bytes / 1e6:.2f} MB{slices}; trial {who}{r.frames} frames, {r.resets} resets "
          f"[simulated in {t1 - t0:.1f} s, drawn in {t2 - t1:.1f} s]")
    return 0


def _cmd_plot(args) -> int:
    from walker.pictures.plot import check_output, plot_walk

    check_output(args.out)
    walk = _record(args)
    out = plot_walk(walk, args.out, dpi=args.dpi)
    r = walk.result
    who = f" user {r.user} of {r.users}" if walk.users > 1 else ""
    print(f"{out}: {r.controller} path {r.path}{who} seed {r.seed}, {r.resets} resets, "
          f"{r.virtual_distance_m:.1f} m virtual, {r.frames} frames")
    return 0


def _cmd_plot_world(args) -> int:
    from walker.cli.args import check_world_settings
    from walker.files.worldfile import load_world
    from walker.pictures.plot import check_output, plot_world

    out = check_output(args.out if args.out is not None else f"{Path(args.world).stem}.png")
    world = load_world(args.world)
    check_world_settings(world)
    plot_world(world, out, dpi=args.dpi)
    print(f"{out}: {world.label}")
    return 0


COMMANDS: dict = {"render": _cmd_render, "plot": _cmd_plot, "plot-world": _cmd_plot_world}
"""Command functions by subcommand name; each takes the parsed args and returns an exit code."""
