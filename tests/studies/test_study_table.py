"""A real tiny study (LAMMPS and the reference engine, 2 averaged cycles): ``study.csv`` rows are their run
folders' ``pattern.json`` / ``phases.json``, a changed ``pattern.json`` changes its row when the study is
summarised again (nothing rerun), reference points ran with the reference engine, and a row's command in
``study.md`` reproduces its point bit for bit."""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from helpers.manifests import manifest_view

from shakerdeck.specification.schema import load_spec
from shakerdeck.studies.knobs import parse_knobs
from shakerdeck.studies.runner import run_study

VARY, AT = ["mu=0.2", "engine=reference"], ["gamma_n=1e4,1e2"]
PHASES = 2


def _run(spec: Path, out: Path):
    return run_study(
        load_spec(spec),
        parse_knobs(VARY, "--vary"),
        parse_knobs(AT, "--at"),
        outdir=out,
        spec_path=spec,
        phases=PHASES,
        progress=False,
    )


@pytest.fixture(scope="module")
def study(particle_spec, tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / "s"
    return _run(particle_spec, out)


def _rows(root: Path) -> list[dict[str, str]]:
    with open(root / "study.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def _num(cell: str) -> float | None:
    return None if cell == "" else float(cell)


def _expected(pattern: dict, phases: dict) -> dict[str, object]:
    """A row's analysis columns computed here from the two JSON files."""
    out: dict[str, object] = {
        "pattern": pattern["pattern"],
        "wall_flow_left": pattern["wall_flow"]["left"],
        "wall_flow_right": pattern["wall_flow"]["right"],
    }
    for side in ("left", "right", "both"):
        band = pattern["wall_band_uy"][side]
        out[f"wall_band_uy_{side}"], out[f"wall_band_uy_{side}_sem"] = band["mean"], band["sem"]
        if side != "both":
            out[f"significance_{side}"] = band["mean"] / band["sem"] if band["sem"] > 0 else None
    for key in ("n_bulk_rolls", "n_surface_rolls", "psi_max", "surface_height"):
        out[key] = pattern[key]
    out["cycles_averaged"] = pattern["source"]["cycles_averaged"]
    for side in ("left", "right"):
        for half in ("compression", "expansion"):
            out[f"transport_{side}_{half}"] = phases[side]["transport"][half]
    return out


def _check_row(row: dict[str, str], root: Path) -> None:
    adir = root / row["rundir"] / "analysis"
    want = _expected(json.loads((adir / "pattern.json").read_text()), json.loads((adir / "phases.json").read_text()))
    for key, value in want.items():
        if isinstance(value, str):
            assert row[key] == value, (row["rundir"], key)
        else:
            assert _num(row[key]) == (None if value is None else float(value)), (row["rundir"], key)


def test_rows_are_their_run_folders_pattern_json(study):
    rows = _rows(study.root)
    sweep = json.loads((study.root / "sweep.json").read_text())
    assert [r["rundir"] for r in rows] == [p["id"] for p in sweep["points"]] == [f"p{i:04d}" for i in range(6)]
    assert [(r["knob"], r["value"], r["gamma_n"], r["engine"]) for r in rows] == [
        ("baseline", "", "10000.0", "lammps"),
        ("baseline", "", "100.0", "lammps"),
        ("mu", "0.2", "10000.0", "lammps"),
        ("mu", "0.2", "100.0", "lammps"),
        ("engine", "reference", "10000.0", "reference"),
        ("engine", "reference", "100.0", "reference"),
    ]
    for row, point in zip(rows, sweep["points"], strict=True):
        assert row["state"] == "done" and row["note"] == ""
        manifest = manifest_view(study.root / row["rundir"])
        assert manifest["physics"]["gamma_n"] == float(row["gamma_n"]) == point["params"]["material.gamma_n"]
        if row["knob"] == "mu":
            assert manifest["spec"]["material"]["mu"] == 0.2
        _check_row(row, study.root)


def test_reference_points_ran_with_the_reference_engine(study):
    for p in study.plan.points:
        status = json.loads((study.root / p.id / "status.json").read_text())
        manifest = manifest_view(study.root / p.id)
        assert status["engine"] == manifest["engine"] == p.run_engine, p.id
        assert (study.root / p.id / "in.lammps").is_file()  # the same deck and initial data either way
    ref = [p for p in study.plan.points if p.run_engine == "reference"]
    assert len(ref) == 2
    # the reference point and the baseline start from the same initial data and spec
    base = study.root / "p0000"
    assert (study.root / ref[0].id / "initial.data").read_bytes() == (base / "initial.data").read_bytes()


def test_the_markdown_and_the_picture_cover_every_point(study):
    md = (study.root / "study.md").read_text()
    table = [line for line in md.splitlines() if line.startswith("| ") and "`p0" in line]
    assert [line.split("`")[1] for line in table] == [p.id for p in study.plan.points]
    assert "shakerdeck study" in md and "--vary mu=0.2 --vary engine=reference --at gamma_n=1e4,1e2" in md
    png = (study.root / "study.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 10_000


def test_a_rows_command_reproduces_its_point(study, tmp_path):
    md = (study.root / "study.md").read_text()
    line = next(ln for ln in md.splitlines() if "`p0002`" in ln)
    command = line.rstrip(" |").split("`")[-2]
    assert str(study.root.parent) not in md  # the spec and the folders are named relative to the study folder
    command = command.replace("repro-p0002", str(tmp_path / "repro-p0002"))  # out of the study folder
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    r = subprocess.run(
        ["bash", "-c", command], cwd=study.root, env=env, capture_output=True, text=True, timeout=180, check=False
    )
    assert r.returncode == 0, r.stderr
    for name in ("in.lammps", "initial.data"):  # the same run folder (but for the spec's path as given) …
        mine, its = (
            (d / name).read_text().splitlines() for d in (tmp_path / "repro-p0002" / "p0000", study.root / "p0002")
        )
        same = [[ln for ln in lines if not ln.startswith("# spec: ")] for lines in (mine, its)]
        assert same[0] == same[1]
    again = tmp_path / "repro-p0002" / "p0000" / "analysis"  # … and the same run
    with xr.open_dataset(again / "fields.nc") as a, xr.open_dataset(study.root / "p0002/analysis/fields.nc") as b:
        for var in ("ux", "uy", "count", "packing"):
            assert np.array_equal(a[var].values, b[var].values, equal_nan=True), var
    assert (
        json.loads((again / "pattern.json").read_text())["wall_band_uy"]
        == json.loads((study.root / "p0002/analysis/pattern.json").read_text())["wall_band_uy"]
    )


def test_a_changed_pattern_json_changes_its_row_and_nothing_is_rerun(study, particle_spec, tmp_path):
    root = tmp_path / "s"
    shutil.copytree(study.root, root)  # mtimes kept: the analyses stay up to date
    target = root / "p0003" / "analysis" / "pattern.json"
    pattern = json.loads(target.read_text())
    pattern["pattern"], pattern["n_bulk_rolls"] = "bulk", 7
    pattern["wall_flow"]["left"] = "down"
    pattern["wall_band_uy"]["both"].update(mean=-12.5, sem=0.25)
    target.write_text(json.dumps(pattern))
    watched = [
        root / p.id / f
        for p in study.plan.points
        for f in ("status.json", "dumps/dump.avg.bin", "analysis/pattern.json")
    ]
    mtimes = [f.stat().st_mtime_ns for f in watched]
    before = _rows(root)
    out = _run(particle_spec, root)
    after = _rows(root)
    assert out.submission is not None and out.submission.points == []  # nothing to run
    assert [f.stat().st_mtime_ns for f in watched] == mtimes  # no run, no analysis redone
    changed = {k for k in before[3] if before[3][k] != after[3][k]}
    assert changed == {"pattern", "n_bulk_rolls", "wall_flow_left", "wall_band_uy_both", "wall_band_uy_both_sem"}
    assert (after[3]["pattern"], after[3]["n_bulk_rolls"], after[3]["wall_band_uy_both"]) == ("bulk", "7", "-12.5")
    assert [r for i, r in enumerate(after) if i != 3] == [r for i, r in enumerate(before) if i != 3]
    _check_row(after[3], root)
