"""MkDocs hooks of walker's documentation site (``hooks:`` in mkdocs.yml).

* Tables generated from the code, so that they cannot drift from it: a page line
  ``<!-- walker:params controller NAME -->`` or ``<!-- walker:params reset NAME -->`` becomes the
  parameter table of that bundled controller or reset policy (from its ``PARAMS``),
  ``<!-- walker:cli COMMAND -->`` the usage and option table of ``walker COMMAND`` (from the
  argparse parser, :func:`walker.cli.build_parser`), ``<!-- walker:paths -->`` the table of
  every path model's parameters (``walker.defaults.PATH_MODEL_PARAMS``). The overview tables of
  controllers.md and resets.md get their "default reset" / "used by default by" column from the
  code.
* Nothing the code adds can go missing from the site: a bundled controller, reset policy or
  command without its line on its page gets a section generated at the end of the page (from
  the first paragraph of its docstring, or the command's description) and a row in the page's
  overview table, and a column of ``trials.csv`` (``RESULT_FIELDS``) that the table of
  metrics.md lacks gets a row in its place. The build logs each such stand-in, so that someone
  writes the page's own text for it; a row for a controller, policy or column that no longer
  exists fails the build.
* ``<!-- walker:include FILE.md -->`` shows a Markdown file of the repository outside docs/
  (the committed results ``media/paper/paper.md``) in a page, its headings moved down.
* The pictures of the repository's ``media/`` folder (PNG and GIF files) that a page links to
  are added to the site under ``media/``, and those links (``../media/x.png`` from ``docs/``,
  the path that works when the Markdown is read in the repository) are rewritten to that copy.

``tests/test_docs.py`` imports this module to check the same expansions without building.
"""

from __future__ import annotations

import argparse
import os
import posixpath
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
MEDIA_SUFFIXES = (".png", ".gif")

_PARAMS = re.compile(r"^<!-- walker:params (controller|reset) ([\w-]+) -->$", re.M)
_CLI = re.compile(r"^<!-- walker:cli ([\w-]+) -->$", re.M)
_LINK = re.compile(r"(\]\()([^)\s]+)(\))")
_INCLUDE = re.compile(r"^<!-- walker:include ([\w./-]+\.md) -->$", re.M)
_PATHS = re.compile(r"^<!-- walker:paths -->$", re.M)
COLUMNS_HEAD = "| column | unit | meaning |"
STAND_INS: list[str] = []
"""What :func:`expand` generated because the page lacked it (logged by the build)."""


class DocsError(Exception):
    """A page does not document what the code has (raised as mkdocs' PluginError in a build)."""


# --- parameter tables ----------------------------------------------------------------------------
def _cell(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _default(value: object) -> str:
    if isinstance(value, bool):
        return "`true`" if value else "`false`"
    if isinstance(value, str):
        return f"`{value}`" if value else "(none)"
    return f"`{value!r}`"


def bundled(kind: str) -> dict[str, type]:
    """The bundled controllers (``kind="controller"``) or reset policies (``"reset"``) by name."""
    if kind == "controller":
        from walker.controllers import CONTROLLERS as registry
    else:
        from walker.resets import RESET_POLICIES as registry
    return {e.name: registry.resolve(e.name) for e in registry.entries() if e.origin == "bundled"}


def params_table(kind: str, name: str) -> str:
    """The Markdown parameter table of a bundled controller or reset policy."""
    classes = bundled(kind)
    if name not in classes:
        raise DocsError(f"walker:params {kind} {name}: no bundled {kind} {name!r} "
                        f"(bundled: {', '.join(classes)})")
    cls = classes[name]
    head = []
    if kind == "controller":
        head = [f"Default reset policy: `{cls.default_reset}`. Parameters (`{cls.__name__}.PARAMS`; "
                f"set them with `--param {name}.NAME=VALUE` or in a world file's "
                f"`controllers: {{{name}: {{NAME: VALUE}}}}`):", ""]
    elif cls.PARAMS:
        head = [f"Parameters (`{cls.__name__}.PARAMS`; set them with `--reset-param NAME=VALUE` "
                f"or in a world file's `resets: {{{name}: {{NAME: VALUE}}}}`):", ""]
    if not cls.PARAMS:
        return "\n".join(head + ["This one has no parameters."])
    rows = ["| parameter | default | values | meaning | source |", "|---|---|---|---|---|"]
    for p in cls.PARAMS.values():
        unit = f" {p.unit}" if p.unit else ""
        # Param.expected() calls a free-form string "a number"; the table says what it is
        values = "a string" if p.kind is str and p.choices is None else p.expected()
        rows.append(f"| `{p.name}` | {_default(p.default)}{unit} | {_cell(values)} | "
                    f"{_cell(p.doc)} | {_doc_links(_cell(p.cite))} |")
    return "\n".join(head + rows)


def _doc_links(text: str) -> str:
    """``docs/<page>.md#<anchor>`` in a citation becomes a link to that page (from a page of docs/)."""
    return re.sub(r"\bdocs/([\w/-]+\.md)(#[\w-]+)?", lambda m: f"[{m.group(0)}]({m.group(1)}"
                  f"{m.group(2) or ''})", text)


def _summary(obj: object) -> str:
    """The first paragraph of a docstring as Markdown (``code`` → `code`, roles dropped)."""
    doc = (getattr(obj, "__doc__", None) or "").strip().split("\n\n", 1)[0]
    doc = re.sub(r":\w+:`~?([^`]+)`", r"`\1`", " ".join(doc.split()))
    return _doc_links(doc.replace("``", "`"))


OVERVIEW_HEAD = {"controller": "| name | what | default reset |",
                 "reset": "| name | the user faces | used by default by |"}


def overview(markdown: str, kind: str) -> str:
    """The page's overview table of the bundled controllers (``| name | what | default reset |``)
    or reset policies (``| name | the user faces | used by default by |``) made true for the
    code: its last column computed from each controller's ``default_reset``, a row with the
    docstring's summary for each bundled one the table lacks; a row for a name that is not
    bundled is an error."""
    head = OVERVIEW_HEAD[kind]
    if head not in markdown:
        raise DocsError(f"no overview table headed {head!r}")
    classes = bundled(kind)
    defaults: dict[str, list[str]] = {}
    for name, cls in bundled("controller").items():
        defaults.setdefault(cls.default_reset, []).append(f"`{name}`")

    def last(name: str) -> str:
        if kind == "controller":
            return f"`{classes[name].default_reset}`"
        return ", ".join(defaults.get(name, []))

    before, rest = markdown.split(head, 1)
    table, sep, after = rest.partition("\n\n")
    rule, *rows = table.strip("\n").splitlines()
    out, seen = [], set()
    for row in rows:
        m = _ROW.match(row)
        if not m or m.group(1) not in classes:
            raise DocsError(f"a row for a {kind} that is not bundled: {row[:60]}")
        name = m.group(1)
        seen.add(name)
        cells = row.rstrip().rstrip("|").split(" | ")
        out.append(" | ".join(cells[:-1] + [last(name)]).rstrip() + " |")
    for name, cls in classes.items():
        if name not in seen:
            STAND_INS.append(f"generated an overview row for {kind} {name}")
            out.append(f"| `{name}` | {_cell(_summary(cls))} | {last(name)} |")
    return before + head + "\n" + "\n".join([rule, *out]) + sep + after


def _generated_sections(markdown: str, src_uri: str) -> str:
    """Sections for the bundled controllers, policies or commands the page has no line for."""
    out = []
    for what in missing_sections(markdown, src_uri):
        kind, name = what.rsplit(" ", 1)
        STAND_INS.append(f"{src_uri}: generated a section for {what}")
        if kind == "command":
            out.append(f"## walker {name}\n\n<!-- walker:cli {name} -->")
        else:
            kind = "controller" if kind == "controller" else "reset"
            out.append(f"## {name} (`{name}`)\n\n{_summary(bundled(kind)[name])}\n\n"
                       f"<!-- walker:params {kind} {name} -->")
    return markdown.rstrip("\n") + "".join(f"\n\n{o}" for o in out) + "\n" if out else markdown


def paths_table() -> str:
    """Every path model's parameters (``walker.defaults.PATH_MODEL_PARAMS``)."""
    from walker.defaults import PATH_MODEL_PARAMS
    from walker.paths import PATH_MODELS

    rows = ["| model | key | default | values | meaning |", "|---|---|---|---|---|"]
    for model in PATH_MODELS:
        params = PATH_MODEL_PARAMS.get(model, {})
        first = f"`{model}`"
        if not params:
            rows.append(f"| {first} | (no parameters) | | | {_cell(_summary(PATH_MODELS[model]))} |")
        for p in params.values():
            unit = f" {p.unit}" if p.unit else ""
            values = "a string" if p.kind is str and p.choices is None else p.expected()
            default = "required" if p.default is None else _default(p.default) + unit
            rows.append(f"| {first} | `{p.name}` | {default} | {_cell(values)} | "
                        f"{_doc_links(_cell(p.doc))} |")
            first = ""
    return "\n".join(rows)


# --- trials.csv's columns ------------------------------------------------------------------------
_ROW = re.compile(r"^\| `(\w+)` \|")


def columns_table(markdown: str) -> str:
    """metrics.md with its table of columns in ``RESULT_FIELDS`` order, a stand-in row for each
    column the page does not describe; a row for a column that does not exist is an error."""
    from walker.simulation.sim import RESULT_FIELDS

    if COLUMNS_HEAD not in markdown:
        raise DocsError(f"metrics.md: no table headed {COLUMNS_HEAD!r}")
    before, rest = markdown.split(COLUMNS_HEAD, 1)
    table, sep, after = rest.partition("\n\n")
    lines = table.strip("\n").splitlines()
    rule, rows = lines[0], lines[1:]
    described = {}
    for row in rows:
        m = _ROW.match(row)
        if not m or m.group(1) not in RESULT_FIELDS:
            raise DocsError(f"metrics.md: a row for a column trials.csv does not have: {row[:60]}")
        described[m.group(1)] = row
    out = []
    for name in RESULT_FIELDS:
        if name not in described:
            STAND_INS.append(f"metrics.md: generated a row for column {name}")
            described[name] = (f"| `{name}` | | (not described here yet; see "
                               "[Model](model.md#metrics)) |")
        out.append(described[name])
    return before + COLUMNS_HEAD + "\n" + "\n".join([rule, *out]) + sep + after


# --- the command line ----------------------------------------------------------------------------
def commands() -> dict[str, argparse.ArgumentParser]:
    """``walker``'s subcommand parsers by name, in the order of ``walker --help``.

    The option help that lists the known controllers and reset policies lists the bundled ones
    only: the site documents walker, not the plugins installed where it happens to be built.
    """
    from walker.cli import args, build_parser

    listed = args._names
    args._names = lambda registry: ", ".join(e.name for e in registry.entries()
                                              if e.origin == "bundled")
    try:
        parser = build_parser()
    finally:
        args._names = listed
    [sub] = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(sub.choices)


def _option_value(action: argparse.Action) -> str:
    if not action.option_strings:
        name = action.metavar or action.dest
        return f"`{name}`" + (" …" if action.nargs in ("+", "*") else "")
    if action.nargs == 0:
        return "(a flag)"
    if action.choices:
        return " \\| ".join(f"`{c}`" for c in action.choices)
    return f"`{action.metavar or action.dest.upper()}`"


def cli_section(name: str) -> str:
    """Usage and option table of ``walker NAME``, generated from the parser."""
    parsers = commands()
    if name not in parsers:
        raise DocsError(f"walker:cli {name}: no command {name!r} (commands: {', '.join(parsers)})")
    p = parsers[name]
    formatter = p._get_formatter()
    columns = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "82"  # argparse wraps the usage at the terminal's width
    try:
        usage = p.format_usage().strip()
    finally:
        if columns is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = columns
    rows = ["| option | value | default | what |", "|---|---|---|---|"]
    for a in p._actions:
        if isinstance(a, argparse._HelpAction):
            continue
        text = formatter._expand_help(a) if a.help else ""
        if a.required or (not a.option_strings and a.nargs not in ("?", "*")):
            default = "required"
        elif a.nargs == 0 or a.default in (None, [], argparse.SUPPRESS):
            default = ""
        else:
            default = f"`{a.default}`"
        if isinstance(a, argparse._AppendAction) and "repeatable" not in text:
            text += " (repeatable)"
        opts = ", ".join(f"`{o}`" for o in a.option_strings) or "(positional)"
        rows.append(f"| {opts} | {_option_value(a)} | {default} | {_cell(text)} |")
    return "\n".join([f"{p.description}", "", "```text", usage, "```", "", *rows])


# --- expanding a page ----------------------------------------------------------------------------
def include(path: str) -> str:
    """A Markdown file of the repository (e.g. ``media/paper/paper.md``) to be shown inside a
    page: without its title, its other headings three levels down."""
    file = REPO / path
    if not file.is_file():
        raise DocsError(f"walker:include {path}: no such file in the repository")
    lines = file.read_text(encoding="utf-8").splitlines()
    if lines and lines[0].startswith("# "):
        lines = lines[1:]
    return "\n".join("###" + line if re.match(r"^#{1,3} ", line) else line for line in lines)


def expand(markdown: str, src_uri: str) -> str:
    """The page's Markdown with its ``walker:`` lines expanded (see the module notes)."""
    markdown = _INCLUDE.sub(lambda m: include(m.group(1)), markdown)
    markdown = _generated_sections(markdown, src_uri)
    if src_uri == "metrics.md":
        markdown = columns_table(markdown)
    if src_uri in ("controllers.md", "resets.md"):
        markdown = overview(markdown, "controller" if src_uri == "controllers.md" else "reset")
    markdown = _PATHS.sub(lambda m: paths_table(), markdown)
    markdown = _PARAMS.sub(lambda m: params_table(m.group(1), m.group(2)), markdown)
    markdown = _CLI.sub(lambda m: cli_section(m.group(1)), markdown)
    return _rewrite_media_links(markdown, src_uri)


def missing_sections(markdown: str, src_uri: str) -> list[str]:
    """What a page lacks: a bundled controller, policy or command without its line (its section
    is then generated, :func:`expand`)."""
    if src_uri == "controllers.md":
        have = {m.group(2) for m in _PARAMS.finditer(markdown) if m.group(1) == "controller"}
        return [f"controller {n}" for n in bundled("controller") if n not in have]
    if src_uri == "resets.md":
        have = {m.group(2) for m in _PARAMS.finditer(markdown) if m.group(1) == "reset"}
        return [f"reset policy {n}" for n in bundled("reset") if n not in have]
    if src_uri == "cli.md":
        have = {m.group(1) for m in _CLI.finditer(markdown)}
        return [f"command {n}" for n in commands() if n not in have]
    return []


def _rewrite_media_links(markdown: str, src_uri: str) -> str:
    page_dir = posixpath.dirname(src_uri)

    def fix(m: re.Match) -> str:
        target = m.group(2)
        if "://" in target or target.startswith(("#", "/")):
            return m.group(0)
        path = posixpath.normpath(posixpath.join(page_dir, target))
        if not path.startswith("../media/"):
            return m.group(0)
        return m.group(1) + posixpath.relpath(path[3:], page_dir or ".") + m.group(3)

    return _LINK.sub(fix, markdown)


def media_files(docs_dir: Path | None = None) -> list[Path]:
    """The pictures of the repository's ``media/`` that some page links to (the site carries
    only those: ``media/`` also holds large GIFs that no page shows)."""
    docs_dir = Path(docs_dir) if docs_dir else REPO / "docs"
    found = set()
    for page in docs_dir.rglob("*.md"):
        src = page.relative_to(docs_dir).as_posix()
        for m in _LINK.finditer(page.read_text(encoding="utf-8")):
            path = posixpath.normpath(posixpath.join(posixpath.dirname(src), m.group(2)))
            if path.startswith("../media/") and path.endswith(MEDIA_SUFFIXES):
                found.add(REPO / path[3:])
    return sorted(p for p in found if p.is_file())


# --- mkdocs events -------------------------------------------------------------------------------
def on_files(files, config):
    from mkdocs.structure.files import File

    for path in media_files(Path(config["docs_dir"])):
        files.append(File(path.relative_to(REPO).as_posix(), src_dir=str(REPO),
                          dest_dir=config["site_dir"], use_directory_urls=config["use_directory_urls"]))
    return files


def on_page_markdown(markdown, page, config, files):
    import logging

    from mkdocs.exceptions import PluginError

    src = page.file.src_uri
    try:
        STAND_INS.clear()
        out = expand(markdown, src)
    except DocsError as e:
        raise PluginError(str(e)) from None
    log = logging.getLogger("mkdocs.hooks.walker_docs")
    for note in STAND_INS:  # info, not a warning: --strict must not fail on code a page lags
        log.info("%s (write the page's own text for it)", note)
    return out
