"""A few spheres run by either engine: the in-house reference integrator or LAMMPS with the plugin.

:class:`SmallSystem` describes the particles, the material and the drive once; :func:`open_engine` gives a
runner with ``run(nsteps)``, ``positions``, ``velocities``, ``angular_velocities`` and ``close()`` for either
engine, so the cross-checks (:mod:`shakerdeck.validation.two_body`, :mod:`shakerdeck.validation.suite`) compare
like with like.
LAMMPS runs in-process (:func:`shakerdeck.plugins.lammps_runtime.new_lammps`). cgs units; gravity along −y.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from shakerdeck.reference.contact import param_vector
from shakerdeck.reference.integrator import FlatWalls, Simulation, WallDrive, mass_and_inertia
from shakerdeck.specification.derived import gear_substeps

ENGINES = ("reference", "lammps")
FAULT_KEYS = ("y_reduced", "B", "gamma_s", "mu", "gravity")


@dataclass
class SmallSystem:
    """Particles, contact parameters and drive of a small test system (cgs).

    ``x``, ``v``, ``omega`` are (n, 3); ``radius`` and ``is_wall`` (n,). Wall particles (LAMMPS type 2) are
    held fixed, or driven by ``drive`` from step 0 on. ``walls``: flat walls of the same law (the plugin's
    ``fix wall/hertz/viscoelastic``: side walls, floor, lid and, in 3D, the front and back plates ``zplane``),
    moved by the drive with the wall particles; ``period_z`` > 0 (3D): z periodic with that period (cm), the
    box's z from 0 to ``period_z``.
    """

    x: np.ndarray
    v: np.ndarray
    radius: np.ndarray
    is_wall: np.ndarray
    dt: float
    omega: np.ndarray | None = None
    y_reduced: float = 1e8
    B: float = 1e-4
    gamma_s: float = 1e3
    mu: float = 0.5
    limit_damping: bool = False
    wall_mass: str = "infinite"
    density: float = 2.0
    mass_model: str = "sphere"
    gravity: float = 0.0
    dimension: int = 2
    drive: WallDrive | None = None
    skin: float = 0.2
    reference_substeps: int | None = None
    walls: FlatWalls | None = None
    period_z: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.x = np.array(self.x, dtype=float).reshape(-1, 3)
        n = len(self.x)
        self.v = np.array(self.v, dtype=float).reshape(n, 3)
        self.omega = np.zeros((n, 3)) if self.omega is None else np.array(self.omega, float).reshape(n, 3)
        self.radius = np.array(self.radius, dtype=float).reshape(n)
        self.is_wall = np.array(self.is_wall, dtype=bool).reshape(n)
        if self.dimension not in (2, 3):
            raise ValueError(f"dimension must be 2 or 3, not {self.dimension!r}")
        if self.dimension == 2 and (
            self.period_z or (self.walls is not None and (self.walls.zlo, self.walls.zhi) != (None, None))
        ):
            raise ValueError("period_z and the walls' zlo/zhi need dimension = 3")

    @property
    def n(self) -> int:
        """Number of particles."""
        return len(self.radius)

    def gear_substeps(self) -> int:
        """Gear steps the reference engine takes per step ``dt``: ``reference_substeps``, or the run folders'
        rule (:func:`shakerdeck.specification.derived.gear_substeps`: a bed of six-contact grains, in 3D eight effective
        ones, inside the Gear scheme's stability limit)."""
        if self.reference_substeps is not None:
            return int(self.reference_substeps)
        return gear_substeps(self.dt, self.gamma_s, self.mass_model, rotation=True, dimension=self.dimension)

    def masses(self) -> tuple[np.ndarray, np.ndarray]:
        """Masses (g) and moments of inertia (g·cm²) from ``mass_model``."""
        return mass_and_inertia(self.radius, self.density, self.mass_model)

    def with_fault(self, fault: dict[str, float] | None) -> SmallSystem:
        """A copy with some physical parameters multiplied by factors, e.g. ``{"B": -1.0}`` (a sign flip)."""
        if not fault:
            return self
        bad = sorted(set(fault) - set(FAULT_KEYS))
        if bad:
            raise ValueError(f"unknown fault parameter(s) {bad}; expected some of {FAULT_KEYS}")
        return dataclasses.replace(self, **{k: getattr(self, k) * float(f) for k, f in fault.items()})


class Runner(Protocol):
    """What both engines offer."""

    @property
    def step(self) -> int: ...

    def run(self, nsteps: int) -> None: ...

    def run_own_steps(self, nsteps: int) -> None: ...

    @property
    def positions(self) -> np.ndarray: ...

    @property
    def velocities(self) -> np.ndarray: ...

    @property
    def angular_velocities(self) -> np.ndarray: ...

    def start_drive(self, amplitude: float, frequency: float) -> None: ...

    def close(self) -> None: ...


class ReferenceRunner:
    """The system in the in-house Gear integrator, ``system.gear_substeps()`` Gear steps per step ``dt``."""

    def __init__(self, system: SmallSystem) -> None:
        m, inertia = system.masses()
        self.substeps = system.gear_substeps()
        assert system.omega is not None  # filled in by SmallSystem.__post_init__
        self.sim = Simulation(
            x=system.x,
            v=system.v,
            omega=system.omega,
            radius=system.radius,
            mass=m,
            inertia=inertia,
            is_wall=system.is_wall,
            params=param_vector(
                system.y_reduced, system.B, system.gamma_s, system.mu, system.limit_damping, system.wall_mass
            ),
            dt=system.dt / self.substeps,
            gravity=np.array([0.0, -system.gravity, 0.0]),
            skin=system.skin,
            walls=system.walls,
            period_z=system.period_z,
        )
        if system.drive is not None:
            self.sim.start_shaking(system.drive)

    @property
    def step(self) -> int:
        """Steps of ``dt`` done."""
        return self.sim.step // self.substeps

    def run(self, nsteps: int) -> None:
        """Advance ``nsteps`` steps of ``dt``."""
        self.sim.run(nsteps * self.substeps)

    def run_own_steps(self, nsteps: int) -> None:
        """Advance ``nsteps`` Gear steps (``dt / substeps`` each)."""
        self.sim.run(nsteps)

    @property
    def positions(self) -> np.ndarray:
        """(n, 3) cm."""
        return self.sim.positions

    @property
    def velocities(self) -> np.ndarray:
        """(n, 3) cm/s."""
        return self.sim.velocities

    @property
    def angular_velocities(self) -> np.ndarray:
        """(n, 3) rad/s."""
        return self.sim.angular_velocities

    def start_drive(self, amplitude: float, frequency: float) -> None:
        """Drive the wall particles along x from now on, phase 0 at the present step."""
        self.sim.start_shaking(WallDrive(amplitude, frequency, 0, self.sim.step))

    def close(self) -> None:
        """Nothing to release."""


class LammpsRunner:
    """The system in LAMMPS (in-process, plugin ``gran/hertz/viscoelastic``, ``fix nve/sphere``)."""

    def __init__(self, system: SmallSystem) -> None:
        from shakerdeck.plugins.lammps_runtime import new_lammps

        s = system
        if s.B < 0 or s.gamma_s < 0 or s.mu < 0:
            raise ValueError("the plugin rejects negative B, gamma_s or mu: inject such faults in the reference")
        self.lmp = new_lammps()
        self.step = 0
        self._n = s.n
        lo = s.x.min(axis=0) - 20.0
        hi = s.x.max(axis=0) + 20.0
        two_d = s.dimension == 2
        zlo, zhi = (-0.5, 0.5) if two_d else (0.0, s.period_z) if s.period_z else (lo[2], hi[2])
        m, _ = s.masses()
        cmds = [
            "units cgs",
            f"dimension {s.dimension}",
            "atom_style sphere",
            "atom_modify map array",
            f"boundary m m {'p' if two_d or s.period_z else 'm'}",
            f"region box block {lo[0]} {hi[0]} {lo[1]} {hi[1]} {zlo} {zhi} units box",
            "create_box 2 box",
        ]
        for c in cmds:
            self.lmp.command(c)
        types = np.where(s.is_wall, 2, 1).astype(np.int32)
        ids = np.arange(1, s.n + 1, dtype=np.int32)
        self.lmp.create_atoms(s.n, ids.tolist(), types.tolist(), s.x.ravel().tolist(), s.v.ravel().tolist())
        idx = self._index()
        self.lmp.numpy.extract_atom("radius")[idx] = s.radius
        self.lmp.numpy.extract_atom("rmass")[idx] = m
        self.lmp.numpy.extract_atom("omega")[idx] = s.omega
        v = self.lmp.numpy.extract_atom("v")
        v[idx] = s.v
        limit = " limit_damping" if s.limit_damping else ""
        wall = " wall walls" if s.is_wall.any() else ""
        gmax = 2.0 * float(s.radius.max())
        cmds = [
            "group grains type 1",
            "group walls type 2",
            f"pair_style gran/hertz/viscoelastic{limit}{wall} wall_mass {s.wall_mass}",
            f"pair_coeff * * {s.y_reduced!r} 0.0 {s.B!r} {s.gamma_s!r} {s.mu!r}",
            "comm_modify vel yes",
            f"neighbor {s.skin} bin",
            "neigh_modify delay 0 every 1 check yes exclude type 2 2",
            f"fix integrate grains nve/sphere{' disc' if s.mass_model == 'disc' else ''}",
            f"timestep {s.dt!r}",
        ]
        if gmax <= 0:
            raise ValueError("radii must be positive")
        if s.gravity != 0.0:
            cmds.append(f"fix grav grains gravity {s.gravity!r} vector 0 -1 0")
        if two_d:
            cmds.append("fix flat all enforce2d")
        if s.walls is not None and len(s.walls.planes()):
            wiggle = ""
            if s.drive is not None:
                if s.drive.origin_step != 0 or s.drive.axis != 0:
                    raise ValueError("the LAMMPS runner drives walls along x from step 0 only")
                wiggle = f" wiggle x {s.drive.amplitude!r} {1.0 / s.drive.frequency!r}"
            cmds.append(
                f"fix planes grains wall/hertz/viscoelastic {s.y_reduced!r} 0.0 {s.B!r} {s.gamma_s!r} "
                f"{s.mu!r}{limit}{_plane_keywords(s.walls)}{wiggle}"
            )
        if s.drive is not None and s.is_wall.any():
            if s.drive.origin_step != 0 or s.drive.axis != 0:
                raise ValueError("the LAMMPS runner drives walls along x from step 0 only")
            az = "NULL" if two_d else "0.0"
            cmds.append(
                f"fix drive walls move wiggle {s.drive.amplitude!r} 0.0 {az} {1.0 / s.drive.frequency!r} units box"
            )
        elif s.is_wall.any():
            cmds.append("velocity walls set 0.0 0.0 0.0 units box")
        for c in cmds:
            self.lmp.command(c)
        self._first = True
        self._two_d = two_d

    def _index(self) -> np.ndarray:
        ids = self.lmp.numpy.extract_atom("id")[: self._n]
        return np.asarray(ids, dtype=np.int64) - 1

    def _gather(self, name: str) -> np.ndarray:
        a = np.asarray(self.lmp.numpy.extract_atom(name))[: self._n]
        out = np.empty((self._n, 3))
        out[self._index()] = a
        return out

    def run(self, nsteps: int) -> None:
        """Advance ``nsteps`` steps."""
        if nsteps <= 0:
            return
        self.lmp.command(f"run {int(nsteps)} {'pre yes' if self._first else 'pre no'} post no")
        self._first = False
        if int(self.lmp.get_natoms()) != self._n:
            raise RuntimeError(f"LAMMPS lost atoms: {self.lmp.get_natoms()} of {self._n} left")
        self.step += int(nsteps)

    def run_own_steps(self, nsteps: int) -> None:
        """Advance ``nsteps`` steps (LAMMPS's own step is ``dt``)."""
        self.run(nsteps)

    @property
    def positions(self) -> np.ndarray:
        """(n, 3) cm."""
        return self._gather("x")

    @property
    def velocities(self) -> np.ndarray:
        """(n, 3) cm/s."""
        return self._gather("v")

    @property
    def angular_velocities(self) -> np.ndarray:
        """(n, 3) rad/s."""
        return self._gather("omega")

    def start_drive(self, amplitude: float, frequency: float) -> None:
        """Drive the wall particles along x from now on (``fix move wiggle``), phase 0 at the present step."""
        az = "NULL" if self._two_d else "0.0"
        self.lmp.command(f"fix drive walls move wiggle {amplitude!r} 0.0 {az} {1.0 / frequency!r} units box")
        self._first = True

    def close(self) -> None:
        """Release the LAMMPS instance."""
        self.lmp.close()


def _plane_keywords(walls: FlatWalls) -> str:
    """The ``xplane``/``yplane``/``zplane``/``ymin`` keywords of ``fix wall/hertz/viscoelastic`` for ``walls``."""

    def num(v: float | None) -> str:
        return "NULL" if v is None else repr(float(v))

    out = ""
    for key, lo, hi in (
        ("xplane", walls.xlo, walls.xhi),
        ("yplane", walls.ylo, walls.yhi),
        ("zplane", walls.zlo, walls.zhi),
    ):
        if (lo, hi) != (None, None):
            out += f" {key} {num(lo)} {num(hi)}"
    if walls.ymin is not None:
        out += f" ymin {num(walls.ymin)}"
    return out


def open_engine(system: SmallSystem, engine: str, fault: dict[str, float] | None = None) -> Runner:
    """A runner for ``system`` in ``engine`` ("reference" or "lammps"), optionally with a fault injected."""
    sys_ = system.with_fault(fault)
    if engine == "reference":
        return ReferenceRunner(sys_)
    if engine == "lammps":
        return LammpsRunner(sys_)
    raise ValueError(f"engine must be one of {ENGINES}, not {engine!r}")


def small_box(n_grains: int = 50, width: float = 20.0, seed: int = 7) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions (n, 3), radii and wall flags of a generated container (``shakerdeck.deck.geometry``)."""
    from shakerdeck.deck import geometry
    from shakerdeck.specification.schema import spec_from_dict

    spec = spec_from_dict({"system": {"n_grains": n_grains, "width": width}, "run": {"seed": seed}})
    conf = geometry.build(spec, seed=seed)
    x = np.column_stack([conf.x, conf.y, np.zeros(len(conf.x))])
    return x, np.asarray(conf.radius, float), np.asarray(conf.is_wall, bool)


V_RUNAWAY = 1e4  # cm/s: forty times the drive velocity; beyond it a run has blown up


def run_checked(runner, nsteps: int, chunk: int = 500) -> None:
    """Advance ``runner`` by ``nsteps`` in chunks, stopping with RuntimeError if the grains run away."""
    done = 0
    while done < nsteps:
        k = min(chunk, nsteps - done)
        runner.run(k)
        done += k
        v = runner.velocities
        if not np.all(np.isfinite(v)) or float(np.max(np.abs(v))) > V_RUNAWAY:
            raise RuntimeError(
                f"{type(runner).__name__}: grains ran away (|v| > {V_RUNAWAY:g} cm/s) at step {runner.step}"
            )
