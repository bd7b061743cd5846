"""spec/limits.py: the boundaries of what a run can hold, checked exactly (LAMMPS's 32-bit `run N`, memory)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from shakerdeck.errors import UserError
from shakerdeck.specification.derived import derived
from shakerdeck.specification.limits import BYTES_PER_ATOM, MAX_RUN_STEPS, atoms_estimate, check_limits
from shakerdeck.specification.schema import load_spec, with_overrides

TINY = Path(__file__).resolve().parents[2] / "examples" / "tiny.toml"


def test_max_run_steps_is_lammps_int() -> None:
    assert MAX_RUN_STEPS == 2147483647


def test_a_phase_of_exactly_the_limit_passes_one_more_step_fails() -> None:
    spec = load_spec(TINY)
    d = derived(spec)
    check_limits(spec, d)  # the tiny spec is fine
    at = {**d, "average_steps": MAX_RUN_STEPS}
    check_limits(spec, at)
    with pytest.raises(UserError, match=r"\[run\] average_cycles makes 2.15e\+09 steps"):
        check_limits(spec, {**d, "average_steps": MAX_RUN_STEPS + 1})
    with pytest.raises(UserError, match=r"\[run\] settle_time makes"):
        check_limits(spec, {**d, "settle_steps": MAX_RUN_STEPS + 1})
    with pytest.raises(UserError, match=r"\[run\] restart_every_cycles makes"):
        check_limits(spec, {**d, "restart_every_steps": MAX_RUN_STEPS + 1})


def test_steps_per_cycle_over_the_limit_names_the_rule() -> None:
    # T = 0.1 s at dt = 1e-12 s: 1e11 steps per period, from the explicit timestep
    spec = with_overrides(load_spec(TINY), {"timestep": 1e-12})
    d = derived(spec)
    assert d["steps_per_cycle"] == 10**11
    with pytest.raises(UserError, match=r"set by \[run\] timestep is 1e\+11 steps"):
        check_limits(spec, d)


def test_memory_estimate_and_its_limit() -> None:
    spec = load_spec(TINY)
    d = derived(spec)
    n = atoms_estimate(spec, d["wall_height"])
    s = spec.system
    assert math.isclose(n, s.n_grains + (2 * d["wall_height"] + 2 * s.width) / (2 * s.radius_min))
    check_limits(spec, d, memory=n * BYTES_PER_ATOM)  # exactly fits
    with pytest.raises(UserError, match=r"\[system\] n_grains = 50 needs about"):
        check_limits(spec, d, memory=n * BYTES_PER_ATOM * 0.999)


def test_settle_time_that_rounds_to_no_period() -> None:
    spec = load_spec(TINY)
    d = {**derived(spec), "settle_steps": 0}
    with pytest.raises(UserError, match=r"\[run\] settle_time = 0.3 s rounds to 0 drive periods"):
        check_limits(spec, d)
    check_limits(with_overrides(spec, {"settle_time": 0.0}), {**derived(with_overrides(spec, {"settle_time": 0.0}))})


def test_overflowing_derived_values_are_named() -> None:
    spec = load_spec(TINY)
    d = {**derived(spec), "epsilon_v0": float("nan")}
    with pytest.raises(UserError, match=r"derived epsilon_v0 overflow"):
        check_limits(spec, d)
