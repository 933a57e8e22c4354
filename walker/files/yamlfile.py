"""The strict YAML reader behind world and study files: events to a tree of typed, located values.

Nothing here knows what a world is; :mod:`walker.files.worldfile` and :mod:`walker.files.studyfile` build
their schemas on :class:`Reader`. Every failure is a :class:`~walker.errors.WorldError` whose
message is one bounded line ``FILE:LINE key.path: reason`` per mistake: :meth:`Reader.collected`
reads on after a mistake, part by part (:meth:`Reader.branch`), and reports them all
(docs/world-format.md#errors).

The YAML is read as an event stream (never ``yaml.load``), and the value tree is built here from
the events, so that:

* every value keeps its line number;
* duplicate keys, anchors and aliases (alias bombs), unknown tags, a second document, nesting
  deeper than :data:`MAX_DEPTH` and more than :data:`MAX_NODES` values are refused as soon as they
  are seen;
* scalars are typed by this module, not by YAML 1.1's resolver: ``1e3`` is a number, ``yes`` and
  ``on`` are plain strings (so never 1, and never true), ``true``/``false`` are booleans and quoted
  values are always strings (docs/world-format.md#values).

>>> r = Reader("w.yaml", None)
>>> top = r.mapping(parse_tree("a: 1e3\\nb: yes\\n", "w.yaml"), "", ("a", "b"))
>>> r.scalar(top["a"][1], "a"), r.scalar(top["b"][1], "b")
(1000.0, 'yes')
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import NoReturn, TypeVar

import yaml

from walker.errors import WorldError, suggest
from walker.params import Param, Scalar

__all__ = [
    "Node",
    "Reader",
    "parse_tree",
    "tree_from_object",
    "decode",
    "too_big",
    "describe",
    "show",
    "MAX_FILE_BYTES",
    "MAX_DEPTH",
    "MAX_NODES",
    "MAX_PROBLEMS",
]

MAX_FILE_BYTES = 5 * 1024 * 1024
"""World files larger than this are refused before parsing."""
MAX_DEPTH = 32
"""Deepest nesting of lists and mappings accepted (a world file needs 6)."""
MAX_NODES = 500_000
"""Most values (scalars, lists and mappings) accepted in one world file (a 4-gon obstacle is 13)."""
MAX_PROBLEMS = 1000
"""Reading a file stops at this many mistakes (the message lists the first few)."""
_MESSAGE_LIMIT = 600  # characters of an error's reason (user text in it is shortened first)
_KEY_LIMIT = 200  # characters of an error's key path
_VALUE_LIMIT = 60  # characters of a value or key quoted in a message
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_-]{0,39}")

T = TypeVar("T")

# --- YAML events to a tree of nodes with line numbers ----------------------------------------
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_STD = "tag:yaml.org,2002:"
_STR, _INT, _FLOAT, _BOOL, _NULL = (_STD + t for t in ("str", "int", "float", "bool", "null"))
_SCALAR_TAGS = {_STR, _INT, _FLOAT, _BOOL, _NULL, "!"}
_NULLS = {"", "~", "null", "Null", "NULL"}
_INT_RE = re.compile(r"[-+]?[0-9][0-9_]*")
_BREAK = re.compile("\r\n|[\n\r\x85\u2028\u2029]")
_LEADING = re.compile("[ \t]*")


@dataclass(slots=True, eq=False)
class Node:
    """One YAML value with its 1-based line: a scalar's text, a list's items or a mapping's keys."""

    kind: str  # "map" | "seq" | "scalar"
    line: int | None  # 1-based; None for values that come from Python objects, not a file
    text: str = ""
    plain: bool = True
    tag: str | None = None
    # only a seq has items and only a map has keys: scalars (most nodes) allocate neither
    items: list[Node] = None  # type: ignore[assignment]
    keys: dict[str, tuple[Node, Node]] = None  # type: ignore[assignment]  # key -> (key, value)
    pending: Node | None = None  # a key waiting for its value
    current: str = ""  # the key whose value is being built


def _join(base: str, key: str) -> str:
    return f"{base}.{key}" if base else key


def _one_line(text: str, limit: int = _MESSAGE_LIMIT) -> str:
    """``text`` with control characters escaped (an error is one line) and at most ``limit``
    characters (the middle of a longer text is cut out)."""
    if not text.isprintable():
        text = "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii")
                       for c in text)
    if len(text) > limit:
        cut = len(text) - limit + 1
        text = f"{text[:limit // 2]}…{text[limit // 2 + cut:]}"
    return text


def show(value: object) -> str:
    """``repr(value)``, shortened to :data:`_VALUE_LIMIT` characters for messages."""
    r = repr(value)
    if len(r) <= _VALUE_LIMIT:
        return r
    n = len(value) if isinstance(value, str) else len(r)
    return f"{r[:_VALUE_LIMIT - 4]}...{r[-1]} ({n} characters)"


def _world_error(reason: str, *, path: str | None, line: int | None = None,
                 key: str | None = None) -> WorldError:
    """A :class:`WorldError` whose message is one line of bounded length, whatever the input."""
    return WorldError(_one_line(reason), path=None if path is None else _one_line(path, 4096),
                      line=line, key=None if key is None else _one_line(key, _KEY_LIMIT))


def _tag_name(tag: str) -> str:
    return "!!" + tag[len(_STD):] if tag.startswith(_STD) else tag


def parse_tree(text: str, src: str | None) -> Node | None:
    """Build the node tree from YAML events, refusing what world files never need."""

    def fail(line: int | None, reason: str, key: str | None = None) -> NoReturn:
        raise _world_error(reason, path=src, line=line, key=key)

    root: Node | None = None
    stack: list[Node] = []
    documents = nodes = 0
    try:
        for ev in yaml.parse(text, Loader=_LOADER):
            line = ev.start_mark.line + 1
            if isinstance(ev, yaml.DocumentStartEvent):
                documents += 1
                if documents > 1:
                    fail(line, "expected a single YAML document, found a second one")
                continue
            if isinstance(ev, yaml.AliasEvent):
                fail(line, f"anchors and aliases are not supported (found alias '*{ev.anchor}')")
            if isinstance(ev, yaml.CollectionEndEvent):
                stack.pop()
                continue
            if not isinstance(ev, yaml.NodeEvent):
                continue
            if ev.anchor is not None:
                fail(line, f"anchors and aliases are not supported (found anchor '&{ev.anchor}')")
            nodes += 1
            if nodes > MAX_NODES:
                fail(line, f"the document has more than {MAX_NODES} values (lists, mappings and "
                     "scalars); world files are small: put long trajectories and paths in CSV "
                     "files")
            if isinstance(ev, yaml.ScalarEvent):
                node = Node("scalar", line, text=ev.value, plain=ev.style in (None, ""))
            elif isinstance(ev, yaml.SequenceStartEvent):
                node = Node("seq", line, items=[])
            else:
                node = Node("map", line, keys={})
            if ev.tag is not None:
                ok = _SCALAR_TAGS if node.kind == "scalar" else {_STD + node.kind}
                if ev.tag not in ok:
                    fail(line, f"YAML tag {_tag_name(ev.tag)!r} is not supported (allowed: !!str, "
                         "!!int, !!float, !!bool, !!null on values, !!seq and !!map on lists "
                         "and mappings)")
                node.tag = ev.tag
            if not stack:
                root = node
            elif (parent := stack[-1]).kind == "seq":
                parent.items.append(node)
            elif parent.pending is None:
                path = _stack_path(stack)
                if node.kind != "scalar":
                    fail(line, "mapping keys must be names, not lists or mappings", path)
                if node.text in parent.keys:
                    first = parent.keys[node.text][0].line
                    fail(line, f"duplicate key {show(node.text)} (first at line {first}, again at "
                         f"line {line}); each key may appear once", _join(path, node.text))
                parent.pending = node
            else:
                parent.keys[parent.pending.text] = (parent.pending, node)
                parent.current, parent.pending = parent.pending.text, None
            if node.kind != "scalar":
                stack.append(node)
                if len(stack) > MAX_DEPTH:
                    fail(line, f"lists and mappings are nested more than {MAX_DEPTH} levels deep")
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line = None if mark is None else mark.line + 1
        if line is not None and "\t" in _indentation(text, line):
            fail(line, "a tab in the indentation (YAML allows only spaces)")
        what = "; ".join(str(s) for s in (e.problem, e.context) if s)
        fail(line, f"not valid YAML: {what}")
    except yaml.reader.ReaderError as e:
        # libyaml reports a byte offset into the UTF-8 text, PyYAML a character offset
        body = text if _LOADER is yaml.SafeLoader else text.encode("utf-8")
        line = body.count("\n" if isinstance(body, str) else b"\n", 0, e.position) + 1
        fail(line, f"not valid YAML: unacceptable character #x{e.character:04x}")
    except yaml.YAMLError as e:  # pragma: no cover - other parser errors carry no mark
        fail(None, f"not valid YAML: {str(e).splitlines()[0]}")
    return root


def _indentation(text: str, line: int) -> str:
    """The spaces and tabs that begin 1-based ``line`` of ``text`` (YAML's line breaks)."""
    start = 0
    for _ in range(line - 1):
        m = _BREAK.search(text, start)
        if m is None:
            return ""
        start = m.end()
    m = _LEADING.match(text, start)
    return m[0]


def tree_from_object(obj: object, src: str | None = None) -> Node:
    """The node tree of plain Python values (a world as a ``dict``), for the same schema readers.

    Mappings need string keys; lists, tuples and arrays become lists; strings stay strings (as if
    quoted), numbers and booleans keep their type, ``None`` is null. Nodes have no line, and the
    depth and size limits of files apply.
    """
    import numpy as np

    count = 0

    def fail(reason: str, key: str) -> NoReturn:
        raise _world_error(reason, path=src, key=key or None)

    def build(v: object, key: str, depth: int) -> Node:
        nonlocal count
        count += 1
        if count > MAX_NODES:
            fail(f"more than {MAX_NODES} values (lists, mappings and scalars)", key)
        if depth > MAX_DEPTH:
            fail(f"lists and mappings are nested more than {MAX_DEPTH} levels deep", key)
        if isinstance(v, np.ndarray):
            v = v.tolist()
        if isinstance(v, dict | Mapping):
            node = Node("map", None, keys={})
            for k, item in v.items():
                if not isinstance(k, str):
                    fail(f"expected string keys, got {show(k)} ({type(k).__name__})", key)
                node.keys[k] = (Node("scalar", None, text=k, plain=False),
                                build(item, _join(key, k), depth + 1))
            return node
        if isinstance(v, list | tuple):
            return Node("seq", None, items=[build(item, f"{key}[{i}]", depth + 1)
                                            for i, item in enumerate(v)])
        if v is None:
            return Node("scalar", None, text="")
        if isinstance(v, bool | np.bool_):
            return Node("scalar", None, text="true" if v else "false")
        if isinstance(v, int | np.integer):
            return Node("scalar", None, text=str(int(v)))
        if isinstance(v, float | np.floating):
            f = float(v)
            return Node("scalar", None, text=repr(f) if math.isfinite(f) else str(f))
        if isinstance(v, str):
            return Node("scalar", None, text=v, plain=False)
        fail(f"expected a mapping, a list, a string, a number, true/false or None, got a "
             f"{type(v).__name__}", key)

    return build(obj, "", 1)


def _stack_path(stack: list[Node]) -> str:
    path = ""
    for n in stack[:-1]:
        path = f"{path}[{len(n.items) - 1}]" if n.kind == "seq" else _join(path, n.current)
    return path


def _number(text: str) -> int | float | None:
    low = text.lower()
    if low in (".inf", "+.inf", "-.inf", ".nan"):
        return float(low.replace(".", ""))
    try:
        f = float(text)
    except ValueError:
        return None
    if _INT_RE.fullmatch(text) and abs(f) < 2.0**53:
        return int(text.replace("_", ""))
    return f


def _resolve(node: Node) -> Scalar | None:
    """Type a scalar: null, true/false, a number, else the string (``ValueError`` on bad tags)."""
    t, tag = node.text, node.tag
    if tag is None:
        if not node.plain:
            return t
        if t in _NULLS:
            return None
        if t.lower() in ("true", "false"):
            return t.lower() == "true"
        n = _number(t)
        return t if n is None else n
    if tag in (_STR, "!"):
        return t
    if tag == _NULL:
        if t in _NULLS:
            return None
        raise ValueError(f"a !!null value must be empty or 'null', got {show(t)}")
    if tag == _BOOL:
        if t.lower() in ("true", "false"):
            return t.lower() == "true"
        raise ValueError(f"a !!bool value must be true or false, got {show(t)}")
    n = _number(t)
    if tag == _INT and isinstance(n, int):
        return n
    if tag == _FLOAT and n is not None:
        return float(n)
    raise ValueError(f"a {_tag_name(tag)} value must be a number, got {show(t)}")


def describe(node: Node, *, quote: bool = True) -> str:
    """What arrived, for an error message: ``a mapping``, ``a list of 2 items``, ``null``, ``'x'``
    (without ``quote``, a scalar by its type: ``a string of 12 characters``, ``a number``)."""
    if node.kind == "map":
        return "a mapping"
    if node.kind == "seq":
        return f"a list of {len(node.items)} item{'' if len(node.items) == 1 else 's'}"
    try:
        v = _resolve(node)
    except ValueError:
        v = node.text
    if v is None:
        return "null"
    if quote:
        return show(v)
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, int | float):
        return "a number"
    return f"a string of {len(str(v))} character{'' if len(str(v)) == 1 else 's'}"


# --- the typed layer (schemas subclass Reader) ---------------------------------------------------
@dataclass(slots=True)
class _Branch:
    ok: bool = True


class _Skip(Exception):
    """A part of the file is left unread: it had a mistake, already recorded."""


class _Stop(Exception):
    """Too many mistakes: reading ends (they are all recorded)."""


class Reader:
    """Typed accessors over the node tree; every failure is a WorldError with file, line, key.

    ``src`` names the file in messages; ``base_dir`` is where a schema resolves relative file
    references (None: they are errors).
    """

    def __init__(self, src: str | None, base_dir: Path | None) -> None:
        self.src = src
        self.base_dir = base_dir
        self.files_read: list[Path] = []
        """Every other file read while reading this one (absolute paths, in reading order)."""
        self.problems: list[WorldError] | None = None
        """The mistakes found so far while :meth:`collected` reads; else None (errors raise)."""

    def fail(self, node: Node | None, key: str | None, reason: str) -> NoReturn:
        raise _world_error(reason, path=self.src, line=None if node is None else node.line,
                           key=key or None)

    # --- several mistakes per file (docs/world-format.md#errors) -------------------------------
    def note(self, node: Node | None, key: str | None, reason: str) -> None:
        """A mistake after which reading goes on: recorded when collecting, else raised."""
        try:
            self.fail(node, key, reason)
        except WorldError as e:
            self._record(e)

    @contextmanager
    def branch(self) -> Iterator[_Branch]:
        """Read one independent part: a mistake inside ends the part, not the reading.

        When collecting, a :class:`WorldError` raised inside is recorded and the ``with`` block
        is left; ``.ok`` of the yielded object is then False if the part had any mistake (checks
        that depend on the part should be skipped). Without collecting, errors pass through.
        """
        state = _Branch()
        before = len(self.problems) if self.problems is not None else 0
        try:
            yield state
        except WorldError as e:
            self._record(e)
        except _Skip:
            pass
        if self.problems is not None and len(self.problems) > before:
            state.ok = False

    def attempt(self, read: Callable[..., T], *args) -> T | None:
        """``read(*args)``, or None if it had a mistake (recorded: reading goes on without it)."""
        result = None
        with self.branch() as part:
            result = read(*args)
        return result if part.ok else None

    def collected(self, read: Callable[[], T]) -> T:
        """``read()`` with every mistake collected, raised at the end as one :class:`WorldError`
        (this file's first, then by file in order of appearance, each by line; reading stops
        after :data:`MAX_PROBLEMS`)."""
        self.problems = []
        try:
            with self.branch():
                result = read()
        except _Stop:
            pass
        if self.problems:
            files = {p.path: i for i, p in reversed(list(enumerate(self.problems)))}
            files[self.src] = -1  # this file first, then the files it names
            raise WorldError.combine(sorted(self.problems, key=lambda p: (
                files[p.path], p.line or 0))) from None
        return result

    def settle(self, *parts: _Branch) -> None:
        """End the current part (its mistakes are recorded) if one of ``parts`` had a mistake."""
        if not all(p.ok for p in parts):
            raise _Skip

    def halt(self) -> None:
        """End reading here if any mistake has been recorded (nothing is built from it)."""
        if self.problems:
            raise _Skip

    def _record(self, e: WorldError) -> None:
        if self.problems is None:
            raise e
        self.problems.extend(p.with_traceback(None) for p in e.problems)
        if len(self.problems) >= MAX_PROBLEMS:
            raise _Stop

    def origin(self, node: Node, key: str) -> str:
        where = self.src or "<world>"
        return f"{where}:{node.line} {key}" if node.line is not None else f"{where} {key}"

    def mapping(self, node: Node, key: str, allowed, required=()) -> dict:
        """The ``(key node, value node)`` pairs of a mapping by key: only the ``allowed`` keys
        (each other key is a mistake, noted), all ``required`` ones present."""
        if node.kind != "map":
            self.fail(node, key, f"expected a mapping, got {describe(node)}")
        keys = node.keys
        if allowed is not None:
            unknown = [k for k in keys if k not in allowed]
            for k in unknown:
                self.note(keys[k][0], _join(key, k), f"unknown key {show(k)}{suggest(k, allowed)}")
            if unknown:
                keys = {k: pair for k, pair in keys.items() if k in allowed}
        missing = [k for k in required if k not in node.keys]
        for k in missing[:-1]:
            self.note(node, key, f"missing required key {k!r}")
        if missing:
            self.fail(node, key, f"missing required key {missing[-1]!r}")
        return keys

    def top_mapping(self, root: Node, allowed, what: str, hint: str, required=()) -> dict:
        """The top-level mapping of a file that should be ``what`` ("a world file", ...), whose
        main keys are ``hint`` ("schema, physical, virtual").

        Nothing of the file is quoted before one of its keys is met: a file named by mistake
        (a password file, a private key) is said not to be ``what``, not shown. A first key that
        is a near miss of an allowed one (``scheme``) is named, with the suggestion."""
        if root.kind != "map":
            self.fail(root, None, f"expected a mapping at the top level ({hint}, ...), got "
                      f"{describe(root, quote=False)}: not {what}")
        first = next(iter(root.keys.items()), None)
        if first is not None and first[0] not in allowed:
            k, (knode, _) = first
            near = _IDENTIFIER.fullmatch(k) and difflib.get_close_matches(
                k, list(allowed), n=1, cutoff=0.6)
            if not near:
                self.fail(knode, None, f"not {what}: its first key is none of {hint}, ... "
                          f"(expected one of: {', '.join(sorted(allowed))}; the line is not shown)")
            # a near miss is named, and reading ends there: the file may be none of the format's
            # (a status file's "Name:"), so none of its other keys is listed
            self.fail(knode, k, f"unknown key {show(k)}{suggest(k, allowed)}")
        return self.mapping(root, "", allowed, required)

    def seq(self, node: Node, key: str, what: str) -> list[Node]:
        if node.kind != "seq":
            self.fail(node, key, f"expected a list of {what}, got {describe(node)}")
        return node.items

    def scalar(self, node: Node, key: str) -> Scalar | None:
        try:
            return _resolve(node)
        except ValueError as e:
            self.fail(node, key, str(e))

    def param(self, p: Param, node: Node, key: str) -> Scalar:
        if node.kind != "scalar":
            self.fail(node, key, f"expected {p.expected()}, got {describe(node)}")
        v = self.scalar(node, key)
        if v is None:
            self.fail(node, key, f"expected {p.expected()}, got null")
        if p.kind in (int, float) and isinstance(v, float) and not math.isfinite(v):
            self.fail(node, key, f"expected a finite number, got {v!r}")
        try:
            return p.check(v)
        except ValueError as e:
            quoted = _quoted(p, node, key)
            long = isinstance(v, str) and len(v) > _VALUE_LIMIT
            self.fail(node, key, quoted or (f"expected {p.expected()}, got {show(v)}" if long
                                            else str(e)))

    def params(self, table: Mapping[str, Param], pairs: Mapping, key: str) -> dict[str, Scalar]:
        """The values of the keys of ``pairs`` (from :meth:`mapping`) that ``table`` has, each
        checked by its :class:`Param`; every bad one is recorded, and ends the current part."""
        out: dict[str, Scalar] = {}
        with self.branch() as part:
            for k, (_, vnode) in pairs.items():
                if k in table:
                    with self.branch():
                        out[k] = self.param(table[k], vnode, _join(key, k))
        self.settle(part)
        return out

    def string(self, node: Node, key: str, what: str = "a string", empty: bool = False) -> str:
        ok = node.kind == "scalar" and self.scalar(node, key) is not None
        if not ok or (node.text == "" and not empty):
            self.fail(node, key, f"expected {what}, got {describe(node)}")
        return node.text


def _quoted(p: Param, node: Node, key: str) -> str | None:
    """The reason for a number or boolean written as a string (``radius_m: "0.5"``), or None."""
    if node.plain or p.kind not in (int, float, bool) or node.text != node.text.strip():
        return None
    bare = _resolve(Node("scalar", None, text=node.text))
    if isinstance(bare, bool) != (p.kind is bool) or not isinstance(bare, bool | int | float):
        return None
    name = key.rsplit(".", 1)[-1]
    try:
        p.check(bare)
        fix = f"write {node.text}" if node.line is not None else f"give {bare!r}"
    except ValueError:
        fix = f"expected {p.expected()}"
    fix += " without quotes" if node.line is not None else ", not a string"
    return f"{name} is the string {show(node.text)}{' (quoted)' if node.line else ''}; {fix}"


# --- whole files ---------------------------------------------------------------------------------
def too_big(size: int, src: str | None, unit: str = "bytes") -> WorldError:
    """The error for a file of ``size`` ``unit`` above :data:`MAX_FILE_BYTES`."""
    return WorldError(f"the file is {size} {unit}; expected at most {MAX_FILE_BYTES} (world "
                      "files are small; put long trajectories in CSV files)", path=src)


def decode(data: bytes, src: str | None) -> str:
    """The UTF-8 text of a file's bytes (a :class:`WorldError` if too large or not UTF-8)."""
    if len(data) > MAX_FILE_BYTES:
        raise too_big(len(data), src)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise WorldError(f"not UTF-8 text: byte 0x{data[e.start]:02x} at offset {e.start} "
                         "cannot be decoded; expected a UTF-8 YAML file", path=src,
                         line=data.count(b"\n", 0, e.start) + 1) from None
