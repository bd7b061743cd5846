"""Two-body collisions (grain–grain, or grain against a driven wall particle) in either engine.

A collision starts with the spheres a hair apart, particle 0 at the origin and particle 1 on the +x axis,
moving towards each other with normal relative speed ``v_n`` (centre-of-mass frame) and tangential relative
speed ``v_t`` along y. The run goes on until the spheres are apart again; ε is measured from the velocities
after the contact, ε = −(v₀ − v₁)·n after / (v₀ − v₁)·n before, n the initial normal. With ``wall=True``
particle 0 is a wall particle driven as x = A sin(2π f t) with A·2πf = v_n (it meets the resting grain at its
fastest, where its acceleration vanishes; it still decelerates by ≈ A(2πf)³t_c²/2 during the contact, which raises
the measured ε by that over v_n: use a low ``drive_frequency`` to compare with two-body theory). No gravity. cgs units.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from shakerdeck.model import contact, restitution
from shakerdeck.reference.integrator import WallDrive, mass_and_inertia
from shakerdeck.validation.small_system import SmallSystem, open_engine

GAP = 1e-7  # initial surface gap (cm)
DRIVE_FREQUENCY = 10.0  # Hz, for wall collisions


@dataclass(frozen=True)
class Collision:
    """Inputs of one collision (cgs)."""

    gamma_n: float
    v_n: float
    radii: tuple[float, float] = (1.0, 1.0)
    shape: str = "sphere"
    limit_damping: bool = False
    v_t: float = 0.0
    y_reduced: float = 1e8
    density: float = 2.0
    gamma_s: float = 1e3
    mu: float = 0.5
    wall: bool = False
    wall_mass: str = "infinite"
    steps_per_contact: int = 2000
    drive_frequency: float = DRIVE_FREQUENCY

    @property
    def B(self) -> float:  # noqa: N802 (the paper's symbol)
        """Dissipative constant B = γ_n / y_reduced (s)."""
        return self.gamma_n / self.y_reduced

    def masses(self) -> tuple[np.ndarray, np.ndarray]:
        """Masses (g) and moments of inertia (g·cm²) of both particles."""
        return mass_and_inertia(np.array(self.radii, float), self.density, self.shape)

    @property
    def r_eff(self) -> float:
        """Effective radius (cm)."""
        return float(contact.effective_radius(*self.radii))

    @property
    def m_eff(self) -> float:
        """m_eff of the shear force, eq. (3) (g), with the wall treatment of ``wall_mass`` (particle 0 the wall)."""
        m, _ = self.masses()
        return float(contact.effective_mass(m[0], m[1], i_wall=self.wall, wall_mass=self.wall_mass))

    @property
    def m_normal(self) -> float:
        """Reduced mass of the normal motion (g): the grain's mass against the driven wall particle.

        The wall particle moves by prescription, so this holds for either ``wall_mass``; it sets the Hertz
        time, the time step and the restitution theory.
        """
        m, _ = self.masses()
        return float(contact.normal_motion_mass(m[0], m[1], i_wall=self.wall))

    def hertz_time(self) -> float:
        """Elastic Hertz contact time at v_n (s)."""
        return float(contact.hertz_contact_time(self.v_n, self.r_eff, self.m_normal, self.y_reduced))

    def timestep(self) -> float:
        """Time step: the Hertz contact time / ``steps_per_contact`` (s)."""
        return self.hertz_time() / self.steps_per_contact

    def system(self) -> SmallSystem:
        """The two particles as a :class:`SmallSystem`."""
        r1, r2 = self.radii
        m, _ = self.masses()
        x = np.array([[0.0, 0.0, 0.0], [r1 + r2 + GAP, 0.0, 0.0]])
        drive = None
        if self.wall:
            v = np.array([[self.v_n, 0.0, 0.0], [0.0, -self.v_t, 0.0]])
            f = self.drive_frequency
            drive = WallDrive(amplitude=self.v_n / (2.0 * math.pi * f), frequency=f)
        else:
            mt = m[0] + m[1]
            v = np.array(
                [[self.v_n * m[1] / mt, self.v_t * m[1] / mt, 0.0], [-self.v_n * m[0] / mt, -self.v_t * m[0] / mt, 0.0]]
            )
        return SmallSystem(
            x=x,
            v=v,
            radius=np.array([r1, r2]),
            is_wall=np.array([self.wall, False]),
            dt=self.timestep(),
            y_reduced=self.y_reduced,
            B=self.B,
            gamma_s=self.gamma_s,
            mu=self.mu,
            limit_damping=self.limit_damping,
            wall_mass=self.wall_mass,
            density=self.density,
            mass_model=self.shape,
            drive=drive,
            skin=0.1 * min(r1, r2),
        )

    def theory(self) -> dict[str, float]:
        """ε from the Schwager–Pöschel series and from the Padé form, η of each, the Hertz time."""
        args = (self.B, self.v_n, self.r_eff, self.m_normal, self.y_reduced)
        return {
            "series": float(restitution.epsilon_series(*args)),
            "pade": float(restitution.epsilon_pade(*args)),
            "v_star": float(restitution.v_star(*args)),
            "hertz_time": self.hertz_time(),
        }


@dataclass
class CollisionResult:
    """What one engine measured: ε, contact time (s), velocities (cm/s) and spins (rad/s) after contact."""

    engine: str
    epsilon: float
    contact_time: float
    v_after: list[list[float]]
    omega_after: list[list[float]]
    steps: int

    @property
    def eta(self) -> float:
        """η = 1 − ε²."""
        return 1.0 - self.epsilon**2

    def as_dict(self) -> dict:
        """Plain dict (JSON-ready)."""
        return asdict(self)


def collide(
    c: Collision, engine: str, fault: dict[str, float] | None = None, max_contact_times: float = 20.0
) -> CollisionResult:
    """Run collision ``c`` in ``engine`` ("reference" or "lammps") until the spheres have separated."""
    system = c.system()
    rsum = sum(c.radii)
    dt = system.dt
    chunk = max(1, c.steps_per_contact // 40)
    runner = open_engine(system, engine, fault)
    try:
        v0 = runner.velocities
        vrel0 = v0[0, 0] - v0[1, 0]
        touched = False
        max_steps = int(max_contact_times * c.steps_per_contact)
        while True:
            runner.run(chunk)
            x = runner.positions
            d = float(np.linalg.norm(x[1] - x[0]))
            if d < rsum:
                touched = True
            elif touched:
                break
            if runner.step > max_steps:
                raise RuntimeError(
                    f"{engine}: the spheres did not separate within {max_contact_times} contact times ({c})"
                )
        v = runner.velocities
        w = runner.angular_velocities
        x = runner.positions
        # separation instant from free flight after the contact: d(t) = rsum + ḋ (t − t_sep)
        sep = x[1] - x[0]
        ddot = float(np.dot(v[1] - v[0], sep / np.linalg.norm(sep)))
        t_now = runner.step * dt
        t_sep = t_now - (float(np.linalg.norm(sep)) - rsum) / ddot if ddot > 0 else t_now
        t_start = GAP / abs(vrel0)
        vrel1 = v[0, 0] - v[1, 0]
        if c.wall:
            # the wall particle keeps its prescribed velocity; use its value at separation
            omega = 2.0 * math.pi * c.drive_frequency
            amp = c.v_n / omega
            vrel1 = amp * omega * math.cos(omega * t_sep) - v[1, 0]
        return CollisionResult(
            engine=engine,
            epsilon=float(-vrel1 / vrel0),
            contact_time=float(t_sep - t_start),
            v_after=v.tolist(),
            omega_after=w.tolist(),
            steps=int(runner.step),
        )
    finally:
        runner.close()


def sliding_theory(c: Collision, epsilon: float) -> dict[str, float]:
    """Tangential velocity change of particle 0 and both spins (z) if the contact slides throughout.

    The shear impulse is then μ times the normal one, J_n = m_eff (1 + ε) v_n (``limit_damping``, no
    attraction), m_eff that of the normal motion, and opposes the tangential relative velocity (+y for
    particle 0 relative to 1).
    """
    m, inertia = c.masses()
    jt = c.mu * c.m_normal * (1.0 + epsilon) * c.v_n
    r0, r1 = c.radii
    return {"dv_t0": -jt / m[0], "omega0": -r0 * jt / inertia[0], "omega1": -r1 * jt / inertia[1]}


def restitution_report(
    gamma_n: float,
    velocity: float,
    radii: tuple[float, float] = (1.0, 1.0),
    shape: str = "sphere",
    limit_damping: bool = False,
    y_reduced: float = 1e8,
    density: float = 2.0,
    steps_per_contact: int = 2000,
) -> dict:
    """ε of a head-on collision from theory, the reference integrator and LAMMPS (``shakerdeck restitution``).

    Keys: the inputs, ``B``, ``r_eff``, ``m_eff``, ``v_star``, ``theory_series``, ``theory_pade``,
    ``reference``, ``lammps`` (each ε), ``eta`` (1 − ε², LAMMPS), ``contact_time`` (s, LAMMPS, until the
    spheres are apart), ``contact_time_hertz`` (s, elastic theory). The Padé form applies with
    ``limit_damping``; the literal eq. (1) (attraction allowed) gives a slightly lower ε, and the series holds
    at small v* only.
    """
    from shakerdeck.errors import UserError

    checks = {"--gamma-n": gamma_n, "--velocity": velocity, "--y-reduced": y_reduced, "--density": density}
    for name, value in checks.items():
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise UserError(f"{name} must be a positive number (got {value!r})")
    if len(radii) != 2 or not all(math.isfinite(r) and r > 0 for r in radii):
        raise UserError(f"--radius/--radii must be positive numbers in cm (got {list(radii)!r})")
    if shape not in ("sphere", "disc"):
        raise UserError(f"--shape must be sphere or disc (got {shape!r})")
    if steps_per_contact < 50:
        raise UserError(f"--steps-per-contact must be at least 50 (got {steps_per_contact})")
    c = Collision(
        gamma_n=float(gamma_n),
        v_n=float(velocity),
        radii=(float(radii[0]), float(radii[1])),
        shape=shape,
        limit_damping=bool(limit_damping),
        y_reduced=float(y_reduced),
        density=float(density),
        steps_per_contact=int(steps_per_contact),
    )
    th = c.theory()
    ref = collide(c, "reference")
    lmp = collide(c, "lammps")
    return {
        "gamma_n": c.gamma_n,
        "velocity": c.v_n,
        "radii": list(c.radii),
        "shape": shape,
        "limit_damping": c.limit_damping,
        "y_reduced": c.y_reduced,
        "density": c.density,
        "B": c.B,
        "r_eff": c.r_eff,
        "m_eff": c.m_eff,
        "v_star": th["v_star"],
        "theory_series": th["series"],
        "theory_pade": th["pade"],
        "reference": ref.epsilon,
        "lammps": lmp.epsilon,
        "eta": lmp.eta,
        "contact_time": lmp.contact_time,
        "contact_time_hertz": th["hertz_time"],
        "timestep": c.timestep(),
    }
