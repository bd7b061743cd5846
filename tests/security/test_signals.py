"""Signals outside LAMMPS: Ctrl-C (SIGINT) and SIGTERM of the reference engine, of a study's reference point and
of ``sweep`` while it stages its points.

* The reference engine runs numba kernels: a signal that comes while one runs is acted on between two chunks.
  The run ends ``cancelled`` (exit 130, one line naming ``--resume``, no traceback), leaves its checkpoint, and
  ``--resume`` continues it to a dump byte for byte the uninterrupted run's (the engine is deterministic, and its
  steps do not depend on how they are split into chunks).
* A study (the layer under ``crosscheck`` and ``map``) interrupted while a reference point runs reruns that point
  when the same command is given again, instead of skipping it as failed.
* SIGTERM of ``sweep`` cleans its staging folder as Ctrl-C does, exit 130.

Every signal is sent once the process has reached a state seen from outside (``status.json``, a staging folder),
never after a fixed sleep.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from helpers.fault_harness import REPO, TINY, assert_no_traceback, cli, copy_run, status
from helpers.manifests import manifest_view

from shakerdeck.deck.render import generate
from shakerdeck.reference.rundir import CHECKPOINT
from shakerdeck.run.engine import run_rundir
from shakerdeck.specification.schema import load_spec, with_overrides

DUMP = "dumps/dump.avg.bin"
#: the tiny spec averaged long enough (about 70 chunks of the reference engine) that a signal finds it running
LONG = {"average_cycles": 12}


def _wait(cond: Callable[[], bool], what: str, timeout: float = 120.0) -> None:
    end = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < end, f"{what}: not reached in {timeout} s"
        time.sleep(0.02)


def _start(*args: str) -> subprocess.Popen[str]:
    """``python -m shakerdeck ARGS`` in the background (SIGINT at its default: see tests/conftest.py)."""
    return subprocess.Popen(
        [sys.executable, "-m", "shakerdeck", *args],
        cwd=REPO,
        text=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )


def _stop(proc: subprocess.Popen[str], sig: signal.Signals) -> str:
    """Send ``sig``, wait for the exit; returns stderr."""
    try:
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return err


@pytest.fixture(scope="module")
def template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A generated, never run, tiny run folder with a longer averaging phase."""
    spec = with_overrides(load_spec(TINY), LONG)
    return generate(spec, tmp_path_factory.mktemp("signals") / "template")


@pytest.fixture(scope="module")
def uninterrupted(template: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``template`` run once by the reference engine without a signal."""
    ref = copy_run(template, tmp_path_factory.mktemp("signals-ref") / "run")
    assert run_rundir(ref, engine="reference", progress=False).state == "done"
    return ref


def _averaging_from(rundir: Path) -> int:
    """Deck steps done when the averaging (the dump) starts: settling + transient."""
    phases = manifest_view(rundir)["phases"]
    return int(phases["settle_steps"]) + int(phases["transient_steps"])


@pytest.mark.parametrize(
    ("sig", "phase"), [(signal.SIGINT, "average"), (signal.SIGTERM, "settle"), (signal.SIGTERM, "average")]
)
def test_a_signal_cancels_the_reference_engine_and_resume_continues_it(
    sig: signal.Signals, phase: str, template: Path, uninterrupted: Path, tmp_path: Path
) -> None:
    rundir = copy_run(template, tmp_path / "run")
    after = _averaging_from(rundir) if phase == "average" else 0
    proc = _start("run", str(rundir), "--engine", "reference", "--no-progress")
    _wait(lambda: status(rundir).get("steps_done", 0) > after or proc.poll() is not None, "the run going")
    assert proc.poll() is None, "the run ended before the signal"
    err = _stop(proc, sig)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "SystemError" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "cancelled" in lines[0] and f"shakerdeck run {rundir} --resume" in lines[0], err
    st = status(rundir)
    assert st["state"] == "cancelled", st
    assert ("SIGINT" if sig == signal.SIGINT else f"signal {int(sig)}") in st["reason"], st
    assert after < st["steps_done"] < st["total_steps"], st
    assert (rundir / CHECKPOINT).is_file(), "no checkpoint to continue from"
    assert not (rundir / DUMP).exists(), "an interrupted run left a dump that looks complete"
    assert (rundir / (DUMP + ".part")).is_file() == (phase == "average")

    r = cli("run", str(rundir), "--resume", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert "starts it over" not in r.stderr, r.stderr  # continued from the checkpoint
    assert status(rundir)["state"] == "done"
    assert (rundir / DUMP).read_bytes() == (uninterrupted / DUMP).read_bytes()
    assert not (rundir / CHECKPOINT).exists() and not (rundir / (DUMP + ".part")).exists()


def test_an_interrupted_reference_point_of_a_study_is_rerun_not_skipped(tmp_path: Path) -> None:
    """SIGTERM of a study while its reference point runs (its points get SIGINT inside the numba kernel); the same
    command then completes that point, and its dump is the one an uninterrupted run of it gives."""
    out = tmp_path / "study"
    args = [
        "study",
        str(TINY),
        "--vary",
        "engine=reference",
        "--at",
        "average_cycles=12",
        "-o",
        str(out),
        "--max-parallel",
        "1",
        "--no-progress",
    ]
    point = out / "p0001"
    proc = _start(*args)
    _wait(lambda: status(point).get("steps_done", 0) > 0 or proc.poll() is not None, "the reference point going")
    assert proc.poll() is None, "the study ended before the signal"
    err = _stop(proc, signal.SIGTERM)
    assert proc.returncode == 130, err
    assert_no_traceback(subprocess.CompletedProcess(args, 130, "", err))
    st = status(point)
    assert st["state"] == "cancelled" and st["engine"] == "reference", st

    r = cli(*args)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "2 points: 2 done" in r.stdout, r.stdout
    assert status(point)["state"] == "done"
    again = copy_run(point, tmp_path / "again")
    assert run_rundir(again, engine="reference", force=True, progress=False).state == "done"
    assert (point / DUMP).read_bytes() == (again / DUMP).read_bytes()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_during_sweep_staging_leaves_no_staging_folder(sig: signal.Signals, tmp_path: Path) -> None:
    out = tmp_path / "sw"
    proc = _start("sweep", str(TINY), "-p", "gamma_n=lin:100:10000:200", "-o", str(out), "--no-progress")

    def staging_points() -> int:
        return sum(1 for _ in tmp_path.glob(".sw.*/p*")) + sum(1 for _ in out.glob(".sw.*/p*"))

    _wait(lambda: staging_points() > 0 or proc.poll() is not None, "the sweep staging its points")
    assert proc.poll() is None, "the sweep ended before the signal"
    err = _stop(proc, sig)
    assert proc.returncode == 130, err
    assert "Traceback" not in err, err
    assert [p.name for p in tmp_path.iterdir()] in ([], ["sw"]), list(tmp_path.iterdir())
    leftovers = [p.name for p in out.iterdir()] if out.exists() else []
    assert leftovers == [], leftovers
    shutil.rmtree(out, ignore_errors=True)


STUCK = r"""
import sys
from shakerdeck.reference import integrator
from shakerdeck.cli import main
orig = integrator.Simulation.run
calls = {"n": 0}
def run(self, nsteps):
    calls["n"] += 1
    if calls["n"] == 3:               # one chunk that holds the main thread inside numba for minutes
        print("STUCK", flush=True)
        nsteps = 10 ** 9
    return orig(self, nsteps)
integrator.Simulation.run = run
sys.exit(main(["run", sys.argv[1], "--engine", "reference", "--no-progress"]))
"""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_chunk_that_holds_the_signal_up_is_stopped_by_the_watchdog(
    sig: signal.Signals, template: Path, uninterrupted: Path, tmp_path: Path
) -> None:
    """A signal the main thread cannot note for REFERENCE_GRACE s (one chunk inside numba): the watchdog records
    ``cancelled`` and exits 130; no checkpoint is left, so ``--resume`` starts the run over, to the same dump."""
    from shakerdeck.run.reference_driver import REFERENCE_GRACE as STUCK_GRACE

    rundir = copy_run(template, tmp_path / "run")
    proc = subprocess.Popen(
        [sys.executable, "-c", STUCK, str(rundir)],
        cwd=REPO,
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "STUCK"
        t0 = time.monotonic()
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=STUCK_GRACE + 60)
        waited = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert waited >= STUCK_GRACE * 0.9
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    st = status(rundir)
    assert st["state"] == "cancelled" and "watchdog" in st["reason"], st
    assert not (rundir / CHECKPOINT).exists()
    r = cli("run", str(rundir), "--resume", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert "starts it over" in r.stderr, r.stderr
    assert (rundir / DUMP).read_bytes() == (uninterrupted / DUMP).read_bytes()


GENERATE_TERMINATED = r"""
import os, signal, sys
from shakerdeck.deck import geometry
from shakerdeck.cli import main
orig = geometry.write_data
def write_data(*a, **k):              # SIGTERM while the staging folder is half written
    orig(*a, **k)
    os.kill(os.getpid(), signal.SIGTERM)
geometry.write_data = write_data
sys.exit(main(["generate", sys.argv[1], "-o", sys.argv[2]]))
"""


def test_sigterm_during_generate_leaves_no_staging_folder(tmp_path: Path) -> None:
    r = subprocess.run(
        [sys.executable, "-c", GENERATE_TERMINATED, str(TINY), str(tmp_path / "run")],
        cwd=REPO,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        timeout=120,
        check=False,
    )
    assert r.returncode == 130, r.stderr
    assert r.stderr.strip() == "shakerdeck: terminated by signal 15", r.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_backgrounded_submit_stops_its_points_at_once(tmp_path: Path) -> None:
    """A submit started with SIGINT ignored (a background job of a shell) stops its points with SIGINT when it
    gets SIGTERM: they hear it (end ``cancelled`` at once), instead of ignoring it until the SIGKILL 30 s later."""
    from shakerdeck.campaigns.campaign import create_sweep
    from shakerdeck.specification.schema import load_spec

    sweep = create_sweep(load_spec(TINY), {"average_cycles": [40]}, tmp_path / "sw", spec_path=TINY, progress=False)
    point = sweep.rundir(sweep.points[0])
    proc = subprocess.Popen(
        [sys.executable, "-m", "shakerdeck", "submit", str(sweep.path), "--no-progress"],
        cwd=REPO,
        text=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )
    _wait(lambda: status(point).get("steps_done", 0) > 0 or proc.poll() is not None, "the point going")
    assert proc.poll() is None, "the submit ended before the signal"
    t0 = time.monotonic()
    err = _stop(proc, signal.SIGTERM)
    waited = time.monotonic() - t0
    assert proc.returncode == 130, err
    assert status(point)["state"] == "cancelled", status(point)
    assert waited < 20, f"the point took {waited:.0f} s to stop: it ignored SIGINT"
