"""Sweeps: a local sweep of 4 small points on 2 cores against the same points one after another (speed-up,
target ≥ 1.8×), and the SLURM submit-to-done overhead per point on the local single-node SLURM.

Points: ``examples/tiny.toml`` (50 grains) with 40 averaging cycles, seeds 1–4. The SLURM part starts the
project's test cluster (tools/slurm/start-slurm.sh, root only) when none is running and stops it afterwards.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

from shakerdeck.campaigns.batch import submit, sweep_status
from shakerdeck.campaigns.campaign import create_sweep
from shakerdeck.resources import examples_dir
from shakerdeck.specification.schema import load_spec

POINTS = 4
PARAMS = {"seed": list(range(1, POINTS + 1)), "average_cycles": [40]}
REPO = Path(__file__).resolve().parents[1]


def _sweep(root: Path):
    spec = examples_dir() / "tiny.toml"
    return create_sweep(load_spec(spec), PARAMS, root, spec_path=spec, progress=False)


def _local(root: Path, k: int) -> float:
    sweep = _sweep(root)
    t0 = time.perf_counter()
    sub = submit(sweep, max_parallel=k, progress=False)
    elapsed = time.perf_counter() - t0
    if sub.failed:
        raise RuntimeError(f"{sub.failed} point(s) failed in {root}")
    return elapsed


def _slurm(root: Path) -> float | None:
    if shutil.which("sbatch") is None:
        print("SLURM: sbatch not on PATH; skipped (run as root to let the benchmark start the test cluster)")
        return None
    sweep = _sweep(root)
    t0 = time.perf_counter()
    sub = submit(sweep, scheduler="slurm")
    tasks = [f"{sub.job_id}_{t}" for t in range(POINTS)]
    while True:
        out = subprocess.run(
            ["squeue", "-h", "-r", "-j", str(sub.job_id), "-o", "%i"], capture_output=True, text=True, check=False
        ).stdout.split()
        if not any(t in out for t in tasks) and all(s.state in ("done", "failed") for s in sweep_status(sweep)):
            break
        if time.perf_counter() - t0 > 600:
            raise RuntimeError("SLURM array not done after 600 s")
        time.sleep(0.05)
    elapsed = time.perf_counter() - t0
    bad = [s.line() for s in sweep_status(sweep) if s.state != "done"]
    if bad:
        raise RuntimeError(f"SLURM points not done: {bad}")
    return elapsed


def main() -> None:
    cores = len(os.sched_getaffinity(0))
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp)
        serial = _local(base / "serial", 1)
        parallel = _local(base / "parallel", 2)
        print(f"local sweep, {POINTS} tiny points ({cores} cores available)")
        print(f"  one after another (K=1):   {serial:7.2f} s")
        print(f"  2 in parallel (K=2):       {parallel:7.2f} s")
        print(f"  speed-up:                  {serial / parallel:7.2f} x   (target >= 1.8)")
        started = False
        env = {**os.environ, "SLURM_LOCAL_DIR": os.environ.get("SLURM_LOCAL_DIR", "/tmp/shakerdeck-slurm")}
        if os.geteuid() == 0 and (REPO / "tools/slurm/start-slurm.sh").is_file():
            r = subprocess.run(
                [str(REPO / "tools/slurm/start-slurm.sh")], env=env, capture_output=True, text=True, check=False
            )
            started = r.returncode == 0 and "already running" not in r.stdout
            if r.returncode != 0:
                print(f"SLURM: could not start the test cluster: {r.stderr.strip().splitlines()[-1:]}")
        try:
            t_slurm = _slurm(base / "slurm")
        finally:
            if started:
                subprocess.run([str(REPO / "tools/slurm/stop-slurm.sh")], env=env, capture_output=True, check=False)
        if t_slurm is not None:
            print(f"SLURM array of the same {POINTS} points, submit to done: {t_slurm:7.2f} s")
            print(f"  overhead vs local K=2:     {(t_slurm - parallel) / POINTS:7.2f} s per point")


if __name__ == "__main__":
    main()
