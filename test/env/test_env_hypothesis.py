"""Property tests are marked and reproducible: CI sees the same examples on every fresh clone,
and ``--hypothesis-seed=N`` still explores new ones."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from hypothesis import settings

TEST_ROOT = Path(__file__).resolve().parents[1]


def _decorator_names(fn: ast.FunctionDef) -> set[str]:
    names = set()
    for d in fn.decorator_list:
        node = d.func if isinstance(d, ast.Call) else d
        names.add(ast.unparse(node))
    return names


def hypothesis_tests() -> list[tuple[str, set[str]]]:
    out = []
    for path in sorted(TEST_ROOT.rglob("test_*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef) and node.name.startswith("test"):
                names = _decorator_names(node)
                if names & {"given", "hypothesis.given"}:
                    out.append((f"{path.relative_to(TEST_ROOT)}::{node.name}", names))
    return out


def test_every_hypothesis_test_is_marked_property():
    found = hypothesis_tests()
    assert len(found) >= 5, found  # the walk sees the known ones (properties, msgs, decisions)
    unmarked = [name for name, decorators in found if "pytest.mark.property" not in decorators]
    assert not unmarked, f"@given without @pytest.mark.property: {unmarked}"


def test_the_profile_is_reproducible_unless_a_seed_is_given(pytestconfig):
    if pytestconfig.getoption("hypothesis_profile", None) is not None:
        pytest.skip("an explicit --hypothesis-profile decides")
    explore = pytestconfig.getoption("hypothesis_seed", None) is not None
    assert settings.default.derandomize is not explore
    assert settings.default.database is None


# Created at import, as the test modules create theirs: it must carry the profile too.
MODULE_SETTINGS = settings(max_examples=5)


def test_module_level_settings_inherit_the_profile():
    assert MODULE_SETTINGS.derandomize == settings.default.derandomize
    assert MODULE_SETTINGS.database is None
