"""Write OpenRDW's built-in tracking spaces as walker environment files and runnable rooms.

    python scripts/openrdw_rooms.py            # rewrites worlds/environments/openrdw-*.yaml and
                                               # worlds/rooms/openrdw-*.yaml
    python scripts/openrdw_rooms.py --square 12 --out DIR
                                               # OpenRDW's square of any side:
                                               # DIR/environments/openrdw-square-12.yaml (with
                                               # openrdw-open.yaml) and DIR/rooms/ (its room)

A study sweeps the square's size without files: ``sweep: {room_size_m: [5, 10, 30]}`` scales
``worlds/rooms/openrdw-square-5.yaml`` (docs/model.md#openrdw-rooms).

The geometry follows OpenRDW's ``Others/TrackingSpaceGenerator.cs`` (github.com/yaoling1997/OpenRDW,
OpenRDW/Assets/OpenRDW/Scripts/, commit 2291fcb): every shape has an area of 400 m² (its
``TARGET_AREA``), obstacle layouts 0 (none), 1 and 2; the square has no obstacles and the side
``squareWidth`` (5 m in the repository's scene). OpenRDW computes in single precision; these files
use double precision, rounded to the micrometre. OpenRDW's fixed initial configurations are not
copied: walker draws start poses (docs/model.md#start-poses). The virtual side of every room is
``openrdw-open.yaml``, an empty 1 km square standing for OpenRDW's virtual space, which has no walls
(docs/model.md#openrdw-rooms).
"""

from __future__ import annotations

import math
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENVS = ROOT / "worlds" / "environments"
ROOMS = ROOT / "worlds" / "rooms"
AREA = 400.0  # OpenRDW TARGET_AREA
SQUARE_WIDTH = 5.0  # OpenRDW squareWidth in the repository's scene
OPEN_HALF_WIDTH = 500.0  # the open virtual space: [-500, 500]^2 m
SOURCE = "OpenRDW Others/TrackingSpaceGenerator.cs (github.com/yaoling1997/OpenRDW)"


def _square(cx: float, cy: float, half: float) -> list[tuple[float, float]]:
    """OpenRDW's square obstacles: top right, top left, bottom left, bottom right."""
    return [(cx + half, cy + half), (cx - half, cy + half), (cx - half, cy - half),
            (cx + half, cy - half)]


def _rot(p: tuple[float, float], deg_ccw: float) -> tuple[float, float]:
    a = math.radians(deg_ccw)
    return (p[0] * math.cos(a) - p[1] * math.sin(a), p[0] * math.sin(a) + p[1] * math.cos(a))


def rectangle(kind: int):
    w = h = math.sqrt(AREA)
    boundary = [(w / 2, h / 2), (-w / 2, h / 2), (-w / 2, -h / 2), (w / 2, -h / 2)]
    obstacles = {0: [], 1: [_square(0, 0, 3)],
                 2: [_square(4, 4, 1), _square(-4, 4, 1), _square(-4, -4, 1), _square(4, -4, 1)]}
    return boundary, obstacles[kind], "a 20 × 20 m square"


def square(width: float):
    """OpenRDW's square: the rectangle of side ``width``, never with obstacles."""
    return _square(0, 0, width / 2)


def triangle(kind: int):
    r = math.sqrt(4 * AREA / (3 * math.sqrt(3)))
    boundary = [_rot((0.0, r), 120 * i) for i in range(3)]  # counter-clockwise from (0, r)
    obstacles = []
    if kind == 1:
        obstacles = [[(3, math.sqrt(3)), (-3, math.sqrt(3)), (0, -2 * math.sqrt(3))]]
    elif kind == 2:  # ten 0.5 m squares on a triangular lattice
        seg = r * math.sqrt(3) / 6
        h = seg * math.sqrt(3)
        for i in range(4):
            cx = -i * seg / 2
            for _ in range(i + 1):
                obstacles.append(_square(cx, h, 0.25))
                cx += seg
            h -= seg * math.sqrt(3) / 2
    return boundary, obstacles, f"an equilateral triangle of side {r * math.sqrt(3):.2f} m"


def trapezoid(kind: int):
    w2 = math.sqrt(AREA / 3)
    w1 = h = 2 * w2
    top = (w1 + w2) / 4
    boundary = [(-h / 2, top), (-h / 2, top - w1), (h / 2, top - w2), (h / 2, top)]
    obstacles = []
    if kind == 1:  # a 10 × 3 m block against the left wall
        obstacles = [[(-h / 2, 1), (-h / 2, -2), (-h / 2 + 10, -2), (-h / 2 + 10, 1)]]
    elif kind == 2:
        obstacles = [_square(0, -2, 1), _square(-h / 4, (w1 + w2) / 8, 2),
                     _square(h / 4, (w1 + w2) / 8, 2)]
    return boundary, obstacles, (f"a trapezoid {h:.2f} m wide with parallel sides of {w1:.2f} "
                                 f"and {w2:.2f} m")


def cross(kind: int):
    w = math.sqrt(AREA / 9)
    h = 2 * w
    arm = [(w / 2, w / 2), (w / 2, h + w / 2), (-w / 2, h + w / 2)]
    boundary = [_rot(p, 90 * i) for i in range(4) for p in arm]
    obstacles = []
    if kind == 1:  # a 0.5 m bar along the y axis
        y = w / 2 + h - 4
        obstacles = [[(-0.25, y), (-0.25, -y), (0.25, -y), (0.25, y)]]
    elif kind == 2:  # eight 1.5 m squares at the mouths of the arms
        for i in range(4):
            for p in ((w / 2 - 0.75, w / 2 + 0.75), (-w / 2 + 0.75, w / 2 + 0.75)):
                c = _rot(p, -90 * i)
                obstacles.append(_square(c[0], c[1], 0.75))
    return boundary, obstacles, (f"a cross: a {w:.2f} m centre square with four arms "
                                 f"{h:.2f} m long")


def l_shape(kind: int):
    w1 = w2 = math.sqrt(AREA / 3)
    boundary = [(w1 / 2, w1 / 2), (w1 / 2, w1 / 2 + w2), (-w1 / 2, w1 / 2 + w2),
                (-w1 / 2, -w1 / 2), (w1 / 2 + w2, -w1 / 2), (w1 / 2 + w2, w1 / 2)]
    obstacles = []
    if kind == 1:
        obstacles = [_square(0, 0, 2)]
    elif kind == 2:  # two 2 m wide bars inside the arms
        far = w1 / 2 + w2 - 3
        obstacles = [[(1, w1 / 2 + 1), (1, far), (-1, far), (-1, w1 / 2 + 1)],
                     [(w1 / 2 + 1, 1), (w1 / 2 + 1, -1), (far, -1), (far, 1)]]
    return boundary, obstacles, f"an L of three {w1:.2f} m squares"


def t_shape(kind: int):
    w1 = math.sqrt(AREA / (1 + 2 * 0.75 + 1.5))
    w2, w3 = 0.75 * w1, 1.5 * w1
    boundary = [(w1 / 2 + w2, w1 / 2), (-w1 / 2 - w2, w1 / 2), (-w1 / 2 - w2, -w1 / 2),
                (-w1 / 2, -w1 / 2), (-w1 / 2, -w1 / 2 - w3), (w1 / 2, -w1 / 2 - w3),
                (w1 / 2, -w1 / 2), (w1 / 2 + w2, -w1 / 2)]
    obstacles = []
    if kind == 1:
        obstacles = [_square(0, 0, 2)]
    elif kind == 2:
        obstacles = [_square(0, -w1 / 2 - w3 + 4, 1), _square(-w1 / 2 - w2 + 4, 0, 1),
                     _square(w1 / 2 + w2 - 4, 0, 1)]
    return boundary, obstacles, (f"a T: a {w1 + 2 * w2:g} × {w1:g} m bar and a {w1:g} × {w3:g} m "
                                 "stem")


SHAPES = {"rectangle": (rectangle, "GenerateRectangleTrackingSpace"),
          "triangle": (triangle, "GenerateTriangleTrackingSpace"),
          "trapezoid": (trapezoid, "GenerateTrapezoidTrackingSpace"),
          "cross": (cross, "GenerateCrossTrackingSpace"),
          "L": (l_shape, "GenerateL_ShapeTrackingSpace"),
          "T": (t_shape, "GenerateT_ShapeTrackingSpace")}


def _num(v: float) -> str:
    v = round(v, 6) + 0.0  # no -0
    return f"{v:.6f}".rstrip("0").rstrip(".") if v != int(v) else str(int(v))


def _ring(ring) -> str:
    return "[" + ", ".join(f"[{_num(x)}, {_num(y)}]" for x, y in ring) + "]"


def environment_text(name: str, description: str, header: list[str], boundary, obstacles) -> str:
    lines = [f"# {h}" for h in header]
    lines += ["schema: 1", f"name: {name}", f"description: \"{description}\"", "environment:",
              f"  boundary: {_ring(boundary)}"]
    if obstacles:
        lines.append("  obstacles:")
        lines += [f"    - {_ring(o)}" for o in obstacles]
    return "\n".join(lines) + "\n"


def room_text(name: str, description: str, header: list[str]) -> str:
    lines = [f"# {h}" for h in header]
    lines += ["schema: 1", f"name: {name}", f"description: \"{description}\"",
              f"physical: {{include: ../environments/{name}.yaml}}",
              "virtual: {include: ../environments/openrdw-open.yaml}",
              "path: {model: random_turn}   # or turn_90, straight, sawtooth, circle, figure_eight, "
              "replay", ""]
    return "\n".join(lines)


def _square_entry(w: float):
    desc = f"OpenRDW's square tracking space, {w:g} × {w:g} m, no obstacles"
    head = [f"{desc}.", f"Source: {SOURCE}, GenerateRectangleTrackingSpace(0, ..., squareWidth, "
            "squareWidth) for TrackingSpaceChoice.Square;",
            f"squareWidth = {w:g} m" + (" as in OpenRDW/Assets/OpenRDW/Scenes/OpenRDW Scene.unity;"
                                         if w == SQUARE_WIDTH else ";"),
            "written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms)."]
    return f"openrdw-square-{w:g}", desc, head, square(w), []


def _write(envs: Path, rooms: Path, entry) -> None:
    name, desc, head, boundary, obstacles = entry
    (envs / f"{name}.yaml").write_text(environment_text(name, desc, head, boundary, obstacles))
    (rooms / f"{name}.yaml").write_text(room_text(name, desc + " / OpenRDW's open virtual space",
                                                  [head[0], f"Physical: the environment file "
                                                   f"{name}.yaml; virtual: openrdw-open.yaml "
                                                   "(docs/model.md#openrdw-rooms)."]))


def _open_space(envs: Path) -> None:
    o = OPEN_HALF_WIDTH
    desc = (f"An open virtual space: an empty {2 * o:g} × {2 * o:g} m square (OpenRDW's virtual "
            "space has no walls)")
    head = [f"{desc}.", "Every OpenRDW path (400 m by default) fits from most start poses; walker "
            "redraws the", "virtual start pose until the whole path fits (docs/model.md#openrdw-paths)."]
    (envs / "openrdw-open.yaml").write_text(environment_text(
        "openrdw-open", desc, head, [(-o, -o), (o, -o), (o, o), (-o, o)], []))


def square_room(width: float, out: Path) -> None:
    """OpenRDW's square of side ``width`` as ``out/environments/openrdw-square-W.yaml`` (with
    ``openrdw-open.yaml``) and ``out/rooms/openrdw-square-W.yaml`` (its room)."""
    if not (math.isfinite(width) and width > 0):
        raise SystemExit(f"openrdw_rooms.py: --square: expected a side > 0 m, got {width:g}")
    envs, rooms = out / "environments", out / "rooms"
    envs.mkdir(parents=True, exist_ok=True)
    rooms.mkdir(parents=True, exist_ok=True)
    entry = _square_entry(width)
    _write(envs, rooms, entry)
    _open_space(envs)
    print(f"wrote {envs / (entry[0] + '.yaml')} and {rooms / (entry[0] + '.yaml')}")


def main(argv: list[str] | None = None) -> None:
    import argparse

    ap = argparse.ArgumentParser(description="OpenRDW's tracking spaces as walker files")
    ap.add_argument("--square", type=float, metavar="W", help="only a square of side W m")
    ap.add_argument("--out", type=Path, default=None, help="folder for --square (default: "
                    "the repository's worlds/)")
    args = ap.parse_args(argv)
    if args.square is not None:
        square_room(args.square, args.out or ROOT / "worlds")
        return
    ENVS.mkdir(parents=True, exist_ok=True)
    ROOMS.mkdir(parents=True, exist_ok=True)
    written = []
    for shape, (fn, method) in SHAPES.items():
        for kind in (0, 1, 2):
            boundary, obstacles, what = fn(kind)
            name = f"openrdw-{shape}-{kind}"
            desc = (f"OpenRDW's {shape} tracking space ({what}, 400 m²) with obstacle type {kind} "
                    f"({len(obstacles)} obstacle{'' if len(obstacles) == 1 else 's'})")
            head = [f"{desc}.", f"Source: {SOURCE}, {method}(obstacleType = {kind});",
                    "written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms)."]
            written.append((name, desc, head, boundary, obstacles))
    written.append(_square_entry(SQUARE_WIDTH))
    for entry in written:
        _write(ENVS, ROOMS, entry)
    _open_space(ENVS)
    print(f"wrote {len(written) + 1} environment files and {len(written)} rooms")


if __name__ == "__main__":
    main()
