"""Flat walls in the reference integrator: the kernel against eqs. (1)-(4) for a plane (R_eff = R_i,
m_eff = m_i, wall spin 0), and whole trajectories against LAMMPS's fix wall/hertz/viscoelastic (moving side
wall above ymin, moving lid and floor, a grain passing under ymin)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import paper_model as pm

from shakerdeck.model import contact as model_contact
from shakerdeck.plugins.lammps_runtime import new_lammps
from shakerdeck.reference.contact import flat_wall_force, param_vector
from shakerdeck.reference.integrator import FlatWalls, Simulation, WallDrive, mass_and_inertia

Y = 1e8
DENSITY = 2.0


def _plane_law(x, v, w, r, m, axis, side, pos, vw, B, gamma_s, mu, limit):
    """Eqs. (1)-(4) for a flat, infinitely heavy, non-spinning wall (the independent paper model): force, torque
    and whether the contact slides."""
    xi = r - side * (x[axis] - pos)
    if xi <= 0 or xi >= 2 * r:
        return np.zeros(3), np.zeros(3), False
    n = [0.0, 0.0, 0.0]
    n[axis] = -side
    grain = pm.Sphere(tuple(x), tuple(v), tuple(w), r, m)
    f, t, slides = pm.wall_forces_3d(
        grain, tuple(n), xi, tuple(vw), pm.Material(y=Y, nu=0.0, b=B, gamma_s=gamma_s, mu=mu), limit
    )
    return np.array(f), np.array(t), slides


def test_wall_kernel_matches_the_plane_law():
    rng = np.random.default_rng(11)
    regimes = set()
    for k in range(80):
        r = rng.uniform(0.5, 1.5)
        m = 4 / 3 * math.pi * r**3 * DENSITY
        axis, side = int(k % 2), (1.0, -1.0)[(k // 2) % 2]
        pos = rng.uniform(-5, 5)
        x = rng.normal(size=3)
        x[axis] = pos + side * (r - rng.uniform(1e-5, 0.05) * r)
        scale = 1e-3 if k % 3 == 0 else 40.0
        v, w, vw = (scale * rng.normal(size=3) for _ in range(3))
        limit = k % 4 == 0
        p = param_vector(Y, 2e-4, 1e3, 0.4, limit)
        f, t = flat_wall_force(x, v, w, r, m, axis, side, pos, p, vw)
        f_m, t_m, slides = _plane_law(x, v, w, r, m, axis, side, pos, vw, 2e-4, 1e3, 0.4, limit)
        xi = r - side * (x[axis] - pos)
        big = Y * math.sqrt(r) * 2 / 3 * xi**1.5  # the elastic force of eq. (1) sets the scale
        assert np.allclose(f, f_m, rtol=0, atol=1e-12 * big)
        assert np.allclose(t, t_m, rtol=0, atol=1e-12 * big * r)
        regimes.add(slides)
    assert regimes == {True, False}  # both branches of eq. (3)


def test_wall_kernel_contact_range_and_wall_mass():
    p_inf = param_vector(Y, 1e-4, 1e3, 0.5, False, "infinite")
    p_own = param_vector(Y, 1e-4, 1e3, 0.5, False, "own")
    z = np.zeros(3)
    v = np.array([0.0, -1e-3, 0.0])  # slow sliding along the wall: viscous branch, gamma_s m_i v_t
    for depth, touching in ((-0.01, False), (0.01, True), (1.99, True), (2.01, False)):
        x = np.array([1.0 - depth, 0.0, 0.0])  # grain of radius 1 against the lower x wall at 0
        f, _ = flat_wall_force(x, v, z, 1.0, 3.0, 0, 1.0, 0.0, p_inf)
        assert (f[0] > 0) == touching and (f[1] != 0) == touching
        if touching:
            assert f[1] == pytest.approx(1e3 * 3.0 * 1e-3, rel=1e-12)  # m_eff = m_i ...
            assert np.array_equal(f, flat_wall_force(x, v, z, 1.0, 3.0, 0, 1.0, 0.0, p_own)[0])  # ... always


# ------------------------------------------------------------------------------------------------------------
# against LAMMPS

A, PERIOD = 2.0, 0.1  # drive x = A sin(2 pi t / T) from step 0
XLO, XHI, YMIN, YLO, YHI = -0.5, 20.5, 5.0, 0.0, 30.0
B, GAMMA_S, MU = 1e-4, 1e3, 0.5
#          x      y      vx      vy     omega_z radius
GRAINS = [
    (3.0, 10.0, -150.0, 20.0, 0.0, 1.0),  # into the moving left wall, above ymin
    (10.0, 27.0, 40.0, 150.0, 30.0, 0.8),  # into the lid, sliding and spinning
    (19.5, 3.0, 150.0, 0.0, 0.0, 0.7),  # through the right plane below ymin: no wall there
    (6.0, 2.0, 30.0, -120.0, -20.0, 1.2),
]  # onto the floor (moving along x)


def _flat_system():
    g = np.array(GRAINS)
    x = np.column_stack([g[:, 0], g[:, 1], np.zeros(len(g))])
    v = np.column_stack([g[:, 2], g[:, 3], np.zeros(len(g))])
    w = np.column_stack([np.zeros((len(g), 2)), g[:, 4]])
    return x, v, w, g[:, 5]


def _reference(dt: float, steps: int, limit: bool, walls: FlatWalls, drive: bool = True) -> np.ndarray:
    x, v, w, r = _flat_system()
    m, inertia = mass_and_inertia(r, DENSITY, "sphere")
    sim = Simulation(
        x=x,
        v=v,
        omega=w,
        radius=r,
        mass=m,
        inertia=inertia,
        is_wall=np.zeros(len(r), bool),
        params=param_vector(Y, B, GAMMA_S, MU, limit),
        dt=dt,
        gravity=np.array([0.0, -981.0, 0.0]),
        walls=walls,
    )
    if drive:
        sim.start_shaking(WallDrive(A, 1.0 / PERIOD, 0, 0))
    sim.run(steps)
    return np.hstack([sim.positions, sim.velocities, sim.angular_velocities])


def _lammps(dt: float, steps: int, limit: bool) -> np.ndarray:
    x, v, w, r = (a.tolist() for a in _flat_system())
    lmp = new_lammps()
    try:
        cmds = [
            "units cgs",
            "dimension 2",
            "atom_style sphere",
            "atom_modify map array sort 0 0.0",
            "boundary f f p",
            "comm_modify vel yes",
            "region box block -40 60 -40 60 -0.5 0.5 units box",
            "create_box 2 box",
        ]
        for k in range(len(r)):
            cmds += [
                f"create_atoms 1 single {x[k][0]!r} {x[k][1]!r} 0.0 units box",
                f"set atom {k + 1} diameter {2 * r[k]!r}",
                f"set atom {k + 1} density {DENSITY!r}",
                f"set atom {k + 1} vx {v[k][0]!r} vy {v[k][1]!r} vz 0.0",
                f"set atom {k + 1} omega 0.0 0.0 {w[k][2]!r}",
            ]
        lim = " limit_damping" if limit else ""
        cmds += [
            "group grains type 1",
            f"pair_style gran/hertz/viscoelastic{lim}",
            f"pair_coeff * * {Y!r} 0.0 {B!r} {GAMMA_S!r} {MU!r}",
            "neighbor 0.5 bin",
            "fix integrate grains nve/sphere",
            "fix gravity grains gravity 981.0 vector 0 -1 0",
            "fix planar grains enforce2d",
            f"timestep {dt!r}",
            f"fix flat grains wall/hertz/viscoelastic {Y!r} 0.0 {B!r} {GAMMA_S!r} {MU!r}{lim} "
            f"xplane {XLO!r} {XHI!r} ymin {YMIN!r} yplane {YLO!r} {YHI!r} wiggle x {A!r} {PERIOD!r}",
            f"run {steps}",
        ]
        lmp.commands_list(cmds)
        ids = np.asarray(lmp.numpy.extract_atom("id")[: len(r)]) - 1
        out = np.empty((len(r), 9))
        for c, name in enumerate(("x", "v", "omega")):
            out[ids, 3 * c : 3 * c + 3] = np.asarray(lmp.numpy.extract_atom(name)[: len(r)])
        return out
    finally:
        lmp.close()


@pytest.mark.parametrize("limit", [False, True])
def test_trajectories_agree_with_lammps_fix(limit):
    r = np.array(GRAINS)[:, 5]
    m = 4 / 3 * math.pi * r.min() ** 3 * DENSITY
    t_c = float(model_contact.hertz_contact_time(300.0, r.min(), m, Y))
    dt = t_c / 200
    steps = round(0.03 / dt)
    walls = FlatWalls(xlo=XLO, xhi=XHI, ylo=YLO, yhi=YHI, ymin=YMIN)
    ref = _reference(dt, steps, limit, walls)
    lmp = _lammps(dt, steps, limit)
    _, _, w0, _ = _flat_system()
    # every contact happened as designed: the left wall, lid and floor turned their grains around ...
    assert ref[0, 3] > 0 and ref[1, 4] < 0 and ref[3, 4] > 0
    assert abs(ref[1, 8] - w0[1, 2]) > 5 and abs(ref[3, 8] - w0[3, 2]) > 5  # ... with shear and spin
    assert ref[2, 0] > XHI + A + r[2] and ref[2, 3] == pytest.approx(150.0)  # under ymin: no wall at all
    dx = np.abs(ref[:, :3] - lmp[:, :3]).max()
    dv = np.abs(ref[:, 3:6] - lmp[:, 3:6]).max()
    dw = np.abs((ref[:, 6:] - lmp[:, 6:]) * r[:, None]).max()
    print(f"dx {dx:.2e} cm, dv {dv:.2e} cm/s, R dw {dw:.2e} cm/s")
    assert dx < 5e-4 and dv < 0.07 and dw < 0.05  # of speeds ~150 cm/s: Verlet vs Gear at t_c/200 (~5x measured)
    # the walls' drive matters far beyond that tolerance: walls at rest give another outcome
    rest = _reference(dt, steps, limit, walls, drive=False)
    assert np.abs(rest[:, 3:6] - lmp[:, 3:6]).max() > 300 * 0.07
