"""The claims registered in docs/REGISTERED.md (issue 29) on synthetic map folders written as ``shakerdeck map``
writes them (``map.csv`` with the error model's and the paper's columns, ``boundary.csv`` from
``regime/boundary.py``) and read back by ``reproduce``: the decided rule of the error model in the drive claim,
the α fit of the indicator claim (exact on exact data, σ_α against its closed form), the averaging-invariance
claim and the restitution-boundary claim."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from helpers.batch_helpers import TINY, map_plan

from shakerdeck.analysis.scatter import decided_z
from shakerdeck.regime import boundary as bnd
from shakerdeck.regime.reading import MapReading, read_map_folder
from shakerdeck.regime.table import csv_text, with_point_stats
from shakerdeck.reproduction import claims, mapclaims
from shakerdeck.reproduction.readings import Reproduction
from shakerdeck.reproduction.verdicts import AGREES, DISAGREES, INCONCLUSIVE

AMPS, GAMMAS = (1.0, 2.0, 4.0, 8.0), (1e3, 1e4, 1e5)


def _judge(name: str, maps):
    study = Reproduction(Path("/synthetic"), {"mode": "quick", "seeds": 1}, {}, {}, {}, None, maps=list(maps))
    return next(c for c in claims.CLAIMS if c.name == name).judge(study)


def map_folder(root: Path, cells, *, paper=None, amps=AMPS) -> MapReading:
    """A map over A × γ_n (TINY's spec) whose runs have u_y ``cells[(A, γ_n)]`` = (u, sem) — a list of them for
    several seeds — and the paper's 2-snapshot value ``paper[(A, γ_n)]`` (same shape); written and read back."""
    plan = map_plan(
        TINY, "amplitude=" + ",".join(f"{a:g}" for a in amps), "gamma_n=" + ",".join(f"{g:g}" for g in GAMMAS), seeds=3
    )
    rows = []
    for (a, g), runs in cells.items():
        runs = runs if isinstance(runs, list) else [runs]
        pap = (paper or {}).get((a, g))
        pap = pap if isinstance(pap, list) or pap is None else [pap]
        for k, (u, s) in enumerate(runs):
            row = {
                "amplitude": a,
                "gamma_n": g,
                "seed": 1 + k,
                "stage": "grid" if k == 0 else "seeds",
                "state": "done",
                "wall_band_uy_both": u,
                "wall_band_uy_both_sem": s,
                "undecided": abs(u) < 2 * s,
                "pattern": "bulk",
                "n_surface_rolls": 0,
                "Gamma": 4.0 * a,
                "v_drive_cm_s": 62.8 * a,
                "wall_class_both": "none",
            }
            if pap is not None:
                row["paper_uy_both"], row["paper_uy_both_sem"] = pap[k]
            rows.append(row)
    rows = with_point_stats(plan, rows)
    root.mkdir(parents=True)
    identity = {"x": plan.x.to_json(), "y": plan.y.to_json(), "at": {}, "at_roles": {}, "complete": True}
    (root / "map.json").write_text(json.dumps({**identity, "points": []}))
    (root / "map.csv").write_text(csv_text(plan, rows))
    (root / "boundary.csv").write_text(bnd.csv_text(bnd.boundaries(plan, rows)))
    return read_map_folder(root)


def test_the_drive_claim_uses_the_error_models_decided_points(tmp_path):
    # one seed per point, 2.2 blocked SE: decided by the old rule, a reversal along A (disagrees there)
    amps = (1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0)
    cells = {(a, g): ((-0.22 if a < 3 else 0.22), 0.1) for a in amps for g in GAMMAS}
    m = map_folder(tmp_path / "a", cells, amps=amps)
    # z for the 24 grid points is 2.31 > 2.2: no point is decided, so no line has 2 decided points
    assert m.rows[0]["z"] == pytest.approx(decided_z(24)) and 2.2 < decided_z(24) < 2.4
    assert all(r["undecided"] is False for r in m.rows) and all(r["decided"] is False for r in m.rows)
    assert _judge("lower_acceleration", [m]).verdict == INCONCLUSIVE
    loud = map_folder(
        tmp_path / "b", {(a, g): ((-1.0 if a < 3 else 1.0), 0.1) for a in amps for g in GAMMAS}, amps=amps
    )
    v = _judge("lower_acceleration", [loud])
    assert v.verdict == DISAGREES and "layered at 0 of 24 grid points" in v.value  # the synthetic rows: "none"
    # 3 seeds whose spread is large: the seeds' mean ± its spread SE decides, not the rows' blocked SEs
    noisy = {
        (a, g): [(u, 0.1), (u + 3.0, 0.1), (u - 3.0, 0.1)]
        for a in amps
        for g in GAMMAS
        for u in [(-1.0 if a < 3 else 1.0)]
    }
    assert _judge("lower_acceleration", [map_folder(tmp_path / "c", noisy, amps=amps)]).verdict == INCONCLUSIVE


def test_alpha_fit_is_exact_on_exact_data_with_the_closed_form_error():
    fs = [5.0, 10.0, 20.0]
    pts = [("g", f, 3.0 * f**-1.3, 0.05) for f in fs]
    fit = mapclaims.alpha_fit(pts)
    lf = np.log(fs)
    assert fit["alpha"] == pytest.approx(1.3, abs=1e-12) and fit["chi2"] == pytest.approx(0.0, abs=1e-20)
    assert fit["sigma"] == pytest.approx(0.05 / math.sqrt(np.sum((lf - lf.mean()) ** 2)))
    # two groups with their own intercepts, one α
    two = pts + [("h", f, 7.0 * f**-1.3, 0.05) for f in fs]
    assert mapclaims.alpha_fit(two)["alpha"] == pytest.approx(1.3, abs=1e-12)
    # scatter beyond the SEs inflates σ_α by √(χ²/ν): against ordinary least squares in closed form
    f4 = np.array([*fs, 40.0])
    y = np.log(3.0 * f4**-1.3) + np.array([0.1, -0.1, 0.1, -0.1])
    b = mapclaims.alpha_fit([("g", f, math.exp(v), 0.01) for f, v in zip(f4, y, strict=True)])
    x = -np.log(f4)
    sxx = np.sum((x - x.mean()) ** 2)
    slope = np.sum((x - x.mean()) * (y - y.mean())) / sxx
    chi2 = np.sum((y - y.mean() - slope * (x - x.mean())) ** 2) / 0.01**2
    assert b["alpha"] == pytest.approx(slope) and b["chi2"] == pytest.approx(chi2) and b["dof"] == 2
    assert b["sigma"] == pytest.approx(0.01 / math.sqrt(sxx) * math.sqrt(chi2 / 2))
    assert mapclaims.alpha_fit(pts[:2]) is None  # fewer than 3 points


@pytest.mark.parametrize(
    "alpha, sigma, verdict",
    [
        (1.0, 0.1, AGREES),
        (2.0, 0.1, DISAGREES),
        (1.6, 0.1, DISAGREES),
        (1.3, 0.05, INCONCLUSIVE),
        (1.0, 0.6, INCONCLUSIVE),
        (0.0, 0.1, INCONCLUSIVE),
    ],
)
def test_alpha_verdicts(alpha, sigma, verdict):
    assert mapclaims.alpha_verdict(alpha, sigma) == verdict


def _crossing_map(f: float, alpha: float, se: float) -> MapReading:
    g_, length = 981.0, 100.0
    w = 2 * math.pi * f
    rows = [
        {
            "amplitude": 1.0,
            "gamma_n": 1e4,
            "seed": 1.0,
            "stage": "grid",
            "decided": True,
            "seeds_mean": 1.0,
            "wall_band_uy_both": 1.0,
        }
    ]
    bounds = []
    for g in GAMMAS:
        a = 40.0 * (g / 1e4) ** 0.2 * f**-alpha
        bounds.append(
            {
                "kind": "wall_flow",
                "along": "x",
                "fixed_key": "material.gamma_n",
                "fixed_value": g,
                "decided": True,
                "decided_z": True,
                "value": a,
                "value_se": se,
                "amplitude_cm": a,
                "frequency_Hz": f,
                "Gamma": a * w * w / g_,
                "drive_velocity": a * w / math.sqrt(g_ * length),
                "amplitude_over_d": a / 2.0,
                "gamma_n": g,
                "v_drive_cm_s": a * w,
                "name": "amplitude",
                "fixed_name": "gamma_n",
                "lo": a / 1.2,
                "hi": a * 1.2,
            }
        )
    identity = {
        "x": {"key": "drive.amplitude", "name": "amplitude", "values": [1.0], "log": True, "role": "drive"},
        "y": {"key": "material.gamma_n", "name": "gamma_n", "values": list(GAMMAS), "log": True, "role": "damping"},
        "complete": True,
    }
    return MapReading(Path(f"/synthetic/f{f:g}"), identity, rows, bounds)


def test_the_indicator_claim_fits_alpha_with_the_crossings_errors():
    fs = (5.0, 10.0, 20.0)
    v = _judge("velocity_indicator", [_crossing_map(f, 1.0, 0.03) for f in fs])
    sigma = 0.03 / math.sqrt(3 * np.sum((np.log(fs) - np.log(fs).mean()) ** 2))
    assert v.verdict == AGREES and f"α = 1.000 ± {sigma:.3f}" in v.value and "/6 (P = 1)" in v.value
    assert _judge("velocity_indicator", [_crossing_map(f, 2.0, 0.03) for f in fs]).verdict == DISAGREES
    # α = 1.2 with small errors: excluded from 1, below 1.5 → neither quantity collapses the boundary
    v = _judge("velocity_indicator", [_crossing_map(f, 1.2, 0.03) for f in fs])
    assert v.verdict == INCONCLUSIVE and "α = 1.200" in v.value
    assert _judge("velocity_indicator", [_crossing_map(f, 1.0, 1.0) for f in fs]).verdict == INCONCLUSIVE


def test_the_restitution_claim_tests_a_common_gamma_v_to_the_fifth(tmp_path):
    # iso-restitution: γ_n v^{1/5} constant → v ∝ γ_n^{-5}
    m = _crossing_map(10.0, 1.0, 0.05)
    for b in m.bounds:
        b["v_drive_cm_s"] = 100.0 * (b["gamma_n"] / 1e4) ** -5
    v = _judge("restitution_boundary", [m])
    assert v.verdict == AGREES and "P = 1" in v.value and "slope -5.00" in v.value
    # the measured kind of boundary, A* ∝ γ_n^0.2 at one f: q spans 2 ln 100 · (1 + 0.04) ≫ its SE → disagrees
    v = _judge("restitution_boundary", [_crossing_map(10.0, 1.0, 0.05)])
    assert v.verdict == DISAGREES and "slope +0.20" in v.value and "ε (theory" not in v.value  # no spec file
    # with the map's spec: ε at each crossing from the theory (examples/paper.toml: γ_n = 1e4 at A*ω)
    spec = Path(__file__).resolve().parents[2] / "examples" / "paper.toml"
    m = _crossing_map(10.0, 1.0, 0.05)
    m.identity["spec_path"] = str(spec)
    eps = mapclaims.crossing_epsilons(m)
    from shakerdeck.model.particles import particle_mass
    from shakerdeck.model.restitution import epsilon_pade

    b = m.bounds[1]
    want = float(epsilon_pade(b["gamma_n"] / 1e8, b["v_drive_cm_s"], 0.5, particle_mass(1.0, 2.0, "sphere"), 1e8))
    assert len(eps) == 3 and eps[1] == pytest.approx(want, rel=1e-9) and eps[0] > eps[1] > eps[2]
    assert f"{min(eps):.3f} … {max(eps):.3f}" in _judge("restitution_boundary", [m]).value
    narrow = _crossing_map(10.0, 1.0, 0.05)
    narrow.bounds = [dict(b, gamma_n=g) for b, g in zip(narrow.bounds, (1e4, 2e4, 5e4), strict=True)]
    assert _judge("restitution_boundary", [narrow]).verdict == INCONCLUSIVE  # γ_n spans a factor 5 only


def test_the_averaging_claim(tmp_path):
    line = {1.0: -3.0, 2.0: -1.0, 4.0: 1.0, 8.0: 3.0}
    cells = {(a, g): (u, 0.1) for a, u in line.items() for g in GAMMAS}
    # the paper's value lower by 0.05 everywhere: the crossing moves by 0.017 in ln A, within 2 SE (0.07)
    same = {(a, g): (u - 0.05, 0.1) for a, u in line.items() for g in GAMMAS}
    v = _judge("averaging_invariance", [map_folder(tmp_path / "same", cells, paper=same)])
    assert v.verdict == AGREES and "0 opposite" in v.value
    # opposite decided signs at one position
    flip = dict(same)
    flip[(8.0, 1e4)] = (-3.0, 0.1)
    v = _judge("averaging_invariance", [map_folder(tmp_path / "flip", cells, paper=flip)])
    assert v.verdict == DISAGREES and "(8.0, 10000.0)" in v.value
    # same signs at the decided points, but the crossing between 2 and 4 moves by 0.28 in ln A (2 SE: 0.13)
    moved = {(a, g): ((-1.9, 0.1) if a == 4.0 else (u, 0.1)) for a, u in line.items() for g in GAMMAS}
    moved.update({(4.0, g): (0.1, 0.1) for g in GAMMAS})
    m = map_folder(tmp_path / "moved", cells, paper=moved)
    b = next(b for b in m.bounds if b["kind"] == "wall_flow" and b["along"] == "x")
    assert b["decided_z"] is True and b["value"] == pytest.approx(2 * math.sqrt(2))
    v = _judge("averaging_invariance", [m])
    assert v.verdict == DISAGREES and "moved beyond 2 SE" in v.value
    # no paper column (a table from before it): inconclusive
    assert _judge("averaging_invariance", [map_folder(tmp_path / "none", cells)]).verdict == INCONCLUSIVE
