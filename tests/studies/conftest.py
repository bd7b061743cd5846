"""Specs for the study tests: ``examples/tiny.toml`` (50 grains, 2 averaged cycles), with particle walls all the
way up where the reference engine runs too (it has no flat walls)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from helpers.batch_helpers import TINY

PARTICLE_WALLS = '[walls]\nupper = "particles"\n'


def _write_spec(folder: Path, extra: str = "", name: str = "tiny.toml") -> Path:
    path = folder / name
    path.write_text(TINY.read_text() + "\n" + extra)
    return path


@pytest.fixture
def make_spec() -> Callable[..., Path]:
    """``make_spec(folder, extra="")``: ``examples/tiny.toml`` plus ``extra`` TOML lines, written to a file."""
    return _write_spec


@pytest.fixture(scope="module")
def particle_spec(tmp_path_factory) -> Path:
    """The tiny spec with particle walls up to the lid."""
    return _write_spec(tmp_path_factory.mktemp("spec"), PARTICLE_WALLS)
