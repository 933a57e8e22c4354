"""The documentation works: the tutorials' code runs and prints what the pages say, every page is
in the site's navigation, every link between the pages resolves, and the generated reference
tables cover the code.

**Tutorials** (``docs/tutorials/*.md``). The fenced code blocks of each page run in order, in a
fresh temporary folder that stands in for the repository's root (``worlds/``, ``docs/`` and
``media/`` are links to the repository's), with the page's own namespace for Python:

* ```` ```console ````: each ``$ COMMAND`` line runs with bash; it must exit 0 and print (stdout
  and stderr together) the lines that follow it, where ``...`` stands for any text (doctest's
  ELLIPSIS). These are the outputs the pages show, so their numbers are what walker prints;
* ```` ```bash ````: the block runs with ``bash -euo pipefail``; it must exit 0;
* ```` ```python ````: executed (``exec``) in the page's namespace, in that folder, which is
  first on ``sys.path`` (as for Python started there);
* ```` ```pycon ````: a doctest in the same namespace (ELLIPSIS and NORMALIZE_WHITESPACE);
* a block with ``title="NAME"`` is a file: written to ``NAME`` in the folder, or, when ``NAME``
  starts with ``docs/``, required to be identical to that file of the repository;
* ```` ```text ```` blocks are illustrations (a sketch, an excerpt) and are not run. A block of
  any other language is an error.

A block is skipped only after a visible marker line ``<!-- test: skip REASON -->`` right before
it; a page that needs an optional package says so on a line ``<!-- test: needs MODULE: REASON
-->`` and is skipped, with that reason, when MODULE cannot be imported (``.ci/run`` installs the
docs extra and the tutorial's plugin and runs the tutorials again with ``WALKER_DOCS_PASS=needs``,
which runs only the pages with such a line, so CI runs every page, each once).

``python tests/test_docs.py docs/tutorials/<page>.md`` runs a page and prints what each command
and doctest really printed, to paste into the page after a change of results.
"""

from __future__ import annotations

import doctest
import importlib.util
import os
import re
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
TUTORIALS = sorted((DOCS / "tutorials").glob("*.md"))
NOT_PAGES = ("hooks", "examples")  # mkdocs.yml's exclude_docs: the site's hooks, a plugin package
LINKED = ("worlds", "docs", "media")
TIMEOUT_S = 600

FENCE = re.compile(r"^(?P<indent>[ \t]*)(?P<fence>`{3,}|~{3,})\s*(?P<lang>[\w+-]*)(?P<attrs>.*)$")
ATTR = re.compile(r'(\w+)="([^"]*)"')
SKIP = re.compile(r"^<!-- test: skip (?P<reason>\S.*?) -->$")
NEEDS = re.compile(r"^<!-- test: needs (?P<module>[\w.]+): (?P<reason>\S.*?) -->$")
RUN_LANGS = ("console", "bash", "python", "pycon")
TEXT_LANGS = ("text",)


@dataclass
class Block:
    lang: str
    text: str
    line: int
    attrs: dict[str, str] = field(default_factory=dict)
    skip: str | None = None

    @property
    def where(self) -> str:
        return f"line {self.line}"


def blocks(page: Path) -> list[Block]:
    """The fenced code blocks of a Markdown page, with their skip markers."""
    lines = page.read_text(encoding="utf-8").splitlines()
    out: list[Block] = []
    i = 0
    last = ""  # the last non-blank line before the current one
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            if lines[i].strip():
                last = lines[i].strip()
            i += 1
            continue
        indent, fence = m.group("indent"), m.group("fence")
        start = i
        body = []
        i += 1
        while i < len(lines) and not (lines[i].strip() == fence and lines[i].startswith(indent)):
            line = lines[i]
            body.append(line[len(indent):] if line.startswith(indent) else line.lstrip())
            i += 1
        skip = SKIP.match(last)
        out.append(Block(lang=m.group("lang"), text="\n".join(body) + "\n", line=start + 1,
                         attrs=dict(ATTR.findall(m.group("attrs"))),
                         skip=skip.group("reason") if skip else None))
        last = lines[start].strip()
        i += 1
    return out


def needs(page: Path) -> list[tuple[str, str]]:
    """``(module, reason)`` of the page's ``<!-- test: needs ... -->`` lines."""
    return [(m.group("module"), m.group("reason"))
            for m in map(NEEDS.match, page.read_text(encoding="utf-8").splitlines()) if m]


def console_steps(block: Block) -> list[tuple[str, str]]:
    """``(command, expected output)`` of each ``$ `` line of a console block."""
    steps: list[tuple[str, list[str]]] = []
    for line in block.text.splitlines():
        if line.startswith("$ "):
            steps.append((line[2:], []))
        elif not steps:
            raise ValueError(f"{block.where}: a console block starts with '$ COMMAND'")
        else:
            steps[-1][1].append(line)
    return [(cmd, "\n".join(out).rstrip() + "\n" if out else "") for cmd, out in steps]


def _environment() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env.update(MPLBACKEND="Agg", COLUMNS="100", PYTHONUNBUFFERED="1", NO_COLOR="1")
    env.pop("FORCE_COLOR", None)
    return env


def _workdir(tmp: Path) -> Path:
    for name in LINKED:
        (tmp / name).symlink_to(REPO / name, target_is_directory=True)
    return tmp


def _run(command: str, cwd: Path, *, bash_opts: tuple[str, ...] = ()) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", *bash_opts, "-c", command], cwd=cwd, env=_environment(),
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          timeout=TIMEOUT_S, stdin=subprocess.DEVNULL)


class _Page:
    """Runs a page's blocks in order; ``show`` prints the real outputs instead of checking them."""

    def __init__(self, page: Path, cwd: Path, *, show: bool = False) -> None:
        self.page, self.cwd, self.show = page, cwd, show
        self.namespace: dict = {"__name__": f"docs_{page.stem.replace('-', '_')}"}
        self.skipped: list[str] = []

    def fail(self, block: Block, message: str) -> None:
        pytest.fail(f"{self.page.relative_to(REPO)} {block.where} ({block.lang}): {message}",
                    pytrace=False)

    def run(self) -> None:
        sys.path.insert(0, str(self.cwd))  # as for Python started in that folder
        try:
            self._run()
        finally:
            sys.path.remove(str(self.cwd))

    def _run(self) -> None:
        for block in blocks(self.page):
            if block.skip is not None:
                self.skipped.append(f"{block.where}: {block.skip}")
                continue
            if "title" in block.attrs:
                self.file(block)
            elif block.lang in TEXT_LANGS:
                continue
            elif block.lang not in RUN_LANGS:
                self.fail(block, f"a block in {block.lang or 'no language'} is neither run nor a "
                          f"file: use one of {', '.join(RUN_LANGS + TEXT_LANGS)}, give it a "
                          "title=\"FILE\", or mark it '<!-- test: skip REASON -->'")
            else:
                getattr(self, block.lang)(block)

    def file(self, block: Block) -> None:
        name = block.attrs["title"]
        if name.startswith("docs/"):
            repo_file = REPO / name
            if not repo_file.is_file():
                self.fail(block, f"{name} does not exist in the repository")
            if repo_file.read_text(encoding="utf-8") != block.text:
                self.fail(block, f"the block differs from {name}: the page must show the file "
                          "as it is")
            return
        path = self.cwd / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(block.text, encoding="utf-8")

    def console(self, block: Block) -> None:
        checker = doctest.OutputChecker()
        for command, expected in console_steps(block):
            proc = _run(command, self.cwd, bash_opts=("-o", "pipefail"))
            if self.show:
                print(f"$ {command}\n{proc.stdout}", end="" if proc.stdout.endswith("\n") else "\n")
                continue
            if proc.returncode != 0:
                self.fail(block, f"'{command}' exited with status {proc.returncode}:\n{proc.stdout}")
            if not checker.check_output(expected, proc.stdout, doctest.ELLIPSIS):
                self.fail(block, f"'{command}' printed\n{proc.stdout}\ninstead of\n{expected}")

    def bash(self, block: Block) -> None:
        proc = _run(block.text, self.cwd, bash_opts=("-euo", "pipefail"))
        if proc.returncode != 0:
            self.fail(block, f"exited with status {proc.returncode}:\n{proc.stdout}")

    def python(self, block: Block) -> None:
        old = os.getcwd()
        os.chdir(self.cwd)
        try:
            code = compile(block.text, f"{self.page.name}:{block.line}", "exec")
            exec(code, self.namespace)  # noqa: S102 - the tutorial's own code
        except Exception:  # noqa: BLE001 - reported with the block's place
            import traceback

            self.fail(block, traceback.format_exc(limit=-3))
        finally:
            os.chdir(old)

    def pycon(self, block: Block) -> None:
        parser = doctest.DocTestParser()
        test = parser.get_doctest(block.text, {}, self.page.name, str(self.page), block.line)
        test.globs = self.namespace  # DocTest copies its globals; the page shares one namespace
        flags = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
        old = os.getcwd()
        os.chdir(self.cwd)
        try:
            if self.show:
                for example in test.examples:
                    print(">>> " + example.source.rstrip().replace("\n", "\n... "))
                    exec(compile(example.source, self.page.name, "single"), self.namespace)
                return
            runner = doctest.DocTestRunner(optionflags=flags)
            report: list[str] = []
            runner.run(test, out=report.append, clear_globs=False)
        finally:
            os.chdir(old)
        if runner.failures:
            self.fail(block, "".join(report))


def _missing(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is None
    except (ImportError, ValueError):
        return True


# --- the tutorials -------------------------------------------------------------------------------
@pytest.mark.parametrize("page", TUTORIALS, ids=[p.stem for p in TUTORIALS])
def test_tutorial_runs_as_shown(page, tmp_path):
    if os.environ.get("WALKER_DOCS_PASS") == "needs" and not needs(page):
        pytest.skip(f"{page.relative_to(REPO)} needs no optional package: it ran in the first pass")
    for module, reason in needs(page):
        if _missing(module):
            pytest.skip(f"{page.relative_to(REPO)} needs {module}: {reason}")
    run = _Page(page, _workdir(tmp_path))
    run.run()
    if run.skipped:  # visible in the test report (-ra), never silent
        import warnings

        warnings.warn(f"{page.relative_to(REPO)}: skipped blocks: {'; '.join(run.skipped)}",
                      stacklevel=1)


def test_tutorials_exist_and_every_block_is_run_or_explained():
    assert {p.stem for p in TUTORIALS} >= {"own-room", "own-controller", "analysing-trials"}
    for page in TUTORIALS:
        for b in blocks(page):
            assert b.skip is None or len(b.skip) > 10, f"{page.name} {b.where}: give a reason"
            assert b.lang in RUN_LANGS + TEXT_LANGS or "title" in b.attrs or b.skip, \
                f"{page.name} {b.where}: a {b.lang!r} block that is neither run nor a file"
        assert any(b.lang in RUN_LANGS for b in blocks(page)), f"{page.name} runs nothing"


def test_block_parser_and_console_steps():
    text = ("Intro.\n\n<!-- test: skip needs a GPU cluster -->\n```bash\nrun-it\n```\n\n"
            '```yaml title="a.yaml"\nx: 1\n```\n\n```console\n$ echo hi\nhi\n$ true\n```\n')
    page = Path(os.devnull)
    import unittest.mock

    with unittest.mock.patch.object(Path, "read_text", return_value=text):
        found = blocks(page)
    assert [(b.lang, b.skip, b.attrs) for b in found] == [
        ("bash", "needs a GPU cluster", {}), ("yaml", None, {"title": "a.yaml"}),
        ("console", None, {})]
    assert console_steps(found[2]) == [("echo hi", "hi\n"), ("true", "")]


def test_the_own_room_lab_is_the_committed_one():
    """docs/tutorials/lab.yaml (used by the controller tutorial) is the world the room tutorial
    builds."""
    [lab] = [b for b in blocks(DOCS / "tutorials" / "own-room.md")
             if b.attrs.get("title") == "lab.yaml"]
    assert lab.text == (DOCS / "tutorials" / "lab.yaml").read_text(encoding="utf-8")


def test_the_study_file_example_is_valid(tmp_path):
    """The example of docs/studies.md is a valid study file (its worlds: the bundled ones)."""
    [example] = [b for b in blocks(DOCS / "studies.md") if b.lang == "yaml"]
    cwd = _workdir(tmp_path)
    (cwd / "studies").mkdir()
    (cwd / "studies" / "example.yaml").write_text(example.text, encoding="utf-8")
    proc = _run("walker validate studies/example.yaml", cwd)
    assert proc.returncode == 0 and proc.stdout == "OK studies/example.yaml\n", proc.stdout


def test_the_home_page_gives_the_readme_set_up_commands():
    """docs/index.md shows the set-up commands of the README's first section, unchanged."""
    readme = [b.text for b in blocks(REPO / "README.md") if b.lang == "bash"][:2]
    home = [b.text for b in blocks(DOCS / "index.md") if b.lang == "bash"]
    assert home == readme


# --- the site: navigation and links ------------------------------------------------------------
def _nav_pages(nav) -> list[str]:
    out = []
    for item in nav:
        value = next(iter(item.values())) if isinstance(item, dict) else item
        out += _nav_pages(value) if isinstance(value, list) else [value]
    return out


def _config() -> dict:
    return yaml.safe_load((REPO / "mkdocs.yml").read_text(encoding="utf-8"))


def _pages() -> list[str]:
    return sorted(p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md")
                  if p.relative_to(DOCS).parts[0] not in NOT_PAGES)


def test_every_page_is_in_the_nav_and_every_nav_entry_is_a_page():
    config = _config()
    nav = _nav_pages(config["nav"])
    assert len(nav) == len(set(nav)), "a page is twice in the nav"
    assert sorted(nav) == _pages(), (
        f"not in the nav: {sorted(set(_pages()) - set(nav))}; "
        f"in the nav but missing: {sorted(set(nav) - set(_pages()))}")
    excluded = config["exclude_docs"].split()
    assert sorted(e.strip("/") for e in excluded) == sorted(NOT_PAGES)


HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*$")
EXPLICIT = re.compile(r"\s*\{[^}]*#([\w-]+)[^}]*\}\s*$")
LINK = re.compile(r"(?<!`)\]\(([^)\s]+)\)")
DIRECTIVE = re.compile(r"^::: ([\w.]+)\s*$", re.M)


def slug(text: str) -> str:
    """Python-Markdown's default heading id (``markdown.extensions.toc.slugify``)."""
    import unicodedata

    text = re.sub(r"`([^`]*)`", r"\1", text)
    text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode("ascii")
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def _outside_code(page: Path) -> list[tuple[int, str]]:
    out, fence = [], None
    for n, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
        m = FENCE.match(line)
        if m:
            fence = None if fence and m.group("fence").startswith(fence) else (fence or m.group("fence"))
            continue
        if not fence:
            out.append((n, line))
    return out


def page_anchors(page: Path) -> set[str]:
    """The ids of a page's headings (explicit ``{#id}`` or the slug), and for the API page the
    objects its ``::: NAME`` directives document (mkdocstrings gives each object its path as id)."""
    seen: set[str] = set()
    for _, line in _outside_code(page):
        m = HEADING.match(line)
        if not m:
            continue
        e = EXPLICIT.search(m.group(2))
        anchor = e.group(1) if e else slug(m.group(2))
        base, k = anchor, 0
        while anchor in seen:
            k += 1
            anchor = f"{base}_{k}"
        seen.add(anchor)
    text = page.read_text(encoding="utf-8")
    seen.update(DIRECTIVE.findall(text))
    return seen


def links(page: Path) -> list[tuple[int, str]]:
    """``(line, target)`` of the relative links and images of a page, outside code."""
    out = []
    for n, line in _outside_code(page):
        for m in LINK.finditer(re.sub(r"`[^`]*`", "", line)):
            target = m.group(1)
            if not re.match(r"^[a-z]+:", target):
                out.append((n, target))
    return out


@pytest.mark.parametrize("name", _pages())
def test_links_between_pages_resolve(name):
    page = DOCS / name
    bad = []
    for n, target in links(page):
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            bad.append(f"line {n}: {target}: no such file")
            continue
        if dest.is_relative_to(DOCS):
            if dest.relative_to(DOCS).parts[0] in NOT_PAGES:
                bad.append(f"line {n}: {target}: not part of the site (exclude_docs)")
        elif not (dest.is_relative_to(REPO / "media") and dest.suffix in (".png", ".gif")):
            bad.append(f"line {n}: {target}: outside docs/, and not a picture of media/ (the "
                       "only files from outside docs/ that the site carries)")
        if anchor and dest.suffix == ".md" and anchor not in page_anchors(dest):
            bad.append(f"line {n}: {target}: no anchor #{anchor} in {dest.relative_to(REPO)}")
    assert not bad, f"docs/{name}:\n" + "\n".join(bad)


def test_docs_references_in_the_pages_resolve():
    """``docs/<page>.md#<anchor>`` written as text (as the code's docstrings do) in any page."""
    bad = []
    for name in _pages():
        for n, line in enumerate((DOCS / name).read_text(encoding="utf-8").splitlines(), 1):
            for m in re.finditer(r"\bdocs/([\w./-]+\.md)(?:#([\w-]+))?", line):
                target = DOCS / m.group(1)
                if not target.is_file():
                    bad.append(f"docs/{name}:{n}: no page docs/{m.group(1)}")
                elif m.group(2) and m.group(2) not in page_anchors(target):
                    bad.append(f"docs/{name}:{n}: no anchor #{m.group(2)} in docs/{m.group(1)}")
    assert not bad, "\n".join(bad)


# --- generated reference tables ------------------------------------------------------------------
def _hooks():
    spec = importlib.util.spec_from_file_location("walker_docs", DOCS / "hooks" / "walker_docs.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _expanded(hooks, name: str) -> str:
    """The page as the site shows it; what the hooks had to generate for it is reported as a
    warning (visible with -ra), not a failure: code merged before its page is updated keeps the
    site building and complete, and the warning says what to write."""
    import warnings

    hooks.STAND_INS.clear()
    page = hooks.expand((DOCS / name).read_text(encoding="utf-8"), name)
    if hooks.STAND_INS:
        warnings.warn(f"docs/{name}: {'; '.join(hooks.STAND_INS)}", stacklevel=2)
    return page


def _table(page: str, head: str) -> list[str]:
    return page.split(head, 1)[1].split("\n\n", 1)[0].strip("\n").splitlines()[1:]


@pytest.mark.parametrize("name,kind", [("controllers.md", "controller"), ("resets.md", "reset")])
def test_every_bundled_plugin_and_parameter_is_documented(name, kind):
    hooks = _hooks()
    page = _expanded(hooks, name)
    classes = hooks.bundled(kind)
    overview = {re.match(r"^\| `(\w+)` \|", r).group(1): r
                for r in _table(page, hooks.OVERVIEW_HEAD[kind])}
    assert sorted(overview) == sorted(classes), "the overview table lists the bundled ones"
    for cls_name, cls in classes.items():
        users = [n for n, c in hooks.bundled("controller").items() if c.default_reset == cls_name]
        last = overview[cls_name].split(" | ")[-1].rstrip("|").strip()
        if kind == "controller":
            assert last == f"`{cls.default_reset}`", cls_name
        else:
            assert last == ", ".join(f"`{n}`" for n in users), cls_name
        heading = next(h for h in re.findall(r"^## .*$", page, re.M) if f"(`{cls_name}`)" in h)
        section = page.split(heading + "\n", 1)[1].split("\n## ", 1)[0]
        if kind == "controller":
            assert f"Default reset policy: `{cls.default_reset}`" in section
        for p in cls.PARAMS.values():
            row = next((r for r in section.splitlines() if r.startswith(f"| `{p.name}` |")), None)
            assert row is not None, f"{cls_name}: parameter {p.name} not in its table"
            assert hooks._default(p.default) in row


def test_a_plugin_or_command_without_its_section_gets_one_generated():
    """What the code adds before the pages do is still on the site (from its docstring); a row
    for something that no longer exists fails."""
    hooks = _hooks()
    for name, kind in (("controllers.md", "controller"), ("resets.md", "reset")):
        text = (DOCS / name).read_text(encoding="utf-8")
        first = next(iter(hooks.bundled(kind)))
        cut = text.replace(f"<!-- walker:params {kind} {first} -->", "")
        cut = "\n".join(r for r in cut.splitlines() if not r.startswith(f"| `{first}` |"))
        hooks.STAND_INS.clear()
        page = hooks.expand(cut, name)
        assert len(hooks.STAND_INS) == 2, hooks.STAND_INS
        assert f"\n## {first} (`{first}`)\n" in page
        assert any(r.startswith(f"| `{first}` |") for r in _table(page, hooks.OVERVIEW_HEAD[kind]))
        stale = text.replace(hooks.OVERVIEW_HEAD[kind] + "\n|---|---|---|",
                             hooks.OVERVIEW_HEAD[kind] + "\n|---|---|---|\n| `gone` | x | |")
        with pytest.raises(hooks.DocsError, match="not bundled"):
            hooks.expand(stale, name)
    text = (DOCS / "cli.md").read_text(encoding="utf-8").replace("<!-- walker:cli list -->", "")
    page = hooks.expand(text, "cli.md")
    assert "\n## walker list\n" in page.rsplit("## walker plot-world", 1)[1]
    text = (DOCS / "metrics.md").read_text(encoding="utf-8")
    page = hooks.expand("\n".join(r for r in text.splitlines() if not r.startswith("| `seed` |")),
                        "metrics.md")
    assert "| `seed` | | (not described here yet" in page
    with pytest.raises(hooks.DocsError, match="does not have"):
        hooks.expand(text.replace("| `seed` |", "| `gone` | | x |\n| `seed` |"), "metrics.md")


def test_every_command_and_option_is_documented():
    hooks = _hooks()
    page = _expanded(hooks, "cli.md")
    for name, parser in hooks.commands().items():
        section = page.split(f"## walker {name}\n", 1)[1].split("\n## ", 1)[0]
        for action in parser._actions:
            for option in action.option_strings:
                if option not in ("-h", "--help"):
                    assert f"`{option}`" in section, f"walker {name} {option}"
            if not action.option_strings:
                assert f"`{action.metavar or action.dest}`" in section, f"walker {name} {action.dest}"


def test_every_path_model_and_parameter_is_documented():
    from walker.defaults import PATH_MODEL_PARAMS
    from walker.paths import PATH_MODELS

    hooks = _hooks()
    rows = _table(_expanded(hooks, "world-format.md"), "| model | key | default | values | meaning |")
    model = None
    found = set()
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split(" | ")]
        model = cells[0].strip("`") or model
        found.add((model, cells[1].strip("`")))
    for name in PATH_MODELS:
        want = {(name, p) for p in PATH_MODEL_PARAMS.get(name, {})} or {(name, "(no parameters)")}
        assert want <= found, f"path model {name}: {sorted(want - found)}"


def test_metrics_table_lists_every_trials_csv_column_in_order():
    from walker.simulation.sim import RESULT_FIELDS

    hooks = _hooks()
    text = (DOCS / "metrics.md").read_text(encoding="utf-8")
    written = re.findall(r"^\| `(\w+)` \|", text.split(hooks.COLUMNS_HEAD, 1)[1].split("\n\n", 1)[0],
                         re.M)
    assert written == [f for f in RESULT_FIELDS if f in written], "the page's rows are in file order"
    columns = [re.match(r"^\| `(\w+)` \|", r).group(1)
               for r in _table(_expanded(hooks, "metrics.md"), hooks.COLUMNS_HEAD)]
    assert tuple(columns) == RESULT_FIELDS


def test_media_links_are_rewritten_for_the_site():
    hooks = _hooks()
    text = "![a](../media/x.png) [b](../../media/paper/y.png) [c](model.md) ![d](../media/z.gif)"
    assert hooks._rewrite_media_links(text, "index.md") == \
        "![a](media/x.png) [b](../../media/paper/y.png) [c](model.md) ![d](media/z.gif)"
    assert hooks._rewrite_media_links("![b](../../media/p.png)", "tutorials/t.md") == \
        "![b](../media/p.png)"


if __name__ == "__main__":  # print what a page's commands and doctests really print
    import tempfile

    for arg in sys.argv[1:]:
        with tempfile.TemporaryDirectory() as tmp:
            _Page(Path(arg).resolve(), _workdir(Path(tmp)), show=True).run()
