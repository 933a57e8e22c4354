"""``trials.csv``: its columns, its rows and its writer (docs/model.md#metrics).

:class:`TrialResult` is one trial's outcome; :data:`RESULT_FIELDS` the file's columns, in order;
:data:`COLUMN_HISTORY` which version changed them (CHANGELOG.md lists every change, and a resumed
folder written by another version is refused with what changed); :class:`ResultsFile` appends
rows, each flushed and fsynced, and recovers a file a killed run left.
"""

from __future__ import annotations

import csv
import dataclasses
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from walker.errors import ConfigError
from walker.files.atomic import atomic_write
from walker.types import ContactEvent, ResetEvent

__all__ = ["TrialResult", "RESULT_FIELDS", "METRIC_FIELDS", "COLUMN_HISTORY", "ResultsFile",
           "read_trials", "row_key", "column_changes"]

METRIC_FIELDS = (
    "virtual_m_between_resets", "time_s_between_resets", "reset_time_s",
    "injected_translation_m", "injected_rotation_deg", "injected_curvature_deg",
    "translation_gain_min", "translation_gain_max", "translation_gain_mean",
    "rotation_gain_min", "rotation_gain_max", "rotation_gain_mean",
    "curvature_min_deg_per_s", "curvature_max_deg_per_s", "curvature_mean_abs_deg_per_s",
    "mean_distance_to_wall_m", "mean_distance_to_center_m", "max_distance_to_center_m",
)
"""OpenRDW's per-trial summary metrics (docs/model.md#metrics), in ``trials.csv`` order."""

RESULT_FIELDS = (
    "world", "controller", "reset_policy", "users", "path", "user", "seed", "resets",
    "resets_static", "resets_moving", "resets_user", "virtual_distance_m", "physical_distance_m",
    "frames", "reset_frames", "undone_frames", "virtual_contact_frames", "collisions",
    "collision_frames", "escaped_resets", "guarded_resets", "pause_releases", *METRIC_FIELDS,
    "sim_time_s", "wall_time_s", "status",
)
"""Columns of ``trials.csv``, in order."""


@dataclass(frozen=True, slots=True, kw_only=True)
class TrialResult:
    """The outcome of one trial (one virtual path walked with one controller)."""

    world: str
    controller: str
    reset_policy: str
    path: int
    seed: int
    resets: int
    virtual_distance_m: float
    users: int = 1
    """Users who shared the physical room in this trial."""
    user: int = 0
    """Which of them walked this row's path (0 .. users-1)."""
    resets_static: int = 0
    """Resets whose nearest physical object at the reset's start was a wall or static obstacle."""
    resets_moving: int = 0
    """... a moving obstacle (e.g. a person walking through the room)."""
    resets_user: int = 0
    """... another user's body."""
    metrics: Mapping[str, float] = dataclasses.field(default_factory=dict)
    """The columns of :data:`METRIC_FIELDS` (NaN where a gain was never applied)."""
    physical_distance_m: float
    frames: int
    reset_frames: int
    undone_frames: int
    virtual_contact_frames: int
    collisions: int
    """Physical contact events: runs of consecutive frames at whose end the body circle overlaps a
    wall, a static obstacle or a moving obstacle (docs/model.md#contact)."""
    collision_frames: int
    """Frames at whose end the body overlaps physical geometry."""
    escaped_resets: int
    """Resets whose direction the reset escape replaced (docs/model.md#escape)."""
    guarded_resets: int = 0
    """Resets whose direction a rescue rule of the reset policy decided (MR2C's stall guard;
    :meth:`walker.resets.ResetPolicy.guarded`, docs/model.md#rescues)."""
    pause_releases: int = 0
    """Times a moving obstacle's pause was cut short by ``moving_pause: bounded``
    (docs/model.md#moving-pause)."""
    sim_time_s: float
    wall_time_s: float
    status: str = "ok"
    """``"ok"``, or why the trial did not finish (e.g. ``"stuck: ..."``); failed trials are
    kept, never silently dropped."""
    trace: np.ndarray | None = None
    """(frames, len(TRACE_COLUMNS)) per-frame rows when tracing (see ``walker.simulation.frame``)."""
    moving_trace: dict[str, np.ndarray] | None = None
    """With tracing: ``{"physical"|"virtual": (frames, K, 2)}`` moving-obstacle centres."""
    reset_events: tuple[ResetEvent, ...] | None = None
    """With tracing: every reset, in order (where, against what, which way)."""
    contact_events: tuple[ContactEvent, ...] | None = None
    """With tracing: every contact pymunk reported at a frame's end (which of the user's shapes
    touched which object, in which space), in frame order."""

    def __getattr__(self, name: str):
        if name in METRIC_FIELDS:  # trial.injected_translation_m and the like
            return self.metrics.get(name, float("nan"))
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def row(self) -> dict[str, object]:
        """The ``trials.csv`` row."""
        return {f: getattr(self, f) for f in RESULT_FIELDS}


COLUMN_HISTORY: tuple[tuple[str, tuple[str, ...], tuple[str, ...]], ...] = (
    ("0.3.0", ("guarded_resets", "pause_releases", "max_distance_to_center_m"), ()),
)
"""``(version, columns added, columns removed)`` for every version that changed
:data:`RESULT_FIELDS` (CHANGELOG.md has the prose); the newest last. A change of the columns
without a line here fails tests/test_layout.py."""


def column_changes(since: str) -> str:
    """What changed in ``trials.csv``'s columns after version ``since``, as a phrase ("" if
    nothing known did)."""
    def key(v: str) -> tuple[int, ...]:
        return tuple(int(p) if p.isdigit() else 0 for p in v.split("."))

    parts = []
    for version, added, removed in COLUMN_HISTORY:
        if key(version) > key(since):
            what = [f"added {', '.join(added)}" if added else "",
                    f"removed {', '.join(removed)}" if removed else ""]
            parts.append(f"{version} {'; '.join(filter(None, what))}")
    return "; ".join(parts)


def _format(value) -> str:
    if isinstance(value, float):  # numpy's float64 too, whose repr is 'np.float64(1.0)'
        return repr(float(value))
    return str(value)


def row_key(row: Mapping[str, str]) -> tuple[str, str, int, int, int]:
    """A trials.csv row's identity: world, controller, users, path, user (canonical order)."""
    return (row["world"], row["controller"], int(row["users"]), int(row["path"]), int(row["user"]))


class ResultsFile:
    """``trials.csv`` opened for appending; every row is flushed and fsynced when written."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.done: dict[tuple[str, str, int, int, int], dict[str, str]] = {}
        if path.exists():
            self._recover()
        new = not path.exists() or path.stat().st_size == 0
        self._fh = open(path, "a", newline="", encoding="utf-8")  # noqa: SIM115
        self._writer = csv.writer(self._fh)
        if new:
            self._writer.writerow(RESULT_FIELDS)
            self._sync()

    def _recover(self) -> None:
        """Read finished rows; drop a torn last line left by a killed run."""
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            data = data[: data.rfind(b"\n") + 1]
            # aside, then renamed: a kill meanwhile leaves the file as it was, never truncated
            atomic_write(self.path, lambda tmp: tmp.write_bytes(data), fsync=True)
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as e:
            line = data[: e.start].count(b"\n") + 1
            raise ConfigError(f"{self.path}:{line}: not a walker trials file (bytes that are not "
                              "UTF-8 text)") from None
        reader = csv.DictReader(text.splitlines())
        header = reader.fieldnames or []
        if header and set(header) != set(RESULT_FIELDS):
            missing = [f for f in RESULT_FIELDS if f not in header]
            extra = [f for f in header if f not in RESULT_FIELDS]
            what = "; ".join(filter(None, (
                f"missing {', '.join(missing[:4])}{' ...' if len(missing) > 4 else ''}"
                if missing else "", f"unknown {', '.join(extra[:4])}" if extra else "")))
            raise ConfigError(f"{self.path}: not a trials file of this walker version (columns "
                              f"differ: {what}); use another --out folder")
        for row in reader:
            if None in row.values() or None in row:
                raise ConfigError(f"{self.path}: not a walker trials file (a row has "
                                  f"{'fewer' if None in row.values() else 'more'} cells than "
                                  "the header)")
            try:
                key = row_key(row)
            except ValueError:
                bad = next(k for k in ("users", "path", "user") if not row[k].strip().isdigit())
                raise ConfigError(f"{self.path}:{reader.line_num}: not a walker trials file "
                                  f"({bad} {row[bad]!r} is not a whole number)") from None
            self.done[key] = row

    def _sync(self) -> None:
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def append(self, results: Iterable[TrialResult]) -> None:
        try:
            for r in results:
                row = r.row()
                self._writer.writerow([_format(row[f]) for f in RESULT_FIELDS])
                self.done[(r.world, r.controller, r.users, r.path, r.user)] = {
                    f: _format(row[f]) for f in RESULT_FIELDS}
            self._sync()
        except OSError as e:  # a full disk: the rows written so far stay, the next run resumes
            raise ConfigError(f"cannot write {self.path}: {e.strerror or e}; the trials written "
                              "before are kept, and the same command resumes the run") from None

    def close(self) -> None:
        self._fh.close()

    def canonicalise(self) -> None:
        """Rewrite the file in (world, controller, path) order, atomically."""
        def write(tmp: Path) -> None:
            with open(tmp, "w", newline="", encoding="utf-8") as fh:
                w = csv.writer(fh)
                w.writerow(RESULT_FIELDS)
                for key in sorted(self.done):
                    w.writerow([self.done[key][f] for f in RESULT_FIELDS])

        atomic_write(self.path, write, fsync=True)


def read_trials(path: str | Path) -> list[dict[str, str]]:
    """Rows of a ``trials.csv`` (as strings)."""
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))
