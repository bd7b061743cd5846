"""The symmetric wall-flow classes (issue 29): ``wall_class`` from the fluxes through cuts at ¼, ½, ¾ of the bed
depth, and the field's ``wall_flow``, on synthetic layered, up, down and noise data; neither checks a sense first.
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from helpers.analyze_synth import write_synthetic

from shakerdeck.analysis.observable import CUT_SIG, difference_sem, flow_class
from shakerdeck.analysis.patterns import wall_flow
from shakerdeck.analysis.pipeline import analyze_dumps


@pytest.mark.parametrize(
    ("flux", "cls", "layering"),
    [
        ([-3.0, -2.5, -1.0], "down", None),
        ([2.0, 3.0, 1.5], "up", None),
        ([-3.0, 0.1, 3.0], "layered", "down below, up above"),
        ([3.0, 0.1, -3.0], "layered", "up below, down above"),
        ([3.0, -3.0, -3.0], "layered", "up below, down above"),
        ([0.5, -0.5, 0.2], "none", None),
    ],
)
def test_flow_class_on_cut_fluxes(flux, cls, layering):
    out = flow_class(flux, [0.5, 0.5, 0.5])
    assert (out["class"], out["layering"]) == (cls, layering)
    # mirrored data give the mirrored class: no sense is preferred
    mirrored = flow_class([-f for f in flux], [0.5, 0.5, 0.5])
    swap = {"up": "down", "down": "up"}
    assert mirrored["class"] == swap.get(cls, cls)
    assert mirrored["signs"] == [-s for s in out["signs"]]


def test_flow_class_significance_rule_and_its_false_positive_rate():
    assert flow_class([2.01, 0.0, 0.0], [1.0, 1.0, 1.0])["class"] == "up"
    assert flow_class([1.99, 0.0, 0.0], [1.0, 1.0, 1.0])["class"] == "none"
    assert flow_class([float("nan"), -5.0, 0.0], [1.0, 1.0, float("nan")])["class"] == "down"
    # pure noise at three independent cuts: 'none' with probability P(|z| < 2)^3
    rng = np.random.default_rng(29)
    trials = 4000
    none = sum(flow_class(list(rng.normal(0, 1, 3)), [1.0] * 3)["class"] == "none" for _ in range(trials))
    from math import erf, sqrt

    p = erf(CUT_SIG / sqrt(2)) ** 3
    assert abs(none / trials - p) < 5 * sqrt(p * (1 - p) / trials)


def _field(profile: np.ndarray, sem: float = 0.5, count: float = 400.0, ny: int = 30, nx: int = 20):
    """A cycle-averaged field with the wall bands' u_y(y) = ``profile`` (rows) and a bed up to the top row."""
    uy = np.zeros((ny, nx))
    uy[:, :3] = profile[:, None]
    uy[:, -3:] = profile[:, None]
    return xr.Dataset(
        {
            "uy": (("y", "x"), uy),
            "uy_sem": (("y", "x"), np.full((ny, nx), sem)),
            "count": (("y", "x"), np.full((ny, nx), count)),
        },
        coords={"y": np.arange(ny) * 2.0 + 1.0, "x": np.arange(nx) * 2.0 + 1.0},
    )


@pytest.mark.parametrize(
    ("kind", "expected"),
    [("up", "up"), ("down", "down"), ("layered", "layered"), ("reverse", "layered"), ("noise", "none")],
)
def test_wall_flow_is_symmetric(kind, expected):
    y = np.arange(30) * 2.0 + 1.0
    rng = np.random.default_rng(1)
    profile = {
        "up": np.full(30, 4.0),
        "down": np.full(30, -4.0),
        "layered": np.where(y < 30, -4.0, 4.0),
        "reverse": np.where(y < 30, 4.0, -4.0),
        "noise": rng.normal(0.0, 0.5 / np.sqrt(3), 30),
    }[kind]
    assert wall_flow(_field(profile), surface=60.0) == {"left": expected, "right": expected}


def test_an_upper_downward_run_no_longer_wins_over_a_stronger_lower_upward_flow():
    """The γ_n = 1e5 case of FINDINGS: the lower rows rise, the upper ones sink — layered, not down."""
    y = np.arange(30) * 2.0 + 1.0
    profile = np.where(y < 40, 6.0, -3.0)
    assert wall_flow(_field(profile), surface=60.0) == {"left": "layered", "right": "layered"}


@pytest.fixture(scope="module")
def flows(tmp_path_factory):
    out = {}
    for kind in ("two", "surface"):
        d = tmp_path_factory.mktemp(kind)
        drive = write_synthetic(d / "dump.txt", kind, cycles=60, n_grains=900, seed=7)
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
        out[kind] = res["result"]
    return out


@pytest.mark.parametrize(("kind", "expected"), [("two", "down"), ("surface", "up")])
def test_cut_flux_classes_of_prescribed_rolls(flows, kind, expected):
    """Two rolls down at both walls / rising at both walls (ψ = ∓S sin 2πx/L sin πy/H): every cut agrees."""
    p = flows[kind]
    assert p["wall_class"] == {"left": expected, "right": expected, "both": expected}
    cuts = p["wall_flow_observable"]["cuts"]
    sign = 1 if expected == "up" else -1
    for side in ("left", "right"):
        assert all(sign * f > CUT_SIG * e for f, e in zip(cuts[side]["flux"], cuts[side]["sem"], strict=True))
    assert p["wall_flow"] == {"left": expected, "right": expected}
    # two frames per cycle: the headline is the field's band mean, its blocked SE included, and flagged
    for side in ("left", "right", "both"):
        head, field = p["wall_band_uy"][side], p["wall_band_uy_midpoint"][side]
        assert head["mean"] == pytest.approx(field["mean"], rel=1e-12)
        assert head["sem"] == pytest.approx(field["sem"], rel=1e-9) and head["block_cycles"] == field["block_cycles"]
    assert p["wall_flow_observable"]["n_phases"] == 2 and not p["wall_flow_observable"]["phase_uniform"]


def test_difference_sem_of_a_constant_offset_is_zero_and_of_independent_series_adds_up():
    rng = np.random.default_rng(3)
    n = np.full(64, 50.0)
    s1 = n * rng.normal(1.0, 0.2, 64)
    assert difference_sem(n, s1, n, s1 + 0.5 * n)[0] == pytest.approx(0.0, abs=1e-12)
    s2 = n * rng.normal(1.0, 0.2, 64)
    se, _ = difference_sem(n, s1, n, s2)
    from shakerdeck.analysis.wallband import ratio_sem

    se1, se2 = ratio_sem(n, s1)[0], ratio_sem(n, s2)[0]
    assert se >= np.sqrt(se1**2 + se2**2) * 0.8  # independent series: the variances add (blocking takes the max)
    assert np.isnan(difference_sem(n[:4], s1[:4], n[:4], s2[:4])[0])  # too few blocks
