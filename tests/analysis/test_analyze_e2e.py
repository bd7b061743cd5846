"""A short real run (`shakerdeck.deck.render.generate` + `shakerdeck run`, the plugin pair style) analysed end to end,
checked against an independent plain-numpy reading of its dump file."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
import xarray as xr
from helpers.dumpfiles import frames as dump_frames
from helpers.manifests import manifest_view

from shakerdeck.cli import main
from shakerdeck.deck.render import generate
from shakerdeck.resources import examples_dir
from shakerdeck.specification.schema import load_spec, with_overrides

pytestmark = pytest.mark.integration  # real runs


def _read_text_dump(path):
    """Plain parser: list of (step, array sorted by id) with the dump's own columns (text, or binary: the default
    averaging dump; ``tests/helpers/dumpfiles.py`` parses either on its own)."""
    frames = []
    for step, cols, table in dump_frames(path):
        table = table[np.argsort(table[:, cols.index("id")])]
        frames.append((step, {c: table[:, k] for k, c in enumerate(cols)}))
    return frames


@pytest.fixture(scope="module")
def analysed_run(tmp_path_factory):
    spec = with_overrides(load_spec(examples_dir() / "tiny.toml"), {"average_cycles": 6})
    rundir = generate(spec, tmp_path_factory.mktemp("e2e") / "run")
    assert main(["run", str(rundir)]) == 0
    assert main(["analyze", str(rundir), "--no-progress"]) == 0
    return rundir


def test_real_run_end_to_end(analysed_run):
    rundir = analysed_run
    manifest = manifest_view(rundir)
    pattern = json.loads((rundir / "analysis" / "pattern.json").read_text())
    for key in ("rolls", "n_bulk_rolls", "n_surface_rolls", "wall_flow", "surface_height", "pattern"):
        assert key in pattern
    assert pattern["pattern"] in ("bulk", "coexisting", "surface", "none")
    assert set(pattern["wall_flow"]) == {"left", "right"}
    for name in ("fig2.png", "sections.png"):
        assert (rundir / "analysis" / name).stat().st_size > 5000

    # independent: read the dump text with numpy, container frame, pairs one period apart, midpoint cells
    frames = _read_text_dump(rundir / manifest["dump"]["file"])
    dt, s0 = manifest["timestep"], manifest["phases"]["shake_start_step"]
    f, a = manifest["drive"]["frequency"], manifest["drive"]["amplitude"]
    per = round(1.0 / f / (manifest["dump"]["every_steps"] * dt))
    assert per == 2
    with xr.open_dataset(rundir / "analysis" / "fields.nc") as ds:
        ds.load()
    h = ds.attrs["cell_cm"]
    width = manifest["container"]["width"]
    assert ds.sizes["x"] == round(width / h)
    counts = np.zeros((ds.sizes["y"], ds.sizes["x"]))
    sums = np.zeros_like(counts)
    for (s_a, fa), (s_b, fb) in zip(frames[:-per], frames[per:], strict=True):
        ta, tb = (s_a - s0) * dt, (s_b - s0) * dt
        xa = fa["x"] - a * math.sin(2 * math.pi * f * ta)
        xb = fb["x"] - a * math.sin(2 * math.pi * f * tb)
        mx, my = 0.5 * (xa + xb), 0.5 * (fa["y"] + fb["y"])
        ix, iy = np.floor(mx / h).astype(int), np.floor(my / h).astype(int)
        ok = (ix >= 0) & (ix < counts.shape[1]) & (iy >= 0) & (iy < counts.shape[0])
        np.add.at(counts, (iy[ok], ix[ok]), 1)
        np.add.at(sums, (iy[ok], ix[ok]), (xb - xa)[ok] / (tb - ta))
    np.testing.assert_array_equal(ds["count"].values, counts)
    occupied = counts > 0
    np.testing.assert_allclose(ds["ux"].values[occupied], sums[occupied] / counts[occupied], rtol=1e-4, atol=1e-3)
    n_grains = manifest["container"]["n_grains"]
    assert ds.attrs["n_samples"] + ds.attrs["n_samples_outside_grid"] == n_grains * (len(frames) - per)
    # the bed: packing integrates to the grains' total disc area (each grain counted in its cell every frame)
    area = float(np.sum(np.pi * frames[0][1]["radius"] ** 2))
    assert float(ds["packing"].sum()) * h * h == pytest.approx(area, rel=0.02)
    assert 0 < pattern["surface_height"] < manifest["container"]["wall_height"]


def test_real_run_half_period_averaging_and_phases(analysed_run, tmp_path):
    """The same run with --averaging half-period --phases 2, checked against the plain-numpy reading."""
    rundir = analysed_run
    out = tmp_path / "half"
    assert (
        main(["analyze", str(rundir), "--averaging", "half-period", "--phases", "2", "--no-progress", "-o", str(out)])
        == 0
    )
    manifest = manifest_view(rundir)
    pattern = json.loads((out / "pattern.json").read_text())
    assert pattern["averaging"] == "half-period" and pattern["source"]["averaging"] == "half-period"
    assert set(pattern["wall_band_uy"]) == {"left", "right", "both"}
    frames = _read_text_dump(rundir / manifest["dump"]["file"])
    dt, s0 = manifest["timestep"], manifest["phases"]["shake_start_step"]
    f, a = manifest["drive"]["frequency"], manifest["drive"]["amplitude"]
    with xr.open_dataset(out / "fields.nc") as ds:
        ds.load()
    assert ds.attrs["averaging"] == "half-period"
    h = ds.attrs["cell_cm"]
    counts = np.zeros((ds.sizes["y"], ds.sizes["x"]))
    sums = np.zeros_like(counts)
    for (s_a, fa), (s_b, fb) in itertools.pairwise(frames):  # two frames per period: half a period apart
        ta, tb = (s_a - s0) * dt, (s_b - s0) * dt
        xa = fa["x"] - a * math.sin(2 * math.pi * f * ta)
        ix, iy = np.floor(xa / h).astype(int), np.floor(fa["y"] / h).astype(int)  # the earlier position
        ok = (ix >= 0) & (ix < counts.shape[1]) & (iy >= 0) & (iy < counts.shape[0])
        np.add.at(counts, (iy[ok], ix[ok]), 1)
        np.add.at(sums, (iy[ok], ix[ok]), (fb["y"] - fa["y"])[ok] / (tb - ta))
    np.testing.assert_array_equal(ds["count"].values, counts)
    occupied = counts > 0
    np.testing.assert_allclose(ds["uy"].values[occupied], sums[occupied] / counts[occupied], rtol=1e-4, atol=1e-3)
    summary = json.loads((out / "phases.json").read_text())
    assert summary["n_phases"] == 2 and summary["frames_per_period"] == 2
    assert summary["left"]["compression_fraction"] == [0.5, 0.5]
    with xr.open_dataset(out / "phases.nc") as pds:
        assert int(pds["pairs"].sum()) == len(frames) - 1
        assert pds.attrs["rundir"] == str(rundir.resolve())
        # every grain gives one sample per consecutive pair, inside the grid or counted outside it
        n_grains = manifest["container"]["n_grains"]
        assert int(pds["count"].sum()) + pds.attrs["n_samples_outside_grid"] == n_grains * (len(frames) - 1)
