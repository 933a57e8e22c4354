"""Every citation resolves for a reader of the repository.

A comment, docstring, parameter ``cite``, world-file header or Markdown page cites the paper (a
section by its title), a public source (a repository with commit and file, a DOI) or a section of
walker's own ``docs/`` (docs/model.md#sources lists the short forms). This module checks that:

(a) no tracked text file (``*.py``, ``*.md``, ``*.yaml``, ``*.toml``) cites a document that is not
    part of the repository: the developers' private notes (numbered sections of their "ref",
    "base", "resets", "openrdw", "spec" and style notes, their file names and folder) or an
    "issue N" of a tracker;
(b) every ``docs/<page>.md#<anchor>`` referenced anywhere (code, docs, cite fields), and every relative
    Markdown link between the pages of ``docs/``, names a page and an anchor that exist;
(c) every parameter (a ``Param(...)`` of :mod:`walker.params` in walker's or the controllers' sources)
    has a non-empty ``cite``, itself free of the forms of (a) and of broken docs anchors.

Anchor convention (what mkdocs with the ``attr_list`` and ``toc`` extensions renders): a heading
ending in ``{#id}`` has the anchor ``id``; any other heading has its default slug (Python-Markdown's
``slugify``: ASCII-folded, punctuation removed, lower case, runs of spaces and hyphens turned into
one hyphen; repeated slugs get ``_1``, ``_2``, ...). The headings of docs/model.md and
docs/differences.md below the title all carry an explicit ``{#id}``, so that their anchors stay
stable when the wording changes.

The patterns are assembled from pieces so that this file does not match them itself.
"""

from __future__ import annotations

import ast
import re
import subprocess
import unicodedata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
TEXT_SUFFIXES = (".py", ".md", ".yaml", ".yml", ".toml")
STABLE_PAGES = ("model.md", "differences.md")

_SECT = "\u00a7"
_NOTE_PREFIXES = "|".join(("ref", "base", "resets", "open" + "rdw", "STY" + "LE", "spec"))
FORBIDDEN = {
    "a numbered section of the private notes": re.compile(
        r"\b(?:" + _NOTE_PREFIXES + r")\s*" + _SECT),
    "a numbered section sign (cite the paper's sections by title)": re.compile(_SECT + r"\s*\d"),
    "the private notes' folder": re.compile("shared" + r"/(?:spec|paper)"),
    "a path outside the repository": re.compile(r"\.\./" + "shared"),
    "a private note by file name": re.compile(
        r"(?:reference-" + "simulator|baselines\\.md|resets-apf-" + "s2c|openrdw\\.md|robust-"
        + "statistics|STY" + r"LE\.md|DES" + r"IGN\.md|\bDES" + r"IGN\b)"),
    "an issue number": re.compile(r"\biss" + r"ues?\s+#?\d+", re.IGNORECASE),
}

DOC_REF = re.compile(r"docs/([A-Za-z0-9_./-]+\.md)(?:#([A-Za-z0-9_-]+))?")
MD_LINK = re.compile(r"\]\(([A-Za-z0-9_./-]*\.md)?(?:#([A-Za-z0-9_-]+))?\)")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
ATTR_ID = re.compile(r"\s*\{:?\s*[^}]*?#([A-Za-z0-9_-]+)[^}]*\}\s*$")


def _text_files() -> list[Path]:
    """Tracked (and new, not ignored) text files; a walk of the tree without git."""
    try:
        out = subprocess.run(
            ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
            cwd=ROOT, capture_output=True, check=True,
        ).stdout.decode()
        files = [ROOT / name for name in out.split("\0") if name]
    except (OSError, subprocess.CalledProcessError):
        skip = {".git", ".venv", "node_modules", "__pycache__", "runs"}
        files = [p for p in ROOT.rglob("*") if not skip.intersection(p.relative_to(ROOT).parts)]
    return sorted(p for p in files if p.suffix in TEXT_SUFFIXES and p.is_file())


def slugify(text: str) -> str:
    """Python-Markdown's default heading slug (``markdown.extensions.toc.slugify``)."""
    text = re.sub(r"`([^`]*)`", r"\1", text)
    text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode("ascii")
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def headings(page: Path) -> list[tuple[int, str, str | None]]:
    """``(level, text, explicit id or None)`` of every heading outside fenced code blocks."""
    found = []
    fence = None
    for line in page.read_text(encoding="utf-8").splitlines():
        stripped = line.lstrip()
        if stripped.startswith(("```", "~~~")):
            mark = stripped[:3]
            fence = None if fence == mark else (fence or mark)
            continue
        if fence:
            continue
        m = HEADING.match(line)
        if not m:
            continue
        text = m.group(2)
        a = ATTR_ID.search(text)
        if a:
            found.append((len(m.group(1)), text[: a.start()].strip(), a.group(1)))
        else:
            found.append((len(m.group(1)), text, None))
    return found


def anchors(page: Path) -> set[str]:
    """The anchors a page renders, by the convention of the module docstring."""
    seen: set[str] = set()
    for _, text, explicit in headings(page):
        anchor = explicit or slugify(text)
        base, k = anchor, 0
        while anchor in seen:
            k += 1
            anchor = f"{base}_{k}"
        seen.add(anchor)
    return seen


def _doc_refs(path: Path, text: str) -> list[tuple[int, Path, str | None]]:
    """``(line, page, anchor)`` of every reference to a page of docs/ in ``text``."""
    refs = []
    for lineno, line in enumerate(text.splitlines(), 1):
        for m in DOC_REF.finditer(line):
            refs.append((lineno, ROOT / "docs" / m.group(1), m.group(2)))
        if path.suffix == ".md" and path.parent == DOCS:
            for m in MD_LINK.finditer(line):
                page = path.parent / m.group(1) if m.group(1) else path
                if m.group(1) and m.group(1).startswith(("http", "../")):
                    continue
                if m.group(1) or m.group(2):
                    refs.append((lineno, page, m.group(2)))
    return refs


def _bad_refs(label: str, refs, cache: dict[Path, set[str]]) -> list[str]:
    bad = []
    for lineno, page, anchor in refs:
        where = f"{label}:{lineno}" if lineno else label
        if not page.is_file():
            bad.append(f"{where}: no page {page.relative_to(ROOT)}")
            continue
        if anchor is None:
            continue
        if page not in cache:
            cache[page] = anchors(page)
        if anchor not in cache[page]:
            bad.append(f"{where}: no anchor #{anchor} in {page.relative_to(ROOT)}")
    return bad


def _param_calls():
    """``(file:line, name, cite, doc)`` of every ``Param(...)`` call in walker's and the controllers'
    sources. Read from the files of this checkout (not from imported modules, which an editable
    install may map to another checkout); adjacent string literals are joined as Python does."""
    found = []
    for base in (ROOT / "walker", ROOT / "controllers"):
        for path in sorted(base.rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
            for node in ast.walk(tree):
                if not isinstance(node, ast.Call):
                    continue
                f = node.func
                if not ((isinstance(f, ast.Name) and f.id == "Param")
                        or (isinstance(f, ast.Attribute) and f.attr == "Param")):
                    continue
                kw = {k.arg: k.value for k in node.keywords if k.arg}
                name = kw.get("name")
                name = name.value if isinstance(name, ast.Constant) else "?"
                cite = kw.get("cite")
                doc = kw.get("doc")
                where = f"{path.relative_to(ROOT)}:{node.lineno}"
                found.append((where, name,
                              cite.value if isinstance(cite, ast.Constant) else cite,
                              doc.value if isinstance(doc, ast.Constant) else ""))
    return found


def test_patterns_catch_the_old_forms():
    """The forbidden patterns match what they are meant to match (assembled here from pieces)."""
    samples = [
        "ref " + _SECT + "6.1", "(base " + _SECT + "4.2 step 4)", "resets " + _SECT + "1.1",
        "open" + "rdw " + _SECT + "3.1", "STY" + "LE " + _SECT + "6.13", "spec " + _SECT + "5",
        "paper " + _SECT + "4.3", "shared" + "/specs/x.md", "../" + "shared", "iss" + "ue 7",
        "resets-apf-" + "s2c.md", "DES" + "IGN \"Extension points\"",
    ]
    for s in samples:
        assert any(p.search(s) for p in FORBIDDEN.values()), s
    for s in ('paper ' + _SECT + '"Simulated Environment"', "docs/model.md#r2fd",
              "pasumi@c942b8e src/s2c.cpp", "doi:10.1109/TVCG.2021.3106432"):
        assert not any(p.search(s) for p in FORBIDDEN.values()), s


def test_slugs_follow_python_markdown():
    assert slugify("Contact: the body or its centre") == "contact-the-body-or-its-centre"
    assert slugify("Metrics: `trials.csv`") == "metrics-trialscsv"
    assert slugify("The 2:1 turn") == "the-21-turn"


def test_no_citation_of_documents_outside_the_repository():
    bad = []
    for path in _text_files():
        rel = path.relative_to(ROOT)
        for lineno, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for what, pattern in FORBIDDEN.items():
                m = pattern.search(line)
                if m:
                    bad.append(f"{rel}:{lineno}: {what}: {m.group(0)!r}")
    assert not bad, "citations of documents outside the repository:\n" + "\n".join(bad)


def test_doc_anchors_exist():
    cache: dict[Path, set[str]] = {}
    bad = []
    for path in _text_files():
        text = path.read_text(encoding="utf-8")
        bad += _bad_refs(str(path.relative_to(ROOT)), _doc_refs(path, text), cache)
    assert not bad, "references to missing docs pages or anchors:\n" + "\n".join(bad)


@pytest.mark.parametrize("name", STABLE_PAGES)
def test_stable_pages_have_explicit_anchors(name):
    page = DOCS / name
    missing = [text for level, text, explicit in headings(page) if level > 1 and explicit is None]
    assert not missing, f"docs/{name}: headings without an explicit {{#anchor}}: {missing}"
    ids = [explicit for _, _, explicit in headings(page) if explicit]
    assert len(ids) == len(set(ids)), f"docs/{name}: repeated anchors"


def test_param_cites():
    params = _param_calls()
    assert len(params) > 50  # the tables were found
    cache: dict[Path, set[str]] = {}
    bad = []
    for where, name, cite, doc in params:
        label = f"{where} Param {name!r}"
        if cite is None or (isinstance(cite, str) and not cite.strip()):
            bad.append(f"{label}: empty cite")
            continue
        if not isinstance(cite, str):
            bad.append(f"{label}: cite is not a string literal")
            continue
        for text in (cite, doc):
            for what, pattern in FORBIDDEN.items():
                m = pattern.search(text)
                if m:
                    bad.append(f"{label}: {what}: {m.group(0)!r}")
            refs = [(0, ROOT / "docs" / m.group(1), m.group(2)) for m in DOC_REF.finditer(text)]
            bad += _bad_refs(label, refs, cache)
    assert not bad, "parameter citations:\n" + "\n".join(sorted(set(bad)))
