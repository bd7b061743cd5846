"""``shakerdeck crosscheck`` end to end on the tiny spec: paired folders, the files, and resume after Ctrl-C."""

from __future__ import annotations

import json

import pytest
from helpers.batch_helpers import TINY, cli, interrupt_when, run_state
from helpers.manifests import manifest_view

pytestmark = pytest.mark.integration


def test_an_interrupted_crosscheck_resumes_and_pairs_seeds(tmp_path):
    out = tmp_path / "cc"
    args = [
        "crosscheck",
        str(TINY),
        "--seeds",
        "3",
        "--variant",
        "engine=lammps",
        "--variant",
        "engine=reference,reference_substeps=2",
        "-o",
        str(out),
        "--max-parallel",
        "1",
        "--no-progress",
    ]
    interrupt_when(
        args,
        lambda: run_state(out / "p0000").get("state") == "done" and run_state(out / "p0001").get("state") == "running",
        "cross-check",
    )
    assert not (out / "crosscheck.json").exists()  # nothing half-done looks complete
    dump = out / "p0000" / "dumps" / "dump.avg.bin"
    done_mtime = dump.stat().st_mtime_ns

    # --report-only runs nothing and compares what has finished (one run: no pair yet); exit 1 while a run
    # is cancelled, the tables say how many runs are done
    partial = cli(*args, "--report-only")
    assert partial.returncode == 1, partial.stderr
    assert "report only: 5 point(s) not finished are left out of the tables" in partial.stdout
    assert "5 point(s) not finished: rerun the same command without --report-only" in partial.stdout
    first = json.loads((out / "crosscheck.json").read_text())
    assert (first["n_done"], first["n_points"]) == (1, 6)
    assert first["combos"][0]["variants"][1]["paired"]["wall_uy_both"]["n"] == 0
    assert run_state(out / "p0002") == {} and dump.stat().st_mtime_ns == done_mtime
    empty = cli(*args[:-5], "-o", str(tmp_path / "none"), "--report-only", "--no-progress")
    assert empty.returncode == 2 and "holds no study.json: nothing to report" in empty.stderr
    assert len(empty.stderr.strip().splitlines()) == 1 and not (tmp_path / "none").exists()

    r = cli(*args)
    assert r.returncode == 0, r.stderr
    assert "6 points: 6 done" in r.stdout
    assert "reference substeps=2 - lammps: wall band u_y" in r.stdout
    assert dump.stat().st_mtime_ns == done_mtime  # the finished point was not rerun
    report = json.loads((out / "crosscheck.json").read_text())
    block = report["combos"][0]
    assert block["pairing_ok"]
    base, other = block["variants"]
    assert [s["seed"] for s in base["seeds"]] == [1, 2, 3]
    # same initial data within a seed, different across seeds
    assert [s["initial_data_sha256"] for s in base["seeds"]] == [s["initial_data_sha256"] for s in other["seeds"]]
    assert len({s["initial_data_sha256"] for s in base["seeds"]}) == 3
    paired = other["paired"]["wall_uy_both"]
    values = [
        (o["observables"]["wall_uy_both"], b["observables"]["wall_uy_both"])
        for o, b in zip(other["seeds"], base["seeds"], strict=True)
    ]
    assert paired["n"] == 3
    assert abs(paired["mean"] - sum(x - y for x, y in values) / 3) < 1e-9
    assert paired["verdict"] in ("agree", "differ")
    assert manifest_view(out / "p0001")["derived"]["reference_substeps"] == 2
    md = (out / "crosscheck.md").read_text()
    assert "| 3 |" in md and "Rerun (resumes): `shakerdeck crosscheck" in md
    assert (out / "crosscheck.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    again = cli(*args)  # a done cross-check: nothing runs, the same numbers
    assert again.returncode == 0 and dump.stat().st_mtime_ns == done_mtime
    assert json.loads((out / "crosscheck.json").read_text())["combos"] == report["combos"]

    other_variants = cli("crosscheck", str(TINY), "--seeds", "3", "-o", str(out), "--no-progress")
    assert (
        other_variants.returncode == 2
        and "a cross-check of this spec with other --variant values" in other_variants.stderr
    )
