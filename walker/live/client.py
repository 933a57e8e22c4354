"""Python clients of ``walker serve`` (docs/live.md#python): one user each, sync or async.

>>> with walker.live.connect("ws://127.0.0.1:8765", user=0) as session:   # doctest: +SKIP
...     answer = session.step(0.0, 0.0, 0.0, t_s=0.0)
...     answer.virtual.x_m, answer.reset.state, answer.safety.action

The first :meth:`LiveSession.step` joins at its pose (unless ``pose`` was given to
:func:`connect`); every step sends the pose and returns the server's answer to it, with any
other message that arrived meanwhile (errors, replaced poses) in :attr:`Answer.notices`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, NamedTuple

from websockets.asyncio.client import connect as _connect_async
from websockets.sync.client import connect as _connect_sync

from walker.live.protocol import PROTOCOL_VERSION, dumps
from walker.types import Pose

__all__ = ["connect", "connect_async", "LiveSession", "AsyncLiveSession", "Answer",
           "ResetInstruction", "SafetyInstruction", "AppliedGains", "LiveError"]


class LiveError(RuntimeError):
    """The server refused something (its reason), or closed the connection."""


class AppliedGains(NamedTuple):
    rotation: float
    translation: float
    curvature_rad_per_s: float


class ResetInstruction(NamedTuple):
    """``state``: ``none``, ``start`` (turn now), ``turning`` or ``done``;
    ``turn_left_rad`` the physical turn still asked for (+ counter-clockwise), toward
    ``target_heading_rad``."""

    state: str
    turn_left_rad: float
    target_heading_rad: float


class SafetyInstruction(NamedTuple):
    """``action``: ``go``, ``reset`` (follow :class:`ResetInstruction`) or ``stop`` (why in
    ``reasons``)."""

    action: str
    reasons: tuple[str, ...]


def _pose(d: dict) -> Pose:
    return Pose(x_m=d["x_m"], y_m=d["y_m"], heading_rad=d["heading_rad"])


@dataclass(frozen=True, slots=True)
class Answer:
    """The server's answer to one pose (docs/live.md#answers)."""

    seq: int
    frame: int
    status: str
    """``ok``, or ``stale`` (the pose was too old to apply)."""
    physical: Pose
    virtual: Pose
    """The virtual pose to render."""
    gains: AppliedGains
    reset: ResetInstruction
    safety: SafetyInstruction
    warnings: tuple[dict, ...]
    others: tuple[dict, ...]
    notices: tuple[dict, ...]
    """Other messages received while waiting (``error``, ``skipped``)."""

    @classmethod
    def of(cls, msg: dict, notices: list[dict]) -> Answer:
        r, s, g = msg["reset"], msg["safety"], msg["gains"]
        return cls(seq=msg["seq"], frame=msg["frame"], status=msg["status"],
                   physical=_pose(msg["physical"]), virtual=_pose(msg["virtual"]),
                   gains=AppliedGains(g["rotation"], g["translation"], g["curvature_rad_per_s"]),
                   reset=ResetInstruction(r["state"], r["turn_left_rad"], r["target_heading_rad"]),
                   safety=SafetyInstruction(s["action"], tuple(s["reasons"])),
                   warnings=tuple(msg["warnings"]), others=tuple(msg["others"]),
                   notices=tuple(notices))


def _join(user: int, token: str | None, x: float, y: float, h: float, t: float) -> str:
    msg: dict[str, Any] = {"type": "join", "v": PROTOCOL_VERSION, "user": user, "x_m": x,
                           "y_m": y, "heading_rad": h, "t_s": t}
    if token is not None:
        msg["token"] = token
    return dumps(msg)


class _State:
    """What a session keeps between steps (shared by the sync and async sessions)."""

    def __init__(self, user: int, token: str | None) -> None:
        self.user, self.token = user, token
        self.seq = 0
        self.welcome: dict | None = None

    def pose(self, x: float, y: float, h: float, t: float) -> str:
        self.seq += 1
        return dumps({"type": "pose", "seq": self.seq, "t_s": float(t), "x_m": float(x),
                      "y_m": float(y), "heading_rad": float(h)})

    def welcomed(self, msg: dict) -> None:
        if msg.get("type") == "error":
            raise LiveError(msg["reason"])
        if msg.get("type") != "welcome":
            raise LiveError(f"expected a welcome message, got {msg.get('type')!r}")
        self.welcome = msg

    def answer(self, msg: dict, notices: list[dict]) -> Answer | None:
        """The answer if ``msg`` is the one to the last pose; else keep it as a notice."""
        if msg.get("type") in ("frame", "error", "skipped") and msg.get("seq") == self.seq:
            if msg["type"] == "frame":
                return Answer.of(msg, notices)
            raise LiveError(msg["reason"])
        if msg.get("type") == "error" and "seq" not in msg:
            raise LiveError(msg["reason"])
        notices.append(msg)
        return None


class LiveSession:
    """One user's connection (sync); use :func:`connect`."""

    def __init__(self, ws, state: _State) -> None:
        self._ws, self._s = ws, state

    @property
    def welcome(self) -> dict | None:
        """The server's ``welcome``: the room's geometry, the start poses, the rate."""
        return self._s.welcome

    def join(self, x_m: float, y_m: float, heading_rad: float, t_s: float = 0.0) -> dict:
        self._ws.send(_join(self._s.user, self._s.token, x_m, y_m, heading_rad, t_s))
        self._s.welcomed(json.loads(self._ws.recv()))
        return self._s.welcome

    def step(self, x_m: float, y_m: float, heading_rad: float, t_s: float) -> Answer:
        """Send the tracked pose taken at ``t_s``; the server's answer to it."""
        if self._s.welcome is None:
            self.join(x_m, y_m, heading_rad, t_s)
        self._ws.send(self._s.pose(x_m, y_m, heading_rad, t_s))
        notices: list[dict] = []
        while True:
            a = self._s.answer(json.loads(self._ws.recv()), notices)
            if a is not None:
                return a

    def send_raw(self, text: str | bytes) -> dict:
        """Send anything (the tests' hostile input); the next message back."""
        self._ws.send(text)
        return json.loads(self._ws.recv())

    def leave(self) -> dict:
        self._ws.send(dumps({"type": "leave"}))
        while True:
            msg = json.loads(self._ws.recv())
            if msg.get("type") == "left":
                return msg

    def close(self) -> None:
        self._ws.close()

    def __enter__(self) -> LiveSession:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def connect(url: str, token: str | None = None, user: int = 0, *,
            pose: tuple[float, float, float] | None = None) -> LiveSession:
    """A sync session of user ``user`` with the server at ``url`` (joined now at ``pose``, else
    at the first step)."""
    # entered at once: the session, not a with-block, owns the connection (closed by close())
    s = LiveSession(_connect_sync(url, compression=None).__enter__(), _State(user, token))
    if pose is not None:
        s.join(*pose)
    return s


class AsyncLiveSession:
    """One user's connection (asyncio); use :func:`connect_async`."""

    def __init__(self, ws, state: _State) -> None:
        self._ws, self._s = ws, state

    @property
    def welcome(self) -> dict | None:
        return self._s.welcome

    async def join(self, x_m: float, y_m: float, heading_rad: float, t_s: float = 0.0) -> dict:
        await self._ws.send(_join(self._s.user, self._s.token, x_m, y_m, heading_rad, t_s))
        self._s.welcomed(json.loads(await self._ws.recv()))
        return self._s.welcome

    async def step(self, x_m: float, y_m: float, heading_rad: float, t_s: float) -> Answer:
        if self._s.welcome is None:
            await self.join(x_m, y_m, heading_rad, t_s)
        await self._ws.send(self._s.pose(x_m, y_m, heading_rad, t_s))
        notices: list[dict] = []
        while True:
            a = self._s.answer(json.loads(await self._ws.recv()), notices)
            if a is not None:
                return a

    async def leave(self) -> dict:
        await self._ws.send(dumps({"type": "leave"}))
        while True:
            msg = json.loads(await self._ws.recv())
            if msg.get("type") == "left":
                return msg

    async def close(self) -> None:
        await self._ws.close()

    async def __aenter__(self) -> AsyncLiveSession:
        return self

    async def __aexit__(self, *exc) -> None:
        await self.close()


async def connect_async(url: str, token: str | None = None, user: int = 0, *,
                        pose: tuple[float, float, float] | None = None) -> AsyncLiveSession:
    """:func:`connect` for asyncio."""
    s = AsyncLiveSession(await _connect_async(url, compression=None), _State(user, token))
    if pose is not None:
        await s.join(*pose)
    return s
