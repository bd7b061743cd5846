"""The version has one source, ``pyproject.toml``'s ``[project] version``: the package reads it from the installed
distribution's metadata (from ``pyproject.toml`` itself in a source tree that was never installed)."""

from __future__ import annotations

import importlib.metadata
import re
import tomllib
from pathlib import Path

import pytest

import shakerdeck

REPO = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["version"]


def test_the_package_version_is_the_distributions() -> None:
    assert shakerdeck.__version__ == importlib.metadata.version("shakerdeck") == PYPROJECT


def test_an_uninstalled_source_tree_reads_pyproject(monkeypatch: pytest.MonkeyPatch) -> None:
    def missing(name: str) -> str:
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(shakerdeck._metadata, "version", missing)
    assert shakerdeck._version() == PYPROJECT


def test_the_citation_names_the_same_version() -> None:
    """``CITATION.cff`` cannot read ``pyproject.toml``: it is held to it here."""
    found = re.search(r"^version:\s*(\S+)\s*$", (REPO / "CITATION.cff").read_text(), re.MULTILINE)
    assert found and found.group(1) == PYPROJECT
