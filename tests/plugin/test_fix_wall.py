"""fix wall/hertz/viscoelastic: flat (moving) walls with the contact law of the pair style (eqs. 1-4 with
R_eff = R_i, m_eff = m_i), checked against the pair style with a huge wall particle, restitution theory, energy
conservation, the ymin cut and its argument errors."""

from __future__ import annotations

import math
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from helpers.plugin_cases import lammps_error
from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR

from shakerdeck.model.restitution import epsilon_pade, hertz_contact_time
from shakerdeck.plugins import plugin_path
from shakerdeck.plugins.lammps_runtime import lmp_argv, lmp_env, new_lammps

Y_RED = 1e8  # Y/(1 - nu^2) with nu = 0 (dyn/cm^2)
DENSITY = 2.0
R_WALL = 1e6  # radius (cm) of the wall particle that stands in for a flat wall
AXES = "xyz"


@dataclass(frozen=True)
class Grain:
    """One grain's initial state (cgs); mass 4/3 pi R^3 rho as LAMMPS's `set density`."""

    x: tuple[float, float, float]
    v: tuple[float, float, float]
    omega: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 1.0

    @property
    def mass(self) -> float:
        return 4.0 / 3.0 * math.pi * self.radius**3 * DENSITY


@dataclass(frozen=True)
class Wall:
    """A plane wall: normal along ``axis``, ``side`` 'lo' (grain above it) or 'hi', at ``position`` (cm)."""

    axis: int
    side: str
    position: float

    @property
    def normal(self) -> np.ndarray:
        """Unit normal into the box (towards the grain)."""
        n = np.zeros(3)
        n[self.axis] = 1.0 if self.side == "lo" else -1.0
        return n

    def fix_args(self) -> str:
        lo, hi = (self.position, "NULL") if self.side == "lo" else ("NULL", self.position)
        return f"{AXES[self.axis]}plane {lo!r} {hi!r}"


@dataclass(frozen=True)
class Drive:
    """Sinusoidal drive A sin(2 pi t / T) along ``dim`` (0 = x, 1 = y), phase 0 at step 0."""

    dim: int
    amplitude: float
    period: float

    def displacement(self, t: float) -> float:
        return self.amplitude * math.sin(2 * math.pi * t / self.period)


@dataclass(frozen=True)
class Law:
    """Material of grain-wall contacts: B (s), gamma_s (1/s), mu, limit_damping."""

    b: float = 1e-4
    gamma_s: float = 1e3
    mu: float = 0.5
    limit: bool = False

    def coeffs(self) -> str:
        return f"{Y_RED!r} 0.0 {self.b!r} {self.gamma_s!r} {self.mu!r}"


def box_commands(dim: int, lo: tuple[float, float, float], hi: tuple[float, float, float]) -> list[str]:
    zlo, zhi = (-0.5, 0.5) if dim == 2 else (lo[2], hi[2])
    return [
        "units cgs",
        f"dimension {dim}",
        "atom_style sphere",
        "atom_modify map array sort 0 0.0",
        "boundary f f f" if dim == 3 else "boundary f f p",
        "comm_modify vel yes",
        f"region box block {lo[0]!r} {hi[0]!r} {lo[1]!r} {hi[1]!r} {zlo!r} {zhi!r} units box",
        "create_box 2 box",
    ]


def grain_commands(atom_id: int, g: Grain, atom_type: int = 1) -> list[str]:
    return [
        f"create_atoms {atom_type} single {g.x[0]!r} {g.x[1]!r} {g.x[2]!r} units box",
        f"set atom {atom_id} diameter {2 * g.radius!r}",
        f"set atom {atom_id} density {DENSITY!r}",
        f"set atom {atom_id} vx {g.v[0]!r} vy {g.v[1]!r} vz {g.v[2]!r}",
        f"set atom {atom_id} omega {g.omega[0]!r} {g.omega[1]!r} {g.omega[2]!r}",
    ]


def run_states(lmp, cmds: list[str], steps: int, every: int, n_grains: int = 1) -> np.ndarray:
    """States (samples, grains, 9: x, v, omega) of atoms 1..n_grains every ``every`` steps, step 0 first."""
    lmp.commands_list(cmds)

    def state() -> np.ndarray:
        n = lmp.extract_setting("nlocal")
        ids = np.array(lmp.numpy.extract_atom("id")[:n])
        rows = [int(np.flatnonzero(ids == k + 1)[0]) for k in range(n_grains)]
        cols = [np.array(lmp.numpy.extract_atom(name)[:n])[rows] for name in ("x", "v", "omega")]
        return np.concatenate(cols, axis=1)

    lmp.command("run 0")
    out = [state()]
    for _ in range(steps // every):
        lmp.command(f"run {every} pre no post no")
        out.append(state())
    return np.array(out)


def wall_trajectory(
    dim: int,
    grain: Grain,
    wall: Wall,
    law: Law,
    dt: float,
    steps: int,
    every: int,
    *,
    use_particle: bool,
    drive: Drive | None = None,
    t_touch: float = 0.0,
) -> np.ndarray:
    """The grain's states against ``wall``: a flat fix wall, or (``use_particle``) a particle of radius R_WALL.

    The wall particle's centre lies R_WALL behind the plane, under the point where the grain (and, for a
    tangential drive, the wall) are at time ``t_touch``, so its curvature matters least there.
    """
    n = wall.normal
    centre = np.array(grain.x) + np.array(grain.v) * t_touch  # where the grain touches the plane ...
    centre[wall.axis] = wall.position
    if drive is not None and drive.dim != wall.axis:
        centre[drive.dim] -= drive.displacement(t_touch)  # ... where the wall's point is then ...
    centre -= R_WALL * n  # ... and the particle behind it
    span = 60.0
    lo = [float(min(grain.x[d], centre[d])) - span for d in range(3)]
    hi = [float(max(grain.x[d], centre[d])) + span for d in range(3)]
    cmds = box_commands(dim, tuple(lo), tuple(hi)) + grain_commands(1, grain)
    if use_particle:
        cmds += grain_commands(2, Grain(tuple(float(c) for c in centre), (0.0, 0.0, 0.0), radius=R_WALL), 2)
    style = "pair_style gran/hertz/viscoelastic wall walls wall_mass infinite"
    if law.limit:
        style += " limit_damping"
    cmds += [
        "group grain id 1",
        "group walls type 2",
        style,
        f"pair_coeff * * {law.coeffs()}",
        "neighbor 1.0 nsq",
        "neigh_modify delay 0 every 1 check yes",
        "fix integrate grain nve/sphere",
        f"timestep {dt!r}",
    ]
    if dim == 2:
        cmds.append("fix plane grain enforce2d")
    if use_particle and drive is not None:
        amp = ["NULL", "NULL", "NULL"]
        amp[drive.dim] = repr(drive.amplitude)
        cmds.append(f"fix shake walls move wiggle {' '.join(amp)} {drive.period!r} units box")
    if not use_particle:
        args = wall.fix_args()
        if drive is not None:
            args += f" wiggle {AXES[drive.dim]} {drive.amplitude!r} {drive.period!r}"
        if law.limit:
            args += " limit_damping"
        cmds.append(f"fix flat grain wall/hertz/viscoelastic {law.coeffs()} {args}")
    lmp = new_lammps()
    try:
        states = run_states(lmp, cmds, steps, every, 2 if use_particle else 1)
    finally:
        lmp.close()
    if use_particle:  # the wall particle stayed put or followed the drive
        shift = states[-1, 1, :3] - centre
        if drive is not None:
            shift[drive.dim] -= drive.displacement(steps // every * every * dt)
        assert np.max(np.abs(shift)) < 1e-9 * R_WALL
    return states[:, 0, :]


def contact_dt(grain: Grain, speed: float, per_contact: int = 100) -> float:
    return float(hertz_contact_time(speed, grain.radius, grain.mass, Y_RED)) / per_contact


def assert_same_trajectory(flat: np.ndarray, particle: np.ndarray, grain: Grain, speed: float) -> None:
    """Positions, velocities and R*omega agree to 10 R_i/R_wall of the motion's scale."""
    tol = 10 * grain.radius / R_WALL
    dx = np.max(np.abs(flat[:, :3] - particle[:, :3]))
    travel = np.max(np.abs(flat[:, :3] - flat[0, :3]))
    dv = np.max(np.abs(flat[:, 3:6] - particle[:, 3:6]))
    dw = np.max(np.abs(flat[:, 6:] - particle[:, 6:])) * grain.radius
    print(f"dx {dx:.3e} of {travel:.3e}, dv {dv:.3e}, R dw {dw:.3e} of {speed:.3e}")
    assert dx <= tol * travel
    assert dv <= tol * speed
    assert dw <= tol * speed


def sliding_speed(state: np.ndarray, wall: Wall, radius: float) -> np.ndarray:
    """Tangential velocity of the grain's contact point r - R n relative to a resting wall (eq. 4)."""
    n = wall.normal
    vc = state[3:6] + np.cross(state[6:], -radius * n)
    return vc - np.dot(vc, n) * n


# ---------------------------------------------------------------- against the pair style


HEAD_ON = Grain((0.0, 1.5, 0.0), (0.0, -40.0, 0.0))
OBLIQUE = {
    # (grain, wall, dim): sliding throughout (large tangential speed), and sticking (small one, with spin)
    "sliding-2d": (Grain((0.0, 1.5, 0.0), (300.0, -40.0, 0.0), (0.0, 0.0, 5.0)), Wall(1, "lo", 0.0), 2),
    "sticking-2d": (Grain((0.0, 1.5, 0.0), (2.0, -40.0, 0.0), (0.0, 0.0, 1.5)), Wall(1, "lo", 0.0), 2),
    "sliding-3d": (Grain((8.5, 0.0, 0.0), (40.0, 150.0, -250.0), (3.0, -10.0, 7.0)), Wall(0, "hi", 10.0), 3),
    "sticking-3d": (Grain((8.5, 0.0, 0.0), (40.0, 1.0, -2.0), (0.5, 0.4, -0.6)), Wall(0, "hi", 10.0), 3),
}


def collision_time(grain: Grain, wall: Wall) -> float:
    """Time until the grain first touches the wall (straight flight)."""
    gap = abs(grain.x[wall.axis] - wall.position) - grain.radius
    return gap / abs(grain.v[wall.axis])


def collide(
    grain: Grain, wall: Wall, dim: int, law: Law, *, use_particle: bool, drive: Drive | None = None
) -> np.ndarray:
    v_normal = abs(grain.v[wall.axis])
    dt = contact_dt(grain, v_normal)
    t_touch = collision_time(grain, wall)
    steps = int((t_touch + 3 * hertz_contact_time(v_normal, grain.radius, grain.mass, Y_RED)) / dt)
    return wall_trajectory(
        dim, grain, wall, law, dt, steps, 20, use_particle=use_particle, drive=drive, t_touch=t_touch
    )


def test_head_on_equals_wall_particle() -> None:
    wall = Wall(1, "lo", 0.0)
    flat = collide(HEAD_ON, wall, 2, Law(), use_particle=False)
    ref = collide(HEAD_ON, wall, 2, Law(), use_particle=True)
    assert flat[-1, 4] > 0.3 * 40.0  # it bounced
    assert_same_trajectory(flat, ref, HEAD_ON, 40.0)


@pytest.mark.parametrize("case", sorted(OBLIQUE))
def test_oblique_with_spin_equals_wall_particle(case: str) -> None:
    grain, wall, dim = OBLIQUE[case]
    flat = collide(grain, wall, dim, Law(), use_particle=False)
    ref = collide(grain, wall, dim, Law(), use_particle=True)
    speed = float(np.linalg.norm(grain.v))
    assert_same_trajectory(flat, ref, grain, speed)

    # the regime of eq. (3): the tangential impulse per normal impulse, at most mu (Coulomb, sliding)
    n = wall.normal
    before, after = flat[0], flat[-1]
    dv = after[3:6] - before[3:6]
    normal_change = abs(float(np.dot(dv, n)))
    tangential_change = float(np.linalg.norm(dv - np.dot(dv, n) * n))
    ratio = tangential_change / (Law().mu * normal_change)
    vt0 = np.linalg.norm(sliding_speed(before, wall, grain.radius))
    vt1 = np.linalg.norm(sliding_speed(after, wall, grain.radius))
    print(f"{case}: tangential/(mu normal) impulse {ratio:.4f}, sliding speed {vt0:.3g} -> {vt1:.3g}")
    if case.startswith("sliding"):
        assert ratio == pytest.approx(1.0, abs=0.02)  # Coulomb during (nearly) the whole contact
        assert vt1 > 0.3 * vt0  # still sliding when it leaves
    else:
        assert ratio < 0.5  # viscous: well inside the Coulomb cone
        assert vt1 < 0.05 * vt0  # rolls off the wall: the contact point came to rest


@pytest.mark.parametrize(
    ("wall", "drive", "grain"),
    [
        # side wall moving along its normal meets a grain
        (Wall(0, "lo", 0.0), Drive(0, 1.0, 0.05), Grain((3.5, 10.0, 0.0), (-30.0, 0.0, 0.0), (0.0, 0.0, 2.0))),
        # floor moving in its own plane drags a grain that falls on it
        (Wall(1, "lo", 0.0), Drive(0, 0.5, 0.02), Grain((0.0, 1.6, 0.0), (0.0, -30.0, 0.0))),
    ],
    ids=["normal-drive", "tangential-drive"],
)
def test_moving_wall_equals_wiggled_particle(wall: Wall, drive: Drive, grain: Grain) -> None:
    flat = collide(grain, wall, 2, Law(), use_particle=False, drive=drive)
    ref = collide(grain, wall, 2, Law(), use_particle=True, drive=drive)
    v_drive = drive.amplitude * 2 * math.pi / drive.period
    assert_same_trajectory(flat, ref, grain, v_drive)
    # the drive acted: the grain left with a velocity a wall at rest would not give
    at_rest = collide(grain, wall, 2, Law(), use_particle=False)
    assert np.max(np.abs(flat[-1, 3:6] - at_rest[-1, 3:6])) > 0.05 * v_drive


# ---------------------------------------------------------------- restitution and energy


@pytest.mark.parametrize(("b", "speed"), [(1e-4, 5.0), (1e-4, 50.0), (1e-4, 200.0), (1e-5, 50.0)])
def test_head_on_restitution_matches_pade(b: float, speed: float) -> None:
    """ε = v_out/v_in of a head-on wall collision with limit_damping = the Padé form at R_eff = R_i, m_eff = m_i."""
    grain = Grain((0.0, 1.2, 0.0), (0.0, -speed, 0.0), radius=0.8)
    wall = Wall(1, "lo", 0.0)
    t_c = float(hertz_contact_time(speed, grain.radius, grain.mass, Y_RED))
    dt = t_c / 400
    t_touch = collision_time(grain, wall)
    steps = int((t_touch + 2 * t_c) / dt)

    def epsilon(limit: bool) -> float:
        traj = wall_trajectory(2, grain, wall, Law(b=b, limit=limit), dt, steps, steps, use_particle=False)
        return float(traj[-1, 4] / speed)

    expected = float(epsilon_pade(b, speed, grain.radius, grain.mass, Y_RED))
    # a pair of spheres with half the mass (a wall particle of finite mass) would give a clearly other value
    other = float(epsilon_pade(b, speed, grain.radius, grain.mass / 2, Y_RED))
    eps = epsilon(True)
    print(f"B {b} v {speed}: eps {eps:.5f}, Pade {expected:.5f} (m_eff/2: {other:.5f})")
    assert eps == pytest.approx(expected, abs=5e-4)
    assert abs(other - expected) > 10 * 5e-4
    # the literal eq. (1) attracts at the end of the contact: slightly less restitution
    assert epsilon(False) < eps


def _deepest_and_final(factor: float, v_pass: float) -> tuple[float, float]:
    """Smallest centre distance to a resting flat wall at x = 0 and the final x of an elastic grain (R = 1 cm) fired
    head on at ``factor`` v_pass."""
    speed = factor * v_pass
    grain = Grain((1.5, 0.0, 0.0), (-speed, 0.0, 0.0))
    dt = contact_dt(grain, speed)
    steps = int((0.5 / speed + 3 * 100 * dt) / dt)
    traj = wall_trajectory(
        2, grain, Wall(0, "lo", 0.0), Law(b=0.0, gamma_s=0.0, mu=0.0), dt, steps, 10, use_particle=False
    )
    return float(traj[:, 0].min()), float(traj[-1, 0])


def test_wall_pass_speed() -> None:
    """At v_pass (model.contact.wall_pass_speed) a head-on impact compresses the grain by its radius: the centre
    just reaches the plane; a flat wall turns a grain back up to 2^{5/4} v_pass (ξ_max = 2R) and lets it through
    beyond (the "Lost atoms" of a bed turned gas, run.inprocess.lost_atoms_hint)."""
    from shakerdeck.model.contact import elastic_energy, wall_pass_speed
    from shakerdeck.run.inprocess import FLAT_WALL_PASS

    mass = Grain((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)).mass
    v_pass = float(wall_pass_speed(1.0, mass, Y_RED))
    assert 0.5 * mass * v_pass**2 == pytest.approx(float(elastic_energy(Y_RED, 1.0, 1.0)), rel=1e-12)
    assert v_pass == pytest.approx(math.sqrt(2 * Y_RED / (5 * math.pi * DENSITY)), rel=1e-12)
    below, _ = _deepest_and_final(0.99, v_pass)
    above, _ = _deepest_and_final(1.01, v_pass)
    assert 0.0 < below < 0.02 and -0.02 < above < 0.0  # ξ_max ∝ v^{4/5}: ±0.8 % of R at ±1 % of v
    _, back = _deepest_and_final(0.97 * FLAT_WALL_PASS, v_pass)
    _, through = _deepest_and_final(1.03 * FLAT_WALL_PASS, v_pass)
    assert back > 1.0 and through < -1.0


def test_elastic_walls_conserve_energy() -> None:
    """B = 0, gamma_s = 0: grains bouncing between four planes and off each other keep their total energy."""
    rng = np.random.default_rng(3)
    side, n = 16.0, 8
    grains = [
        Grain(
            (float(2 + 4 * (k % 4)), float(4 + 8 * (k // 4)), 0.0),
            (*(float(c) for c in rng.normal(0, 60, 2)), 0.0),
            (0.0, 0.0, float(rng.normal(0, 10))),
            float(rng.uniform(0.6, 1.4)),
        )
        for k in range(n)
    ]
    m_min = Grain((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), radius=0.6).mass
    dt = float(hertz_contact_time(250.0, 0.3, m_min / 2, Y_RED)) / 100  # shortest grain-grain contact
    law = Law(b=0.0, gamma_s=0.0)
    cmds = box_commands(2, (-1.0, -1.0, 0.0), (side + 1, side + 1, 0.0))
    for k, g in enumerate(grains):
        cmds += grain_commands(k + 1, g)
    cmds += [
        "pair_style gran/hertz/viscoelastic",
        f"pair_coeff * * {law.coeffs()}",
        "neighbor 0.3 bin",
        "fix integrate all nve/sphere",
        "fix plane all enforce2d",
        f"fix flat all wall/hertz/viscoelastic {law.coeffs()} xplane 0.0 {side!r} yplane 0.0 {side!r}",
        "fix_modify flat energy yes",
        f"timestep {dt!r}",
        "thermo_style custom step pe f_flat",
    ]
    lmp = new_lammps()
    try:
        energies, wall_energies = [], []

        def sample(states: np.ndarray) -> None:
            m = np.array([g.mass for g in grains])
            r = np.array([g.radius for g in grains])
            v, w = states[:, 3:6], states[:, 6:]
            kin = 0.5 * np.sum(m * np.sum(v**2, axis=1)) + 0.5 * np.sum(0.4 * m * r**2 * np.sum(w**2, axis=1))
            energies.append(kin + lmp.get_thermo("pe"))
            wall_energies.append(lmp.numpy.extract_fix("flat", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR))

        lmp.commands_list(cmds)
        lmp.command("run 0")
        for k in range(1500):
            lmp.command("run 13 pre no post no")
            n_local = lmp.extract_setting("nlocal")
            ids = np.array(lmp.numpy.extract_atom("id")[:n_local])
            order = np.argsort(ids)
            states = np.concatenate(
                [np.array(lmp.numpy.extract_atom(a)[:n_local])[order] for a in ("x", "v", "omega")], axis=1
            )
            assert np.all(np.abs(states[:, :2] - side / 2) < side / 2), f"a grain left the box at sample {k}"
            sample(states)
    finally:
        lmp.close()
    energies = np.array(energies)
    touching = int(np.sum(np.array(wall_energies) > 0))
    drift = float(np.max(np.abs(energies - energies[0])) / energies[0])
    print(f"energy drift {drift:.2e}, {touching} of {len(energies)} samples with a wall contact")
    assert touching > 20, "the grains must keep hitting the walls"
    assert max(wall_energies) > 1e-3 * energies[0]
    assert drift < 1e-4


# ---------------------------------------------------------------- ymin, restart, MPI


def side_wall_run(grains: list[Grain], fix_args: str, dt: float, steps: int) -> np.ndarray:
    """Final states of grains flying at side walls x = 0 and x = 20 (no pair style, box x in [-20, 40])."""
    cmds = box_commands(2, (-20.0, -20.0, 0.0), (40.0, 40.0, 0.0))
    for k, g in enumerate(grains):
        cmds += grain_commands(k + 1, g)
    cmds += [
        "fix integrate all nve/sphere",
        "fix plane all enforce2d",
        f"timestep {dt!r}",
        f"fix flat all wall/hertz/viscoelastic {Law().coeffs()} xplane 0.0 20.0 {fix_args}",
    ]
    lmp = new_lammps()
    try:
        return run_states(lmp, cmds, steps, steps, len(grains))[-1]
    finally:
        lmp.close()


def test_ymin_lets_low_grains_pass() -> None:
    """Below ymin the side walls do not act (a rough particle wall stands there); above it they do."""
    speed = 30.0
    grains = [
        Grain((3.0, 2.0, 0.0), (-speed, 0.0, 0.0)),  # low, flies into the lo wall's half-space
        Grain((3.0, 9.0, 0.0), (-speed, 0.0, 0.0)),  # high: bounces off the lo wall
        Grain((17.0, 4.9, 0.0), (speed, 0.0, 0.0)),  # low, at the hi wall
        Grain((17.0, 5.1, 0.0), (speed, 0.0, 0.0)),
    ]  # just above ymin: bounces off the hi wall
    dt = contact_dt(grains[0], speed)
    steps = int(0.2 / dt)
    final = side_wall_run(grains, "ymin 5.0", dt, steps)
    for k in (0, 2):  # untouched: same velocity, no spin, now beyond the wall plane
        assert np.array_equal(final[k, 3:], np.array(grains[k].v + grains[k].omega))
        assert final[k, 0] < -grains[k].radius or final[k, 0] > 20.0 + grains[k].radius
    assert final[1, 3] > 0.5 * speed and final[3, 3] < -0.5 * speed
    assert 0.0 < final[1, 0] < 20.0 and 0.0 < final[3, 0] < 20.0


def test_ymin_moves_with_a_vertical_drive() -> None:
    """With wiggle y the cut height is a container coordinate: at its highest (5 + 2) a grain at y = 6 passes."""
    speed, period = 60.0, 0.4
    # both reach the lo wall (contact from x = 1) a quarter period after the start; crossing takes T/12
    grains = [
        Grain((1.0 + speed * period / 4, 6.0, 0.0), (-speed, 0.0, 0.0)),
        Grain((1.0 + speed * period / 4, 8.0, 0.0), (-speed, 0.0, 0.0)),
    ]
    dt = contact_dt(grains[0], speed)
    final = side_wall_run(grains, f"ymin 5.0 wiggle y 2.0 {period!r}", dt, int(0.3 / dt))
    assert np.array_equal(final[0, 3:], np.array(grains[0].v + grains[0].omega))
    assert final[1, 3] > 0.5 * speed
    # without the drive the grain at y = 6 is above the cut and bounces
    still = side_wall_run(grains, "ymin 5.0", dt, int(0.3 / dt))
    assert still[0, 3] > 0.5 * speed


def test_restart_keeps_the_drive_phase(tmp_path: Path) -> None:
    """A fix redefined after read_restart continues the drive's phase from the original definition step."""
    grain = Grain((5.0, 0.999, 0.0), (0.0, 0.0, 0.0))  # rests on the floor that shakes under it
    spectator = Grain((30.0, 30.0, 0.0), (0.0, 0.0, 0.0))  # a second atom: a restarted 1-atom 2D run has dof < 0
    fix = f"fix flat all wall/hertz/viscoelastic {Law().coeffs()} yplane 0.0 NULL wiggle x 0.5 0.05"
    dt = contact_dt(grain, 10.0)
    after = [
        "group grain id 1",
        "fix integrate all nve/sphere",
        "fix plane all enforce2d",
        "fix fall grain gravity 981.0 vector 0 -1 0",
        f"timestep {dt!r}",
        fix,
    ]
    setup = (
        box_commands(2, (-20.0, -20.0, 0.0), (40.0, 40.0, 0.0))
        + grain_commands(1, grain)
        + grain_commands(2, spectator)
        + ["pair_style gran/hertz/viscoelastic", f"pair_coeff * * {Law().coeffs()}", *after]
    )
    half = int(0.035 / dt)  # not a multiple of the period

    lmp = new_lammps()
    try:
        straight = run_states(lmp, setup, 2 * half, half)[:, 0]
    finally:
        lmp.close()
    lmp = new_lammps()
    try:
        run_states(lmp, setup, half, half)
        lmp.command(f"write_restart {tmp_path / 'half.restart'}")
    finally:
        lmp.close()

    def resume(fix_id: str) -> np.ndarray:
        lmp = new_lammps()
        try:
            cmds = [f"read_restart {tmp_path / 'half.restart'}", *after[:-1], after[-1].replace("flat", fix_id)]
            return run_states(lmp, cmds, half, half)[-1, 0]
        finally:
            lmp.close()

    assert abs(straight[-1, 3] - straight[1, 3]) > 1.0  # the floor kept dragging the grain in the second half
    assert straight[-1, 1] < grain.radius  # still in contact
    # the restart's first force evaluation uses the full-step velocity (the run used the half-step one)
    assert np.max(np.abs(resume("flat") - straight[-1])) < 1e-5
    # a fix of another ID does not get the stored phase: it starts the drive anew, a clearly other motion
    assert np.max(np.abs(resume("fresh") - straight[-1])) > 1.0


@pytest.mark.mpi
def test_two_ranks_equal_serial(tmp_path: Path) -> None:
    """Forces, torques and the wall energy of grains touching all four walls: 2 MPI ranks = serial."""
    rng = np.random.default_rng(11)
    lines = [f"plugin load {plugin_path()}", *box_commands(2, (-2.0, -2.0, 0.0), (22.0, 22.0, 0.0))]
    for k in range(40):
        r = float(rng.uniform(0.6, 1.4))
        axis, side = divmod(k, 2)
        axis %= 2
        x = [float(rng.uniform(2, 18)), float(rng.uniform(2, 18)), 0.0]
        x[axis] = r * 0.98 if side == 0 else 20.0 - r * 0.98
        v = (*(float(c) for c in rng.normal(0, 30, 2)), 0.0)
        lines += grain_commands(k + 1, Grain(tuple(x), v, (0.0, 0.0, float(rng.normal(0, 20))), r))
    lines += [
        f"fix flat all wall/hertz/viscoelastic {Law().coeffs()} xplane 0.0 20.0 yplane 0.0 20.0 "
        "ymin 3.0 wiggle x 1.0 0.1 limit_damping",
        "timestep 1e-5",
        "run 7",
        'print "WALL_ENERGY $(f_flat:%.17g)"',
    ]

    def run(ranks: int) -> tuple[np.ndarray, float]:
        out = tmp_path / f"forces.{ranks}.txt"
        deck = tmp_path / f"in.{ranks}"
        deck.write_text(
            "\n".join(
                [*lines, f"write_dump all custom {out} id fx fy fz tqx tqy tqz modify sort id format float %.17g"]
            )
            + "\n"
        )
        proc = subprocess.run(
            [*lmp_argv(ranks), "-in", str(deck), "-log", "none", "-nocite"],
            env=lmp_env(),
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
        assert f"on {ranks} procs" in proc.stdout
        energy = float(proc.stdout.split("WALL_ENERGY ")[1].split()[0])
        return np.loadtxt(out, skiprows=9), energy

    serial, e1 = run(1)
    parallel, e2 = run(2)
    scale = np.max(np.abs(serial[:, 1:4]))
    assert scale > 0 and e1 > 0
    assert np.array_equal(serial[:, 0], parallel[:, 0])
    assert np.max(np.abs(serial[:, 1:] - parallel[:, 1:])) <= 1e-12 * scale
    assert e2 == pytest.approx(e1, rel=1e-12)


# ---------------------------------------------------------------- errors

ERROR_BASE = [
    *box_commands(2, (0.0, 0.0, 0.0), (10.0, 10.0, 0.0)),
    *grain_commands(1, Grain((5.0, 5.0, 0.0), (0.0, 0.0, 0.0))),
]
STYLE = "fix flat all wall/hertz/viscoelastic"
GOOD = "1e8 0 1e-4 1e3 0.5"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ("1e8 0 1e-4 1e3", "needs Y nu B gamma_s mu and at least one of xplane, yplane"),
        (f"{GOOD} limit_damping", "no wall given: add xplane lo hi, yplane lo hi and/or zplane lo hi"),
        ("0 0 1e-4 1e3 0.5 xplane 0 10", "Young modulus Y must be > 0"),
        ("1e8 0.5 1e-4 1e3 0.5 xplane 0 10", "Poisson ratio nu must be in (-1, 0.5)"),
        ("1e8 0 -1e-4 1e3 0.5 xplane 0 10", "damping constant B must be >= 0"),
        ("1e8 0 1e-4 -1e3 0.5 xplane 0 10", "shear damping gamma_s must be >= 0"),
        ("1e8 0 1e-4 1e3 -0.5 xplane 0 10", "friction mu must be >= 0"),
        (f"{GOOD} yplane NULL NULL", "yplane lo and hi are both NULL"),
        (f"{GOOD} xplane 8 2", "xplane lo must be below hi"),
        (f"{GOOD} xplane 0 NULL xplane NULL 10", "xplane given twice"),
        (f"{GOOD} yplane 0 NULL wiggle z 1 0.1", "wiggle dim must be x or y, not 'z'"),
        (f"{GOOD} yplane 0 NULL wiggle x 1 0", "wiggle period must be > 0"),
        (f"{GOOD} yplane 0 NULL ymin 3", "ymin needs xplane walls"),
        (f"{GOOD} xplane 0 10 limitdamping", "unknown keyword 'limitdamping'"),
        (f"{GOOD} xplane 0", "Illegal fix wall/hertz/viscoelastic xplane command: missing argument"),
        (f"{GOOD} xplane 0 10 wiggle x 1", "Illegal fix wall/hertz/viscoelastic wiggle command: missing argument"),
    ],
)
def test_bad_arguments(args: str, message: str) -> None:
    first = lammps_error([*ERROR_BASE, f"{STYLE} {args}"]).strip().splitlines()[0]
    assert first.startswith("ERROR: ") and message in first, first


def test_needs_atom_style_sphere() -> None:
    cmds = [c.replace("atom_style sphere", "atom_style atomic") for c in box_commands(2, (0, 0, 0), (10, 10, 0))]
    cmds += ["create_atoms 1 single 5 5 0 units box", "mass * 1.0", f"{STYLE} {GOOD} xplane 0 10", "run 0"]
    assert "Fix wall/hertz/viscoelastic requires per-atom radius, rmass, omega and torque" in lammps_error(cmds)


def test_lmp_exits_nonzero_with_one_error_line(tmp_path: Path) -> None:
    deck = tmp_path / "in.bad"
    deck.write_text("\n".join([f"plugin load {plugin_path()}", *ERROR_BASE, f"{STYLE} {GOOD} xplane 8 2"]) + "\n")
    proc = subprocess.run(
        [*lmp_argv(1), "-in", str(deck), "-log", "none"], env=lmp_env(), capture_output=True, text=True, timeout=60
    )
    assert proc.returncode != 0
    errors = [line for line in (proc.stdout + proc.stderr).splitlines() if line.startswith("ERROR")]
    assert len(errors) == 1 and "xplane lo must be below hi, got 8 >= 2" in errors[0]
