"""The embedded default job behind ``make demo``: the paper's system, shortened, from spec to pattern."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

from shakerdeck.deck.render import generate
from shakerdeck.errors import UserError
from shakerdeck.resources import examples_dir
from shakerdeck.run.engine import run_rundir
from shakerdeck.rundir.manifest import Manifest
from shakerdeck.rundir.status import read_status
from shakerdeck.specification.schema import load_spec, with_overrides

# a few cycles of the paper's system: enough to see the pipeline work, far too few for a converged field
SHORT = {"settle_time": 0.5, "transient_cycles": 10, "average_cycles": 30, "restart_every_cycles": 5}


@dataclass(frozen=True)
class DemoResult:
    rundir: Path
    analysis: Path
    seconds: float


def run_demo(
    outdir: str | Path = "demo-output",
    *,
    spec_file: str | Path | None = None,
    gamma_n: float | None = None,
    np: int = 1,
    progress: bool = True,
) -> DemoResult:
    """Generate, run and analyse a short version of ``spec_file`` (default ``examples/paper.toml``) in ``outdir/run``.

    An earlier demo run of the same spec is reused (resumed if it was interrupted); its analysis is redone.
    """
    start = time.perf_counter()
    overrides: dict[str, float] = dict(SHORT)
    if gamma_n is not None:
        overrides["gamma_n"] = gamma_n
    spec = with_overrides(load_spec(spec_file or examples_dir() / "paper.toml"), overrides)
    rundir = (Path(outdir) / "run").resolve()
    # reuse an earlier demo run of the same spec (resuming it if it was interrupted), else start afresh
    if Manifest.read(rundir).spec == json.loads(json.dumps(spec.to_dict())):
        state = read_status(rundir)["state"]
    else:
        generate(spec, rundir, force=rundir.exists())
        state = "generated"
    if state != "done":
        outcome = run_rundir(
            rundir, np=np, resume=state in ("running", "cancelled"), force=state == "failed", progress=progress
        )
        if outcome.exit_code != 0:
            raise UserError(f"demo run {rundir} ended '{outcome.state}': {outcome.reason}", exit_code=1)
    from shakerdeck.analysis.pipeline import analyze_rundir  # MDAnalysis: 0.7 s to import, not on every CLI start

    analyze_rundir(rundir, progress=progress)
    return DemoResult(rundir, rundir / "analysis", time.perf_counter() - start)
