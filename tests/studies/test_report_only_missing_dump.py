"""``--report-only`` on a folder whose finished points lost their dump files: a one-line error naming them, a
non-zero exit, and the folder's tables, records and analyses left as they were (they were overwritten with empty
rows before)."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import pytest
from helpers.batch_helpers import TINY, cli

from shakerdeck.errors import UserError
from shakerdeck.specification.schema import load_spec
from shakerdeck.studies.knobs import parse_knobs
from shakerdeck.studies.plan import plan_study
from shakerdeck.studies.runner import run_plan

DUMP = Path("dumps") / "dump.avg.bin"


def _digests(folder: Path) -> dict[str, str]:
    """The bytes of every file in ``folder`` (its tables, records and the points' analyses), by relative path."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def test_a_map_reported_without_its_dumps_is_refused_and_left_alone(tmp_path: Path) -> None:
    out = tmp_path / "map"
    args = ["map", str(TINY), "--x", "mu=0.3,0.5", "--y", "average_cycles=2,3", "-o", str(out), "--no-progress"]
    assert cli(*args).returncode == 0
    for point in ("p0000", "p0002"):
        (out / point / DUMP).unlink()
    before = _digests(out)
    r = cli(*args, "--report-only")
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shakerdeck: error: --report-only:"), r.stderr
    assert "2 finished point(s)" in lines[0]
    for point in ("p0000", "p0002"):
        assert str(out / point / DUMP) in lines[0]
    assert str(out / "p0001" / DUMP) not in lines[0]
    assert _digests(out) == before  # the tables (map.csv, map.md, ...) are not rewritten with empty rows


def test_a_study_reported_without_a_dump_is_refused_and_left_alone(tmp_path: Path) -> None:
    out = tmp_path / "study"
    assert cli("study", str(TINY), "--vary", "mu=0.3", "-o", str(out), "--no-progress").returncode == 0
    aside = tmp_path / "dump.avg.bin"
    (out / "p0001" / DUMP).rename(aside)
    before = _digests(out)
    plan = plan_study(load_spec(TINY), parse_knobs(["mu=0.3"], "--vary"))
    options: dict[str, Any] = {
        "scheduler": "local",
        "np": 1,
        "max_parallel": None,
        "partition": None,
        "time_limit": None,
        "account": None,
        "resubmit_failed": False,
        "phases": None,
        "progress": False,
        "runner": None,
    }
    with pytest.raises(UserError) as err:
        run_plan(plan, TINY, str(out), **options, report_only=True)
    assert str(out / "p0001" / DUMP) in str(err.value) and str(out / "p0000" / DUMP) not in str(err.value)
    assert _digests(out) == before
    # with the dump back (its modification time kept), the same report goes through, from the analyses there
    aside.rename(out / "p0001" / DUMP)
    outcome = run_plan(plan, TINY, str(out), **options, report_only=True)
    assert [r.state for r in outcome.results] == ["done", "done"] and all(r.pattern for r in outcome.results)
