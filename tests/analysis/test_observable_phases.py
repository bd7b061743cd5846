"""The phase-uniform headline on synthetic frames whose wall-band population depends on the drive phase by
construction (issue 29): it recovers the phase-uniform answer from K = 4 phases on; the paper's two phases do not.

Frames: 16 per cycle (phases j/16), container frame, no noise. Per wall, ``N_D`` grains sit in the band
(x = 3 cm from the wall; cells of 2 cm, band = 3 columns = 6 cm) at every phase and sink at ``V_D``; ``N_U`` grains
rise at ``V_U`` and sit in the band only for drive phases in [1.5/16, 5.5/16) ∪ [9.5/16, 13.5/16) — half the
cycle, around mid-stroke — and in the middle of the box otherwise; a bed at rest (x in [10, 90], y < 40 cm) gives
the surface. Every grain's one-period displacement is its velocity × T at every phase, so the phase-uniform band
mean is ``(N_D V_D + ½ N_U V_U) / (N_D + ½ N_U)``. Frames at phases 0 and π never see the rising grains: the paper's
two-snapshot value is ``V_D``.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers.analyze_synth import DRIVE, L, write_frames

from shakerdeck.analysis.pipeline import analyze_dumps

S = 16
CYCLES = 20
N_D, N_U = 40, 40
V_D, V_U = -1.0, 3.0  # cm/s
T = 1.0 / DRIVE["frequency"]
WINDOW = {2, 3, 4, 5, 10, 11, 12, 13}  # frame phases j/16 inside [1.5/16, 5.5/16) ∪ [9.5/16, 13.5/16)
REL = 1e-6  # the dump text holds positions to ~1e-8 relative
EXPECTED = (N_D * V_D + 0.5 * N_U * V_U) / (N_D + 0.5 * N_U)


def _frames(seed: int = 3) -> tuple[list[np.ndarray], np.ndarray]:
    rng = np.random.default_rng(seed)
    n_band = 2 * (N_D + N_U)
    side = np.arange(n_band) % 2  # 0 = left, 1 = right
    rising = np.arange(n_band) // 2 >= N_D
    y0 = rng.uniform(12.0, 24.0, n_band)
    v = np.where(rising, V_U, V_D)
    x_in = np.where(side == 0, 3.0, L - 3.0)
    x_out = np.where(side == 0, 46.0, 54.0)
    bed = np.column_stack([rng.uniform(10.0, 90.0, 1500), rng.uniform(0.5, 40.0, 1500)])
    frames = []
    for k in range(CYCLES * S):
        inside = ~rising | ((k % S) in WINDOW)
        x = np.where(inside, x_in, x_out)
        y = y0 + v * k * T / S
        frames.append(np.vstack([np.column_stack([x, y]), bed]))
    return frames, np.full(n_band + len(bed), 1.0)


@pytest.fixture(scope="module")
def pattern(tmp_path_factory):
    d = tmp_path_factory.mktemp("phase_population")
    drive = write_frames(d / "dump.txt", *_frames(), per_cycle=S)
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
    return res["result"]


def test_the_headline_is_the_phase_uniform_answer(pattern):
    band = pattern["wall_band_uy"]
    for side in ("left", "right", "both"):
        assert band[side]["mean"] == pytest.approx(EXPECTED, rel=REL)
        assert band[side]["n_phases"] == S
    # the field's own midpoint band mean (period averaging, every frame) is the same number
    assert pattern["wall_band_uy_midpoint"]["both"]["mean"] == pytest.approx(EXPECTED, rel=REL)


def test_every_offset_of_k_4_and_more_recovers_it_and_the_papers_two_phases_do_not(pattern):
    obs = pattern["wall_flow_observable"]
    table = {c["K"]: c for c in obs["convergence"]}
    assert sorted(table) == [2, 4, 8, 16]
    for K in (4, 8, 16):
        assert len(table[K]["offsets"]) == S // K
        for row in table[K]["offsets"]:
            assert len(row["phases"]) == K
            assert row["both"]["mean"] == pytest.approx(EXPECTED, rel=REL), (K, row["phases"])
        assert table[K]["both_spread"] == pytest.approx(0.0, abs=REL)
    # two phases: the answer depends on which two (rising grains seen at both or at neither)
    both_seen = (N_D * V_D + N_U * V_U) / (N_D + N_U)
    for row in table[2]["offsets"]:
        j = round(row["phases"][0] * S)
        assert row["both"]["mean"] == pytest.approx(both_seen if j in WINDOW else V_D, rel=REL), row["phases"]
    paper = obs["paper_averaging"]
    assert paper["phases"] == [0.0, 0.5]
    assert paper["both"]["mean"] == pytest.approx(V_D, rel=REL)
    assert abs(paper["both"]["mean"] - EXPECTED) > 1.0
    assert paper["difference"]["both"]["mean"] == pytest.approx(V_D - EXPECTED, rel=REL)


def test_decomposition_by_start_phase_shows_the_population(pattern):
    dec = pattern["wall_flow_observable"]["decomposition"]["both"]
    share = np.array(dec["share"])
    n_j = np.where([j in WINDOW for j in range(S)], 2 * (N_D + N_U), 2 * N_D)
    np.testing.assert_allclose(share, n_j / n_j.sum(), rtol=1e-12)
    uy = np.array(dec["uy_at_start_phase"])
    np.testing.assert_allclose(uy, np.where(n_j > 2 * N_D, (N_D * V_D + N_U * V_U) / (N_D + N_U), V_D), rtol=REL)
    assert dec["sum_by_start_phase"] == pytest.approx(EXPECTED, rel=REL)
    assert dec["sum_by_interval"] == pytest.approx(EXPECTED, rel=REL)


def test_band_widths_are_reported(pattern):
    widths = pattern["wall_flow_observable"]["band_widths"]
    assert sorted(widths) == ["2", "3", "4"]
    # the band grains sit at 3 cm (column 1 of 2 cm cells): in all three widths; the bed starts at x = 10 cm
    for key in ("2", "3", "4"):
        assert widths[key]["width_cm"] == pytest.approx(int(key) * 2.0, rel=0.02)
        assert widths[key]["both"]["mean"] == pytest.approx(EXPECTED, rel=REL)
