"""Exact orientation signs (Shewchuk's orient2d), the predicate every decision of the index rests on.

J. R. Shewchuk, "Adaptive precision floating-point arithmetic and fast robust geometric
predicates", 1997, doi:10.1007/PL00009321: the floating-point determinant is trusted when it
exceeds an error bound; otherwise the six products are expanded exactly (Dekker's split and
Knuth's two-sum) and summed without error, so the sign is exact for any finite input.
"""

from __future__ import annotations

from numba import njit

__all__ = ["orient_exact"]

_SPLITTER = 134217729.0  # 2^27 + 1 (Dekker split)
_EPS = 2.0 ** -53
_CCW_ERR_A = (3.0 + 16.0 * _EPS) * _EPS  # Shewchuk's orient2d error bound A


@njit(cache=True)
def _two_sum(a, b):
    x = a + b
    bv = x - a
    av = x - bv
    return x, (a - av) + (b - bv)


@njit(cache=True)
def _two_prod(a, b):
    x = a * b
    c = _SPLITTER * a
    ahi = c - (c - a)
    alo = a - ahi
    c = _SPLITTER * b
    bhi = c - (c - b)
    blo = b - bhi
    err = x - ahi * bhi
    err -= alo * bhi
    err -= ahi * blo
    return x, alo * blo - err


@njit(cache=True)
def _grow(h, k, b):
    # Shewchuk's grow_expansion_zeroelim in place: h[:k] + b as a nonoverlapping expansion
    q = b
    m = 0
    for i in range(k):
        q, hh = _two_sum(q, h[i])
        if hh != 0.0:
            h[m] = hh
            m += 1
    if q != 0.0:
        h[m] = q
        m += 1
    return m


@njit(cache=True)
def _grow_prod(h, k, a, b, sign):
    x, y = _two_prod(a, b)
    k = _grow(h, k, sign * y)
    return _grow(h, k, sign * x)


@njit(cache=True)
def _orient_expansion(ax, ay, bx, by, cx, cy, h) -> int:
    # (b - a) x (c - a) = bx cy - bx ay - ax cy - by cx + by ax + ay cx, summed exactly
    k = _grow_prod(h, 0, bx, cy, 1.0)
    k = _grow_prod(h, k, bx, ay, -1.0)
    k = _grow_prod(h, k, ax, cy, -1.0)
    k = _grow_prod(h, k, by, cx, -1.0)
    k = _grow_prod(h, k, by, ax, 1.0)
    k = _grow_prod(h, k, ay, cx, 1.0)
    if k == 0:
        return 0
    return 1 if h[k - 1] > 0.0 else -1


@njit(cache=True, inline="always")
def orient_exact(ax, ay, bx, by, cx, cy, h) -> int:
    """Exact sign of ``(b - a) x (c - a)`` (1 counter-clockwise, -1 clockwise, 0 collinear).

    Shewchuk's orient2d: the floating-point value is returned when it exceeds the error bound
    ``(3 + 16 eps) eps (|l| + |r|)``; otherwise the determinant is expanded into six exact
    products (``h`` is a scratch of >= 13 floats) and summed without error.
    """
    detl = (bx - ax) * (cy - ay)
    detr = (by - ay) * (cx - ax)
    det = detl - detr
    bound = _CCW_ERR_A * (abs(detl) + abs(detr))
    if det > bound:
        return 1
    if -det > bound:
        return -1
    return _orient_expansion(ax, ay, bx, by, cx, cy, h)


@njit(cache=True, inline="always")
def _orient_v(px, py, vxy, u, v, h) -> int:
    # sign of (u - p) x (v - p) for vertices u, v
    return orient_exact(px, py, vxy[u, 0], vxy[u, 1], vxy[v, 0], vxy[v, 1], h)
