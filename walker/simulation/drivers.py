"""Where a frame's user motion and gains come from: the drivers (docs/drivers.md).

One frame loop (:mod:`walker.simulation.loop`) serves three sources of motion, sharing the
controllers, the resets, the contacts and the metrics:

* :class:`SimulatedWalker`: the simulated user follows the trial's virtual path and the
  controller chooses the gains (every run of ``walker run``, :func:`walker.simulate`).
* :class:`AgentActions`: the user follows the path; the gains come from outside, one frame at
  a time (a learning agent's actions).
* :class:`TrackedPoses`: the physical pose comes from outside, one frame at a time (a tracked
  headset); the loop returns the virtual pose the controller's gains make of it and any reset
  the person must make.

A driver is a small class with the attributes of :class:`Driver`;
:class:`walker.simulation.session.Session` walks trials with it frame by frame.
"""

from __future__ import annotations

from typing import ClassVar, Protocol, runtime_checkable

from walker.errors import ConfigError
from walker.observation import Gains, Observation
from walker.protocol import ControllerProtocol

__all__ = ["Driver", "SimulatedWalker", "AgentActions", "TrackedPoses", "Simulation"]


class Simulation(Protocol):
    """What a driver sees of the simulation (:class:`walker.simulation.sim.BatchSimulation`)."""

    controller: ControllerProtocol
    obs: Observation


@runtime_checkable
class Driver(Protocol):
    """What the frame loop needs from a driver."""

    name: ClassVar[str]
    """Its name in messages."""
    tracked: ClassVar[bool]
    """True: the physical pose of each frame comes from outside (Session.frame's
    ``physical_pose``); False: from the path follower."""
    controller_gains: ClassVar[bool]
    """True: :meth:`gains` is the controller's ``decide``, so the loop may decide in the
    controller's compiled form instead (the same gains; one call into the loop per frame)."""

    def gains(self, sim: Simulation) -> Gains:
        """This frame's gains for the slots with ``sim.obs.decide`` (called once per frame,
        after the entries and before the poses move)."""


class SimulatedWalker:
    """The simulated user: the path follower moves, the controller decides."""

    name: ClassVar[str] = "walker"
    tracked: ClassVar[bool] = False
    controller_gains: ClassVar[bool] = True

    def gains(self, sim: Simulation) -> Gains:
        return sim.controller.decide(sim.obs)


class AgentActions:
    """The path follower moves; each frame's gains are the ``action`` given to
    Session.frame (an agent's choice; the controller is not asked)."""

    name: ClassVar[str] = "agent"
    tracked: ClassVar[bool] = False
    controller_gains: ClassVar[bool] = False

    def __init__(self) -> None:
        self.action: Gains | None = None

    def gains(self, sim: Simulation) -> Gains:
        if self.action is None:
            raise ConfigError("the agent driver's frame needs gains (Session.frame(gains=...))")
        return self.action


class TrackedPoses:
    """The physical pose comes from a tracking system; the controller decides on the motion it
    shows, and the virtual pose follows through the gains (docs/drivers.md)."""

    name: ClassVar[str] = "tracked"
    tracked: ClassVar[bool] = True
    controller_gains: ClassVar[bool] = True

    def gains(self, sim: Simulation) -> Gains:
        return sim.controller.decide(sim.obs)
