"""``walker serve``: a live room behind a WebSocket server, and the browser page (docs/live.md).

One asyncio loop (the ``websockets`` package) holds the room (:class:`walker.live.room.LiveRoom`):
connections submit poses, the room steps when every connected user has sent one or a frame period
has passed, and each answer goes back on its own connection. A frame of the loop takes tens of
microseconds (``walker bench --rows live``), so it runs on the event loop itself: nothing else
waits on it long enough to need a thread.

Plain HTTP requests to the same port get the page (``/``) and its script; anything else is 404.
"""

from __future__ import annotations

import asyncio
import hmac
import ipaddress
import json
import threading
from http import HTTPStatus
from importlib import resources

from websockets.asyncio.server import ServerConnection, serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response

from walker.errors import ConfigError
from walker.live.protocol import Join, Leave, PoseMessage, ProtocolError, dumps, parse_message
from walker.live.room import LiveRoom

__all__ = ["LiveServer", "ServerThread", "is_loopback", "WS_MAX_BYTES", "JOIN_TIMEOUT_S"]

WS_MAX_BYTES = 1 << 20
"""The WebSocket layer's own limit: a longer message closes the connection (code 1009); one
between ``max_message_bytes`` and this gets an error message and the room goes on."""
JOIN_TIMEOUT_S = 10.0
"""A connection that has not joined by then is closed."""

_PAGES = {"/": ("index.html", "text/html; charset=utf-8"),
          "/index.html": ("index.html", "text/html; charset=utf-8"),
          "/app.js": ("app.js", "text/javascript; charset=utf-8")}


def is_loopback(host: str) -> bool:
    """Whether ``host`` binds only this machine (a token is required otherwise)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _page(name: str) -> bytes:
    return resources.files("walker.live").joinpath("static", name).read_bytes()


class LiveServer:
    """Serve ``room`` on ``host:port``; ``token`` is required in every join when given."""

    def __init__(self, room: LiveRoom, host: str = "127.0.0.1", port: int = 8765,
                 token: str | None = None) -> None:
        if not is_loopback(host) and not token:
            raise ConfigError(f"walker serve: --host {host} reaches other machines; give --token "
                              "(every client then joins with it)")
        self.room, self.host, self.port, self.token = room, host, port, token
        self._conns: dict[int, ServerConnection] = {}
        self._wake: asyncio.Event | None = None
        self.bound_port: int | None = None

    # --- HTTP -------------------------------------------------------------------------------------
    def _http(self, connection: ServerConnection, request: Request) -> Response | None:
        if request.headers.get("Upgrade", "").lower() == "websocket":
            return None
        path = request.path.split("?", 1)[0]
        if path == "/room.json":
            body = json.dumps(self.room.room()).encode()
            kind = "application/json"
        elif path in _PAGES:
            name, kind = _PAGES[path]
            body = _page(name)
        else:
            return connection.respond(HTTPStatus.NOT_FOUND, f"{path}: not found\n")
        headers = Headers([("Content-Type", kind), ("Content-Length", str(len(body))),
                           ("Cache-Control", "no-store")])
        return Response(200, "OK", headers, body)

    # --- the room's clock -----------------------------------------------------------------------
    async def _ticker(self) -> None:
        """Steps the room when it is due (a frame period after a waiting pose at the latest) and
        lets lingering users leave."""
        room = self.room
        while True:
            deadline = room.next_deadline()
            timeout = room.settings.period_s if deadline is None else max(
                deadline - room.clock(), 0.0)
            try:
                await asyncio.wait_for(self._wake.wait(), timeout)
            except TimeoutError:
                pass
            self._wake.clear()
            room.expire()
            if room.due():
                await self._step()

    async def _step(self) -> None:
        answers = self.room.step()
        for u, msg in answers.items():
            ws = self._conns.get(u)
            if ws is not None:
                try:
                    await ws.send(dumps(msg))
                except ConnectionClosed:
                    pass

    # --- one connection ---------------------------------------------------------------------------
    async def _send(self, ws: ServerConnection, msg: dict) -> None:
        try:
            await ws.send(dumps(msg))
        except ConnectionClosed:
            pass

    def _token_ok(self, msg: Join) -> bool:
        return self.token is None or (msg.token is not None and hmac.compare_digest(
            msg.token.encode(), self.token.encode()))

    async def _handler(self, ws: ServerConnection) -> None:
        room, limit = self.room, self.room.settings.max_message_bytes
        user = None
        try:
            while user is None:
                try:
                    text = await asyncio.wait_for(ws.recv(), JOIN_TIMEOUT_S)
                except TimeoutError:
                    await ws.close(4000, "no join message")
                    return
                try:
                    msg = parse_message(text, max_bytes=limit)
                    if not isinstance(msg, Join):
                        raise ProtocolError(f"the first message is a join, not "
                                            f"{type(msg).__name__.lower().replace('message', '')}")
                    if not self._token_ok(msg):
                        await self._send(ws, {"type": "error",
                                              "reason": "join message: wrong or missing token"})
                        await ws.close(4001, "wrong or missing token")
                        return
                    welcome = room.join(msg)
                except ProtocolError as e:
                    await self._send(ws, {"type": "error", "reason": str(e)})
                    continue
                user = msg.user
                self._conns[user] = ws
                await self._send(ws, welcome)
            async for text in ws:
                try:
                    msg = parse_message(text, max_bytes=limit)
                    if isinstance(msg, Join):
                        raise ProtocolError(f"already joined as user {user}")
                    if isinstance(msg, Leave):
                        result = room.leave(user)
                        await self._send(ws, {"type": "left", "user": user, **(
                            {"frames": result.frames, "resets": result.resets,
                             "virtual_distance_m": result.virtual_distance_m}
                            if result is not None else {})})
                        await ws.close(1000, "left")
                        return
                    assert isinstance(msg, PoseMessage)
                    for reply in room.submit(user, msg):
                        await self._send(ws, reply)
                except ProtocolError as e:
                    await self._send(ws, {"type": "error", "reason": str(e)})
                    continue
                if room.due():
                    await self._step()
                else:
                    self._wake.set()
        except ConnectionClosed:
            pass
        finally:
            if user is not None and self._conns.get(user) is ws:
                del self._conns[user]
                if room.connected(user):
                    room.disconnect(user)
                self._wake.set()

    async def run(self, *, started: asyncio.Event | None = None,
                  stop: asyncio.Event | None = None) -> None:
        """Serve until ``stop`` is set (forever without one); then every trial ends and the
        recording is closed."""
        self._wake = asyncio.Event()
        async with serve(self._handler, self.host, self.port, process_request=self._http,
                         max_size=WS_MAX_BYTES, compression=None) as server:
            self.bound_port = next(iter(server.sockets)).getsockname()[1]
            ticker = asyncio.create_task(self._ticker())
            if started is not None:
                started.set()
            try:
                await (stop.wait() if stop is not None else asyncio.Future())
            finally:
                ticker.cancel()
                self.room.close()


class ServerThread:
    """A :class:`LiveServer` on its own event loop in a thread of this process (the tests, the
    benchmark, the README's screenshot): started at once; :attr:`url` is its WebSocket address
    (a free port with ``port=0``); :meth:`close` ends every trial and waits for it."""

    def __init__(self, room: LiveRoom, host: str = "127.0.0.1", port: int = 0,
                 token: str | None = None, *, timeout_s: float = 120.0) -> None:
        self.server = LiveServer(room, host, port, token)
        self._loop = asyncio.new_event_loop()
        self._stop = asyncio.Event()
        started = threading.Event()

        async def main() -> None:
            up = asyncio.Event()
            task = asyncio.create_task(self.server.run(started=up, stop=self._stop))
            await up.wait()
            started.set()
            await task

        self._thread = threading.Thread(target=lambda: self._loop.run_until_complete(main()),
                                        daemon=True)
        self._thread.start()
        if not started.wait(timeout_s):
            raise RuntimeError(f"the live server did not start within {timeout_s:g} s")
        self.port = self.server.bound_port
        self.url = f"ws://{host}:{self.port}/"

    def close(self, timeout_s: float = 60.0) -> None:
        self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(timeout_s)
