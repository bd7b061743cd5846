"""Dump files given in the wrong order, frames swapped or overlapping, a corrupted dump: ``analyze`` either gives
the result of the frames in step order (with a one-line note) or fails with one line naming file and step."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from helpers.fault_harness import TEXT_DUMP as DUMP
from helpers.manifests import manifest_view

from shakerdeck.cli import main


class Result:
    """What the CLI gave: exit code and stderr (run in this process: imports are paid once)."""

    def __init__(self, code: int, err: str) -> None:
        self.returncode, self.stderr, self.stdout = code, err, ""


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> Result:
    capsys.readouterr()
    code = main(list(args))  # a traceback would propagate: the test fails
    return Result(code, capsys.readouterr().err)


def assert_one_line_failure(r: Result, code: int, *needles: str) -> None:
    assert r.returncode == code, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shakerdeck: error:"), r.stderr
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


def _frames(dump: Path) -> list[bytes]:
    data = dump.read_bytes()
    starts = [m.start() for m in re.finditer(rb"^ITEM: TIMESTEP", data, flags=re.MULTILINE)]
    return [data[a:b] for a, b in zip(starts, [*starts[1:], len(data)], strict=True)]


def _step(frame: bytes) -> int:
    return int(frame.split(b"\n")[1])


def _args(reference: Path) -> list[str]:
    m = manifest_view(reference)
    return [
        "--frequency",
        str(m["drive"]["frequency"]),
        "--amplitude",
        str(m["drive"]["amplitude"]),
        "--width",
        str(m["container"]["width"]),
        "--timestep",
        repr(m["timestep"]),
        "--shake-start-step",
        str(m["phases"]["shake_start_step"]),
        "--no-progress",
    ]


def _pattern(outdir: Path) -> dict:
    data = json.loads((outdir / "pattern.json").read_text())
    data.pop("source", None)
    return data


@pytest.fixture(scope="module")
def reference(reference_text: Path) -> Path:
    """The text dump's reference run: these cases splice text frames."""
    return reference_text


@pytest.fixture(scope="module")
def whole(reference: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    """The reference's dump analysed as one file."""
    out = tmp_path_factory.mktemp("whole")
    r = Result(main(["analyze", str(reference / DUMP), "-o", str(out), *_args(reference)]), "")
    assert r.returncode == 0
    return out, _pattern(out)


@pytest.mark.parametrize("repeat", [False, True])
def test_files_in_the_wrong_order_are_read_in_step_order(
    capsys: pytest.CaptureFixture[str], repeat: bool, reference: Path, whole, tmp_path: Path
) -> None:
    """``dump.10.txt dump.9.txt`` (a shell glob's order); with ``repeat`` the second file starts with the first
    one's last frame, as a resumed run writes it: a true repeat, skipped."""
    frames = _frames(reference / DUMP)
    first, second = tmp_path / "dump.9.txt", tmp_path / "dump.10.txt"
    first.write_bytes(b"".join(frames[:5]))
    second.write_bytes(b"".join(frames[4 if repeat else 5 :]))
    r = cli(capsys, "analyze", str(second), str(first), "-o", str(tmp_path / "out"), *_args(reference))
    assert r.returncode == 0, r.stderr
    notes = [ln for ln in r.stderr.splitlines() if ln.startswith("shakerdeck: warning:")]
    assert len(notes) == 1 and "step order" in notes[0] and "dump.9.txt dump.10.txt" in notes[0], r.stderr
    assert _pattern(tmp_path / "out") == whole[1]  # every frame used, as from the one file


@pytest.mark.parametrize("order", ["swapped", "reversed"])
def test_frames_going_backwards_inside_a_file_name_file_and_step(
    capsys: pytest.CaptureFixture[str], order: str, reference: Path, tmp_path: Path
) -> None:
    frames = _frames(reference / DUMP)
    bad = [frames[0], frames[2], frames[1], *frames[3:]] if order == "swapped" else frames[::-1]
    dump = tmp_path / "dump.txt"
    dump.write_bytes(b"".join(bad))
    step = _step(bad[2] if order == "swapped" else bad[1])
    r = cli(capsys, "analyze", str(dump), "-o", str(tmp_path / "out"), *_args(reference))
    assert_one_line_failure(r, 2, str(dump), f"step {step} after step", "backwards")
    assert not (tmp_path / "out").exists()


def test_overlapping_files_that_do_not_repeat_are_an_error(
    capsys: pytest.CaptureFixture[str], reference: Path, tmp_path: Path
) -> None:
    frames = _frames(reference / DUMP)
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_bytes(b"".join(frames[0:6:2]))  # steps 0, 2, 4 of the frames
    b.write_bytes(b"".join(frames[1:6:2]))  # 1, 3, 5: interleaved, not one run's continuation
    r = cli(capsys, "analyze", str(a), str(b), "-o", str(tmp_path / "out"), *_args(reference))
    assert_one_line_failure(r, 2, str(b), f"step {_step(frames[1])} lies before step {_step(frames[4])}", "no repeat")


def test_corrupted_dump_is_one_line(capsys: pytest.CaptureFixture[str], reference: Path, tmp_path: Path) -> None:
    data = bytearray((reference / DUMP).read_bytes())
    mid = len(data) // 2
    data[mid : mid + 200] = b"\x00garbage" * 25
    dump = tmp_path / "dump.txt"
    dump.write_bytes(bytes(data))
    r = cli(capsys, "analyze", str(dump), "-o", str(tmp_path / "out"), *_args(reference))
    assert_one_line_failure(r, 2, str(dump))
