"""pymunk spaces of a batch of trials (the only module that imports pymunk).

Each environment is a pymunk space: its walls and static obstacles are segments on the static body,
its moving obstacles are kinematic bodies carrying a regular polygon. Every trial slot of the batch
has a user in each space: a kinematic circle of the user's radius (the *hull*; optional) and, in the
physical space only, a second kinematic body carrying a sensor circle of radius + reset buffer (the
*buffer*, docs/model.md#facing). Collision filters keep the slots apart: slot k's user touches the
walls and slot k's moving obstacles only, so up to 31 slots share one space and any number of spaces
run side by side.

The users are driven by velocity: before each step a body sits at its old position with velocity
``(new - old) / dt``, so the space detects contacts at the new position. After the step
:meth:`BatchSpace.contacts` reads every arbiter in one batch call (``pymunk.batch``) and reports,
per slot, whether the buffer touches physical geometry (the reset trigger's contact,
docs/model.md#facing) and whether the hull overlaps it (virtual contacts are counted; physically it
is walker's optional stricter undo, :attr:`walker.simulation.sim.SimOptions.hull_check`; the authors
check only the centre, docs/model.md#contact).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np
import pymunk
import pymunk.batch as pb
from numba import njit

from walker.world import Environment, regular_polygon

__all__ = ["Role", "BatchSpace", "SLOTS_PER_SPACE"]

SLOTS_PER_SPACE = 31
"""Slots per pymunk space: one category bit each, bit 31 marks the walls."""

_WALL_BIT = 1 << 31
_ALL_SLOTS = _WALL_BIT - 1


class Role(IntEnum):
    """What a kinematic body stands for."""

    HULL = 0
    BUFFER = 1
    MOVING = 2
    STATIC = 3


@dataclass(frozen=True, slots=True)
class _BodyTable:
    role: np.ndarray  # (n_bodies,) Role
    slot: np.ndarray  # (n_bodies,) batch slot
    index: np.ndarray  # (n_bodies,) moving-obstacle index (-1 for users)


class BatchSpace:
    """The pymunk spaces of one environment for ``n_slots`` trial slots.

    Parameters
    ----------
    env : Environment
        Geometry: walls and static obstacles go on each space's static body, moving obstacles
        become kinematic bodies (one set per slot).
    n_slots : int
    hull_radius_m : float or None
        The user's radius; ``None`` for no hull (nothing then reports an overlap; the simulation
        leaves the physical hull out unless :attr:`walker.simulation.sim.SimOptions.hull_check` asks for it).
    buffer_radius_m : float or None
        Radius of the reset-buffer sensor (radius + buffer); ``None`` for no buffer (the virtual
        space: virtual geometry never triggers resets, docs/model.md#facing).
    """

    def __init__(
        self,
        env: Environment,
        n_slots: int,
        *,
        hull_radius_m: float | None,
        buffer_radius_m: float | None,
    ) -> None:
        self.n_slots = n_slots
        self.n_moving = len(env.moving_obstacles)
        self._spaces: list[pymunk.Space] = []
        self._tables: list[_BodyTable] = []
        self._ids: list[np.ndarray] = []  # sorted body ids per space
        self._id_rows: list[np.ndarray] = []  # table row of each sorted id
        self._static_ids: list[int] = []
        self._records: list[np.ndarray] = []
        self._buf = pb.Buffer()
        self._arb = pb.Buffer()
        self._flags = pb.BodyFields.POSITION | pb.BodyFields.VELOCITY
        layout = pb.get_body_layout(self._flags)
        self._pos_col = layout[pb.BodyFields.POSITION][0]
        self._vel_col = layout[pb.BodyFields.VELOCITY][0]
        self._stride = layout.float_stride
        for first in range(0, n_slots, SLOTS_PER_SPACE):
            slots = range(first, min(first + SLOTS_PER_SPACE, n_slots))
            self._build_space(env, slots, hull_radius_m, buffer_radius_m)

    def _build_space(self, env, slots, hull_r, buffer_r) -> None:
        space = pymunk.Space()
        # Report a contact only in the steps in which the shapes touch: with pymunk's default
        # persistence (3) an arbiter, and so a touch or an overlap, lingers two steps after the
        # bodies separate (e.g. after an undo put the user back).
        space.collision_persistence = 1
        wall_filter = pymunk.ShapeFilter(categories=_WALL_BIT, mask=_ALL_SLOTS)
        n = env.n_static_segs
        for ax, ay, bx, by in env.segs[:n]:
            seg = pymunk.Segment(space.static_body, (ax, ay), (bx, by), 0.0)
            seg.filter = wall_filter
            space.add(seg)
        # pymunk iterates the static body too once shapes are attached to it; its row stays zero.
        bodies: dict[int, tuple[int, int, int]] = {space.static_body.id: (Role.STATIC, 0, -1)}
        for k, slot in enumerate(slots):
            bit = 1 << k
            user_filter = pymunk.ShapeFilter(group=k + 1, categories=bit, mask=_WALL_BIT | bit)
            radii = ([] if hull_r is None else [(Role.HULL, hull_r)]) + (
                [] if buffer_r is None else [(Role.BUFFER, buffer_r)])
            for role, r in radii:
                body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
                shape = pymunk.Circle(body, r)
                shape.sensor = True
                shape.filter = user_filter
                space.add(body, shape)
                bodies[body.id] = (role, slot, -1)
            for j, m in enumerate(env.moving_obstacles):
                body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
                verts = regular_polygon(0.0, 0.0, m.radius_m, m.sides)
                shape = pymunk.Poly(body, [tuple(v) for v in verts], radius=0.0)
                shape.sensor = True
                shape.filter = pymunk.ShapeFilter(categories=bit, mask=bit)
                space.add(body, shape)
                bodies[body.id] = (Role.MOVING, slot, j)
        # Rows follow pymunk's native body order, so one batch call moves every body.
        pb.get_space_bodies(space, pb.BodyFields.BODY_ID, self._buf)
        order = np.frombuffer(self._buf.int_buf(), dtype=np.uintp).copy()
        self._buf.clear()
        table = _BodyTable(
            role=np.array([bodies[int(i)][0] for i in order], dtype=np.int64),
            slot=np.array([bodies[int(i)][1] for i in order], dtype=np.int64),
            index=np.array([bodies[int(i)][2] for i in order], dtype=np.int64),
        )
        sort = np.argsort(order)
        self._spaces.append(space)
        self._tables.append(table)
        self._ids.append(order[sort])
        self._id_rows.append(sort)
        self._static_ids.append(space.static_body.id)
        self._records.append(np.zeros((len(order), self._stride), dtype=np.float64))

    def step(
        self,
        old_xy: np.ndarray,
        new_xy: np.ndarray,
        dt_s: float,
        moving_old: np.ndarray,
        moving_new: np.ndarray,
    ) -> None:
        """Move every user from ``old_xy`` to ``new_xy`` (B, 2) and the moving obstacles from
        ``moving_old`` to ``moving_new`` ((B, K, 2) centres) by one space step of ``dt_s``."""
        for space, table, rec in zip(self._spaces, self._tables, self._records, strict=True):
            _fill_records(rec, self._pos_col, self._vel_col, table.role, table.slot, table.index,
                          old_xy, new_xy, moving_old, moving_new, 1.0 / dt_s)
            self._buf.set_float_buf(rec.reshape(-1))
            pb.set_space_bodies(space, self._flags, self._buf)
            space.step(dt_s)

    def contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """Per slot after the last step: ``(buffer_touches, hull_overlaps)`` boolean (B,) arrays.

        ``buffer_touches``: the buffer sensor touches a wall, a static obstacle or one of the slot's
        moving obstacles. ``hull_overlaps``: the user's body itself overlaps one of them.
        """
        touch = np.zeros(self.n_slots, dtype=np.bool_)
        overlap = np.zeros(self.n_slots, dtype=np.bool_)
        for space, table, ids, rows, static_id in zip(
            self._spaces, self._tables, self._ids, self._id_rows, self._static_ids, strict=True
        ):
            self._arb.clear()
            pb.get_space_arbiters(space, _ARBITER_FIELDS, self._arb)
            pairs = np.frombuffer(self._arb.int_buf(), dtype=np.uintp)
            if len(pairs):
                _decode_arbiters(pairs, ids, rows, table.role, table.slot, np.uintp(static_id),
                                 touch, overlap)
        return touch, overlap


_ARBITER_FIELDS = pb.ArbiterFields.BODY_A_ID | pb.ArbiterFields.BODY_B_ID
_HULL, _BUFFER, _MOVING, _STATIC = int(Role.HULL), int(Role.BUFFER), int(Role.MOVING), int(Role.STATIC)


@njit(cache=True)
def _fill_records(rec, p, v, role, slot, index, old_xy, new_xy, mov_old, mov_new, inv_dt):
    for r in range(rec.shape[0]):
        ro = role[r]
        s = slot[r]
        if ro == _HULL or ro == _BUFFER:
            ax, ay, bx, by = old_xy[s, 0], old_xy[s, 1], new_xy[s, 0], new_xy[s, 1]
        elif ro == _MOVING:
            k = index[r]
            ax, ay, bx, by = mov_old[s, k, 0], mov_old[s, k, 1], mov_new[s, k, 0], mov_new[s, k, 1]
        else:
            continue
        rec[r, p] = ax
        rec[r, p + 1] = ay
        rec[r, v] = (bx - ax) * inv_dt
        rec[r, v + 1] = (by - ay) * inv_dt


@njit(cache=True)
def _row_of(ids, rows, body_id):
    i = np.searchsorted(ids, body_id)
    if i < ids.shape[0] and ids[i] == body_id:
        return rows[i]
    return -1


@njit(cache=True)
def _decode_arbiters(pairs, ids, rows, role, slot, static_id, touch, overlap):
    for a in range(0, pairs.shape[0], 2):
        ra = _row_of(ids, rows, pairs[a])
        rb = _row_of(ids, rows, pairs[a + 1])
        for r, o, other_id in ((ra, rb, pairs[a + 1]), (rb, ra, pairs[a])):
            if r < 0:
                continue
            geometry = other_id == static_id or (o >= 0 and role[o] == _MOVING)
            if not geometry:
                continue
            if role[r] == _BUFFER:
                touch[slot[r]] = True
            elif role[r] == _HULL:
                overlap[slot[r]] = True
