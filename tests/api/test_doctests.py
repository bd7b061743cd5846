"""The Examples sections of the public API's docstrings run as doctests, so they show what the code does today."""

from __future__ import annotations

import doctest
import inspect

import pytest
from helpers.public_api import public_members

from shakerdeck.api import _wording

FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _documented() -> list[tuple[str, object]]:
    """Every public name, and every public method and property of the public classes, unwrapped (``api_call``
    wraps them, and doctest's finder would take a wrapper for another module's function)."""
    return [("_wording.pythonic", _wording.pythonic), *public_members()]


def _tests() -> list[doctest.DocTest]:
    finder = doctest.DocTestFinder(recurse=False)
    tests = []
    for name, obj in _documented():
        target = inspect.unwrap(obj) if callable(obj) else obj
        globs = dict(getattr(target, "__globals__", {}))  # its module's names (examples import shakerdeck themselves)
        tests += [t for t in finder.find(target, name, module=False, globs=globs) if t.examples]
    return tests


TESTS = _tests()


def test_the_main_api_has_examples():
    names = {t.name for t in TESTS}
    assert {
        "load_spec",
        "Spec.with_overrides",
        "generate",
        "RunFolder.analyze",
        "sweep",
        "lint",
        "plugin_path",
    } <= names, names


@pytest.mark.parametrize("test", TESTS, ids=[t.name for t in TESTS])
def test_docstring_examples(test):
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    report: list[str] = []
    result = runner.run(test, out=report.append)
    assert result.failed == 0, "".join(report)
