"""The live protocol, version 1 (docs/live.md#protocol): JSON text messages, one object each.

A client joins as a user of the room, then sends its tracked physical pose every frame and reads
the answer; it may leave. The server answers every pose with a ``frame`` message (the virtual
pose, the gains, the reset instruction, the safety instruction, contact warnings, the other
users) and anything it cannot take with an ``error`` message naming what is wrong.

This module only reads and writes messages; :mod:`walker.live.room` decides.
"""

from __future__ import annotations

import json
import math
from typing import Any, NamedTuple

__all__ = ["PROTOCOL_VERSION", "ProtocolError", "Join", "PoseMessage", "Leave", "parse_message",
           "pose_fields", "dumps"]

PROTOCOL_VERSION = 1
"""The version a client names in its ``join`` (docs/live.md#protocol)."""


class ProtocolError(ValueError):
    """A message the server cannot take: ``str(error)`` is the reason sent back."""


class Join(NamedTuple):
    """``{"type": "join", "v": 1, "user": U, "token": T, "x_m", "y_m", "heading_rad", "t_s"}``:
    user U's tracked pose now (the trial's physical start), with the token if the server wants
    one."""

    user: int
    token: str | None
    x_m: float
    y_m: float
    heading_rad: float
    t_s: float


class PoseMessage(NamedTuple):
    """``{"type": "pose", "seq": N, "t_s": T, "x_m", "y_m", "heading_rad"}``: the tracked
    physical pose taken at the client's time T (seconds, any origin, increasing)."""

    seq: int
    t_s: float
    x_m: float
    y_m: float
    heading_rad: float


class Leave(NamedTuple):
    """``{"type": "leave"}``: the user's trial ends now."""


def _number(msg: dict, key: str) -> float:
    if key not in msg:
        raise ProtocolError(f"{msg.get('type')!s} message: missing key {key!r}")
    v = msg[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ProtocolError(f"{msg.get('type')!s} message: {key!r} must be a number, got "
                            f"{json.dumps(v)[:40]}")
    if not math.isfinite(v):
        raise ProtocolError(f"{msg.get('type')!s} message: {key!r} must be finite, got {v!r}")
    return float(v)


def _integer(msg: dict, key: str, *, default: int | None = None) -> int:
    if key not in msg and default is not None:
        return default
    if key not in msg:
        raise ProtocolError(f"{msg.get('type')!s} message: missing key {key!r}")
    v = msg[key]
    if isinstance(v, bool) or not isinstance(v, int):
        raise ProtocolError(f"{msg.get('type')!s} message: {key!r} must be an integer, got "
                            f"{json.dumps(v)[:40]}")
    return v


_KEYS = {
    "join": {"type", "v", "user", "token", "x_m", "y_m", "heading_rad", "t_s"},
    "pose": {"type", "seq", "t_s", "x_m", "y_m", "heading_rad"},
    "leave": {"type"},
}


def parse_message(text: str | bytes, *, max_bytes: int) -> Join | PoseMessage | Leave:
    """One client message, checked; :class:`ProtocolError` with the reason otherwise."""
    size = len(text.encode() if isinstance(text, str) else text)
    if size > max_bytes:
        raise ProtocolError(f"message of {size} bytes is over the limit of {max_bytes}")
    if isinstance(text, bytes):
        raise ProtocolError("binary messages are not part of protocol version 1; send JSON text")
    try:
        msg = json.loads(text)
    except json.JSONDecodeError as e:
        raise ProtocolError(f"not JSON: {e.msg} at line {e.lineno} column {e.colno}") from None
    if not isinstance(msg, dict):
        raise ProtocolError(f"a message is a JSON object, got {type(msg).__name__}")
    kind = msg.get("type")
    if kind not in _KEYS:
        raise ProtocolError(f"unknown message type {json.dumps(kind)[:40]}; expected one of "
                            + ", ".join(sorted(_KEYS)))
    extra = sorted(set(msg) - _KEYS[kind])
    if extra:
        raise ProtocolError(f"{kind} message: unknown key {extra[0]!r}")
    if kind == "leave":
        return Leave()
    if kind == "join":
        v = _integer(msg, "v")
        if v != PROTOCOL_VERSION:
            raise ProtocolError(f"join message: protocol version {v} is not served; this server "
                                f"speaks version {PROTOCOL_VERSION}")
        token = msg.get("token")
        if token is not None and not isinstance(token, str):
            raise ProtocolError("join message: 'token' must be a string")
        user = _integer(msg, "user")
        return Join(user, token, _number(msg, "x_m"), _number(msg, "y_m"),
                    _number(msg, "heading_rad"), _number(msg, "t_s") if "t_s" in msg else 0.0)
    seq = _integer(msg, "seq")
    return PoseMessage(seq, _number(msg, "t_s"), _number(msg, "x_m"), _number(msg, "y_m"),
                       _number(msg, "heading_rad"))


def pose_fields(x_m: float, y_m: float, heading_rad: float) -> dict[str, float]:
    """A pose as the protocol writes it."""
    return {"x_m": float(x_m), "y_m": float(y_m), "heading_rad": float(heading_rad)}


def dumps(msg: dict[str, Any]) -> str:
    """A server message as compact JSON (floats in full: the client may check its own maths)."""
    return json.dumps(msg, separators=(",", ":"), allow_nan=False)
