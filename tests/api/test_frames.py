"""``to_dataframe()``: a run's pattern as one row whose values are the pattern's, and every campaign's table as
the DataFrame of the file it wrote (study, map, sweep analysis; a reproduction's claims)."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

import shakerdeck as sd
from shakerdeck.api._frames import flatten, outcome_frame
from shakerdeck.reproduction.orchestrate import Outcome as ReproductionOutcome

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"

pytestmark = pytest.mark.integration


def test_flatten_joins_nested_keys_and_drops_lists():
    data = {"a": {"b": {"c": 1.5}, "d": [1, 2]}, "e": "up", "f": None, "g": True}
    assert flatten(data) == {"a_b_c": 1.5, "e": "up", "g": True}


def test_a_runs_pattern_is_one_row_of_its_own_values(tmp_path):
    run = sd.generate(TINY, tmp_path / "t")
    run.run(progress=False)
    result = run.analyze(progress=False)
    df = result.to_dataframe()
    p = result.pattern
    assert len(df) == 1 and df.index[0] == str(run.path if hasattr(run, "path") else run)
    for side in ("left", "right", "both"):
        assert df[f"wall_band_uy_{side}_mean"].iloc[0] == p["wall_band_uy"][side]["mean"]
        assert df[f"wall_band_uy_{side}_sem"].iloc[0] == p["wall_band_uy"][side]["sem"]
    assert df["n_bulk_rolls"].iloc[0] == p["n_bulk_rolls"] and df["pattern"].iloc[0] == p["pattern"]
    obs = p["wall_flow_observable"]
    assert df["wall_flow_observable_paper_averaging_both_mean"].iloc[0] == obs["paper_averaging"]["both"]["mean"]
    assert not any(isinstance(v, list) for v in df.iloc[0].tolist())


def test_a_study_and_a_map_give_their_tables(tmp_path):
    study = sd.study(TINY, {"mu": [0.0]}, tmp_path / "st", progress=False)
    pd.testing.assert_frame_equal(study.to_dataframe(), pd.read_csv(tmp_path / "st" / "study.csv"))
    m = sd.map(TINY, "amplitude=1,2", "gamma_n=1e4", tmp_path / "m", progress=False)
    df = m.to_dataframe()
    pd.testing.assert_frame_equal(df, pd.read_csv(tmp_path / "m" / "map.csv"))
    assert sorted(df["amplitude"]) == [1, 2]


def test_a_sweep_analysis_gives_its_table(tmp_path):
    sweep = sd.sweep(TINY, {"gamma_n": [1e3, 1e4]}, tmp_path / "sw")
    sweep.submit(progress=False)
    analysis = sweep.analyze(progress=False)
    df = analysis.to_dataframe()
    pd.testing.assert_frame_equal(df, pd.read_csv(analysis.folder / "sweep.csv"))  # the analysed table
    assert "wall_band_uy" in " ".join(df.columns) or "pattern" in df.columns
    df.loc[0, "gamma_n"] = -1.0  # a copy: the cached table is not changed through it
    assert analysis.table.loc[0, "gamma_n"] != -1.0


def test_a_reproduction_gives_its_claims_and_nothing_written_is_an_error(tmp_path):
    claims = [
        {"name": "lower_acceleration", "verdict": "disagrees", "reading": "r", "rule": "x", "sources": []},
        {"name": "velocity_indicator", "verdict": "inconclusive", "reading": "s", "rule": "y", "sources": []},
    ]
    (tmp_path / "verdicts.json").write_text(json.dumps({"claims": claims}))
    out = ReproductionOutcome(outdir=tmp_path, sweeps={}, links={})
    df = out.to_dataframe()
    assert list(df["name"]) == ["lower_acceleration", "velocity_indicator"]
    assert list(df["verdict"]) == ["disagrees", "inconclusive"]
    empty = ReproductionOutcome(outdir=tmp_path / "none", sweeps={}, links={})
    with pytest.raises(sd.UserError, match="wrote no table"):
        outcome_frame(empty)
