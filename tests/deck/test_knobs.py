"""The model's knobs (spec fields) change the container, the decks and the manifest the way their docs say;
engines that cannot express a knob refuse it in one line; the damping terms bound the time step."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from helpers.manifests import manifest_view

from shakerdeck.deck import geometry
from shakerdeck.deck import render as deck
from shakerdeck.errors import UserError
from shakerdeck.model import contact
from shakerdeck.plugins.lammps_runtime import new_lammps
from shakerdeck.resources import examples_dir
from shakerdeck.specification import sizes
from shakerdeck.specification.derived import derived
from shakerdeck.specification.schema import load_spec, spec_from_dict, with_overrides

TINY = load_spec(examples_dir() / "tiny.toml")
PAPER = load_spec(examples_dir() / "paper.toml")


def _gen(tmp_path, overrides: dict, name: str = "run", **kw) -> tuple[str, dict]:
    rd = deck.generate(with_overrides(TINY, overrides) if overrides else TINY, tmp_path / name, **kw)
    man = manifest_view(rd)
    return (rd / man["files"]["deck"]).read_text(), man


def _flat_fixes(text: str) -> list[str]:
    return [ln for ln in text.splitlines() if re.match(r"fix\s+flat\s+grains\s+wall/hertz/viscoelastic", ln)]


def _chain_gaps(c: geometry.Configuration, sel: np.ndarray, along: np.ndarray) -> np.ndarray:
    idx = np.flatnonzero(sel)
    idx = idx[np.argsort(along[idx])]
    return np.hypot(np.diff(c.x[idx]), np.diff(c.y[idx])) - c.radius[idx][1:] - c.radius[idx][:-1]


# ------------------------------------------------------------------------------------------------------------
# walls: side, bottom, side_radius, bottom_radius


def test_smooth_side_walls_are_flat_planes_at_the_inner_faces(tmp_path):
    text, man = _gen(tmp_path, {"side": "smooth", "integrator": "stock"})  # the stock-fix deck's flat fix
    c = geometry.build(with_overrides(TINY, {"side": "smooth"}))
    L = TINY.system.width
    assert not np.any(np.isin(c.side, ["left", "right"]))  # no side wall particles ...
    assert np.count_nonzero(c.side == "bottom") > 0  # ... the rough bottom stays
    assert man["walls"]["flat"] == {"xplane": [0.0, L], "ymin": None, "yplane": [None, man["walls"]["height"]]}
    settle, shake = _flat_fixes(text)
    for line in (settle, shake):  # at every height: no ymin; the lid stays
        assert f" xplane 0 {L:.10g} " in line and " ymin " not in line
        assert f" yplane NULL {man['walls']['height']:.10g}" in line
    assert "wiggle" not in settle and shake.endswith(f" wiggle x {TINY.drive.amplitude} {1 / TINY.drive.frequency}")
    assert 'walls.side = "smooth"' in text and "side = smooth" in text
    assert man["container"]["n_wall_particles"] == c.n_walls


def test_smooth_bottom_is_a_flat_floor(tmp_path):
    text, man = _gen(tmp_path, {"bottom": "smooth"})
    c = geometry.build(with_overrides(TINY, {"bottom": "smooth"}))
    assert not np.any(c.side == "bottom") and np.count_nonzero(c.side == "corner") == 2  # corners: side walls'
    rough = geometry.build(TINY)
    assert np.count_nonzero(rough.side == "bottom") > 5
    assert man["walls"]["flat"]["yplane"] == [0.0, man["walls"]["height"]]
    assert all(f" yplane 0 {man['walls']['height']:.10g}" in ln for ln in _flat_fixes(text))
    # with a particle lid the floor is the fix's only plane
    text2, man2 = _gen(tmp_path, {"bottom": "smooth", "walls.upper": "particles"}, "closed")
    assert man2["walls"]["flat"] == {"xplane": None, "ymin": None, "yplane": [0.0, None]}
    assert all(ln.split("0.5 ", 1)[1].startswith("yplane 0 NULL") for ln in _flat_fixes(text2))


def test_all_smooth_container_has_no_wall_particles_and_holds_the_grains(tmp_path, monkeypatch):
    spec = with_overrides(TINY, {"side": "smooth", "bottom": "smooth"})
    rd = deck.generate(spec, tmp_path / "run")
    man = manifest_view(rd)
    assert man["container"]["n_wall_particles"] == 0
    text = (rd / "in.lammps").read_text()
    monkeypatch.chdir(rd)
    lmp = new_lammps(load_plugin=False)
    try:  # settle and shake briefly: the flat walls alone keep every grain in
        lmp.commands_string(re.sub(r"^run\s+\d+", "run 1500", text, flags=re.MULTILINE))
        n = lmp.extract_setting("nlocal")
        x = np.asarray(lmp.numpy.extract_atom("x")[:n])
        assert n == TINY.system.n_grains and lmp.extract_variable("n_lost") == 0
        A = spec.drive.amplitude
        assert x[:, 1].min() > 0.0 and x[:, 0].min() > -A and x[:, 0].max() < spec.system.width + A
    finally:
        lmp.close()


def test_fixed_wall_radii_give_chains_of_that_radius():
    spec = with_overrides(TINY, {"side_radius": 0.3, "bottom_radius": 2.0, "walls.upper": "particles"})
    c = geometry.build(spec)
    for side in ("left", "right", "lid"):
        np.testing.assert_array_equal(c.radius[c.side == side], 0.3)
    np.testing.assert_array_equal(c.radius[c.side == "bottom"], 2.0)
    corner = np.flatnonzero(c.side == "corner")
    np.testing.assert_array_equal(np.sort(c.radius[corner]), [0.3, 0.3, 2.0, 2.0])  # top corners: side radius
    # chains still closed and tangent to the faces
    for side, along in (("left", c.y), ("bottom", c.x)):
        gaps = _chain_gaps(
            c,
            (c.side == side) | (c.side == "corner") & (np.abs((c.x if side == "left" else c.y) + c.radius) < 1e-9),
            along,
        )
        assert np.all(gaps <= 1e-9)
    # the grains are the same as with the paper's walls; the default draws wall radii from the grains'
    g = ~c.is_wall
    d = geometry.build(with_overrides(TINY, {"walls.upper": "particles"}))
    np.testing.assert_array_equal(c.radius[g], d.radius[~d.is_wall])
    assert np.ptp(d.radius[d.is_wall]) > 0.5 and d.radius[d.is_wall].min() >= 0.6
    # smaller side particles: a shallower cusp, so the flat upper walls come closer
    assert geometry.flat_wall_offset(with_overrides(TINY, {"side_radius": 0.3})) == pytest.approx(
        geometry.cusp_depth(0.6, 0.3) + 0.03
    )
    assert geometry.flat_wall_offset(TINY) == pytest.approx(geometry.cusp_depth(0.6, 1.4) + 0.03)


def test_wall_radius_and_wall_field_errors():
    with pytest.raises(UserError, match=r'side_radius: must be "grains" or a number in cm'):
        spec_from_dict({"walls": {"side_radius": "tiny"}})
    with pytest.raises(UserError, match=r"bottom_radius: must be > 0"):
        spec_from_dict({"walls": {"bottom_radius": -1.0}})
    with pytest.raises(UserError, match=r'side = "smooth" .* needs upper = "smooth"'):
        spec_from_dict({"walls": {"side": "smooth", "upper": "particles"}})
    with pytest.raises(UserError, match=r"rough_height has no rough side walls"):
        spec_from_dict({"walls": {"side": "smooth", "rough_height": 60.0}})
    with pytest.raises(UserError, match=r"side: must be one of rough, smooth"):
        spec_from_dict({"walls": {"side": "bumpy"}})
    assert sizes.wall_radius_range(spec_from_dict({"walls": {"side_radius": 0.5}}), "side") == (0.5, 0.5)
    assert sizes.wall_radius_range(TINY, "bottom") == (0.6, 1.4)


@pytest.mark.parametrize(("engine", "model"), [("liggghts", "stock"), ("lammps", "stock")])
@pytest.mark.parametrize(
    ("knob", "value", "field"),
    [
        ("side", "smooth", "[walls] side"),
        ("bottom", "smooth", "[walls] bottom"),
        ("torque", "paper", "[material] torque"),
    ],
)
def test_stock_decks_refuse_what_they_cannot_express(tmp_path, engine, model, knob, value, field):
    with pytest.raises(UserError) as info:
        deck.generate(with_overrides(TINY, {knob: value}), tmp_path / "r", engine=engine, model=model)
    msg = str(info.value)
    assert len(msg.splitlines()) == 1 and field in msg and "cannot be expressed" in msg
    assert ("LIGGGHTS" in msg) == (engine == "liggghts")
    assert not (tmp_path / "r").exists()


def test_fixed_wall_radius_reaches_the_stock_coefficients(tmp_path):
    _, man = _gen(tmp_path, {"side_radius": 0.3, "bottom_radius": 0.3}, model="stock")
    _, ref = _gen(tmp_path, {}, "ref", model="stock")
    wall = [p for p in man["approximation"]["pairs"] if p["j"] == 2]
    wall_ref = [p for p in ref["approximation"]["pairs"] if p["j"] == 2]
    for p, q in zip(wall, wall_ref, strict=True):  # smaller wall particles: smaller contact radius a_ref
        assert p["a_ref"] < q["a_ref"] and p["eta_n0"] == q["eta_n0"]


# ------------------------------------------------------------------------------------------------------------
# material: rotation, torque, and the existing contact fields


def test_rotation_off_integrates_translation_only(tmp_path):
    text, man = _gen(tmp_path, {"rotation": False, "integrator": "stock"})  # the stock-fix deck
    assert re.search(r"^fix\s+integrate grains nve$", text, flags=re.MULTILINE)
    assert "nve/sphere" not in text.split("# shakerdeck:system-end")[1]
    assert man["physics"]["rotation"] is False
    on, _ = _gen(tmp_path, {"integrator": "stock"}, "on")
    assert re.search(r"^fix\s+integrate grains nve/sphere$", on, flags=re.MULTILINE)
    lig, _ = _gen(tmp_path, {"rotation": False}, "lig", engine="liggghts")
    assert re.search(r"^fix\s+integrate grains nve$", lig, flags=re.MULTILINE)


def test_rotation_off_keeps_omega_zero_in_the_lammps_deck(tmp_path, monkeypatch):
    rd = deck.generate(with_overrides(TINY, {"rotation": False}), tmp_path / "run")
    text = (rd / "in.lammps").read_text()
    monkeypatch.chdir(rd)
    lmp = new_lammps(load_plugin=False)
    try:
        lmp.commands_string(re.sub(r"^run\s+\d+", "run 2000", text, flags=re.MULTILINE))
        n = lmp.extract_setting("nlocal")
        w = np.asarray(lmp.numpy.extract_atom("omega")[:n])
        t = np.asarray(lmp.numpy.extract_atom("torque")[:n])
        assert np.abs(t).max() > 0 and np.abs(w).max() == 0.0  # torques act, but nobody spins
    finally:
        lmp.close()


def test_paper_torque_is_a_loud_diagnostic(tmp_path):
    text, man = _gen(tmp_path, {"torque": "paper"})
    assert re.search(
        r"^pair_style\s+gran/hertz/viscoelastic wall walls wall_mass infinite torque paper$", text, flags=re.MULTILINE
    )
    assert "DIAGNOSTIC ONLY, NOT THE PHYSICAL MODEL" in text and "DIAGNOSTIC" in man["diagnostic"]
    assert man["physics"]["torque"] == "paper"
    default, dman = _gen(tmp_path, {}, "default")
    assert "torque paper" not in default and "diagnostic" not in dman and dman["physics"]["torque"] == "physical"
    # the flat wall fix has one sphere per contact: no torque keyword there
    assert all("torque" not in ln for ln in _flat_fixes(text))


@pytest.mark.parametrize(
    ("overrides", "needles"),
    [
        ({"wall_mass": "own"}, ["wall walls wall_mass own"]),
        ({"limit_damping": True}, ["gran/hertz/viscoelastic limit_damping wall walls", " 0.5 limit_damping xplane"]),
        ({"mass_model": "disc"}, ["set             type 1 density/disc 2.0", "nve/sphere disc"]),
        (
            {"mu": 0.2, "gamma_s": 50.0, "gamma_n": 3e4, "integrator": "stock"},
            [
                "pair_coeff      * * 100000000.0 0.0 0.0003 50.0 0.2",
                "wall/hertz/viscoelastic 100000000.0 0.0 0.0003 50.0 0.2 ",
            ],
        ),
        ({"amplitude": 2.5}, ["move wiggle 2.5 0.0 NULL 0.1 units box", " wiggle x 2.5 0.1"]),
    ],
)
def test_contact_and_drive_fields_reach_the_lammps_deck(tmp_path, overrides, needles):
    text, man = _gen(tmp_path, overrides)
    for needle in needles:
        assert needle in text, needle
    for key, value in overrides.items():
        assert man["physics"].get(key, man["spec"]["material"].get(key, value)) == value


def test_contact_fields_reach_the_liggghts_deck(tmp_path):
    text, man = _gen(tmp_path, {"limit_damping": True, "gamma_n": 3e4, "mu": 0.2}, engine="liggghts")
    assert "tangential no_history limitForce on" in text
    mu = re.search(r"coefficientFriction peratomtypepair \d+ (.*)$", text, flags=re.MULTILINE).group(1).split()
    assert set(mu) == {"0.2", "0"}
    p = man["approximation"]["pairs"][0]
    assert p["eta_n0"] * (
        4 / 3 * math.pi * man["approximation"]["radius_classes"][0]["r_rep"] ** 3 * 2.0
    ) / 2 == pytest.approx(3e4)


def test_system_and_run_fields_reach_the_deck(tmp_path):
    text, man = _gen(
        tmp_path, {"n_grains": 37, "width": 24.0, "transient_cycles": 3, "average_cycles": 5, "timestep": 2e-5}
    )
    data = (tmp_path / "run" / "initial.data").read_text()
    assert f"{37 + man['container']['n_wall_particles']} atoms" in data
    assert man["container"]["n_grains"] == 37
    assert " xplane -" in text and f"{man['walls']['flat']['xplane'][1]:.10g} ymin" in text
    spc = man["derived"]["steps_per_cycle"]
    runs = [int(m) for m in re.findall(r"^run\s+(\d+)", text, flags=re.MULTILINE)]
    assert runs[1:] == [3 * spc, 5 * spc]
    assert man["timestep"] == pytest.approx(2e-5, rel=0.01) and man["derived"]["timestep_rule"] == "explicit"
    assert re.search(rf"^timestep\s+{man['timestep']:.12g}$", text, flags=re.MULTILINE)


# ------------------------------------------------------------------------------------------------------------
# the time step and the damping terms


def _rates(spec) -> tuple[float, float]:
    """λ_n, λ_t written out again from the docstring of shakerdeck.specification.derived."""
    s, m = spec.system, spec.material
    r = s.radius_min
    mass = (
        (4 / 3 if s.mass_model == "sphere" else 1.0) * math.pi * r ** (3 if s.mass_model == "sphere" else 2) * s.density
    )
    v = max(
        2 * spec.drive.amplitude * 2 * math.pi * spec.drive.frequency,
        math.sqrt(2 * s.gravity * sizes.fill_height(spec)),
    )
    lam = 0.0
    for r_eff, m_eff in ((r / 2, mass / 2), (r, mass)):
        xi = (15 * m_eff * v**2 / (8 * m.y_reduced * math.sqrt(r_eff))) ** 0.4
        lam = max(lam, m.gamma_n * math.sqrt(r_eff * xi) / m_eff)
    spin = (2.5 if s.mass_model == "sphere" else 2.0) if m.rotation else 0.0
    return lam, m.gamma_s * (1 + spin)


@pytest.mark.parametrize(
    "overrides", [{}, {"gamma_n": 1e6}, {"rotation": False, "gamma_s": 1e4}, {"mass_model": "disc"}]
)
def test_damping_rates_and_limits(overrides):
    spec = with_overrides(PAPER, overrides)
    d = derived(spec)
    lam_n, lam_t = _rates(spec)
    assert d["damping_rate_normal"] == pytest.approx(lam_n, rel=1e-12)
    assert d["damping_rate_shear"] == pytest.approx(lam_t, rel=1e-12)
    lam = max(lam_n, lam_t)
    assert d["timestep_limit_damping"] == pytest.approx(2 / lam)
    assert d["timestep"] <= min(d["t_contact_min"] / 25, 2 / lam) * (1 + 1e-12)
    # the reference engine: also the spin relaxation of a grain with six contacts, 6 gamma_s m R^2/I
    m_r2_over_i = 0.0 if not spec.material.rotation else (2.5 if spec.system.mass_model == "sphere" else 2.0)
    lam_ref = max(lam, 6 * spec.material.gamma_s * m_r2_over_i)
    assert d["damping_rate_reference"] == pytest.approx(lam_ref, rel=1e-12)
    assert d["reference_substeps"] == math.ceil(d["timestep"] * lam_ref / 0.07 - 1e-9)
    assert d["timestep"] / d["reference_substeps"] <= 0.07 / lam_ref * (1 + 1e-12)


def test_auto_timestep_follows_the_damping_limit_at_high_gamma_n(tmp_path):
    base = derived(PAPER)
    hi = derived(with_overrides(PAPER, {"gamma_n": 1e6}))
    assert base["timestep_rule"] == "t_c/25" and base["dt_over_tc"] == pytest.approx(1 / 25, rel=1e-3)
    assert hi["timestep_rule"] == "damping limit 2/lambda"
    assert hi["timestep"] <= hi["timestep_limit_damping"] < base["timestep"] / 3
    text, _ = _gen(tmp_path, {"gamma_n": 1e6})
    assert "rule: damping limit 2/lambda" in text
    with pytest.raises(UserError, match=r"\[run\] timestep .* exceeds the damping's stability limit"):
        derived(with_overrides(PAPER, {"gamma_n": 1e6, "timestep": 2e-5}))
    forced = derived(with_overrides(PAPER, {"gamma_n": 1e6, "timestep": 2e-5, "force_timestep": True}))
    assert forced["timestep"] == pytest.approx(2e-5, rel=0.01)
    # the paper's defaults: the reference engine takes eight Gear steps per deck step (a grain's spin held by six
    # contacts relaxes at 15 gamma_s; one contact's sliding at 3.5 gamma_s, the deck's own limit)
    assert base["reference_substeps"] == 8 and base["damping_rate"] == base["damping_rate_shear"] == 3.5e3
    assert base["damping_rate_reference"] == 1.5e4
    explicit = derived(with_overrides(PAPER, {"reference_substeps": 3}))
    assert explicit["reference_substeps"] == 3 and explicit["reference_substeps_rule"] == "explicit"
    with pytest.raises(UserError, match=r"reference_substeps.*must be >= 1"):
        with_overrides(PAPER, {"reference_substeps": 0})
    assert contact.dissipative_constant(1e6, 1e8) == pytest.approx(1e-2)
