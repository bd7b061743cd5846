"""The map's error model and decided rule (issue 29) on synthetic rows: a known scatter gives the known SE and χ²,
a 1-seed point's SE is its blocked SE inflated by the measured excess, the Bonferroni z for N points and its
expected false decisions, the new columns of ``map.csv`` / ``boundary.csv`` (the committed tables' columns keep
their places) and the planning's use of the rule."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from helpers.batch_helpers import TINY, map_plan

from shakerdeck.analysis import scatter as sc
from shakerdeck.regime import boundary as bnd
from shakerdeck.regime.plan import GRID, MapPoint, bisect_round
from shakerdeck.regime.runner import _planning_sems
from shakerdeck.regime.table import columns, error_model_lines, point_stats, with_point_stats

DOCS = Path(__file__).resolve().parents[2] / "docs" / "regimes"


def _rows(plan, data):
    """``map.csv``-like rows of ``(x, y, seed, stage, u, sem)``."""
    return [
        {
            plan.x.name: x,
            plan.y.name: y,
            "seed": seed,
            "stage": stage,
            "wall_band_uy_both": u,
            "wall_band_uy_both_sem": sem,
            "pattern": "bulk",
            "n_surface_rolls": 0,
        }
        for x, y, seed, stage, u, sem in data
    ]


def test_a_known_scatter_gives_the_known_se_and_chi2():
    us, sems = [1.0, 2.0, 4.0], [0.1, 0.2, 0.1]
    st = sc.raw_stats(us, sems)
    assert st.mean == pytest.approx(7 / 3)
    assert st.spread_se == pytest.approx(np.std(us, ddof=1) / math.sqrt(3))
    assert st.blocked_se == pytest.approx(math.sqrt(0.01 + 0.04 + 0.01) / 3)
    w = np.array([100.0, 25.0, 100.0])
    mw = float(np.dot(w, us) / w.sum())
    assert (st.chi2, st.dof) == (pytest.approx(float(np.dot(w, (np.array(us) - mw) ** 2))), 2)
    # the spread is far above the blocked SEs: it is the SE (k = its own Birge ratio ≫ 1 does not reach it)
    got = sc.with_excess(st, 1.0, True)
    assert (got.se, got.source) == (pytest.approx(st.spread_se), "spread")
    assert sc.seeds_chi2([3.0], [0.1]) == (None, 0)


def test_a_one_seed_point_gets_its_blocked_se_inflated_by_the_measured_excess():
    # two 3-seed points with χ²/ν = 8/2 and 2/2 → k = 10/4; a 1-seed point's SE = √k × its blocked SE
    stats, k, tot, dof = sc.map_stats(
        {"a": ([-2.0, 0.0, 2.0], [1.0, 1.0, 1.0]), "b": ([-1.0, 0.0, 1.0], [1.0, 1.0, 1.0]), "c": ([5.0], [0.3])}
    )
    assert (tot, dof, k) == (pytest.approx(10.0), 4, pytest.approx(2.5))
    assert (stats["c"].se, stats["c"].source) == (pytest.approx(0.3 * math.sqrt(2.5)), "inflated")
    # the spread SE of "b" (1/√3) is below its inflated blocked SE (√2.5·√3/3): the floor holds
    assert (stats["b"].se, stats["b"].source) == (pytest.approx(math.sqrt(2.5 * 3) / 3), "inflated")
    assert (stats["a"].se, stats["a"].source) == (pytest.approx(2 / math.sqrt(3)), "spread")
    # seeds that scatter less than their SEs do not shrink anything: k ≥ 1; no multi-seed point: k = 1, blocked
    assert sc.map_stats({"a": ([0.0, 0.1], [1.0, 1.0])})[1] == 1.0
    only = sc.map_stats({"c": ([5.0], [0.3])})
    assert only[1:] == (1.0, 0.0, 0) and (only[0]["c"].se, only[0]["c"].source) == (pytest.approx(0.3), "blocked")


@pytest.mark.parametrize("n", [12, 56, 168, 1000])
def test_the_bonferroni_z_expects_half_a_false_decision_over_n_points(n):
    z = sc.decided_z(n)
    # two-sided P(|u| ≥ z SE) = erfc(z/√2); N of them: E = 0.5
    assert n * math.erfc(z / math.sqrt(2)) == pytest.approx(sc.EXPECTED_FALSE, rel=1e-9)
    assert sc.expected_false_decisions(n, z) == pytest.approx(0.5, rel=1e-9)
    assert sc.decided_z(2 * n) > z > 2.0
    # sampled: N null points at z decide E on average
    rng = np.random.default_rng(n)
    draws = np.abs(rng.standard_normal((4000, n))) >= z
    assert draws.sum(axis=1).mean() == pytest.approx(0.5, abs=0.05)


def test_small_maps_keep_at_least_the_old_two_se():
    assert sc.decided_z(4) == 2.0 and sc.expected_false_decisions(4, 2.0) < sc.EXPECTED_FALSE
    plan = map_plan(TINY, "amplitude=0.5,1,1.5,2,3,4,6", "gamma_n=1e2,3e2,1e3,3e3,1e4,3e4,1e5,3e5")
    assert plan.n_tests == 56 and plan.z == pytest.approx(sc.decided_z(56)) and 2.6 < plan.z < 2.63


def _big_plan():
    return map_plan(TINY, "amplitude=1,1.5,2,3,4,6,8,12,16,24", "gamma_n=1e2,1e3,1e4,1e5,1e6", seeds=3)


def test_map_rows_carry_the_point_columns_and_the_committed_columns_keep_their_places():
    plan = _big_plan()
    z = plan.z  # N = 50
    y = 1e3
    data = [
        (1, y, 1, GRID, -2.0, 0.5),
        (1, y, 2, "seeds", 0.0, 0.5),
        (1, y, 3, "seeds", 2.0, 0.5),
        (2, y, 1, GRID, 0.23, 0.1),
    ]
    rows = with_point_stats(plan, _rows(plan, data))
    k = (8.0 / 0.25) / 2  # χ² = 8/0.25 on 2 dof → k = 16
    assert [r["point_n_seeds"] for r in rows] == [3, 3, 3, 1]
    assert rows[0]["seeds_chi2"] == pytest.approx(32.0) and rows[0]["seeds_dof"] == 2
    assert rows[3]["seeds_chi2"] is None and rows[3]["seeds_dof"] is None
    assert all(r["excess"] == pytest.approx(k) and r["z"] == pytest.approx(z) for r in rows)
    assert rows[0]["seeds_se"] == pytest.approx(max(2 / math.sqrt(3), 4 * math.sqrt(0.75) / 3))
    # 0.23 ± 0.1 is 2.3 blocked SE (old rule: decided); inflated ×4 it is 0.58 SE: undecided
    assert rows[3]["seeds_se"] == pytest.approx(0.4) and rows[3]["decided"] is False
    assert rows[0]["decided"] is False  # mean 0
    committed = next(csv.reader((DOCS / "f10" / "map.csv").open()))
    assert columns(plan)[: len(committed)] == committed
    assert point_stats(plan, rows)[1:] == (pytest.approx(k), pytest.approx(32.0), 2)


def test_map_md_states_the_rule_and_its_expected_false_decisions():
    plan = _big_plan()
    rows = _rows(plan, [(1, 1e3, 1, GRID, -2.0, 0.5), (1, 1e3, 2, "seeds", 0.0, 0.5), (2, 1e3, 1, GRID, 3.0, 0.1)])
    text = "\n".join(error_model_lines(plan, rows))
    assert f"z = {sc.decided_z(50):.3f}" in text and "N = 50 grid points" in text
    assert "false decisions is 0.5;" in text
    assert f"{sc.expected_false_decisions(2, sc.decided_z(50)):.2g}" in text
    assert "excess k = 8" in text and "1 of 2 positions are decided" in text
    small = map_plan(TINY, "amplitude=1,2", "gamma_n=1e3,1e4")  # N = 4: z = 2, α = 0.0455, E = 0.18
    text = "\n".join(error_model_lines(small, rows))
    assert "z never below 2: α = 0.0455" in text and "false decisions is 0.18;" in text


def test_boundary_decided_z_needs_z_se_with_the_inflated_errors():
    plan = _big_plan()
    y = 1e4
    # a line of 1-seed points: −0.5, −0.23, +0.23, +0.5, all ± 0.1; elsewhere a 3-seed point with k = 4
    data = [
        (1, y, 1, GRID, -0.5, 0.1),
        (1.5, y, 1, GRID, -0.23, 0.1),
        (2, y, 1, GRID, 0.23, 0.1),
        (3, y, 1, GRID, 0.5, 0.1),
        (24, 1e2, 1, GRID, -0.2, 0.1),
        (24, 1e2, 2, "seeds", 0.0, 0.1),
        (24, 1e2, 3, "seeds", 0.2, 0.1),
    ]
    rec = [
        b
        for b in bnd.boundaries(plan, _rows(plan, data))
        if b["kind"] == "wall_flow" and b["along"] == "x" and b["fixed_value"] == y
    ]
    assert len(rec) == 1
    b = rec[0]
    # old rule: the ends are 2.3 SE, decided; new: SE ×√4 = 0.2, |−0.5| = 2.5 SE < z = 2.58 → nothing decided
    assert b["ends_decided"] is True and b["decided"] is True
    assert b["excess"] == pytest.approx(4.0) and b["ends_decided_z"] is False and b["decided_z"] is False
    # the crossing's SE from the inflated SEs, in ln A: σ_t |ln 2 − ln 1.5|
    st = math.sqrt(0.23**2 * 0.2**2 + 0.23**2 * 0.2**2) / 0.46**2
    assert b["value_se"] == pytest.approx(st * math.log(2 / 1.5))
    assert math.log(b["value_1se_hi"] / b["value_1se_lo"]) == pytest.approx(2 * b["value_se"])
    # one more decided point of each sign at ±0.6 (3 SE): decided, enclosed by 0.75 … 4
    data += [(0.75, y, 1, GRID, -0.6, 0.1), (4, y, 1, GRID, 0.6, 0.1)]
    plan2 = map_plan(TINY, "amplitude=0.75,1,1.5,2,3,4,6,8,12,24", "gamma_n=1e2,1e3,1e4,1e5,1e6", seeds=3)
    b2 = next(
        b
        for b in bnd.boundaries(plan2, _rows(plan2, data))
        if b["kind"] == "wall_flow" and b["along"] == "x" and b["fixed_value"] == y
    )
    assert b2["decided_z"] is True and (b2["outer_lo_z"], b2["outer_hi_z"]) == (0.75, 4)


def test_the_refinement_bisects_only_what_the_z_rule_encloses():
    row = [(1.0, -0.23, 0.1), (2.0, 0.23, 0.1)]
    assert bisect_round(row, log=True) == [pytest.approx(math.sqrt(2))]  # old 2 SE
    assert bisect_round(row, log=True, z=2.58) == []
    plan = _big_plan()
    where = [(1, None, GRID), (1, 2, "seeds"), (1, 3, "seeds"), (2, None, GRID)]
    pts = [MapPoint(i, f"p{i:04d}", x, 1e3, s, st, {}) for i, (x, s, st) in enumerate(where)]
    rows = _rows(
        plan,
        [
            (1, 1e3, 1, GRID, -2.0, 0.5),
            (1, 1e3, 2, "seeds", 0.0, 0.5),
            (1, 1e3, 3, "seeds", 2.0, 0.5),
            (2, 1e3, 1, GRID, 0.23, 0.1),
        ],
    )
    # k = 16 from the 3-seed point: every run's planning SE is ×4
    assert _planning_sems(plan, pts, rows) == {
        "p0000": pytest.approx(2.0),
        "p0001": pytest.approx(2.0),
        "p0002": pytest.approx(2.0),
        "p0003": pytest.approx(0.4),
    }


def test_the_map_figure_hatches_by_the_error_models_rule():
    from shakerdeck.regime.figure import grid_field

    plan = _big_plan()
    rows = with_point_stats(
        plan,
        _rows(
            plan,
            [
                (1, 1e3, 1, GRID, -2.0, 0.5),
                (1, 1e3, 2, "seeds", 0.0, 0.5),
                (1, 1e3, 3, "seeds", 2.0, 0.5),
                (2, 1e3, 1, GRID, 0.23, 0.1),
            ],
        ),
    )
    u, sem, undecided = grid_field(plan, rows)
    # (2, 1e3): 2.3 blocked SE, but ×√16 inflated: undecided, its SE the model's 0.4
    assert sem[1, 2] == pytest.approx(0.4) and undecided[1, 2]  # γ_n = 1e3 the second row, A = 2 the third x
    assert sem[1, 0] == pytest.approx(rows[0]["seeds_se"]) and u[1, 0] == pytest.approx(0.0)
    old = [{k: v for k, v in r.items() if k not in ("decided", "seeds_se")} for r in rows]
    assert not grid_field(plan, old)[2][1, 2]  # the old rule: 2.3 SE is decided
