"""Shared fixtures of the security tests: one tiny run folder run to the end, per test module."""

from __future__ import annotations

from pathlib import Path

import pytest

from shakerdeck.deck.render import generate
from shakerdeck.run.engine import run_rundir
from shakerdeck.specification.schema import load_spec, with_overrides

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"


@pytest.fixture(scope="module")
def finished(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny run folder, run to the end (copy it before changing it)."""
    rundir = generate(load_spec(TINY), tmp_path_factory.mktemp("finished") / "run")
    assert run_rundir(rundir, progress=False).state == "done"
    return rundir


@pytest.fixture(scope="module")
def finished_text(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``finished`` with the text averaging dump (``[run] dump_format = "text"``), for the cases that splice its
    frames as text."""
    spec = with_overrides(load_spec(TINY), {"dump_format": "text"})
    rundir = generate(spec, tmp_path_factory.mktemp("finished-text") / "run")
    assert run_rundir(rundir, progress=False).state == "done"
    return rundir
