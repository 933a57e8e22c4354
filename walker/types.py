"""Plain values that cross module boundaries: frozen, slotted, keyword-only dataclasses.

Units are SI and radians inside walker (docs/model.md#conventions); degrees appear only as ``_deg``
keys in world files and are converted once, at the boundary. Coordinate arrays are float64 of shape
(N, 2) and are stored read-only.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from walker.params import Scalar

__all__ = [
    "Pose",
    "UserSpec",
    "MovingObstacleSpec",
    "EnvironmentSpec",
    "PathSpec",
    "StartPose",
    "ControllerSetting",
    "ResetSetting",
    "SimulationRules",
    "ResetEvent",
    "ContactEvent",
    "frozen_array",
]


def frozen_array(values, *, shape_tail: tuple[int, ...] = (2,)) -> np.ndarray:
    """Return ``values`` as a read-only C-contiguous float64 array of shape (N, *shape_tail)."""
    arr = np.array(values, dtype=np.float64, copy=True).reshape((-1, *shape_tail))
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, slots=True, kw_only=True)
class Pose:
    """A position and heading (world frame, heading CCW from +x)."""

    x_m: float
    y_m: float
    heading_rad: float


@dataclass(frozen=True, slots=True, kw_only=True)
class UserSpec:
    """The simulated user (defaults: ``walker.defaults.USER_PARAMS``)."""

    radius_m: float = 0.5
    reset_buffer_m: float = 0.2
    walk_speed_mps: float = 1.0
    turn_speed_rad_per_s: float = math.pi / 2
    timestep_s: float = 0.05
    count: int = 1
    """Users walking at once in the same physical room (docs/model.md#users)."""

    @property
    def trigger_distance_m(self) -> float:
        """Centre-to-edge distance at which a reset triggers: radius + buffer (docs/model.md#user: 0.70 m)."""
        return self.radius_m + self.reset_buffer_m

    @property
    def step_m(self) -> float:
        """Virtual distance walked per frame (docs/model.md#user: 0.05 m)."""
        return self.walk_speed_mps * self.timestep_s

    @property
    def turn_step_rad(self) -> float:
        """Virtual rotation per turning frame (docs/model.md#user: 4.5° = π/40)."""
        return self.turn_speed_rad_per_s * self.timestep_s

    @property
    def reset_frames(self) -> int:
        """Frames of reset mode per reset: one virtual 360° turn at the turn speed
        (docs/model.md#reset-execution: 80)."""
        return int(round(2 * math.pi / self.turn_step_rad))


@dataclass(frozen=True, slots=True, kw_only=True)
class MovingObstacleSpec:
    """A moving circle, drawn as a regular polygon of ``sides`` sides (vertex 0 on +x).

    ``motion`` is ``"orca"`` (its trajectory comes from the ORCA path model, per trial),
    ``"trajectory"`` (``trajectory`` holds one position per frame; after the last it holds still,
    or starts over when ``loop`` is true) or ``"user"`` (another user's body: the simulation puts
    it where that user is, every frame).
    """

    radius_m: float
    sides: int = 8
    motion: str = "trajectory"
    trajectory: np.ndarray | None = None
    loop: bool = False
    name: str = ""


@dataclass(frozen=True, slots=True, kw_only=True)
class EnvironmentSpec:
    """Validated geometry of one environment (physical or virtual).

    ``boundary`` is counter-clockwise; every obstacle ring is counter-clockwise too (the loader
    normalises orientation). Rings are not closed (first vertex not repeated).
    """

    boundary: np.ndarray
    obstacles: tuple[np.ndarray, ...] = ()
    moving_obstacles: tuple[MovingObstacleSpec, ...] = ()
    obstacle_names: tuple[str, ...] = ()
    center: tuple[float, float] | None = None
    """The room's centre for controllers and resets that steer toward one (``None``: the centre
    of the largest circle in the free space, :attr:`walker.world.Environment.center`)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class StartPose:
    """A fixed start of a trial (``path.start``, docs/world-format.md#start): either pose may be
    ``None`` (drawn as usual)."""

    physical: Pose | None = None
    virtual: Pose | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class PathSpec:
    """Which path model generates virtual paths, and its parameters (validated)."""

    model: str = "waypoints"
    params: Mapping[str, Scalar] = field(default_factory=lambda: MappingProxyType({}))
    start: tuple[StartPose, ...] = ()
    """Fixed start poses (``path.start``): none (every start drawn), one for every path, or one
    per path (path k takes ``start[k]``; :attr:`per_path`)."""
    per_path: bool = False
    """``start`` was written as a list: one start per path, and no path beyond the list."""
    recorded: np.ndarray | None = field(default=None, compare=False, repr=False)
    """The rows of ``params["file"]`` as read when the world was loaded (``file``: x,y; ``replay``:
    x,y,t), read-only: paths are generated from these, never from the file again, so a file
    changed or swapped afterwards (or another machine's file of that name) cannot change a trial."""

    def start_of(self, path_index: int) -> StartPose | None:
        """The fixed start of path ``path_index`` (None: drawn); a ConfigError for a path beyond
        a per-path list."""
        if not self.start:
            return None
        if not self.per_path:
            return self.start[0]
        if path_index >= len(self.start):
            from walker.errors import ConfigError

            raise ConfigError(f"path.start lists {len(self.start)} start pose"
                              f"{'s' if len(self.start) != 1 else ''} (one per path); path "
                              f"{path_index} has none: run at most {len(self.start)} paths")
        return self.start[path_index]


@dataclass(frozen=True, slots=True, kw_only=True)
class ControllerSetting:
    """Parameter overrides for one controller from a world file.

    ``origin`` maps each parameter name to ``"FILE:LINE key.path"`` so that a value the controller
    rejects can be reported where it was written.
    """

    name: str
    params: Mapping[str, Scalar]
    reset: str | None = None
    origin: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))


@dataclass(frozen=True, slots=True, kw_only=True)
class ResetSetting:
    """Parameter overrides for one reset policy from a world file (``resets:``), with the
    ``"FILE:LINE key.path"`` of each value for error messages."""

    name: str
    params: Mapping[str, Scalar]
    origin: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))


@dataclass(frozen=True, slots=True, kw_only=True)
class SimulationRules:
    """How the frame loop treats physical contact (world file ``simulation:``; the table with
    citations is ``walker.defaults.SIMULATION_PARAMS``, the model ``docs/model.md``).

    The defaults work in any room; the paper's world files choose the authors' readings
    (``contact="centre"``, ``facing_normal="line"``, ``reset_escape=False``,
    ``moving_pause="authors"``).
    """

    contact: str = "body"
    """``"body"``: the whole body circle stays clear of walls and static obstacles (a step that
    would make it overlap one is undone); ``"centre"``: only the centre (the authors' check)."""
    facing_normal: str = "corner"
    """``"corner"`` or ``"line"``: which normal says "away from the nearest edge" (trigger, R2FD,
    escape)."""
    reset_escape: bool = True
    """Replace a reset direction the user cannot walk (or that faces a nearby edge) by the nearest
    one that works."""
    moving_pause: str = "bounded"
    """``"bounded"`` or ``"authors"``: whether a physical moving obstacle's pause can restart."""
    arithmetic: str = "float64"
    """``"float64"`` or ``"authors"``: whether exact ties (R2FD's directions, Vis-Poly's slice
    areas, the path expansion's headings) are broken in the authors' float32 arithmetic
    (docs/model.md#arithmetic)."""

    @property
    def body(self) -> bool:
        return self.contact == "body"

    @property
    def corner_normal(self) -> bool:
        return self.facing_normal == "corner"

    @property
    def authors_arithmetic(self) -> bool:
        return self.arithmetic == "authors"


@dataclass(frozen=True, slots=True, kw_only=True)
class ResetEvent:
    """A reset as a traced trial records it (``SimOptions(trace=True)``)."""

    frame: int
    """The frame at whose end the reset started (a trace row's ``frame``)."""
    physical_pose: Pose
    """Where the user stood."""
    trigger: int
    """The physical proximity object nearest the user's centre, which the reset is counted
    against (``resets_static`` / ``resets_moving`` / ``resets_user``): an index of
    ``Environment.obj_kind``, named by ``Environment.describe_object``."""
    direction_rad: float
    """The physical direction the reset turns the user to face (after the reset escape)."""
    escaped: bool = False
    """The reset escape replaced the policy's direction (docs/model.md#escape)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class ContactEvent:
    """One of pymunk's contacts at the end of a traced frame."""

    frame: int
    space: str
    """``"physical"`` or ``"virtual"``."""
    shape: str
    """The user's shape: ``"body"`` (the body circle), ``"buffer"`` (the reset-buffer circle) or
    ``"centre"`` (the centre is inside a solid: the body and buffer overlap it too)."""
    obj: int
    """The object touched: an index of that space's ``Environment.obj_kind``, or -1 for the
    outside of the boundary."""
