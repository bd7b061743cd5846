"""`shakerdeck run` against plain `lmp -in` on the same deck: the engine's own overhead (target ≤ 5 %).

The paper's system (``examples/paper.toml``) shortened to a 0.3 s settle and 5 drive cycles. Every round runs,
as subprocesses in alternating order: the wheel's ``lmp -in in.lammps`` (the deck as written, its own
``restart`` command) and ``shakerdeck run RUNDIR --force --no-progress`` (CLI start-up, LAMMPS in-process in
chunks of one cycle, restart files, status updates, escaped-grain checks), each in its own copy of the run
directory. The machine's speed drifts by ±20 % between runs, so ratios are taken per round (median and range
over the rounds), in wall time and in the child's CPU time.

Where the difference goes, measured outside LAMMPS's integration loops (wall time minus the log's "Loop time"
lines), which the drift of the loops does not blur: the engine's excess over ``lmp -in`` per run (minimum over
the rounds, start-up included), and the cost of one more chunk (in this process: the engine with chunks of a
tenth of a cycle against one chunk per ``run``). From those and the plain run's speed, the ratio for the
paper's full run (1 s settle, 20 + 200 cycles) is projected.
"""

from __future__ import annotations

import argparse
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from shakerdeck.deck.render import generate
from shakerdeck.plugins.lammps_runtime import lmp_argv, lmp_env
from shakerdeck.run.engine import run_rundir
from shakerdeck.rundir.manifest import Manifest
from shakerdeck.specification.schema import load_spec, with_overrides

REPO = Path(__file__).resolve().parents[1]
OVERRIDES = {"settle_time": 0.3, "transient_cycles": 4, "average_cycles": 1}
FULL = {"settle_time": 1.0, "cycles": 220}  # the paper spec's run
LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps")
TARGET = 1.05


def _timed(argv: list[str], cwd: Path, env: dict[str, str] | None = None) -> tuple[float, float]:
    """Wall and CPU seconds (user + system of the child) of one subprocess."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, cwd=cwd, env=env, check=True, stdout=subprocess.DEVNULL, stdin=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime + r1.ru_stime) - (r0.ru_utime + r0.ru_stime)


def _loops(log: Path) -> float:
    """Seconds of LAMMPS's integration loops in ``log``."""
    return sum(float(t) for t, _ in LOOP.findall(log.read_text()))


def _outside_loops(rundir: Path, **kwargs: int) -> float:
    """Wall seconds of an in-process engine run outside LAMMPS's integration loops."""
    t0 = time.perf_counter()
    out = run_rundir(rundir, force=True, progress=False, **kwargs)
    wall = time.perf_counter() - t0
    if out.state != "done":
        raise RuntimeError(f"{rundir}: {out.state}: {out.reason}")
    return wall - _loops(rundir / "log.lammps")


def _shakerdeck() -> list[str]:
    exe = Path(sys.executable).parent / "shakerdeck"
    return [str(exe)] if exe.is_file() else [sys.executable, "-m", "shakerdeck"]


def _ratios(a: list[float], b: list[float]) -> tuple[float, float, float]:
    r = sorted(x / y for x, y in zip(a, b, strict=True))
    return statistics.median(r), r[0], r[-1]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds (default 5)")
    args = ap.parse_args([] if argv is None else argv)
    with tempfile.TemporaryDirectory(prefix="bench-overhead-") as tmp:
        root = Path(tmp)
        base = generate(with_overrides(load_spec(REPO / "examples" / "paper.toml"), OVERRIDES), root / "base")
        m = Manifest.read(base).as_layout1()
        d = m["derived"]
        spc = d["steps_per_cycle"]
        total_steps = d["settle_steps"] + d["transient_steps"] + d["average_steps"]
        chunks = sum(-(-n // spc) for n in (d["settle_steps"], d["transient_steps"], d["average_steps"]))
        print(
            f"paper system: {m['container']['n_grains']} grains + {m['container']['n_wall_particles']} wall "
            f"particles, {spc} steps/cycle; settle {OVERRIDES['settle_time']} s + "
            f"{OVERRIDES['transient_cycles'] + OVERRIDES['average_cycles']} cycles = {total_steps} steps "
            f"({chunks} engine chunks); {args.rounds} interleaved rounds"
        )
        plain_dir, engine_dir = root / "plain", root / "engine"
        for target in (plain_dir, engine_dir):
            shutil.copytree(base, target)
            for sub in ("dumps", "restart"):
                (target / sub).mkdir(exist_ok=True)
        plain_cmd = [*lmp_argv(1), "-nocite", "-screen", "none", "-in", "in.lammps"]
        env = lmp_env()
        engine_cmd = [*_shakerdeck(), "run", str(engine_dir), "--force", "--no-progress"]

        rows: dict[str, list[float]] = {k: [] for k in ("pw", "pc", "pl", "ew", "ec", "el", "fine", "whole")}
        fine_dir = root / "fine"
        shutil.copytree(base, fine_dir)
        fine = {"chunk_steps": max(1, spc // 10), "restart_every_chunks": 10 * _restart_every(m)}
        runs = [n for n in (d["settle_steps"], d["transient_steps"], d["average_steps"]) if n]
        fine_chunks = sum(-(-n // fine["chunk_steps"]) for n in runs)
        _timed(plain_cmd, plain_dir, env)  # warm-up: page cache, .pyc files
        _timed(engine_cmd, engine_dir)
        for k in range(args.rounds):
            order = ("plain", "engine") if k % 2 == 0 else ("engine", "plain")
            for what in order:
                if what == "plain":
                    w, c = _timed(plain_cmd, plain_dir, env)
                    rows["pw"].append(w)
                    rows["pc"].append(c)
                    rows["pl"].append(_loops(plain_dir / "log.lammps"))
                else:
                    w, c = _timed(engine_cmd, engine_dir)
                    rows["ew"].append(w)
                    rows["ec"].append(c)
                    rows["el"].append(_loops(engine_dir / "log.lammps"))
            rows["fine"].append(_outside_loops(fine_dir, **fine))
            rows["whole"].append(_outside_loops(fine_dir, chunk_steps=10**12))
            print(
                f"round {k + 1}: lmp -in {rows['pw'][-1]:.2f} s ({rows['pc'][-1]:.2f} s CPU), shakerdeck run "
                f"{rows['ew'][-1]:.2f} s ({rows['ec'][-1]:.2f} s CPU)",
                flush=True,
            )

    wall = _ratios(rows["ew"], rows["pw"])
    cpu = _ratios(rows["ec"], rows["pc"])
    print(
        f"shakerdeck run / lmp -in, this deck: wall {wall[0]:.3f} (range {wall[1]:.3f} .. {wall[2]:.3f}), "
        f"CPU {cpu[0]:.3f} (range {cpu[1]:.3f} .. {cpu[2]:.3f})"
    )
    excess = min(
        (ew - el) - (pw - pl) for ew, el, pw, pl in zip(rows["ew"], rows["el"], rows["pw"], rows["pl"], strict=True)
    )
    per_chunk = max(0.0, (min(rows["fine"]) - min(rows["whole"])) / (fine_chunks - len(runs)))
    fixed = max(0.0, excess - per_chunk * chunks)
    print(
        f"engine's excess outside the integration loops: {excess:.3f} s per run (minimum over rounds): "
        f"{fixed:.3f} s once (CLI start-up, planning, final dump) + {per_chunk * 1e3:.2f} ms per chunk "
        f"(run set-up, status, escaped-grain check; from {fine_chunks} against {len(runs)} chunks)"
    )

    # the paper's full run: plain time scaled by steps, plus the engine's excess for that many chunks
    settle = round(FULL["settle_time"] / m["timestep"])
    full_steps = settle + FULL["cycles"] * spc
    full_chunks = -(-settle // spc) + FULL["cycles"]
    pl, pw = statistics.median(rows["pl"]), statistics.median(rows["pw"])
    plain_full = pl * full_steps / total_steps + (pw - pl)
    projected = (plain_full + fixed + per_chunk * full_chunks) / plain_full
    verdict = "OK" if projected <= TARGET else "ABOVE TARGET"
    print(
        f"projected for the paper's run ({FULL['settle_time']} s settle + {FULL['cycles']} cycles, "
        f"{full_steps} steps, {full_chunks} chunks; lmp -in ≈ {plain_full:.0f} s here): "
        f"shakerdeck run / lmp -in = {projected:.3f} (target ≤ {TARGET}): {verdict}"
    )


def _restart_every(manifest: dict) -> int:
    every = ((manifest.get("spec") or {}).get("run") or {}).get("restart_every_cycles", 1)
    return max(1, int(every))


if __name__ == "__main__":
    main(sys.argv[1:])
