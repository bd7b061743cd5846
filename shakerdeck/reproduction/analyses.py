"""The analyses a report reads: every finished point (in parallel), each sweep, each seed, the half-period field.

Per point ``RUNDIR/analysis`` (:func:`shakerdeck.analysis.pipeline.analyze_rundir`, run for the points whose
analysis is not current by :func:`shakerdeck.analysis.provenance.is_current`, in up to one process per core); per
sweep ``SWEEPDIR/analysis``
(:func:`shakerdeck.campaigns.summary.analyze_sweep`: sweep.csv, transitions.json, fig3.png), the seed sweep one seed at
a time (``seeds/analysis/seed-S``); the highest-γ_n Fig. 2 point once more with ``averaging = half-period``.
Only points whose run is ``done`` are analysed: an interrupted run's frames never reach the report.
"""

from __future__ import annotations

import warnings
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

from shakerdeck.analysis.provenance import is_current
from shakerdeck.campaigns.plan import SweepRecord
from shakerdeck.reproduction.readings import HALF_PERIOD_DIR, SWEEPS, seed_analysis_dir


def _analyze_one(rundir: str, outdir: str, averaging: str) -> str:
    from shakerdeck.analysis.pipeline import analyze_rundir

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        analyze_rundir(rundir, outdir, progress=False, averaging=averaging)
    return rundir


def analyze_points(jobs: list[tuple[Path, Path, str]], *, progress: bool = True) -> None:
    """Run ``(rundir, outdir, averaging)`` analyses, up to one process per core (a bug's traceback propagates)."""
    from tqdm.auto import tqdm

    from shakerdeck.campaigns.batch.local import available_cores

    if not jobs:
        return
    workers = min(len(jobs), available_cores())
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(_analyze_one, str(r), str(o), a) for r, o, a in jobs]
        for fut in tqdm(futures, desc="analyse", unit="run", disable=not progress):
            fut.result()


def analyze(outdir: Path, sweeps: dict[str, SweepRecord], *, progress: bool = True) -> None:
    """Analyse the finished points, each sweep and each seed, and the half-period field (see the module text)."""
    from shakerdeck.campaigns.batch import sweep_status
    from shakerdeck.campaigns.summary import analyze_sweep

    done = {name: [st.point for st in sweep_status(s) if st.state == "done"] for name, s in sweeps.items()}
    done = {name: done.get(name, []) for name in SWEEPS}
    runs = {sweeps[name].rundir(p).resolve() for name in sweeps for p in done[name]}
    jobs = [
        (d, d / "analysis", "period") for d in sorted(runs) if not is_current(d, d / "analysis", averaging="period")
    ]
    if done["fig2"]:
        top = sweeps["fig2"].rundir(max(done["fig2"], key=lambda p: float(p.params["gamma_n"]))).resolve()
        if not is_current(top, top / HALF_PERIOD_DIR, averaging="half-period"):
            jobs.append((top, top / HALF_PERIOD_DIR, "half-period"))
    analyze_points(jobs, progress=progress)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the analysis warns about each point it leaves out; the report lists them
        for name in ("fig2", "fig3"):
            if done[name]:
                analyze_sweep(
                    [sweeps[name].rundir(p) for p in done[name]], outdir / name / "analysis", progress=progress
                )
        for seed in sorted({int(p.params["seed"]) for p in done["seeds"]}):
            dirs = [sweeps["seeds"].rundir(p) for p in done["seeds"] if p.params["seed"] == seed]
            analyze_sweep(dirs, seed_analysis_dir(outdir, seed), progress=progress)
