"""Plot helpers with ``ax=`` (issue 27): each draws what it says onto the given Axes and onto no other figure, and
without ``ax`` onto a new figure; it returns the Axes."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import pytest
from matplotlib.figure import Figure

import shakerdeck as sd
from shakerdeck.analysis.plots import section, section_x
from shakerdeck.api.plots import drawn

matplotlib.use("Agg")
import matplotlib.pyplot as plt

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> sd.Sweep:
    """Two finished, analysed tiny runs at A = 2 and 4 cm, 4 averaged cycles of 4 snapshots each."""
    spec = sd.load_spec(TINY).with_overrides(average_cycles=4, snapshots_per_cycle=4)
    made = sd.sweep(spec, {"amplitude": [4, 2]}, tmp_path_factory.mktemp("plots") / "s", progress=False)
    made.submit(progress=False)
    made.analyze(progress=False)
    return made


@pytest.fixture
def run(sweep) -> sd.RunFolder:
    return sweep.runs[0]


def _artists(ax) -> int:
    return len(ax.lines) + len(ax.collections) + len(ax.patches) + len(ax.texts) + len(ax.artists)


CALLS = {
    "plot_field": lambda run, ax: run.analysis.plot_field(ax=ax),
    "plot_profile": lambda run, ax: run.analysis.plot_profile("uy", ax=ax),
    "plot_thermo": lambda run, ax: run.plot_thermo(ax=ax),
    "sweep.plot": lambda run, ax: sd.open_sweep(run.path.parent).analysis.plot(ax=ax),
}


@pytest.mark.parametrize("name", CALLS)
def test_it_draws_onto_the_given_axes_and_nothing_else(run, name):
    plt.close("all")
    other = Figure()
    other_ax = other.add_subplot()
    fig = Figure()
    ax = fig.add_subplot()
    before = _artists(ax)
    assert CALLS[name](run, ax) is ax
    assert _artists(ax) > before
    assert _artists(other_ax) == 0 and len(other.axes) == 1 and len(fig.axes) == 1
    assert plt.get_fignums() == []  # no pyplot figure was made


@pytest.mark.parametrize("name", CALLS)
def test_without_ax_it_makes_a_figure(run, name):
    plt.close("all")
    ax = CALLS[name](run, None)
    try:
        assert plt.get_fignums() == [ax.figure.number] and ax.figure.axes == [ax] and _artists(ax) > 0
    finally:
        plt.close("all")


def test_the_field_arrows_are_the_fields(run):
    analysis = run.analysis
    ds = analysis.fields
    ax = analysis.plot_field(ax=Figure().add_subplot())
    quiver = next(c for c in ax.collections if isinstance(c, matplotlib.quiver.Quiver))
    keep = drawn(ds, analysis.pattern)
    u, v = (np.asarray(a).reshape(keep.shape) for a in (quiver.U, quiver.V))
    shown = ~np.broadcast_to(np.asarray(quiver.Umask, bool), u.size).reshape(keep.shape)  # the arrows drawn
    assert 0 < keep.sum() < keep.size
    np.testing.assert_array_equal(shown, keep)  # an arrow in each drawn cell, and nowhere else
    np.testing.assert_allclose(u[keep], ds["ux"].values[keep])
    np.testing.assert_allclose(v[keep], ds["uy"].values[keep])
    assert ax.get_xlabel() == "x (cm, container frame)"


def test_the_profile_is_the_fields_column(run):
    analysis = run.analysis
    ds = analysis.fields
    ax = analysis.plot_profile("uy", ax=Figure().add_subplot())
    x_at = section_x(ds, 0.1)
    y, values = section(ds, "uy", x_at)
    line = ax.lines[0]
    np.testing.assert_array_equal(line.get_ydata(), y)
    shown = np.isfinite(line.get_xdata())
    assert shown.any()
    np.testing.assert_allclose(line.get_xdata()[shown], values[shown])
    assert ax.get_xlabel() == "u_y (cm/s)"


def test_the_thermo_line_is_the_log(run):
    ax = run.plot_thermo("v_wall_x", ax=Figure().add_subplot())
    thermo = run.thermo
    np.testing.assert_allclose(ax.lines[0].get_xdata(), thermo["Time"])
    np.testing.assert_allclose(ax.lines[0].get_ydata(), thermo["v_wall_x"])
    assert ax.get_ylabel() == "wall x (cm)"


def test_the_sweep_plot_is_each_runs_wall_band(sweep):
    ax = sweep.analysis.plot(ax=Figure().add_subplot())
    by_amplitude = sorted(
        (r.spec.drive.amplitude, r.analysis.pattern["wall_band_uy"]["both"]["mean"]) for r in sweep.runs
    )
    line = ax.lines[0]
    np.testing.assert_allclose(np.asarray(line.get_xdata(), float), [a for a, _ in by_amplitude])
    np.testing.assert_allclose(np.asarray(line.get_ydata(), float), [u for _, u in by_amplitude])
    assert ax.get_xlabel() == "A (cm)" and ax.get_ylabel() == "wall-band u_y (cm/s)"


@pytest.mark.parametrize(
    ("call", "needle"),
    [
        (lambda run: run.analysis.plot_field(ax="left"), "ax= must be a matplotlib Axes"),
        (lambda run: run.analysis.plot_field(background="nope", ax=Figure().add_subplot()), "background= must be"),
        (lambda run: run.analysis.plot_field(min_count=0, ax=Figure().add_subplot()), "min_count= must be"),
        (lambda run: run.analysis.plot_profile("nope", ax=Figure().add_subplot()), "var= must be"),
        (lambda run: run.plot_thermo("phase", ax=Figure().add_subplot()), "column= must be a numeric thermo column"),
        (lambda run: sd.open_sweep(run.path.parent).analysis.plot("nope"), "y= must be 'wall_band_uy' or"),
    ],
)
def test_bad_arguments_are_one_line_errors(run, call, needle):
    with pytest.raises(sd.UserError, match=needle) as err:
        call(run)
    assert "\n" not in str(err.value)
