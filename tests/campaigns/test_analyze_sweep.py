"""Run folders (manifest per docs/CONTRACTS.md) and a synthetic γ_n sweep whose transitions are known.

Sweep: γ_n = 8000 … 125 (halving); two bulk rolls at 8000 and 4000, bulk + surface rolls at 2000 … 500,
surface rolls only at 250 and 125. So surface rolls appear between 4000 and 2000, and the downward wall flow
vanishes between 500 and 250.
"""

from __future__ import annotations

import json

import pandas as pd
import pytest
from helpers.analyze_synth import write_synthetic

from shakerdeck.analysis.pipeline import analyze_rundir
from shakerdeck.campaigns.summary import analyze_sweep
from shakerdeck.cli import main

GAMMAS = [8000.0, 4000.0, 2000.0, 1000.0, 500.0, 250.0, 125.0]


def _kind(g: float) -> str:
    return "two" if g >= 4000 else ("four" if g >= 500 else "surface")


def make_rundir(path, gamma_n, kind, state="done", dump=True, seed=0, **synth):
    path.mkdir(parents=True)
    (path / "dumps").mkdir()
    drive = {"frequency": 10.0, "amplitude": 4.0, "timestep": 1e-5, "shake_start_step": 5000}
    if dump:
        write_synthetic(path / "dumps" / "dump.avg.txt", kind, seed=seed, **drive, **synth)
    manifest = {
        "shakerdeck_version": "0.1.0",
        "created": "2026-01-01T00:00:00",
        "seed": seed,
        "engine": "lammps",
        "model": "exact",
        "spec": {"system": {"width": 100.0, "n_grains": synth.get("n_grains", 1250)}, "material": {"gamma_n": gamma_n}},
        "drive": {"amplitude": 4.0, "frequency": 10.0, "period": 0.1, "axis": "x", "phase_origin_step": 5000},
        "types": {"grain": [1], "wall": [2]},
        "dimension": 2,
        "box": {"xlo": -10.0, "xhi": 110.0, "ylo": -2.0, "yhi": 500.0},
        "timestep": 1e-5,
        "phases": {"settle_steps": 5000, "transient_cycles": 0, "average_cycles": 40, "shake_start_step": 5000},
        "dump": {"file": "dumps/dump.avg.txt", "every_steps": 5000, "columns": ["id", "type", "x", "y", "z", "radius"]},
        "physics": {"gamma_n": gamma_n, "amplitude": 4.0, "frequency": 10.0},
    }
    (path / "manifest.json").write_text(json.dumps(manifest))
    (path / "status.json").write_text(json.dumps({"state": state, "reason": None, "cycles_done": 40}))
    return path


SMALL = {"n_grains": 800, "cycles": 40}


@pytest.fixture(scope="module")
def sweepdir(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweep")
    for i, g in enumerate(GAMMAS):
        make_rundir(root / f"p{i:02d}", g, _kind(g), seed=10 + i, **SMALL)
    make_rundir(root / "p99", 60.0, "none", state="failed", dump=False)  # a failed point without a dump
    (root / "notes").mkdir()  # not a run folder
    return root


def test_rundir_analysis_defaults_to_rundir_analysis(tmp_path, capsys):
    rd = make_rundir(tmp_path / "run", 1000.0, "four", state="running", **SMALL)
    rc = main(["analyze", str(rd), "--no-progress"])
    out, err = capsys.readouterr()
    assert rc == 0
    # a run that is not done is analysed with a warning; "running" with no live run holding the folder is a
    # killed run: stale (issue 15)
    assert "stale" in err
    pattern = json.loads((rd / "analysis" / "pattern.json").read_text())
    assert pattern["pattern"] == "coexisting"
    assert pattern["source"]["gamma_n"] == 1000.0
    assert pattern["source"]["run_state"] == "stale"
    assert str(rd / "analysis" / "fig2.png") in out and str(rd / "analysis" / "pattern.json") in out
    import xarray as xr

    with xr.open_dataset(rd / "analysis" / "fields.nc") as ds:
        assert json.loads(ds.attrs["manifest"])["engine"] == "lammps"
        assert ds.attrs["gamma_n"] == 1000.0


def test_rundir_without_dump(tmp_path):
    from shakerdeck.errors import UserError

    rd = make_rundir(tmp_path / "run", 1000.0, "four", dump=False)
    with pytest.raises(UserError, match="shakerdeck run"):
        analyze_rundir(rd, progress=False)


def test_sweep_transitions_between_the_right_points(sweepdir, capsys):
    rc = main(["analyze", str(sweepdir), "--no-progress"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    outdir = sweepdir / "analysis"
    trans = json.loads((outdir / "transitions.json").read_text())
    s = trans["surface_rolls_appear"]
    assert s["status"] == "found" and s["between"] == [4000.0, 2000.0]
    assert 2000.0 < s["gamma_n"] < 4000.0
    d = trans["downward_wall_flow_vanishes"]
    assert d["status"] == "found" and d["between"] == [500.0, 250.0]
    assert not s["non_monotonic"] and not d["non_monotonic"]
    df = pd.read_csv(outdir / "sweep.csv")
    assert len(df) == len(GAMMAS) + 1
    assert list(df["gamma_n"]) == sorted(df["gamma_n"], reverse=True)
    expected = {"two": "bulk", "four": "coexisting", "surface": "surface"}
    for g in GAMMAS:
        assert df.loc[df["gamma_n"] == g, "pattern"].item() == expected[_kind(g)]
    failed = df[df["gamma_n"] == 60.0]
    assert failed["state"].item() == "failed" and pd.isna(failed["pattern"].item())
    assert any("p99" in r for r in trans["runs_left_out"])
    assert (outdir / "fig3.png").read_bytes()[:4] == b"\x89PNG"
    assert "fig3.png" in out and "left out" in err


def test_sweep_reuses_fresh_analyses_and_accepts_a_list(sweepdir, tmp_path):
    first = sweepdir / "p00" / "analysis" / "fields.nc"
    if not first.exists():
        analyze_rundir(sweepdir / "p00", progress=False)
    mtime = first.stat().st_mtime_ns
    dirs = [sweepdir / "p00", sweepdir / "p06"]
    res = analyze_sweep(dirs, tmp_path / "two", progress=False)
    assert first.stat().st_mtime_ns == mtime  # not recomputed
    trans = json.loads(res["transitions"].read_text())
    # with only 8000 (bulk) and 125 (surface only), both changes lie between these two points
    assert trans["surface_rolls_appear"]["between"] == [8000.0, 125.0]
    assert trans["downward_wall_flow_vanishes"]["between"] == [8000.0, 125.0]
    assert main(["analyze", str(dirs[0]), str(dirs[1]), "--no-progress"]) == 2  # several RUNDIRs need -o


def test_transition_statuses_without_a_change():
    from shakerdeck.campaigns.summary import sweep_table, transitions

    recs = [
        {
            "rundir": f"r{g}",
            "gamma_n": g,
            "state": "done",
            "pattern": {
                "pattern": "coexisting",
                "n_bulk_rolls": 2,
                "n_surface_rolls": 2,
                "wall_flow": {"left": "down", "right": "down"},
            },
        }
        for g in (1e4, 1e3, 1e2)
    ]
    t = transitions(sweep_table(recs))
    assert t["surface_rolls_appear"]["status"] == "already_at_highest_gamma_n"
    assert t["surface_rolls_appear"]["gamma_n"] is None
    assert t["downward_wall_flow_vanishes"]["status"] == "not_found"
