"""An interrupted ``shakerdeck study`` (Ctrl-C while a point runs) is completed by the same command: the finished
point is not rerun, the interrupted one continues from its restart file, the rest run, and the table has them
all."""

from __future__ import annotations

import csv
import json

from helpers.batch_helpers import TINY, cli, interrupt_when, run_state


def test_an_interrupted_study_is_resumed_by_the_same_command(tmp_path):
    out = tmp_path / "study"
    args = [
        "study",
        str(TINY),
        "--vary",
        "average_cycles=150",
        "--vary",
        "mu=0.3",
        "-o",
        str(out),
        "--max-parallel",
        "1",
        "--no-progress",
    ]
    interrupt_when(
        args,
        lambda: (
            run_state(out / "p0000").get("state") == "done"
            and run_state(out / "p0001").get("state") == "running"
            and run_state(out / "p0001").get("cycles_done", 0) >= 5
        ),
        "study",
        timeout=90,
    )
    assert [run_state(out / p).get("state") for p in ("p0000", "p0001")] == ["done", "cancelled"]
    assert not (out / "study.csv").exists()  # interrupted before the tables
    dump = out / "p0000" / "dumps" / "dump.avg.bin"
    done_mtime = dump.stat().st_mtime_ns

    r = cli(*args)
    assert r.returncode == 0, r.stderr
    assert "3 points: 3 done, 0 running, 0 pending, 0 failed, 0 cancelled; 3 analysed" in r.stdout
    assert dump.stat().st_mtime_ns == done_mtime  # the finished point was not rerun
    assert "read_restart" in (out / "p0001" / "log.lammps").read_text()  # the interrupted one continued
    with open(out / "study.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["knob"], r["value"], r["state"]) for r in rows] == [
        ("baseline", "", "done"),
        ("average_cycles", "150", "done"),
        ("mu", "0.3", "done"),
    ]
    assert all(r["pattern"] for r in rows)
    pattern = json.loads((out / "p0001" / "analysis" / "pattern.json").read_text())
    assert rows[1]["cycles_averaged"] == str(pattern["source"]["cycles_averaged"])
    assert float(rows[1]["cycles_averaged"]) > 100  # the whole run, not the part before the interruption


def test_an_interrupted_reference_point_starts_over(particle_spec, tmp_path):
    # the reference engine has no restart files and refuses --resume: the study starts such a point over
    from shakerdeck.rundir.status import write_status
    from shakerdeck.specification.schema import load_spec
    from shakerdeck.studies.folder import open_study
    from shakerdeck.studies.knobs import parse_knobs
    from shakerdeck.studies.plan import plan_study
    from shakerdeck.studies.runner import run_study

    out = tmp_path / "study"
    plan = plan_study(load_spec(particle_spec), parse_knobs(["engine=reference"], "--vary"))
    open_study(plan, particle_spec, out, progress=False)
    write_status(out / "p0001", "cancelled", engine="reference", reason="interrupted (SIGINT)", cycles_done=1)
    res = run_study(
        load_spec(particle_spec),
        parse_knobs(["engine=reference"], "--vary"),
        outdir=out,
        spec_path=particle_spec,
        progress=False,
    )
    assert [r.state for r in res.results] == ["done", "done"]
    assert any("p0001" in n and "starts it over" in n for n in res.notes), res.notes
    assert json.loads((out / "p0001" / "status.json").read_text())["engine"] == "reference"
    assert res.results[1].pattern is not None
