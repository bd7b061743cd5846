"""A reproduction given a ``Spec`` object (issue 25): the object goes straight to the campaign, and a spec that no
file holds is kept in the folder as ``source.toml``, which the record names, so a rerun without a spec continues
with it. Only the folder is prepared here (its sweeps generated, nothing run)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers.batch_helpers import TINY
from helpers.identity import folder_snapshot

from shakerdeck.errors import UserError
from shakerdeck.reproduction.modes import QUICK
from shakerdeck.reproduction.orchestrate import SOURCE_FILE, SPEC_FILE, prepare
from shakerdeck.specification.schema import load_spec


def test_a_spec_of_a_file_prepares_the_folder_its_path_prepares(tmp_path: Path) -> None:
    prepare(tmp_path / "a" / "r", QUICK, load_spec(TINY), TINY, 1, progress=False)
    prepare(tmp_path / "b" / "r", QUICK, load_spec(TINY), str(TINY), 1, progress=False)
    a, b = folder_snapshot(tmp_path / "a" / "r", tmp_path / "a"), folder_snapshot(tmp_path / "b" / "r", tmp_path / "b")
    assert a == b and "fig3/sweep.json" in a
    assert json.loads((tmp_path / "a" / "r" / "reproduction.json").read_text())["spec_source"] == str(TINY)
    assert not (tmp_path / "a" / "r" / SOURCE_FILE).exists()


def test_a_spec_no_file_holds_is_the_folders_source_toml(tmp_path: Path) -> None:
    root = tmp_path / "r"
    spec = load_spec(TINY).with_overrides(mu=0.3, average_cycles=50)
    sweeps, _, record = prepare(root, QUICK, spec, None, 1, progress=False)
    assert record["spec_source"] == str(root / SOURCE_FILE)
    assert load_spec(root / SOURCE_FILE) == spec  # as given, before the quick mode's caps
    as_run = load_spec(root / SPEC_FILE)
    assert as_run.run.average_cycles == min(50, QUICK.caps["average_cycles"]) and as_run.material.mu == 0.3
    assert {json.loads((s.path / "sweep.json").read_text())["spec_path"] for s in sweeps.values()} == {
        str(root / SPEC_FILE)
    }
    # a rerun without a spec continues with the folder's own; another spec is refused
    again, _, _ = prepare(root, QUICK, None, None, 1, progress=False)
    assert {n: s.points for n, s in again.items()} == {n: s.points for n, s in sweeps.items()}
    with pytest.raises(UserError, match="another spec"):
        prepare(root, QUICK, spec.with_overrides(mu=0.4), None, 1, progress=False)
