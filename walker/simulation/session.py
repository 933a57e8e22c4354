"""Trials walked one frame at a time from outside, with a driver (docs/drivers.md)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from walker.errors import ConfigError
from walker.observation import Gains
from walker.paths import TrialPath
from walker.simulation.drivers import AgentActions
from walker.simulation.frame import MODE_RESET
from walker.simulation.loop import PHASE_MOVE
from walker.simulation.results import TrialResult
from walker.simulation.sim import BatchSimulation
from walker.types import Pose

__all__ = ["Session", "FrameOutput", "start_trial"]

OPEN_ENDED = np.iinfo(np.int64).max
"""A tracked trial's path length: it ends when the caller ends it (:meth:`Session.end`)."""


@dataclass(frozen=True, slots=True, eq=False)
class FrameOutput:
    """One frame of a :class:`Session`, per slot (arrays are copies)."""

    physical_pose: np.ndarray
    """(B, 3) ``(x_m, y_m, heading_rad)`` at the frame's end."""
    virtual_pose: np.ndarray
    """(B, 3) the virtual pose to show."""
    resetting: np.ndarray
    """(B,) bool: the slot is in a reset (the person turns; the virtual world turns with them)."""
    reset_started: np.ndarray
    """(B,) bool: a reset starts at this frame's end."""
    reset_turn_left_rad: np.ndarray
    """(B,) the physical turn the reset still asks for, signed (positive: counter-clockwise);
    0 outside resets."""
    live: np.ndarray
    """(B,) bool: the slot still walks its trial."""


def _finite(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    a = np.asarray(value, dtype=np.float64)
    if a.shape != shape:
        raise ConfigError(f"{name} must have shape {shape}, got {a.shape}")
    if not np.isfinite(a).all():
        raise ConfigError(f"{name} must be finite numbers")
    return a


class Session:
    """Trials walked one frame at a time from outside, with ``sim``'s driver.

    ``trials``: at most ``sim.n_trials`` trials (a :class:`~walker.paths.TrialPath` each, or one
    per user), loaded into the slots at once; with a tracking driver their start poses place the
    users and their entries are not walked (pass :func:`start_trial` ones). Each
    :meth:`frame` runs one frame of every live slot (an agent may first :meth:`observe` it);
    :meth:`end` ends every trial still walking and returns all the results
    (:class:`~walker.simulation.results.TrialResult`, in slot order).
    """

    def __init__(self, sim: BatchSimulation, trials: Sequence[TrialPath | Sequence[TrialPath]]):
        if len(trials) > sim.n_trials:
            raise ConfigError(f"a session of this simulation holds {sim.n_trials} trials; got "
                              f"{len(trials)}")
        self.sim = sim
        self.driver = sim.driver
        self._results: dict[int, TrialResult] = {}
        self._paused = False  # the loop waits for this frame's gains (observe)
        pending = iter(trials)
        for g in range(len(trials)):
            sim._load_next(g, pending)
        if self.driver.tracked:
            sim.n_entries[sim.live] = OPEN_ENDED
            sim.tracked[:] = sim.phys

    def observe(self):
        """This frame's :class:`~walker.observation.Observation`, as the controller sees it when
        it decides (the next entry taken, the moving obstacles moved, the poses not yet): what an
        agent acts on. Runs the frame up to its decision, once; :meth:`frame` runs the rest."""
        if self.driver.tracked:
            raise ConfigError(f"the {self.driver.name} driver's frame starts with the tracked "
                              "pose: call frame(physical_pose=...)")
        if not self._paused:
            self._paused = self.sim._run(None, 1, reference=False, pause_for_gains=True) is None
        return self.sim.obs

    def frame(self, *, gains: Gains | None = None, physical_pose=None) -> FrameOutput:
        """Run one frame (the rest of it after :meth:`observe`): ``gains`` for the agent
        driver (each array (B,)), ``physical_pose`` (B, 3) for a tracking one (slots that are
        not live are ignored)."""
        sim, n = self.sim, self.sim.n_slots
        if self.driver.tracked:
            if physical_pose is None:
                raise ConfigError(f"the {self.driver.name} driver's frame needs physical_pose")
            sim.tracked[:] = _finite("physical_pose", physical_pose, (n, 3))
        if isinstance(self.driver, AgentActions):
            if gains is None:
                raise ConfigError("the agent driver's frame needs gains")
            action = Gains(
                rotation=_finite("gains.rotation", gains.rotation, (n,)),
                translation=_finite("gains.translation", gains.translation, (n,)),
                curvature_rad_per_s=_finite("gains.curvature_rad_per_s",
                                            gains.curvature_rad_per_s, (n,)))
            self.observe()  # the frame up to its decision, if not yet
            self.driver.action = action
        if self._paused:
            sim.take_gains(self.driver.gains(sim))
            sim._run(None, 1, reference=False, resume=PHASE_MOVE)
            self._paused = False
        else:  # the controller's compiled decide where it has one (sim._fused; equal gains)
            sim._run(sim._fused if self.driver.controller_gains else None, 1, reference=False)
        if sim.options.trace:
            sim._record()
        for b in np.flatnonzero(sim.done & sim.live):
            self._finish(int(b))
        resetting = sim.mode == MODE_RESET
        return FrameOutput(
            physical_pose=sim.phys.copy(), virtual_pose=sim.virt.copy(), resetting=resetting,
            reset_started=sim.start.copy(),
            reset_turn_left_rad=np.where(resetting, sim.turn_left[:, 0] * sim.turn_left[:, 1],
                                         0.0),
            live=sim.live.copy())

    def _finish(self, b: int) -> None:
        self._results[b] = self.sim._result(b)
        self.sim.live[b] = False

    def start(self, b: int, trial: TrialPath) -> None:
        """Start ``trial`` in slot ``b`` (one user's slot) while the others walk on: a person
        joining a live room (docs/live.md). The slot must not be walking a trial."""
        sim = self.sim
        if sim.live[b]:
            raise ConfigError(f"slot {b} is walking a trial; finish it first")
        sim._load(b, trial)
        if self.driver.tracked:
            sim.n_entries[b] = OPEN_ENDED
            sim.tracked[b] = sim.phys[b]
        if sim.users > 1:
            group = sim._group_mask(b // sim.users)
            sim._place_users(group, set_old=True)
            sim._place_users(group, set_old=True)

    def finish(self, b: int) -> TrialResult:
        """End slot ``b``'s trial now (a person leaving a live room); its result. The slot's
        body leaves the room (docs/model.md#users)."""
        if not self.sim.live[b]:
            raise ConfigError(f"slot {b} is not walking a trial")
        self._finish(b)
        return self._results.pop(b)

    def end(self) -> list[TrialResult]:
        """End every trial still walking; every trial's result, in slot order."""
        for b in np.flatnonzero(self.sim.live):
            self._finish(int(b))
        return [self._results[b] for b in sorted(self._results)]


def start_trial(physical: Pose, virtual: Pose, path_index: int = 0, user: int = 0) -> TrialPath:
    """A trial for a tracking driver: the user's first physical and virtual poses (the path is
    the tracked motion, so it holds only the virtual start)."""
    return TrialPath(path_index=path_index, physical_start=physical, virtual_start=virtual,
                     entries=np.array([[virtual.x_m, virtual.y_m, virtual.heading_rad]]),
                     user=user)
