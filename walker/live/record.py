"""Recorded live sessions and their replay (docs/live.md#recording).

``walker serve --record DIR`` writes one folder per room, ``DIR/session-<UTC time>-<pid>/``:

* ``session.json``: the world file (path and SHA-256), controller, parameters, reset policy,
  users, live settings and seed: what :func:`replay` needs to build the same room;
* ``inputs.csv``: what the frame loop was given, in order: every ``join`` (the trial's physical
  and virtual start), every frame's applied tracked ``pose`` of each walking user (with the
  pose's ``seq``, -1 when the user sent none and was held) and every ``leave``, each with the
  wall-clock time;
* ``decisions.csv``: what it answered, per frame and user: the virtual pose, the gains, the mode,
  a reset's start and the turn it asks for;
* ``traces/``: each trial's per-frame trace in ``walker run --trace``'s format, with the
  frame's ``wall_time_s``, written as the trial goes;
* ``trials.csv``: each trial's row as ``walker run`` writes it, when the trial ends.

The CSV files are written a line at a time and flushed every frame: a server that is killed loses
at most the frame it was in, and ``walker replay --out`` rebuilds ``trials.csv`` and the traces
from ``inputs.csv``.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from walker.errors import ConfigError
from walker.files.atomic import atomic_write
from walker.files.trace import trace_cells, trace_file_name, write_trace
from walker.simulation.frame import TRACE_COLUMNS
from walker.simulation.results import ResultsFile, TrialResult
from walker.types import Pose

__all__ = ["Recorder", "replay", "ReplayReport", "INPUT_FIELDS", "DECISION_FIELDS"]

INPUT_FIELDS = ("kind", "frame", "user", "wall_time_s", "x_m", "y_m", "heading_rad", "seq",
                "trial", "virtual_x_m", "virtual_y_m", "virtual_heading_rad")
"""Columns of ``inputs.csv``; ``kind`` is ``join``, ``pose`` or ``leave``."""
DECISION_FIELDS = ("frame", "user", "virtual_x_m", "virtual_y_m", "virtual_heading_rad", "g_r",
                   "g_t", "curvature_rad_per_s", "mode", "reset_started", "turn_left_rad")
"""Columns of ``decisions.csv``: the frame loop's answer for each walking user each frame."""


def _f(v: float) -> str:
    return repr(float(v))


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


class Recorder:
    """Writes a live room's session folder under ``root`` (see the module's docstring)."""

    def __init__(self, root: str | os.PathLike) -> None:
        self.root = Path(root)
        self.folder: Path | None = None

    def open(self, room) -> None:
        try:
            self._open(room)
        except OSError as e:
            raise ConfigError(f"{self.root}: cannot record a live session there: "
                              f"{e.strerror or e}") from None

    def _open(self, room) -> None:
        stamp = time.strftime("%Y%m%d-%H%M%S", time.gmtime())
        self.folder = self.root / f"session-{stamp}-{os.getpid()}"
        (self.folder / "traces").mkdir(parents=True, exist_ok=False)
        source = room.world.source
        info = {
            "walker": _version(), "protocol": 1,
            "world": str(Path(source).resolve()) if source else None,
            "world_sha256": sha256(Path(source)) if source else None,
            "controller": room.controller_name, "params": room.params,
            "reset": room.reset_name, "users": room.users, "seed": room.seed,
            "settings": {k: getattr(room.settings, k) for k in room.settings.__slots__},
            "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        }
        atomic_write(self.folder / "session.json",
                     lambda tmp: tmp.write_text(json.dumps(info, indent=1) + "\n"))
        self._inputs = open(self.folder / "inputs.csv", "w", newline="", encoding="utf-8")  # noqa: SIM115
        self._decisions = open(self.folder / "decisions.csv", "w", newline="",  # noqa: SIM115
                               encoding="utf-8")
        self._in = csv.writer(self._inputs)
        self._out = csv.writer(self._decisions)
        self._in.writerow(INPUT_FIELDS)
        self._out.writerow(DECISION_FIELDS)
        self._results = ResultsFile(self.folder / "trials.csv")
        self._traces: dict[int, tuple] = {}  # user -> (file, writer) of the trial walking
        self._label = (room.world.label, room.sim.controller.name)
        self._users = room.users

    def join(self, frame: int, u: int, phys: Pose, virt: Pose, trial: int) -> None:
        self._in.writerow(["join", frame, u, _f(time.time()), _f(phys.x_m), _f(phys.y_m),
                           _f(phys.heading_rad), -1, trial, _f(virt.x_m), _f(virt.y_m),
                           _f(virt.heading_rad)])
        self._inputs.flush()
        fh = open(self.folder / "traces" / trace_file_name(*self._label, trial, self._users, u), "w",  # noqa: SIM115
                  newline="", encoding="utf-8")
        w = csv.writer(fh)
        w.writerow([*TRACE_COLUMNS, "wall_time_s"])
        self._traces[u] = (fh, w)

    def frame(self, frame: int, poses: np.ndarray, walking: list[bool], seqs: list[int]) -> None:
        now = _f(time.time())
        for u, on in enumerate(walking):
            if on:
                self._in.writerow(["pose", frame, u, now, _f(poses[u, 0]), _f(poses[u, 1]),
                                   _f(poses[u, 2]), seqs[u], "", "", "", ""])
        self._inputs.flush()

    def decisions(self, room) -> None:
        sim, now = room.sim, _f(time.time())
        for u in np.flatnonzero(sim.live):
            self._out.writerow(decision_row(room.frame_no - 1, int(u), sim))
            fh, w = self._traces[int(u)]
            w.writerow(trace_cells(sim.trace_row(int(u))) + [now])
            fh.flush()
        self._decisions.flush()

    def leave(self, frame: int, u: int, result: TrialResult) -> None:
        self._in.writerow(["leave", frame, u, _f(time.time()), "", "", "", -1, result.path, "",
                           "", ""])
        self._inputs.flush()
        self._results.append([result])
        self._traces.pop(u)[0].close()

    def close(self) -> None:
        for fh in (self._inputs, self._decisions, *(t[0] for t in self._traces.values())):
            fh.close()
        self._results.close()


def decision_row(frame: int, u: int, sim) -> list:
    """One ``decisions.csv`` row: slot u's answer this frame."""
    turn = sim.turn_left[u, 0] * sim.turn_left[u, 1] if (sim.mode[u] == 1 or sim.start[u]) else 0.0
    return [frame, u, _f(sim.virt[u, 0]), _f(sim.virt[u, 1]), _f(sim.virt[u, 2]),
            _f(sim.g_rot[u]), _f(sim.g_trans[u]), _f(sim.g_curv[u]), int(sim.mode[u]),
            int(bool(sim.start[u])), _f(turn)]


def _version() -> str:
    from walker import __version__
    return __version__


@dataclass(frozen=True, slots=True)
class ReplayReport:
    """What :func:`replay` found: ``frames`` replayed, ``compared`` decision rows, ``trials``
    (the replayed results), and the first ``difference`` (None when every decision is equal)."""

    folder: Path
    frames: int
    compared: int
    trials: tuple[TrialResult, ...]
    difference: str | None


def _read_csv(path: Path, fields: tuple[str, ...]) -> list[dict[str, str]]:
    if not path.exists():
        raise ConfigError(f"{path}: missing (not a recorded live session)")
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        if tuple(reader.fieldnames or ()) != fields:
            raise ConfigError(f"{path}:1: not a walker live recording (columns "
                              f"{reader.fieldnames} are not {list(fields)})")
        rows = []
        for row in reader:
            if None in row.values() or None in row:
                break  # a torn last line (a killed server): the rows before it are whole
            rows.append(row)
        return rows


def replay(folder: str | os.PathLike, *, out: str | os.PathLike | None = None) -> ReplayReport:
    """Walk the recorded session in ``folder`` through the tracked-pose driver, frame by frame,
    and compare every decision with the recorded one (exactly: the floats are written in full).
    ``out``: also write the replayed trials.csv and traces there."""
    from walker.files.worldfile import load_world
    from walker.live.room import LiveRoom

    folder = Path(folder)
    info_path = folder / "session.json"
    if not info_path.exists():
        raise ConfigError(f"{folder}: no session.json (not a recorded live session folder)")
    try:
        info = json.loads(info_path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ConfigError(f"{info_path}: not JSON ({e})") from None
    world_path = info.get("world")
    if not world_path or not Path(world_path).exists():
        raise ConfigError(f"{info_path}: the session's world file {world_path!r} is not there")
    if sha256(Path(world_path)) != info.get("world_sha256"):
        raise ConfigError(f"{info_path}: the world file {world_path} changed since the session "
                          "was recorded (its SHA-256 differs)")
    room = LiveRoom(load_world(world_path), info["controller"], users=int(info["users"]),
                    params=info.get("params") or {}, reset=info.get("reset"),
                    settings=info.get("settings") or {}, seed=int(info.get("seed", 0)),
                    trace=out is not None)
    inputs = _read_csv(folder / "inputs.csv", INPUT_FIELDS)
    recorded = _read_csv(folder / "decisions.csv", DECISION_FIELDS)
    expected = {(int(r["frame"]), int(r["user"])): r for r in recorded}
    sim = room.sim
    compared, frames, difference = 0, 0, None
    poses = sim.phys.copy()
    pending_frame = None

    def run_frame(f: int) -> None:
        nonlocal compared, frames, difference
        room.session.frame(physical_pose=poses)
        room.frame_no = f + 1
        frames += 1
        for u in np.flatnonzero(sim.live):
            want = expected.get((f, int(u)))
            if want is None:
                continue
            got = decision_row(f, int(u), sim)
            compared += 1
            for name, g in zip(DECISION_FIELDS, got, strict=True):
                if difference is None and str(g) != want[name]:
                    difference = (f"frame {f} user {u}: {name} recorded {want[name]}, replayed "
                                  f"{g}")

    for line, row in enumerate(inputs, start=2):
        kind, f, u = row["kind"], int(row["frame"]), int(row["user"])
        if pending_frame is not None and (kind != "pose" or f != pending_frame):
            run_frame(pending_frame)
            pending_frame = None
        if kind == "join":
            room.start_user(u, Pose(x_m=float(row["x_m"]), y_m=float(row["y_m"]),
                                    heading_rad=float(row["heading_rad"])),
                            Pose(x_m=float(row["virtual_x_m"]), y_m=float(row["virtual_y_m"]),
                                 heading_rad=float(row["virtual_heading_rad"])),
                            int(row["trial"]))
        elif kind == "pose":
            poses[u] = [float(row["x_m"]), float(row["y_m"]), float(row["heading_rad"])]
            pending_frame = f
        elif kind == "leave":
            room.finish_user(u)
        else:
            raise ConfigError(f"{folder / 'inputs.csv'}:{line}: kind {kind!r} is not join, pose "
                              "or leave")
    if pending_frame is not None:
        run_frame(pending_frame)
    results = tuple(room.close())
    if out is not None:
        o = Path(out)
        o.mkdir(parents=True, exist_ok=True)
        rf = ResultsFile(o / "trials.csv")
        rf.append(results)
        rf.close()
        for r in results:
            if r.trace is not None:
                write_trace(o / "traces", r)
    if difference is None and compared < len(expected):
        difference = f"{len(expected) - compared} recorded decisions were not replayed"
    return ReplayReport(folder, frames, compared, results, difference)


def session_folders(path: str | os.PathLike) -> list[Path]:
    """``path`` if it is a session folder, else the session folders in it (sorted)."""
    p = Path(path)
    if (p / "session.json").exists():
        return [p]
    found = sorted(q.parent for q in p.glob("session-*/session.json"))
    if not found:
        raise ConfigError(f"{p}: no recorded live session (no session.json in it or in its "
                          "session-* folders)")
    return found

