"""The multi-user artificial potential field of Messinger et al. (docs/model.md#messinger-apf).

Messinger, Hodgson & Bachmann 2019, "Effects of tracking area shape and size on artificial
potential field redirected walking" (IEEE VR 2019), as OpenRDW implements it
(``Redirection/Redirectors/MessingerAPF_Redirector.cs``): the force on a user at x is

* for every wall and obstacle edge, cut into pieces of at most ``piece_m`` (equal pieces), each
  piece of length ℓ and midpoint c with d = x − c: ``C·ℓ·d̂/|d|^λ``, counted only if the edge's
  free side faces the user (the edge's normal into the free space has a positive dot product
  with d);
* for every other user at o, facing h_o: ``k·d̂/|d|^γ`` with d = x − o and
  ``k = clamp01((cos θ1 + cos θ2)/2)``, θ1 the angle between the user's heading and o − x, θ2 the
  angle between h_o and x − o (two users walking toward each other repel most).

Kernels take walker's prepared segments (free space on the left of every edge).
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["messinger_force"]


@njit(cache=True)
def _edge_force(px, py, ax, ay, bx, by, c_w, lam, piece_m):
    ex = bx - ax
    ey = by - ay
    length = math.hypot(ex, ey)
    if length == 0.0:
        return 0.0, 0.0
    n_pieces = int(math.ceil(length / piece_m - 1e-12))
    if n_pieces < 1:
        n_pieces = 1
    ell = length / n_pieces
    ux = ex / length
    uy = ey / length
    nx = -uy  # free space is on the left of walker's edges
    ny = ux
    fx = 0.0
    fy = 0.0
    for i in range(n_pieces):
        cx = ax + ux * ell * (i + 0.5)
        cy = ay + uy * ell * (i + 0.5)
        dx = px - cx
        dy = py - cy
        d = math.hypot(dx, dy)
        if d == 0.0 or nx * dx + ny * dy <= 0.0:
            continue
        f = c_w * ell / d ** lam / d
        fx += f * dx
        fy += f * dy
    return fx, fy


@njit(cache=True)
def messinger_force(px, py, heading, segs, n_edges, others, present, c_w, lam, gamma, piece_m):
    """The (unnormalised) Messinger force at (px, py) on a user facing ``heading`` (rad).

    ``segs[:n_edges]`` are the walls and obstacles (moving ones included, other users' bodies
    not); ``others`` (K, 3) the other users' poses, ``present`` (K,) which of them are in the room.
    """
    fx = 0.0
    fy = 0.0
    for i in range(n_edges):
        gx, gy = _edge_force(px, py, segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3], c_w, lam,
                             piece_m)
        fx += gx
        fy += gy
    hx = math.cos(heading)
    hy = math.sin(heading)
    for j in range(others.shape[0]):
        if not present[j]:
            continue
        dx = px - others[j, 0]
        dy = py - others[j, 1]
        d = math.hypot(dx, dy)
        if d == 0.0:
            continue
        # cos θ1: my heading against the direction to the other; cos θ2: theirs against me
        cos1 = -(hx * dx + hy * dy) / d
        cos2 = (math.cos(others[j, 2]) * dx + math.sin(others[j, 2]) * dy) / d
        k = 0.5 * (cos1 + cos2)
        if k <= 0.0:
            continue
        if k > 1.0:
            k = 1.0
        f = k / d ** gamma / d
        fx += f * dx
        fy += f * dy
    return fx, fy
