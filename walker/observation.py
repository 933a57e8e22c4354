"""What controllers and reset policies see, and what controllers return.

Both are batched: arrays over the trial slots of a batch (B slots; a single trial is B = 1). The
simulation builds one :class:`Observation` per batch and refreshes its arrays in place every frame;
the arrays handed out are read-only views, so a controller cannot change the simulation's state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import types
from numba.extending import overload

from walker.types import UserSpec
from walker.world import Environment

__all__ = ["EnvView", "Observation", "Gains", "readonly_view", "compiled_decide"]


def readonly_view(a: np.ndarray) -> np.ndarray:
    """A read-only view of ``a`` (the owner keeps writing through ``a``)."""
    v = a.view()
    v.setflags(write=False)
    return v


@dataclass(frozen=True, slots=True, eq=False)
class EnvView:
    """One environment as the kernels see it this frame (``walker.geometry`` conventions).

    ``segs`` (B, M, 4) and ``ring_xy`` (B, R, 2) hold each slot's moving obstacles at their current
    position; the first ``n_static_segs`` edges are the static walls and obstacles.
    ``moving_centres`` (B, K, 2) are the moving obstacles' centres.

    ``moving_hidden``: the moving obstacles have no geometry for the controllers and reset policies
    (the authors' on-line ORCA agents, docs/differences.md#exp4-geometry;
    ``path.obstacle_geometry: none``): ``n_segs`` / ``n_rings`` then cover the static geometry
    only, so every ray cast, visibility polygon and distance query ignores them. Their centres stay
    in ``moving_centres``.
    """

    env: Environment
    segs: np.ndarray
    ring_xy: np.ndarray
    moving_centres: np.ndarray
    moving_hidden: bool = False

    @property
    def seg_obj(self) -> np.ndarray:
        return self.env.seg_obj

    @property
    def obj_kind(self) -> np.ndarray:
        return self.env.obj_kind

    @property
    def ring_off(self) -> np.ndarray:
        return self.env.ring_off

    @property
    def n_segs(self) -> int:
        return self.env.n_static_segs if self.moving_hidden else self.env.n_segs

    @property
    def n_static_segs(self) -> int:
        return self.env.n_static_segs

    @property
    def n_rings(self) -> int:
        return self.env.n_static_rings if self.moving_hidden else self.env.n_rings


@dataclass(frozen=True, slots=True, eq=False)
class Observation:
    """The pre-step state of every slot (docs/model.md#frame-loop: controllers see the pose before the
    update).

    Attributes
    ----------
    decide : (B,) bool
        Slots in normal mode this frame; only these need gains (others are resetting or empty).
    first_frame : (B,) bool
        The trial's first frame (ARC skips it, docs/model.md#arc).
    physical_pose, virtual_pose : (B, 3) float64
        ``(x_m, y_m, heading_rad)``.
    virtual_delta : (B, 3) float64
        ``(dx_m, dy_m, dθ_rad)`` of the virtual entry about to be consumed (world frame).
    physical, virtual : EnvView
        In a trial of several users ``physical`` holds the other users' bodies as its last
        moving obstacles (kind ``ObjectKind.USER``, docs/model.md#users).
    user : UserSpec
    others_pose : (B, N-1, 3) float64 or None
        The other users' physical poses ``(x_m, y_m, heading_rad)`` (slot b's j-th other user is
        its j-th body); ``None`` for single-user trials.
    others_present : (B, N-1) bool or None
        Which of them are still in the room (a user who has finished has left it).
    """

    decide: np.ndarray
    first_frame: np.ndarray
    physical_pose: np.ndarray
    virtual_pose: np.ndarray
    virtual_delta: np.ndarray
    physical: EnvView
    virtual: EnvView
    user: UserSpec
    others_pose: np.ndarray | None = None
    others_present: np.ndarray | None = None

    @property
    def n_slots(self) -> int:
        return len(self.decide)

    @classmethod
    def single(
        cls,
        world,
        physical_pose: tuple[float, float, float],
        virtual_pose: tuple[float, float, float],
        virtual_delta: tuple[float, float, float] = (0.0, 0.0, 0.0),
        *,
        first_frame: bool = False,
        decide: bool = True,
        physical_moving: np.ndarray | None = None,
        virtual_moving: np.ndarray | None = None,
    ) -> Observation:
        """A one-slot observation built by hand (for tests and for exploring a controller).

        ``physical_moving`` / ``virtual_moving`` (K, 2) place the environments' moving obstacles
        (default: their first trajectory point).
        """

        def view(env: Environment, centres, hidden=False) -> EnvView:
            segs, rings = env.slot_arrays(1)
            k = len(env.moving_obstacles)
            c = np.zeros((1, k, 2))
            if k:
                if centres is None:
                    centres = [m.trajectory[0] if m.trajectory is not None else (0.0, 0.0)
                               for m in env.moving_obstacles]
                c[0] = np.asarray(centres, dtype=np.float64)
                from walker.world import place_moving_obstacles

                place_moving_obstacles(segs[0], rings[0], c[0], env.moving_radii,
                                       env.moving_sides, env.n_static_segs,
                                       int(env.ring_off[env.n_static_rings]))
            return EnvView(env=env, segs=readonly_view(segs), ring_xy=readonly_view(rings),
                           moving_centres=readonly_view(c), moving_hidden=hidden)

        def arr(values, n):
            a = np.asarray(values, dtype=np.float64 if n else np.bool_).reshape((1, n) if n else (1,))
            return readonly_view(np.ascontiguousarray(a))

        return cls(
            decide=arr([decide], 0),
            first_frame=arr([first_frame], 0),
            physical_pose=arr(physical_pose, 3),
            virtual_pose=arr(virtual_pose, 3),
            virtual_delta=arr(virtual_delta, 3),
            physical=view(world.physical, physical_moving),
            virtual=view(world.virtual, virtual_moving, world.virtual_moving_hidden),
            user=world.user,
        )


@dataclass(frozen=True, slots=True, eq=False)
class Gains:
    """Redirection gains per slot (docs/model.md#gains), physical/virtual ratios.

    rotation : (B,) float64
        Physical/virtual rotation on turning frames (1 = none).
    translation : (B,) float64
        Physical/virtual displacement on walking frames (1 = none).
    curvature_rad_per_s : (B,) float64
        Signed heading rate added on walking frames, positive = left (CCW); applied as
        ``rate·dt`` before the step and not scaled by the translation gain (docs/model.md#gains).
    """

    rotation: np.ndarray
    translation: np.ndarray
    curvature_rad_per_s: np.ndarray

    @classmethod
    def identity(cls, n_slots: int) -> Gains:
        return cls(
            rotation=np.ones(n_slots),
            translation=np.ones(n_slots),
            curvature_rad_per_s=np.zeros(n_slots),
        )

    def reset_identity(self) -> None:
        """Set every slot to no redirection (buffers are reused frame to frame)."""
        self.rotation.fill(1.0)
        self.translation.fill(1.0)
        self.curvature_rad_per_s.fill(0.0)


def compiled_decide(state) -> None:
    """A controller's decision for one frame, called from compiled code (docs/model.md#frame-loop).

    The simulation's frame loop (:mod:`walker.simulation.loop`) runs many frames per call
    into compiled code; it calls ``compiled_decide(state)`` where the Python loop would call
    ``controller.decide(obs)``. ``state`` is what the controller's ``compiled_state(obs)`` returned:
    a ``typing.NamedTuple`` of its own class holding the observation's arrays, the controller's
    scratch, memory and gain buffers. Each controller that offers the fast path registers a
    ``numba.extending.overload`` of this function for its state class, which writes the same gains
    ``decide`` would. Called from Python, it is not implemented.
    """
    raise NotImplementedError("compiled_decide runs in compiled code only")


@overload(compiled_decide)
def _no_compiled_decision(state):
    """``compiled_decide(None)``: no compiled decision (the frame loop pauses for the gains
    before it could call this; registered so that the loop types for a None state)."""
    if isinstance(state, types.NoneType):
        return lambda state: None
    return None
