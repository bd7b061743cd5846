"""Wall-band mean u_y and its standard error by blocking over cycles; the surface-height definitions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shakerdeck.analysis.dump import Frame
from shakerdeck.analysis.fields import CycleAccumulator, Drive
from shakerdeck.analysis.surface import surface_heights
from shakerdeck.analysis.wallband import TARGET_BLOCKS, BandBlocks, ratio_sem, wall_band_uy

F, A, DT = 10.0, 4.0, 1e-4  # Hz, cm, s: 1000 steps per period
T = 1.0 / F


def test_band_blocks_sum_to_the_cycles_they_hold():
    """Per-cycle increments 1..C fed as cumulative sums: every block holds the sum of its own cycles."""
    blocks = BandBlocks()
    cum = np.zeros((2, 2, 3))
    cycles = 203
    for c in range(cycles):
        blocks.before_pair(c, lambda: cum.copy())
        cum[0] += 1.0  # one sample per cycle and row
        cum[1] += c  # u_y sum = cycle index
        assert len(blocks._snaps) < 2 * TARGET_BLOCKS
    n, s = blocks.blocks(cum)
    b = blocks.block_cycles
    assert b == 4  # 1 until 64 blocks, then 2, then 4 (32 <= blocks of 4 cycles < 64)
    assert n.shape == (2, math.ceil(cycles / b), 3)
    for j in range(n.shape[1]):
        held = range(j * b, min(cycles, (j + 1) * b))
        np.testing.assert_allclose(n[:, j], len(held))
        np.testing.assert_allclose(s[:, j], sum(held))


def test_band_blocks_with_growing_rows_and_skipped_cycles():
    blocks = BandBlocks()
    blocks.before_pair(5, lambda: np.zeros((2, 2, 1)))
    blocks.before_pair(8, lambda: np.ones((2, 2, 1)))  # cycles 6, 7 hold nothing: empty blocks
    n, _ = blocks.blocks(np.full((2, 2, 4), 3.0))  # the grid grew to 4 rows since
    assert n.shape == (2, 4, 4)
    np.testing.assert_allclose(n[0, :, 0], [1.0, 0.0, 0.0, 2.0])
    np.testing.assert_allclose(n[0, :, 1:], [[0, 0, 0], [0, 0, 0], [0, 0, 0], [3, 3, 3]])


def test_ratio_sem_is_the_standard_error_of_block_means_for_equal_blocks():
    rng = np.random.default_rng(0)
    means = rng.normal(2.0, 0.5, 25)
    n = np.full(25, 40.0)
    se, b = ratio_sem(n, means * n)
    assert b == 25
    assert se == pytest.approx(np.std(means, ddof=1) / math.sqrt(25), rel=1e-12)
    assert math.isnan(ratio_sem(np.array([3.0, 0.0]), np.array([1.0, 0.0]))[0])  # one non-empty block


def _correlated_run(seed: int, cycles: int = 200, n_grains: int = 40, rho: float = 0.5, sigma: float = 1.0):
    """Grains in both wall bands, moving vertically with a flow c_k common to all of them and changing from
    cycle to cycle as AR(1) (correlation rho per cycle), plus a small individual scatter. Two frames per cycle."""
    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.uniform(0.5, 5.5, n_grains // 2), rng.uniform(94.5, 99.5, n_grains // 2)])
    y = rng.uniform(15.0, 30.0, n_grains)
    acc = CycleAccumulator(Drive(F, A, DT, 0), 100.0, [1], cell=2.0)
    c = 0.0
    ids = np.arange(1, n_grains + 1)
    for k in range(2 * cycles):
        if k % 2 == 0:
            c = rho * c + math.sqrt(1 - rho**2) * sigma * rng.normal()
        t = k * 500 * DT
        pos = np.column_stack([x + A * math.sin(2 * math.pi * F * t), y, np.zeros(n_grains)])
        acc.add(Frame(k * 500, ids, np.ones(n_grains, int), pos, {"radius": np.ones(n_grains)}))
        y = y + c * T / 2 + rng.normal(0.0, 0.02, n_grains)
    return wall_band_uy(acc.dataset(), surface=1e9)


@pytest.mark.integration
def test_blocked_sem_matches_the_scatter_over_realisations_and_the_naive_one_does_not():
    runs = [_correlated_run(seed) for seed in range(40)]
    means = np.array([r["both"]["mean"] for r in runs])
    true_se = float(np.std(means, ddof=1))
    blocked = float(np.mean([r["both"]["sem"] for r in runs]))
    naive = float(np.mean([r["both"]["sem_independent"] for r in runs]))
    # AR(1) over cycles: SE of a 200-cycle mean ≈ sigma sqrt((1 + rho)/(1 - rho) / 200) ≈ 0.12 cm/s
    assert true_se == pytest.approx(math.sqrt(3.0 / 200), rel=0.35)
    assert 0.7 < blocked / true_se < 1.4, (blocked, true_se)
    assert naive < 0.3 * true_se  # samples taken as independent: far too small
    r = runs[0]["left"]
    assert r["block_cycles"] == 4 and r["n_blocks"] == 50
    assert set(r["sem_by_block_cycles"]) == {"4", "8"}  # 50 and 25 blocks; 13 blocks of 16 are too few
    assert r["sem"] == max(r["sem_by_block_cycles"].values())
    assert "blocking" in r["sem_method"]


def test_short_runs_fall_back_and_say_so():
    res = _correlated_run(1, cycles=3)
    assert "too few cycles" in res["left"]["sem_method"] or "rough" in res["left"]["sem_method"]
    assert math.isfinite(res["left"]["sem"])


def test_wall_band_uy_is_count_weighted_over_the_band_cells():
    """A field of known cells: the band mean is Σ n u_y / Σ n over the 3 wall columns and rows 3 … surface."""
    import xarray as xr

    ny, nx, h = 20, 10, 2.0
    rng = np.random.default_rng(3)
    count = rng.integers(1, 50, (ny, nx))
    uy = rng.normal(0, 3, (ny, nx))
    y = (np.arange(ny) + 0.5) * h
    ds = xr.Dataset(
        {"uy": (("y", "x"), uy), "count": (("y", "x"), count), "uy_sem": (("y", "x"), np.full((ny, nx), 0.1))},
        coords={"y": y, "x": (np.arange(nx) + 0.5) * h},
    )
    surface = 25.0  # rows 3 … 11 (centres 7 … 23)
    res = wall_band_uy(ds, surface)
    rows = slice(3, 12)
    for side, cols in (("left", slice(0, 3)), ("right", slice(7, 10))):
        n, u = count[rows, cols], uy[rows, cols]
        assert res[side]["mean"] == pytest.approx(float((n * u).sum() / n.sum()))
        assert res[side]["n_rows"] == 9
        assert res[side]["n_samples"] == int(n.sum())
        assert res[side]["sem"] == pytest.approx(math.sqrt(float(((n * 0.1) ** 2).sum())) / n.sum())
        assert "independent" in res[side]["sem_method"]  # no block sums in this field
    both_n = count[rows][:, [0, 1, 2, 7, 8, 9]]
    both_u = uy[rows][:, [0, 1, 2, 7, 8, 9]]
    assert res["both"]["mean"] == pytest.approx(float((both_n * both_u).sum() / both_n.sum()))


def test_surface_height_definitions():
    """A column-uniform bed: packing 0.8 up to y = 40, then a linear fall to 0 at y = 60 (cells of 1 cm)."""
    y = np.arange(100) + 0.5
    phi = np.where(y < 40, 0.8, np.clip(0.8 * (60 - y) / 20, 0, None))
    packing = np.tile(phi[:, None], (1, 7))
    s = surface_heights(y, packing)
    assert s["half_bulk_packing"] == pytest.approx(50.0, abs=0.01)  # 0.8 (60 - y)/20 = 0.4
    assert s["tenth_bulk_packing"] == pytest.approx(58.0, abs=0.01)  # = 0.08
    area = np.cumsum(phi)
    assert s["area_99"] == pytest.approx(float(np.interp(0.99 * area[-1], area, y + 0.5)), abs=0.01)
    assert s["dense_equivalent"] == pytest.approx(50.0, abs=0.01)  # (0.8 × 40 + 0.8 × 20/2) / 0.8
    assert set(surface_heights(y, np.zeros_like(packing)).values()) == {None}
