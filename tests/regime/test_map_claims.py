"""The three map claims of ``reproduce`` on synthetic regime maps whose answers are known, and ``reproduce --map``
checking its folders before anything is written."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from shakerdeck.errors import UserError
from shakerdeck.regime.reading import MapReading, read_map_folder
from shakerdeck.reproduction import claims
from shakerdeck.reproduction.readings import Reproduction
from shakerdeck.reproduction.verdicts import AGREES, DISAGREES, INCONCLUSIVE

G, L = 981.0, 100.0
AMPLITUDES, GAMMAS = (1.0, 2.0, 4.0), (1e2, 1e3, 1e4, 1e5)


def _axis(key: str, name: str, values, role: str) -> dict:
    return {"key": key, "name": name, "values": list(values), "log": True, "role": role}


def amplitude_map(u, *, f: float = 10.0, sem: float = 0.5, pattern=lambda a, g: "bulk", name: str = "m") -> MapReading:
    """A map over A × γ_n at frequency ``f`` whose wall-band u_y is ``u(A, γ_n)`` (± ``sem``)."""
    w = 2 * math.pi * f
    rows = []
    for g in GAMMAS:
        for a in AMPLITUDES:
            uy = u(a, g)
            pat = pattern(a, g)
            rows.append(
                {
                    "amplitude": a,
                    "gamma_n": g,
                    "seed": 1.0,
                    "stage": "grid",
                    "Gamma": a * w * w / G,
                    "v_drive_cm_s": a * w,
                    "wall_band_uy_both": uy,
                    "wall_band_uy_both_sem": sem,
                    "undecided": abs(uy) < 2 * sem,
                    "pattern": pat,
                    "n_surface_rolls": 2.0 if pat in ("surface", "coexisting") else 0.0,
                }
            )
    identity = {
        "x": _axis("drive.amplitude", "amplitude", AMPLITUDES, "drive"),
        "y": _axis("material.gamma_n", "gamma_n", GAMMAS, "damping"),
        "complete": True,
    }
    return MapReading(Path(f"/synthetic/{name}"), identity, rows, [])


def study(maps) -> Reproduction:
    return Reproduction(Path("/synthetic"), {"mode": "quick", "seeds": 1}, {}, {}, {}, None, maps=list(maps))


def _judge(name: str, maps):
    return next(c for c in claims.CLAIMS if c.name == name).judge(study(maps))


# ------------------------------------------------------------------ 1: lower accelerations, same pattern


def test_lower_acceleration_claim():
    agree = _judge("lower_acceleration", [amplitude_map(lambda a, g: 3.0 * a)])  # stronger with A, one sense
    assert agree.verdict == AGREES and "|u_y| 3 … 12 cm/s" in agree.value
    flip = _judge("lower_acceleration", [amplitude_map(lambda a, g: 3.0 * (a - 1.5))])  # down at A = 1, up at 2 and 4
    assert flip.verdict == DISAGREES and "reverses" in flip.value
    assert _judge("lower_acceleration", [amplitude_map(lambda a, g: 0.3 * (a - 1.5))]).verdict == INCONCLUSIVE
    classes = amplitude_map(lambda a, g: 3.0 * a, pattern=lambda a, g: "bulk" if a < 3 else "coexisting")
    assert _judge("lower_acceleration", [classes]).verdict == INCONCLUSIVE
    assert _judge("lower_acceleration", []).verdict == INCONCLUSIVE
    running = amplitude_map(lambda a, g: 3.0 * (a - 1.5))
    running.identity["complete"] = False  # a map whose later stages are still queued is not judged
    assert _judge("lower_acceleration", [running]).verdict == INCONCLUSIVE


# ------------------------------------------------------------- 2: the Fig. 3 transitions and the amplitude


def test_amplitude_dependence_claim():
    # docs/REGISTERED.md rule 2: one transition interval per line of fixed A, separated by a factor ≥ 2 or not
    same = amplitude_map(lambda a, g: 2.0 if g < 3e4 else -2.0)  # every A: the sign changes between 1e4 and 1e5
    v = _judge("amplitude_dependence", [same])
    assert v.verdict == AGREES and "1: 1e+04 … 1e+05" in v.value and "factor 1" in v.value
    moving = amplitude_map(lambda a, g: 2.0 if g < 10 ** (2.5 + a / 2) else -2.0)  # A = 1: 1e2 … 1e3; A = 4: 1e4 …
    assert _judge("amplitude_dependence", [moving]).verdict == DISAGREES
    # A = 4 never changes; the others between 1e4 and 1e5: its interval [1e5, ∞) touches theirs → undecidable
    gone = amplitude_map(lambda a, g: 2.0 if (g < 3e4 or a > 3) else -2.0)
    out = _judge("amplitude_dependence", [gone])
    assert out.verdict == INCONCLUSIVE and "4: above 1e+05" in out.value
    # the others change between 1e2 and 1e3: [1e5, ∞) lies a factor 100 above → disagrees (the amendment)
    far = amplitude_map(lambda a, g: 2.0 if (g < 3e2 or a > 3) else -2.0)
    assert _judge("amplitude_dependence", [far]).verdict == DISAGREES
    # surface rolls from 1e2 … 1e3 (A < 3) and 1e3 … 1e4 (A = 4): neighbouring brackets may hold one γ_n → not
    # decided; from 1e4 … 1e5 at A = 4 a factor 10 above → disagrees
    near = amplitude_map(
        lambda a, g: 2.0 if g < 3e4 else -2.0,
        pattern=lambda a, g: "coexisting" if g < (3e2 if a < 3 else 2e3) else "bulk",
    )
    assert _judge("amplitude_dependence", [near]).verdict == INCONCLUSIVE
    apart = amplitude_map(
        lambda a, g: 2.0 if g < 3e4 else -2.0,
        pattern=lambda a, g: "coexisting" if g < (3e2 if a < 3 else 3e4) else "bulk",
    )
    assert _judge("amplitude_dependence", [apart]).verdict == DISAGREES
    assert _judge("amplitude_dependence", [amplitude_map(lambda a, g: 0.1)]).verdict == INCONCLUSIVE  # undecided
    assert _judge("amplitude_dependence", []).verdict == INCONCLUSIVE


# ------------------------------------------------------------------- 3: Aω/√(gL) or Γ as the indicator


def boundary_map(f: float, boundary, *, name: str, decided: bool = True, two_se: float | None = None) -> MapReading:
    """A map at frequency ``f`` whose wall-flow crossing along A at each γ_n is ``boundary(γ_n, f)`` (cm);
    ``two_se``: its ± 2 SE interval as a factor (A / two_se … A · two_se)."""
    w = 2 * math.pi * f
    m = amplitude_map(lambda a, g: 1.0, f=f, name=name)
    for g in GAMMAS:
        a = boundary(g, f)
        rec = {
            "kind": "wall_flow",
            "along": "x",
            "fixed_key": "material.gamma_n",
            "fixed_value": g,
            "decided": decided,
            "value": a,
            "amplitude_cm": a,
            "frequency_Hz": f,
            "Gamma": a * w * w / G,
            "drive_velocity": a * w / math.sqrt(G * L),
            "amplitude_over_d": a / 2.0,
            "gamma_n": g,
        }
        if two_se is not None:  # Γ, Aω/√(gL), A/d̄ ∝ A at fixed f: the same factor
            for q in ("Gamma", "drive_velocity", "amplitude_over_d"):
                rec[f"{q}_2se_lo"], rec[f"{q}_2se_hi"] = rec[q] / two_se, rec[q] * two_se
        m.bounds.append(rec)
    return m


def test_velocity_indicator_claim():
    def at_velocity(g, f):  # Aω/√(gL) = 0.5 (1 + log10(γ_n)/10) at every f
        return 0.5 * (1 + math.log10(g) / 10) * math.sqrt(G * L) / (2 * math.pi * f)

    def at_gamma(g, f):  # Γ = 8 at every f
        return 8.0 * G / (2 * math.pi * f) ** 2

    v = _judge("velocity_indicator", [boundary_map(f, at_velocity, name=f"f{f:g}") for f in (5.0, 10.0, 20.0)])
    assert v.verdict == AGREES and "Aω/√(gL) 0.000" in v.value and "f = 5, 10, 20 Hz" in v.value
    v = _judge("velocity_indicator", [boundary_map(f, at_gamma, name=f"f{f:g}") for f in (5.0, 10.0, 20.0)])
    assert v.verdict == DISAGREES and "Γ 0.000" in v.value
    one_f = [boundary_map(10.0, at_velocity, name="a"), boundary_map(10.0, at_gamma, name="b")]
    assert _judge("velocity_indicator", one_f).verdict == INCONCLUSIVE  # Γ ∝ Aω/√(gL) at one frequency
    floors = [boundary_map(f, at_velocity, name=f"f{f:g}") for f in (5.0, 20.0)]
    floors[1].identity.update(at={"walls.bottom": "smooth"}, at_roles={"walls.bottom": "other"})
    assert _judge("velocity_indicator", floors).verdict == INCONCLUSIVE  # another floor: never one group
    undecided = [boundary_map(f, at_velocity, name=f"f{f:g}", decided=False) for f in (5.0, 20.0)]
    assert _judge("velocity_indicator", undecided).verdict == INCONCLUSIVE
    # 5 and 20 Hz at the same Aω/√(gL): Γ spreads by ½ ln 4 = 0.69; crossings located to ± 2 SE within a factor
    # 1.5 (half log-width 0.41) decide it, within a factor 2.2 (0.79) not
    located = [boundary_map(f, at_velocity, name=f"f{f:g}", two_se=1.5) for f in (5.0, 20.0)]
    assert _judge("velocity_indicator", located).verdict == AGREES
    vague = [boundary_map(f, at_velocity, name=f"f{f:g}", two_se=2.2) for f in (5.0, 20.0)]
    v = _judge("velocity_indicator", vague)
    assert v.verdict == INCONCLUSIVE and "within the points' own uncertainty" in v.value
    # A itself sets it: Aω/√(gL) spreads half as much as Γ, but A/d̄ not at all → inconclusive
    v = _judge("velocity_indicator", [boundary_map(f, lambda g, f: 2.0, name=f"f{f:g}") for f in (5.0, 20.0)])
    assert v.verdict == INCONCLUSIVE and "A/d̄ collapses them much better" in v.value
    assert _judge("velocity_indicator", []).verdict == INCONCLUSIVE


def test_reproduce_map_refuses_a_folder_that_is_not_a_map_before_writing(tmp_path):
    from shakerdeck.reproduction.modes import MODES
    from shakerdeck.reproduction.orchestrate import reproduce

    (tmp_path / "notmap").mkdir()
    with pytest.raises(UserError, match="not a map folder"):
        reproduce(tmp_path / "repro", MODES["quick"], maps=[tmp_path / "notmap"], report_only=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notmap"]
    with pytest.raises(UserError, match="not a map folder"):
        read_map_folder(tmp_path / "missing")


def _write_map_folder(root: Path, m: MapReading) -> None:
    """Write a synthetic map's ``map.json``, ``map.csv`` and ``boundary.csv`` as ``shakerdeck map`` does."""
    import csv
    import json

    from shakerdeck.regime.boundary import csv_text

    root.mkdir(parents=True)
    (root / "map.json").write_text(json.dumps({**m.identity, "points": []}))
    with open(root / "map.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(m.rows[0]))
        w.writeheader()
        w.writerows(m.rows)
    (root / "boundary.csv").write_text(csv_text(m.bounds))


def test_collapse_of_several_map_folders(tmp_path):
    from shakerdeck.regime.runner import collapse, collapse_spreads

    def at_velocity(g, f):
        return 0.5 * math.sqrt(G * L) / (2 * math.pi * f)  # Aω/√(gL) = 0.5 at every γ_n and f

    dirs = []
    for f in (5.0, 10.0, 20.0):
        m = boundary_map(f, at_velocity, name=f"f{f:g}")
        _write_map_folder(tmp_path / f"f{f:g}", m)
        dirs.append(tmp_path / f"f{f:g}")
    paths = collapse(dirs, tmp_path / "collapse")
    rows = paths["csv"].read_text().splitlines()
    assert len(rows) == 1 + 3 * len(GAMMAS) and rows[1].startswith("f5,gamma_n,100.0,")
    spreads = collapse_spreads(dirs)
    assert spreads["drive_velocity"] == pytest.approx(0.0, abs=1e-12)
    # Γ ∝ f at fixed Aω/√(gL): ln Γ spreads as ln f over 5, 10, 20 Hz (RMS of −ln 2, 0, ln 2)
    assert spreads["Gamma"] == pytest.approx(math.log(2) * math.sqrt(2 / 3))
    assert spreads["amplitude_over_d"] == pytest.approx(math.log(2) * math.sqrt(2 / 3))
    assert paths["png"].stat().st_size > 10_000
