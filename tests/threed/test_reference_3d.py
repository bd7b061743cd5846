"""The reference integrator in 3D: vector spins, front and back plates, periodic z (issue 28).

Against the restitution theory (``model/restitution.py``), against LAMMPS with the plugin (the same systems in
both engines), and against conservation laws where nothing dissipates them: energy without damping, momentum
and angular momentum of an isolated cluster with every force on.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from shakerdeck.reference.contact import param_vector
from shakerdeck.reference.integrator import FlatWalls, Simulation, mass_and_inertia
from shakerdeck.reference.neighbors import build_pairs, build_pairs_z
from shakerdeck.specification.derived import gear_substeps
from shakerdeck.validation import threed

pytestmark = pytest.mark.integration

TOL_EPS = 2e-4  # ε at t_c/2000: both engines within ~1e-5 of the Padé form (suite.TOL_EPS)


@pytest.mark.parametrize("gamma_n,v_n", [(1e3, 10.0), (1e4, 10.0), (1e4, 251.3)])
def test_head_on_3d_is_the_restitution_theory(gamma_n: float, v_n: float) -> None:
    theory = threed.collision_theory(gamma_n, v_n)
    res = {
        e: threed.collision_3d(e, gamma_n, v_n, v_t=0.0, spins=((0, 0, 0), (0, 0, 0))) for e in ("reference", "lammps")
    }
    for b in res.values():
        assert abs(b.epsilon - theory) <= TOL_EPS * theory, (b.engine, b.epsilon, theory)
        # a head-on contact along a skew normal: the velocities stay on that line, no spin appears
        for v in b.v_after:
            assert np.linalg.norm(v - (v @ threed.NORMAL) * threed.NORMAL) <= 1e-9 * np.linalg.norm(v)
        assert np.abs(b.omega_after).max() < 1e-20  # round-off of the tangential part only
    assert abs(res["reference"].epsilon - res["lammps"].epsilon) <= TOL_EPS * theory


def _angular_momentum(x: np.ndarray, v: np.ndarray, w: np.ndarray, m: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    return np.sum(m[:, None] * np.cross(x, v), axis=0) + np.sum(inertia[:, None] * w, axis=0)


def test_oblique_3d_spins_agree_with_lammps_and_conserve_angular_momentum() -> None:
    spins = ((3.0, -7.0, 5.0), (-4.0, 2.0, 6.0))
    ref = threed.collision_3d("reference", spins=spins)
    lmp = threed.collision_3d("lammps", spins=spins)
    # the shear force turned every component of both spins (nothing stays as it was)
    assert np.all(np.abs(ref.omega_after - np.array(spins)) > 0.05)
    v_scale, w_scale = np.abs(ref.v_after).max(), np.abs(ref.omega_after).max()
    np.testing.assert_allclose(lmp.v_after, ref.v_after, rtol=0, atol=1e-4 * v_scale)
    np.testing.assert_allclose(lmp.omega_after, ref.omega_after, rtol=0, atol=1e-4 * w_scale)
    # the same collision in the reference directly: L = Σ m x × v + I ω before and after (about the origin).
    # The model's torque arms are the radii, not the distances to the contact point, so L changes by
    # ∫ ξ n × F_S dt: a fraction ~ ξ/R of the angular impulses the spins exchange (measured 2e-3); the paper's
    # printed torques, or a wrong sign, make it O(1)
    s = threed.collision_system(1e4, 50.0, 10.0, spins=spins)
    m, inertia = mass_and_inertia(s.radius, 2.0, "sphere")
    sim = Simulation(
        x=s.x,
        v=s.v,
        omega=s.omega,
        radius=s.radius,
        mass=m,
        inertia=inertia,
        is_wall=s.is_wall,
        params=param_vector(1e8, s.B, s.gamma_s, s.mu, True),
        dt=s.dt,
        skin=s.skin,
    )
    before = _angular_momentum(sim.positions, sim.velocities, sim.angular_velocities, m, inertia)
    p0 = np.sum(m[:, None] * sim.velocities, axis=0)
    sim.run(3 * threed.STEPS_PER_CONTACT)
    after = _angular_momentum(sim.positions, sim.velocities, sim.angular_velocities, m, inertia)
    exchanged = float(np.sum(inertia[:, None] * np.abs(sim.angular_velocities - s.omega)))
    assert np.linalg.norm(after - before) <= 0.01 * exchanged
    np.testing.assert_allclose(np.sum(m[:, None] * sim.velocities, axis=0), p0, atol=1e-11 * np.abs(m * 50).sum())


def test_grain_on_the_front_plate() -> None:
    theory = threed.collision_theory(1e4, 50.0, (1.0, 1.0), plate=True)
    ref, lmp = threed.plate_collision("reference"), threed.plate_collision("lammps")
    for b in (ref, lmp):
        assert abs(b.epsilon - theory) <= TOL_EPS * theory, (b.engine, b.epsilon, theory)
        assert b.omega_after[0, 2] == 5.0 * 0 + 8.0  # the plate's normal is z: nothing turns ω_z
        assert b.v_after[0, 2] > 0.0  # bounced back into the slab
    # friction with the plate slowed the sliding and turned the spin about x and y
    assert np.all(np.abs(ref.omega_after[0, :2] - np.array([5.0, -3.0])) > 1.0)
    np.testing.assert_allclose(lmp.v_after, ref.v_after, rtol=0, atol=1e-4 * np.abs(ref.v_after).max())
    np.testing.assert_allclose(lmp.omega_after, ref.omega_after, rtol=0, atol=1e-4 * np.abs(ref.omega_after).max())


def test_held_grain_relaxes_its_vector_spin() -> None:
    # small step: the reference's decay rate is the theory's (2/3) 12 γ_s m R²/I, the axis never turns
    fine = threed.held_grain_3d("reference", 1e-6)
    assert fine["rate"] == pytest.approx(fine["rate_theory"], rel=1e-4)
    assert fine["angle"] < 1e-6
    # the paper's deck step: both engines relax it (the reference with the 3D sub-step rule)
    for e in ("reference", "lammps"):
        res = threed.held_grain_3d(e, 3.3670033670033675e-05)
        assert res["ratio"] < 1e-3 and res["angle"] < 1e-6, (e, res)


def test_substep_rule_counts_eight_contacts_in_3d() -> None:
    dt = 3.3670033670033675e-05
    assert gear_substeps(dt, 1e3, "sphere", dimension=2) == 8
    # λ_ref = 8 γ_s m R²/I = 2e4 /s: 0.07/λ_ref = 3.5e-6 s per Gear step
    assert gear_substeps(dt, 1e3, "sphere", dimension=3) == math.ceil(dt * 2e4 / 0.07)


@pytest.mark.parametrize("front", ["smooth", "periodic"])
def test_few_grains_between_plates_agree_with_lammps(front: str) -> None:
    ref, lmp = threed.few_grains("reference", front, 0.05), threed.few_grains("lammps", front, 0.05)
    d = ref["x"] - lmp["x"]
    if front == "periodic":
        d[:, 2] -= 6.0 * np.round(d[:, 2] / 6.0)
    assert np.abs(d).max() < 1e-3  # cm after 50 ms (measured 2-3e-4: Gear against velocity Verlet at t_c/50)
    w_scale = np.abs(ref["omega"]).max()
    assert w_scale > 10.0 and np.abs(ref["omega"] - lmp["omega"]).max() < 2e-3 * w_scale
    # the grains met the plates or their images: the other front gives other paths
    other = threed.few_grains("reference", "periodic" if front == "smooth" else "smooth", 0.05)
    assert np.abs(other["x"] - ref["x"]).max() > 0.1


def test_periodic_pairs_are_the_pairs_of_an_unfolded_box() -> None:
    rng = np.random.default_rng(5)
    n, period, skin = 60, 6.0, 0.2
    radius = rng.uniform(0.6, 1.4, n)
    x = np.column_stack([rng.uniform(0, 12, n), rng.uniform(0, 12, n), rng.uniform(0, period, n)])
    is_wall = rng.random(n) < 0.3
    # unwrapped positions: whole periods added to some atoms change nothing but the shifts
    xu = x.copy()
    xu[:, 2] += period * rng.integers(-3, 4, n)
    pi, pj, pz = build_pairs_z(xu, radius, is_wall, skin, period)
    found = {(int(i), int(j), round(float(xu[j, 2] + s - xu[i, 2]), 9)) for i, j, s in zip(pi, pj, pz, strict=True)}
    # the brute-force answer: three copies of the box stacked along z, pairs of a central atom
    expect = set()
    for i in range(n):
        if is_wall[i]:
            continue
        for j in range(n):
            for k in (-1, 0, 1):
                if j == i or (not is_wall[j] and j < i):
                    continue
                dz = x[j, 2] + k * period - x[i, 2]
                r = math.dist(x[i, :2], x[j, :2]) ** 2 + dz**2
                if r < (radius[i] + radius[j] + skin) ** 2:
                    expect.add((i, j, round(dz, 9)))
    assert found == expect and len(found) > 20
    assert np.array_equal(build_pairs_z(x, radius, is_wall, skin, 0.0)[0], build_pairs(x, radius, is_wall, skin)[0])


def _random_cluster(n: int, seed: int, box: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    side = math.ceil(n ** (1 / 3))
    cells = np.array([(i, j, k) for i in range(side) for j in range(side) for k in range(side)])[:n]
    x = (cells + 0.5) * (box / side) + rng.uniform(-0.1, 0.1, (n, 3))
    radius = rng.uniform(0.6, 0.45 * box / side, n)
    return x, radius, rng.normal(0, 30.0, (n, 3)), rng.normal(0, 20.0, (n, 3))


def test_energy_is_conserved_without_damping_in_a_periodic_slab() -> None:
    # elastic Hertz contacts only (B = 0, no shear), flat side walls, floor and lid, z periodic
    x, radius, v, w = _random_cluster(27, 2, 9.0)
    m, inertia = mass_and_inertia(radius, 2.0, "sphere")
    walls = FlatWalls(xlo=0.0, xhi=9.0, ylo=0.0, yhi=9.0)
    sim = Simulation(
        x=x,
        v=v,
        omega=w,
        radius=radius,
        mass=m,
        inertia=inertia,
        is_wall=np.zeros(len(m), bool),
        params=param_vector(1e8, 0.0, 0.0, 0.5, False),
        dt=2e-6,
        skin=0.2,
        walls=walls,
        period_z=9.0,
    )

    def energy() -> float:
        return sim.kinetic_energy() + sim.elastic_energy() + sim.wall_elastic_energy()

    e0, pz0 = energy(), float(np.sum(m * sim.velocities[:, 2]))
    sim.run(25_000)  # 50 ms: every grain has met others, the walls and the images across z
    z = sim.positions[:, 2]
    assert np.any(z < 0.0) or np.any(z > 9.0)  # some crossed the periodic boundary
    assert abs(energy() - e0) <= 1e-5 * e0
    # no force along z but the grains' own (the walls' normals are x and y, no shear): P_z kept to round-off
    assert abs(float(np.sum(m * sim.velocities[:, 2])) - pz0) <= 1e-10 * float(np.sum(m[:, None] * np.abs(v)))
    assert np.all(sim.angular_velocities == w)  # nothing exerts a torque without shear


def test_momenta_of_an_isolated_cluster_are_conserved_with_every_force_on() -> None:
    x, radius, v, w = _random_cluster(20, 3, 6.0)
    v -= v.mean(axis=0)
    m, inertia = mass_and_inertia(radius, 2.0, "sphere")
    sim = Simulation(
        x=x,
        v=v,
        omega=w,
        radius=radius,
        mass=m,
        inertia=inertia,
        is_wall=np.zeros(len(m), bool),
        params=param_vector(1e8, 1e-4, 1e3, 0.5, False),
        dt=2e-6,
        skin=0.2,
    )
    p0 = np.sum(m[:, None] * sim.velocities, axis=0)
    l0 = _angular_momentum(sim.positions, sim.velocities, sim.angular_velocities, m, inertia)
    e0 = sim.kinetic_energy()
    sim.run(10_000)
    assert sim.kinetic_energy() < 0.9 * e0  # the collisions dissipated
    np.testing.assert_allclose(np.sum(m[:, None] * sim.velocities, axis=0), p0, atol=1e-10 * float(np.sum(m * 30)))
    # L changes only by the model's ∫ ξ n × F_S dt (torque arms = radii): below 1 % of the angular impulses
    # exchanged (measured 0.36 %; with the paper's printed torques 6 %)
    exchanged = float(np.sum(inertia[:, None] * np.abs(sim.angular_velocities - w)))
    change = np.linalg.norm(_angular_momentum(sim.positions, sim.velocities, sim.angular_velocities, m, inertia) - l0)
    assert exchanged > 100.0 and change <= 0.01 * exchanged


def test_a_periodic_slab_resumes_bit_identically() -> None:
    s = threed.few_grains_system("periodic")
    m, inertia = mass_and_inertia(s.radius, 2.0, "sphere")

    def make() -> Simulation:
        return Simulation(
            x=s.x,
            v=s.v,
            omega=s.omega,
            radius=s.radius,
            mass=m,
            inertia=inertia,
            is_wall=s.is_wall,
            params=param_vector(1e8, s.B, s.gamma_s, s.mu, False),
            dt=s.dt / 10,
            gravity=np.array([0.0, -981.0, 0.0]),
            skin=s.skin,
            walls=s.walls,
            period_z=s.period_z,
        )

    whole = make()
    whole.run(20000)
    first = make()
    first.run(7000)
    rest = make()
    rest.restore(first.state())
    rest.run(13000)
    assert np.array_equal(rest.positions, whole.positions) and np.array_equal(
        rest.angular_velocities, whole.angular_velocities
    )
    z = whole.positions[:, 2]
    assert whole.builds > 1 and np.any((z < 0.0) | (z >= 6.0))  # grains crossed the periodic boundary
