"""Today's deck (stock fixes) against the fused one on the paper's system, shaken phase, serial, in one run.

Both decks are generated from ``examples/paper.toml`` (``[run] integrator = "stock"`` and ``"fused"``; the fused
deck also carries its own neighbour settings, see :func:`shakerdeck.specification.derived.neighbor_settings`). A shaken
state is made once: the stock deck's settle phase (1 s) and two drive cycles, written at phase 0. Each deck then
reads that state in its own LAMMPS instance, runs its commands up to the shaken phase (the settle ``run`` left
out) and one warm-up cycle; then the decks alternate, one drive cycle each, for ``ROUNDS`` rounds (the machine's
speed drifts; ratios are taken round by round). Printed: seconds per simulated second and ns per atom-step
(medians of LAMMPS's loop times), the speed-up (median of the rounds' ratios, of loop time and of this
process's CPU time: on a shared machine the CPU time is the steadier one), LAMMPS's own split of the loop
(Pair, Neigh, Comm, Modify, Output, Other; summed over the rounds), the Modify share round by round (median and
range: a round in which the process was preempted inside one section moves that section's share) and the
projected wall time of a 30-point study (1 s settle + 220 cycles per point, as many points at once as this
machine has cores) from the median per-step CPU time (what an idle core would take) and from the loop time (at
the present load).

Two more rows run the fused deck with the averaging dump the study's points write (the spec's
``snapshots_per_cycle`` frames per cycle, the deck's columns, sorted by id): ``fused+txt`` as a deck of ``[run]
dump_format = "text"`` writes it (text, ``%.10g``) and ``fused+bin`` as the default deck does, in LAMMPS's binary
format (a ``*.bin`` name; read by ``shakerdeck/analysis/dumpbin.py``). The study's projection is then given with
each: settle and transient at the dump-free deck's cost, the averaged cycles at the dumping deck's.

With ``SHAKERDECK_BENCH_BASELINE_PLUGIN=PATH`` (an older build of the plugin, e.g. main's), three more rows run in
a subprocess of their own each round (only the named plugin loaded): ``stock@base``, the stock-fix deck with that
plugin (today's deck with today's plugin, as the issue compares), ``fused@base``, the fused deck with that plugin
(the fused fix before this checkout's changes: its Modify share is the "before" of the same run), and
``fused@sub``, the fused deck with this checkout's plugin, so that the ratios compare processes alike (an
in-process row shares its process with the other decks' LAMMPS instances: a few per cent apart). Without it
``stock`` runs with this checkout's plugin and is the baseline. Loop times are LAMMPS's "Loop time" lines (no
set-up). On a shared machine the absolute numbers move with the load; the ratios, measured side by side, are the
robust part.
"""

from __future__ import annotations

import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shakerdeck.deck.parse import read_commands
from shakerdeck.deck.render import generate
from shakerdeck.plugins.lammps_runtime import new_lammps
from shakerdeck.rundir.manifest import Manifest
from shakerdeck.specification.schema import Spec, load_spec, with_overrides

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "examples" / "paper.toml"
ROUNDS = 7
STUDY_POINTS = 30
ANALYSIS_S = 1.1  # s per point, from docs (shakerdeck analyze of a full paper point); not measured here
SECTIONS = ("Pair", "Neigh", "Comm", "Modify", "Output", "Other")
LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
SECTION = re.compile(
    r"^(Pair|Bond|Kspace|Neigh|Comm|Output|Modify|Other)\s*\|\s*([0-9.eE+-]*)\s*\|"
    r"\s*([0-9.eE+-]+)\s*\|",
    re.MULTILINE,
)  # min (empty for Other), avg
#: commands of the deck that the benchmark leaves out (restart files and dumps are not what is compared)
DROPPED = frozenset({"restart", "dump", "dump_modify", "undump", "run"})


@dataclass
class Timing:
    """Loop seconds and steps of the timed rounds, and LAMMPS's section seconds summed over them."""

    loops: list[float] = field(default_factory=list)
    cpu: list[float] = field(default_factory=list)  # CPU seconds of this process over each round
    steps: int = 0
    natoms: int = 0
    sections: dict[str, float] = field(default_factory=lambda: dict.fromkeys(SECTIONS, 0.0))
    rounds: list[dict[str, float]] = field(default_factory=list)  # each round's section seconds

    def add_sections(self, sections: dict[str, float]) -> None:
        for k in SECTIONS:
            self.sections[k] += sections.get(k, 0.0)
        self.rounds.append({k: sections.get(k, 0.0) for k in SECTIONS})

    def per_step(self) -> list[float]:
        return [t / self.steps for t in self.loops]

    def cpu_per_step(self) -> list[float]:
        return [t / self.steps for t in self.cpu]

    def split(self) -> dict[str, float]:
        total = sum(self.sections.values())
        return {k: v / total for k, v in self.sections.items()} if total else {}

    def round_shares(self, section: str) -> list[float]:
        """``section``'s share of the loop in each round, sorted."""
        return sorted(r[section] / sum(r.values()) for r in self.rounds if sum(r.values()) > 0)


def paper_spec(integrator: str, **overrides: Any) -> Spec:
    return with_overrides(load_spec(PAPER), {"integrator": integrator, **overrides})


def deck_commands(rundir: Path, data: Path) -> list[str]:
    """The deck's commands up to its averaging phase, reading ``data``, without runs, restarts and dumps."""
    out: list[str] = []
    for cmd in read_commands(rundir / "in.lammps"):
        if cmd.marker == "phase average":
            break
        if not cmd.text or cmd.name in DROPPED:
            continue
        if cmd.name == "read_data":
            out.append(f"read_data {data}")
            continue
        out.append(cmd.text)
    return out


def shaken_state(root: Path, spec: Spec | None = None) -> Path:
    """The stock deck's state after its settle phase and two drive cycles (phase 0), as a data file (``spec``:
    the stock-fix spec to prepare, default the paper's)."""
    rundir = generate(spec or paper_spec("stock"), root / "prepare")
    plan = read_commands(rundir / "in.lammps")
    runs = [c for c in plan if c.name == "run"]
    data = root / "shaken.data"
    lmp = new_lammps()
    try:
        os.chdir(rundir)
        for cmd in plan:
            if cmd.marker == "phase average":
                break
            if not cmd.text or cmd.name in ("restart", "dump", "dump_modify", "undump"):
                continue
            if cmd is runs[1]:  # the transient run: two cycles, ending at phase 0
                lmp.command(f"run {2 * _steps_per_cycle(rundir)}")
                continue
            lmp.command(cmd.text)
        lmp.command(f"write_data {data}")
    finally:
        lmp.close()
    return data


def _steps_per_cycle(rundir: Path) -> int:
    spc = Manifest.read(rundir).steps_per_cycle
    if spc is None:
        raise RuntimeError(f"{rundir}: manifest without steps_per_cycle")
    return spc


def parse_last_run(log: str) -> tuple[float, int, int, dict[str, float]]:
    """Loop seconds, steps, atoms and section seconds of the last run in a LAMMPS log."""
    m = list(LOOP.finditer(log))[-1]
    tail = log[m.end() :]
    sections = {name: float(avg) for name, _mn, avg in SECTION.findall(tail.split("Nlocal")[0])}
    return float(m.group(1)), int(m.group(3)), int(m.group(4)), sections


class Deck:
    """One deck in its own LAMMPS instance, ready to run shaken cycles."""

    def __init__(self, name: str, rundir: Path, data: Path, log: Path, extra: tuple[str, ...] = ()) -> None:
        self.name, self.rundir, self.log = name, rundir, log
        self.spc = _steps_per_cycle(rundir)
        self.lmp = new_lammps(log=log)
        os.chdir(rundir)
        self.lmp.commands_list([*deck_commands(rundir, data), *extra])
        self.lmp.command(f"run {self.spc}")  # warm-up: neighbour lists, caches, first rebuilds
        self.timing = Timing()

    def cycle(self) -> float:
        c0 = time.process_time()
        self.lmp.command(f"run {self.spc}")
        cpu = time.process_time() - c0
        loop, steps, natoms, sections = parse_last_run(self.log.read_text())
        t = self.timing
        t.loops.append(loop)
        t.cpu.append(cpu)
        t.steps, t.natoms = steps, natoms
        t.add_sections(sections)
        return loop

    def close(self) -> None:
        self.lmp.close()


BASELINE_ENV = "SHAKERDECK_BENCH_BASELINE_PLUGIN"


def baseline_cycle(plugin: str, rundir: Path, data: Path, log: Path) -> tuple[float, float, int, dict[str, float]]:
    """One timed drive cycle of ``rundir``'s deck with only ``plugin`` loaded, in a fresh process: loop seconds,
    CPU seconds, steps and section seconds (after a warm-up cycle)."""
    proc = subprocess.run(
        [sys.executable, "-m", "benchmarks.bench_speed", "--baseline", plugin, str(rundir), str(data), str(log)],
        capture_output=True,
        text=True,
        check=False,
        cwd=REPO,
    )
    if proc.returncode:
        raise RuntimeError(f"baseline run failed: {proc.stderr[-1000:]}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    return out["loop"], out["cpu"], out["steps"], out["sections"]


def _baseline_child(plugin: str, rundir: Path, data: Path, log: Path) -> None:
    import lammps  # noqa: F401  (its import puts the installed plugin on LAMMPS_PLUGIN_PATH: undo that)

    os.environ["LAMMPS_PLUGIN_PATH"] = str(log.parent / "no-plugins")
    lmp = new_lammps(log=log, load_plugin=False)
    os.chdir(rundir)
    cmds = [f"plugin load {plugin}" if c.startswith("plugin ") else c for c in deck_commands(rundir, data)]
    lmp.commands_list(cmds)
    spc = _steps_per_cycle(rundir)
    lmp.command(f"run {spc}")
    c0 = time.process_time()
    lmp.command(f"run {spc}")
    cpu = time.process_time() - c0
    loop, steps, _natoms, sections = parse_last_run(log.read_text())
    lmp.close()
    print(json.dumps({"loop": loop, "cpu": cpu, "steps": steps, "sections": sections}))


def compare(
    decks: dict[str, Path],
    data: Path,
    root: Path,
    rounds: int = ROUNDS,
    extra: dict[str, tuple[str, ...]] | None = None,
    baseline: str | None = None,
) -> dict[str, Timing]:
    """Interleaved rounds of one drive cycle per deck (``extra``: commands added to a deck, by name; ``baseline``:
    a plugin to run the ``stock`` and ``fused`` decks with as well, and the ``fused`` deck with this checkout's,
    each in a subprocess per round: rows ``stock@base``, ``fused@base`` and ``fused@sub``); the timings of each."""
    here = Path.cwd()
    extra = extra or {}
    live = {name: Deck(name, rundir, data, root / f"log.{name}", extra.get(name, ())) for name, rundir in decks.items()}
    subs: dict[str, tuple[str, Path, Timing]] = {}
    if baseline:
        from shakerdeck.plugins import plugin_path

        # the same deck in a fresh process per round, each with only its plugin loaded: today's stock-fix deck
        # and the fused deck with the older build, and the fused deck with this checkout's (processes alike, so
        # their ratios are fair)
        subs = {
            "stock@base": (baseline, decks["stock"], Timing()),
            "fused@base": (baseline, decks["fused"], Timing()),
            "fused@sub": (str(plugin_path()), decks["fused"], Timing()),
        }
    try:
        for _ in range(rounds):
            for name, (plugin, rundir, t) in subs.items():
                loop, cpu, steps, sections = baseline_cycle(plugin, rundir, data, root / f"log.{name}")
                t.loops.append(loop)
                t.cpu.append(cpu)
                t.steps = steps
                t.add_sections(sections)
            for deck in live.values():
                deck.cycle()
    finally:
        for deck in live.values():
            deck.close()
        os.chdir(here)
    out = {name: deck.timing for name, deck in live.items()}
    for _plugin, _rundir, t in subs.values():
        t.natoms = out["stock"].natoms
    return {**{name: t for name, (_p, _r, t) in subs.items()}, **out}


def study_seconds(spec: Spec, per_step: float, cores: int, per_step_average: float | None = None) -> tuple[int, float]:
    """Steps of one full paper point and the wall seconds of the 30-point study at ``per_step`` s/step
    (``per_step_average``: the averaged cycles' cost, with their dump; default ``per_step``)."""
    from shakerdeck.specification.derived import derived

    d = derived(spec)
    shaken = int(d["settle_steps"] + d["transient_steps"])
    average = int(d["average_steps"])
    avg = per_step if per_step_average is None else per_step_average
    waves = -(-STUDY_POINTS // max(cores, 1))
    return shaken + average, waves * (shaken * per_step + average * avg + ANALYSIS_S)


def dump_commands(rundir: Path, root: Path) -> dict[str, tuple[str, ...]]:
    """The deck's averaging dump (its ``dump``/``dump_modify`` lines) as text (``%.10g``, as ``[run] dump_format =
    "text"`` writes it) and in binary (the default)."""
    cmds = [c for c in read_commands(rundir / "in.lammps") if c.name in ("dump", "dump_modify")]
    dump = next(c for c in cmds if c.name == "dump")
    modify = next(c for c in cmds if c.name == "dump_modify" and c.words[1] == dump.words[1])
    words = list(dump.words)
    text = [*words[:5], str(root / "dump.avg.txt"), *words[6:]]
    binary = [*words[:5], str(root / "dump.avg.bin"), *words[6:]]
    keep = [w for w in modify.words if w not in ("format", "float") and not w.startswith("%")]
    # the text variant as a deck of [run] dump_format = "text" writes it (%.10g), whichever the spec's format
    return {
        "txt": (" ".join(text), " ".join([*keep, "format", "float", "%.10g"])),
        "bin": (" ".join(binary), " ".join(keep)),
    }


def report(timings: dict[str, Timing], dt: float, spec: Spec) -> None:
    cores = os.cpu_count() or 1
    base = timings.get("stock@base", timings["stock"])
    base_name = "stock@base" if "stock@base" in timings else "stock"
    print(
        f"{base.natoms} atoms, {ROUNDS} interleaved rounds of {base.steps} steps (one drive cycle) per deck, "
        f"dt = {dt:.6g} s; {cores} cores (shared machine: absolute times move with the load)"
    )
    print(
        f"  {'deck':10s} {'s per sim. s':>13s} {'ns/atom-step':>13s} {'us/step':>9s} {'CPU us/step':>12s} "
        f"{'CPU ns/atom-step':>17s}   " + " ".join(f"{k:>6s}" for k in SECTIONS)
    )
    for name, t in timings.items():
        ps = statistics.median(t.per_step())
        cps = statistics.median(t.cpu_per_step())
        split = t.split()
        print(
            f"  {name:10s} {ps / dt:13.1f} {ps / t.natoms * 1e9:13.1f} {ps * 1e6:9.1f} {cps * 1e6:12.1f} "
            f"{cps / t.natoms * 1e9:17.1f}   " + " ".join(f"{100 * split.get(k, 0.0):5.1f}%" for k in SECTIONS)
        )
    for name, t in timings.items():
        shares = t.round_shares("Modify")
        if shares:
            print(
                f"  Modify share of the loop, {name}: {100 * statistics.median(shares):.1f} % (median of rounds, "
                f"range {100 * shares[0]:.1f} .. {100 * shares[-1]:.1f} %; target <= 12 %)"
            )
    for name, t in timings.items():
        if name == base_name or "+" in name:
            continue
        for what, a_, b_ in (("loop time", base.loops, t.loops), ("CPU time", base.cpu, t.cpu)):
            ratios = sorted(a / b for a, b in zip(a_, b_, strict=True))
            print(
                f"  speed-up {name} / {base_name} per simulated second ({what}): {statistics.median(ratios):.2f} "
                f"(median of rounds, range {ratios[0]:.2f} .. {ratios[-1]:.2f}; target >= 1.6, moonshot 2)"
            )
    if "fused@base" in timings and "fused@sub" in timings:
        ratios = sorted(a / b for a, b in zip(timings["fused@base"].cpu, timings["fused@sub"].cpu, strict=True))
        print(
            f"  speed-up fused@sub / fused@base (this checkout's plugin against the baseline's, the fused deck, CPU "
            f"time): {statistics.median(ratios):.3f} (median of rounds, range {ratios[0]:.3f} .. {ratios[-1]:.3f})"
        )
    for name, t in timings.items():
        if "+" in name:
            continue
        steps, secs = study_seconds(spec, statistics.median(t.per_step()), cores)
        _, cpu_secs = study_seconds(spec, statistics.median(t.cpu_per_step()), cores)
        print(
            f"  30-point study, {name}: {steps} steps per point, {cpu_secs / 60:.1f} min on {cores} idle cores "
            f"(CPU time per step), {secs / 60:.1f} min at this load (loop time); "
            f"{-(-STUDY_POINTS // cores)} waves of {min(cores, STUDY_POINTS)} points, analysis {ANALYSIS_S} s "
            "per point included, no dump"
        )
    if "fused" in timings:
        plain = statistics.median(timings["fused"].cpu_per_step())
        for name, t in timings.items():
            if not name.startswith("fused+"):
                continue
            cps = statistics.median(t.cpu_per_step())
            ratios = sorted(b / a for a, b in zip(timings["fused"].cpu, t.cpu, strict=True))
            _, cpu_secs = study_seconds(spec, plain, cores, cps)
            print(
                f"  30-point study, {name} (the averaging dump, {spec.run.snapshots_per_cycle} frames per cycle, "
                f"{name.split('+')[1]}): {cpu_secs / 60:.1f} min on {cores} idle cores; the dump costs "
                f"{100 * (statistics.median(ratios) - 1):+.1f} % per averaged step (CPU time, median of rounds, "
                f"range {100 * (ratios[0] - 1):+.1f} .. {100 * (ratios[-1] - 1):+.1f} %)"
            )


def main() -> None:
    from shakerdeck.specification.derived import derived

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        here = Path.cwd()
        try:
            data = shaken_state(root)
        finally:
            os.chdir(here)
        decks = {name: generate(paper_spec(name), root / name) for name in ("stock", "fused")}
        dumps = dump_commands(decks["fused"], root)
        decks.update({f"fused+{kind}": decks["fused"] for kind in dumps})
        extra = {f"fused+{kind}": cmds for kind, cmds in dumps.items()}
        (root / "no-plugins").mkdir()
        timings = compare(decks, data, root, extra=extra, baseline=os.environ.get(BASELINE_ENV) or None)
        spec = paper_spec("fused")
        report(timings, float(derived(spec)["timestep"]), spec)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--baseline"]:
        _baseline_child(sys.argv[2], Path(sys.argv[3]), Path(sys.argv[4]), Path(sys.argv[5]))
    else:
        main()
