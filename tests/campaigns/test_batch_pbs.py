"""PBS job arrays: directives, and the rendered script run by a stub qsub that executes the array itself.

No PBS server is available. The stub ``qsub`` (written here) reads the script's ``#PBS -J A-B``, runs it
once per index with ``PBS_ARRAY_INDEX`` / ``PBS_ARRAYID`` set (one log per index), records each exit status
and prints a job id; the stub ``qstat -x -f -t`` reports those as finished subjobs the way PBS Pro does.
"""

from __future__ import annotations

import json
import os
import re
import subprocess

import pytest
from helpers.batch_helpers import (
    BAD_LINE,
    assert_one_line_error,
    cli,
    corrupt_deck,
    dump_mtimes,
    standin_runner,
    standin_sweep,
    tiny_sweep,
)

from shakerdeck.campaigns.batch import submit, sweep_status
from shakerdeck.campaigns.batch.array import parse_time
from shakerdeck.campaigns.batch.pbs import pbs_task_states
from shakerdeck.campaigns.batch.records import load_jobs
from shakerdeck.errors import UserError

QSUB = r"""#!/usr/bin/env python3
import json, os, re, subprocess, sys
state = os.path.join(os.path.dirname(os.path.abspath(__file__)), "state.json")
db = json.load(open(state)) if os.path.exists(state) else {"next": 1, "jobs": {}}
args = sys.argv[1:]
depend = None
if args[:1] == ["-W"]:
    depend, args = args[1], args[2:]
script = args[0]
text = open(script).read()
n = db["next"]; db["next"] += 1
m = re.search(r"^#PBS -J (\d+)-(\d+)$", text, re.M)
jid = f"{n}[].stub" if m else f"{n}.stub"
codes = {}
if depend is None:
    indices = range(int(m.group(1)), int(m.group(2)) + 1) if m else [None]
    logdir = re.search(r"^#PBS -o (\S+)$", text, re.M).group(1)
    for i in indices:
        env = dict(os.environ, PBS_JOBID=jid)
        if i is not None:
            env.update(PBS_ARRAY_INDEX=str(i), PBS_ARRAYID=str(i))
        with open(os.path.join(logdir, f"{n}.{i}.log"), "w") as log:
            codes[str(i if i is not None else 0)] = subprocess.run(["bash", script], env=env, stdout=log,
                                                                    stderr=subprocess.STDOUT).returncode
db["jobs"][jid] = {"array": bool(m), "codes": codes, "depend": depend, "script": script}
json.dump(db, open(state, "w"))
print(jid)
"""

QSTAT = r"""#!/usr/bin/env python3
import json, os, sys
db = json.load(open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "state.json")))
jid = sys.argv[-1]
job = db["jobs"].get(jid)
if job is None:
    print(f"qstat: Unknown Job Id {jid}", file=sys.stderr); sys.exit(153)
base = jid.split("[")[0].split(".")[0]
print(f"Job Id: {jid}\n    job_state = F\n")
if job["array"]:
    for i, c in job["codes"].items():
        print(f"Job Id: {base}[{i}].stub\n    Job_Name = x\n    job_state = F\n    Exit_status = {c}\n")
"""


@pytest.fixture
def pbs_path(tmp_path):
    """PATH with the stub qsub and qstat first."""
    bin_dir = tmp_path / "pbsbin"
    bin_dir.mkdir()
    for name, text in (("qsub", QSUB), ("qstat", QSTAT)):
        (bin_dir / name).write_text(text)
        (bin_dir / name).chmod(0o755)
    old = os.environ["PATH"]
    os.environ["PATH"] = f"{bin_dir}:{old}"
    yield bin_dir
    os.environ["PATH"] = old


def test_dry_run_script_carries_resources_and_array_range(tmp_path):
    sweep = standin_sweep(tmp_path / "s", 5)
    r = cli(
        "submit",
        str(sweep.path),
        "--scheduler",
        "pbs",
        "--dry-run",
        "--np",
        "4",
        "--partition",
        "short",
        "--time",
        "1-02:03:04",
        "--account",
        "proj42",
        "--then-analyze",
    )
    assert r.returncode == 0, r.stderr
    script = sweep.path / "batch" / "pbs-001.sh"
    directives = [ln for ln in script.read_text().splitlines() if ln.startswith("#PBS")]
    for d in (
        "-J 0-4",
        "-l select=1:ncpus=4:mpiprocs=4",
        "-l walltime=26:03:04",
        "-q short",
        "-A proj42",
        "-j oe",
        f"-o {sweep.path}/batch/logs/",
    ):
        assert f"#PBS {d}" in directives, (d, directives)
    assert re.search(
        r'^exec .* run "\$rundir" \$\{flag:\+"\$flag"\} --no-progress --np 4$', script.read_text(), re.MULTILINE
    )
    assert f"would run: qsub {script}" in r.stdout
    assert "would run: qsub -W depend=afterok:ARRAY_JOB_ID" in r.stdout
    assert load_jobs(sweep) == []
    subprocess.run(["bash", "-n", str(script)], check=True)


def test_time_formats():
    assert parse_time("90") == ("01:30:00", "01:30:00")
    assert parse_time("2:00:00") == ("02:00:00", "02:00:00")
    assert parse_time("1-02:03:04") == ("1-02:03:04", "26:03:04")
    assert parse_time(None) == (None, None)
    for bad in ("1h", "0", "12:61:00", "-5", ""):
        with pytest.raises(UserError, match="--time"):
            parse_time(bad)


def test_stub_qsub_runs_the_array_of_tiny_runs_index_by_index(tmp_path, pbs_path):
    sweep = tiny_sweep(tmp_path / "s", {"seed": [1, 2, 3]})
    bad = sweep.points[2]
    original = corrupt_deck(sweep.rundir(bad))
    sub = submit(sweep, scheduler="pbs", then_analyze=True)
    assert sub.job_id == "1[].stub" and sub.analyze_job_id == "2.stub"
    db = json.loads((pbs_path / "state.json").read_text())
    assert db["jobs"]["2.stub"]["depend"] == "depend=afterok:1[].stub"
    assert db["jobs"]["1[].stub"]["codes"] == {"0": 0, "1": 0, "2": 1}
    for i, p in enumerate(sweep.points):  # index i ran point i
        assert f"array index {i} -> {sweep.rundir(p)}" in (sweep.path / f"batch/logs/pbs-001-{i}.out").read_text()
    states = pbs_task_states("1[].stub", 3)
    assert {i: s.kind for i, s in states.items()} == {0: "completed", 1: "completed", 2: "failed"}
    st = sweep_status(sweep)
    assert [s.state for s in st] == ["done", "done", "failed"]
    assert f"Unknown command: {BAD_LINE}" in st[2].reason
    before = dump_mtimes(sweep, sweep.points[:2])
    # fixed, a one-point resubmission is a plain job (no -J), run as index 0
    (sweep.rundir(bad) / "in.lammps").write_text(original)
    again = submit(sweep, scheduler="pbs", resubmit_failed=True)
    assert [p.id for p in again.points] == [bad.id] and again.job_id == "3.stub"
    assert "#PBS -J" not in (sweep.path / load_jobs(sweep)[-1]["script"]).read_text()
    assert [s.state for s in sweep_status(sweep)] == ["done"] * 3
    assert dump_mtimes(sweep, sweep.points[:2]) == before
    assert submit(sweep, scheduler="pbs").points == []


def test_job_that_ended_without_a_final_state_is_failed_with_the_job_exit(tmp_path, pbs_path):
    sweep = standin_sweep(tmp_path / "s", 2, seconds=0.05)
    # the second run crashes after writing "running" and before any final state
    (sweep.rundir(sweep.points[1]) / "standin.json").unlink()
    sub = submit(sweep, scheduler="pbs", runner=standin_runner(tmp_path))
    st = sweep_status(sweep)
    assert [s.state for s in st] == ["done", "failed"]
    assert f"{sub.job_id.split('[')[0]}[1].stub" in st[1].reason and "Exit_status=1" in st[1].reason
    assert "Traceback" in st[1].reason or "Error" in st[1].reason  # the log's last line
    # without qstat the job's fate is unknown: shown as such, and never submitted a second time
    (pbs_path / "qstat").unlink()
    st = sweep_status(sweep)
    assert st[0].state == "done" and st[1].active and "qstat not found" in st[1].reason
    assert submit(sweep, scheduler="pbs", runner=standin_runner(tmp_path), resubmit_failed=True).points == []


def test_pbs_env_variants_pick_the_point(tmp_path, pbs_path):
    sweep = standin_sweep(tmp_path / "s", 2, seconds=0.01)
    submit(sweep, scheduler="pbs", dry_run=True, runner=standin_runner(tmp_path))
    script = sweep.path / "batch" / "pbs-001.sh"
    for var in ("PBS_ARRAY_INDEX", "PBS_ARRAYID"):  # PBS Pro and Torque
        env = {k: v for k, v in os.environ.items() if not k.startswith("PBS_")} | {var: "1"}
        r = subprocess.run(["bash", str(script)], env=env, capture_output=True, text=True, check=False)
        assert r.returncode == 0, r.stderr
        log = sweep.path / "batch" / "logs" / "pbs-001-1.out"
        assert f"-> {sweep.rundir(sweep.points[1])}" in log.read_text()
        log.unlink()
    env = {k: v for k, v in os.environ.items() if not k.startswith("PBS_")} | {"PBS_ARRAY_INDEX": "7"}
    r = subprocess.run(["bash", str(script)], env=env, capture_output=True, text=True, check=False)
    log = sweep.path / "batch" / "logs" / "pbs-001-7.out"
    assert r.returncode == 2 and "no point for array index 7" in log.read_text()


def test_missing_qsub_is_one_line_error(tmp_path):
    sweep = standin_sweep(tmp_path / "s", 2)
    empty = tmp_path / "bin"
    empty.mkdir()
    r = cli("submit", str(sweep.path), "--scheduler", "pbs", env={**os.environ, "PATH": str(empty)})
    assert_one_line_error(r, "qsub not found")
    assert load_jobs(sweep) == []
