"""``walker serve`` and ``walker replay``: parsers and commands (the work: :mod:`walker.live`)."""

from __future__ import annotations

import argparse
import asyncio
import os
import signal
import sys

__all__ = ["add_parsers", "COMMANDS"]


def _port(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number 0-65535, got {text!r}") from None
    if not 0 <= v <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port number 0-65535, got {text!r}")
    return v


def add_parsers(sub) -> None:
    from walker.cli.args import _out_path, _param, _positive_int, _seed, _world_file
    from walker.defaults import LIVE_PARAMS, MAX_USERS

    p = sub.add_parser(
        "serve", help="redirect people in headsets live: a WebSocket server and a browser page",
        description="Run a live room (docs/live.md): headsets (or the page at http://HOST:PORT/, "
        "or walker.live.connect) stream their tracked pose; walker answers with the redirected "
        "virtual pose, the gains and any reset to make, with the simulation's controllers, "
        "resets and contacts. Loopback only unless --host says otherwise, and then --token is "
        "required. Ctrl-C ends every trial and closes the recording.")
    p._sub = "serve"
    p.add_argument("world", type=_world_file, metavar="WORLD")
    p.add_argument("--controller", required=True, help="the redirection controller")
    p.add_argument("--param", action="append", type=_param, default=[], metavar="NAME=VALUE",
                   help="a controller parameter (repeatable)")
    p.add_argument("--reset", default=None, help="the reset policy (default: the controller's)")
    p.add_argument("--users", type=_positive_int, default=1,
                   help=f"people in the room at most (default: %(default)s; up to {MAX_USERS})")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default: %(default)s)")
    p.add_argument("--port", type=_port, default=8765,
                   help="port (default: %(default)s; 0 picks a free one)")
    p.add_argument("--token", default=None, help="the token every join must carry (required "
                   "when --host is not a loopback address)")
    p.add_argument("--record", type=_out_path, default=None, metavar="DIR",
                   help="record every session under DIR (trials.csv, traces, inputs; "
                        "'walker replay' walks them again)")
    p.add_argument("--set", action="append", type=_param, default=[], metavar="NAME=VALUE",
                   dest="live", help="a live setting (repeatable): " + ", ".join(
                       f"{k} (default {v.default})" for k, v in LIVE_PARAMS.items()))
    p.add_argument("--seed", type=_seed, default=0, help="the room's seed (default: 0)")

    p = sub.add_parser(
        "replay", help="walk a recorded live session again and check every decision",
        description="Walk each recorded live session (a session folder, or a --record folder "
        "of them) through the simulator's tracked-pose driver and compare every decision with "
        "the recorded one: the gains, the reset frames and directions, the virtual poses. Exit "
        "1 if any differs.")
    p._sub = "replay"
    p.add_argument("folder", metavar="DIR", help="a session folder or a --record folder")
    p.add_argument("--out", type=_out_path, default=None, metavar="DIR",
                   help="also write the replayed trials.csv and traces here")


def _cmd_serve(args) -> int:
    from walker.cli.args import controller_specs
    from walker.files.worldfile import load_world
    from walker.live.record import Recorder
    from walker.live.room import LiveRoom
    from walker.live.server import LiveServer

    world = load_world(args.world)
    [spec] = controller_specs([args.controller], args.param, args.reset, ())
    room = LiveRoom(world, args.controller, users=args.users, params=dict(args.param),
                    reset=args.reset, settings=dict(args.live), seed=args.seed,
                    recorder=Recorder(args.record) if args.record else None)
    server = LiveServer(room, args.host, args.port, args.token)

    async def main() -> None:
        stop, started = asyncio.Event(), asyncio.Event()
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, stop.set)
        task = asyncio.create_task(server.run(started=started, stop=stop))
        up = asyncio.create_task(started.wait())
        await asyncio.wait({task, up}, return_when=asyncio.FIRST_COMPLETED)
        if task.done():  # it could not start (the port is taken, ...): its error, not a hang
            up.cancel()
            task.result()
        where = f"{args.host}:{server.bound_port}"
        print(f"walker serve: {world.label}, {spec.label}, {args.users} user(s) at "
              f"{room.settings.rate_hz:g} Hz on ws://{where}/ - the page: http://{where}/"
              + (f" - recording to {room.recorder.folder}" if room.recorder else ""), flush=True)
        await task

    try:
        asyncio.run(main())
    except OSError as e:
        from walker.errors import ConfigError
        why = os.strerror(e.errno).lower() if e.errno else str(e)
        raise ConfigError(f"walker serve: cannot listen on {args.host}:{args.port}: {why}") from None
    n = len(room.results)
    print(f"walker serve: stopped; {n} trial(s)" + (
        f" recorded in {room.recorder.folder}" if room.recorder else ""), file=sys.stderr)
    return 0


def _cmd_replay(args) -> int:
    from walker.live.record import replay, session_folders

    worst = 0
    for folder in session_folders(args.folder):
        rep = replay(folder, out=args.out)
        resets = sum(r.resets for r in rep.trials)
        verdict = ("every decision equal (gains, virtual poses, reset frames and directions)"
                   if rep.difference is None else f"DIFFERS: {rep.difference}")
        print(f"{folder.name}: {rep.frames} frames, {len(rep.trials)} trial(s), {resets} "
              f"reset(s), {rep.compared} decisions compared: {verdict}")
        worst = max(worst, 0 if rep.difference is None else 1)
    return worst


COMMANDS: dict = {"serve": _cmd_serve, "replay": _cmd_replay}
"""Command functions by subcommand name; each takes the parsed args and returns an exit code."""
