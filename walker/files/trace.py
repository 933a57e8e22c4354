"""Per-frame traces as CSV (``walker run --trace``): one file per trial."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from walker.files.atomic import atomic_write
from walker.simulation.frame import TRACE_COLUMNS
from walker.simulation.sim import TrialResult

__all__ = ["write_trace", "read_trace", "MODE_NAMES", "trace_name", "trace_cells",
           "trace_file_name"]

MODE_NAMES = ("walk", "turn", "reset", "still")
"""Trace ``mode`` codes 0..3."""

_INT_COLUMNS = {"frame", "reset_started"}


def trace_cells(row: np.ndarray) -> list[str]:
    """One trace row (:data:`~walker.simulation.frame.TRACE_COLUMNS`) as the CSV's cells."""
    cells = []
    for name, v in zip(TRACE_COLUMNS, row, strict=True):
        if name == "mode":
            cells.append(MODE_NAMES[int(v)])
        elif name in _INT_COLUMNS:
            cells.append(str(int(v)))
        else:
            cells.append(repr(float(v)))
    return cells


def trace_name(result: TrialResult) -> str:
    return trace_file_name(result.world, result.controller, result.path, result.users,
                           result.user)


def trace_file_name(world: str, controller: str, path: int, users: int = 1, user: int = 0) -> str:
    """The trace file's name of user ``user`` of ``users`` on path ``path`` of ``controller`` in
    ``world``: ``<world>_<controller>_path<k>.csv`` for one user,
    ``<world>_<controller>_users<n>_path<k>_user<u>.csv`` for several (one file per user)."""
    safe = "".join(c if c.isalnum() or c in "-_=," else "_" for c in controller)
    if users == 1:
        return f"{world}_{safe}_path{path:04d}.csv"
    return f"{world}_{safe}_users{users}_path{path:04d}_user{user}.csv"


def write_trace(folder: str | Path, result: TrialResult) -> Path:
    """Write ``result.trace`` to ``folder/`` :func:`trace_file_name` (atomically).

    Columns: ``frame, t_s, phys_x, phys_y, phys_heading_rad, virt_x, virt_y, virt_heading_rad,
    mode (walk/turn/reset/still), g_r, g_t, curvature_rad_per_s, reset_started`` and, for worlds
    with moving obstacles, ``{physical,virtual}_moving<k>_{x,y}``.
    """
    if result.trace is None:
        raise ValueError("this result has no trace (run with SimOptions(trace=True))")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / trace_name(result)
    moving = result.moving_trace or {}
    extra_names, extra = [], []
    for space in ("physical", "virtual"):
        if space in moving:
            arr = moving[space]
            for k in range(arr.shape[1]):
                extra_names += [f"{space}_moving{k}_x", f"{space}_moving{k}_y"]
                extra.append(arr[:, k, :])

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow([*TRACE_COLUMNS, *extra_names])
            ext = np.hstack(extra) if extra else np.empty((len(result.trace), 0))
            for row, more in zip(result.trace, ext, strict=True):
                w.writerow(trace_cells(row) + [repr(float(v)) for v in more])

    atomic_write(path, write)
    return path


def read_trace(path: str | Path) -> dict[str, np.ndarray]:
    """Columns of a trace CSV as arrays (``mode`` as strings)."""
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    head, body = rows[0], rows[1:]
    cols = list(zip(*body, strict=True)) if body else [[] for _ in head]
    out = {}
    for name, col in zip(head, cols, strict=True):
        out[name] = np.array(col) if name == "mode" else np.array(col, dtype=np.float64)
    return out
