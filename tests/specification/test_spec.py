"""Spec schema, validation errors (one per kind), overrides and derived quantities (cgs units)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from shakerdeck.errors import UserError
from shakerdeck.resources import examples_dir
from shakerdeck.specification.derived import derived
from shakerdeck.specification.schema import Spec, load_spec, spec_from_dict, with_overrides

PAPER = examples_dir() / "paper.toml"
TINY = examples_dir() / "tiny.toml"


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "spec.toml"
    p.write_text(text)
    return p


def _error(tmp_path: Path, text: str) -> str:
    with pytest.raises(UserError) as exc:
        load_spec(_write(tmp_path, text))
    msg = str(exc.value)
    assert "\n" not in msg
    assert exc.value.exit_code == 2
    return msg


def test_paper_spec_is_the_papers_system():
    s = load_spec(PAPER)
    assert (s.system.n_grains, s.system.width, s.system.radius_min, s.system.radius_max) == (1000, 100, 0.6, 1.4)
    assert (s.system.density, s.system.gravity, s.system.dimension, s.system.mass_model) == (2, 981, 2, "sphere")
    assert (s.drive.amplitude, s.drive.frequency) == (4, 10)
    m = s.material
    assert (m.y_reduced, m.gamma_n, m.gamma_s, m.mu, m.wall_mass) == (1e8, 1e4, 1e3, 0.5, "infinite")
    assert pytest.approx(1e-4) == s.B
    # the paper's 200 cycles; 10 dump frames per cycle (the phase-uniform wall-flow headline, issue 29) where the
    # paper took 2: 10 divides its 2970 steps per cycle, so the step (and the trajectory) stay the paper's
    assert s.run.average_cycles == 200 and s.run.snapshots_per_cycle == 10
    assert derived(s)["steps_per_cycle"] == derived(with_overrides(s, {"snapshots_per_cycle": 2}))["steps_per_cycle"]


def test_defaults_are_the_paper_but_an_empty_spec_file_is_refused(tmp_path):
    # every default is the paper's value, its 2 snapshots per cycle included; examples/paper.toml dumps 10
    paper = load_spec(PAPER)
    assert spec_from_dict({}).to_dict() == with_overrides(paper, {"snapshots_per_cycle": 2}).to_dict()
    for text in ("", "# only a comment\n"):  # a file that says nothing is a mistake, not the paper system
        with pytest.raises(UserError, match="is empty: it would silently be the full paper system"):
            load_spec(_write(tmp_path, text))


def test_a_directory_is_not_a_spec_file(tmp_path):
    with pytest.raises(UserError, match="is a directory, not a spec file"):
        load_spec(tmp_path)


def test_to_dict_round_trips_and_fills_every_field(tmp_path):
    s = load_spec(TINY)
    d = s.to_dict()
    assert set(d) == {"system", "material", "walls", "drive", "run"}
    assert d["material"]["gamma_n"] == 1e4 and "B" not in d["material"]
    assert spec_from_dict(d).to_dict() == d
    assert d["run"]["timestep"] == "auto" and d["system"]["wall_height"] == "auto"


def test_b_instead_of_gamma_n(tmp_path):
    s = load_spec(_write(tmp_path, "[material]\nB = 2e-4\ny_reduced = 5e7\n"))
    assert s.material.gamma_n == pytest.approx(2e-4 * 5e7)
    assert derived(s)["B"] == pytest.approx(2e-4)


@pytest.mark.parametrize(
    ("text", "expect"),
    [
        ("[material]\nB = 1e-4\ngamma_n = 1e4\n", "gamma_n or B, not both"),
        ("[system]\nn_grain = 10\n", "unknown key [system] n_grain"),
        ("[sytem]\nn_grains = 10\n", "unknown section [sytem]"),
        ("[system]\nn_grains = 10.5\n", "[system] n_grains: must be an integer"),
        ("[system]\nn_grains = 0\n", "[system] n_grains: must be >= 1"),
        ("[system]\nwidth = -5\n", "[system] width: must be > 0"),
        ('[system]\nwidth = "wide"\n', "[system] width: must be a number in cm"),
        ('[system]\nwall_height = "infinite"\n', '[system] wall_height: must be "auto" or a number'),
        ('[system]\nmass_model = "cube"\n', "[system] mass_model: must be one of sphere, disc"),
        ("[system]\ndimension = 4\n", "[system] dimension: must be 2 or 3"),
        ("[system]\nradius_min = 1.5\nradius_max = 1.0\n", "radius_min (1.5) must not exceed radius_max"),
        ("[system]\nwidth = 4.0\n", "[system] width (4.0 cm) must be at least 4 radius_max"),
        ("[material]\nlimit_damping = 1\n", "[material] limit_damping: must be true or false"),
        ("[material]\nmu = -0.1\n", "[material] mu: must be >= 0"),
        ('[material]\nwall_mass = "heavy"\n', "[material] wall_mass: must be one of infinite, own"),
        ("[drive]\nfrequency = 0\n", "[drive] frequency: must be > 0"),
        ("[run]\nsnapshots_per_cycle = 3\n", "[run] snapshots_per_cycle: must be an even number"),
        ('[run]\ntimestep = "fast"\n', '[run] timestep: must be "auto"'),
        ("[run]\naverage_cycles = 0\n", "[run] average_cycles: must be >= 1"),
        ("system = 3\n", "[system] must be a table"),
        ("[system\n", "not valid TOML"),
    ],
)
def test_bad_specs_give_one_line_errors(tmp_path, text, expect):
    assert expect in _error(tmp_path, text)


def test_missing_spec_file(tmp_path):
    with pytest.raises(UserError, match="spec file not found"):
        load_spec(tmp_path / "nope.toml")


def test_wall_height_below_fill_is_an_error(tmp_path):
    s = load_spec(_write(tmp_path, "[system]\nwall_height = 20.0\n"))
    with pytest.raises(UserError, match="wall_height"):
        derived(s)


def test_timestep_too_large_is_an_error_unless_forced(tmp_path):
    s = load_spec(_write(tmp_path, "[run]\ntimestep = 1e-4\n"))
    with pytest.raises(UserError, match=r"exceeds t_c/20") as exc:
        derived(s)
    assert "\n" not in str(exc.value)
    forced = with_overrides(s, {"force_timestep": True})
    d = derived(forced)
    assert d["timestep"] <= 1e-4 and d["timestep_requested"] == 1e-4


def test_overrides():
    s = load_spec(PAPER)
    o = with_overrides(s, {"gamma_n": 100.0, "drive.amplitude": 2.0, "seed": 5})
    assert (o.material.gamma_n, o.drive.amplitude, o.run.seed) == (100.0, 2.0, 5)
    assert s.material.gamma_n == 1e4  # the original is unchanged
    b = with_overrides(s, {"B": 1e-3})
    assert b.material.gamma_n == pytest.approx(1e5)
    y = with_overrides(s, {"y_reduced": 2e8})
    assert y.material.gamma_n == 1e4 and pytest.approx(5e-5) == y.B
    with pytest.raises(UserError, match="unknown spec field"):
        with_overrides(s, {"gamma": 1.0})
    with pytest.raises(UserError, match="unknown spec field"):
        with_overrides(s, {"drive.gamma_n": 1.0})
    with pytest.raises(UserError, match=r"\[material\] gamma_n: must be > 0"):
        with_overrides(s, {"gamma_n": -1.0})


def test_derived_against_independent_formulas():
    s: Spec = load_spec(PAPER)
    d = derived(s)
    A, f, g, L = 4.0, 10.0, 981.0, 100.0
    w = 2 * math.pi * f
    assert d["B"] == pytest.approx(1e4 / 1e8)
    assert d["Gamma"] == pytest.approx(A * w**2 / g)
    assert d["Gamma"] == pytest.approx(16.1, abs=0.05)  # the paper: "about 16 g"
    assert d["froude_like"] == pytest.approx(A * w / math.sqrt(g * L))
    assert d["v_drive"] == pytest.approx(A * w)
    # shortest contact: two grains of radius 0.6 at the larger of 2 A w and the fall from the lattice top
    m = 4 / 3 * math.pi * 0.6**3 * 2.0
    v = max(2 * A * w, math.sqrt(2 * g * d["fill_height"]))
    tc = 2.87 * ((m / 2) ** 2 / (0.3 * (1e8 / 2) ** 2 * v)) ** 0.2
    assert d["t_contact_min"] == pytest.approx(tc, rel=1e-12)
    assert 0.7e-3 < tc < 1.0e-3  # DESIGN: about 0.9 ms
    # timestep "auto": <= t_c/25, within one step of it, an even number of steps per period
    n = d["steps_per_cycle"]
    assert n % 2 == 0 and n * d["timestep"] == pytest.approx(1 / f, rel=1e-12)
    assert d["timestep"] <= tc / 25 and (1 / f) / (n - 2) > tc / 25
    assert d["dump_every_steps"] * s.run.snapshots_per_cycle == n
    # expected restitution, two grains of mean radius 1.0 at v0 = A w (own Pade evaluation)
    r_eff, m_eff = 0.5, (4 / 3 * math.pi * 2.0) / 2
    beta = 1.5 * 1e-4 * ((2 * 1e8 * math.sqrt(r_eff) / 3) / m_eff) ** 0.4
    x = math.sqrt(beta) * (A * w) ** 0.1
    num = 1 + 1.07232 * x + 0.574198 * x**2 + 0.141552 * x**3
    den = 1 + 1.07232 * x + 1.72765 * x**2 + 1.37842 * x**3 + 1.19449 * x**4 + 0.467273 * x**5 + 0.235585 * x**6
    assert d["epsilon_v0"] == pytest.approx(num / den, rel=1e-12)
    assert d["eta_v0"] == pytest.approx(1 - (num / den) ** 2, rel=1e-12)
    assert 0.4 < d["eta_v0"] < 0.6  # the paper: eta "typically 50 %" at gamma_n = 1e4


def test_derived_eta_at_gamma_n_1e3_is_a_few_percent():
    d = derived(with_overrides(load_spec(PAPER), {"gamma_n": 1e3}))
    assert 0.03 < d["eta_v0"] < 0.15  # the paper: about 5 %


def test_disc_mass_model_changes_masses(tmp_path):
    d_sphere = derived(load_spec(PAPER))
    d_disc = derived(with_overrides(load_spec(PAPER), {"mass_model": "disc"}))
    m = math.pi * 0.6**2 * 2.0
    v = max(2 * 4.0 * 20 * math.pi, math.sqrt(2 * 981 * d_disc["fill_height"]))
    assert d_disc["t_contact_min"] == pytest.approx(2.87 * ((m / 2) ** 2 / (0.3 * 5e7**2 * v)) ** 0.2)
    assert d_disc["t_contact_min"] != d_sphere["t_contact_min"]


def test_cli_bad_spec_exits_2_with_one_line(tmp_path):
    bad = _write(tmp_path, "[material]\ngamma_n = -3\n")
    proc = subprocess.run(
        [sys.executable, "-m", "shakerdeck", "generate", str(bad), "-o", str(tmp_path / "r")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "[material] gamma_n: must be > 0" in lines[0]
    assert not (tmp_path / "r").exists()
