"""Unit checks of the field accumulator: container frame, drive phase origin, frame pairing, cell binning."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shakerdeck.analysis.dump import Frame
from shakerdeck.analysis.fields import CycleAccumulator, Drive
from shakerdeck.errors import UserError

F, A, DT = 10.0, 4.0, 1e-4  # Hz, cm, s: 1000 steps per period


def _frames(x_of_t, per_cycle: int, cycles: int, start: int, s0: int, y=(5.0, 5.0, 5.0)):
    steps_per_frame = 1000 // per_cycle
    for k in range(cycles * per_cycle):
        step = start + k * steps_per_frame
        t = (step - s0) * DT
        x = np.asarray(x_of_t(t), dtype=float)
        pos = np.column_stack([x, y, np.zeros(3)])
        yield Frame(step, np.array([1, 2, 3]), np.array([1, 1, 1]), pos, {"radius": np.ones(3)})


def _acc(s0=0, cell=2.0):
    return CycleAccumulator(Drive(F, A, DT, s0), 100.0, [1], cell=cell)


def test_grains_at_rest_in_the_container_have_zero_velocity_and_stay_in_their_cells():
    s0 = 12345
    wall = lambda t: A * math.sin(2 * math.pi * F * t)  # noqa: E731
    acc = _acc(s0)
    # frames at phase π/4 and 5π/4 (container displaced by ±2.83 cm), shaking starts at step s0
    for fr in _frames(lambda t: np.array([11.0, 51.0, 91.0]) + wall(t), 2, 5, s0 + 125, s0):
        acc.add(fr)
    ds = acc.dataset()
    assert ds.attrs["n_frame_pairs"] == 8
    cols = np.nonzero(ds["count"].values[2])[0]
    np.testing.assert_array_equal(cols, [5, 25, 45])  # x = 11, 51, 91 in 2 cm cells
    np.testing.assert_allclose(ds["ux"].values[2, cols], 0.0, atol=1e-9)
    # packing: each grain area π r² in a 4 cm² cell, every frame
    np.testing.assert_allclose(ds["packing"].values[2, cols], math.pi / 4.0)


def test_wrong_phase_origin_is_not_the_container_frame():
    wall = lambda t: A * math.sin(2 * math.pi * F * t)  # noqa: E731
    acc = _acc(s0=0)  # told the drive started at step 0, but it started at 12345
    for fr in _frames(lambda t: np.array([11.0, 51.0, 91.0]) + wall(t - 1.2345), 2, 5, 12345 + 125, 0):
        acc.add(fr)
    cols = np.nonzero(acc.dataset()["count"].values[2])[0]
    assert not np.array_equal(cols, [5, 25, 45])  # the residual wall shift (≈ 2 cm) moves the samples


def test_uniform_drift_and_four_frames_per_cycle():
    v = 3.0  # cm/s in the container frame
    wall = lambda t: A * math.sin(2 * math.pi * F * t)  # noqa: E731
    acc = _acc()
    for fr in _frames(lambda t: np.array([20.0, 40.0, 60.0]) + v * t + wall(t), 4, 6, 0, 0):
        acc.add(fr)
    ds = acc.dataset()
    assert ds.attrs["n_frame_pairs"] == 4 * 6 - 4  # every frame from the second period on pairs
    assert ds.attrs["cycles_averaged"] == pytest.approx(5.0)
    ux = ds["ux"].values[ds["count"].values > 0]
    np.testing.assert_allclose(ux, v, rtol=1e-9)
    np.testing.assert_allclose(ds["uy"].values[ds["count"].values > 0], 0.0, atol=1e-9)
    # midpoint binning: the grain starting at x = 20 has its first midpoint at 20 + v T/2 (column 10)
    assert ds["count"].values[2, 10] > 0 and ds["count"].values[2, 9] == 0


def test_frames_not_one_period_apart_are_an_error():
    acc = CycleAccumulator(Drive(7.0, A, DT, 0), 100.0, [1], cell=2.0)  # wrong frequency
    for fr in _frames(lambda t: np.array([20.0, 40.0, 60.0]), 2, 4, 0, 0):
        acc.add(fr)
    with pytest.raises(UserError, match="one drive period"):
        acc.dataset()


def test_bad_parameters_are_user_errors():
    with pytest.raises(UserError, match="frequency"):
        Drive(0.0, A, DT)
    with pytest.raises(UserError, match="timestep"):
        Drive(F, A, -1.0)
    with pytest.raises(UserError, match="width"):
        CycleAccumulator(Drive(F, A, DT), -5.0, [1])
    acc = CycleAccumulator(Drive(F, A, DT), 100.0, [7])
    fr = next(_frames(lambda t: np.array([20.0, 40.0, 60.0]), 2, 1, 0, 0))
    with pytest.raises(UserError, match="grain-types"):
        acc.add(fr)


def test_wall_is_at_rest_before_the_drive_starts():
    drive = Drive(F, A, DT, shake_start_step=1000)
    assert drive.wall_x(drive.time(900)) == 0.0
    assert drive.wall_x(drive.time(1000 + 250)) == pytest.approx(A)  # a quarter period after the start
    assert drive.time(1250) == pytest.approx(250 * DT)
