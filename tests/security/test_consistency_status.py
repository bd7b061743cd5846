"""No finished work destroyed by a missing file (issue 24): a plain ``run`` refuses a folder that holds a run's
outputs but no ``status.json``; the garbled-status hint says what deleting it costs; ``status`` reads every folder
that ``run`` runs."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from shakerdeck.cli import main
from shakerdeck.deck.render import generate
from shakerdeck.errors import UserError
from shakerdeck.run.engine import run_rundir
from shakerdeck.rundir.dumps import FINAL_DUMP
from shakerdeck.rundir.status import read_status
from shakerdeck.specification.schema import load_spec

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"
DUMP = "dumps/dump.avg.bin"


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns(".run.lock"))
    return dst


@pytest.mark.parametrize("keep", ["all", "dump only", "final.dump only", "restarts only"])
def test_plain_run_without_status_refuses_a_folder_with_outputs(
    finished: Path, tmp_path: Path, keep: str, capsys: pytest.CaptureFixture[str]
) -> None:
    rundir = _copy(finished, tmp_path / "run")
    (rundir / "status.json").unlink()  # lost by an rsync filter, or deleted on the tool's hint
    if keep == "dump only":
        (rundir / FINAL_DUMP).unlink()
        shutil.rmtree(rundir / "restart")
    elif keep == "final.dump only":
        (rundir / DUMP).unlink()
        shutil.rmtree(rundir / "restart")
    elif keep == "restarts only":
        (rundir / DUMP).unlink()
        (rundir / FINAL_DUMP).unlink()
    before = {p: p.read_bytes() for p in sorted(rundir.rglob("*")) if p.is_file()}
    assert main(["run", str(rundir), "--no-progress"]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and "no status.json" in err[0], err
    assert "--resume" in err[0] and "--force" in err[0]
    after = {p: p.read_bytes() for p in sorted(rundir.rglob("*")) if p.is_file() and p.name != ".run.lock"}
    assert after == before  # nothing deleted, nothing written


def test_the_suggested_resume_keeps_the_outputs_and_force_starts_over(finished: Path, tmp_path: Path) -> None:
    rundir = _copy(finished, tmp_path / "run")
    (rundir / "status.json").unlink()
    dump = (rundir / DUMP).read_bytes()
    assert run_rundir(rundir, resume=True, progress=False).state == "done"
    assert (rundir / DUMP).read_bytes() == dump
    assert (rundir / FINAL_DUMP).read_bytes() == (finished / FINAL_DUMP).read_bytes()
    (rundir / "status.json").unlink()
    assert run_rundir(rundir, force=True, progress=False).state == "done"


def test_a_generated_folder_without_status_still_runs_plainly(tmp_path: Path) -> None:
    rundir = generate(load_spec(TINY), tmp_path / "fresh")
    assert not (rundir / "status.json").exists()
    assert run_rundir(rundir, progress=False).state == "done"


def test_garbled_status_hint_says_what_deleting_it_costs(finished: Path, tmp_path: Path) -> None:
    rundir = _copy(finished, tmp_path / "run")
    (rundir / "status.json").write_text('{"state": "do')
    with pytest.raises(UserError) as exc:
        read_status(rundir)
    msg = str(exc.value)
    assert "freshly generated" not in msg and "\n" not in msg
    assert f"shakerdeck run {rundir} --resume" in msg and "keeping the dumps" in msg
    assert "--force" in msg and "deleting the dumps, final.dump and restarts" in msg


def test_status_reads_a_folder_without_manifest_that_run_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "deck-only"
    folder.mkdir()
    (folder / "in.lammps").write_text("units lj\n")
    assert main(["status", str(folder)]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{folder.resolve()}: generated")


def test_status_of_a_missing_folder_says_so(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["status", str(tmp_path / "nonexistent")]) == 2
    err = capsys.readouterr().err
    assert "does not exist" in err and "not a sweep folder" not in err


def test_generate_force_keeps_and_names_the_users_files(
    finished: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rundir = _copy(finished, tmp_path / "run")
    (rundir / "notes.txt").write_text("what I saw\n")
    (rundir / "analysis").mkdir()
    assert main(["generate", str(TINY), "-o", str(rundir), "--force"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "kept notes.txt" in err[0], err
    assert (rundir / "notes.txt").read_text() == "what I saw\n"
    assert not (rundir / "analysis").exists()  # an analysis is shakerdeck's own: replaced, not kept
