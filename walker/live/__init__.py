"""Live redirection for people in headsets (docs/live.md): ``walker serve``, its clients, recorded
sessions and their replay.

* :class:`~walker.live.room.LiveRoom`: the room (the tracked-pose driver's session, the safety
  rules), without a network;
* :class:`~walker.live.server.LiveServer`: the room behind a WebSocket server, with the browser page;
* :func:`connect` / :func:`connect_async`: a Python client (one user);
* :class:`~walker.live.record.Recorder` and :func:`~walker.live.record.replay`.
"""

from walker.live.client import (
    Answer,
    AsyncLiveSession,
    LiveError,
    LiveSession,
    connect,
    connect_async,
)
from walker.live.protocol import PROTOCOL_VERSION
from walker.live.record import Recorder, ReplayReport, replay
from walker.live.room import LiveRoom
from walker.live.server import LiveServer

__all__ = ["connect", "connect_async", "LiveSession", "AsyncLiveSession", "Answer", "LiveError",
           "LiveRoom", "LiveServer", "Recorder", "replay", "ReplayReport", "PROTOCOL_VERSION"]
