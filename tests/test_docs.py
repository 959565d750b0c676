"""The documentation: README.md and the site under docs/ (mkdocs-material + mkdocstrings).

The site builds with ``mkdocs build --strict`` (every API page's module is found, every link and
anchor resolves); every fenced code block of the README and of docs/**/*.md is either run here
(```python: each block in a fresh interpreter, as written) or marked as shell or text (```bash,
```console, ```text), any other block fails; the README's own-loop example uses only public
names and prints a small final error; every relative link and image points to a file that
exists.  (The generated fault-matrix summary that docs/safety.md includes is checked by tests/test_faults.py.)
"""

from __future__ import annotations

import ast
import importlib
import math
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"
#: ``--8<-- "PATH"``: pymdownx.snippets includes PATH (relative to the checkout) into the page.
_INCLUDE = re.compile(r'^--8<-- "([^"]+)"$', re.M)
#: Generated Markdown that pages include (not pages themselves: mkdocs.yml excludes them).
SNIPPETS = sorted({(ROOT / m).resolve() for p in DOCS.rglob("*.md") for m in _INCLUDE.findall(p.read_text())})
PAGES = sorted(p for p in DOCS.rglob("*.md") if p.resolve() not in SNIPPETS)
FILES = [README, *PAGES]
#: Languages of the blocks that are shown, not run.
SHELL = ("bash", "console", "text")
#: Where the README's own-loop example may take its names from (their ``__all__``), besides numpy.
PUBLIC = ("control", "control.sim", "youbot_model")


class Block(NamedTuple):
    path: Path
    line: int  # 1-based line of the opening fence
    lang: str  # the first word of the info string ("" when there is none)
    code: str
    section: str  # the last heading above the block

    @property
    def id(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


_FENCE = re.compile(r"^(?P<indent>[ \t]*)(?P<fence>`{3,}|~{3,})(?P<info>.*)$")
_HEADING = re.compile(r"^#{1,6}\s+(.*?)\s*#*\s*$")


def _blocks(path: Path) -> list[Block]:
    """Every fenced code block of a Markdown file (CommonMark fences, also indented in lists)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    out, section, i = [], "", 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if m is None:
            h = _HEADING.match(lines[i])
            section = h.group(1) if h else section
            i += 1
            continue
        indent, fence = len(m["indent"]), m["fence"]
        info = m["info"].strip()
        start, body = i + 1, []
        i += 1
        while i < len(lines):
            close = _FENCE.match(lines[i])
            if close and close["fence"][0] == fence[0] and len(close["fence"]) >= len(fence) \
                    and not close["info"].strip():  # fmt: skip
                break
            body.append(lines[i][indent:] if lines[i][:indent].strip() == "" else lines[i])
            i += 1
        else:
            raise AssertionError(f"{path.relative_to(ROOT)}:{start}: unclosed code fence")
        lang = info.split()[0].lstrip("{.").rstrip("}").lower() if info else ""
        out.append(Block(path, start, lang, "\n".join(body) + "\n", section))
        i += 1
    return out


BLOCKS = [b for f in FILES for b in _blocks(f)]
PYTHON = [b for b in BLOCKS if b.lang == "python"]
OWN_LOOP = [b for b in PYTHON if b.path == README and "own loop" in b.section.lower()]


def _env() -> dict[str, str]:
    return {**os.environ, "NO_MKDOCS_2_WARNING": "1", "MPLBACKEND": "Agg"}


def _run_python(code: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, env=_env(), capture_output=True, text=True,
                          timeout=300)  # fmt: skip


def test_mkdocs_build_strict(tmp_path):
    site = tmp_path / "site"
    run = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(ROOT / "mkdocs.yml"),
                          "-d", str(site)], cwd=ROOT, env=_env(), capture_output=True, text=True,
                         timeout=900)  # fmt: skip
    output = (run.stdout + run.stderr).splitlines()
    problems = [line for line in output if "WARNING" in line or "ERROR" in line]
    assert run.returncode == 0, "\n".join(problems) or run.stderr[-3000:]
    assert (site / "index.html").is_file()
    for page in PAGES:  # every page is in the site (the nav omits none: validation.omitted_files)
        rel = page.relative_to(DOCS).with_suffix("")
        html = site / rel / "index.html" if rel.name != "index" else site / rel.parent / "index.html"
        assert html.is_file(), html
    api = (site / "api" / "control-core" / "index.html").read_text(encoding="utf-8")
    assert 'id="control.core.adaptive.AdaptiveController"' in api  # mkdocstrings rendered the docstrings


def test_every_code_block_is_run_or_marked_as_shell():
    assert len(PYTHON) >= 10 and any(b.path == README for b in PYTHON)
    unmarked = [f"{b.id} ({b.lang or 'no language'})" for b in BLOCKS if b.lang not in ("python", *SHELL)]
    assert not unmarked, "blocks neither run (python) nor marked as bash/console/text: " + ", ".join(unmarked)


@pytest.mark.parametrize("block", [b for b in PYTHON if b not in OWN_LOOP], ids=lambda b: b.id)
def test_python_block_runs_as_written(block, tmp_path):
    run = _run_python(block.code, tmp_path)
    assert run.returncode == 0, f"{block.id}:\n{run.stderr[-3000:]}"


def _public_names(module: str) -> set[str]:
    return set(importlib.import_module(module).__all__)


def test_readme_own_loop_example_runs_and_tracks(tmp_path):
    """The README's "use it from your own loop" example, as written: only public names (the
    ``__all__`` of control, control.sim and youbot_model, plus numpy), and it prints a finite final
    joint error below the 1e-3 rad the README states."""
    assert len(OWN_LOOP) == 1, [b.id for b in OWN_LOOP]
    block = OWN_LOOP[0]
    assert 10 <= len(block.code.strip().splitlines()) <= 30
    tree = ast.parse(block.code)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            assert node.module in PUBLIC, f"{block.id}: from {node.module} import ..."
            names = {a.name for a in node.names}
            assert names <= _public_names(node.module), (node.module, names - _public_names(node.module))
        elif isinstance(node, ast.Import):
            assert {a.name for a in node.names} <= {"numpy", *PUBLIC}, ast.dump(node)
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                and node.value.id in ("youbot_model", "control"):  # fmt: skip
            assert node.attr in _public_names(node.value.id), f"{block.id}: {node.value.id}.{node.attr}"
    run = _run_python(block.code, tmp_path)
    assert run.returncode == 0, run.stderr[-3000:]
    m = re.search(r"final joint error (\S+) rad", run.stdout)
    assert m, run.stdout
    error = float(m.group(1))
    assert math.isfinite(error) and 0.0 <= error < 1e-3, run.stdout


_LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_REF_DEF = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+\"[^\"]*\")?\s*$", re.M)
_SCHEME = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")


def _prose(path: Path) -> str:
    """The file, with its snippets included, without its fenced code blocks and inline code spans."""
    text = path.read_text(encoding="utf-8")
    text = _INCLUDE.sub(lambda m: (ROOT / m.group(1)).read_text(encoding="utf-8"), text)
    for b in _blocks(path):
        text = text.replace(b.code, "\n")
    return re.sub(r"(`+)(?:(?!\1).)+?\1", "", text, flags=re.S)


def test_every_snippet_exists_and_is_excluded_from_the_pages():
    config = (ROOT / "mkdocs.yml").read_text()
    assert SNIPPETS, "the safety page includes the generated fault-matrix summary"
    for snippet in SNIPPETS:
        assert snippet.is_file(), snippet
        assert f"  {snippet.relative_to(DOCS)}\n" in config.split("exclude_docs: |", 1)[1], snippet


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_and_images_exist(path):
    text = _prose(path)
    targets = _LINK.findall(text) + _REF_DEF.findall(text)
    missing = []
    for target in targets:
        if _SCHEME.match(target) or target.startswith("#"):
            continue  # a URL, or an anchor of this page (the strict build checks anchors)
        rel = target.split("#", 1)[0].split("?", 1)[0]
        full = (path.parent / rel).resolve()
        if not (full.exists() and full.is_relative_to(ROOT)):
            missing.append(target)
    assert not missing, f"{path.relative_to(ROOT)}: links to missing files: {missing}"


def test_readme_is_the_front_door():
    """The README stays short; the long sections live in docs/, which it links."""
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 300
    assert text.index("make demo") < text.index("## ") and text.index("make test") < text.index("## ")
    for page in ("docs/index.md", "docs/model.md", "docs/math.md", "docs/safety.md", "docs/speed.md",
                 "docs/testing.md", "docs/api/youbot_model.md"):  # fmt: skip
        assert f"]({page})" in text, page


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_issue_numbers_or_outside_folders(path):
    text = path.read_text(encoding="utf-8")
    issue = re.search(r".{0,40}\bissues?\s*#?\d+.{0,20}", text, re.I)
    assert issue is None, issue
    for up in re.findall(r"(?:\.\./)+[\w.-]*", text):  # a relative path: must stay inside the checkout
        assert (path.parent / up).resolve().is_relative_to(ROOT), f"{path.relative_to(ROOT)}: {up}"

