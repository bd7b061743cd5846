"""Cycle-averaged fields and roll patterns recovered from synthetic dumps of prescribed stream functions.

The prescribed flows (tests/analyze_synth.py) are advected exactly (RK4); the dumps add the container's
oscillation (frames at drive phases 0.7 and 0.7 + π, so the container is displaced by ±2.6 cm at every sample)
and 0.3 cm of Gaussian jitter per coordinate and frame; grains also diffuse (0.2 cm random steps per frame).
Tolerance for the recovered field: RMS error over the bed cells ≤ 0.15 U0 (U0 = 5 cm/s, the flows' speed
scale; the sampling noise alone gives ≈ 0.1 U0), worst cell ≤ 0.7 U0.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr
from helpers.analyze_synth import U0, H, L, flow, write_synthetic

from shakerdeck.analysis.pipeline import analyze_dumps

CYCLES = 100


@pytest.fixture(scope="module")
def analysed(tmp_path_factory):
    out = {}
    for kind in ("two", "four", "none"):
        d = tmp_path_factory.mktemp(kind)
        drive = write_synthetic(d / "dump.txt", kind, cycles=CYCLES, seed={"two": 1, "four": 2, "none": 3}[kind])
        res = analyze_dumps(
            [d / "dump.txt"],
            drive["frequency"],
            drive["amplitude"],
            drive["width"],
            drive["timestep"],
            [1],
            d / "analysis",
            drive["shake_start_step"],
            progress=False,
        )
        out[kind] = res
    return out


def _errors(ds, kind):
    X, Y = np.meshgrid(ds["x"].values, ds["y"].values)
    u, v = flow(kind)(X, Y)
    bed = (ds["count"].values >= 20) & (Y < H - 2)
    err = np.hypot(ds["ux"].values - u, ds["uy"].values - v)[bed]
    return float(np.sqrt(np.mean(err**2))), float(np.max(err)), int(bed.sum())


@pytest.mark.parametrize("kind", ["two", "four", "none"])
def test_field_matches_prescribed_flow(analysed, kind):
    ds = analysed[kind]["dataset"]
    rms, worst, cells = _errors(ds, kind)
    h = ds.attrs["cell_cm"]
    assert cells > 0.9 * (L / h) * ((H - 2) / h)  # the bed is (almost) all covered by well-sampled cells
    assert rms <= 0.15 * U0, rms
    assert worst <= 0.7 * U0, worst


def test_grid_packing_and_sample_counts(analysed):
    ds = analysed["two"]["dataset"]
    # radii uniform in [0.6, 1.4]: mean diameter 2 cm, 50 columns across L = 100
    assert ds.attrs["cell_cm"] == pytest.approx(2.0, rel=0.03)
    assert ds.sizes["x"] == round(L / ds.attrs["cell_cm"])
    packing = ds["packing"].values
    rows = slice(3, int(H / ds.attrs["cell_cm"]) - 3)
    bulk = np.median(packing[rows])
    assert packing[rows, 0].mean() > 0.6 * bulk  # grains reach the walls (container frame, see test_analyze_units)
    assert packing[rows, -1].mean() > 0.6 * bulk
    # packing = grain area / bed area (uniform bed of 1250 discs with radii U[0.6, 1.4])
    mean_r2 = (0.6**2 + 0.6 * 1.4 + 1.4**2) / 3
    assert bulk == pytest.approx(1250 * math.pi * mean_r2 / (L * H), rel=0.08)
    # two samples per cycle: one sample per grain and frame from the second period on
    assert ds.attrs["n_frame_pairs"] == 2 * CYCLES - 2
    assert ds["count"].values.sum() == ds.attrs["n_samples"]
    assert ds.attrs["n_samples"] + ds.attrs["n_samples_outside_grid"] == 1250 * (2 * CYCLES - 2)
    assert ds.attrs["n_samples_outside_grid"] < 0.01 * ds.attrs["n_samples"]  # jitter across the walls only


def test_netcdf_has_units_and_provenance(analysed):
    res = analysed["two"]
    with xr.open_dataset(res["fields"]) as ds:
        assert set(ds.data_vars) >= {"ux", "uy", "count", "packing"}
        assert ds["ux"].dims == ("y", "x")
        assert ds["ux"].attrs["units"] == "cm/s"
        assert ds["packing"].attrs["units"] == "1"
        assert ds["x"].attrs["units"] == "cm"
        assert ds.attrs["frequency_Hz"] == 10.0
        assert ds.attrs["amplitude_cm"] == 4.0
        assert "dump.txt" in ds.attrs["source_files"]
        np.testing.assert_allclose(ds["ux"].values, res["dataset"]["ux"].values)


def _pattern(analysed, kind):
    return json.loads(analysed[kind]["pattern"].read_text())


def test_two_bulk_rolls_with_downward_wall_flow(analysed):
    p = _pattern(analysed, "two")
    assert p["pattern"] == "bulk"
    assert (p["n_bulk_rolls"], p["n_surface_rolls"]) == (2, 0)
    assert p["wall_flow"] == {"left": "down", "right": "down"}
    left, right = sorted(p["rolls"], key=lambda r: r["centre"][0])
    assert left["sense"] == "ccw" and right["sense"] == "cw"
    assert left["circulation"] > 0 > right["circulation"]
    # centres of sin(2πx/L) sin(πy/H): (L/4, H/2) and (3L/4, H/2)
    assert left["centre"] == pytest.approx([L / 4, H / 2], abs=3.0)
    assert right["centre"] == pytest.approx([3 * L / 4, H / 2], abs=3.0)
    # circulation = ∫ω dA; over the whole roll [0, L/2] × [0, H], ω = (kx² + ky²) ψ with ψ = (U0/kx) sin sin
    # gives Γ = U0 (kx² + ky²) 4 / (kx² ky); the roll region (|ψ| > θ) leaves out only the rim where ψ is small
    kx, ky = 2 * math.pi / L, math.pi / H
    full = U0 * (kx**2 + ky**2) * 4 / (kx**2 * ky)
    assert 0.85 * full < left["circulation"] < 1.05 * full
    assert 0.85 * full < -right["circulation"] < 1.05 * full
    assert p["surface_height"] == pytest.approx(H, abs=2.0)
    for key in ("centre", "sense", "extent", "circulation"):
        assert key in left
    assert left["extent"]["xmin"] < L / 4 < left["extent"]["xmax"]


def test_four_rolls_are_coexisting(analysed):
    p = _pattern(analysed, "four")
    assert p["pattern"] == "coexisting"
    assert (p["n_bulk_rolls"], p["n_surface_rolls"]) == (2, 2)
    # down along the walls below y = H/2, up above: both senses are significant, neither is checked first
    assert p["wall_flow"] == {"left": "layered", "right": "layered"}
    cls = p["wall_flow_observable"]["wall_class"]
    for side in ("left", "right", "both"):
        assert (cls[side]["class"], cls[side]["layering"]) == ("layered", "down below, up above")
    bulk = [r for r in p["rolls"] if r["kind"] == "bulk"]
    surf = [r for r in p["rolls"] if r["kind"] == "surface"]
    assert all(r["centre"][1] == pytest.approx(H / 4, abs=3.0) for r in bulk)
    assert all(r["centre"][1] == pytest.approx(3 * H / 4, abs=3.0) for r in surf)
    left_surface = min(surf, key=lambda r: r["centre"][0])
    assert left_surface["sense"] == "cw"  # counter-rotating on top of the left (ccw) bulk roll


def test_no_rolls_in_pure_noise(analysed):
    p = _pattern(analysed, "none")
    assert p["pattern"] == "none"
    assert p["rolls"] == []
    assert p["wall_flow"] == {"left": "none", "right": "none"}
    assert p["psi_max"] < p["psi_threshold"]


def test_pictures_written(analysed):
    for kind in ("two", "four"):
        for key in ("fig2", "sections"):
            path = analysed[kind][key]
            assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
            assert path.stat().st_size > 10_000


def test_sections_are_the_papers_columns(analysed):
    from shakerdeck.analysis.plots import section, section_x

    ds = analysed["four"]["dataset"]
    assert section_x(ds, 0.3) == pytest.approx(30.0) and section_x(ds, 0.1) == pytest.approx(10.0)
    for var, x_at, comp in (("ux", 30.0, 0), ("uy", 10.0, 1)):
        y, v = section(ds, var, x_at)
        centre = (math.floor(x_at / ds.attrs["cell_cm"]) + 0.5) * ds.attrs["cell_cm"]
        expected = flow("four")(np.full_like(y, centre), y)[comp]
        bed = y < H - 2
        assert np.sqrt(np.mean((v[bed] - expected[bed]) ** 2)) < 0.15 * U0


def test_wall_band_uy_of_the_prescribed_flow(analysed):
    """The band means recover the prescribed u_y at the band cells (weighted like the field, by sample counts)."""
    from shakerdeck.analysis.wallband import band_columns, band_rows

    p = _pattern(analysed, "two")
    ds = analysed["two"]["dataset"]
    band = p["wall_band_uy"]
    X, Y = np.meshgrid(ds["x"].values, ds["y"].values)
    _, v = flow("two")(X, Y)
    n = ds["count"].values.astype(float)
    rows = band_rows(ds["y"].values, p["surface_height"])
    y = ds["y"].values
    assert rows[0] == 3 and np.all(np.diff(rows) == 1)  # BOTTOM_SKIP rows left out, then every row …
    assert y[rows[-1]] < p["surface_height"] <= y[rows[-1] + 1]  # … whose centre lies below the surface
    for side, cols in band_columns(ds.sizes["x"]).items():
        w = n[rows][:, cols]
        expected = float((w * v[rows][:, cols]).sum() / w.sum())
        assert expected < -3.0  # down at both walls: -U0 cos(2πx/L) sin(πy/H) over the band
        got = band[side]
        assert got["mean"] == pytest.approx(expected, abs=4 * got["sem"]), (side, got, expected)
        assert got["n_rows"] == len(rows) and got["n_samples"] == int(w.sum())
        assert 0 < got["sem"] < 0.1 * U0 and got["block_cycles"] >= 1 and "blocking" in got["sem_method"]
    left, right, both = band["left"], band["right"], band["both"]
    pooled = (left["mean"] * left["n_samples"] + right["mean"] * right["n_samples"]) / both["n_samples"]
    assert both["mean"] == pytest.approx(pooled, rel=1e-9)
    assert both["n_samples"] == left["n_samples"] + right["n_samples"]
    assert p["psi_max"] > 0 and p["averaging"] == "period"
    heights = p["surface_heights"]
    assert heights["half_bulk_packing"] == p["surface_height"]
    assert heights["dense_equivalent"] == pytest.approx(H, abs=2.0)  # a uniform bed 0 … H
