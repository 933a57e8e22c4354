"""The geometry of world files: vertices, rings, ``x,y`` CSV files and the checks on them.

:class:`GeometryReader` adds to the generic :class:`~walker.files.yamlfile.Reader` the accessors for
points and polygon rings and the geometric checks of a world (obstacles inside the boundary and
apart, room for the user, clearance of trajectories and waypoints); :mod:`walker.files.worldfile`
builds the schema on it. Failures are :class:`~walker.errors.WorldError` naming file, line and
key, like every other world-file error.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon

from walker.defaults import MAX_SAMPLING_TRIES
from walker.errors import WorldError
from walker.files.reading import read_named
from walker.files.yamlfile import Node, Reader, describe, show
from walker.params import Param
from walker.types import PathSpec, UserSpec, frozen_array

__all__ = [
    "GeometryReader",
    "read_xy_csv",
    "read_xyt_csv",
    "sample_polyline",
    "COORDINATE_LIMIT_M",
    "MAX_CSV_BYTES",
    "MAX_TRAJECTORY_FRAMES",
]

MAX_CSV_BYTES = 64 * 1024 * 1024
"""Trajectory and path CSV files larger than this are refused before reading."""
MAX_TRAJECTORY_FRAMES = 1_000_000
"""Longest per-frame trajectory (CSV rows, or frames sampled from waypoints) of one obstacle."""
COORDINATE_LIMIT_M = 1e6
_SAME_POINT_M = 1e-9  # consecutive vertices closer than this are "repeated"
_AREA_EPS_M2 = 1e-9  # overlaps and overhangs smaller than this are rounding, not geometry
_CLEARANCE_TOL_M = 1e-6
_MIN_FIT_DRAWS = 20  # the user must fit in >= 20 / MAX_SAMPLING_TRIES of the bounding box
_COORDINATE = Param(name="coordinate", default=0.0, kind=float, low=-COORDINATE_LIMIT_M,
                    high=COORDINATE_LIMIT_M, unit="m", doc="a vertex coordinate",
                    cite="walker: docs/world-format.md#environments-physical-virtual")
_REASON_AT = re.compile(r"^(.*)\[(\S+) (\S+)\]$")
_LINE_CONTENT = re.compile("[^\n\r\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029]+")
"""A run of characters between line breaks, the breaks being those of :meth:`str.splitlines`."""
TIME_LIMIT_S = 1e9
"""Largest magnitude of a recorded walk's time (about 32 years): larger times overflow the
frame arithmetic long before any walk is that long."""


def _is_xy(row: str) -> bool:
    """Is a CSV row two finite numbers within the coordinate limit?"""
    parts = row.split(",")
    try:
        return len(parts) == 2 and all(abs(float(v)) <= COORDINATE_LIMIT_M for v in parts)
    except ValueError:
        return False


def _bad_row(row: int, text: str, good_before: int, expected: str) -> ValueError:
    """The error for CSV row ``row``: the row is quoted only after ``good_before`` > 0 good rows,
    from a file that is the expected CSV up to it. Nothing of any other file (a password file
    named by mistake) is shown."""
    if good_before:
        return ValueError(f"row {row}: expected {expected}, got {text[:80]!r}")
    return ValueError(f"row {row}: expected {expected}; the first data row is not, so the file "
                      "is not such a CSV (the row is not shown)")


def _csv_lines(p: Path) -> list[tuple[int, str]]:
    """The non-blank, non-``#`` lines of a CSV file (at most MAX_CSV_BYTES, UTF-8) with their
    1-based line numbers; ``ValueError(reason)`` if the file is unreadable or malformed."""
    try:
        found = read_named(p, MAX_CSV_BYTES)
    except (OSError, ValueError) as e:  # ValueError: an embedded NUL in the name
        raise ValueError(f"({p}) cannot be read: {getattr(e, 'strerror', None) or e}") from None
    if found.kind != "file":
        raise ValueError(f"({p}) is not a regular file")
    if found.size > MAX_CSV_BYTES:
        raise ValueError(f"is {found.size} bytes; expected at most {MAX_CSV_BYTES}")
    data = found.data
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        row = data.count(b"\n", 0, e.start) + 1
        raise ValueError(f"row {row}: not UTF-8 text") from None
    # the runs between line breaks (str.splitlines' breaks), found in C: blank lines, however
    # many, cost no Python objects; the rows kept stop one past what any reader accepts
    lines: list[tuple[int, str]] = []
    row, end = 1, 0
    for m in _LINE_CONTENT.finditer(text):
        start = m.start()
        row += (start - end) - text.count("\r\n", end, start)  # the breaks in between
        end = m.end()
        content = m.group().strip()
        if content and not content.startswith("#"):
            lines.append((row, content))
            if len(lines) > MAX_TRAJECTORY_FRAMES + 1:  # + a header row
                raise ValueError(f"has more than {MAX_TRAJECTORY_FRAMES} rows; expected at most "
                                 f"{MAX_TRAJECTORY_FRAMES}")
    return lines


def _read_xy(p: Path) -> tuple[np.ndarray, list[int]]:
    """Rows of a CSV of ``x,y`` and their 1-based line numbers; ``ValueError(reason)`` if bad."""
    lines = _csv_lines(p)
    if lines and not _is_xy(lines[0][1]):
        lines = lines[1:]  # a header row
    if not lines:
        raise ValueError("has no 'x,y' rows; expected at least one")
    if len(lines) > MAX_TRAJECTORY_FRAMES:
        raise ValueError(f"has {len(lines)} rows; expected at most {MAX_TRAJECTORY_FRAMES}")
    ok = all(t.count(",") == 1 for _, t in lines)
    try:  # one split and one conversion for all rows (a split per row is much slower)
        fields = ",".join(t for _, t in lines).split(",") if ok else []
        pts = np.array(fields, dtype=np.float64).reshape(-1, 2)
    except ValueError:
        ok = False
    if ok:
        ok = bool((np.abs(pts) <= COORDINATE_LIMIT_M).all())  # NaN compares false
    if not ok:
        for i, (row, t) in enumerate(lines):
            if not _is_xy(t):
                raise _bad_row(row, t, i, f"'x,y' (two finite numbers within "
                               f"±{COORDINATE_LIMIT_M:g} m)")
        pts = np.array([[float(v) for v in t.split(",")] for _, t in lines])
    return pts, [row for row, _ in lines]


def read_xy_csv(path: str | os.PathLike) -> np.ndarray:
    """Read a CSV of ``x,y`` rows (trajectory and waypoint files) as a read-only (N, 2) array.

    The format of ``trajectory`` and ``path.file`` files: one ``x,y`` row per point, an optional
    header row (a first row that is not two numbers), blank lines and ``#`` lines skipped.
    Raises :class:`~walker.errors.WorldError` naming the file (and the row) if it is unreadable
    or malformed.
    """
    try:
        pts, _ = _read_xy(Path(os.path.abspath(path)))
    except ValueError as e:
        m = re.match(r"row (\d+): (.*)", str(e))
        if m:
            raise WorldError(m[2], path=path, line=int(m[1])) from None
        raise WorldError(str(e), path=path) from None
    return frozen_array(pts)


def _read_xyt(p: Path) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Rows of a CSV of ``x,y,t`` (a recorded walk), their times and 1-based line numbers.

    The format of ``path.model: replay`` files (docs/world-format.md#path): one ``x,y,t`` row per
    sample (metres, seconds), an optional header row, blank lines and ``#`` lines skipped; at least
    two rows, times strictly increasing. ``ValueError(reason)`` (starting ``row N:`` where a row is
    to blame) if anything is wrong.
    """
    lines = _csv_lines(p)

    def parse(t: str) -> list[float] | None:
        parts = t.split(",")
        try:
            v = [float(x) for x in parts]
        except ValueError:
            return None
        if len(v) != 3 or not all(math.isfinite(x) for x in v):
            return None
        return v if (abs(v[0]) <= COORDINATE_LIMIT_M and abs(v[1]) <= COORDINATE_LIMIT_M
                     and abs(v[2]) <= TIME_LIMIT_S) else None

    if lines and parse(lines[0][1]) is None:
        lines = lines[1:]  # a header row
    if len(lines) > MAX_TRAJECTORY_FRAMES:
        raise ValueError(f"has {len(lines)} rows; expected at most {MAX_TRAJECTORY_FRAMES}")
    rows = []
    for row, t in lines:
        v = parse(t)
        if v is None:
            raise _bad_row(row, t, len(rows), f"'x,y,t' (three finite numbers, positions "
                           f"within ±{COORDINATE_LIMIT_M:g} m, time within ±{TIME_LIMIT_S:g} s)")
        rows.append(v)
    if len(rows) < 2:
        raise ValueError(f"has {len(rows)} 'x,y,t' row{'' if len(rows) == 1 else 's'}; expected "
                         "at least two (a walk from the first sample to the last)")
    a = np.array(rows)
    dt = np.diff(a[:, 2])
    if (dt <= 0).any():
        i = int(np.argmax(dt <= 0)) + 1
        raise ValueError(f"row {lines[i][0]}: time {a[i, 2]:g} s does not increase (the row "
                         f"before has {a[i - 1, 2]:g} s); expected strictly increasing times")
    return a[:, :2].copy(), a[:, 2].copy(), [row for row, _ in lines]


def read_xyt_csv(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read a recorded walk, a CSV of ``x,y,t`` rows: read-only positions (N, 2) and times (N,).

    The format of ``path.model: replay`` files (docs/world-format.md#path). Raises
    :class:`~walker.errors.WorldError` naming the file (and the row) if it is unreadable or
    malformed.
    """
    try:
        xy, t, _ = _read_xyt(Path(os.path.abspath(path)))
    except ValueError as e:
        m = re.match(r"row (\d+): (.*)", str(e))
        if m:
            raise WorldError(m[2], path=path, line=int(m[1])) from None
        raise WorldError(str(e), path=path) from None
    return frozen_array(xy), frozen_array(t, shape_tail=())


def _pt(x: float, y: float) -> str:
    return f"({x:.6g}, {y:.6g})"


def _signed_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def sample_polyline(pts: np.ndarray, step_m: float, loop: bool) -> np.ndarray:
    """Positions every ``step_m`` along a polyline; ``loop``: out and back, ready to repeat."""
    if loop:
        pts = np.vstack([pts, pts[-2::-1]])
    seg = np.diff(pts, axis=0)
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    total = float(cum[-1])
    s = np.arange(int(math.floor(total / step_m + 1e-9)) + 1) * step_m
    if loop:
        s = s[s < total - 1e-9]
    elif total - s[-1] > 1e-9:
        s = np.append(s, total)
    i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
    t = (s - cum[i]) / lengths[i]
    out = pts[i] + t[:, None] * seg[i]
    if not loop:
        out[-1] = pts[-1]
    return out


# --- vertices, rings and point files, and the checks on them -------------------------------------
class GeometryReader(Reader):
    """:class:`~walker.files.yamlfile.Reader` plus vertices, rings, CSV point files and the geometric
    checks of a world (each failure names the file, line and key)."""

    def point(self, node: Node, key: str) -> tuple[float, float]:
        if node.kind != "seq" or len(node.items) != 2:
            self.fail(node, key, f"expected a vertex [x, y] of two numbers, got {describe(node)}")
        a, b = node.items
        if a.plain and b.plain and a.tag is None and b.tag is None and a.kind == b.kind == "scalar":
            try:  # fast path; anything unusual goes through param() for its message
                x, y = float(a.text), float(b.text)
                if abs(x) <= COORDINATE_LIMIT_M and abs(y) <= COORDINATE_LIMIT_M:
                    return x, y
            except ValueError:
                pass
        x = self.param(_COORDINATE, node.items[0], f"{key}[0]")
        return x, self.param(_COORDINATE, node.items[1], f"{key}[1]")

    def points(self, node: Node, key: str, least: int, what: str) -> np.ndarray:
        items = self.seq(node, key, "[x, y] vertices")
        if len(items) < least:
            self.fail(node, key, f"expected {what} of at least {least} vertices, got {len(items)}")
        pts = np.array([self.point(v, f"{key}[{i}]") for i, v in enumerate(items)])
        for i in range(1, len(pts)):
            if np.hypot(*(pts[i] - pts[i - 1])) <= _SAME_POINT_M:
                self.fail(items[i], f"{key}[{i}]", f"vertex {i} {_pt(*pts[i])} repeats vertex "
                          f"{i - 1}; expected distinct consecutive vertices")
        return pts

    def ring(self, node: Node, key: str) -> np.ndarray:
        """A simple polygon ring, returned counter-clockwise (first vertex kept first)."""
        pts = self.points(node, key, 3, "a ring")
        n = len(pts)
        if np.hypot(*(pts[-1] - pts[0])) <= _SAME_POINT_M:
            self.fail(node.items[-1], f"{key}[{n - 1}]", f"vertex {n - 1} repeats vertex 0 "
                      f"{_pt(*pts[0])}; rings close by themselves, do not repeat the first vertex")
        d = pts - pts[0]
        far = d[int(np.argmax(np.hypot(d[:, 0], d[:, 1])))]
        if np.abs(far[0] * d[:, 1] - far[1] * d[:, 0]).max() <= _SAME_POINT_M * np.hypot(*far):
            self.fail(node, key, f"ring encloses no area (its {n} vertices are collinear); "
                      "expected a polygon")
        area = _signed_area(pts)
        poly = Polygon(pts)
        if not poly.is_valid:
            reason = shapely.is_valid_reason(poly)
            m = _REASON_AT.match(reason)
            if m:
                reason = f"{m[1].lower()} at {_pt(float(m[2]), float(m[3]))}"
            self.fail(node, key, f"polygon is invalid ({reason}); expected a simple ring whose "
                      "edges meet only at their shared vertices")
        return pts if area > 0 else np.vstack([pts[:1], pts[:0:-1]])

    def path_file(self, node: Node, key: str, what: str) -> tuple[Path, np.ndarray, list[int]]:
        """Resolve and read a CSV of ``x,y`` rows named at ``node`` (see :func:`read_xy_csv`)."""
        rel = self.string(node, key, "a file name")
        p = Path(rel)
        if not p.is_absolute():
            if self.base_dir is None:
                self.fail(node, key, f"relative path {show(rel)} needs a base directory; use "
                          "load_world(path) or loads_world(..., base_dir=...)")
            p = self.base_dir / p
        p = Path(os.path.abspath(p))
        try:
            pts, rows = _read_xy(p)
        except ValueError as e:
            self.fail(node, key, f"{what} {show(rel)} {e}")
        self.files_read.append(p)
        return p, pts, rows

    def check_path_file(self, free, fnode: Node, pts: np.ndarray, rows: list[int]) -> None:
        inside = shapely.contains_xy(free, pts[:, 0], pts[:, 1])
        if not inside.all():
            i = int(np.argmin(inside))
            self.fail(fnode, "path.file", f"path file {show(fnode.text)} row {rows[i]}: waypoint "
                      f"{_pt(*pts[i])} is not in the virtual free space (expected inside "
                      "virtual.boundary and outside every static obstacle)")

    def check_leg_room(self, vnode: Node, pnode: Node | None, free, user: UserSpec,
                       path: PathSpec) -> None:
        """Refuse a virtual room in which no two waypoints can be min_distance_m apart."""
        d, lo = user.trigger_distance_m, path.params["min_distance_m"]
        room = free.buffer(-d)
        parts = getattr(room, "geoms", [room])
        # twice the smallest enclosing circle's radius bounds each region's diameter from above
        widest = max(2.0 * shapely.minimum_bounding_radius(g) for g in parts)
        if widest >= lo:
            return
        node, key = vnode, "virtual"
        if pnode is not None and "min_distance_m" in pnode.keys:
            node, key = pnode.keys["min_distance_m"][1], "path.min_distance_m"
        self.fail(node, key, f"no two waypoints can be min_distance_m = {lo:g} m apart: the "
                  f"virtual regions where the user fits (at least {d:.2f} m from every wall and "
                  f"obstacle) are at most {widest:.3g} m across; expected a larger virtual room "
                  "or a smaller path.min_distance_m")

    def check_obstacles(self, key: str, bpoly, polys, names, where) -> None:
        for poly, (node, okey) in zip(polys, where, strict=True):
            out = poly.difference(bpoly)
            if out.area > _AREA_EPS_M2:
                at = _pt(*out.representative_point().coords[0])
                if out.area >= poly.area - _AREA_EPS_M2:
                    reason = f"obstacle lies outside {key}.boundary (around {at})"
                else:
                    reason = (f"obstacle crosses {key}.boundary ({out.area:.3g} m² of it lies "
                              f"outside, around {at})")
                self.note(node, okey, f"{reason}; expected it inside the boundary (touching the "
                          "boundary is allowed)")
        if len(polys) < 2:
            return
        a, b = shapely.STRtree(polys).query(polys, predicate="intersects")
        for i, j in sorted({(max(p, q), min(p, q)) for p, q in zip(a, b, strict=True) if p != q}):
            both = polys[i].intersection(polys[j])
            if both.area > _AREA_EPS_M2:
                at = _pt(*both.representative_point().coords[0])
                self.note(where[i][0], where[i][1], f"obstacle overlaps {where[j][1]} "
                          f"({show(names[j])}) by {both.area:.3g} m² around {at}; merge "
                          "overlapping obstacles into one polygon (touching along an edge or "
                          "at a vertex is allowed)")

    def check_fit(self, knode: Node, key: str, bpoly, free, user: UserSpec) -> None:
        d = user.trigger_distance_m
        room = free.buffer(-d)
        if room.is_empty or room.area <= 0.0:
            self.fail(knode, key, f"no position is at least {d:.2f} m from every wall and "
                      f"obstacle; the user (radius {user.radius_m:g} m + reset buffer "
                      f"{user.reset_buffer_m:g} m) does not fit")
        x0, y0, x1, y1 = bpoly.bounds
        box = (x1 - x0) * (y1 - y0)
        if room.area / box * MAX_SAMPLING_TRIES < _MIN_FIT_DRAWS:
            self.fail(knode, key, f"the user fits in only {room.area:.3g} m² of the {box:.3g} m² "
                      "bounding box that start positions are drawn from; sampling (at most "
                      f"{MAX_SAMPLING_TRIES} draws) would likely fail")

    def first_bad(self, pts, free, walls, r) -> tuple[int, str] | None:
        """First point not in free space or closer than ``r`` to a wall or static obstacle."""
        inside = shapely.contains_xy(free, pts[:, 0], pts[:, 1])
        dist = shapely.distance(walls, shapely.points(pts))
        bad = ~inside | (dist < r - _CLEARANCE_TOL_M)
        if not bad.any():
            return None
        j = int(np.argmax(bad))
        if not inside[j]:
            return j, (f"{_pt(*pts[j])} is outside the free space (outside the boundary or "
                       "inside an obstacle)")
        return j, (f"{_pt(*pts[j])} is {dist[j]:.3g} m from the nearest wall or obstacle; "
                   f"expected at least radius_m = {r:g} m")

    def check_legs(self, pts, free, walls, r, node, key) -> None:
        bad = self.first_bad(pts, free, walls, r)
        if bad is not None:
            j, why = bad
            self.fail(node.items[j], f"{key}[{j}]", f"waypoint {j} {why}")
        legs = shapely.linestrings(np.stack([pts[:-1], pts[1:]], axis=1))
        dist = shapely.distance(walls, legs)
        if (dist < r - _CLEARANCE_TOL_M).any():
            j = int(np.argmax(dist < r - _CLEARANCE_TOL_M))
            self.fail(node.items[j], f"{key}[{j}]", f"the leg from waypoint {j} {_pt(*pts[j])} "
                      f"to waypoint {j + 1} {_pt(*pts[j + 1])} comes {dist[j]:.3g} m from a "
                      f"wall or obstacle; expected at least radius_m = {r:g} m")
