"""pymunk spaces of a batch of trials (the only module that imports pymunk).

Each environment is a pymunk space. Its walls and static obstacles are on the static body, twice:
their edges as segments, and the solid around the free space as convex pieces
(:attr:`walker.world.Environment.solid_pieces`: the obstacles and a frame around the boundary).
Its moving obstacles are kinematic bodies carrying a regular polygon the same two ways: its edges
and its inside. Every trial slot of the batch has a user in each space: kinematic circles of the
user's radius (the *body*) and of radius + reset buffer (the *buffer*, docs/model.md#facing)
touch the edges, and a point at the user's centre (a circle of radius 0) touches the insides. A
circle overlaps a solid exactly when it touches the solid's edges or its centre is inside it, so
together they answer whether the body (or the buffer) overlaps geometry, also where the centre
is inside an obstacle, beyond a wall or inside a moving polygon wider than the body. (The
circles never meet the insides: pymunk's circle-polygon test reports contacts up to 1.4 radii
beyond a polygon's vertex along the line of one of its edges, where the point's test and the
circle-segment test are exact.) Collision filters keep the slots apart: slot k's user touches
the static geometry and slot k's moving obstacles only, so up to 15 slots share one space and
any number of spaces run side by side.

The users are driven by velocity: before each step a body sits at its old position with velocity
``(new - old) / dt``, so the space detects contacts at the new position (:meth:`BatchSpace.step`);
:meth:`BatchSpace.place` asks the same at given positions (a step of zero velocity). After the step
:meth:`BatchSpace.contacts` reads every arbiter in one batch call (``pymunk.batch``) and reports,
per slot, pymunk's three answers (:class:`Contacts`): does the body overlap static geometry, does it
overlap a moving obstacle (or another user), does the buffer touch anything. These are the
contacts the frame loop counts and resets on (docs/model.md#contact-truth).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

import numpy as np
import pymunk
import pymunk.batch as pb
from numba import njit

from walker.world import Environment, regular_polygon

__all__ = ["Role", "BatchSpace", "Contacts", "SLOTS_PER_SPACE"]

SLOTS_PER_SPACE = 15
"""Slots per pymunk space: two category bits each (edges, insides), two for the static ones."""

_EDGE_BITS = (1 << SLOTS_PER_SPACE) - 1  # bit k: slot k's circles and its moving edges
_INSIDE_BITS = _EDGE_BITS << SLOTS_PER_SPACE  # bit 15 + k: slot k's centre and moving insides
_WALL_BIT = 1 << 30
_SOLID_BIT = 1 << 31


class Role(IntEnum):
    """What a body stands for."""

    HULL = 0
    """The user's body circle (radius ``radius_m``)."""
    BUFFER = 1
    """The reset-buffer sensor circle (radius + buffer)."""
    MOVING = 2
    STATIC = 3
    CENTRE = 4
    """A point at the user's centre: whether it is inside a solid."""


class Contacts(NamedTuple):
    """pymunk's contacts of each slot after the last step, boolean (B,) arrays."""

    body_static: np.ndarray
    """The body circle overlaps a wall or a static obstacle."""
    body_moving: np.ndarray
    """The body circle overlaps a moving obstacle or another user's body."""
    buffer: np.ndarray
    """The buffer circle touches anything (static or moving)."""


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
        Geometry: the solid pieces go on each space's static body, moving obstacles become
        kinematic bodies (one set per slot).
    n_slots : int
    hull_radius_m : float
        The user's radius (the body circle).
    buffer_radius_m : float
        Radius of the reset-buffer sensor: radius + buffer (docs/model.md#facing).
    """

    def __init__(
        self,
        env: Environment,
        n_slots: int,
        *,
        hull_radius_m: float,
        buffer_radius_m: float,
    ) -> None:
        self.n_slots = n_slots
        self.n_moving = len(env.moving_obstacles)
        self._spaces: list[pymunk.Space] = []
        self._tables: list[_BodyTable] = []
        self._ids: list[np.ndarray] = []  # sorted body ids per space
        self._id_rows: list[np.ndarray] = []  # table row of each sorted id
        self._static_ids: list[int] = []
        self._records: list[np.ndarray] = []
        # what touches what, for diagnostics (touching): each shape's proximity object, and
        # each slot's user bodies by role
        self._shape_obj: dict[pymunk.Shape, int] = {}
        self._user_bodies: dict[int, dict[Role, pymunk.Body]] = {}
        self._n_static_objects = len(env.boundary) + len(env.obstacles)
        self._buf = pb.Buffer()
        self._arb = pb.Buffer()
        self._flags = pb.BodyFields.POSITION | pb.BodyFields.VELOCITY
        layout = pb.get_body_layout(self._flags)
        self._pos_col = layout[pb.BodyFields.POSITION][0]
        self._vel_col = layout[pb.BodyFields.VELOCITY][0]
        self._stride = layout.float_stride
        for first in range(0, n_slots, SLOTS_PER_SPACE):
            slots = range(first, min(first + SLOTS_PER_SPACE, n_slots))
            self._build_space(env, slots, float(hull_radius_m), float(buffer_radius_m))

    def _build_space(self, env: Environment, slots: range, hull_r: float, buffer_r: float) -> None:
        space = pymunk.Space()
        # Report a contact only in the steps in which the shapes touch: with pymunk's default
        # persistence (3) an arbiter, and so a touch or an overlap, lingers two steps after the
        # bodies separate (e.g. after an undo put the user back).
        space.collision_persistence = 1
        edge_filter = pymunk.ShapeFilter(categories=_WALL_BIT, mask=_EDGE_BITS)
        solid_filter = pymunk.ShapeFilter(categories=_SOLID_BIT, mask=_INSIDE_BITS)
        for (ax, ay, bx, by), obj in zip(env.segs[: env.n_static_segs],
                                    env.seg_obj[: env.n_static_segs], strict=True):
            shape = pymunk.Segment(space.static_body, (ax, ay), (bx, by), 0.0)
            shape.filter = edge_filter
            space.add(shape)
            self._shape_obj[shape] = int(obj)
        for piece, obj in zip(env.solid_pieces, env.solid_piece_objects, strict=True):
            shape = pymunk.Poly(space.static_body, [tuple(v) for v in piece], radius=0.0)
            shape.filter = solid_filter
            space.add(shape)
            self._shape_obj[shape] = obj
        # pymunk iterates the static body too once shapes are attached to it; its row stays zero.
        bodies: dict[int, tuple[int, int, int]] = {space.static_body.id: (Role.STATIC, 0, -1)}
        for k, slot in enumerate(slots):
            edge, inside = 1 << k, 1 << (SLOTS_PER_SPACE + k)
            # the user's shapes share a group (they never touch each other), and so do the
            # slot's moving obstacles (no arbiters between them)
            user, obstacles = k + 1, SLOTS_PER_SPACE + k + 1
            for role, r in ((Role.HULL, hull_r), (Role.BUFFER, buffer_r), (Role.CENTRE, 0.0)):
                body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
                shape = pymunk.Circle(body, r)
                shape.sensor = True
                shape.filter = (pymunk.ShapeFilter(group=user, categories=inside,
                                                   mask=_SOLID_BIT | inside)
                                if role == Role.CENTRE else
                                pymunk.ShapeFilter(group=user, categories=edge,
                                                   mask=_WALL_BIT | edge))
                space.add(body, shape)
                bodies[body.id] = (role, slot, -1)
                self._user_bodies.setdefault(slot, {})[role] = body
            for j, m in enumerate(env.moving_obstacles):
                body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
                verts = [tuple(v) for v in regular_polygon(0.0, 0.0, m.radius_m, m.sides)]
                shapes = [pymunk.Segment(body, verts[i - 1], verts[i], 0.0)
                          for i in range(len(verts))]
                for shape in shapes:
                    shape.filter = pymunk.ShapeFilter(group=obstacles, categories=edge, mask=edge)
                fill = pymunk.Poly(body, verts, radius=0.0)
                fill.filter = pymunk.ShapeFilter(group=obstacles, categories=inside, mask=inside)
                shapes.append(fill)
                for shape in shapes:
                    shape.sensor = True
                    self._shape_obj[shape] = self._n_static_objects + j
                space.add(body, *shapes)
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

    def place(self, xy: np.ndarray, moving: np.ndarray, dt_s: float) -> None:
        """Put every user at ``xy`` (B, 2) and the moving obstacles at ``moving`` (B, K, 2), at
        rest, and step: :meth:`contacts` then answers at exactly these positions (e.g. where an
        undone step put the user back)."""
        self.step(xy, xy, dt_s, moving, moving)

    def contacts(self) -> Contacts:
        """pymunk's contacts of every slot after the last step (:class:`Contacts`)."""
        out = Contacts(*(np.zeros(self.n_slots, dtype=np.bool_) for _ in range(3)))
        for space, table, ids, rows, static_id in zip(
            self._spaces, self._tables, self._ids, self._id_rows, self._static_ids, strict=True
        ):
            self._arb.clear()
            pb.get_space_arbiters(space, _ARBITER_FIELDS, self._arb)
            pairs = np.frombuffer(self._arb.int_buf(), dtype=np.uintp)
            if len(pairs):
                _decode_arbiters(pairs, ids, rows, table.role, table.slot, np.uintp(static_id),
                                 *out)
        return out


    def touching(self, slot: int) -> list[tuple[Role, int]]:
        """What slot ``slot``'s user touches where the last step left it, by pymunk's shape query
        (sensors make no arbiters of their own): pairs of
        the user's shape (:attr:`Role.HULL`, :attr:`Role.BUFFER` or :attr:`Role.CENTRE`: the
        centre is inside a solid) and the proximity object touched (an index of
        ``Environment.obj_kind``, -1 for the outside of the boundary), sorted. For diagnostics
        (:mod:`walker.testing`): the loop itself reads :meth:`contacts`."""
        found: set[tuple[Role, int]] = set()
        for role, body in self._user_bodies[slot].items():
            (shape,) = body.shapes  # a query with its filter: the pairs the step tested
            for hit in self._spaces[slot // SLOTS_PER_SPACE].shape_query(shape):
                found.add((role, self._shape_obj[hit.shape]))
        return sorted(found)


_ARBITER_FIELDS = pb.ArbiterFields.BODY_A_ID | pb.ArbiterFields.BODY_B_ID
_HULL, _BUFFER, _MOVING, _CENTRE = int(Role.HULL), int(Role.BUFFER), int(Role.MOVING), int(Role.CENTRE)


@njit(cache=True)
def _fill_records(rec, p, v, role, slot, index, old_xy, new_xy, mov_old, mov_new, inv_dt):
    for r in range(rec.shape[0]):
        ro = role[r]
        s = slot[r]
        if ro == _HULL or ro == _BUFFER or ro == _CENTRE:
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
def _decode_arbiters(pairs, ids, rows, role, slot, static_id, body_static, body_moving, buffer):
    """Per slot: the body circle touches static / moving edges, the buffer touches any edge, the
    centre is inside a static / moving solid (then both circles overlap it)."""
    for a in range(0, pairs.shape[0], 2):
        ra = _row_of(ids, rows, pairs[a])
        rb = _row_of(ids, rows, pairs[a + 1])
        for r, o, other_id in ((ra, rb, pairs[a + 1]), (rb, ra, pairs[a])):
            if r < 0:
                continue
            is_static = other_id == static_id
            if not (is_static or (o >= 0 and role[o] == _MOVING)):
                continue
            ro = role[r]
            b = slot[r]
            if ro == _BUFFER or ro == _CENTRE:
                buffer[b] = True
            if ro == _HULL or ro == _CENTRE:
                if is_static:
                    body_static[b] = True
                else:
                    body_moving[b] = True
