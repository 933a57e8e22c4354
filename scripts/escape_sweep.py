"""The any-room rules against the simple ones: do walker's default rules cost resets?

walker's default rules (``simulation: contact: body, facing_normal: corner, reset_escape: true``,
docs/model.md#escape) exist so that every room works. This sweep compares them, room by room,
with the same rules without the reset escape (``contact: centre, facing_normal: corner,
reset_escape: false``): OpenRDW's rooms (``worlds/rooms/*.yaml``) × S2C, S2O, APF and Messinger APF
× the 2:1 turn, R2FD, R2C and the freeze-turn, on the same paths. The requirement: wherever the
simple rules finish every path ok, the defaults' median resets are at most 1.05 × theirs + 1.

    python scripts/escape_sweep.py --paths 20 --workers 2 [--model straight] [--out table.md]

Prints a Markdown table (median resets, defaults / simple, and the ratio) and the cells that
fail the requirement; exit status 1 if any does.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from contextlib import ExitStack
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import walker  # noqa: E402
from walker.defaults import PATH_MODEL_PARAMS  # noqa: E402

CONTROLLERS = ("s2c", "s2o", "apf", "messinger_apf")
RESETS = ("two_one", "r2fd", "r2c", "freeze")
SIMPLE = {"contact": "centre", "facing_normal": "corner", "reset_escape": False}


def _world(room: Path, model: str | None, simple: bool):
    from types import MappingProxyType

    w = walker.load_world(room)
    if model:
        params = {n: p.default for n, p in PATH_MODEL_PARAMS[model].items()}
        w = dataclasses.replace(w, path=dataclasses.replace(
            w.path, model=model, params=MappingProxyType(params)))
    if simple:
        w = dataclasses.replace(w, rules=dataclasses.replace(w.rules, **SIMPLE))
    return w


def _cell(task):
    room, model, controller, reset, simple, paths, seed, params = task
    w = _world(Path(room), model, simple)
    t0 = time.perf_counter()
    rs = walker.simulate(w, controller, paths=paths, seed=seed, reset=reset,
                         params=params.get(controller))
    return task, [(r.resets, r.status, r.escaped_resets) for r in rs], time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--paths", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--model", default=None, help="path model of every room (default: its own)")
    ap.add_argument("--rooms", default="worlds/rooms", help="folder or world file")
    ap.add_argument("--controllers", default=",".join(CONTROLLERS))
    ap.add_argument("--resets", default=",".join(RESETS))
    ap.add_argument("--param", action="append", default=[],
                    help="CONTROLLER.NAME=VALUE, e.g. s2c.mode=rdwt")
    ap.add_argument("--out", default=None, help="also write the table to this file")
    args = ap.parse_args(argv)
    from walker.params import parse_scalar

    params: dict[str, dict] = {}
    for text in args.param:
        key, _, value = text.partition("=")
        owner, _, name = key.partition(".")
        params.setdefault(owner, {})[name] = parse_scalar(value)
    src = Path(args.rooms)
    rooms = sorted(src.glob("*.yaml")) if src.is_dir() else [src]
    ctrls, resets = args.controllers.split(","), args.resets.split(",")
    tasks = [(str(r), args.model, c, z, s, args.paths, args.seed, params)
             for r in rooms for c in ctrls for z in resets for s in (False, True)]
    got = {}
    t0 = time.perf_counter()
    with ExitStack() as stack:
        if args.workers == 1:
            cells = map(_cell, tasks)
        else:
            ex = stack.enter_context(ProcessPoolExecutor(args.workers))
            cells = ex.map(_cell, tasks, chunksize=1)
        for task, rows, _ in cells:
            got[task[0], task[2], task[3], task[4]] = rows
    lines = ["| room | controller | reset | median resets, defaults / no escape | ratio | "
             "escaped | |", "|---|---|---|---|---|---|---|"]
    failed = []
    for r in rooms:
        for c in ctrls:
            for z in resets:
                d, s = got[str(r), c, z, False], got[str(r), c, z, True]
                d_ok = all(st == "ok" for _, st, _ in d)
                s_ok = all(st == "ok" for _, st, _ in s)
                md = statistics.median(x for x, _, _ in d)
                ms = statistics.median(x for x, _, _ in s)
                esc = sum(e for _, _, e in d) / max(1, sum(x for x, _, _ in d))
                verdict = ""
                if s_ok:
                    if not d_ok or md > 1.05 * ms + 1:
                        verdict = "**fails**"
                        failed.append((r.stem, c, z, md, ms))
                else:
                    verdict = "(simple rules stuck)"
                ratio = md / ms if ms else float("nan")
                lines.append(f"| {r.stem} | {c} | {z} | {md:g} / {ms:g}"
                             f"{'' if d_ok else ' (defaults stuck)'} | {ratio:.2f} | "
                             f"{100 * esc:.1f} % | {verdict} |")
    text = "\n".join(lines)
    print(text)
    n_ok = sum(1 for r in rooms for c in ctrls for z in resets
               if all(st == "ok" for _, st, _ in got[str(r), c, z, True]))
    print(f"\n{len(failed)} of {n_ok} cells where the simple rules finish fail "
          f"(median > 1.05 × + 1); {time.perf_counter() - t0:.0f} s")
    for f in failed:
        print("  fails:", *f)
    if args.out:
        Path(args.out).write_text(text + "\n")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
