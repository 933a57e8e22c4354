"""``walker bench --rows live``: a live room's speed under load (docs/live.md#speed).

The server (:class:`walker.live.server.LiveServer`) runs in this process, alone on its event loop
thread; the users are asyncio clients in a child process, each sending its tracked pose at the
room's rate (90 Hz) and waiting for the answer, as a headset does. Measured: the room's decision
time per frame (:attr:`walker.live.room.LiveRoom.step_s`: safety rules, the frame loop, the
answers), the loopback round trip per pose at the client, the answers later than one frame
period, and the server's resident memory at the start and the end.
"""

from __future__ import annotations

import asyncio
import math
import multiprocessing
import os
import time
from typing import NamedTuple

import numpy as np

from walker.world import World

__all__ = ["LiveTiming", "bench_live", "rss_mb"]


def rss_mb() -> float:
    """Current resident set size of this process (Linux /proc; else the peak from getrusage)."""
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError):
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


class LiveTiming(NamedTuple):
    users: int
    frames: int
    decision_p50_ms: float
    decision_p99_ms: float
    rtt_p50_ms: float
    rtt_p99_ms: float
    late: int
    """Answers that came back more than one frame period after their pose was sent."""
    answers: int
    rss_start_mb: float
    rss_end_mb: float


def _starts(world: World, users: int, seed: int) -> list[tuple[float, float]]:
    """Circle centres for the users: free points 0.6 m clear of walls and of each other."""
    from walker.paths.base import sample_point, trial_streams

    rng = trial_streams(seed, 0).physical
    out: list[tuple[float, float]] = []
    while len(out) < users:
        p = sample_point(world.physical, rng, clearance_m=0.9)
        if all(math.hypot(p[0] - q[0], p[1] - q[1]) > 1.5 for q in out) or len(out) > 50:
            out.append((float(p[0]), float(p[1])))
    return out


def _clients(url: str, centres, rate_hz: float, seconds: float, queue) -> None:
    """The child process: every user walks a 0.3 m circle at 1 m/s, one pose per frame."""
    from walker.live.client import connect_async

    period = 1.0 / rate_hz

    async def one(u: int, cx: float, cy: float, t0: float) -> list[float]:
        s = await connect_async(url, user=u, pose=(cx + 0.3, cy, math.pi / 2))
        rtts = []
        async with s:
            k = 0
            while True:
                k += 1
                due = t0 + k * period
                if due - t0 > seconds:
                    break
                await asyncio.sleep(max(due - time.perf_counter(), 0.0))
                a = k * period / 0.3  # 1 m/s around a 0.3 m circle
                sent = time.perf_counter()
                await s.step(cx + 0.3 * math.cos(a), cy + 0.3 * math.sin(a), a + math.pi / 2,
                             sent)
                rtts.append(time.perf_counter() - sent)
            await s.leave()
        return rtts

    async def main() -> list[list[float]]:
        t0 = time.perf_counter() + 0.5
        return await asyncio.gather(*(one(u, cx, cy, t0) for u, (cx, cy) in enumerate(centres)))

    queue.put(asyncio.run(main()))


def bench_live(world: World, controller: str, users: int, *, seconds: float = 10.0,
               seed: int = 0) -> LiveTiming:
    """``users`` clients streaming poses at the live rate for ``seconds`` to a room of
    ``controller`` in ``world``'s physical room."""
    from walker.live.room import LiveRoom
    from walker.live.server import ServerThread

    room = LiveRoom(world, controller, users=users, seed=seed)
    served = ServerThread(room)
    # compile and warm the loop before the clock starts: one short walk
    warm = _warm(served.url, _starts(world, 1, seed)[0])
    room.step_s.clear()
    rss0 = rss_mb()
    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    child = ctx.Process(target=_clients, args=(served.url,
                                               _starts(world, users, seed),
                                               room.settings.rate_hz, seconds, queue))
    child.start()
    rtts = np.concatenate([np.asarray(r) for r in queue.get(timeout=seconds + 300)])
    child.join(60)
    rss1 = rss_mb()
    steps = np.asarray(room.step_s)
    served.close()
    del warm
    ms = 1e3
    return LiveTiming(users, len(steps), float(np.percentile(steps, 50) * ms),
                      float(np.percentile(steps, 99) * ms), float(np.percentile(rtts, 50) * ms),
                      float(np.percentile(rtts, 99) * ms),
                      int((rtts > room.settings.period_s).sum()), len(rtts), rss0, rss1)


def _warm(url: str, centre: tuple[float, float]) -> int:
    from walker.live.client import connect

    with connect(url, user=0, pose=(centre[0], centre[1], 0.0)) as s:
        for k in range(1, 120):
            s.step(centre[0] + 0.001 * k, centre[1], 0.0, k / 90)
        s.leave()
    return 119
