"""``youbot docs``: the one writer of docs/results/, each result replaced whole or not at all."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from control.apps import docs
from control.apps.cli import main


def test_validate_result_is_the_validate_command_output(tmp_path, capsys):
    assert main(["docs", "--only", "validate", "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["validate.json", "validate.txt"]
    capsys.readouterr()
    assert main(["validate", "--json", str(tmp_path / "again.json")]) == 0
    assert (tmp_path / "validate.txt").read_text() == capsys.readouterr().out
    doc = json.loads((tmp_path / "validate.json").read_text())
    assert doc["passed"] is True and len(doc["models"]) == 6  # 3 bases × 2 parameter sets


def test_an_interrupted_recipe_leaves_the_previous_results(tmp_path):
    (tmp_path / "validate.txt").write_text("previous\n")
    calls = []

    def interrupted(argv):
        calls.append(argv)
        print("half a table")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        docs.regenerate("validate", tmp_path, interrupted)
    assert calls and calls[0][0] == "validate"
    assert (tmp_path / "validate.txt").read_text() == "previous\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["validate.txt"]  # no temporary folder left


def test_a_failing_command_is_reported_and_a_user_error_writes_nothing(tmp_path, capsys):
    def fails(argv):
        print("a table with a FAIL row")
        Path(argv[argv.index("--json") + 1]).write_text("{}")
        return 1

    def refuses(argv):
        return 2

    assert docs.regenerate("validate", tmp_path / "a", fails) == 1
    assert (tmp_path / "a" / "validate.txt").read_text() == "a table with a FAIL row\n"
    assert docs.regenerate("validate", tmp_path / "b", refuses) == 2
    assert list((tmp_path / "b").iterdir()) == []


def test_a_recipe_that_writes_no_file_replaces_nothing(tmp_path):
    from youbot_model.exceptions import YoubotError

    (tmp_path / "validate.json").write_text("previous")
    with pytest.raises(YoubotError, match=r"wrote no validate\.json"):
        docs.regenerate("validate", tmp_path, lambda argv: 0)
    assert (tmp_path / "validate.json").read_text() == "previous"


def test_every_recipe_names_youbot_commands_and_its_files():
    from control.apps.cli import COMMANDS

    names = {c.NAME for c in COMMANDS}
    for name, recipe in docs.RECIPES.items():
        assert recipe.keep, name
        for argv in recipe.commands:
            assert argv[0] in names, (name, argv)
