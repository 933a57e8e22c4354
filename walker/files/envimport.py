"""Environment files from other simulators' text formats, and back (``walker import``).

Two formats (docs/world-format.md#import):

* **pasumi**: the authors' C++ simulator's environment files (``envs/`` in github.com/pasumi/pasumi,
  e.g. ``envs/phys_xml/boundaries/office_small.txt`` and ``envs/phys_xml/obstacles/grand_demo.txt``):
  a boundary file of one ``x,y`` vertex per line, and an optional obstacle file of ``x,y`` lines in
  which a line starting with ``/`` (the files use ``//``) ends an obstacle (the last one needs no
  terminator; an empty file has no obstacles).
* **openrdw**: OpenRDW's tracking-space file (``TrackingSpaceChoice.FilePath``, read by
  ``LoadTrackingSpacePointsFromFile`` in OpenRDW ``Others/TrackingSpaceGenerator.cs``): a first
  block of ``x,y`` lines, the boundary, then blocks separated by blank lines, one obstacle each.

Both become a schema-1 environment file (docs/world-format.md#environment-files) whose vertices
are the input's, written exactly (shortest round-trip decimals), in the input's order. Malformed
input is a :class:`~walker.errors.WorldError` naming the input file, the line and the reason,
where OpenRDW's loader drops lines or blocks silently. The geometry is checked as a world file's
is (simple rings, obstacles inside the boundary and apart).
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from walker.errors import WorldError
from walker.files.reading import read_named
from walker.files.worldcheck import COORDINATE_LIMIT_M, MAX_CSV_BYTES, GeometryReader
from walker.files.yamlfile import tree_from_object

__all__ = [
    "Geometry",
    "read_pasumi",
    "read_openrdw",
    "environment_yaml",
    "pasumi_text",
    "openrdw_text",
]

Ring = list[tuple[float, float]]


@dataclass(frozen=True)
class Geometry:
    """A boundary and its obstacles as read, and where each vertex came from."""

    boundary: Ring
    obstacles: list[Ring]
    sources: dict[str, tuple[str, list[int]]] = field(default_factory=dict)
    """``"boundary"`` / ``"obstacles[k]"`` → (input file, the line of each vertex)."""


def _lines(path: str | os.PathLike) -> list[str]:
    try:
        found = read_named(Path(os.path.abspath(path)), MAX_CSV_BYTES)
    except (OSError, ValueError) as e:  # ValueError: a NUL in the name
        raise WorldError(f"cannot read the file: {getattr(e, 'strerror', None) or e}",
                         path=str(path)) from None
    if found.kind != "file":
        raise WorldError("is not a regular file", path=str(path))
    if found.size > MAX_CSV_BYTES:
        raise WorldError(f"is {found.size} bytes; expected at most {MAX_CSV_BYTES}",
                         path=str(path))
    data = found.data
    try:
        return data.decode("utf-8-sig").splitlines()
    except UnicodeDecodeError as e:
        raise WorldError("not UTF-8 text", path=str(path),
                         line=data.count(b"\n", 0, e.start) + 1) from None


def _vertex(text: str, path: str, line: int, quote: bool) -> tuple[float, float]:
    """The vertex on a line; ``quote``: the line may be shown in the error (only once an earlier
    line of the file was a vertex: nothing is quoted from a file that is not a vertex list)."""
    parts = text.split(",")
    try:
        x, y = (float(v) for v in parts) if len(parts) == 2 else (math.nan, math.nan)
    except ValueError:
        x = y = math.nan
    if not (abs(x) <= COORDINATE_LIMIT_M and abs(y) <= COORDINATE_LIMIT_M):  # NaN fails too
        expected = f"a vertex 'x,y' (two finite numbers within ±{COORDINATE_LIMIT_M:g} m)"
        if not quote:
            raise WorldError(f"not a vertex file: its first line is not {expected}", path=path,
                             line=line)
        shown = text if len(text) <= 60 else text[:57] + "..."
        raise WorldError(f"expected {expected}, got {shown!r}", path=path, line=line)
    return x, y


def _need_ring(ring: Ring, rows: list[int], what: str, path: str, line: int) -> None:
    if len(ring) < 3:
        raise WorldError(f"{what} has {len(ring)} vertices; expected at least 3", path=path,
                         line=rows[0] if rows else line)


def read_pasumi(boundary: str | os.PathLike, obstacles: str | os.PathLike | None = None) -> Geometry:
    """Read the authors' boundary file and (optionally) obstacle file."""
    bpath = str(boundary)
    ring: Ring = []
    rows: list[int] = []
    for n, raw in enumerate(_lines(boundary), 1):
        t = raw.strip()
        if not t:
            continue
        if t.startswith("/"):
            raise WorldError("a boundary file has one polygon: a '/' line (the obstacle files' "
                             "terminator) is not expected here", path=bpath, line=n)
        ring.append(_vertex(t, bpath, n, quote=bool(ring)))
        rows.append(n)
    _need_ring(ring, rows, "the boundary", bpath, 1)
    sources = {"boundary": (bpath, rows)}
    obs: list[Ring] = []
    if obstacles is not None:
        opath = str(obstacles)
        seen = False  # a vertex of this file was read
        cur: Ring = []
        cur_rows: list[int] = []

        def close(n: int) -> None:
            if cur or n == 0:
                _need_ring(cur, cur_rows, f"obstacle {len(obs) + 1}", opath, n)
                sources[f"obstacles[{len(obs)}]"] = (opath, list(cur_rows))
                obs.append(list(cur))
            cur.clear()
            cur_rows.clear()

        for n, raw in enumerate(_lines(obstacles), 1):
            t = raw.strip()
            if not t:
                continue
            if t.startswith("/"):
                if not cur:
                    raise WorldError(f"obstacle {len(obs) + 1} ends before it has a vertex",
                                     path=opath, line=n)
                close(n)
                continue
            cur.append(_vertex(t, opath, n, quote=seen))
            cur_rows.append(n)
            seen = True
        if cur:
            close(cur_rows[-1])
    geo = Geometry(ring, obs, sources=sources)
    _check(geo)
    return geo


def read_openrdw(path: str | os.PathLike) -> Geometry:
    """Read OpenRDW's tracking-space file: the boundary block, then one block per obstacle."""
    src = str(path)
    blocks: list[tuple[Ring, list[int]]] = [([], [])]
    for n, raw in enumerate(_lines(path), 1):
        t = raw.strip()
        if not t:
            if blocks[-1][0]:
                blocks.append(([], []))
            continue
        blocks[-1][0].append(_vertex(t, src, n, quote=bool(blocks[0][0])))
        blocks[-1][1].append(n)
    if not blocks[-1][0]:
        blocks.pop()
    if not blocks:
        raise WorldError("has no 'x,y' lines; expected the boundary's vertices, then one "
                         "blank-line-separated block per obstacle", path=src)
    (ring, rows), rest = blocks[0], blocks[1:]
    _need_ring(ring, rows, "the boundary (the first block)", src, 1)
    sources = {"boundary": (src, rows)}
    obs = []
    for k, (o, orows) in enumerate(rest):
        _need_ring(o, orows, f"obstacle {k + 1} (a block of lines {orows[0]}–{orows[-1]})", src,
                   orows[0])
        sources[f"obstacles[{k}]"] = (src, orows)
        obs.append(o)
    geo = Geometry(ring, obs, sources=sources)
    _check(geo)
    return geo


def _check(geo: Geometry) -> None:
    """The world file's geometry rules, each failure named by the input file and line."""
    import shapely
    from shapely.geometry import Polygon

    r = GeometryReader(None, None)
    tree = tree_from_object({"boundary": geo.boundary, "obstacles": geo.obstacles})

    def where(key: str, reason: str) -> WorldError:
        # keys look like "boundary", "boundary[3]", "obstacles[1]", "obstacles[1][2]"
        m = re.match(r"^(boundary|obstacles\[(\d+)\])(?:\[(\d+)\])?", key)
        head = m[1] if m else "boundary"
        path, rows = geo.sources.get(head, geo.sources["boundary"])
        idx = int(m[3]) if m and m[3] is not None else 0
        line = rows[idx] if idx < len(rows) else rows[0]
        what = "the boundary" if head == "boundary" else f"obstacle {int(m[2]) + 1}"
        return WorldError(f"{what}: {reason}", path=path, line=line)

    try:
        b = r.ring(tree.keys["boundary"][1], "boundary")
        onodes = tree.keys["obstacles"][1].items
        rings = [r.ring(n, f"obstacles[{k}]") for k, n in enumerate(onodes)]
        polys = [Polygon(x) for x in rings]
        r.check_obstacles("boundary", Polygon(b), polys, [f"obstacle {k + 1}" for k in
                                                          range(len(polys))],
                          [(n, f"obstacles[{k}]") for k, n in enumerate(onodes)])
    except WorldError as e:
        raise where(e.key or "boundary", e.reason) from None
    except shapely.errors.ShapelyError as e:  # pragma: no cover - GEOS robustness
        raise WorldError(f"geometry error: {e}", path=geo.sources["boundary"][0]) from None


def _num(v: float) -> str:
    r = repr(float(v) + 0.0)  # shortest text that reads back to the same double; no "-0.0"
    return r[:-2] if r.endswith(".0") else r


def _ring(ring: Sequence[Sequence[float]]) -> str:
    return "[" + ", ".join(f"[{_num(x)}, {_num(y)}]" for x, y in ring) + "]"


def environment_yaml(geo: Geometry, *, name: str, description: str) -> str:
    """The text of a schema-1 environment file holding ``geo`` (vertices exactly as read)."""
    comment = "".join(c if c.isprintable() else "?" for c in description)  # one line
    lines = [f"# {comment}", "schema: 1", f"name: {_quote(name)}",
             f"description: {_quote(description)}",
             "environment:", f"  boundary: {_ring(geo.boundary)}"]
    if geo.obstacles:
        lines.append("  obstacles:")
        lines += [f"    - {_ring(o)}" for o in geo.obstacles]
    return "\n".join(lines) + "\n"


def _quote(s: str) -> str:
    """``s`` as a YAML double-quoted scalar that reads back exactly: quotes and backslashes
    escaped, and every character that is not printable (controls, line and paragraph
    separators, a byte-order mark; a name or a file name may hold any) as ``\\uXXXX`` or
    ``\\UXXXXXXXX``."""
    out = []
    for c in s:
        if c in '"\\':
            out.append("\\" + c)
        elif c.isprintable() and c not in "\u2028\u2029\u0085\ufeff":
            out.append(c)
        else:
            out.append(f"\\u{ord(c):04x}" if ord(c) < 0x10000 else f"\\U{ord(c):08x}")
    return '"' + "".join(out) + '"'


def _xy_lines(ring) -> list[str]:
    return [f"{_num(x)},{_num(y)}" for x, y in np.asarray(ring, dtype=np.float64)]


def pasumi_text(boundary, obstacles=()) -> tuple[str, str]:
    """An environment in the authors' format: (boundary file text, obstacle file text)."""
    obs = "\n//\n".join("\n".join(_xy_lines(o)) for o in obstacles)
    return "\n".join(_xy_lines(boundary)) + "\n", obs + ("\n" if obs else "")


def openrdw_text(boundary, obstacles=()) -> str:
    """An environment in OpenRDW's tracking-space file format."""
    return "\n\n".join("\n".join(_xy_lines(r)) for r in (boundary, *obstacles)) + "\n"
