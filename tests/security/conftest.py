"""Shared fixtures of the security tests: one tiny run folder run to the end, per test module."""

from __future__ import annotations

from pathlib import Path

import pytest

from shakerdeck.deck.render import generate
from shakerdeck.run.engine import run_rundir
from shakerdeck.spec.schema import load_spec

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"


@pytest.fixture(scope="module")
def finished(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny run folder, run to the end (copy it before changing it)."""
    rundir = generate(load_spec(TINY), tmp_path_factory.mktemp("finished") / "run")
    assert run_rundir(rundir, progress=False).state == "done"
    return rundir
