"""``analyze --phases K``: phase-resolved wall flow, packing and gaps on synthetic dumps with a prescribed
phase dependence, the K-divides check (spec field and foreign dumps), outputs and their provenance.

Flow dump: grains in the wall bands rise at UP = 10 cm/s while their wall compresses (left: cos 2πφ > 0; right:
cos 2πφ < 0) and sink at DOWN = 6 cm/s while it expands; 8 frames per cycle, 0.1 cm jitter. Per cycle a band
grain moves UP T/2 = 0.5 cm during compression and −DOWN T/2 = −0.3 cm during expansion: net +0.2 cm, i.e. a
period-averaged u_y of (UP − DOWN)/2 = 2 cm/s.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr
from helpers.analyze_synth import (
    DRIVE,
    breathing_bed_positions,
    gap_width,
    left_compresses,
    phase_flow_positions,
    write_frames,
    write_synthetic,
)

from shakerdeck.cli import main

UP, DOWN = 10.0, 6.0
T = 1.0 / DRIVE["frequency"]
CYCLES = 30
FLAGS = [
    "--frequency",
    "10",
    "--amplitude",
    "4",
    "--width",
    "100",
    "--timestep",
    "1e-5",
    "--shake-start-step",
    "5000",
    "--no-progress",
]


@pytest.fixture(scope="module")
def flow_dump(tmp_path_factory):
    d = tmp_path_factory.mktemp("phaseflow")
    write_frames(d / "dump.txt", *phase_flow_positions(CYCLES, 8, UP, DOWN), per_cycle=8)
    return d / "dump.txt"


def _analyse(dump, out, k, capsys=None):
    rc = main(["analyze", str(dump), *FLAGS, "--phases", str(k), "-o", str(out)])
    assert rc == 0
    return json.loads((out / "phases.json").read_text())


@pytest.mark.parametrize("k", [8, 4])
@pytest.mark.integration
def test_prescribed_phase_dependent_wall_flow_is_recovered(flow_dump, tmp_path, k, capsys):
    summary = _analyse(flow_dump, tmp_path / "out", k)
    out = capsys.readouterr().out
    assert "left wall band transport: compression" in out and "phases.png" in out
    assert summary["n_phases"] == k and summary["frames_per_period"] == 8
    centres = (np.arange(k) + 0.5) / k
    np.testing.assert_allclose(summary["phase_centre"], centres)
    for side in ("left", "right"):
        s = summary[side]
        comp = np.array([left_compresses(c) == (side == "left") for c in centres], dtype=float)
        np.testing.assert_array_equal(s["compression_fraction"], comp)
        expected = np.where(comp > 0, UP, -DOWN)
        uy, sem = np.array(s["uy"]), np.array(s["uy_sem"])
        assert np.all(sem < 1.0)
        assert np.all(np.abs(uy - expected) < 4 * sem + 0.05), (side, uy, expected)
        tr = s["transport"]
        for half, value in (("compression", UP * T / 2), ("expansion", -DOWN * T / 2), ("total", (UP - DOWN) * T / 2)):
            assert tr[half] == pytest.approx(value, abs=4 * tr[half + "_sem"] + 0.005), (side, half, tr)
        assert tr["velocity_total"] == pytest.approx((UP - DOWN) / 2, abs=0.2)
        assert tr["bins_without_samples"] == 0
    # the period-averaged field of the same run: (UP - DOWN)/2 at both walls
    pattern = json.loads((tmp_path / "out" / "pattern.json").read_text())
    for side in ("left", "right"):
        assert pattern["wall_band_uy"][side]["mean"] == pytest.approx((UP - DOWN) / 2, abs=0.2)


@pytest.mark.integration
def test_phases_outputs_have_dims_units_and_provenance(flow_dump, tmp_path):
    _analyse(flow_dump, tmp_path / "out", 8)
    with xr.open_dataset(tmp_path / "out" / "phases.nc") as ds:
        assert ds["uy"].dims == ("phase", "y", "x")
        assert ds["packing"].dims == ("phase", "y", "x")
        assert ds["gap"].dims == ("phase", "wall", "y")
        assert ds["uy"].attrs["units"] == "cm/s" and ds["gap"].attrs["units"] == "cm"
        assert ds["x"].attrs["units"] == "cm"
        assert ds.attrs["n_phases"] == 8 and ds.attrs["frames_per_period"] == 8
        assert ds.attrs["frequency_Hz"] == 10.0 and ds.attrs["amplitude_cm"] == 4.0
        assert "dump.txt" in ds.attrs["source_files"] and ds.attrs["shakerdeck_version"]
        # every consecutive pair of the 240 frames is used once, 29 or 30 per bin
        assert int(ds["pairs"].sum()) == 8 * CYCLES - 1
        # mean wall velocity over each bin: A ω (sin 2πb − sin 2πa) / (2π (b − a))
        a, b = np.arange(8) / 8, np.arange(1, 9) / 8
        expected = 4.0 * (np.sin(2 * np.pi * b) - np.sin(2 * np.pi * a)) / (b - a) * DRIVE["frequency"]
        np.testing.assert_allclose(ds["wall_velocity"].values, expected, rtol=1e-12)
        with xr.open_dataset(tmp_path / "out" / "fields.nc") as fields:
            assert ds.sizes["x"] == fields.sizes["x"] and ds.attrs["cell_cm"] == fields.attrs["cell_cm"]
    png = (tmp_path / "out" / "phases.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000


def test_wall_gaps_and_packing_per_phase(tmp_path):
    """A bed squeezed between prescribed gaps G_L(φ) = 1 + cos(2πφ)/2, G_R = 1 − cos(2πφ)/2 (every row)."""
    dump = tmp_path / "bed.txt"
    frames, radii = breathing_bed_positions(6, 8)
    write_frames(dump, frames, radii, per_cycle=8)
    summary = _analyse(dump, tmp_path / "out", 8)
    for side in ("left", "right"):
        # each pair (phases k/8, (k+1)/8) contributes half of each of its frames
        expected = [0.5 * (gap_width(k / 8, side) + gap_width((k + 1) / 8, side)) for k in range(8)]
        np.testing.assert_allclose(summary[side]["gap"], expected, atol=2e-3)
        np.testing.assert_allclose(summary[side]["uy"], 0.0, atol=1e-3)  # no vertical motion
    with xr.open_dataset(tmp_path / "out" / "phases.nc") as ds:
        h = ds.attrs["cell_cm"]
        area = ds["packing"].sum(dim=("y", "x")).values * h * h
        np.testing.assert_allclose(area, len(radii) * np.pi * 1.0**2, rtol=1e-9)  # every grain, every bin


def test_phases_must_divide_the_frames_per_period_of_a_dump(flow_dump, tmp_path, capsys):
    for k, message in (
        (3, "multiple of 3 frames per drive period (the dump holds 8)"),
        (16, "multiple of 16 frames per drive period"),
        (1, "--phases must be an integer >= 2"),
    ):
        rc = main(["analyze", str(flow_dump), *FLAGS, "--phases", str(k), "-o", str(tmp_path / f"o{k}")])
        err = capsys.readouterr().err
        assert rc == 2 and message in err and "Traceback" not in err, err
        assert len(err.strip().splitlines()) == 1
        assert not (tmp_path / f"o{k}" / "pattern.json").exists()  # checked before anything is read or written
    odd = tmp_path / "odd.txt"
    write_synthetic(odd, "none", n_grains=50, cycles=3, per_cycle=2)
    rc = main(["analyze", str(odd), *FLAGS[:-3], "--frequency", "7", "--phases", "2", "-o", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert rc == 2 and "not a whole number" in err


def test_phases_must_divide_the_specs_snapshots_per_cycle(tmp_path, capsys):
    from shakerdeck.deck.render import generate
    from shakerdeck.resources import examples_dir
    from shakerdeck.specification.schema import load_spec, with_overrides

    two = generate(load_spec(examples_dir() / "tiny.toml"), tmp_path / "two")  # snapshots_per_cycle = 2
    rc = main(["analyze", str(two), "--phases", "4", "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and "[run] snapshots_per_cycle >= 4" in err and "this run has 2" in err
    assert len(err.strip().splitlines()) == 1
    eight = generate(
        with_overrides(load_spec(examples_dir() / "tiny.toml"), {"snapshots_per_cycle": 8}), tmp_path / "eight"
    )
    rc = main(["analyze", str(eight), "--phases", "3", "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and "a multiple of 3" in err and "this run has 8" in err
    rc = main(["analyze", str(eight), "--phases", "4", "--no-progress"])  # accepted; then: not run yet
    err = capsys.readouterr().err
    assert rc == 2 and "no dump file" in err


def test_phases_and_averaging_refuse_a_sweep(tmp_path, capsys):
    for run in ("a", "b"):
        (tmp_path / "sweep" / run).mkdir(parents=True)
        (tmp_path / "sweep" / run / "manifest.json").write_text("{}")
    for flags in (["--phases", "2"], ["--averaging", "half-period"]):
        rc = main(["analyze", str(tmp_path / "sweep"), *flags, "--no-progress"])
        err = capsys.readouterr().err
        assert rc == 2 and flags[0] in err and "not on a sweep" in err
