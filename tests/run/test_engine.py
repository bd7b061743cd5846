"""`shakerdeck run`: serial in-process, MPI, LIGGGHTS, failures, Ctrl-C, and bit-identical resume after kill -9."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from helpers.dumpfiles import binary_frames, dump_steps
from helpers.manifests import manifest_view

from shakerdeck.cli import main
from shakerdeck.deck.render import generate
from shakerdeck.run.engine import run_rundir
from shakerdeck.run.plan import build_actions, read_plan
from shakerdeck.run.settings import Settings
from shakerdeck.rundir.binary_dump import frame_bytes
from shakerdeck.rundir.dumps import FINAL_DUMP, count_escaped, dedupe_dump, read_final_dump, trim_dump
from shakerdeck.rundir.restarts import RestartPoint, list_restarts
from shakerdeck.rundir.status import read_status
from shakerdeck.specification.schema import load_spec, with_overrides

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "examples" / "tiny.toml"


def tiny(tmp_path: Path, name: str = "run", engine: str = "lammps", **overrides: object) -> Path:
    spec = load_spec(TINY)
    if overrides:
        spec = with_overrides(spec, overrides)
    return generate(spec, tmp_path / name, engine=engine)


def manifest(rundir: Path) -> dict:
    return manifest_view(rundir)


def expected_dump_steps(m: dict) -> list[int]:
    d = m["derived"]
    start, every, n = d["average_start_step"], d["dump_every_steps"], d["n_dump_frames"]
    return [start + k * every for k in range(n)]


def assert_grains_inside(rundir: Path) -> None:
    """Independent check on the final state: every grain inside the wall particles' box, none lost."""
    m = manifest(rundir)
    final = read_final_dump(rundir / FINAL_DUMP)
    n_atoms = m["container"]["n_grains"] + m["container"]["n_wall_particles"]
    assert len(final["id"]) == n_atoms
    walls = np.isin(final["type"], m["types"]["wall"])
    grains = ~walls
    assert grains.sum() == m["container"]["n_grains"]
    x, y = final["x"], final["y"]
    assert x[grains].min() > x[walls].min() and x[grains].max() < x[walls].max()
    assert y[grains].max() < m["container"]["inner_faces"]["lid"]


# ------------------------------------------------------------------------------------------------------------


def test_generated_deck_runs_serial_and_no_grain_leaves(tmp_path: Path) -> None:
    rundir = tiny(tmp_path)
    m = manifest(rundir)
    out = run_rundir(rundir, progress=False)
    assert (out.state, out.exit_code) == ("done", 0)
    status = read_status(rundir)
    assert status["state"] == "done" and status["reason"] is None
    assert (
        status["steps_done"]
        == status["total_steps"]
        == (m["derived"]["settle_steps"] + m["derived"]["transient_steps"] + m["derived"]["average_steps"])
    )
    assert status["cycles_done"] == m["spec"]["run"]["transient_cycles"] + m["spec"]["run"]["average_cycles"]
    # shaken at the paper's amplitude (A = 4, f = 10): nothing escapes, nothing is lost
    assert m["drive"]["amplitude"] == 4.0 and m["drive"]["frequency"] == 10.0
    assert status["lost_atoms"] == 0 and status["escaped_grains"] == 0
    assert_grains_inside(rundir)
    # every expected averaging frame exactly once
    assert dump_steps(rundir / m["dump"]["file"]) == expected_dump_steps(m)


def test_generated_deck_runs_with_two_ranks(tmp_path: Path) -> None:
    rundir = tiny(tmp_path)
    m = manifest(rundir)
    assert main(["run", str(rundir), "--np", "2", "--no-progress"]) == 0
    status = read_status(rundir)
    assert status["state"] == "done" and status["np"] == 2
    assert status["lost_atoms"] == 0 and status["escaped_grains"] == 0
    assert dump_steps(rundir / m["dump"]["file"]) == expected_dump_steps(m)
    assert_grains_inside(rundir)


def test_liggghts_deck_runs(tmp_path: Path) -> None:
    rundir = tiny(tmp_path, engine="liggghts")
    m = manifest(rundir)
    assert main(["run", str(rundir), "--no-progress"]) == 0
    status = read_status(rundir)
    assert status["state"] == "done" and status["engine"] == "liggghts"
    assert status["lost_atoms"] == 0 and status["escaped_grains"] == 0
    assert dump_steps(rundir / m["dump"]["file"]) == expected_dump_steps(m)
    assert_grains_inside(rundir)


def test_done_run_refuses_plain_rerun_unless_forced(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rundir = tiny(tmp_path, settle_time=0.1, transient_cycles=0, average_cycles=1)
    assert run_rundir(rundir, progress=False).state == "done"
    assert main(["run", str(rundir), "--no-progress"]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["run", str(rundir), "--no-progress", "--resume"]) == 0  # nothing to resume
    assert main(["run", str(rundir), "--no-progress", "--force"]) == 0
    assert read_status(rundir)["state"] == "done"


def test_relative_run_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """`shakerdeck run DIR` with DIR relative to the current directory (LAMMPS itself runs inside DIR)."""
    tiny(tmp_path, "rel", settle_time=0.1, transient_cycles=0, average_cycles=1)
    monkeypatch.chdir(tmp_path)
    assert main(["run", "rel", "--no-progress"]) == 0
    assert read_status(tmp_path / "rel")["state"] == "done"


def test_reference_engine_dispatch(tmp_path: Path) -> None:
    rundir = tiny(tmp_path, settle_time=0.1, transient_cycles=0, average_cycles=1)
    m = manifest(rundir)
    assert main(["run", str(rundir), "--engine", "reference", "--no-progress"]) == 0
    status = read_status(rundir)
    assert status["state"] == "done" and status["engine"] == "reference"
    assert status["steps_done"] == status["total_steps"] == m["derived"]["settle_steps"] + m["derived"]["average_steps"]
    assert dump_steps(rundir / m["dump"]["file"]) == expected_dump_steps(m)
    assert main(["run", str(rundir), "--engine", "reference", "--resume", "--no-progress"]) == 0  # done already


def test_interrupted_reference_run_resumes_by_starting_over(tmp_path: Path) -> None:
    """No restart files: --resume (what the batch layer gives a cancelled point) reruns it whole, same dumps."""
    rundir = tiny(tmp_path, settle_time=0.1, transient_cycles=0, average_cycles=1)
    m = manifest(rundir)
    dump = rundir / m["dump"]["file"]
    assert main(["run", str(rundir), "--engine", "reference", "--no-progress"]) == 0
    whole = dump.read_bytes()
    # an interruption: a cancelled status and a dump cut in the middle of a frame
    dump.write_bytes(whole[: len(whole) // 3])
    status = json.loads((rundir / "status.json").read_text())
    (rundir / "status.json").write_text(json.dumps({**status, "state": "cancelled"}))
    assert main(["run", str(rundir), "--engine", "reference", "--resume", "--no-progress"]) == 0
    assert read_status(rundir)["state"] == "done"
    assert dump.read_bytes() == whole


# ------------------------------------------------------------------------------------------------------------
# failures


def _break_deck(rundir: Path, old: str, new: str) -> None:
    deck = rundir / "in.lammps"
    text = deck.read_text()
    assert old in text
    deck.write_text(text.replace(old, new, 1))


def test_lammps_abort_marks_run_failed_with_its_message(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rundir = tiny(tmp_path)
    # a time step 1000 times too large: grains fly through the walls and LAMMPS aborts with lost atoms (written
    # into the manifest too: a deck that contradicts its manifest is refused before LAMMPS starts)
    m = manifest(rundir)
    dt = m["timestep"]
    text = (rundir / "in.lammps").read_text()
    line = next(ln for ln in text.splitlines() if ln.startswith("timestep"))
    _break_deck(rundir, line, f"timestep        {dt * 1000:.6g}")
    m["timestep"] = m["derived"]["timestep"] = float(f"{dt * 1000:.6g}")
    (rundir / "manifest.json").write_text(json.dumps(m))
    assert main(["run", str(rundir), "--no-progress"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "ERROR: Lost atoms" in err[0]
    status = read_status(rundir)
    assert status["state"] == "failed" and status["reason"].startswith("ERROR: Lost atoms")
    assert not (rundir / FINAL_DUMP).exists()


def test_grain_through_the_lid_is_explained(tmp_path: Path) -> None:
    """The two top grains of the initial lattice shot upward: one at 4.8 v_pass passes through the flat lid (lost
    atoms), the other at 1.2 v_pass bounces; the error names the fastest grain left and the pass-through speed."""
    rundir = tiny(tmp_path)
    m = manifest(rundir)
    v_pass = m["derived"]["v_pass_wall"]
    text = (rundir / "initial.data").read_text().split("Atoms # sphere")[1].split("\n\n")[1]
    grains = sorted((float(c[5]), int(c[0])) for c in (ln.split() for ln in text.splitlines()) if c[1] == "1")
    (_, top), (_, second) = grains[-1], grains[-2]
    _break_deck(
        rundir,
        "group           grains type 1",
        f"group           grains type 1\n"
        f"set             atom {top} vy {4.8 * v_pass!r}\nset             atom {second} vy {1.2 * v_pass!r}",
    )
    assert main(["run", str(rundir), "--no-progress"]) == 1
    reason = read_status(rundir)["reason"]
    n_atoms = m["container"]["n_grains"] + m["container"]["n_wall_particles"]
    assert reason.startswith(f"ERROR: Lost atoms: original {n_atoms} current {n_atoms - 1};")
    assert "; the fastest grain left moves at " in reason and " v_pass): from v_pass = 2.52e+03 cm/s on" in reason
    assert "\n" not in reason


def test_lost_atoms_hint_names_the_pass_through_speed() -> None:
    from shakerdeck.run.inprocess import FLAT_WALL_PASS, lost_atoms_hint

    assert lost_atoms_hint(None, 2523.0) == ""
    slow = lost_atoms_hint(300.0, 2523.0)
    assert slow == "; the fastest grain left moves at 300 cm/s"
    gas = lost_atoms_hint(7440.0, 2523.0)
    assert gas.startswith("; the fastest grain left moves at 7.44e+03 cm/s (2.9 v_pass)")
    assert f"from {FLAT_WALL_PASS * 2523.0:.3g} cm/s it passes through a flat wall" in gas
    assert "(raise gamma_n or lower the drive)" in gas and "\n" not in gas
    assert lost_atoms_hint(7440.0, None) == "; the fastest grain left moves at 7.44e+03 cm/s"


@pytest.mark.parametrize("np_", [1, 2])
def test_bad_command_fails_with_lammps_message(tmp_path: Path, np_: int) -> None:
    rundir = tiny(tmp_path)
    _break_deck(rundir, "compute         ke_grains grains ke\n", "compute         ke_grains grains kee\n")
    out = run_rundir(rundir, np=np_, progress=False)
    assert (out.state, out.exit_code) == ("failed", 1)
    assert out.reason.startswith("ERROR: Unrecognized compute style 'kee'")
    assert read_status(rundir)["state"] == "failed"
    assert read_status(rundir)["reason"] == out.reason


# ------------------------------------------------------------------------------------------------------------
# interruption


def _start_cli(*args: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "shakerdeck", "run", *args, "--no-progress"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for(cond, timeout: float = 60.0) -> None:
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > timeout:
            raise AssertionError("condition not reached in time")
        time.sleep(0.02)


def test_sigint_cancels_cleanly_and_resume_finishes(tmp_path: Path) -> None:
    rundir = tiny(tmp_path, average_cycles=20)
    proc = _start_cli(str(rundir))
    _wait_for(lambda: read_status(rundir).get("steps_done", 0) > 0 or proc.poll() is not None)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    status = read_status(rundir)
    assert status["state"] == "cancelled" and "SIGINT" in status["reason"]
    assert "--resume" in err
    assert main(["run", str(rundir), "--no-progress"]) == 2  # refuses: interrupted, not done
    assert main(["run", str(rundir), "--no-progress", "--resume"]) == 0
    m = manifest(rundir)
    assert dump_steps(rundir / m["dump"]["file"]) == expected_dump_steps(m)


def test_sigterm_stops_mpi_ranks_and_cancels(tmp_path: Path) -> None:
    rundir = tiny(tmp_path, average_cycles=20)
    proc = _start_cli(str(rundir), "--np", "2")
    _wait_for(lambda: read_status(rundir).get("steps_done", 0) > 0 or proc.poll() is not None)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert read_status(rundir)["state"] == "cancelled"

    _wait_for(lambda: not _engine_processes(rundir), timeout=20)  # no orphaned rank keeps running


def _engine_processes(rundir: Path) -> list[int]:
    """Processes running ``lmp`` with ``rundir`` as their working directory."""
    out = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            cwd = os.readlink(f"/proc/{pid}/cwd")
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        if cwd == str(rundir.resolve()) and b"lmp" in cmd:
            out.append(int(pid))
    return out


def test_concurrent_run_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from shakerdeck.rundir.status import run_lock

    rundir = tiny(tmp_path)
    with run_lock(rundir):
        code = subprocess.run(
            [sys.executable, "-m", "shakerdeck", "run", str(rundir), "--no-progress"],
            cwd=ROOT,
            capture_output=True,
            text=True,
        )
    assert code.returncode == 2 and "being run right now" in code.stderr
    assert read_status(rundir)["state"] == "generated"


KILLER = textwrap.dedent("""
    import json, os, signal, sys, threading, time
    from pathlib import Path
    from shakerdeck.run.engine import run_rundir
    rundir = Path(sys.argv[1])
    def killer():
        # kill -9 ourselves in the middle of the averaging phase, once a restart of it exists
        while True:
            try:     # the run makes restart/ when it starts: the thread may look before that on a loaded machine
                sides = list((rundir / "restart").glob("*.json"))
            except OSError:
                sides = []
            for side in sides:
                try:
                    info = json.loads(side.read_text())
                except (OSError, ValueError):
                    continue
                if info["run_index"] == 2 and info["offset"] >= 2 * int(sys.argv[2]):
                    time.sleep(0.002)   # a moment past the restart; a fast build must not finish meanwhile
                    os.kill(os.getpid(), signal.SIGKILL)
            time.sleep(0.005)
    threading.Thread(target=killer, daemon=True).start()
    run_rundir(rundir, progress=False)
    print("FINISHED")
""")


@pytest.mark.parametrize("dump_format", ["binary", "text"])
def test_resume_after_kill9_is_bit_identical(tmp_path: Path, dump_format: str) -> None:
    ref = tiny(
        tmp_path,
        "ref",
        average_cycles=40,  # the kill lands after 2 of them: ample margin, also on a
        dump_format=dump_format,
    )  # fast build (12 finished within the killer's old 50 ms)
    assert manifest(ref)["dump"]["file"].endswith({"binary": ".bin", "text": ".txt"}[dump_format])
    killed = tmp_path / "killed"
    shutil.copytree(ref, killed)
    assert run_rundir(ref, progress=False).state == "done"

    spc = manifest(ref)["derived"]["steps_per_cycle"]
    proc = subprocess.run(
        [sys.executable, "-c", KILLER, str(killed), str(spc)], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == -signal.SIGKILL, proc.stdout + proc.stderr
    status = read_status(killed)
    assert status["state"] == "running"  # what kill -9 leaves behind
    point = list_restarts(killed)[-1]
    assert point.run_index == 2 and point.offset < manifest(ref)["derived"]["average_steps"]
    assert main(["run", str(killed), "--no-progress"]) == 2  # stale "running": resume or force

    assert main(["run", str(killed), "--no-progress", "--resume"]) == 0
    assert read_status(killed)["state"] == "done"
    m = manifest(ref)
    # the finished run's dump: every expected frame exactly once, byte for byte the uninterrupted one
    assert dump_steps(killed / m["dump"]["file"]) == expected_dump_steps(m)
    assert (killed / m["dump"]["file"]).read_bytes() == (ref / m["dump"]["file"]).read_bytes()
    # final positions, velocities and angular velocities, %.17g: bit-identical
    a, b = read_final_dump(ref / FINAL_DUMP), read_final_dump(killed / FINAL_DUMP)
    for col in ("x", "y", "vx", "vy", "omegaz"):
        assert np.array_equal(a[col], b[col]), col
    assert (ref / FINAL_DUMP).read_bytes() == (killed / FINAL_DUMP).read_bytes()


def test_resume_actions_skip_finished_work(tmp_path: Path) -> None:
    rundir = tiny(tmp_path)
    plan = read_plan(rundir / "in.lammps")
    settings = Settings.from_rundir(rundir)
    run = plan.runs[1]
    point = RestartPoint(rundir / "restart" / "restart.1", 1, run.index, 0, 10, plan.sha256)
    acts = build_actions(plan, settings, point)
    texts = [a for a in acts if isinstance(a, str)]
    assert texts.count(f"read_restart restart/{point.file.name}") == 1
    assert not any(t.startswith(("read_data", "set ", "velocity")) for t in texts)
    chunks = [a for a in acts if not isinstance(a, str)]
    assert {c.run_index for c in chunks} == {1, 2}  # the settle run is skipped
    assert sum(c.nsteps for c in chunks) == plan.runs[1].nsteps + plan.runs[2].nsteps


def test_plan_inlines_includes_and_resolves_variables(tmp_path: Path) -> None:
    (tmp_path / "phase.in").write_text("variable n equal 2*${half}\nrun ${n}\n")
    (tmp_path / "in.lammps").write_text(
        "variable half equal 150\n# shakerdeck:phase settle\ninclude phase.in\nrun &\n  50 # fifty\n"
    )
    plan = read_plan(tmp_path / "in.lammps")
    assert [(r.nsteps, r.phase) for r in plan.runs] == [(300, "settle"), (50, "settle")]
    acts = build_actions(plan, Settings(chunk_steps=100), None)
    assert not any(isinstance(a, str) and a.startswith(("include", "run")) for a in acts)
    assert [a.nsteps for a in acts if not isinstance(a, str)] == [100, 100, 100, 50]


# ------------------------------------------------------------------------------------------------------------
# dump bookkeeping and lost-grain counting (pure functions)


def _frame(step: int, ids: list[int]) -> str:
    rows = "".join(f"{i} 1 {i}.0 0 0\n" for i in ids)
    return (
        f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(ids)}\nITEM: BOX BOUNDS ff ff pp\n"
        f"0 1\n0 1\n0 1\nITEM: ATOMS id type x y z\n{rows}"
    )


def test_trim_and_dedupe_dump(tmp_path: Path) -> None:
    path = tmp_path / "d.txt"
    path.write_text(_frame(0, [1, 2]) + _frame(10, [1, 2]) + _frame(20, [1, 2]) + _frame(30, [1])[:40])
    assert trim_dump(path, 10) == 2
    assert dump_steps(path) == [0, 10]
    # a resumed run writes its restart frame again (other atom order): the first complete copy stays
    path.write_text(path.read_text() + _frame(10, [2, 1]) + _frame(20, [1, 2]))
    assert dedupe_dump(path) == 1
    assert path.read_text() == _frame(0, [1, 2]) + _frame(10, [1, 2]) + _frame(20, [1, 2])
    # a cut-off first copy loses to the complete second one
    path.write_text(_frame(0, [1, 2])[:-5])
    assert trim_dump(path, 0) == 0 and path.read_text().endswith("\n")
    path.write_text(path.read_text() + _frame(0, [2, 1]))
    assert dedupe_dump(path) == 1 and path.read_text() == _frame(0, [2, 1])


def _bin_frame(step: int, ids: list[int]) -> bytes:
    table = np.array([[i, 1, float(i), 0.0, 0.0] for i in ids])
    return frame_bytes(step, ["id", "type", "x", "y", "z"], table, [(0, 1), (0, 1), (0, 1)], "ff ff pp")


def test_trim_and_dedupe_binary_dump(tmp_path: Path) -> None:
    """The binary twin of the text case above, checked with the tests' own parse of the layout."""
    path = tmp_path / "d.bin"
    full = [_bin_frame(0, [1, 2]), _bin_frame(10, [1, 2]), _bin_frame(20, [1, 2])]
    for cut in (3, 40, len(_bin_frame(30, [1])) - 1):  # the kill landed in the marker, the header, the values
        path.write_bytes(b"".join(full) + _bin_frame(30, [1])[:cut])
        assert trim_dump(path, 10) == 2
        assert path.read_bytes() == b"".join(full[:2]) and dump_steps(path) == [0, 10]
    # a resumed run writes its restart frame again (other atom order): the first complete copy stays
    path.write_bytes(path.read_bytes() + _bin_frame(10, [2, 1]) + _bin_frame(20, [1, 2]))
    assert dedupe_dump(path) == 1
    assert path.read_bytes() == b"".join(full)
    assert [t[:, 0].tolist() for _, _, t in binary_frames(path)] == [[1, 2]] * 3
    assert dedupe_dump(path) == 0 and trim_dump(path, 20) == 0 and path.read_bytes() == b"".join(full)
    # a frame cut off before the restart step is cut too (LAMMPS rewrites the restart step's frame)
    path.write_bytes(full[0] + full[1][:-8])
    assert trim_dump(path, 10) == 1 and path.read_bytes() == full[0]
    assert not list(tmp_path.glob(".*.tmp"))


def test_count_escaped() -> None:
    types = np.array([2, 2, 2, 1, 1, 1, 1])
    x = np.array([0.0, 10.0, 0.0, 5.0, -1.0, 11.0, 5.0])
    y = np.array([0.0, 0.0, 20.0, 5.0, 5.0, 5.0, 25.0])
    assert count_escaped(types, x, y, (1,), (2,)) == 3
    assert count_escaped(types, x, y, (1,), ()) is None
    # a lid above the highest wall particle (flat upper walls): the grain at y = 25 is inside below y = 30
    assert count_escaped(types, x, y, (1,), (2,), ceiling=30.0) == 2
    assert count_escaped(types, x, y, (1,), (2,), ceiling=4.0) == 4


def test_missing_rundir_and_bad_flags(tmp_path: Path) -> None:
    assert main(["run", str(tmp_path / "nope"), "--no-progress"]) == 2
    rundir = tiny(tmp_path)
    assert main(["run", str(rundir), "--np", "0", "--no-progress"]) == 2
    assert main(["run", str(rundir), "--resume", "--force", "--no-progress"]) == 2
    assert read_status(rundir)["state"] == "generated"
