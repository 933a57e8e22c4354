"""Frame by frame against the authors' own simulator: path 1 of Experiment 1 (tests/data).

With the authors' random stream (``path.rng: c_rand``, seed 3226288) and their float32 arithmetic
(``simulation.arithmetic: authors``), walker's ARC and Vis-Poly walk path 1 exactly as the authors'
C++ simulator does (docs/model.md#authors-replay): every physical pose to the precision the
simulator prints, every reset at the same frame. Without the authors' arithmetic the walks part
at the first near-tie (docs/model.md#arithmetic).
"""

from __future__ import annotations

import csv
import gzip
import math
from pathlib import Path

import numpy as np
import pytest

from walker.controllers import make_controller
from walker.defaults import AUTHORS_SEED
from walker.files.worldfile import load_world
from walker.resets import make_reset_policy
from walker.simulation.frame import TRACE_COLUMNS
from walker.simulation.sim import BatchSimulation, SimOptions

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"
X, Y, H = (TRACE_COLUMNS.index(c) for c in ("phys_x", "phys_y", "phys_heading_rad"))
STARTED = TRACE_COLUMNS.index("reset_started")


def _authors(controller: str) -> tuple[np.ndarray, np.ndarray]:
    """The authors' rows after each step: (x, y, heading) and the frames where a reset starts."""
    with gzip.open(DATA / f"pasumi-exp1-{controller}-path1-physical.csv.gz", "rt") as f:
        rows = list(csv.DictReader(f))[1:]  # the first row is the start state
    pose = np.array([[float(r["phys_pos_x"]), float(r["phys_pos_y"]), float(r["phys_heading"])]
                     for r in rows])
    return pose, np.flatnonzero([r["collision"] == "1" for r in rows])


def _walker(controller: str, arithmetic: str):
    world = load_world(ROOT / "worlds" / "exp1.yaml")
    options = SimOptions(rng="c_rand", arithmetic=arithmetic, trace=True)
    sim = BatchSimulation(world, make_controller(controller), make_reset_policy("r2fd"),
                          seed=AUTHORS_SEED, n_slots=1, options=options)
    [result] = sim.run([0])
    return result


def _parting(trace: np.ndarray, pose: np.ndarray) -> tuple[int, float]:
    """First frame whose position is more than 1 mm from the authors', and the largest distance
    before it (len(pose) if none)."""
    n = min(len(trace), len(pose))
    d = np.hypot(trace[:n, X] - pose[:n, 0], trace[:n, Y] - pose[:n, 1])
    far = np.flatnonzero(d > 1e-3)
    first = int(far[0]) if len(far) else n
    return first, float(d[:first].max())


@pytest.mark.parametrize(("controller", "frames", "resets"), [("arc", 21319, 149),
                                                              ("vispoly", 18970, 120)])
def test_path1_follows_the_authors_frame_by_frame(controller, frames, resets):
    pose, started = _authors(controller)
    assert (len(pose), len(started)) == (frames, resets)
    r = _walker(controller, "authors")
    trace = r.trace
    assert (r.frames, r.resets, r.status) == (frames, resets, "ok")
    # every reset starts in the same frame (the task asks for at least the first 40)
    assert np.array_equal(np.flatnonzero(trace[:, STARTED] > 0), started)
    # every pose equals theirs to the 10 decimals they print (1 mm would be enough to ask)
    first, worst = _parting(trace, pose)
    assert first == frames and worst < 1e-9
    dh = np.abs(np.angle(np.exp(1j * (trace[:, H] - pose[:, 2]))))
    assert dh.max() < 1e-9


@pytest.mark.parametrize(("controller", "parts_at", "same_resets"), [("arc", 444, 4),
                                                                     ("vispoly", 107, 5)])
def test_float64_parts_at_the_first_tie(controller, parts_at, same_resets):
    """walker's own arithmetic follows the authors to float32 noise until the first tie: ARC's
    R2FD tie of 72° and 288° at frame 363 (the turn ends at frame 444), Vis-Poly's equal-area
    slices at frame 107 (docs/model.md#arithmetic)."""
    pose, started = _authors(controller)
    trace = _walker(controller, "float64").trace
    first, worst = _parting(trace, pose)
    assert first == parts_at and worst < 1e-4
    ours = np.flatnonzero(trace[:, STARTED] > 0)
    same = next(k for k in range(len(started)) if ours[k] != started[k])
    assert same == same_resets


def test_first_turn_is_their_float32_turn():
    """The first frames turn in place: the authors' dθ is acosf of a float32 dot product, not the
    4.5° step (0.07853863 rad instead of 0.07853982)."""
    from walker.geometry.float32 import virtual_turn_f32

    step = np.float32(math.pi / 40)
    assert float(virtual_turn_f32(np.float32(1.0), np.float32(np.float32(1.0) + step))) == \
        pytest.approx(0.07853863, abs=1e-8)
    pose, _ = _authors("arc")
    trace = _walker("arc", "authors").trace
    assert np.array_equal(trace[:5, H].astype(np.float32), pose[:5, 2].astype(np.float32))
