"""The depth-resolved analysis (``analysis/depth.py``) on synthetic frames with a known z-dependent flow.

Grains (radius 1 cm) fill a slab 20 cm wide, 30 cm high and D = 6 cm deep and are advected by a roll in the
y–z plane, ψ = S sin(π z/D) sin(π y/H): v_y = (π S/D) cos(π z/D) sin(π y/H), v_z = −(π S/H) sin(π z/D) cos(π y/H)
(ψ = 0 on the boundary: the grains stay inside and their density uniform). So u_y rises next to the front plate,
sinks next to the back one and averages to zero in the middle layer and over the depth; x is the container's
oscillation only. The layers' wall-band u_y must be the field's average over their cells.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from scipy import integrate

from shakerdeck.analysis.depth import layer_edges
from shakerdeck.analysis.dump import write_dump
from shakerdeck.analysis.pipeline import analyze_dumps
from shakerdeck.analysis.wallband import BOTTOM_SKIP
from shakerdeck.errors import UserError

L, H, D = 20.0, 30.0, 6.0
S = 6.0  # cm²/s: peak v_y = π S / D ≈ 3.1 cm/s
F, A, DT = 10.0, 4.0, 1e-4
PER_CYCLE, CYCLES, N = 2, 40, 3600


def _velocity(y: np.ndarray, z: np.ndarray, depth: float) -> tuple[np.ndarray, np.ndarray]:
    vy = math.pi * S / depth * np.cos(math.pi * z / depth) * np.sin(math.pi * y / H)
    vz = -math.pi * S / H * np.sin(math.pi * z / depth) * np.cos(math.pi * y / H)
    return vy, vz


def _write(path: Path, depth: float = D, periodic: bool = False, seed: int = 2) -> None:
    rng = np.random.default_rng(seed)
    # stratified: one grain in each cell of a 15 x 20 x 12 grid, anywhere inside it (a uniform density with far
    # less sampling noise than independent draws; the layer edges and the periodic shift fall on cell faces)
    cells = np.array([(i, j, k) for i in range(15) for j in range(20) for k in range(12)], float)
    u = (cells + rng.uniform(0.0, 1.0, cells.shape)) / np.array([15.0, 20.0, 12.0])
    x, y, z = 0.3 + u[:, 0] * (L - 0.6), u[:, 1] * H, u[:, 2] * depth
    steps = round(1.0 / F / PER_CYCLE / DT)
    sub = 20
    h = steps * DT / sub
    shake_start = 1000
    with open(path, "w") as fh:
        for k in range(CYCLES * PER_CYCLE + 1):
            step = shake_start + 300 + k * steps
            t = (step - shake_start) * DT
            zz = np.mod(z + 1.5, depth) if periodic else z  # periodic: the roll shifted across the boundary
            pos = np.column_stack([x + A * math.sin(2 * math.pi * F * t), y, zz])
            write_dump(
                fh,
                step,
                np.arange(1, N + 1),
                np.ones(N, int),
                pos,
                [(-10.0, 30.0), (-5.0, 60.0), (0.0, depth)],
                {"radius": np.ones(N)},
                bounds_flags="ff ff " + ("pp" if periodic else "ff"),
            )
            for _ in range(sub):  # RK4 in the y-z plane
                k1 = _velocity(y, z, depth)
                k2 = _velocity(y + 0.5 * h * k1[0], z + 0.5 * h * k1[1], depth)
                k3 = _velocity(y + 0.5 * h * k2[0], z + 0.5 * h * k2[1], depth)
                k4 = _velocity(y + h * k3[0], z + h * k3[1], depth)
                y = y + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
                z = z + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])


def _expected(z_lo: float, z_hi: float, y_lo: float, y_hi: float, shift: float = 0.0) -> float:
    """The mean of v_y over z_lo < z < z_hi, y_lo < y < y_hi (uniform density)."""

    def f(y: float, z: float) -> float:
        return float(_velocity(np.array(y), np.array((z - shift) % D), D)[0])

    val, _ = integrate.dblquad(f, z_lo, z_hi, y_lo, y_hi)
    return val / ((z_hi - z_lo) * (y_hi - y_lo))


def _analyse(tmp_path: Path, periodic: bool = False, layers: int | None = None) -> tuple[dict, Path]:
    dump = tmp_path / "dump.txt"
    _write(dump, periodic=periodic)
    out = tmp_path / "a"
    res = analyze_dumps(
        [dump],
        F,
        A,
        L,
        DT,
        [1],
        out,
        1000,
        progress=False,
        snapshots_per_cycle=PER_CYCLE,
        depth=D,
        periodic_z=periodic,
        depth_layers=layers,
    )
    return res, out


@pytest.mark.integration
def test_plate_layers_carry_the_known_flow(tmp_path: Path) -> None:
    res, out = _analyse(tmp_path)
    assert {"depth_nc", "depth_json", "depth_png"} <= set(res)
    summary = json.loads((out / "depth.json").read_text())
    assert summary["names"] == ["front", "middle", "back"]
    assert [summary["layers"][n]["z_range"] for n in summary["names"]] == [[0, 2], [2, 4], [4, 6]]
    with xr.open_dataset(out / "depth.nc") as ds:
        ds = ds.load()
    h = float(ds.attrs["cell_cm"])
    top = BOTTOM_SKIP * h + summary["band_rows"] * h  # the band rows: from BOTTOM_SKIP rows up to the surface
    assert summary["band_rows"] >= 6
    for name, (z_lo, z_hi) in zip(summary["names"], ((0, 2), (2, 4), (4, 6)), strict=True):
        band = summary["layers"][name]["both"]
        expect = _expected(z_lo, z_hi, BOTTOM_SKIP * h, top)
        assert band["mean"] == pytest.approx(expect, abs=0.03), (name, band, expect)  # measured within 0.01
        assert math.isfinite(band["sem"]) and 0 < band["sem"] < 0.2 and "blocking" in band["sem_method"]
    front, middle, back = (summary["layers"][n]["both"]["mean"] for n in ("front", "middle", "back"))
    assert front > 1.5 and back < -1.5 and abs(middle) < 0.03
    drag = summary["plate_drag"]
    assert abs(drag["difference"]) < 0.05 and drag["sem"] > 0  # up at the front, down at the back: they cancel
    # the field of each layer: the count-weighted u_y over all its cells is the flow's mean over the layer
    for name, (z_lo, z_hi) in zip(summary["names"], ((0, 2), (2, 4), (4, 6)), strict=True):
        layer = ds.sel(layer=name)
        n = layer["count"].values
        mean = float(np.nansum(layer["uy"].values * n) / n.sum())
        assert mean == pytest.approx(_expected(z_lo, z_hi, 0.0, H), abs=0.03)
        assert float(np.nanmax(np.abs(layer["ux"].values))) < 1e-3  # no flow along x (the drive is removed)
    # the depth-averaged headline sees none of it, and pattern.json names the layers' values
    pattern = json.loads((out / "pattern.json").read_text())
    assert abs(pattern["wall_band_uy"]["both"]["mean"]) < 0.05
    assert pattern["depth_resolved"]["wall_band_uy"]["front"]["mean"] == pytest.approx(front)
    assert (out / "depth.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.integration
def test_periodic_slab_layers_fold_z(tmp_path: Path) -> None:
    _, out = _analyse(tmp_path, periodic=True)
    summary = json.loads((out / "depth.json").read_text())
    assert summary["names"] == ["z0", "z1", "z2"] and "plate_drag" not in summary
    with xr.open_dataset(out / "depth.nc") as ds:
        h = float(ds.attrs["cell_cm"])
    top = BOTTOM_SKIP * h + summary["band_rows"] * h
    for name, (z_lo, z_hi) in zip(summary["names"], ((0, 2), (2, 4), (4, 6)), strict=True):
        band = summary["layers"][name]["both"]
        # measured within 0.045 (the grains' sampling of the steep v_y next to the roll's edge)
        assert band["mean"] == pytest.approx(_expected(z_lo, z_hi, BOTTOM_SKIP * h, top, shift=1.5), abs=0.06)


def test_layers_and_their_errors() -> None:
    edges, names = layer_edges(6.0, 2.0, False)
    assert names == ["front", "middle", "back"] and edges.tolist() == [0, 2, 4, 6]
    assert layer_edges(5.0, 2.0, False)[1] == ["z0", "z1", "z2"]  # too thin for plate layers of d̄
    assert layer_edges(6.0, 2.0, False, 6)[0].tolist() == [0, 1, 2, 3, 4, 5, 6]
    with pytest.raises(UserError, match="depth layers must be at least 1"):
        layer_edges(6.0, 2.0, False, 0)
    with pytest.raises(UserError, match="slab depth must be a positive length"):
        layer_edges(float("nan"), 2.0, False)
