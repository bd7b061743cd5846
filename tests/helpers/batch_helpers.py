"""Shared set-up for the sweep/batch tests: sweep folders of stand-in runs and of real tiny runs.

The stand-in runner behaves like ``shakerdeck run RUNDIR`` as far as the batch layer can see: it writes
``status.json`` (running → done | failed | cancelled, atomically), sleeps ``RUNDIR/standin.json``'s
``seconds``, fails with a LAMMPS-like reason when ``in.lammps`` holds ``CORRUPT``, turns SIGINT/SIGTERM into
``cancelled``, and appends one line per start to ``RUNDIR/starts.log`` so that tests can count reruns.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from shakerdeck.campaigns.campaign import create_sweep
from shakerdeck.campaigns.plan import SweepRecord, plan_points
from shakerdeck.specification.schema import load_spec

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"

STANDIN = r"""
import json, os, signal, socket, sys, time
from datetime import UTC, datetime

def write(rundir, state, reason=None, **extra):
    data = {"state": state, "reason": reason, "updated": datetime.now(UTC).isoformat(), "cycles_done": 0,
            "engine": "standin", "host": socket.gethostname(), "pid": os.getpid(), **extra}
    tmp = os.path.join(rundir, ".status.json.tmp")
    with open(tmp, "w") as fh:
        json.dump(data, fh)
    os.replace(tmp, os.path.join(rundir, "status.json"))

def stop(signum, frame):
    write(rundir, "cancelled", f"interrupted by signal {signum}", started=started)
    sys.exit(130)

assert sys.argv[1] == "run", sys.argv
rundir = sys.argv[2]
started = time.time()
with open(os.path.join(rundir, "starts.log"), "a") as fh:
    fh.write(f"{started} {' '.join(sys.argv[1:])} {os.environ.get('SLURM_JOB_ID', '')}\n")
signal.signal(signal.SIGINT, stop)
signal.signal(signal.SIGTERM, stop)
write(rundir, "running", started=started)
deck = open(os.path.join(rundir, "in.lammps")).read()
if "CORRUPT" in deck:
    write(rundir, "failed", "LAMMPS error: Unknown command: CORRUPT (in.lammps line 1)", started=started)
    sys.exit(1)
time.sleep(json.load(open(os.path.join(rundir, "standin.json")))["seconds"])
with open(os.path.join(rundir, "result.txt"), "w") as fh:
    fh.write("finished\n")
write(rundir, "done", started=started, finished=time.time())
"""


def standin_runner(tmp: Path) -> list[str]:
    """Command prefix of the stand-in ``shakerdeck``."""
    script = tmp / "standin_shakerdeck.py"
    script.write_text(STANDIN)
    return [sys.executable, str(script)]


def standin_sweep(root: Path, n: int, *, seconds: float = 0.5, spec_hash: str = "sha256:standin") -> SweepRecord:
    """A sweep folder of ``n`` stand-in points (``gamma_n`` = 100, 200, …) laid out as by ``create_sweep``."""
    params = {"gamma_n": [100.0 * (i + 1) for i in range(n)]}
    sweep = SweepRecord(root.resolve(), spec_hash, params, plan_points(params))
    root.mkdir(parents=True)
    (root / "sweep.json").write_text(json.dumps(sweep.to_json()))
    for p in sweep.points:
        d = sweep.rundir(p)
        d.mkdir()
        (d / "manifest.json").write_text(json.dumps({"seed": 1, "standin": True}))
        (d / "in.lammps").write_text("# stand-in deck\nrun 10\n")
        (d / "standin.json").write_text(json.dumps({"seconds": seconds}))
    return sweep


def tiny_sweep(root: Path, params: dict[str, list]) -> SweepRecord:
    """A real sweep of ``examples/tiny.toml`` (no progress bar)."""
    return create_sweep(load_spec(TINY), params, root, spec_path=TINY, progress=False)


def cli(*args: str, env: dict[str, str] | None = None, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """``python -m shakerdeck ARGS`` from the repository root."""
    e = dict(os.environ if env is None else env)
    e["PYTHONPATH"] = str(REPO) + (":" + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    return subprocess.run(
        [sys.executable, "-m", "shakerdeck", *args],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=e,
        timeout=timeout,
        check=False,
    )


def assert_one_line_error(r: subprocess.CompletedProcess[str], *needles: str) -> None:
    """Non-zero exit, exactly one line on stderr, no traceback, naming each needle."""
    assert r.returncode != 0, r
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("shakerdeck: error:"), r.stderr
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


BAD_LINE = "CORRUPT_deck_line"


def corrupt_deck(rundir: Path) -> str:
    """Put an unknown command at the top of ``RUNDIR/in.lammps``; returns the original text."""
    deck = rundir / "in.lammps"
    text = deck.read_text()
    deck.write_text(f"{BAD_LINE}\n{text}")
    return text


def dump_mtimes(sweep: SweepRecord, points) -> dict[str, int]:
    """``st_mtime_ns`` of every file under each point's ``dumps/`` (and its ``status.json``)."""
    out = {}
    for p in points:
        d = sweep.rundir(p)
        for f in [*sorted((d / "dumps").glob("*")), d / "status.json"]:
            out[str(f.relative_to(sweep.path))] = f.stat().st_mtime_ns
    return out


def run_state(rundir: Path) -> dict:
    """``RUNDIR/status.json`` as a dict (empty while absent or being replaced)."""
    try:
        return json.loads((rundir / "status.json").read_text())
    except (OSError, ValueError):
        return {}


def interrupt_when(
    args: list[str], ready: Callable[[], bool], what: str, timeout: float = 120, poll: float = 0.05
) -> str:
    """Start ``python -m shakerdeck ARGS``, wait until ``ready()`` holds, Ctrl-C it (SIGINT), assert it exits
    with 130, and return its stderr; ``what`` names the command in the failure message if it never got ready."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "shakerdeck", *args], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if ready():
                break
            time.sleep(poll)
        else:
            raise AssertionError(f"the {what} did not get going")
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 130, err
        return err
    finally:
        if proc.poll() is None:
            proc.kill()


def map_plan(spec: str | Path, x: str, y: str, *, at: Sequence[str] = (), **kw: Any):
    """``regime.runner.plan_map`` of the spec file and the option texts, read as ``shakerdeck map`` reads them."""
    from shakerdeck.regime.axes import parse_axis
    from shakerdeck.regime.runner import plan_map
    from shakerdeck.studies.knobs import parse_knob

    return plan_map(
        load_spec(spec), parse_axis(x, "--x"), parse_axis(y, "--y"), at=[parse_knob(t, "--at") for t in at], **kw
    )
