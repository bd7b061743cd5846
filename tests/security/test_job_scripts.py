"""Job scripts run no part of a folder name or a scheduler option: paths quoted in every shell line, directive
paths and --partition/--account checked (one line), the report job of `reproduce` too."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from helpers.batch_helpers import assert_one_line_error, cli, standin_sweep

from shakerdeck.campaigns.batch import submit
from shakerdeck.errors import UserError
from shakerdeck.reproduction.modes import QUICK
from shakerdeck.reproduction.orchestrate import Options, _report_job

SUBSTITUTION = "sw$(touch${IFS}PWNED)`touch${IFS}PWNED2`"
TASK_VAR = {"slurm": "SLURM_ARRAY_TASK_ID", "pbs": "PBS_ARRAY_INDEX"}


def scripts_of(sweep_path: Path) -> list[Path]:
    return sorted((sweep_path / "batch").glob("*.sh")) if (sweep_path / "batch").is_dir() else []


@pytest.mark.parametrize("scheduler", ["slurm", "pbs"])
def test_command_substitution_in_the_sweep_folder_never_runs(tmp_path: Path, scheduler: str) -> None:
    sweep = standin_sweep(tmp_path / SUBSTITUTION, 2)
    submit(sweep, scheduler=scheduler, dry_run=True, then_analyze=True, runner=["/bin/echo", "RUNNER"])
    scripts = scripts_of(sweep.path)
    assert len(scripts) == 2
    for script in scripts:
        subprocess.run(["bash", "-n", str(script)], check=True)
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    # an array task with no line in the tasks file takes the branch that echoes the tasks file's name
    array = sweep.path / "batch" / f"{scheduler}-001.sh"
    r = subprocess.run(
        ["bash", str(array)],
        cwd=cwd,
        capture_output=True,
        text=True,
        check=False,
        env={**os.environ, TASK_VAR[scheduler]: "99"},
    )
    assert r.returncode == 2, r.stderr
    log = "".join(p.read_text() for p in (sweep.path / "batch" / "logs").glob("*"))
    tasks = str(sweep.path / "batch" / f"{scheduler}-001.tasks")
    assert f"in {tasks}" in r.stderr + log
    # a task that exists: the runner gets the run folder's name verbatim
    r = subprocess.run(
        ["bash", str(array)],
        cwd=cwd,
        capture_output=True,
        text=True,
        check=False,
        env={**os.environ, TASK_VAR[scheduler]: "1"},
    )
    assert r.returncode == 0, r.stderr
    out = r.stdout + "".join(p.read_text() for p in (sweep.path / "batch" / "logs").glob("*"))
    assert f"RUNNER run {sweep.rundir(sweep.points[1])} --no-progress" in out
    analyze = sweep.path / "batch" / f"{scheduler}-001-analyze.sh"
    r = subprocess.run(["bash", str(analyze)], cwd=cwd, capture_output=True, text=True, check=False)
    assert r.returncode == 0 and f"RUNNER analyze {sweep.path} --no-progress" in r.stdout, r.stderr
    assert list(tmp_path.rglob("PWNED*")) == []


@pytest.mark.parametrize("scheduler", ["slurm", "pbs"])
@pytest.mark.parametrize(
    "name",
    ["sw'q", 'sw"q', "sw\\q", "sw#q", "sw\nq", "sw\rq", "sw q"],
    ids=["single-quote", "double-quote", "backslash", "hash", "newline", "cr", "space"],
)
def test_a_sweep_folder_a_directive_cannot_hold_is_refused(tmp_path: Path, scheduler: str, name: str) -> None:
    sweep = standin_sweep(tmp_path / name, 2)
    r = cli("submit", str(sweep.path), "--scheduler", scheduler, "--dry-run")
    assert_one_line_error(r, "the sweep folder", "#SBATCH/#PBS")
    assert scripts_of(sweep.path) == []


BAD_OPTIONS = ["p\ntouch X", "p;touch X", "p&&touch X", 'p"x', "p'x", "p x", "$(touch X)", "p\r", "p#x", ""]


@pytest.mark.parametrize("scheduler", ["slurm", "pbs"])
@pytest.mark.parametrize("flag", ["--partition", "--account"])
@pytest.mark.parametrize("value", BAD_OPTIONS, ids=lambda v: repr(v))
def test_scheduler_options_are_checked_like_time(tmp_path: Path, scheduler: str, flag: str, value: str) -> None:
    sweep = standin_sweep(tmp_path / "s", 2)
    with pytest.raises(UserError) as err:
        submit(sweep, scheduler=scheduler, dry_run=True, **{flag[2:]: value})
    assert flag in str(err.value) and not any(c in str(err.value) for c in "\n\r"), str(err.value)
    assert scripts_of(sweep.path) == []


@pytest.mark.parametrize("scheduler", ["slurm", "pbs"])
def test_cli_partition_with_a_newline_is_one_line(tmp_path: Path, scheduler: str) -> None:
    sweep = standin_sweep(tmp_path / "s", 2)
    r = cli("submit", str(sweep.path), "--scheduler", scheduler, "--dry-run", "--partition", "p\ntouch X")
    assert_one_line_error(r, "--partition")
    assert scripts_of(sweep.path) == []


@pytest.mark.parametrize("value", ["debug", "gpu,cpu", "proj-42_a.b", "workq@server1", "p+q"])
def test_ordinary_names_still_pass(tmp_path: Path, value: str) -> None:
    sweep = standin_sweep(tmp_path / "s", 1)
    submit(sweep, scheduler="slurm", dry_run=True, partition=value, account=value)
    text = (sweep.path / "batch" / "slurm-001.sh").read_text()
    assert f"#SBATCH --partition={value}\n" in text and f"#SBATCH --account={value}\n" in text


def test_api_refuses_a_newline_in_the_account(tmp_path: Path) -> None:
    sweep = standin_sweep(tmp_path / "s", 1)
    with pytest.raises(UserError, match="--account"):
        submit(sweep, scheduler="pbs", dry_run=True, account="a\ntouch X")
    assert scripts_of(sweep.path) == []


def stub_sbatch(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    bindir = tmp_path / "bin"
    bindir.mkdir()
    (bindir / "sbatch").write_text("#!/bin/sh\necho 4242\n")
    (bindir / "sbatch").chmod(0o755)
    monkeypatch.setenv("PATH", f"{bindir}:{os.environ['PATH']}")


def test_report_job_quotes_the_folder_and_sanitises_its_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    stub_sbatch(tmp_path, monkeypatch)
    outdir = tmp_path / SUBSTITUTION
    outdir.mkdir()
    job = _report_job(outdir, QUICK, Options(scheduler="slurm", runner=["/bin/echo", "RUNNER"]), ["1"])
    assert job == "4242"
    [script] = (outdir / "batch-report").glob("report-*.sh")
    text = script.read_text()
    subprocess.run(["bash", "-n", str(script)], check=True)
    [name] = [ln for ln in text.splitlines() if ln.startswith("#SBATCH --job-name=")]
    assert "$" not in name and "`" not in name
    r = subprocess.run(["bash", str(script)], cwd=tmp_path, capture_output=True, text=True, check=False)
    assert r.returncode == 0 and f"-o {outdir} --report-only" in r.stdout, r.stderr
    assert list(tmp_path.rglob("PWNED*")) == []


@pytest.mark.parametrize(
    "bad",
    [{"outdir": "rep\ntouch${IFS}PWNED"}, {"partition": "p\ntouch X"}, {"account": "a;touch X"}],
    ids=["folder", "partition", "account"],
)
def test_report_job_refuses_what_a_directive_cannot_hold(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, bad: dict[str, str]
) -> None:
    stub_sbatch(tmp_path, monkeypatch)
    outdir = tmp_path / bad.get("outdir", "rep")
    outdir.mkdir()
    opts = Options(scheduler="slurm", partition=bad.get("partition"), account=bad.get("account"))
    with pytest.raises(UserError) as err:
        _report_job(outdir, QUICK, opts, ["1"])
    assert "\n" not in str(err.value)
    assert not (outdir / "batch-report").exists() or list((outdir / "batch-report").iterdir()) == []
