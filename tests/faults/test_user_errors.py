"""What the hostile user's probes found besides faults: tracebacks for user errors, specs that ``generate``
accepted but no run could hold, and misleading words. Each is one line now, naming the field or file."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers.fault_harness import TINY, assert_one_line_failure, cli, copy_run, status, tree

from shakerdeck.cli import main

SPEC_FAULTS = {
    "gamma_n = 1e300": ("[material]\ngamma_n = 1e300\n", ["gamma_n", "beyond LAMMPS's limit"]),
    "gamma_n = 1e10": ("[material]\ngamma_n = 1e10\n", ["[run] transient_cycles", "gamma_n", "2147483647"]),
    "timestep = 1e-12": ("[run]\ntimestep = 1e-12\n", ["[run] timestep", "2147483647"]),
    "frequency = 1e-9": ("[drive]\nfrequency = 1e-9\n", ["[drive] frequency = 1e-09 Hz", "2147483647"]),
    "n_grains = 1e11": ("[system]\nn_grains = 100000000000\n", ["[system] n_grains", "GiB of memory"]),
}


@pytest.mark.parametrize("case", SPEC_FAULTS)
def test_specs_no_run_can_hold_are_refused_at_generate(case: str, tmp_path: Path) -> None:
    text, needles = SPEC_FAULTS[case]
    spec = tmp_path / "spec.toml"
    spec.write_text(text)
    r = cli("generate", str(spec), "-o", str(tmp_path / "run"), timeout=60)
    assert_one_line_failure(r, 2, *needles)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml"]


@pytest.mark.parametrize(
    ("make", "needle"),
    [
        (lambda t: t / "afile" / "sub", "is a file, not a folder"),
        (lambda t: t / "afile" / "deeper" / "sub", "is a file, not a folder"),
    ],
)
def test_generate_under_a_file(make, needle: str, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    (tmp_path / "afile").write_text("x")
    r = cli("generate", str(TINY), "-o", str(make(tmp_path)))
    assert_one_line_failure(r, 2, needle)
    assert (tmp_path / "afile").read_text() == "x"


def test_spec_file_words(tmp_path: Path) -> None:
    empty = tmp_path / "empty.toml"
    empty.write_text("")
    assert_one_line_failure(cli("generate", str(empty), "-o", str(tmp_path / "r")), 2, "is empty", "paper system")
    assert_one_line_failure(
        cli("generate", str(tmp_path), "-o", str(tmp_path / "r")), 2, "is a directory, not a spec file"
    )
    assert not (tmp_path / "r").exists()


def test_run_on_a_file_or_an_empty_folder(tmp_path: Path) -> None:
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert_one_line_failure(cli("run", str(afile)), 2, "is a file, not a run directory")
    empty = tmp_path / "empty"
    empty.mkdir()
    assert_one_line_failure(cli("run", str(empty)), 2, "is not a run directory", "generate")
    assert list(empty.iterdir()) == []  # no .run.lock left behind


def test_analyze_words_for_a_done_run_without_dump_and_a_killed_run(
    reference: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """(``analyze`` in this process: its imports are paid once per session.)"""
    gone = copy_run(reference, tmp_path / "gone")
    (gone / "dumps" / "dump.avg.bin").unlink()
    assert main(["analyze", str(gone), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is gone" in err[0] and f"shakerdeck run {gone} --force" in err[0], err
    r = cli("run", str(gone), "--force", "--no-progress")  # the suggested command is accepted
    assert r.returncode == 0, r.stderr

    killed = copy_run(reference, tmp_path / "killed")
    st = status(killed)
    st["state"] = "running"  # what kill -9 leaves (nobody holds the lock)
    (killed / "status.json").write_text(json.dumps(st))
    before = tree(tmp_path, skip=killed / "analysis")
    assert main(["analyze", str(killed), "--no-progress"]) == 0
    err = capsys.readouterr().err
    warn = [ln for ln in err.splitlines() if "warning" in ln]
    assert len(warn) == 1 and "'stale'" in warn[0] and "killed or crashed" in warn[0], err
    assert tree(tmp_path, skip=killed / "analysis") == before
