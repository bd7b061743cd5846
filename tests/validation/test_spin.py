"""The spin checks of ``validate`` (cases 6, 7) catch the reference step that chattered: the old rule's two Gear
steps per deck step at the paper's t_c/25 fail them, the new rule's pass."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.batch_helpers import REPO

from shakerdeck.specification.derived import derived, gear_substeps
from shakerdeck.specification.schema import load_spec
from shakerdeck.validation.spin import bed_chatter, chatter_fraction, held_grain, held_rate, longest_flip_run
from shakerdeck.validation.suite import PAPER_DT

OLD_SUBSTEPS = 2  # the one-contact rule's choice for the paper (3.5 gamma_s dt / 2 < 0.07)


def test_paper_step_and_rule():
    d = derived(load_spec(REPO / "examples" / "paper.toml"))
    assert d["timestep"] == pytest.approx(PAPER_DT)
    assert d["reference_substeps"] == gear_substeps(PAPER_DT, 1e3, "sphere") == 8
    # 6 contacts x gamma_s x m R^2/I = 15000/s; 8 sub-steps keep lambda dt = 0.063 under 0.07 (limit 0.0877)
    assert 15000 * PAPER_DT / 8 < 0.07 < 15000 * PAPER_DT / 7


@pytest.mark.parametrize("z", [3, 4, 6])
def test_old_step_lets_a_held_grain_spin_up(z):
    """λ dt = 2.5 z γ_s dt/2 ≥ 0.126 > 0.0877: the spin grows instead of relaxing."""
    r = held_grain(z, "reference", PAPER_DT, reference_substeps=OLD_SUBSTEPS)
    assert r.ratio > 1.0
    assert not r.rate_fitted > 0


@pytest.mark.parametrize("z", [1, 2, 3, 4, 5, 6])
def test_new_step_relaxes_at_the_theory_rate(z):
    r = held_grain(z, "reference", PAPER_DT)
    assert r.ratio < 1e-3 and r.sign_flips < 3
    assert r.rate_fitted == pytest.approx(held_rate(z), rel=0.03 if z == 1 else 1e-3)


def test_lammps_relaxes_a_held_grain_at_its_own_step():
    for z in (1, 6):
        r = held_grain(z, "lammps", PAPER_DT)
        assert r.ratio < 1e-3 and r.sign_flips < 3


def test_chatter_fraction_counts_three_flips_in_a_row():
    steady = np.ones((10, 3))
    assert chatter_fraction(steady) == 0.0
    alternating = np.array([[(-1.0) ** k, 1.0] for k in range(10)])  # grain 0 flips every step, grain 1 never
    # 9 flips of grain 0 give 7 windows of three in a row, out of 7 x 2 grain-windows
    assert chatter_fraction(alternating) == pytest.approx(0.5)
    assert longest_flip_run(np.array([1.0, -1.0, 1.0, 1.0, -1.0])) == 2


def test_bed_chatter_detects_the_old_step_only():
    assert bed_chatter("reference", PAPER_DT, reference_substeps=OLD_SUBSTEPS) > 0.05
    assert bed_chatter("reference", PAPER_DT) == 0.0
    assert bed_chatter("lammps", PAPER_DT) == 0.0
