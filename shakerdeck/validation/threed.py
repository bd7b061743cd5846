"""Three-dimensional cross-checks of the two engines: spheres with vector spins, front and back plates, periodic z.

* :func:`collision_3d`: two grains meeting along a normal that is no coordinate axis, with tangential velocity
  and spins about all three axes (ε along the normal against the restitution theory; velocities and spin vectors
  after the contact, engine against engine);
* :func:`plate_collision`: a grain thrown at the front plate z = 0 (the flat walls' ``zplane``, R_eff = R,
  m_eff = m), sliding and spinning: ε against the theory, velocities and spins after, engine against engine;
* :func:`held_grain_3d`: a grain held by the 12 fixed partners at the vertices of an icosahedron, spinning about
  a tilted axis: its spin relaxes at λ = (2/3) z γ_s m R²/I (each contact's viscous shear exerts
  −γ_s m R² (ω − (ω·n) n), and Σ n nᵀ = z/3 for the icosahedron's vertices);
* :func:`few_grains`: a handful of grains falling from rest between the plates of a small 3D box (flat floor and
  side walls, front and back plates or a periodic z) for a few ms: where they are, in either engine.

cgs units; the systems are :class:`~shakerdeck.validation.small_system.SmallSystem`\\ s run by either engine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shakerdeck.model import contact, restitution
from shakerdeck.reference.integrator import FlatWalls, mass_and_inertia
from shakerdeck.validation.small_system import SmallSystem, open_engine, run_checked

GAP = 1e-7  # initial surface gap (cm)
NORMAL = np.array([2.0, -1.0, 2.0]) / 3.0  # the two grains' line of centres (a unit vector)
STEPS_PER_CONTACT = 2000


@dataclass
class Bounce:
    """What one engine measured in a 3D collision: ε along the normal, velocities (cm/s) and spins (rad/s) of the
    grains after the contact (rows: the particles of the system)."""

    engine: str
    epsilon: float
    v_after: np.ndarray
    omega_after: np.ndarray


def _sphere(radius: float, density: float = 2.0) -> tuple[float, float]:
    m, inertia = mass_and_inertia(np.array([radius]), density, "sphere")
    return float(m[0]), float(inertia[0])


def collision_system(
    gamma_n: float,
    v_n: float,
    v_t: float = 0.0,
    radii: tuple[float, float] = (1.0, 1.3),
    spins: tuple[tuple[float, float, float], ...] = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
    limit_damping: bool = True,
) -> SmallSystem:
    """Two grains a hair apart along :data:`NORMAL`, approaching at ``v_n`` with a relative tangential velocity
    ``v_t`` (cm/s) along a direction perpendicular to it (centre-of-mass frame), spins ``spins`` (rad/s)."""
    r0, r1 = radii
    m0, _ = _sphere(r0)
    m1, _ = _sphere(r1)
    t = np.cross(NORMAL, [0.0, 0.0, 1.0])
    t /= np.linalg.norm(t)
    vrel = v_n * NORMAL + v_t * t  # v_0 − v_1
    x = np.array([[0.0, 0.0, 0.0], (r0 + r1 + GAP) * NORMAL])
    v = np.array([vrel * m1 / (m0 + m1), -vrel * m0 / (m0 + m1)])
    meff = m0 * m1 / (m0 + m1)
    t_c = float(contact.hertz_contact_time(v_n, contact.effective_radius(r0, r1), meff, 1e8))
    return SmallSystem(
        x=x,
        v=v,
        omega=np.array(spins, float),
        radius=np.array(radii, float),
        is_wall=np.zeros(2, bool),
        dt=t_c / STEPS_PER_CONTACT,
        B=gamma_n / 1e8,
        limit_damping=limit_damping,
        dimension=3,
        skin=0.1 * min(radii),
    )


def collision_theory(gamma_n: float, v_n: float, radii: tuple[float, float] = (1.0, 1.3), plate: bool = False) -> float:
    """ε of the Padé form (contact ends when the force vanishes) for two grains, or a grain on the plate."""
    if plate:
        m, _ = _sphere(radii[0])
        return float(restitution.epsilon_pade(gamma_n / 1e8, v_n, radii[0], m, 1e8))
    m0, _ = _sphere(radii[0])
    m1, _ = _sphere(radii[1])
    return float(
        restitution.epsilon_pade(gamma_n / 1e8, v_n, contact.effective_radius(*radii), m0 * m1 / (m0 + m1), 1e8)
    )


def _bounce(
    system: SmallSystem, engine: str, apart, normal_speed, fault: dict[str, float] | None, max_steps: int
) -> Bounce:
    runner = open_engine(system, engine, fault)
    try:
        u0 = normal_speed(runner.velocities)
        touched, chunk = False, STEPS_PER_CONTACT // 40
        while True:
            runner.run(chunk)
            if not apart(runner.positions):
                touched = True
            elif touched:
                break
            if runner.step > max_steps:
                raise RuntimeError(f"{engine}: the 3D collision did not end within {max_steps} steps")
        v, w = runner.velocities, runner.angular_velocities
    finally:
        runner.close()
    return Bounce(engine, float(-normal_speed(v) / u0), v, w)


def collision_3d(
    engine: str,
    gamma_n: float = 1e4,
    v_n: float = 50.0,
    v_t: float = 10.0,
    radii: tuple[float, float] = (1.0, 1.3),
    spins: tuple[tuple[float, float, float], ...] = ((3.0, -7.0, 5.0), (-4.0, 2.0, 6.0)),
    fault: dict[str, float] | None = None,
) -> Bounce:
    """Run the two-grain collision of :func:`collision_system` in ``engine`` until the grains are apart."""
    s = collision_system(gamma_n, v_n, v_t, radii, spins)
    rsum = sum(radii)

    def apart(x: np.ndarray) -> bool:
        return bool(np.linalg.norm(x[1] - x[0]) >= rsum)

    def normal_speed(v: np.ndarray) -> float:  # approach speed along the initial normal
        return float((v[0] - v[1]) @ NORMAL)

    return _bounce(s, engine, apart, normal_speed, fault, 20 * STEPS_PER_CONTACT)


def plate_system(
    gamma_n: float,
    v_n: float,
    v_t: tuple[float, float] = (20.0, -10.0),
    spin: tuple[float, float, float] = (5.0, -3.0, 8.0),
    radius: float = 1.0,
) -> SmallSystem:
    """A grain a hair above the front plate z = 0 moving towards it at ``v_n`` with tangential (v_x, v_y)."""
    m, _ = _sphere(radius)
    t_c = float(contact.hertz_contact_time(v_n, radius, m, 1e8))
    return SmallSystem(
        x=np.array([[0.0, 0.0, radius + GAP]]),
        v=np.array([[v_t[0], v_t[1], -v_n]]),
        omega=np.array([spin]),
        radius=np.array([radius]),
        is_wall=np.array([False]),
        dt=t_c / STEPS_PER_CONTACT,
        B=gamma_n / 1e8,
        limit_damping=True,
        dimension=3,
        walls=FlatWalls(zlo=0.0),
        skin=0.1 * radius,
    )


def plate_collision(
    engine: str,
    gamma_n: float = 1e4,
    v_n: float = 50.0,
    v_t: tuple[float, float] = (20.0, -10.0),
    spin: tuple[float, float, float] = (5.0, -3.0, 8.0),
    fault: dict[str, float] | None = None,
) -> Bounce:
    """Run the grain of :func:`plate_system` into the plate in ``engine`` until it has left it."""
    s = plate_system(gamma_n, v_n, v_t, spin)

    def apart(x: np.ndarray) -> bool:
        return bool(x[0, 2] >= 1.0)

    def normal_speed(v: np.ndarray) -> float:
        return float(-v[0, 2])

    return _bounce(s, engine, apart, normal_speed, fault, 20 * STEPS_PER_CONTACT)


def icosahedron() -> np.ndarray:
    """The 12 unit vectors to the vertices of a regular icosahedron (Σ n nᵀ = 4 · identity)."""
    g = (1.0 + math.sqrt(5.0)) / 2.0
    v = []
    for a in (-1.0, 1.0):
        for b in (-g, g):
            v += [(0.0, a, b), (a, b, 0.0), (b, 0.0, a)]
    out = np.array(v)
    return out / np.linalg.norm(out, axis=1, keepdims=True)


HELD_RADIUS, HELD_OVERLAP = 1.0, 0.01  # cm
HELD_AXIS = np.array([1.0, 2.0, 2.0]) / 3.0


def held_rate_3d(gamma_s: float = 1e3) -> float:
    """λ (1/s) of :func:`held_grain_3d`: (2/3) · 12 · γ_s · m R²/I = 8 γ_s · 5/2."""
    return 2.0 / 3.0 * 12.0 * gamma_s * 2.5


def held_grain_3d(
    engine: str, dt: float, omega0: float = 0.1, fault: dict[str, float] | None = None
) -> dict[str, float]:
    """Relax the spin (about :data:`HELD_AXIS`) of a grain held by 12 fixed partners for 12/λ at step ``dt``.

    Returns the ratio |ω(end)|/|ω(0)|, the largest angle (rad) between ω and its initial axis, the fitted and
    the theoretical rate (1/s).
    """
    d = 2.0 * HELD_RADIUS - HELD_OVERLAP
    x = np.vstack([np.zeros(3), d * icosahedron()])
    n = len(x)
    omega = np.zeros((n, 3))
    omega[0] = omega0 * HELD_AXIS
    s = SmallSystem(
        x=x,
        v=np.zeros((n, 3)),
        omega=omega,
        radius=np.full(n, HELD_RADIUS),
        is_wall=np.arange(n) > 0,
        dt=dt,
        dimension=3,
    )
    rate = held_rate_3d(s.gamma_s)
    nsteps = max(10, math.ceil(12.0 / (rate * dt)))
    runner = open_engine(s, engine, fault)
    w = []
    try:
        for _ in range(nsteps + 1):
            w.append(runner.angular_velocities[0])
            runner.run(1)
    finally:
        runner.close()
    spins = np.array(w)
    size = np.linalg.norm(spins, axis=1)
    cosang = np.clip((spins @ HELD_AXIS)[size > 0] / size[size > 0], -1.0, 1.0)
    t = np.arange(len(spins)) * dt
    use = (t > 2.0 / rate) & (t < 8.0 / rate) & (size > 0)
    fitted = -float(np.polyfit(t[use], np.log(size[use]), 1)[0]) if use.sum() >= 3 else math.nan
    return {
        "ratio": float(size[-1] / size[0]),
        "angle": float(np.max(np.arccos(cosang))),
        "rate": fitted,
        "rate_theory": rate,
    }


def few_grains_system(
    front: str = "smooth", n: int = 6, seed: int = 3, depth: float = 6.0, speed: float = 40.0
) -> SmallSystem:
    """``n`` grains (radii in [0.6, 1.4]) spread over a 3D box 10 cm wide, ``depth`` deep, above a flat floor
    y = 0 between flat side walls, thrown with random velocities of up to ``speed`` cm/s along each axis (half
    of them towards a plate) and random spins; ``front`` "smooth": plates z = 0 and z = depth, "periodic": z
    periodic. Paper material (γ_n = 1e4), gravity, time step t_c/50 of the fastest contact (v = 100 cm/s)."""
    rng = np.random.default_rng(seed)
    radius = rng.uniform(0.6, 1.4, n)
    # one grain per cell of a 3 x k grid in x, y, near a plate (or the periodic boundary): no initial overlap
    cols = 3
    x = np.array(
        [
            [
                1.7 + 3.3 * (i % cols),
                1.5 + 3.0 * (i // cols) + rng.uniform(0, 0.5),
                radius[i] + 0.1 if i % 2 == 0 else depth - radius[i] - 0.1,
            ]
            for i in range(n)
        ]
    )
    v = rng.uniform(-speed, speed, (n, 3))
    v[:, 2] = np.where(np.arange(n) % 2 == 0, -1.0, 1.0) * np.abs(v[:, 2])
    omega = rng.uniform(-20.0, 20.0, (n, 3))
    if front not in ("smooth", "periodic"):
        raise ValueError(f"front must be smooth or periodic, not {front!r}")
    walls = FlatWalls(
        xlo=0.0, xhi=10.0, ylo=0.0, zlo=0.0 if front == "smooth" else None, zhi=depth if front == "smooth" else None
    )
    m, _ = _sphere(0.6)
    t_c = float(contact.hertz_contact_time(100.0, 0.3, m / 2.0, 1e8))
    return SmallSystem(
        x=x,
        v=v,
        omega=omega,
        radius=radius,
        is_wall=np.zeros(n, bool),
        dt=t_c / 50.0,
        gravity=981.0,
        dimension=3,
        walls=walls,
        period_z=depth if front == "periodic" else 0.0,
        skin=0.2,
    )


def few_grains(
    engine: str, front: str = "smooth", t_end: float = 0.1, seed: int = 3, fault: dict[str, float] | None = None
) -> dict[str, np.ndarray]:
    """Positions (cm, z folded into the period), velocities and spins of :func:`few_grains_system` after
    ``t_end`` s."""
    s = few_grains_system(front, seed=seed)
    runner = open_engine(s, engine, fault)
    try:
        run_checked(runner, round(t_end / s.dt))
        x, v, w = runner.positions, runner.velocities, runner.angular_velocities
    finally:
        runner.close()
    if s.period_z:
        x[:, 2] = np.mod(x[:, 2], s.period_z)
    return {"x": x, "v": v, "omega": w}


def tiny_slab_spec():
    """``examples/tiny.toml`` as a 3D slab (depth "auto" = 3 mean diameters, rough plates, the grains that keep the
    2D bed's height): the default system of :func:`slab_system`."""
    from shakerdeck.resources import examples_dir
    from shakerdeck.specification.schema import load_spec, with_overrides

    return with_overrides(
        load_spec(examples_dir() / "tiny.toml"), {"system.dimension": 3, "system.n_grains_per": "cross_section"}
    )


def slab_system(spec=None, seed: int | None = None, drive: bool = True, dt_factor: float = 1.0) -> SmallSystem:
    """The initial configuration a 3D ``spec`` generates (grains, side-wall, floor and plate particles, the deck's
    flat walls: ``deck.render.flat_planes``), with the spec's material, gravity and automatic deck step, as a
    :class:`SmallSystem`; with ``drive`` the container is shaken by the spec's drive from step 0 (wall particles
    and flat walls alike, the phase origin at step 0). ``spec`` defaults to :func:`tiny_slab_spec`; the deck step is
    multiplied by ``dt_factor`` (the reference keeps its Gear sub-step per deck step)."""
    from shakerdeck.deck import geometry
    from shakerdeck.deck.render import flat_planes
    from shakerdeck.errors import UserError
    from shakerdeck.reference.integrator import WallDrive
    from shakerdeck.specification.derived import derived

    spec = tiny_slab_spec() if spec is None else spec
    if spec.system.dimension != 3:
        raise UserError("the 3D slab check needs a spec with [system] dimension = 3")
    conf = geometry.build(spec, seed=seed)
    flat = flat_planes(spec, conf) or {}
    xlo, xhi = flat.get("xplane") or (None, None)
    ylo, yhi = flat.get("yplane") or (None, None)
    zlo, zhi = flat.get("zplane") or (None, None)
    walls = FlatWalls(xlo=xlo, xhi=xhi, ylo=ylo, yhi=yhi, ymin=flat.get("ymin"), zlo=zlo, zhi=zhi)
    d = derived(spec)
    m, s = spec.material, spec.system
    periodic = spec.walls.front == "periodic"
    assert conf.z is not None  # a 3D configuration
    return SmallSystem(
        x=np.column_stack([conf.x, conf.y, conf.z]),
        v=np.zeros((len(conf.x), 3)),
        radius=conf.radius,
        is_wall=conf.is_wall,
        dt=float(d["timestep"]) * dt_factor,
        y_reduced=m.y_reduced,
        B=spec.B,
        gamma_s=m.gamma_s,
        mu=m.mu,
        limit_damping=m.limit_damping,
        wall_mass=m.wall_mass,
        density=s.density,
        mass_model=s.mass_model,
        gravity=s.gravity,
        dimension=3,
        skin=0.15 * s.radius_max,
        reference_substeps=int(d["reference_substeps"]),
        walls=walls if len(walls.planes()) else None,
        period_z=conf.depth if periodic else 0.0,
        drive=WallDrive(spec.drive.amplitude, spec.drive.frequency) if drive else None,
    )


def slab_positions(
    engine: str,
    spec=None,
    t_end: float = 0.01,
    seed: int | None = None,
    fault: dict[str, float] | None = None,
    dt_factor: float = 1.0,
) -> np.ndarray:
    """Grain positions (cm; z folded into a periodic slab's period) after ``t_end`` s of :func:`slab_system`,
    shaken from rest."""
    s = slab_system(spec, seed, dt_factor=dt_factor)
    runner = open_engine(s, engine, fault)
    try:
        run_checked(runner, round(t_end / s.dt))
        x = runner.positions[~s.is_wall]
    finally:
        runner.close()
    if s.period_z:
        x[:, 2] = np.mod(x[:, 2], s.period_z)
    return x
