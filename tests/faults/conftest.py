"""The fault suite's shared runs: one generated tiny folder (copied by each scenario) and its uninterrupted run."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.fault_harness import copy_run, make_run

from shakerdeck.run.engine import run_rundir


@pytest.fixture(scope="session")
def template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A generated, never run, tiny run folder (copy it with ``copy_run``)."""
    return make_run(tmp_path_factory.mktemp("faults-template"))


@pytest.fixture(scope="session")
def reference(template: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``template`` run once without a fault: what every recovered run must equal byte for byte."""
    ref = copy_run(template, tmp_path_factory.mktemp("faults-reference") / "run")
    assert run_rundir(ref, progress=False).state == "done"
    return ref


@pytest.fixture(scope="session")
def template_text(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``template`` with the text averaging dump (``[run] dump_format = "text"``)."""
    return make_run(tmp_path_factory.mktemp("faults-template-text"), dump_format="text")


@pytest.fixture(scope="session")
def reference_text(template_text: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``template_text`` run once without a fault."""
    ref = copy_run(template_text, tmp_path_factory.mktemp("faults-reference-text") / "run")
    assert run_rundir(ref, progress=False).state == "done"
    return ref
