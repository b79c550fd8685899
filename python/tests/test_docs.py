"""The documentation's Python examples run as written and print what they say: the README's
example, and the examples in the package's module docstrings."""

from __future__ import annotations

import doctest
import importlib
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def test_readme_python_example() -> None:
    text = README.read_text(encoding="utf-8")
    assert ">>> import roughplan" in text, "the README lost its Python example"
    result = doctest.testfile(str(README), module_relative=False, optionflags=FLAGS, raise_on_error=False)
    assert result.attempted >= 5
    assert result.failed == 0, f"{result.failed} of the README's examples failed (output above)"


@pytest.mark.parametrize("module", ["roughplan", "roughplan.problem", "roughplan.bench", "roughplan.progress",
                                    "roughplan.view"])
def test_module_docstring_examples(module: str) -> None:
    m = importlib.import_module(module)
    result = doctest.testmod(m, optionflags=FLAGS, raise_on_error=False)
    assert result.attempted >= 3
    assert result.failed == 0, f"{result.failed} examples of {module} failed (output above)"
