"""``shakerdeck map`` end to end on ``examples/tiny.toml`` (50 grains, 2 averaged cycles): the grid, a refinement
round and the seeds of the boundary points run through the batch layer and analysed; the tables, the figure and
the boundary agree with each other; a rerun reruns nothing; the collapse plot reads the folder; and a map
interrupted by Ctrl-C is completed by the same command."""

from __future__ import annotations

import csv
import itertools
import json
import math

import pytest
from helpers.batch_helpers import TINY, cli, interrupt_when, run_state

from shakerdeck.regime.plan import enclosing, midpoint

pytestmark = pytest.mark.integration


def _csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _num(text):
    return float(text) if text else None


def test_a_small_map_with_refinement_and_seeds(tmp_path):
    out = tmp_path / "map"
    args = [
        "map",
        str(TINY),
        "--x",
        "amplitude=1,2,4",
        "--y",
        "gamma_n=1e3,1e4",
        "--refine",
        "1",
        "--seeds",
        "2",
        "-o",
        str(out),
        "--no-progress",
    ]
    r = cli(*args)
    assert r.returncode == 0, r.stderr
    info = json.loads((out / "map.json").read_text())
    assert info["complete"] is True and info["stage"] == "seeds-3"  # the last seed-extension round
    points = info["points"]
    rows = _csv(out / "map.csv")
    assert [row["rundir"] for row in rows] == [p["id"] for p in points]
    assert all(row["state"] == "done" and row["pattern"] for row in rows)
    u = {row["rundir"]: _num(row["wall_band_uy_both"]) for row in rows}
    se = {row["rundir"]: _num(row["wall_band_uy_both_sem"]) for row in rows}

    def enclosed(row, i):  # the sign change i, i+1 of the row is enclosed by decided points (plan.enclosing)
        return enclosing([(p["x"], u[p["id"]], se[p["id"]]) for p in row], i, i + 1) is not None

    # the grid, then round 1 = the midpoints (geometric: log-spaced A) of the sign changes of each row's grid
    # that decided points enclose
    grid = [p for p in points if p["stage"] == "grid"]
    assert [(p["x"], p["y"]) for p in grid] == [(a, g) for g in (1e3, 1e4) for a in (1, 2, 4)]
    want = []
    for g in (1e3, 1e4):
        row = [p for p in grid if p["y"] == g]
        want += [
            (midpoint(a["x"], b["x"], True), g)
            for i, (a, b) in enumerate(itertools.pairwise(row))
            if u[a["id"]] * u[b["id"]] < 0 and enclosed(row, i)
        ]
    refined = [(p["x"], p["y"]) for p in points if p["stage"] == "refine-1"]
    assert refined == want  # may be empty on another CPU: the rule itself is tested in test_map_plan.py
    # the seeds: both ends of every enclosed bracket left (grid and round 1, the spec's seed 7) with seed 8
    ends = []
    for g in (1e3, 1e4):
        row = sorted((p for p in points if p["y"] == g and p["seed"] is None), key=lambda p: p["x"])
        for i, (a, b) in enumerate(itertools.pairwise(row)):
            if u[a["id"]] * u[b["id"]] < 0 and enclosed(row, i):
                ends += [(e, g) for e in (a["x"], b["x"]) if (e, g) not in ends]
    assert [(p["x"], p["y"], p["seed"]) for p in points if p["stage"] == "seeds"] == [(x, g, 8) for x, g in ends]
    assert all(row["seed"] == "8" for row in rows if row["stage"].startswith("seeds"))
    # the extension rounds: seed 8 only at points of the spec's seed next to a bracket, none twice
    ext = [(p["x"], p["y"]) for p in points if p["stage"] in ("seeds-2", "seeds-3")]
    base_xy = {(p["x"], p["y"]) for p in points if p["seed"] is None}
    assert set(ext) <= base_xy and len(set(ext)) == len(ext) and not set(ext) & set(ends)
    # the drive columns come from each point's manifest: Γ = Aω²/g at f = 10 Hz, A/d̄ with d̄ = 2 cm
    for row in rows:
        a = float(row["amplitude"])
        assert float(row["amplitude_cm"]) == a and float(row["frequency_Hz"]) == 10.0
        assert float(row["Gamma"]) == pytest.approx(a * (20 * math.pi) ** 2 / 981.0)
        assert float(row["amplitude_over_d"]) == pytest.approx(a / 2.0)
        und = abs(float(row["wall_band_uy_both"])) < 2 * float(row["wall_band_uy_both_sem"])
        assert row["undecided"] == ("true" if und else "false")
    # boundary.csv: one wall-flow record along x per sign change of the seeds' mean along a row (all its points),
    # its crossing inside the bracket
    bounds = [b for b in _csv(out / "boundary.csv") if b["kind"] == "wall_flow" and b["along"] == "x"]
    expect = []
    for g in (1e3, 1e4):
        at: dict[float, list[float]] = {}
        for p in points:
            if p["y"] == g:
                at.setdefault(float(p["x"]), []).append(u[p["id"]])
        mean = sorted((x, sum(us) / len(us)) for x, us in at.items())
        expect += [(g, a, b) for (a, ua), (b, ub) in itertools.pairwise(mean) if ua * ub < 0]
    assert [(float(b["fixed_value"]), float(b["lo"]), float(b["hi"])) for b in bounds] == expect
    for b in bounds:
        assert float(b["lo"]) <= float(b["value"]) <= float(b["hi"])
        assert float(b["value_2se_lo"]) < float(b["value"]) < float(b["value_2se_hi"])
    md = (out / "map.md").read_text()
    assert md.count("shakerdeck sweep") == len(points)  # one rerun command per point
    assert "shakerdeck map " in md and "--refine 1" in md and "--seeds 2" in md
    from PIL import Image

    with Image.open(out / "map.png") as img:
        assert img.size[0] > 400 and img.size[1] > 300
    # a rerun of the same command reruns nothing and writes the same table
    dumps = {p["id"]: (out / p["id"] / "dumps" / "dump.avg.bin").stat().st_mtime_ns for p in points}
    r2 = cli(*args)
    assert r2.returncode == 0, r2.stderr
    assert {p: (out / p / "dumps" / "dump.avg.bin").stat().st_mtime_ns for p in dumps} == dumps
    assert _csv(out / "map.csv") == rows
    # the collapse plot of this map
    r3 = cli("map", "--collapse", str(out), "-o", str(tmp_path / "collapse"))
    assert r3.returncode == 0, r3.stderr
    assert (tmp_path / "collapse" / "collapse.png").is_file()
    lines = (tmp_path / "collapse" / "collapse.csv").read_text().splitlines()
    assert len(lines) == 1 + sum(1 for b in bounds if b["value"])
    # reproduce --map: the map is recorded in the reproduction and its claims' rows read it
    from shakerdeck.reproduction.modes import MODES
    from shakerdeck.reproduction.orchestrate import reproduce

    repro = tmp_path / "repro"
    repro.mkdir()
    (repro / "reproduction.json").write_text(json.dumps({"mode": "quick", "seeds": 1}))
    reproduce(repro, MODES["quick"], report_only=True, maps=[out])
    assert json.loads((repro / "reproduction.json").read_text())["maps"] == [str(out)]
    claims = {c["name"]: c for c in json.loads((repro / "verdicts.json").read_text())["claims"]}
    for name in ("lower_acceleration", "amplitude_dependence", "velocity_indicator"):
        assert claims[name]["verdict"] in ("agrees", "disagrees", "inconclusive") and claims[name]["rule"]
    assert claims["lower_acceleration"]["sources"] == [str(out)]
    report = (repro / "report.md").read_text()
    assert "| lower_acceleration |" in report and "opposite signs (the wall flow reverses)" in report


def test_an_interrupted_map_is_resumed_by_the_same_command(tmp_path):
    out = tmp_path / "map"
    args = [
        "map",
        str(TINY),
        "--x",
        "mu=0.3,0.5",
        "--y",
        "average_cycles=2,100",
        "-o",
        str(out),
        "--max-parallel",
        "1",
        "--no-progress",
    ]
    interrupt_when(
        args,
        lambda: (
            run_state(out / "p0001").get("state") == "done"
            and run_state(out / "p0002").get("state") == "running"
            and run_state(out / "p0002").get("cycles_done", 0) >= 5
        ),
        "map",
        timeout=90,
    )
    assert [run_state(out / p).get("state") for p in ("p0000", "p0001", "p0002")] == ["done", "done", "cancelled"]
    assert not (out / "map.csv").exists()  # interrupted before the tables: nothing looks complete
    assert "complete" not in json.loads((out / "map.json").read_text())
    done_mtime = (out / "p0000" / "dumps" / "dump.avg.bin").stat().st_mtime_ns

    # --report-only: the tables from what has finished, nothing run, map.json untouched
    record = (out / "map.json").read_text()
    states = [run_state(out / f"p000{i}") for i in range(4)]
    r = cli(*args, "--report-only")
    assert r.returncode == 1, r.stderr  # p0002 and p0003 were cancelled
    assert [run_state(out / f"p000{i}") for i in range(4)] == states  # nothing run
    assert (out / "map.json").read_text() == record
    rows = _csv(out / "map.csv")
    assert [(r["state"], bool(r["wall_band_uy_both"])) for r in rows] == [
        ("done", True),
        ("done", True),
        ("cancelled", False),
        ("cancelled", False),
    ]
    assert "INCOMPLETE" in (out / "map.md").read_text()
    missing = cli(
        "map",
        str(TINY),
        "--x",
        "mu=0.3,0.5",
        "--y",
        "average_cycles=2,100",
        "-o",
        str(tmp_path / "none"),
        "--report-only",
    )
    assert missing.returncode == 2 and "not a map folder" in missing.stderr and not (tmp_path / "none").exists()

    r = cli(*args)
    assert r.returncode == 0, r.stderr
    assert "4 points: 4 done" in r.stdout
    assert (out / "p0000" / "dumps" / "dump.avg.bin").stat().st_mtime_ns == done_mtime  # not rerun
    assert "read_restart" in (out / "p0002" / "log.lammps").read_text()  # continued from its restart
    rows = _csv(out / "map.csv")
    assert [(r["mu"], r["average_cycles"], r["state"]) for r in rows] == [
        ("0.3", "2", "done"),
        ("0.5", "2", "done"),
        ("0.3", "100", "done"),
        ("0.5", "100", "done"),
    ]
    assert float(rows[2]["cycles_averaged"]) > 90  # the whole run, not the part before the interruption


def test_a_map_of_an_older_schema_is_adopted_only_by_the_spec_it_ran(tmp_path):
    """A map folder written before ``[run] integrator`` existed (its points ran the stock fixes) is resumed by a
    spec that says ``integrator = "stock"``, and refused by today's default (fused): never mislabelled."""
    from shakerdeck.regime.folder import read_map

    stock = tmp_path / "stock.toml"
    stock.write_text(TINY.read_text().replace("[run]", '[run]\nintegrator = "stock"', 1))
    out = tmp_path / "map"
    args = ["--x", "mu=0.3,0.5", "--y", "average_cycles=2,3", "-o", str(out), "--max-parallel", "1", "--no-progress"]
    assert cli("map", str(stock), *args).returncode == 0
    # make it look older: no integrator in the points' recorded specs, another schema's hash
    for manifest in out.glob("p*/manifest.json"):
        m = json.loads(manifest.read_text())
        del m["spec"]["run"]["integrator"]
        manifest.write_text(json.dumps(m))
    record = json.loads((out / "map.json").read_text())
    (out / "map.json").write_text(json.dumps({**record, "spec_hash": "an-older-schema"}))

    fused = cli("map", str(TINY), *args)
    assert fused.returncode == 2 and "holds a map of another spec" in fused.stderr, fused.stderr
    again = cli("map", str(stock), *args)
    assert again.returncode == 0, again.stderr
    assert read_map(out)["spec_hash"] == record["spec_hash"]  # adopted: today's hash of the stock spec


def test_a_one_row_map_runs_and_finds_its_crossing(tmp_path):
    """One --y value is a one-row map (the L scan's maps): planned, run and tabulated like any other."""
    out = tmp_path / "row"
    r = cli("map", str(TINY), "--x", "amplitude=1,2,4", "--y", "gamma_n=1e4", "-o", str(out), "--no-progress")
    assert r.returncode == 0, r.stderr
    rows = _csv(out / "map.csv")
    assert sorted(float(row["amplitude"]) for row in rows) == [1.0, 2.0, 4.0]
    assert {float(row["gamma_n"]) for row in rows} == {1e4}
    u = sorted((float(row["amplitude"]), _num(row["wall_band_uy_both"])) for row in rows)
    changes = sum(1 for (_, a), (_, b) in itertools.pairwise(u) if a * b < 0)
    bounds = [b for b in _csv(out / "boundary.csv") if b["kind"] == "wall_flow" and b["along"] == "x"]
    assert len(bounds) == changes
    assert (out / "map.png").is_file()
    # the band-width columns are the run's own narrowest and widest band (pattern.json)
    for row in rows:
        widths = json.loads((out / row["rundir"] / "analysis" / "pattern.json").read_text())["wall_flow_observable"][
            "band_widths"
        ]
        cols = sorted(widths, key=int)
        assert float(row["wall_band_uy_both_narrow"]) == pytest.approx(widths[cols[0]]["both"]["mean"])
        assert float(row["wall_band_uy_both_wide"]) == pytest.approx(widths[cols[-1]]["both"]["mean"])
        assert cols[0] < "3" < cols[-1]
