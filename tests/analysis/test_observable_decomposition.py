"""The wall-flow observable on a real tiny run (the plugin pair style, 8 frames per cycle): its decompositions sum to
the headline to round-off, the band's mass budget closes exactly, the headline is the field's band mean, and
`shakerdeck analyze` prints the headline, the paper's two-phase diagnostic and the layered class (issue 29).

Nothing here holds the chaotic trajectory's statistics to a value: only identities that hold for any trajectory.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from shakerdeck.cli import main
from shakerdeck.deck.render import generate
from shakerdeck.resources import examples_dir
from shakerdeck.specification.schema import load_spec, with_overrides

S = 8


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    spec = with_overrides(load_spec(examples_dir() / "tiny.toml"), {"average_cycles": 6, "snapshots_per_cycle": S})
    rundir = generate(spec, tmp_path_factory.mktemp("observable") / "run")
    assert main(["run", str(rundir), "--no-progress"]) == 0
    return rundir


@pytest.fixture(scope="module")
def pattern(run):
    assert main(["analyze", str(run), "--no-progress"]) == 0
    return json.loads((run / "analysis" / "pattern.json").read_text())


def test_both_decompositions_sum_to_the_headline(pattern):
    obs = pattern["wall_flow_observable"]
    dec = obs["decomposition"]
    assert obs["n_phases"] == S and dec["pairs_without_full_path"] == 0
    for side in ("left", "right", "both"):
        head = pattern["wall_band_uy"][side]["mean"]
        assert math.isfinite(head)
        by_start, by_interval = np.array(dec[side]["by_start_phase"]), np.array(dec[side]["by_interval"])
        assert len(by_start) == len(by_interval) == S
        scale = max(1.0, float(np.abs(by_interval).sum()))
        assert by_start.sum() == pytest.approx(head, abs=1e-12 * scale)
        assert by_interval.sum() == pytest.approx(head, abs=1e-12 * scale)
        assert dec[side]["sum_minus_headline"] == pytest.approx(0.0, abs=1e-12 * scale)
        assert np.ptp(by_interval) > 0  # a real decomposition, not the headline spread evenly
        assert sum(dec[side]["share"]) == pytest.approx(1.0, abs=1e-12)
    for side in ("left", "right"):
        halves = dec[side]["compression_cm_per_cycle"] + dec[side]["expansion_cm_per_cycle"]
        period = 1.0 / 10.0
        assert halves == pytest.approx(pattern["wall_band_uy"][side]["mean"] * period, abs=1e-12 * scale)
    # the by-start-phase pieces are the per-phase values weighted by the band's population at that phase
    both = dec["both"]
    np.testing.assert_allclose(
        np.array(both["share"]) * np.array(both["uy_at_start_phase"]), both["by_start_phase"], rtol=1e-12, atol=1e-14
    )


def test_the_band_budget_closes_exactly(pattern):
    budget = pattern["wall_flow_observable"]["budget"]
    moved = 0.0
    for side in ("left", "right"):
        b = {k: np.array(v) for k, v in budget[side].items() if isinstance(v, list)}
        assert len(b["change"]) == S
        np.testing.assert_allclose(b["change"], b["in_bottom"] + b["in_side"] - b["out_top"], atol=1e-12)
        moved += float(np.abs(b["in_side"]).sum() + np.abs(b["in_bottom"]).sum() + np.abs(b["out_top"]).sum())
    assert moved > 0


def test_headline_is_the_field_band_mean_and_the_widths_and_profile_are_there(pattern):
    head, field = pattern["wall_band_uy"], pattern["wall_band_uy_midpoint"]
    for side in ("left", "right", "both"):
        assert head[side]["mean"] == pytest.approx(field[side]["mean"], rel=1e-12)
        assert head[side]["n_samples"] == field[side]["n_samples"]
    obs = pattern["wall_flow_observable"]
    assert obs["band_widths"]["3"]["both"]["mean"] == pytest.approx(head["both"]["mean"], rel=1e-12)
    assert [c["K"] for c in obs["convergence"]] == [2, 4, 8]
    assert obs["convergence"][-1]["offsets"][0]["both"]["mean"] == pytest.approx(head["both"]["mean"], rel=1e-12)
    prof = obs["profile"]
    assert len(prof["y"]) == len(prof["both"]["uy"]) == len(prof["both"]["sem"])
    # the band rows of the profile, count-weighted, give the headline again
    n = np.array(prof["both"]["n_samples"], float)
    uy = np.nan_to_num(np.array(prof["both"]["uy"], float))
    rows = np.array(prof["in_band_rows"])
    assert float((n * uy)[rows].sum() / n[rows].sum()) == pytest.approx(head["both"]["mean"], rel=1e-9)
    assert set(pattern["wall_class"].values()) <= {"up", "down", "layered", "none"}


def test_analyze_prints_the_headline_the_paper_diagnostic_and_the_class(run, pattern, capsys):
    capsys.readouterr()
    assert main(["analyze", str(run), "--no-progress", "-o", str(run / "again")]) == 0
    out = capsys.readouterr().out
    assert f"all {S} phases" in out
    paper = pattern["wall_flow_observable"]["paper_averaging"]
    assert f"paper_averaging (phases 0, 0.5 of the period): both {paper['both']['mean']:+.3g}" in out
    assert "K = 2:" in out and "K = 8:" in out
    assert "note:" not in out  # 8 phases: phase-uniform
    pairs = pattern["wall_flow_observable"]["convergence"][0]
    assert pairs["K"] == 2 and len(pairs["offsets"]) == S // 2
    assert (
        "phase pairs (φ, φ + 1/2), both walls: "
        + ", ".join(f"{r['phases'][0]:.4g}: {r['both']['mean']:+.3g}" for r in pairs["offsets"])
        in out
    )
    dec = pattern["wall_flow_observable"]["decomposition"]["left"]
    assert f"left compression {dec['compression_cm_per_cycle']:+.3g}, expansion" in out
    cls = pattern["wall_class"]
    assert f"wall class (fluxes through cuts at 1/4, 1/2, 3/4 depth): left {cls['left']}" in out


def test_an_analysis_without_the_observable_is_not_reused(run, pattern, tmp_path):
    """An analysis made before the observable (no record, or a record of an older analysis version) is stale;
    the one just made is current."""
    from shakerdeck.analysis.provenance import ANALYSIS_VERSION, RECORD_KEY, is_current

    adir = run / "analysis"
    assert is_current(run, adir)
    saved = (adir / "pattern.json").read_text()
    try:
        old = {k: v for k, v in pattern.items() if k not in ("wall_flow_observable", RECORD_KEY)}
        (adir / "pattern.json").write_text(json.dumps(old))
        assert not is_current(run, adir)
        older = {**pattern, RECORD_KEY: {**pattern[RECORD_KEY], "analysis_version": ANALYSIS_VERSION - 1}}
        (adir / "pattern.json").write_text(json.dumps(older))
        assert not is_current(run, adir)
    finally:
        (adir / "pattern.json").write_text(saved)
    assert is_current(run, adir)
