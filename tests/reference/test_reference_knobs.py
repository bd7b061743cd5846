"""The model's knobs in the reference integrator: rotation off keeps ω = 0, the paper's torques have opposite
signs, a smooth floor lets a grain slide at μ g, Gear steps inside the damping's stability limit, and the
reference agrees with LAMMPS on run directories generated with the knobs."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from helpers.manifests import manifest_view

from shakerdeck.deck import render as deck
from shakerdeck.deck.geometry import build
from shakerdeck.plugins.lammps_runtime import new_lammps
from shakerdeck.reference.contact import contact_force, param_vector
from shakerdeck.reference.integrator import FlatWalls, Simulation, WallDrive, mass_and_inertia
from shakerdeck.reference.rundir import build_simulation, load_plan
from shakerdeck.resources import examples_dir
from shakerdeck.rundir.datafile import read_data
from shakerdeck.specification.schema import load_spec, with_overrides

Y = 1e8
TINY = load_spec(examples_dir() / "tiny.toml")


def _oblique(params: np.ndarray, rotation: bool = True) -> Simulation:
    """Two spheres meeting off-centre in 2D (sliding contact), gravity off."""
    r = np.array([1.0, 0.8])
    m, inertia = mass_and_inertia(r, 2.0, "sphere")
    return Simulation(
        x=np.array([[0.0, 0.0, 0.0], [1.9, 1.0, 0.0]]),
        v=np.array([[30.0, 0.0, 0.0], [-20.0, 0.0, 0.0]]),
        omega=np.zeros((2, 3)),
        radius=r,
        mass=m,
        inertia=inertia,
        is_wall=np.zeros(2, bool),
        params=params,
        dt=1e-6,
        rotation=rotation,
    )


def test_rotation_off_keeps_omega_zero_and_changes_the_rebound():
    on = _oblique(param_vector(Y, 1e-4, 1e3, 0.5, False))
    off = _oblique(param_vector(Y, 1e-4, 1e3, 0.5, False), rotation=False)
    for sim in (on, off):
        sim.run(20000)
    assert np.abs(on.angular_velocities[:, 2]).min() > 1.0
    assert np.all(off.angular_velocities == 0.0)
    # without spin the contact point slides longer: the tangential velocity change differs
    assert abs(off.velocities[0, 1] - on.velocities[0, 1]) > 0.1


def test_paper_torques_have_opposite_signs():
    rng = np.random.default_rng(2)
    n = np.array([0.6, 0.8, 0.0])
    xi, xj = np.zeros(3), 1.79 * n
    vi, vj, wi, wj = (rng.normal(size=3) * 20 for _ in range(4))
    phys = param_vector(Y, 1e-4, 1e3, 0.5, False)
    paper = param_vector(Y, 1e-4, 1e3, 0.5, False, torque="paper")
    f, ti, tj = contact_force(xi, xj, vi, vj, wi, wj, 1.0, 0.8, 8.4, 4.3, phys)
    fp, tip, tjp = contact_force(xi, xj, vi, vj, wi, wj, 1.0, 0.8, 8.4, 4.3, paper)
    assert np.array_equal(f, fp) and np.abs(tj).max() > 0
    np.testing.assert_array_equal(tip, ti)  # M_i = F R_i: the first sphere's physical torque
    np.testing.assert_array_equal(tjp, -tj)  # M_j = -F R_j
    np.testing.assert_allclose(ti / 1.0, tj / 0.8)  # physically both have the same sign
    _, tis, tjs = contact_force(xi, xj, vi, vj, wi, wj, 1.0, 0.8, 8.4, 4.3, paper, i_first=False)
    np.testing.assert_array_equal(tis, -ti)  # j is first: i's torque flips
    np.testing.assert_array_equal(tjs, tj)
    # in a collision the two spins end up opposite (physical: the same sign)
    sims = {k: _oblique(p) for k, p in (("physical", phys), ("paper", paper))}
    for sim in sims.values():
        sim.run(20000)
    w_phys, w_paper = sims["physical"].angular_velocities[:, 2], sims["paper"].angular_velocities[:, 2]
    assert w_phys[0] * w_phys[1] > 0 and w_paper[0] * w_paper[1] < 0


def _slider(walls: FlatWalls | None, floor: tuple[np.ndarray, np.ndarray] | None, steps: int) -> np.ndarray:
    """A non-rotating grain (R = 1) pushed along a floor at 50 cm/s; its (t, x, y, vx) samples."""
    r, m = [1.0], mass_and_inertia(np.array([1.0]), 2.0, "sphere")[0]
    xi0 = (m[0] * 981 / (2 / 3 * Y)) ** (2 / 3)  # resting compression on a flat floor (R_eff = R)
    x, v, rad, wall = [[5.0, 1.0 - xi0, 0.0]], [[50.0, 0.0, 0.0]], r, [False]
    if floor is not None:
        fx, fr = floor
        x = x + [[a, -b, 0.0] for a, b in zip(fx, fr, strict=True)]
        v = v + [[0.0, 0.0, 0.0]] * len(fx)
        rad = rad + list(fr)
        wall = wall + [True] * len(fx)
        x[0][1] = 1.0 + 0.05  # dropped just above the particle floor
    mm, ii = mass_and_inertia(np.array(rad), 2.0, "sphere")
    sim = Simulation(
        x=np.array(x),
        v=np.array(v),
        omega=np.zeros((len(rad), 3)),
        radius=np.array(rad),
        mass=mm,
        inertia=ii,
        is_wall=np.array(wall),
        params=param_vector(Y, 1e-4, 1e3, 0.5, False),
        dt=1e-5,
        gravity=np.array([0.0, -981.0, 0.0]),
        walls=walls,
        rotation=False,
    )
    out = []
    for _ in range(steps // 100):
        sim.run(100)
        out.append((sim.step * sim.dt, sim.positions[0, 0], sim.positions[0, 1], sim.velocities[0, 0]))
    return np.array(out)


def test_smooth_floor_slides_at_mu_g_rough_floor_does_not():
    smooth = _slider(FlatWalls(ylo=0.0), None, 6000)
    t, y, vx = smooth[:, 0], smooth[:, 2], smooth[:, 3]
    moving = vx > 1.0
    slope = np.polyfit(t[moving], vx[moving], 1)[0]
    assert slope == pytest.approx(-0.5 * 981, rel=1e-3)  # Coulomb sliding, rotation off: dv/dt = -mu g
    assert np.ptp(y) < 1e-6  # flat: the grain never leaves the floor
    # a floor of small touching wall particles (radius 0.3): the grain rides over the bumps
    a = 0.3
    fx = np.arange(-5.0, 40.0, 2 * a)
    rough = _slider(None, (fx, np.full(fx.size, a)), 6000)
    assert np.ptp(rough[len(rough) // 4 :, 2]) > 1e-3
    assert rough[-1, 1] < smooth[-1, 1] - 0.2  # and loses more of its speed


def _rolling_slip(dt: float, gamma_s: float) -> float:
    """Largest late sliding speed (cm/s) of a grain rolling on a flat floor: 0 when Gear relaxes the viscous
    shear, a chatter at the Coulomb cap when dt exceeds its stability limit."""
    r = np.array([0.6])
    m, inertia = mass_and_inertia(r, 2.0, "sphere")
    xi0 = (m[0] * 981 / (2 / 3 * Y * math.sqrt(0.6))) ** (2 / 3)
    sim = Simulation(
        x=np.array([[0.0, 0.6 - xi0, 0.0]]),
        v=np.array([[0.3, 0.0, 0.0]]),
        omega=np.zeros((1, 3)),
        radius=r,
        mass=m,
        inertia=inertia,
        is_wall=np.zeros(1, bool),
        params=param_vector(Y, 1e-4, gamma_s, 0.5, False),
        dt=dt,
        gravity=np.array([0.0, -981.0, 0.0]),
        walls=FlatWalls(ylo=0.0),
    )
    slip = []
    for _ in range(200):
        sim.run(max(1, round(1e-4 / dt)))
        slip.append(abs(sim.velocities[0, 0] + 0.6 * sim.angular_velocities[0, 2]))
    return max(slip[100:])


def test_gear_steps_inside_the_damping_limit_relax_the_shear():
    lam = 3.5 * 1e3  # eq. (3)'s viscous rate for a rolling sphere, 3.5 gamma_s
    assert _rolling_slip(0.07 / lam, 1e3) < 1e-10  # the reference engine's limit: clean
    assert _rolling_slip(0.12 / lam, 1e3) > 1e-3  # above it: chatter (why reference_substeps exists)


# ------------------------------------------------------------------------------------------------------------
# run directories with the knobs: LAMMPS (the deck) and the reference (the manifest) agree

KNOB_SETS = [
    {"side": "smooth", "bottom": "smooth", "rotation": False},
    {"torque": "paper", "side_radius": 0.5, "bottom_radius": 1.8},
    {
        "walls.upper": "particles",
        "bottom": "smooth",
        "wall_mass": "own",
        "limit_damping": True,
        "mu": 0.3,
        "gamma_s": 300.0,
    },
    {"mass_model": "disc", "side": "smooth", "amplitude": 3.0},
]
T_END = 0.02  # s: the walls hit the lattice's outer grains a few times; later, chaos amplifies any difference


def _lammps_state(rundir, steps: int, monkeypatch) -> np.ndarray:
    text = (rundir / "in.lammps").read_text()
    lengths = iter(["0", str(steps), "0"])  # no settling: the drive starts at step 0, as below
    text = re.sub(r"^run\s+\d+", lambda _: f"run {next(lengths)}", text, flags=re.MULTILINE)
    monkeypatch.chdir(rundir)
    lmp = new_lammps(load_plugin=False)
    try:
        lmp.commands_string(text)
        n = lmp.extract_setting("nlocal")
        order = np.argsort(np.asarray(lmp.numpy.extract_atom("id")[:n]))
        return np.hstack([np.asarray(lmp.numpy.extract_atom(k)[:n])[order] for k in ("x", "v", "omega")])
    finally:
        lmp.close()


def _difference(tmp_path, monkeypatch, spec, name: str) -> tuple[float, float, np.ndarray]:
    """Largest |v_ref - v_lmp| and R |w_ref - w_lmp| (cm/s) of the grains after T_END, and the reference state."""
    rd = deck.generate(spec, tmp_path / name)
    man = manifest_view(rd)
    steps = round(T_END / man["timestep"])
    lmp = _lammps_state(rd, steps, monkeypatch)
    plan = load_plan(rd)
    sim = build_simulation(plan, read_data(rd / "initial.data"))
    sim.start_shaking(WallDrive(spec.drive.amplitude, spec.drive.frequency, 0, sim.step))
    sim.run(steps * plan["substeps"])
    ref = np.hstack([sim.positions, sim.velocities, sim.angular_velocities])
    g = ~sim.is_wall
    assert build(spec).n_walls == int(np.count_nonzero(sim.is_wall))
    dv = np.abs(ref[g, 3:6] - lmp[g, 3:6]).max()
    dw = np.abs((ref[g, 6:] - lmp[g, 6:]) * sim.radius[g, None]).max()
    if not spec.material.rotation:
        assert np.all(ref[g, 6:] == 0.0) and np.all(lmp[g, 6:] == 0.0)
    return float(dv), float(dw), ref[g]


@pytest.mark.parametrize("knobs", KNOB_SETS, ids=lambda k: ",".join(f"{a}={b}" for a, b in k.items()))
def test_reference_agrees_with_lammps_on_knob_rundirs(tmp_path, monkeypatch, knobs):
    """Both engines from the same run directory: their difference is the integrators' (LAMMPS's velocity
    Verlet is first order with damping), so it shrinks with dt; a knob one engine ignored would not."""
    spec = with_overrides(TINY, {"n_grains": 30, "width": 15.0, **knobs})
    t_c = manifest_view(deck.generate(spec, tmp_path / "probe"))["derived"]["t_contact_min"]
    out = {}
    for div in (50, 200):
        out[div] = _difference(tmp_path, monkeypatch, with_overrides(spec, {"timestep": t_c / div}), f"dt{div}")
    ref = out[200][2]
    speed = np.abs(ref[:, 3:5]).max()
    print(f"{knobs}: |dv|, R|dw| at t_c/50 {out[50][:2]}, at t_c/200 {out[200][:2]} (speeds {speed:.3g} cm/s)")
    assert speed > 20.0  # the walls and the floor acted
    if spec.material.rotation:
        assert np.abs(ref[:, 8]).max() > 1.0
    for k in (0, 1):
        assert out[200][k] < 0.01 * speed
        assert out[200][k] < out[50][k] / 2.5 or out[200][k] < 1e-6 * speed
