"""The authors' random paths, draw for draw: start poses and waypoints from one glibc ``rand()`` stream.

The authors' simulator (github.com/pasumi/pasumi) draws everything from C ``rand()`` after
``srand(3226288)`` and one discarded value (``src/config.cpp`` at 1978288). For each path, in this
order, from the one stream of the whole run:

1. virtual start position, 2. physical start position (``sample_point`` of each environment, x then
   y uniform in the boundary's bounding box, both redrawn until the point is legal with clearance
   > 0.70 m; ``src/virtual_environment.cpp``, ``src/physical_environment.cpp`` at 1978288);
3. virtual heading, 4. physical heading, U[0, 2π) (``user_state::set_position_and_heading`` in
   ``src/user_state.cpp`` at 1978288, ``user::init_state`` in ``src/user.cpp`` for path 1);
5. the waypoints: r ~ U[2, 6] then φ ~ U[−π, π] from the previous waypoint, both redrawn until the
   point is legal, its 1 m corridor crosses no edge and its clearance is > 0.70 m
   (``motion_model::sample_point`` in ``src/motion_model.cpp`` at bdce53e).

Every uniform is float32: ``lo + float(rand()) / float(RAND_MAX / (hi - lo))``
(:func:`walker.paths.crand.uniform_f32`), and the samplers' tests use the authors' float32 geometry
(``include/geometry.h``, ``include/vec2f.h`` at 1978288 / db26281), re-implemented here as compiled
float32 kernels, so that every accept/reject decision, and so the number of draws, matches.

Path k depends on paths 0..k−1 (one stream). :func:`c_rand_trial` returns path k of a run for any
k and any call order: it replays the stream from the nearest cached path start (cached per world
content and seed, in-process), so serial, shuffled, parallel and resumed schedules all give the
serial result.

The expansion into per-frame entries is :func:`expand_waypoints`: with ``arithmetic="float32"``
the authors' ``motion_model::generate_path_to_point`` in float32, which :func:`c_rand_trial` uses
when the world's ``simulation.arithmetic`` is ``authors`` (docs/model.md#arithmetic), else
walker's float64 expansion of the same draws. ``path.rng: c_rand`` in a world file (or ``--rng
c_rand``) makes :func:`walker.paths.generate_trial` call :func:`c_rand_trial`
(docs/model.md#c-rand).
"""

from __future__ import annotations

import hashlib
import math
import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from walker.defaults import AUTHORS_SEED, MAX_SAMPLING_TRIES
from walker.errors import SamplingError
from walker.paths.base import TrialPath
from walker.paths.base import expand_waypoints as _expand_waypoints_f64
from walker.paths.crand import GlibcRand, RandState, next_rand, uniform_denominator_f32
from walker.types import Pose, UserSpec
from walker.world import Environment, World

__all__ = [
    "AUTHORS_SEED",
    "COS_OVERLOADS",
    "AuthorsEnv",
    "AuthorsPath",
    "AuthorsPathStream",
    "authors_env",
    "authors_stream",
    "c_rand_paths",
    "c_rand_trial",
    "expand_waypoints",
]


_F32 = np.float32
_ZERO = _F32(0.0)
_ONE = _F32(1.0)
_ANGLE_EPS = _F32(1e-4)  # math::epsilon, the degenerate-vector guard of angle() (include/vec2f.h)
_FLT_MIN = _F32(np.finfo(np.float32).tiny)  # math::min_float: the bounding box's max starts here
_F32_PI = _F32(math.pi)
_F32_TWO_PI = _F32(2.0 * math.pi)

# Which cos the authors' rad_2_vec (include/vec2f.h) calls for its float argument: the header calls
# an unqualified ``cos(rad)`` at global scope. Compiled with g++/libstdc++ after the headers
# src/motion_model.cpp includes first, only the C ``double cos(double)`` is declared there (checked
# with g++ 12: ``decltype(cos(float))`` is double), so the float is widened and the result rounded
# back to float by the vec2f constructor. MSVC, or a translation unit that includes <math.h> before
# vec2f.h, gets the float overload ``cosf``. The two differ in the last bit for ~1 % of arguments.
COS_OVERLOADS = {"double": 0, "float": 1}
"""``cos_overload`` values: ``"double"`` (g++/glibc build, the default) or ``"float"`` (cosf)."""
_COS_FLOAT = 1


# --- float32 geometry of the authors' code -------------------------------------------------------
@njit(cache=True)
def _sign(v) -> int:
    """math::sign: (0 < v) - (v < 0)."""
    return (1 if v > 0 else 0) - (1 if v < 0 else 0)


@njit(cache=True)
def _orient(p1x, p1y, p2x, p2y, p3x, p3y) -> int:
    """geom::orient in float32."""
    return _sign((p2x - p1x) * (p3y - p1y) - (p2y - p1y) * (p3x - p1x))


@njit(cache=True)
def _lines_intersect(a1x, a1y, a2x, a2y, b1x, b1y, b2x, b2y) -> bool:
    """geom::line_line_intersect in float32."""
    return (_orient(a1x, a1y, a2x, a2y, b1x, b1y) != _orient(a1x, a1y, a2x, a2y, b2x, b2y)
            and _orient(b1x, b1y, b2x, b2y, a1x, a1y) != _orient(b1x, b1y, b2x, b2y, a2x, a2y))


@njit(cache=True)
def _length(x, y):
    return math.sqrt(x * x + y * y)


@njit(cache=True)
def _normalize(x, y):
    """vec2f normalize: (x, y) / length, or (x, y) unchanged when the length is 0."""
    ll = _length(x, y)
    if ll != _ZERO:
        return x / ll, y / ll
    return x, y


@njit(cache=True)
def _point_segment_distance(s1x, s1y, s2x, s2y, px, py):
    """geom::line_point_distance in float32: t = dot / (|d|·|d|), clamped to [0, 1]."""
    dx = s2x - s1x
    dy = s2y - s1y
    ll = _length(dx, dy)
    t = ((px - s1x) * dx + (py - s1y) * dy) / (ll * ll)
    if not t > _ZERO:  # math::max(t, 0): (t > 0) ? t : 0
        t = _ZERO
    if not t < _ONE:  # math::min(t, 1): (t < 1) ? t : 1
        t = _ONE
    return _length((s1x + dx * t) - px, (s1y + dy * t) - py)


@njit(cache=True)
def _point_in_polygon(px, py, verts, start, stop) -> bool:
    """geom::point_in_polygon (crossing count with its on-boundary rules) in float32."""
    n = stop - start
    crossings = 0
    for k in range(n):
        i = start + k
        j_prev = start + (n - 1 if k == 0 else k - 1)
        j_next = start + (k + 1) % n
        cx = verts[i, 0]
        cy_ = verts[i, 1]
        nx = verts[j_next, 0]
        ny = verts[j_next, 1]
        if (cx < px and px < nx) or (cx > px and px > nx):
            t = (px - nx) / (cx - nx)
            yc = t * cy_ + (_ONE - t) * ny
            if py == yc:
                return False
            elif py > yc:
                crossings += 1
        if cx == px and cy_ <= py:
            if cy_ == py:
                return False
            if nx == px:
                if (cy_ <= py and py <= ny) or (cy_ >= py and py >= ny):
                    return False
            elif nx > px:
                crossings += 1
            if verts[j_prev, 0] > px:
                crossings += 1
    return crossings % 2 == 1


@njit(cache=True)
def _is_legal(px, py, verts, ring_off) -> bool:
    """environment::point_is_legal: inside the boundary (ring 0), outside every obstacle."""
    if not _point_in_polygon(px, py, verts, ring_off[0], ring_off[1]):
        return False
    for r in range(1, ring_off.shape[0] - 1):
        if _point_in_polygon(px, py, verts, ring_off[r], ring_off[r + 1]):
            return False
    return True


@njit(cache=True)
def _clearance(px, py, walls):
    """environment::get_closest_obstacle_distance (float max when there are no walls)."""
    best = _F32(3.4028235e38)
    for i in range(walls.shape[0]):
        d = _point_segment_distance(walls[i, 0], walls[i, 1], walls[i, 2], walls[i, 3], px, py)
        if d < best:
            best = d
    return best


@njit(cache=True)
def _corridor_free(p1x, p1y, p2x, p2y, half_width, walls) -> bool:
    """motion_model::check_path_for_collision: p1→p2 and its rails at ±half_width cross no wall."""
    ox, oy = _normalize(p1x - p2x, p1y - p2y)
    ux = -oy * half_width
    uy = ox * half_width
    dx = oy * half_width
    dy = -ox * half_width
    for i in range(walls.shape[0]):
        ax = walls[i, 0]
        ay = walls[i, 1]
        bx = walls[i, 2]
        by = walls[i, 3]
        if (_lines_intersect(p1x + ux, p1y + uy, p2x + ux, p2y + uy, ax, ay, bx, by)
                or _lines_intersect(p1x + dx, p1y + dy, p2x + dx, p2y + dy, ax, ay, bx, by)
                or _lines_intersect(p1x, p1y, p2x, p2y, ax, ay, bx, by)):
            return False
    return True


@njit(cache=True)
def _cos_sin(a, cos_mode):
    """rad_2_vec(a) for a float32 a (``cos_mode``: a value of :data:`COS_OVERLOADS`)."""
    if cos_mode == _COS_FLOAT:
        return math.cos(a), math.sin(a)
    ad = np.float64(a)
    return _F32(math.cos(ad)), _F32(math.sin(ad))


# --- the samplers ----------------------------------------------------------------------------
class _Room(NamedTuple):
    """The arrays of an :class:`AuthorsEnv`, as the compiled samplers take them."""

    verts: np.ndarray
    ring_off: np.ndarray
    walls: np.ndarray
    box: np.ndarray


class _Draws(NamedTuple):
    """The constants of one stream's draws (float32 unless said): the heading's uniform
    denominator, the distance's and the angle's lower bounds and denominators, the corridor
    half-width and the clearance, the cos of ``rad_2_vec`` (a :data:`COS_OVERLOADS` value) and the
    tries per point (ints)."""

    heading_den: np.float32
    r_lo: np.float32
    r_den: np.float32
    phi_lo: np.float32
    phi_den: np.float32
    half_width: np.float32
    clearance_m: np.float32
    cos_mode: int
    max_tries: int


@njit(cache=True)
def _draw(ring, meta, lo, den):
    """lo + float(rand()) / den, in float32."""
    return lo + _F32(next_rand(ring, meta)) / den


@njit(cache=True)
def _sample_point(ring, meta, room, draws):
    """environment sample_point: (x, y, ok) — x then y per try, redrawn until legal and clear."""
    box = room.box
    for _ in range(draws.max_tries):
        x = _draw(ring, meta, box[0], box[2])
        y = _draw(ring, meta, box[1], box[3])
        if (_is_legal(x, y, room.verts, room.ring_off)
                and _clearance(x, y, room.walls) > draws.clearance_m):
            return x, y, True
    return _ZERO, _ZERO, False


@njit(cache=True)
def _sample_waypoint(ring, meta, qx, qy, room, draws):
    """motion_model::sample_point: (x, y, ok) — r then φ per try, w = rad_2_vec(φ)·r + q."""
    for _ in range(draws.max_tries):
        r = _draw(ring, meta, draws.r_lo, draws.r_den)
        phi = _draw(ring, meta, draws.phi_lo, draws.phi_den)
        c, s = _cos_sin(phi, draws.cos_mode)
        wx = c * r + qx
        wy = s * r + qy
        if (_is_legal(wx, wy, room.verts, room.ring_off)
                and _corridor_free(qx, qy, wx, wy, draws.half_width, room.walls)
                and _clearance(wx, wy, room.walls) > draws.clearance_m):
            return wx, wy, True
    return _ZERO, _ZERO, False


@njit(cache=True)
def _draw_path(ring, meta, virtual, physical, draws, start, wps):
    """All draws of one path in the rooms ``virtual`` and ``physical`` (:class:`_Room`) with the
    constants ``draws`` (:class:`_Draws`). start ← (vx, vy, px, py, θv, θp); wps (n, 2) ←
    waypoints.

    Returns 0 on success, 1/2 if the virtual/physical start failed, 3 + k if waypoint k failed.
    """
    vx, vy, ok = _sample_point(ring, meta, virtual, draws)
    if not ok:
        return 1
    px, py, ok = _sample_point(ring, meta, physical, draws)
    if not ok:
        return 2
    start[0] = vx
    start[1] = vy
    start[2] = px
    start[3] = py
    start[4] = _draw(ring, meta, _ZERO, draws.heading_den)
    start[5] = _draw(ring, meta, _ZERO, draws.heading_den)
    qx = vx
    qy = vy
    for k in range(wps.shape[0]):
        qx, qy, ok = _sample_waypoint(ring, meta, qx, qy, virtual, draws)
        if not ok:
            return 3 + k
        wps[k, 0] = qx
        wps[k, 1] = qy
    return 0


# --- the expansion ---------------------------------------------------------------------------
@njit(cache=True)
def _expand_f32(x0, y0, th0, wps, step, turn_step, cos_mode, out):
    """motion_model::generate_path_to_point over all waypoints, in float32; returns the entry count.

    ``out`` must hold the worst case (see :func:`_max_entries`).
    """
    n = 0
    cx = x0
    cy = y0
    th = th0
    for k in range(wps.shape[0]):
        gx = wps[k, 0]
        gy = wps[k, 1]
        ddx, ddy = _normalize(gx - cx, gy - cy)  # next_dir = normalize(goal - cur)
        # signed_angle(rad_2_vec(th), next_dir)
        hx, hy = _cos_sin(th, cos_mode)
        denom = math.sqrt(_length(hx, hy) * _length(ddx, ddy))
        if denom < _ANGLE_EPS:
            unsigned = _ZERO
        else:
            d = (hx * ddx + hy * ddy) / denom
            if not d > _F32(-1.0):
                d = _F32(-1.0)
            if not d < _ONE:
                d = _ONE
            unsigned = math.acos(d)
        sgn = _sign(hx * ddy - hy * ddx)
        change = unsigned * _F32(sgn)
        dist = _length(cx - gx, cy - gy)
        n_turn = abs(int(change / turn_step))
        turn_sign = _F32(_sign(change))
        for _ in range(n_turn):
            th = th + turn_step * turn_sign
            out[n, 0] = cx
            out[n, 1] = cy
            out[n, 2] = th
            n += 1
        rem = abs(change) - turn_step * _F32(n_turn)
        if rem != _ZERO:
            th = th + rem * turn_sign
            out[n, 0] = cx
            out[n, 1] = cy
            out[n, 2] = th
            n += 1
        n_walk = int(dist / step)
        c = math.cos(th)  # math::cos: the float overload
        s = math.sin(th)
        for i in range(1, n_walk + 1):
            fi = _F32(i)
            out[n, 0] = cx + c * step * fi
            out[n, 1] = cy + s * step * fi
            out[n, 2] = th
            n += 1
        if dist - step * _F32(n_walk) != _ZERO:
            n += 1
        out[n - 1, 0] = gx  # the goal is appended, or overwrites the last walking entry
        out[n - 1, 1] = gy
        out[n - 1, 2] = th
        cx = gx
        cy = gy
    return n


def _max_entries(start: Pose, wps: np.ndarray, step_m: float, turn_step_rad: float) -> int:
    q = np.vstack([[start.x_m, start.y_m], wps])
    legs = np.hypot(*np.diff(q, axis=0).T)
    return int(np.sum(np.floor(legs / step_m) + 2)) + len(wps) * (int(math.pi / turn_step_rad) + 3)


def _cos_code(cos_overload: str) -> int:
    try:
        return COS_OVERLOADS[cos_overload]
    except KeyError:
        raise ValueError(f"cos_overload must be one of {sorted(COS_OVERLOADS)}, "
                         f"got {cos_overload!r}") from None


def expand_waypoints(
    start: Pose, waypoints: np.ndarray, *, step_m: float, turn_step_rad: float,
    arithmetic: str = "float64", cos_overload: str = "double",
) -> np.ndarray:
    """Per-frame entries through ``waypoints`` (contract of :func:`walker.paths.expand_waypoints`).

    ``arithmetic="float64"`` is walker's expansion. ``"float32"`` is the authors'
    ``motion_model::generate_path_to_point`` (``src/motion_model.cpp`` at bdce53e) in their float32
    arithmetic: start, waypoints, step and turn step are rounded to float32; the turn Δ is their
    ``signed_angle`` (acosf of a clamped float32 dot product), so a turn under ~3.5e-4 rad is
    exactly 0 and gets no entry (float64 gives it a remainder entry); the heading accumulates in
    float32. ``cos_overload`` picks the cos of their ``rad_2_vec`` (:data:`COS_OVERLOADS`). The
    result is float64 holding float32 values.

    >>> e = expand_waypoints(Pose(x_m=0, y_m=0, heading_rad=0), np.array([[0.12, 0.0]]),
    ...                      step_m=0.05, turn_step_rad=math.pi / 40, arithmetic="float32")
    >>> e.round(3).tolist()
    [[0.05, 0.0, 0.0], [0.1, 0.0, 0.0], [0.12, 0.0, 0.0]]
    """
    if arithmetic == "float64":
        return _expand_waypoints_f64(start, waypoints, step_m=step_m, turn_step_rad=turn_step_rad)
    if arithmetic != "float32":
        raise ValueError(f"arithmetic must be 'float64' or 'float32', got {arithmetic!r}")
    code = _cos_code(cos_overload)
    wps = np.ascontiguousarray(np.asarray(waypoints, dtype=np.float64).reshape(-1, 2), dtype=np.float32)
    if len(wps) == 0:
        return np.empty((0, 3))
    out = np.empty((_max_entries(start, wps.astype(np.float64), step_m, turn_step_rad), 3), np.float32)
    n = _expand_f32(_F32(start.x_m), _F32(start.y_m), _F32(start.heading_rad), wps, _F32(step_m),
                    _F32(turn_step_rad), code, out)
    return out[:n].astype(np.float64)


# --- environments and the stream ---------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class AuthorsEnv:
    """An environment as the authors' samplers see it, in float32.

    ``verts``/``ring_off``: all rings stacked (0 = boundary), in walker's stored vertex order (the
    authors' order for the bundled worlds); ``walls`` (W, 4): every ring edge v_i → v_{i+1};
    ``box``: (min_x, min_y, den_x, den_y), the bounding-box origin and sample_point's uniform
    denominators.
    """

    verts: np.ndarray
    ring_off: np.ndarray
    walls: np.ndarray
    box: np.ndarray

    def _room(self) -> _Room:
        return _Room(verts=self.verts, ring_off=self.ring_off, walls=self.walls, box=self.box)


def authors_env(env: Environment) -> AuthorsEnv:
    """The float32 view of ``env`` that the authors' samplers use (static environments only).

    The bounding box keeps the authors' start values: min = float max, max = ``FLT_MIN`` (the
    smallest positive float; ``src/physical_environment.cpp`` at 1978288), so for a boundary lying
    entirely at x < 0 (or y < 0) the box reaches x = 0 (y = 0).
    """
    if env.moving_obstacles:
        raise ValueError("the authors' path stream supports environments without moving obstacles only")
    rings = [env.boundary, *env.obstacles]
    verts = np.ascontiguousarray(np.vstack(rings), dtype=np.float32)
    off = np.zeros(len(rings) + 1, dtype=np.int64)
    off[1:] = np.cumsum([len(r) for r in rings])
    walls = np.vstack([np.hstack([r, np.roll(r, -1, axis=0)]) for r in rings]).astype(np.float32)
    b = env.boundary.astype(np.float32)
    x0, y0 = b[:, 0].min(), b[:, 1].min()
    x1, y1 = max(b[:, 0].max(), _FLT_MIN), max(b[:, 1].max(), _FLT_MIN)
    box = np.array([x0, y0, uniform_denominator_f32(x0, x1), uniform_denominator_f32(y0, y1)],
                   dtype=np.float32)
    return AuthorsEnv(verts=verts, ring_off=off, walls=np.ascontiguousarray(walls), box=box)


@dataclass(frozen=True, slots=True, kw_only=True)
class AuthorsPath:
    """The draws of one path: start poses and waypoints (float32 values), and the draw count."""

    path_index: int
    virtual_start: Pose
    physical_start: Pose
    waypoints: np.ndarray
    """(n, 2) float64 holding float32 values."""
    draws: int
    """``rand()`` values this path consumed."""


class AuthorsPathStream:
    """One run's path stream: the authors' draws of paths 0, 1, 2, ... after ``srand(seed)``.

    Keeps the generator state at the start of every path drawn so far (and the recent paths), so
    path k costs at most one path's draws once paths 0..k−1 have been drawn. Thread-safe.

    Parameters
    ----------
    world : World
        ``path.params`` gives ``waypoints``, ``min_distance_m`` and ``max_distance_m``; the user
        gives the corridor half-width (``radius_m``) and the clearance (``trigger_distance_m``).
    seed : int
        Given to ``srand``; one value is discarded before path 0, as the authors do.
    cos_overload : str
        The cos of the authors' ``rad_2_vec`` (:data:`COS_OVERLOADS`).
    """

    _KEEP_PATHS = 1024

    def __init__(self, world: World, seed: int, *, cos_overload: str = "double",
                 max_tries: int = MAX_SAMPLING_TRIES) -> None:
        self.world = world
        self.seed = int(seed)
        self.cos_overload = cos_overload
        self._cos = _cos_code(cos_overload)
        self._max_tries = int(max_tries)
        self._virtual = authors_env(world.virtual)._room()
        self._physical = authors_env(world.physical)._room()
        p = world.path.params
        self._n_waypoints = int(p["waypoints"])
        r_lo, r_hi = float(p["min_distance_m"]), float(p["max_distance_m"])
        self._draws = _Draws(
            heading_den=uniform_denominator_f32(0.0, _F32_TWO_PI),
            r_lo=_F32(r_lo), r_den=uniform_denominator_f32(r_lo, r_hi),
            phi_lo=-_F32_PI, phi_den=uniform_denominator_f32(-_F32_PI, _F32_PI),
            half_width=_F32(world.user.radius_m), clearance_m=_F32(world.user.trigger_distance_m),
            cos_mode=self._cos, max_tries=self._max_tries)
        g = GlibcRand(self.seed)
        g.rand()  # the authors discard one value after srand
        self._starts: list[RandState] = [g.state]
        self._paths: OrderedDict[int, AuthorsPath] = OrderedDict()
        self._lock = threading.Lock()

    @property
    def n_known(self) -> int:
        """Paths whose start state is cached: paths 0..n_known−1 cost one path's draws."""
        return len(self._starts)

    def _draw_one(self, g: GlibcRand, k: int) -> AuthorsPath:
        ring, meta = g.arrays()
        start = np.zeros(6, dtype=np.float32)
        wps = np.zeros((self._n_waypoints, 2), dtype=np.float32)
        before = g.drawn
        status = _draw_path(ring, meta, self._virtual, self._physical, self._draws, start, wps)
        if status:
            what = (("virtual start pose", "physical start pose")[status - 1] if status < 3
                    else f"virtual path waypoint {status - 3}")
            raise SamplingError(f"path {k}: {what}: nothing acceptable in {self._max_tries} draws "
                                "(authors' C rand() stream)")
        s = start.astype(np.float64)
        return AuthorsPath(
            path_index=k,
            virtual_start=Pose(x_m=float(s[0]), y_m=float(s[1]), heading_rad=float(s[4])),
            physical_start=Pose(x_m=float(s[2]), y_m=float(s[3]), heading_rad=float(s[5])),
            waypoints=wps.astype(np.float64),
            draws=g.drawn - before,
        )

    def path(self, k: int) -> AuthorsPath:
        """The draws of path k (0-based: path 0 is the authors' "path #1")."""
        if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 0:
            raise ValueError(f"path index must be a non-negative integer, got {k!r}")
        k = int(k)
        with self._lock:
            hit = self._paths.get(k)
            if hit is not None:
                self._paths.move_to_end(k)
                return hit
            j = min(k, len(self._starts) - 1)
            g = GlibcRand(self.seed)
            g.state = self._starts[j]
            while True:
                out = self._draw_one(g, j)
                if j + 1 == len(self._starts):
                    self._starts.append(g.state)
                if j == k:
                    self._paths[k] = out
                    if len(self._paths) > self._KEEP_PATHS:
                        self._paths.popitem(last=False)
                    return out
                j += 1

    def start_state(self, k: int) -> RandState:
        """The generator state at the start of path k (``srand`` + one discard for k = 0)."""
        if k >= len(self._starts):
            self.path(k - 1)
        return self._starts[k]

    def trial(self, k: int, *, arithmetic: str = "float32", user: UserSpec | None = None) -> TrialPath:
        """Path k as a :class:`~walker.paths.TrialPath`: the draws expanded into entries by
        :func:`expand_waypoints` (``arithmetic="float32"``: the authors' expansion) with the
        step and turn step of ``user`` (default: the stream's world's user)."""
        ap = self.path(k)
        u = self.world.user if user is None else user
        entries = expand_waypoints(ap.virtual_start, ap.waypoints, step_m=u.step_m,
                                   turn_step_rad=u.turn_step_rad, arithmetic=arithmetic,
                                   cos_overload=self.cos_overload)
        return TrialPath(path_index=k, physical_start=ap.physical_start,
                         virtual_start=ap.virtual_start, entries=entries)


def _world_key(world: World, seed: int, cos_overload: str) -> str:
    """A digest of everything a stream depends on."""
    h = hashlib.sha256()
    for env in (world.virtual, world.physical):
        for ring in (env.boundary, *env.obstacles):
            h.update(np.ascontiguousarray(ring, dtype=np.float64).tobytes())
            h.update(b"|")
        h.update(b"#%d#" % len(env.moving_obstacles))
    p = world.path.params
    h.update(repr((p.get("waypoints"), p.get("min_distance_m"), p.get("max_distance_m"),
                   world.user.radius_m, world.user.trigger_distance_m, int(seed),
                   cos_overload)).encode())
    return h.hexdigest()


_STREAMS: OrderedDict[str, AuthorsPathStream] = OrderedDict()
_STREAMS_LOCK = threading.Lock()
_MAX_STREAMS = 32


def authors_stream(world: World, seed: int = AUTHORS_SEED, *,
                   cos_overload: str = "double") -> AuthorsPathStream:
    """The in-process cached :class:`AuthorsPathStream` of (world content, seed)."""
    key = _world_key(world, seed, cos_overload)
    with _STREAMS_LOCK:
        s = _STREAMS.get(key)
        if s is None:
            s = _STREAMS[key] = AuthorsPathStream(world, seed, cos_overload=cos_overload)
            while len(_STREAMS) > _MAX_STREAMS:
                _STREAMS.popitem(last=False)
        else:
            _STREAMS.move_to_end(key)
        return s


def c_rand_trial(world: World, seed: int, path_index: int) -> TrialPath:
    """Trial ``path_index`` drawn from the authors' C ``rand()`` stream seeded with ``seed``.

    Same signature and result type as :func:`walker.paths.generate_trial`; the result does not
    depend on which other trials were generated before, or in which order. The entries come from
    the authors' float32 expansion with ``simulation.arithmetic: authors`` (``world.rules``), else
    from walker's float64 expansion of the same (float32) start pose and waypoints.
    """
    if world.path.model != "waypoints":
        raise ValueError(f"the C rand() stream draws 'waypoints' paths, not {world.path.model!r}")
    arithmetic = "float32" if world.rules.authors_arithmetic else "float64"
    return authors_stream(world, seed).trial(path_index, arithmetic=arithmetic, user=world.user)


def c_rand_paths(world: World, seed: int, n_paths: int) -> list[AuthorsPath]:
    """The draws of paths 0..n_paths−1 of a run (start poses, waypoints, draw counts)."""
    s = authors_stream(world, seed)
    return [s.path(k) for k in range(n_paths)]

