"""The authors' float32 geometry, where it decides ties (``simulation.arithmetic: authors``).

The authors' C++ simulator (github.com/pasumi/pasumi at 8273d1e) computes everything in ``float``.
walker computes in float64; the two agree to float32 noise except where two candidates are
*exactly* equal in exact arithmetic (two reset directions that hit the same wall at the same
distance, two slices of the same area): then the C++'s float32 rounding decides, and the order of
the candidates when the rounded values are equal too. These kernels reproduce the C++ formulas
operation by operation in float32 (numba keeps float32 arithmetic in float32), so that walker
breaks such ties the same way (docs/model.md#arithmetic):

* :func:`ray_distance_f32`: ``environment::get_distance_in_direction_from_point`` with
  ``geom::ray_line_intersect`` (``src/environment.cpp`` at 3beef3c, ``include/geometry.h`` at
  1978288), with the float ``abs`` the authors' MSVC build used;
* :func:`normal_to_point_f32`: ``geom::normal_to_point`` (``include/geometry.h``);
* :func:`rad_2_vec_f32`: ``rad_2_vec`` (``include/vec2f.h`` at db26281): the float angle is
  widened to double for ``cos``/``sin`` (the g++/glibc build) and the result rounded to float;
* :func:`r2fd_directions_f32`: R2FD's sample directions ``rad_2_vec(((2·π)/20)·k)`` with
  ``math::pi`` a float (``src/reset_to_forward_distance.cpp`` at 1978288);
* :func:`triangle_area_f32`: ``geom::polygon_area`` of a slice ``(p1, p2, (0, 0))``
  (``include/visibility_polygon.h`` at 0109446, ``include/geometry.h``).

Inputs are float32 scalars and float32 arrays; walker's float64 values are rounded to float32 at
the call (they differ from the C++'s own float32 values by float32 noise, which is why only ties
are the business of these kernels).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "F32_MAX",
    "TWO_PI_F32",
    "signed_angle_f32",
    "virtual_turn_f32",
    "clamp_rotation_f32",
    "fmod_f32",
    "turn_step_f32",
    "curvature_deg_f32",
    "curvature_rate_f32",
    "radians_f32",
    "ray_distance_f32",
    "normal_to_point_f32",
    "rad_2_vec_f32",
    "r2fd_directions_f32",
    "triangle_area_f32",
    "walls_f32",
    "slot_walls_f32",
    "wall_buffers_f32",
]

_F32 = np.float32
_ZERO = _F32(0.0)
_ONE = _F32(1.0)
_HALF = _F32(0.5)
_EPS = _F32(1e-4)  # math::epsilon (include/math.hpp)
F32_MAX = _F32(np.finfo(np.float32).max)
"""``math::max_float``: what a ray that hits nothing returns."""
_PI = _F32(math.pi)  # math::pi is a float
TWO_PI_F32 = _F32(2.0 * math.pi)
"""``math::two_pi`` (= ``math::pi * 2`` in float)."""


@njit(cache=True)
def ray_distance_f32(ox, oy, dx, dy, walls, n):
    """Nearest hit along the ray (o, d) over ``walls[:n]`` (rows s1x, s1y, s2x, s2y), in float32.

    ``geom::ray_line_intersect``: p1 = o − s1, p2 = s2 − s1, p3 = (−d_y, d_x), den = p2·p3; a
    segment with |den| < 1e-4 is missed; t1 = (p2 × p1)/den, t2 = (p1·p3)/den; a hit iff t1 ≥ 0
    and 0 ≤ t2 ≤ 1. The smallest t1 over the walls, ``F32_MAX`` if none.
    """
    best = F32_MAX
    p3x = -dy
    p3y = dx
    for i in range(n):
        s1x = walls[i, 0]
        s1y = walls[i, 1]
        p1x = ox - s1x
        p1y = oy - s1y
        p2x = walls[i, 2] - s1x
        p2y = walls[i, 3] - s1y
        den = p2x * p3x + p2y * p3y
        if abs(den) < _EPS:
            continue
        t1 = (p2x * p1y - p2y * p1x) / den
        t2 = (p1x * p3x + p1y * p3y) / den
        if t1 >= _ZERO and t2 >= _ZERO and t2 <= _ONE and t1 < best:
            best = t1
    return best


@njit(cache=True)
def _normalize(x, y):
    ll = math.sqrt(x * x + y * y)
    if ll != _ZERO:
        return x / ll, y / ll
    return x, y


@njit(cache=True)
def normal_to_point_f32(s1x, s1y, s2x, s2y, px, py):
    """Unit normal of the line s1s2 on the side of p, in float32 (``geom::normal_to_point``)."""
    lx, ly = _normalize(s2x - s1x, s2y - s1y)
    tx, ty = _normalize(px - s1x, py - s1y)
    if tx * (-ly) + ty * lx > _ZERO:
        return -ly, lx
    return ly, -lx


@njit(cache=True)
def rad_2_vec_f32(a):
    """``rad_2_vec(a)`` for a float32 angle: float(cos(double(a))), float(sin(double(a)))."""
    ad = np.float64(a)
    return _F32(math.cos(ad)), _F32(math.sin(ad))


@njit(cache=True)
def _sign(v):
    """math::sign: (0 < v) − (v < 0), as a float32."""
    return _F32((1 if v > _ZERO else 0) - (1 if v < _ZERO else 0))


@njit(cache=True)
def signed_angle_f32(v1x, v1y, v2x, v2y):
    """``signed_angle(v1, v2)`` of ``include/vec2f.h`` in float32.

    The magnitude is their ``angle``: ``acos(clamp(v1·v2 / sqrt(|v1|·|v2|), −1, 1))`` (0 when the
    square root is below 1e-4), the sign that of ``v1 × v2`` (0 for parallel and antiparallel
    vectors).
    """
    la = math.sqrt(v1x * v1x + v1y * v1y)
    lb = math.sqrt(v2x * v2x + v2y * v2y)
    denom = math.sqrt(la * lb)
    if denom < _EPS:
        return _ZERO
    d = (v1x * v2x + v1y * v2y) / denom
    if not d > _F32(-1.0):  # math::clamp(d, -1, 1) = min(max(d, -1), 1)
        d = _F32(-1.0)
    if not d < _ONE:
        d = _ONE
    return math.acos(d) * _sign(v1x * v2y - v1y * v2x)


@njit(cache=True)
def virtual_turn_f32(prev_heading, heading):
    """The frame's virtual turn as the authors' ``user_state::step`` measures it:
    ``signed_angle(rad_2_vec(prev), rad_2_vec(cur))`` of two float32 entry headings."""
    ax, ay = rad_2_vec_f32(prev_heading)
    bx, by = rad_2_vec_f32(heading)
    return signed_angle_f32(ax, ay, bx, by)


@njit(cache=True)
def fmod_f32(a, b):
    """C's ``fmod`` of two float32 values (exact, so computed in float64 and rounded without
    loss): the remainder with the sign of ``a``."""
    return _F32(np.fmod(np.float64(a), np.float64(b)))


@njit(cache=True)
def clamp_rotation_f32(a, two_pi):
    """``math::clamp_rotation``: add 2π while negative, then ``fmod(a, 2π)``, in float32."""
    while a < _ZERO:
        a = a + two_pi
    return fmod_f32(a, two_pi)


def turn_step_f32(turn_speed_rad_per_s: float, timestep_s: float) -> np.float32:
    """``resetter::reorient_to_target``'s ``angle_per_dt = radians(ω) / (1 / dt)`` in float32
    (ω in degrees per second, ``radians(a) = a·π/180`` with a float π).

    >>> float(turn_step_f32(math.pi / 2, 0.05)) == float(np.float32(math.pi / 40))
    True
    """
    rad = radians_f32(_F32(math.degrees(turn_speed_rad_per_s)))
    return _F32(rad / _F32(_ONE / _F32(timestep_s)))


def curvature_deg_f32(radius_m: float) -> np.float32:
    """The authors' full curvature in deg/s (per metre at 1 m/s), in float32: ``360 / (2·π·r)``
    (``redirector::curve_radius_to_deg_per_meter`` in ``src/redirector.cpp`` at 1978288)."""
    return _F32(_F32(360.0) / _F32(_F32(_F32(2.0) * _PI) * _F32(radius_m)))


def curvature_rate_f32(radius_m: float) -> np.float32:
    """The full curvature rate in rad/s as the authors' controllers apply it, in float32:
    ``radians(curvature_deg_f32(r))`` (``math::radians(a) = a·π/180``)."""
    return radians_f32(curvature_deg_f32(radius_m))


def radians_f32(deg) -> np.float32:
    """``math::radians``: ``a·π/180`` in float32."""
    return _F32(_F32(_F32(deg) * _PI) / _F32(180.0))


def r2fd_directions_f32(n: int = 20) -> np.ndarray:
    """R2FD's ``n`` sample directions as the C++ builds them, (n, 2) float32.

    The angle of direction k is ``float(float(2·π_f)/n)·float(k)`` (``sample_directions``), its
    vector :func:`rad_2_vec_f32`. So direction 4 (72°) and direction 16 (288°) are not mirror
    images: their vectors differ in the last bits, which decides which of the two wins when both
    hit the same wall at the same distance.

    >>> d = r2fd_directions_f32()
    >>> bool(d[4, 0] == d[16, 0]), bool(d[4, 1] == -d[16, 1])
    (False, False)
    """
    step = _F32(_F32(_F32(2.0) * _PI) / _F32(n))
    out = np.empty((n, 2), dtype=np.float32)
    for k in range(n):
        out[k] = rad_2_vec_f32(_F32(step * _F32(k)))
    return out


@njit(cache=True)
def triangle_area_f32(p1x, p1y, p2x, p2y):
    """``geom::polygon_area`` of the triangle (p1, p2, (0, 0)) in float32.

    The shoelace sums are ``p1x·p2y`` and ``p2x·p1y`` (every other product has a zero factor),
    so the area is ``(fl(p1x·p2y) − fl(p2x·p1y))·0.5`` with each step rounded to float.
    """
    sum1 = p1x * p2y
    sum2 = p2x * p1y
    return (sum1 - sum2) * _HALF


@njit(cache=True)
def slot_walls_f32(static, segs, n_static, n, out):
    """The slot's walls in float32: the static walls (the authors' order), then the moving
    obstacles' edges of ``segs[n_static:n]`` reversed (counter-clockwise, as the authors'
    obstacle rings). Returns the wall count."""
    m = static.shape[0]
    out[:m] = static
    for s in range(n_static, n):
        out[m, 0] = _F32(segs[s, 2])
        out[m, 1] = _F32(segs[s, 3])
        out[m, 2] = _F32(segs[s, 0])
        out[m, 3] = _F32(segs[s, 1])
        m += 1
    return m


def walls_f32(boundary: np.ndarray, obstacles) -> np.ndarray:
    """(W, 4) float32 walls v_i → v_{i+1} of the boundary ring then of each obstacle ring, the
    authors' order (``environment::get_walls`` then each ``obstacle::get_walls``)."""
    rings = [np.asarray(boundary, dtype=np.float64), *(np.asarray(o, dtype=np.float64)
                                                       for o in obstacles)]
    if not rings:
        return np.zeros((0, 4), dtype=np.float32)
    w = np.vstack([np.hstack([r, np.roll(r, -1, axis=0)]) for r in rings])
    return np.ascontiguousarray(w, dtype=np.float32)


def wall_buffers_f32(env) -> tuple[np.ndarray, np.ndarray]:
    """``(static, scratch)`` for :func:`slot_walls_f32`: ``env``'s static walls in float32 (the
    authors' order) and a scratch array with room for its moving obstacles' edges too."""
    static = walls_f32(env.boundary, env.obstacles)
    return static, np.empty((len(static) + env.n_segs - env.n_static_segs, 4), dtype=np.float32)
