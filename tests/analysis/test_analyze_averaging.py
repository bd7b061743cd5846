"""``--averaging period|half-period`` on dumps with a known compression/expansion asymmetry at the walls.

Grains next to each wall sit 1 cm from it at phase 0 and 3 cm from it at phase π (cells of 2 cm: the first and
the second column), rise by v T/2 from phase 0 to π and sink by (v/2) T/2 from π to 2π. Predictions:

* period (displacement over T, binned at the midpoint): u_x = 0 and u_y = v/4 in both columns;
* half-period (displacement over T/2, binned at the earlier position): at 1 cm u_x = +(3 − 1)/(T/2) towards the
  bed and u_y = +v; at 3 cm u_x = −2/(T/2) and u_y = −v/2;
* the wall band's count-weighted u_y is v/4 either way (the paper: the vertical motion at the walls "cannot be
  altered by this particular averaging").
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr
from helpers.analyze_synth import DRIVE, L, breathing_wall_positions, write_frames, write_synthetic

from shakerdeck.analysis.wallband import wall_band_uy
from shakerdeck.cli import main

V = 4.0  # cm/s
T = 1.0 / DRIVE["frequency"]
CYCLES = 20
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


def _analyse(tmp_path, averaging: str, phase0: float) -> tuple[dict, xr.Dataset]:
    dump = tmp_path / f"breathing-{phase0}.txt"
    if not dump.exists():
        write_frames(dump, *breathing_wall_positions(CYCLES, V), per_cycle=2, phase0=phase0)
    out = tmp_path / f"{averaging}-{phase0}"
    assert main(["analyze", str(dump), *FLAGS, "--averaging", averaging, "-o", str(out)]) == 0
    with xr.open_dataset(out / "fields.nc") as ds:
        ds.load()
    return json.loads((out / "pattern.json").read_text()), ds


def _column_means(ds, col: int) -> tuple[float, float, int]:
    n = ds["count"].values[:, col].astype(float)
    ux = np.nansum(n * np.nan_to_num(ds["ux"].values[:, col])) / n.sum()
    uy = np.nansum(n * np.nan_to_num(ds["uy"].values[:, col])) / n.sum()
    return float(ux), float(uy), int(n.sum())


@pytest.mark.parametrize("phase0", [0.0, 0.7])  # 0.7 rad: the container is displaced at the sampled phases
@pytest.mark.integration
def test_period_and_half_period_give_the_predicted_fields(tmp_path, phase0):
    p_period, period = _analyse(tmp_path, "period", phase0)
    p_half, half = _analyse(tmp_path, "half-period", phase0)
    assert period.attrs["averaging"] == "period" and half.attrs["averaging"] == "half-period"
    assert p_period["averaging"] == "period" and p_half["averaging"] == "half-period"
    assert half.attrs["method"].startswith("half-period") and period.attrs["method"].startswith("one-period")
    assert period.attrs["cell_cm"] == pytest.approx(2.0)
    nx = period.sizes["x"]
    # left wall: columns 0 (1 cm) and 1 (3 cm); right wall mirrored: columns nx-1 and nx-2, towards the bed = -x
    for near, far, inward in ((0, 1, +1.0), (nx - 1, nx - 2, -1.0)):
        for col in (near, far):
            ux, uy, _ = _column_means(period, col)
            assert ux == pytest.approx(0.0, abs=0.01)
            assert uy == pytest.approx(V / 4, abs=0.01)
        ux, uy, n_near = _column_means(half, near)
        assert ux == pytest.approx(inward * 2.0 / (T / 2), rel=1e-3)
        assert uy == pytest.approx(V, rel=1e-3)
        ux, uy, n_far = _column_means(half, far)
        assert ux == pytest.approx(-inward * 2.0 / (T / 2), rel=1e-3)
        assert uy == pytest.approx(-V / 2, rel=1e-3)
        assert abs(n_near - n_far) <= 30  # one sample per grain and frame, alternating between the two columns
    # the bulk is at rest either way
    mid = slice(10, nx - 10)
    for ds in (period, half):
        occupied = ds["count"].values[:, mid] > 0
        assert np.abs(ds["ux"].values[:, mid][occupied]).max() < 1e-2
    # the wall band's mean u_y: v/4 both ways (half-period: 2C frames give C rising and C - 1 sinking samples
    # per grain, hence (C v - (C - 1) v/2) / (2C - 1), v/4 for many cycles)
    expected = {"period": V / 4, "half-period": (CYCLES * V - (CYCLES - 1) * V / 2) / (2 * CYCLES - 1)}
    for ds in (period, half):
        band = wall_band_uy(ds, surface=1e9)
        for side in ("left", "right", "both"):
            assert band[side]["mean"] == pytest.approx(expected[ds.attrs["averaging"]], abs=0.01)


def test_half_period_needs_frames_half_a_period_apart(tmp_path, capsys):
    dump = tmp_path / "one_per_cycle.txt"
    write_synthetic(dump, "none", n_grains=100, cycles=6, per_cycle=1)
    rc = main(["analyze", str(dump), *FLAGS, "--averaging", "half-period", "-o", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and "half a drive period" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert main(["analyze", str(dump), *FLAGS, "-o", str(tmp_path / "p")]) == 0  # period averaging works


def test_unknown_averaging_is_a_usage_error(tmp_path, capsys):
    dump = tmp_path / "d.txt"
    write_synthetic(dump, "none", n_grains=50, cycles=2)
    with pytest.raises(SystemExit) as exc:
        main(["analyze", str(dump), *FLAGS, "--averaging", "quarter"])
    assert exc.value.code == 2
    from shakerdeck.analysis.fields import CycleAccumulator, Drive
    from shakerdeck.errors import UserError

    with pytest.raises(UserError, match="--averaging"):
        CycleAccumulator(Drive(10.0, 4.0, 1e-5), L, [1], averaging="quarter")
