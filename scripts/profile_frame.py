"""Per-frame cost breakdown of the simulation loop: where the microseconds go.

Wraps each stage of ``BatchSimulation.advance`` with a timer and runs full trials of Experiment 1
in one process: the compiled frames (``walker.simulation.loop.run_frames``: frame kernels and,
many frames per call, the controller's compiled decision), the two pymunk spaces, contact
decoding, the reset policy and reset start; with ``--per-frame`` (``SimOptions(fused=False)``)
one frame per call, the controller's Python ``decide`` and pymunk asked every contact. Prints µs
per batch frame and per trial frame for each stage, and the share of the loop. Timers add ~0.3 µs
per call, so the "other" row (Python glue) is slightly inflated.

    python scripts/profile_frame.py --controller vispoly --paths 16 --slots 16
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from pathlib import Path

from walker.controllers import make_controller
from walker.files.worldfile import load_world
from walker.resets import make_reset_policy
from walker.simulation import frame as K
from walker.simulation import loop as L
from walker.simulation import sim as S
from walker.simulation.physics import BatchSpace

WORLDS = Path(__file__).resolve().parent.parent / "worlds"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="vispoly")
    ap.add_argument("--world", default=str(WORLDS / "exp1.yaml"))
    ap.add_argument("--paths", type=int, default=16)
    ap.add_argument("--slots", type=int, default=16)
    ap.add_argument("--users", type=int, default=1,
                    help="users per trial (several users walk one room: docs/model.md#users)")
    ap.add_argument("--per-frame", action="store_true",
                    help="the frame-by-frame loop (BatchSimulation.step) instead of the fused one")
    args = ap.parse_args()
    options = S.SimOptions(fused=not args.per_frame, users=args.users)

    world = load_world(args.world)
    ctrl = make_controller(args.controller)
    policy = make_reset_policy(ctrl.default_reset)
    totals: dict[str, float] = defaultdict(float)

    def timed(name, fn):
        def wrapper(*a, **kw):
            t0 = time.perf_counter()
            try:
                return fn(*a, **kw)
            finally:
                totals[name] += time.perf_counter() - t0
        return wrapper

    sim = S.BatchSimulation(world, ctrl, policy, seed=0, n_slots=args.slots, options=options)
    list(sim.run(range(2)))  # compile and warm up
    trials = [sim.generate(i) for i in range(args.paths)]
    S.K.start_resets = timed("start_resets", K.start_resets)
    S.L.run_frames = timed("frame loop (compiled)", L.run_frames)
    ctrl.decide = timed(f"controller ({args.controller})", ctrl.decide)
    policy.directions = timed("reset policy", policy.directions)
    BatchSpace.step = timed("pymunk spaces (set, step)", BatchSpace.step)
    BatchSpace.contacts = timed("pymunk contacts (get, decode)", BatchSpace.contacts)
    advance = S.BatchSimulation.advance
    calls = 0
    advances = 0

    def counted(self):
        nonlocal calls, advances
        t0 = time.perf_counter()
        calls += advance(self)
        advances += 1
        totals["step (all)"] += time.perf_counter() - t0

    S.BatchSimulation.advance = counted
    sim = S.BatchSimulation(world, ctrl, policy, seed=0, n_slots=args.slots, options=options)
    t0 = time.perf_counter()
    frames = sum(r.frames for r in sim.run_trials(trials))
    wall = time.perf_counter() - t0
    loop = totals.pop("step (all)")
    loop_kind = "one frame per call" if args.per_frame else f"{advances} advance calls"
    print(f"{args.controller} on {Path(args.world).stem}: {frames} trial frames, {calls} batch "
          f"frames ({args.slots} slots, {loop_kind}), {frames / wall:,.0f} frames/s overall")
    print(f"{'stage':<34} {'µs/batch frame':>15} {'µs/trial frame':>15} {'share':>7}")
    for name, t in sorted(totals.items(), key=lambda kv: -kv[1]):
        print(f"{name:<34} {1e6 * t / calls:15.2f} {1e6 * t / frames:15.3f} {t / loop:7.1%}")
    other = loop - sum(totals.values())
    print(f"{'other (Python glue)':<34} {1e6 * other / calls:15.2f} "
          f"{1e6 * other / frames:15.3f} {other / loop:7.1%}")
    rest = wall - loop
    print(f"{'outside step (trial set-up, results)':<34} {1e6 * rest / calls:15.2f} "
          f"{1e6 * rest / frames:15.3f} {rest / loop:7.1%} of the loop")


if __name__ == "__main__":
    main()
