"""The layered house: module sizes, ``__all__``, private names, one command table, thin shims.

The layer contracts themselves are checked by ``lint-imports`` (``make test``, configured in
``pyproject.toml``); these tests check what it cannot, and that the private-name contract it
runs does find a private use.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

from lint_private_names import private_uses

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
MODULES = sorted(p for p in SRC.rglob("*.py") if "egg-info" not in str(p))
MAX_LINES = 600


def _name(path: Path) -> str:
    rel = path.relative_to(SRC).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(SRC)))
def test_every_module_declares_all(path):
    tree = ast.parse(path.read_text())
    names = {t.id for node in tree.body if isinstance(node, (ast.Assign, ast.AnnAssign))
             for t in (node.targets if isinstance(node, ast.Assign) else [node.target])
             if isinstance(t, ast.Name)}  # fmt: skip
    assert "__all__" in names, f"{path.relative_to(ROOT)} has no __all__"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(SRC)))
def test_modules_are_at_most_600_lines(path):
    n = len(path.read_text().splitlines())
    assert n <= MAX_LINES, f"{path.relative_to(ROOT)} has {n} lines (at most {MAX_LINES})"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(SRC)))
def test_no_module_uses_another_modules_private_names(path):
    assert private_uses(_name(path), path, ("youbot_model", "control")) == []


def test_the_private_name_check_finds_each_kind_of_use(tmp_path):
    """The contract can fail: a module that uses private names in the three ways is reported."""
    bad = tmp_path / "bad.py"
    bad.write_text(
        "from youbot_model.dynamics import _vec, mass_matrix\n"
        "from youbot_model import poe\n"
        "def f(pm, q):\n"
        "    from control.core.fastpath import _ext\n"
        "    return poe._prefix_products(pm, q), _ext\n"
    )
    found = [text for _, text in private_uses("control.somewhere", bad, ("youbot_model", "control"))]
    assert found == [
        "from youbot_model.dynamics import _vec",
        "from control.core.fastpath import _ext (private module)",
        "poe._prefix_products (youbot_model.poe)",
    ]
    own = private_uses("control.core.fastpath", bad, ("youbot_model", "control"))
    assert [t for _, t in own if "_ext" in t] == []  # a package may import its own private module


def test_argparse_only_in_apps():
    for path in MODULES:
        if _name(path).startswith("control.apps"):
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])  # fmt: skip
            assert "argparse" not in names, f"{path.relative_to(ROOT)}:{node.lineno} imports argparse"


def test_tools_are_identical_shims_of_youbot_commands():
    from control.apps.cli import COMMANDS, TOOL_FILES

    shims = sorted((ROOT / "tools").glob("*.py"))
    texts = {p.read_text() for p in shims}
    assert len(texts) == 1, "tools/*.py differ"
    names = {c.NAME for c in COMMANDS}
    for p in shims:
        assert TOOL_FILES.get(p.stem, p.stem) in names, f"tools/{p.name} names no youbot command"


def test_youbot_help_lists_every_command():
    from control.apps.cli import COMMANDS

    out = subprocess.run([sys.executable, "-m", "control.apps", "--help"], capture_output=True, text=True,
                         cwd=ROOT, check=True).stdout  # fmt: skip
    for c in COMMANDS:
        assert re.search(rf"^\s+{re.escape(c.NAME)}\s", out, re.M), f"youbot --help does not list {c.NAME}"


@pytest.mark.parametrize("command", ["validate", "simulate", "play", "bench", "faults", "identify"])
def test_usage_lines_name_the_youbot_program(command, capsys):
    from control.apps.cli import main

    with pytest.raises(SystemExit) as exc:
        main([command, "--no-such-option"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"youbot {command}: error: "), err


def test_no_issue_numbers_or_outside_folders_in_code_and_docs():
    texts = [*MODULES, ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    pattern = re.compile(r"\b[Ii]ssue \d+|\.\./shared")
    hits = [f"{p.relative_to(ROOT)}:{i}" for p in texts if p.is_file()
            for i, line in enumerate(p.read_text().splitlines(), 1) if pattern.search(line)]  # fmt: skip
    assert hits == []


def test_every_public_module_has_an_api_reference_entry():
    pages = "".join(p.read_text() for p in sorted((ROOT / "docs" / "api").glob("*.md")))
    entries = set(re.findall(r"^::: ([\w.]+)$", pages, re.M))
    public = {_name(p) for p in MODULES if not any(part.startswith("_") for part in _name(p).split("."))}
    assert public - entries == set(), "modules missing from docs/api/*.md"
