"""The faster container and time step change nothing that the analysis sees (reduced system).

The first round's configuration (attached particles up to the lid at 25 bed heights, dt = t_c/50) and today's
(rough particle walls up to 3.5 bed heights, flat walls of the same contact law above them and as the lid,
dt = t_c/25) are run from the same seed at low damping, where grains are thrown far above the rough walls, so
the flat walls are really hit. The cycle-averaged velocity fields and the bed height must agree within their
standard errors, and no grain may leave either container.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr
from helpers.dumpfiles import avg_dump
from helpers.dumpfiles import frames as dump_frames
from helpers.manifests import manifest_view

from shakerdeck.analysis.pipeline import analyze_rundir
from shakerdeck.deck.render import generate
from shakerdeck.resources import examples_dir
from shakerdeck.run.engine import run_rundir
from shakerdeck.specification.derived import derived
from shakerdeck.specification.schema import load_spec, with_overrides

REDUCED = {
    "n_grains": 150,
    "width": 30.0,
    "gamma_n": 1e2,
    "settle_time": 0.3,
    "transient_cycles": 3,
    "average_cycles": 40,
    "restart_every_cycles": 50,
}


def _frame_heights(dump) -> list[np.ndarray]:
    """Grain heights (cm) of every dump frame (text or binary)."""
    return [table[:, cols.index("y")] for _, cols, table in dump_frames(dump)]


def _mean_and_se(values: np.ndarray, blocks: int = 8) -> tuple[float, float]:
    k = len(values) // blocks
    means = values[: k * blocks].reshape(blocks, k).mean(axis=1)
    return float(values.mean()), float(means.std(ddof=1) / np.sqrt(blocks))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = with_overrides(load_spec(examples_dir() / "paper.toml"), REDUCED)
    t_c = derived(base)["t_contact_min"]
    specs = {
        "first_round": with_overrides(base, {"walls.upper": "particles", "timestep": t_c / 50, "force_timestep": True}),
        "today": base,
    }
    out = {}
    root = tmp_path_factory.mktemp("configs")
    for name, spec in specs.items():
        rundir = generate(spec, root / name)
        outcome = run_rundir(rundir, progress=False)
        assert outcome.state == "done", outcome.reason
        analyze_rundir(rundir, progress=False)
        out[name] = rundir
    return out


def test_no_grain_leaves_and_the_flat_walls_are_reached(runs):
    today = manifest_view(runs["today"])
    for rundir in runs.values():
        status = json.loads((rundir / "status.json").read_text())
        assert status.get("escaped_grains", 0) == 0 and status.get("lost_atoms", 0) == 0
    top = max(float(h.max()) for h in _frame_heights(avg_dump(runs["today"])))
    assert top > today["walls"]["flat"]["ymin"], "no grain went above the rough walls: the test would test nothing"
    assert today["walls"]["upper"] == "smooth"
    assert (
        today["container"]["n_wall_particles"]
        < 0.5 * json.loads((runs["first_round"] / "manifest.json").read_text())["container"]["n_wall_particles"]
    )


def test_velocity_fields_agree_within_their_errors(runs):
    a = xr.open_dataset(runs["first_round"] / "analysis" / "fields.nc")
    b = xr.open_dataset(runs["today"] / "analysis" / "fields.nc")
    ny = min(a.sizes["y"], b.sizes["y"])
    a, b = a.isel(y=slice(0, ny)), b.isel(y=slice(0, ny))
    np.testing.assert_allclose(a["x"].values, b["x"].values)
    good = ((a["count"] >= 10) & (b["count"] >= 10)).values
    assert good.sum() > 50
    z2 = []
    for var in ("ux", "uy"):
        diff = (a[var] - b[var]).values[good]
        err = np.hypot(a[f"{var}_sem"].values[good], b[f"{var}_sem"].values[good])
        z2.append((diff / err) ** 2)
    z2 = np.concatenate(z2)
    # independent chaotic runs: z ~ N(0, 1) per cell if nothing differs (measured here: mean z² ≈ 1.1 over
    # ~400 values). The power is modest on so small a system: γ_n = 1e2 against 1e4 gave 1.3, so only gross
    # changes (a misplaced or mis-driven flat wall, a broken time step) fail this; the paper-size comparison is
    # in the closing note of issue 10.
    assert np.mean(z2) < 1.5


def test_bed_height_agrees_within_its_error(runs):
    """The mean grain height is the bed's most precise statistic (blocked standard error over frames)."""
    (ma, sa), (mb, sb) = (
        _mean_and_se(np.asarray([h.mean() for h in _frame_heights(avg_dump(r))]))
        for r in (runs["first_round"], runs["today"])
    )
    assert abs(ma - mb) < 4.0 * np.hypot(sa, sb), (ma, sa, mb, sb)
