"""An import-linter contract type: no module uses another module's private (``_``) names.

``lint-imports`` (configured in ``pyproject.toml``) loads this class as the contract type
``private_names``.  For every module of the checked packages it parses the source and reports

* ``from a.b import _x`` where ``a.b`` is another module (``_x`` a function, constant or class);
* ``import a._b`` / ``from a import _b`` of a private submodule outside its parent package;
* ``m._x`` where ``m`` is a name bound to another module by an import (``from pkg import m``,
  ``import pkg.m as m``).

Imports inside functions count.  A package may import its own private submodules
(``control.core.fastpath`` → ``control.core.fastpath._ext``), and dunder names (``__version__``)
are not private.
"""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path
from typing import Any

from importlinter.application import output
from importlinter.domain import fields
from importlinter.domain.contract import Contract, ContractCheck

__all__ = ["PrivateNamesContract", "private_uses"]


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _resolve(module: str, node: ast.ImportFrom, is_package: bool) -> str:
    """The absolute module name of ``from <node.module> import ...`` inside ``module``."""
    if not node.level:
        return node.module or ""
    parts = module.split(".")
    base = parts if is_package else parts[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _inside(importer: str, package: str) -> bool:
    return importer == package or importer.startswith(package + ".")


def _owner_of_private_module(name: str) -> str | None:
    """The parent package of the innermost private component of ``name`` (None: not private)."""
    parts = name.split(".")
    for i in range(len(parts) - 1, 0, -1):
        if _private(parts[i]):
            return ".".join(parts[:i])
    return None


def _is_module(name: str, roots: tuple[str, ...]) -> bool:
    if not name.startswith(roots):
        return False
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def private_uses(module: str, path: Path, roots: tuple[str, ...]) -> list[tuple[int, str]]:
    """(line, text) of every use of another module's private name in ``module`` (file ``path``)."""
    tree = ast.parse(path.read_text(), str(path))
    is_package = path.name == "__init__.py"
    found: list[tuple[int, str]] = []
    module_aliases: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                owner = _owner_of_private_module(a.name)
                if owner is not None and not _inside(module, owner):
                    found.append((node.lineno, f"import {a.name}"))
                if a.asname and _is_module(a.name, roots):
                    module_aliases[a.asname] = a.name
        elif isinstance(node, ast.ImportFrom):
            source = _resolve(module, node, is_package)
            if not source.startswith(roots):
                continue
            for a in node.names:
                target = f"{source}.{a.name}"
                if _private(a.name):
                    if _is_module(target, roots):
                        if not _inside(module, source):
                            found.append((node.lineno, f"from {source} import {a.name} (private module)"))
                    elif source != module:
                        found.append((node.lineno, f"from {source} import {a.name}"))
                elif _is_module(target, roots):
                    module_aliases[a.asname or a.name] = target
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and _private(node.attr) and isinstance(node.value, ast.Name)
                and node.value.id in module_aliases):  # fmt: skip
            target = module_aliases[node.value.id]
            own_submodule = _is_module(f"{target}.{node.attr}", roots) and _inside(module, target)
            if target != module and not own_submodule:
                found.append((node.lineno, f"{node.value.id}.{node.attr} ({target})"))
    return sorted(set(found))


class PrivateNamesContract(Contract):
    """No module of ``containers`` uses a private name of another module (module docstring)."""

    type_name = "private_names"
    containers = fields.ListField(subfield=fields.StringField())

    def check(self, graph: Any, verbose: bool, **kwargs: Any) -> ContractCheck:
        roots = tuple(str(c) for c in self.containers)  # type: ignore[attr-defined]
        broken: list[str] = []
        for module in sorted(graph.modules):
            if not module.startswith(roots):
                continue
            spec = importlib.util.find_spec(module)
            if spec is None or not spec.origin or not spec.origin.endswith(".py"):
                continue
            for line, text in private_uses(module, Path(spec.origin), roots):
                broken.append(f"{module}:{line}: {text}")
        return ContractCheck(kept=not broken, metadata={"broken": broken})

    def render_broken_contract(self, check: ContractCheck) -> None:
        output.print_error("Private names used outside their module:", bold=False)
        output.new_line()
        for line in check.metadata["broken"]:
            output.print_error(f"- {line}", bold=False)
        output.new_line()
