"""The claim rules of ``shakerdeck reproduce`` on synthetic fields and studies whose answers are known.

The fields are shaped like ``fields.nc``: a box of width 100 cm in 2 cm cells, a bed of uniform packing up to the
surface with ``COUNT`` samples per cell and standard error ``SEM`` (cm/s); velocities are functions of the cell
centres. Sections: x = 0.3 L falls in the column centred at 31 cm, x = 0.1 L in the one at 11 cm.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from shakerdeck.reproduction import claims
from shakerdeck.reproduction.readings import Reproduction, RunReading, frame_from
from shakerdeck.reproduction.transitions import first_change, transition_verdict
from shakerdeck.reproduction.verdicts import AGREES, DISAGREES, INCONCLUSIVE

WIDTH, CELL, HEIGHT = 100.0, 2.0, 120.0
COUNT, SEM = 50, 0.5

Field = Callable[[np.ndarray, np.ndarray], np.ndarray]


def zero(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.zeros_like(x)


def field(ux: Field = zero, uy: Field = zero, surface: float = 60.0):
    """An ``xarray.Dataset`` shaped like ``fields.nc``: velocities cm/s, empty cells above ``surface``."""
    import xarray as xr

    x = np.arange(CELL / 2, WIDTH, CELL)
    y = np.arange(CELL / 2, HEIGHT, CELL)
    X, Y = np.meshgrid(x, y)
    bed = surface > Y
    count = np.where(bed, COUNT, 0)
    nan = np.where(bed, 1.0, np.nan)
    data = {
        "ux": ux(X, Y) * nan,
        "uy": uy(X, Y) * nan,
        "ux_sem": SEM * nan,
        "uy_sem": SEM * nan,
        "count": count,
        "packing": np.where(bed, 0.8, 0.0),
    }
    return xr.Dataset(
        {k: (("y", "x"), v) for k, v in data.items()},
        coords={"x": x, "y": y},
        attrs={"cell_cm": CELL, "width_cm": WIDTH, "x_origin_cm": 0.0, "period_s": 0.1, "cycles_averaged": 200.0},
    )


def pattern(
    n_bulk: int = 0,
    n_surface: int = 0,
    left: str = "none",
    right: str = "none",
    surface: float = 60.0,
    rolls: list | None = None,
    **extra,
) -> dict:
    """A ``pattern.json`` dict with the keys the claims read."""
    kind = "coexisting" if n_bulk and n_surface else "bulk" if n_bulk else "surface" if n_surface else "none"
    return {
        "pattern": kind,
        "n_bulk_rolls": n_bulk,
        "n_surface_rolls": n_surface,
        "wall_flow": {"left": left, "right": right},
        "surface_height": surface,
        "rolls": rolls or [],
        **extra,
    }


def frame(gamma_n: float, pat: dict, ds=None, *, sweep: str = "fig3", seed: int = 1, tag: str = "") -> RunReading:
    """A :class:`RunReading` of a synthetic field ``ds`` (default: no flow) and pattern ``pat``."""
    ds = ds if ds is not None else field(surface=pat.get("surface_height") or 60.0)
    rundir = Path(f"/synthetic/{sweep}/{gamma_n:g}-{seed}{tag}")
    return frame_from(ds, pat, sweep=sweep, point=f"{gamma_n:g}", gamma_n=gamma_n, seed=seed, rundir=rundir)


def study(
    frames: dict[str, list[RunReading]],
    transitions: dict | None = None,
    restitution: dict | None = None,
    outdir: Path = Path("/synthetic"),
) -> Reproduction:
    """A :class:`Reproduction` of the given frames and files' contents."""
    full = {"fig2": [], "fig3": [], "seeds": [], **frames}
    return Reproduction(
        outdir, {"mode": "quick", "seeds": 1}, full, {k: [] for k in full}, transitions or {}, restitution
    )


# --------------------------------------------------------------------------------------------- the sections


def _steps(levels: list[tuple[float, float]]) -> Field:
    """u(y) piecewise constant: ``(y_top, value)`` pairs from the floor up (the last one holds above)."""

    def u(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        out = np.full_like(y, levels[-1][1])
        for top, value in reversed(levels):
            out = np.where(y < top, value, out)
        return out

    return u


def test_surface_shades_white_over_black_only_for_surface_rolls() -> None:
    surface_rolls = field(ux=_steps([(48, 2.0), (54, -5.0), (60, 5.0)]))
    bulk_rolls = field(ux=_steps([(30, 5.0), (60, -5.0)]))
    weak = field(ux=_steps([(48, 0.0), (54, -0.1), (60, 0.1)]))
    s = frame(1e3, pattern(), surface_rolls).shades
    assert s["white_over_black"] and s["surface_band"].mean == 5.0 and s["subsurface_band"].mean == -5.0
    # band error: sqrt(Σ (n·sem)²)/Σn × 2 over 3 rows of one cell each
    assert np.isclose(s["surface_band"].sem, 2 * SEM / np.sqrt(3))
    assert not frame(1e4, pattern(), bulk_rolls).shades["white_over_black"]
    w = frame(1e3, pattern(), weak).shades
    assert w["surface_band"].sign == 0 and not w["white_over_black"]  # 0.1 < 3 × 0.577: not significant


def test_wall_shade_reads_x_10_above_the_bottom_rows() -> None:
    def down_at_x10(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.where((x > 10) & (x < 12), -3.0, 4.0)

    assert frame(1e4, pattern(), field(uy=down_at_x10)).wall["down"]
    assert not frame(1e4, pattern(), field(uy=lambda x, y: 3.0 + 0 * x)).wall["down"]
    # only the three rows next to the floor flow down: they are left out, the rest is still
    bottom_only = field(uy=_steps([(6, -10.0), (60, 0.0)]))
    assert not frame(1e4, pattern(), bottom_only).wall["down"]


def test_bottom_layer_thickness_and_difference() -> None:
    three_rows = frame(1e4, pattern(), field(ux=_steps([(6, -20.0), (60, 5.0)]))).bottom
    assert three_rows["rows"] == 3 and three_rows["thickness_cm"] == 6.0 and three_rows["different"]
    assert three_rows["layer"].mean == -20.0 and three_rows["above"].mean == 5.0
    uniform = frame(1e4, pattern(), field(ux=lambda x, y: -20.0 + 0 * x)).bottom
    assert uniform["rows"] == 30 and not claims.bottom_layer_run(frames_of(uniform))
    assert claims.bottom_layer_run(frames_of(three_rows))


def test_bottom_layer_text_counts_the_rule_and_any_thickness() -> None:
    # 3 rows (the rule's 1–5) and 7 rows (too thick for the rule), both moving differently, at two γ_n
    thin = frame(1e4, pattern(), field(ux=_steps([(6, -20.0), (60, 5.0)])), tag="a")
    thick = frame(2e3, pattern(), field(ux=_steps([(14, -20.0), (60, 5.0)])), tag="b")
    assert thick.bottom["rows"] == 7 and thick.bottom["different"]
    v = next(c for c in claims.CLAIMS if c.name == "bottom_layer").judge(study({"fig3": [thin, thick]}))
    assert "in 1 of 2 runs" in v.value and "any thickness in 2 of 2" in v.value and v.verdict == DISAGREES


def frames_of(bottom: dict) -> RunReading:
    f = frame(1e4, pattern())
    f.bottom = bottom
    return f


# ----------------------------------------------------------------------------------------- per-run rules


@pytest.mark.parametrize(
    ("pat", "expected"),
    [
        (pattern(2, 0, "down", "down"), AGREES),
        (pattern(0, 2, "up", "up"), DISAGREES),  # the rolls measured here: rising at both walls
        (pattern(2, 0, "up", "none"), DISAGREES),
        (pattern(2, 0, "down", "none"), INCONCLUSIVE),
        (pattern(2, 2, "down", "down"), INCONCLUSIVE),
    ],
)
def test_high_damping_run(pat: dict, expected: str) -> None:
    assert claims.high_damping_run(frame(1e4, pat)) == expected


def _roll(kind: str, side: str, y: float) -> dict:
    return {
        "kind": kind,
        "side": side,
        "centre": [25.0 if side == "left" else 75.0, y],
        "sense": "ccw" if (kind == "bulk") == (side == "left") else "cw",
    }


def test_coexisting_and_low_damping_runs() -> None:
    above = pattern(2, 2, rolls=[_roll("bulk", "left", 20), _roll("surface", "left", 50)])
    below = pattern(1, 1, rolls=[_roll("bulk", "left", 50), _roll("surface", "left", 20)])
    apart = pattern(1, 1, rolls=[_roll("bulk", "left", 20), _roll("surface", "right", 50)])
    assert claims.coexisting_run(frame(1e3, above)) == AGREES
    assert claims.coexisting_run(frame(1e3, below)) == DISAGREES
    assert claims.coexisting_run(frame(1e3, apart)) == DISAGREES
    assert claims.low_damping_run(frame(50, pattern(0, 2))) == AGREES
    assert claims.low_damping_run(frame(50, pattern(2, 2))) == DISAGREES
    assert claims.low_damping_run(frame(50, pattern(0, 0))) == INCONCLUSIVE


# ------------------------------------------------------------------------------------------- transitions


def test_first_change_brackets_like_transitions_json() -> None:
    g = [1e4, 3000.0, 1000.0, 300.0]
    t = first_change(g, [False, False, True, True], True)
    assert t == {"status": "found", "gamma_n": np.sqrt(3000.0 * 1000.0), "between": [3000.0, 1000.0]}
    assert first_change(g, [True, True, True, True], True)["status"] == "already_at_highest_gamma_n"
    assert first_change(g, [False] * 4, True)["status"] == "not_found"
    assert first_change([], [], True)["status"] == "no_data"


def test_transition_verdicts() -> None:
    sampled = [1e4, 50.0]
    found = {"status": "found", "gamma_n": 1732.0, "between": [3000.0, 1000.0]}
    assert transition_verdict(found, 2000.0, sampled) == AGREES
    assert transition_verdict({**found, "between": [300.0, 100.0]}, 2000.0, sampled) == DISAGREES
    # a wide bracket reaching into [1000, 4000] agrees
    assert transition_verdict({**found, "between": [1e4, 900.0]}, 2000.0, sampled) == AGREES
    assert transition_verdict({"status": "already_at_highest_gamma_n"}, 2000.0, sampled) == DISAGREES
    assert (
        transition_verdict({"status": "already_at_highest_gamma_n"}, 2000.0, [3000.0, 50.0]) == INCONCLUSIVE
    )  # the sweep does not reach twice the paper's value
    assert transition_verdict({"status": "not_found"}, 200.0, sampled) == DISAGREES
    assert transition_verdict({"status": "not_found"}, 200.0, [1e4, 500.0]) == INCONCLUSIVE
    assert transition_verdict(None, 200.0, sampled) == INCONCLUSIVE


GAMMAS = [1e4, 3000.0, 1000.0, 300.0, 100.0, 50.0]
SURFACE_ROLLS = _steps([(48, 2.0), (54, -5.0), (60, 5.0)])
BULK_ONLY = _steps([(30, 5.0), (60, -5.0)])


def _fig3_study(surface_from: float, json_between: list[float] | None) -> Reproduction:
    frames = [frame(g, pattern(), field(ux=SURFACE_ROLLS if g <= surface_from else BULK_ONLY)) for g in GAMMAS]
    trans = None
    if json_between is not None:
        trans = {
            "surface_rolls_appear": {
                "status": "found",
                "between": json_between,
                "gamma_n": float(np.sqrt(json_between[0] * json_between[1])),
            }
        }
    return study({"fig3": frames}, transitions={"fig3": trans} if trans else {})


def _claim(name: str) -> claims.Claim:
    return next(c for c in claims.CLAIMS if c.name == name)


def test_surface_rolls_claim_agrees_disagrees_inconclusive() -> None:
    judge = _claim("surface_rolls").judge
    agree = judge(_fig3_study(1000.0, [3000.0, 1000.0]))
    assert agree.verdict == AGREES and "between 3000 and 1000" in agree.value
    assert judge(_fig3_study(100.0, [300.0, 100.0])).verdict == DISAGREES
    # the sections put it at 3000–1000, pattern.json at 300–100: the two readings differ
    assert judge(_fig3_study(1000.0, [300.0, 100.0])).verdict == INCONCLUSIVE
    assert judge(_fig3_study(1000.0, None)).verdict == INCONCLUSIVE  # no transitions.json


def test_wall_flow_claim_from_transitions_and_sections() -> None:
    def down(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.where(x < 20, -3.0, 1.0)

    frames = [frame(g, pattern(), field(uy=down if g >= 300 else zero)) for g in GAMMAS]
    trans = {
        "fig3": {
            "downward_wall_flow_vanishes": {
                "status": "found",
                "between": [300.0, 100.0],
                "gamma_n": float(np.sqrt(3e4)),
            }
        }
    }
    assert _claim("wall_flow").judge(study({"fig3": frames}, trans)).verdict == AGREES
    rising = [frame(g, pattern(), field(uy=lambda x, y: 2.0 + 0 * x)) for g in GAMMAS]
    trans = {"fig3": {"downward_wall_flow_vanishes": {"status": "already_at_highest_gamma_n"}}}
    v = _claim("wall_flow").judge(study({"fig3": rising}, trans))
    assert v.verdict == DISAGREES and "already at the highest" in v.value


def test_seeds_that_differ_make_a_transition_inconclusive() -> None:
    s = _fig3_study(1000.0, [3000.0, 1000.0])
    s.frames["seeds"] = [frame(g, pattern(), sweep="seeds", seed=2) for g in (1e4, 2000.0, 200.0, 50.0)]
    s.transitions["seed-2"] = {
        "surface_rolls_appear": {"status": "found", "between": [1e4, 2000.0], "gamma_n": float(np.sqrt(2e7))}
    }
    assert _claim("surface_rolls").judge(s).verdict == AGREES
    s.transitions["seed-2"]["surface_rolls_appear"] = {"status": "found", "between": [200.0, 50.0], "gamma_n": 100.0}
    assert _claim("surface_rolls").judge(s).verdict == INCONCLUSIVE


# ----------------------------------------------------------------------------------------- whole claims


def _restitution(eta_wall: list[float], reference_shift: float = 0.0) -> dict:
    rows = []
    for g, paper in ((1e4, 0.5), (1e3, 0.05)):
        for r, eta in zip((0.6, 1.0, 1.4), eta_wall, strict=True):
            scale = 1.0 if g == 1e4 else 0.1
            e = {"lammps": eta * scale, "reference": eta * scale * (1 + reference_shift), "theory_pade": eta * scale}
            rows.append({"gamma_n": g, "contact": "grain-wall", "radius": r, "eta": e, "paper_eta": paper})
    return {"rows": rows}


def test_eta_claims() -> None:
    judge = _claim("eta_1e4").judge
    assert judge(study({}, restitution=_restitution([0.57, 0.39, 0.29]))).verdict == AGREES
    assert judge(study({}, restitution=_restitution([0.45, 0.39, 0.29]))).verdict == DISAGREES
    assert judge(study({}, restitution=_restitution([0.57, 0.39, 0.29], 0.05))).verdict == INCONCLUSIVE
    assert judge(study({})).verdict == INCONCLUSIVE
    # γ_n = 1e3 rows are a tenth of those: 0.057 … 0.029 holds 0.05
    assert _claim("eta_1e3").judge(study({}, restitution=_restitution([0.57, 0.39, 0.29]))).verdict == AGREES


def test_high_damping_claim_over_seeds() -> None:
    judge = _claim("high_damping").judge
    good = [frame(1e4, pattern(2, 0, "down", "down"), seed=s, sweep="seeds") for s in (1, 2)]
    bad = frame(1e4, pattern(0, 2, "up", "up"), seed=3, sweep="seeds")
    assert judge(study({"seeds": good})).verdict == AGREES
    assert judge(study({"seeds": [bad]})).verdict == DISAGREES
    assert judge(study({"seeds": [*good, bad]})).verdict == INCONCLUSIVE
    assert judge(study({})).verdict == INCONCLUSIVE


def test_coexistence_low_damping_bottom_and_surface_claims() -> None:
    above = pattern(2, 2, rolls=[_roll("bulk", "left", 20), _roll("surface", "left", 50)])
    coex = [frame(g, above) for g in (1500.0, 800.0, 300.0)] + [frame(1e4, pattern(2, 0))]
    assert _claim("coexistence").judge(study({"fig3": coex})).verdict == AGREES
    mixed = [*coex[:1], frame(800.0, pattern(2, 0))]
    assert _claim("coexistence").judge(study({"fig3": mixed})).verdict == INCONCLUSIVE
    assert _claim("coexistence").judge(study({"fig3": [frame(800.0, pattern(2, 0))]})).verdict == DISAGREES

    low = [frame(1e4, pattern(2, 0)), frame(50.0, pattern(0, 2))]
    assert _claim("low_damping").judge(study({"fig3": low})).verdict == AGREES

    layered = field(ux=_steps([(6, -20.0), (60, 5.0)]))
    runs = [frame(g, pattern(), layered) for g in GAMMAS]
    assert _claim("bottom_layer").judge(study({"fig3": runs})).verdict == AGREES
    runs[0] = frame(1e4, pattern(), field(ux=lambda x, y: -20.0 + 0 * x))
    assert _claim("bottom_layer").judge(study({"fig3": runs})).verdict == INCONCLUSIVE
    assert _claim("bottom_layer").judge(study({"fig3": runs[:1]})).verdict == DISAGREES

    surf = _claim("free_surface").judge
    assert (
        surf(study({"fig3": [frame(1e4, pattern(surface=58.0)), frame(50.0, pattern(surface=63.0))]})).verdict == AGREES
    )
    v = surf(study({"fig3": [frame(1e4, pattern(surface=44.0, surface_heights={"tenth_bulk_packing": 59.0}))]}))
    assert v.verdict == DISAGREES and "tenth bulk packing: 59.0 … 59.0 (≈ 60)" in v.value
    assert (
        surf(study({"fig3": [frame(1e4, pattern(surface=44.0)), frame(50, pattern(surface=60.0))]})).verdict
        == INCONCLUSIVE
    )


def test_every_claim_has_a_rule_and_a_unique_name() -> None:
    names = [c.name for c in claims.CLAIMS]
    assert len(names) == len(set(names)) >= 9
    assert all(c.rule and c.paper for c in claims.CLAIMS)
    empty = claims.judge_all(study({}))
    assert {v.verdict for _, v in empty} == {INCONCLUSIVE}  # no data: never a verdict either way
