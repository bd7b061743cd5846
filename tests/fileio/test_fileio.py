"""shakerdeck/fileio.py, the one atomic writer and staging helper: a write that fails or is interrupted leaves the
old file exactly as it was (and, short of a kill, no temporary file); staging folders sit beside their target."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from datetime import UTC, datetime, timedelta
from pathlib import Path

import pytest

from shakerdeck import fileio
from shakerdeck.fileio import (
    now_iso,
    replaced_atomically,
    staging_folder,
    write_bytes_atomic,
    write_json_atomic,
    write_text_atomic,
)


def _names(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_a_write_replaces_the_file_whole(tmp_path: Path) -> None:
    path = tmp_path / "a.txt"
    write_text_atomic(path, "old\n")
    write_text_atomic(path, "new\n", durable=False)
    write_bytes_atomic(tmp_path / "b.bin", b"\x00\x01")
    write_json_atomic(tmp_path / "c.json", {"x": 1.5, "y": [1, 2]})
    assert path.read_text() == "new\n" and (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    assert (tmp_path / "c.json").read_text() == json.dumps({"x": 1.5, "y": [1, 2]}, indent=2) + "\n"
    assert _names(tmp_path) == ["a.txt", "b.bin", "c.json"]


@pytest.mark.parametrize("interruption", [KeyboardInterrupt, OSError])
def test_an_interrupted_write_keeps_the_old_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, interruption: type[BaseException]
) -> None:
    """Ctrl-C (or a full disk) after the new content was written to the temporary file, before the rename."""
    path = tmp_path / "status.json"
    write_json_atomic(path, {"state": "running"})
    old = path.read_bytes()

    def stop(fd: int) -> None:
        raise interruption()

    monkeypatch.setattr(fileio.os, "fsync", stop)
    with pytest.raises(interruption):
        write_json_atomic(path, {"state": "failed", "big": "x" * 100_000})
    assert path.read_bytes() == old and _names(tmp_path) == ["status.json"]


def test_json_that_cannot_be_written_touches_nothing(tmp_path: Path) -> None:
    path = tmp_path / "a.json"
    write_json_atomic(path, {"ok": True})
    with pytest.raises(TypeError):
        write_json_atomic(path, {"bad": object()})
    assert json.loads(path.read_text()) == {"ok": True} and _names(tmp_path) == ["a.json"]
    write_json_atomic(path, {"p": Path("x")}, default=str)
    assert json.loads(path.read_text()) == {"p": "x"}


@pytest.mark.integration  # a child process
def test_a_killed_writer_leaves_the_old_file(tmp_path: Path) -> None:
    """kill -9 in the middle of a write: the old file is intact; only the hidden temporary sibling may remain."""
    path = tmp_path / "data.bin"
    write_bytes_atomic(path, b"old")
    child = (
        "import os, sys, time\n"
        "from pathlib import Path\n"
        "from shakerdeck import fileio\n"
        "def slow(fd):\n"
        "    print('writing', flush=True)\n"
        "    time.sleep(60)\n"
        "fileio.os.fsync = slow\n"
        "fileio.write_bytes_atomic(Path(sys.argv[1]), b'new' * 1_000_000)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", child, str(path)], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "writing"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert path.read_bytes() == b"old"
    assert set(_names(tmp_path)) - {"data.bin"} == {f".data.bin.{proc.pid}.tmp"}  # the stray a resume removes


def test_replaced_atomically_keeps_the_suffix_and_the_old_file_on_failure(tmp_path: Path) -> None:
    path = tmp_path / "fig.png"
    path.write_bytes(b"old")
    with replaced_atomically(path) as tmp:
        assert tmp.parent == tmp_path and tmp.name == ".fig.tmp.png" and tmp.suffix == ".png"
        tmp.write_bytes(b"new")
        assert path.read_bytes() == b"old"  # nothing in place before the block ends
    assert path.read_bytes() == b"new" and _names(tmp_path) == ["fig.png"]
    with pytest.raises(KeyboardInterrupt), replaced_atomically(path) as tmp:
        tmp.write_bytes(b"half")
        raise KeyboardInterrupt
    assert path.read_bytes() == b"new" and _names(tmp_path) == ["fig.png"]
    with pytest.raises(RuntimeError), replaced_atomically(tmp_path / "never.png"):
        raise RuntimeError("the writer failed before writing anything")
    assert _names(tmp_path) == ["fig.png"]


def test_staging_folder_beside_or_inside_its_target(tmp_path: Path) -> None:
    target = tmp_path / "a" / "b" / "sweep"
    beside = staging_folder(target, "new")
    assert beside.parent == tmp_path and beside.name.startswith(".sweep.new-") and not any(beside.iterdir())
    target.mkdir(parents=True)
    inside = staging_folder(target, "new", inside=True)
    other = staging_folder(target, "new", inside=True)
    assert inside.parent == target and other != inside and inside.name.startswith(".sweep.new-")
    (inside / "p0000").mkdir()
    (inside / "p0000").rename(target / "p0000")  # the same file system: a rename moves a built folder in
    assert (target / "p0000").is_dir()


def test_now_iso_is_utc_to_the_second() -> None:
    stamp = now_iso()
    t = datetime.fromisoformat(stamp)
    assert t.tzinfo is not None and t.utcoffset() == timedelta(0) and t.microsecond == 0
    assert abs(datetime.now(UTC) - t) < timedelta(seconds=5)
    assert stamp.endswith("+00:00") and len(stamp) == len("2026-01-01T00:00:00+00:00")
