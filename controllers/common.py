"""What the bundled controllers' kernels share: the structs they take and the rules they have in common.

A kernel takes ``typing.NamedTuple`` structs of named, typed fields (numba passes them by value):
:class:`ObservedArrays`, the observation's arrays; :class:`GainArrays`, the gain buffers it
writes; a controller's own struct of scratch and memory; and one of its parameters. A kernel
takes the arrays out of its structs once, before its loop over the slots: a field read per slot
costs reference counting. A compile-time switch (``True`` or ``None``, docs/model.md#compilation)
stays an argument of its own: numba drops a branch ``if x is not None`` only for an argument
``x``, not for a field.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numba
import numpy as np
from numba import njit

from walker.observation import Gains, Observation

__all__ = ["ObservedArrays", "GainArrays", "KernelCall", "start_slot"]


class ObservedArrays(NamedTuple):
    """The (B, ...) arrays of an :class:`~walker.observation.Observation`, same names."""

    decide: np.ndarray
    first_frame: np.ndarray
    physical_pose: np.ndarray
    virtual_pose: np.ndarray
    virtual_delta: np.ndarray

    @classmethod
    def of(cls, obs: Observation, first_frame: np.ndarray | None = None) -> ObservedArrays:
        """``obs``'s arrays; ``first_frame`` replaces its mask (ARC's run-long memory)."""
        return cls(obs.decide, obs.first_frame if first_frame is None else first_frame,
                   obs.physical_pose, obs.virtual_pose, obs.virtual_delta)


class GainArrays(NamedTuple):
    """The (B,) buffers of a :class:`~walker.observation.Gains`, same names."""

    rotation: np.ndarray
    translation: np.ndarray
    curvature_rad_per_s: np.ndarray

    @classmethod
    def of(cls, gains: Gains) -> GainArrays:
        return cls(gains.rotation, gains.translation, gains.curvature_rad_per_s)


class KernelCall:
    """A controller's kernel call from Python (``decide``), built and typed once per observation.

    numba types a NamedTuple argument in Python at every call, about 0.3 µs a field: for a
    controller's state, more than the kernel takes for a batch of 16 slots. The arguments built
    over one observation stay valid (its arrays are refreshed in place, and a controller replaces
    its own buffers only in ``bind``, which makes a new instance), so they are built once and the
    compiled entry point for their types is called directly every frame.
    """

    def __init__(self) -> None:
        self._obs: Observation | None = None
        self._call = None

    def __call__(self, obs: Observation, build) -> None:
        """Run ``kernel(*args)`` where ``build(obs)`` is ``(kernel, *args)`` (called once per
        ``obs``)."""
        if obs is not self._obs:
            kernel, *args = build(obs)
            sig = tuple(numba.typeof(a) for a in args)
            kernel.compile(sig)  # or loads it from the cache
            self._call = functools.partial(kernel.overloads[sig].entry_point, *args)
            self._obs = obs
        self._call()


@njit(cache=True, inline="always")
def start_slot(decide, delta, g_rot, g_trans, g_curv, b):
    """The start of a rule that redirects only a frame that turns or moves: does slot ``b``
    decide this frame (its gains are then set to the identity) and does its virtual entry
    ``delta[b]`` turn or move? ``(redirect, dθ, |Δp|)``."""
    if not decide[b]:
        return False, 0.0, 0.0
    g_rot[b] = 1.0
    g_trans[b] = 1.0
    g_curv[b] = 0.0
    dth = delta[b, 2]
    dpos = math.hypot(delta[b, 0], delta[b, 1])
    return dth != 0.0 or dpos != 0.0, dth, dpos
