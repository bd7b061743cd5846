"""The small pieces the fault contract rests on: the one atomic writer leaves nothing half-written, the hint of a
failed run says --resume where a restart exists, a never-started sweep point is not resumed."""

from __future__ import annotations

import errno
import json
from pathlib import Path

import pytest

from shakerdeck.campaigns.batch.status import PointStatus, run_flag
from shakerdeck.campaigns.plan import Point
from shakerdeck.fileio import write_json_atomic
from shakerdeck.rundir import status as status_module
from shakerdeck.rundir.liveness import resume_hint
from shakerdeck.rundir.status import write_status


def test_a_failed_atomic_write_keeps_the_old_file_and_no_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "status.json"
    write_json_atomic(path, {"state": "running"})
    old = path.read_text()

    def no_space(*_a, **_k):  # type: ignore[no-untyped-def]
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(status_module.os, "fsync", no_space)
    with pytest.raises(OSError, match="No space"):
        write_json_atomic(path, {"state": "failed"})
    assert path.read_text() == old and sorted(p.name for p in tmp_path.iterdir()) == ["status.json"]


def test_a_final_state_goes_in_place_when_no_new_file_fits(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    write_status(tmp_path, "running", engine="lammps")

    def no_space(*_a, **_k):  # type: ignore[no-untyped-def]
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(status_module, "write_json_atomic", no_space)
    with pytest.raises(OSError):  # a progress update may fail: the run then fails
        write_status(tmp_path, "running", engine="lammps")
    write_status(tmp_path, "failed", engine="lammps", reason="disk full")
    data = json.loads((tmp_path / "status.json").read_text())
    assert (data["state"], data["reason"]) == ("failed", "disk full")


def test_failed_hint_says_resume_where_a_restart_exists(tmp_path: Path) -> None:
    assert resume_hint(tmp_path, "failed") == f"fix the cause, then shakerdeck run {tmp_path} --force"
    restart = tmp_path / "restart"
    restart.mkdir()
    (restart / "restart.10").write_bytes(b"x")
    (restart / "restart.10.json").write_text(
        json.dumps({"file": "restart.10", "step": 10, "run_index": 0, "offset": 10, "deck_sha256": "0"})
    )
    assert f"shakerdeck run {tmp_path} --resume" in resume_hint(tmp_path, "failed")


@pytest.mark.parametrize(
    ("run", "flag"),
    [
        (None, None),
        ({"state": "generated"}, None),
        ({"state": "running"}, "--resume"),
        ({"state": "cancelled"}, "--resume"),
    ],
)
def test_a_cancelled_point_is_resumed_only_if_it_started(run: dict | None, flag: str | None) -> None:
    st = PointStatus(Point(0, "p0000", {}), "cancelled", "local run (pid 1) ended before this point")
    assert run_flag(st, run) == flag
    assert run_flag(PointStatus(Point(0, "p0000", {}), "failed"), run) == "--force"
