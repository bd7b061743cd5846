"""Particle integrator of the reference engine: Gear predictor-corrector, eqs. (1)-(4), gravity, driven walls.

Grains move under contact forces and gravity; their translation is a second-order and their rotation a
first-order Gear six-value scheme (:mod:`shakerdeck.reference.gear`). Wall particles are not integrated: their
positions are prescribed, ``x0 + A sin(2π f (step − origin_step) dt)`` along the drive axis while shaking
(with the matching velocity) and ``x0`` at rest otherwise, as LAMMPS's ``fix move wiggle`` does.
Flat walls (:class:`FlatWalls`, the plugin's ``fix wall/hertz/viscoelastic``) move the same way: planes
perpendicular to the drive axis are displaced by the drive, every plane has the drive's velocity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from shakerdeck.model import contact
from shakerdeck.model.particles import particle_mass
from shakerdeck.reference.contact import P_Y_REDUCED, pair_contact, wall_contact
from shakerdeck.reference.gear import GEAR1, GEAR2, correct, predict
from shakerdeck.reference.neighbors import build_pairs_z

# LLVM fast-math flags without reassociation or approximate functions: fused multiply-add, reciprocal
# multiplication, signless zeros (results change in the last bits only)
FASTMATH = {"nsz", "arcp", "contract"}


@njit(cache=True, fastmath=FASTMATH)
def _accumulate(R, W, F, T, radius, mass, is_wall, params, pi, pj, pz, inv_dt, planes, ppos, ymin, vwall):
    """Contact forces and torques of all listed pairs and flat walls at the state held in R, W (scaled
    derivatives). Pair k is atom ``pi[k]`` against atom ``pj[k]`` displaced by ``pz[k]`` along z (its periodic
    image; 0 otherwise). ``planes`` (k, 2) holds each flat wall's axis (0 x, 1 y, 2 z) and side, ``ppos`` its
    present position; walls along x act only on grain centres above ``ymin``; ``vwall`` is the walls' velocity."""
    n = R.shape[0]
    for i in range(n):
        for d in range(3):
            F[i, d] = 0.0
            T[i, d] = 0.0
    for k in range(pi.shape[0]):
        i = pi[k]
        j = pj[k]
        hit, fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz = pair_contact(
            R[i, 0, 0],
            R[i, 0, 1],
            R[i, 0, 2],
            R[j, 0, 0],
            R[j, 0, 1],
            R[j, 0, 2] + pz[k],
            R[i, 1, 0] * inv_dt,
            R[i, 1, 1] * inv_dt,
            R[i, 1, 2] * inv_dt,
            R[j, 1, 0] * inv_dt,
            R[j, 1, 1] * inv_dt,
            R[j, 1, 2] * inv_dt,
            W[i, 0, 0],
            W[i, 0, 1],
            W[i, 0, 2],
            W[j, 0, 0],
            W[j, 0, 1],
            W[j, 0, 2],
            radius[i],
            radius[j],
            mass[i],
            mass[j],
            is_wall[i],
            is_wall[j],
            params,
            i < j,
        )
        if hit:
            F[i, 0] += fx
            F[i, 1] += fy
            F[i, 2] += fz
            F[j, 0] -= fx
            F[j, 1] -= fy
            F[j, 2] -= fz
            T[i, 0] += tix
            T[i, 1] += tiy
            T[i, 2] += tiz
            T[j, 0] += tjx
            T[j, 1] += tjy
            T[j, 2] += tjz
    if planes.shape[0] == 0:
        return
    for i in range(n):
        if is_wall[i]:
            continue
        for k in range(planes.shape[0]):
            axis = int(planes[k, 0])
            if axis == 0 and R[i, 0, 1] <= ymin:
                continue
            hit, fx, fy, fz, tx, ty, tz = wall_contact(
                R[i, 0, 0],
                R[i, 0, 1],
                R[i, 0, 2],
                R[i, 1, 0] * inv_dt,
                R[i, 1, 1] * inv_dt,
                R[i, 1, 2] * inv_dt,
                W[i, 0, 0],
                W[i, 0, 1],
                W[i, 0, 2],
                radius[i],
                mass[i],
                axis,
                planes[k, 1],
                ppos[k],
                vwall[0],
                vwall[1],
                vwall[2],
                params,
            )
            if hit:
                F[i, 0] += fx
                F[i, 1] += fy
                F[i, 2] += fz
                T[i, 0] += tx
                T[i, 1] += ty
                T[i, 2] += tz


@njit(cache=True, fastmath=FASTMATH, nogil=True)  # without the GIL: the signal watchdog's thread can run
def _advance(
    R,
    W,
    F,
    T,
    is_wall,
    radius,
    mass,
    inertia,
    wall_x0,
    params,
    gravity,
    drive,
    shaking,
    step0,
    origin_step,
    nsteps,
    dt,
    skin,
    pi,
    pj,
    pz,
    xbuild,
    wbuild,
    two_d,
    planes,
    ymin,
    rotation,
    period,
):
    """Advance ``nsteps`` steps in place; returns the (maybe rebuilt) pair list (pairs and z shifts) and the
    number of builds.

    ``planes`` (k, 3): axis, side and rest position of each flat wall; ``ymin`` the rest height above which
    the walls along x act (both follow the drive as the wall particles do). Without ``rotation`` the spins
    are neither predicted nor corrected (they keep their value, 0 for the grains of a run directory).

    In 2D (``two_d``) only x, y of the translation and z of the rotation are integrated (the others stay 0); in
    3D all three components of both, ω as a vector (spheres: I ω̇ = τ). ``period`` > 0 makes z periodic with that
    period (cm): positions stay unwrapped, pairs meet through images (:func:`build_pairs_z`).
    The pair list is checked in the frame of the walls: the walls move rigidly, so a grain's displacement since
    the last build minus the walls' (``wbuild`` holds the wall displacement then) bounds the change of every
    grain–grain and grain–wall distance; the list is rebuilt when it exceeds skin/2.
    """
    n = R.shape[0]
    half_skin_sq = 0.25 * skin * skin
    amp = drive[0]
    omega = drive[1]
    axis = int(drive[2])
    hdt2 = 0.5 * dt * dt
    nt = 2 if two_d else 3
    r_lo = 2 if two_d else 0
    if not rotation:
        r_lo = 3
    nbuild = 0
    ppos = np.empty(planes.shape[0])
    vwall = np.zeros(3)
    for s in range(nsteps):
        step = step0 + s + 1
        # predictor (grains) and prescribed motion (walls)
        if shaking:
            ph = omega * (step - origin_step) * dt
            wdisp = amp * math.sin(ph)
            wvel = amp * omega * math.cos(ph)
        else:
            wdisp = 0.0
            wvel = 0.0
        maxd = 0.0
        shift = wdisp - wbuild[0]
        for i in range(n):
            if is_wall[i]:
                for d in range(3):
                    R[i, 0, d] = wall_x0[i, d]
                    R[i, 1, d] = 0.0
                R[i, 0, axis] += wdisp
                R[i, 1, axis] = wvel * dt
                continue
            for d in range(nt):
                predict(R, i, d)
            for d in range(r_lo, 3):
                predict(W, i, d)
            dd = 0.0
            for d in range(3):
                u = R[i, 0, d] - xbuild[i, d]
                if d == axis:
                    u -= shift
                dd += u * u
            if dd > maxd:
                maxd = dd
        # neighbour list
        if maxd > half_skin_sq:
            pi, pj, pz = build_pairs_z(R[:, 0, :], radius, is_wall, skin, period)
            for i in range(n):
                for d in range(3):
                    xbuild[i, d] = R[i, 0, d]
            wbuild[0] = wdisp
            nbuild += 1
        # flat walls at this step
        for k in range(planes.shape[0]):
            ppos[k] = planes[k, 2] + (wdisp if int(planes[k, 0]) == axis else 0.0)
        vwall[axis] = wvel
        ymin_now = ymin + (wdisp if axis == 1 else 0.0)
        # forces at the predicted state
        _accumulate(
            R, W, F, T, radius, mass, is_wall, params, pi, pj, pz, 1.0 / dt, planes[:, :2], ppos, ymin_now, vwall
        )
        # corrector
        for i in range(n):
            if is_wall[i]:
                continue
            im = 1.0 / mass[i]
            ii = 1.0 / inertia[i]
            for d in range(nt):
                a = F[i, d] * im + gravity[d]
                correct(R, i, d, hdt2 * a - R[i, 2, d], GEAR2)
            for d in range(r_lo, 3):
                correct(W, i, d, dt * T[i, d] * ii - W[i, 1, d], GEAR1)
    return pi, pj, pz, nbuild


def mass_and_inertia(radius: np.ndarray, density: float | np.ndarray, mass_model: str) -> tuple[np.ndarray, np.ndarray]:
    """Masses (g) and moments of inertia (g·cm²): sphere 4/3 π r³ ρ, 2/5 m r²; disc π r² ρ, 1/2 m r²."""
    r = np.asarray(radius, dtype=float)
    m = np.asarray(particle_mass(r, density, mass_model))
    return m, (0.4 if mass_model == "sphere" else 0.5) * m * r**2


@dataclass
class WallDrive:
    """Prescribed wall motion x0 + A sin(2π f (step − origin_step) dt) along ``axis`` (0 = x)."""

    amplitude: float
    frequency: float
    axis: int = 0
    origin_step: int = 0


@dataclass(frozen=True)
class FlatWalls:
    """Flat walls of the plugin's ``fix wall/hertz/viscoelastic`` at rest (cm); ``None``: no such wall.

    Side walls at x = ``xlo`` and x = ``xhi`` act only on grain centres above y = ``ymin`` (``None``: at
    every height); the floor is y = ``ylo``, the lid y = ``yhi``; the front and back plates of a 3D slab are
    z = ``zlo`` and z = ``zhi`` (at every height). Each acts by eqs. (1)-(4) with R_eff = R_i, m_eff = m_i,
    wall spin 0 (:func:`shakerdeck.reference.contact.wall_contact`); every plane has the drive's velocity, and
    the planes perpendicular to the drive axis are displaced by it.
    """

    xlo: float | None = None
    xhi: float | None = None
    ylo: float | None = None
    yhi: float | None = None
    ymin: float | None = None
    zlo: float | None = None
    zhi: float | None = None

    def planes(self) -> np.ndarray:
        """(k, 3) rows of axis (0 = x, 1 = y, 2 = z), side (+1 lower wall, −1 upper wall), position (cm)."""
        rows = [
            (axis, side, float(pos))
            for axis, side, pos in (
                (0, 1.0, self.xlo),
                (0, -1.0, self.xhi),
                (1, 1.0, self.ylo),
                (1, -1.0, self.yhi),
                (2, 1.0, self.zlo),
                (2, -1.0, self.zhi),
            )
            if pos is not None
        ]
        return np.array(rows, dtype=float).reshape(-1, 3)

    @property
    def ymin_value(self) -> float:
        """``ymin`` as a number (−inf: the side walls act at every height)."""
        return -math.inf if self.ymin is None else float(self.ymin)


NO_PLANES = np.zeros((0, 3))


@dataclass
class Simulation:
    """A set of spheres integrated by the reference engine.

    Parameters
    ----------
    x, v, omega
        (n, 3) positions (cm), velocities (cm/s), angular velocities (rad/s); z = 0 and ω ∥ z in 2D.
    radius, mass, inertia
        (n,) in cm, g, g·cm².
    is_wall
        (n,) True for driven wall particles (not integrated).
    params
        Contact parameters from :func:`shakerdeck.reference.contact.param_vector`.
    dt
        Time step (s).
    gravity
        Acceleration vector (cm/s²).
    skin
        Verlet skin (cm).
    walls
        Flat walls (:class:`FlatWalls`), moved by the drive like the wall particles; ``None``: none.
    rotation
        Integrate the spins (False: ω keeps its initial value, the torques are ignored).
    period_z
        z period (cm) of a periodic slab (0: z not periodic). Positions are kept unwrapped (:attr:`positions`;
        :attr:`wrapped_positions` folds z into [0, period_z)).
    """

    x: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    is_wall: np.ndarray
    params: np.ndarray
    dt: float
    gravity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    skin: float = 0.2
    step: int = 0
    drive: WallDrive | None = None
    shaking: bool = False
    builds: int = 0
    walls: FlatWalls | None = None
    rotation: bool = True
    period_z: float = 0.0

    def __post_init__(self) -> None:
        n = len(self.radius)
        self.radius = np.ascontiguousarray(self.radius, dtype=float)
        self.mass = np.ascontiguousarray(self.mass, dtype=float)
        self.inertia = np.ascontiguousarray(self.inertia, dtype=float)
        self.is_wall = np.ascontiguousarray(self.is_wall, dtype=np.bool_)
        self.gravity = np.ascontiguousarray(self.gravity, dtype=float)
        self._R = np.zeros((n, 6, 3))
        self._W = np.zeros((n, 6, 3))
        self._R[:, 0] = self.x
        self._R[:, 1] = np.asarray(self.v, dtype=float) * self.dt
        self._W[:, 0] = self.omega
        self.two_d = bool(
            np.all(self._R[:, 0, 2] == 0.0)
            and np.all(self._R[:, 1, 2] == 0.0)
            and np.all(self._W[:, 0, :2] == 0.0)
            and self.gravity[2] == 0.0
        )
        self._F = np.zeros((n, 3))
        self._T = np.zeros((n, 3))
        self._wall_x0 = np.array(self.x, dtype=float, copy=True)
        self._xbuild = np.full((n, 3), np.inf)
        self._wbuild = np.zeros(1)
        self._pi = np.zeros(0, dtype=np.int64)
        self._pj = np.zeros(0, dtype=np.int64)
        self._pz = np.zeros(0)
        self.period_z = float(self.period_z)
        if not (math.isfinite(self.period_z) and self.period_z >= 0.0):
            raise ValueError(f"period_z must be a non-negative length in cm, not {self.period_z!r}")
        if self.period_z > 0.0 and self.period_z <= 2.0 * float(np.max(self.radius)) + self.skin:
            raise ValueError(f"period_z = {self.period_z:g} cm must exceed 2 r_max + skin (the largest cut-off)")
        self._planes = NO_PLANES if self.walls is None else self.walls.planes()
        self._ymin = -math.inf if self.walls is None else self.walls.ymin_value
        # start the Gear history from the accelerations at t = 0 (higher derivatives zero)
        self._init_accelerations()

    def _init_accelerations(self) -> None:
        self._pi, self._pj, self._pz = build_pairs_z(
            np.ascontiguousarray(self._R[:, 0]), self.radius, self.is_wall, self.skin, self.period_z
        )
        self._xbuild[:] = self._R[:, 0]
        self._wbuild[0] = 0.0
        # the walls rest at t = 0
        _accumulate(
            self._R,
            self._W,
            self._F,
            self._T,
            self.radius,
            self.mass,
            self.is_wall,
            self.params,
            self._pi,
            self._pj,
            self._pz,
            1.0 / self.dt,
            self._planes[:, :2],
            self._planes[:, 2].copy(),
            self._ymin,
            np.zeros(3),
        )
        grains = ~self.is_wall
        a = self._F / self.mass[:, None] + self.gravity
        self._R[grains, 2] = 0.5 * self.dt**2 * a[grains]
        if self.rotation:
            self._W[grains, 1] = self.dt * self._T[grains] / self.inertia[grains, None]

    def start_shaking(self, drive: WallDrive) -> None:
        """Drive the walls from now on about their present positions; phase origin ``drive.origin_step``."""
        self._wall_x0 = self._R[:, 0].copy()
        self._xbuild[:] = np.inf  # rebuild at the first shaken step
        self._wbuild[0] = 0.0
        self.drive = drive
        self.shaking = True

    def run(self, nsteps: int) -> None:
        """Advance ``nsteps`` time steps."""
        if nsteps <= 0:
            return
        d = self.drive
        drive = np.array([d.amplitude, 2.0 * np.pi * d.frequency, float(d.axis)]) if d else np.zeros(3)
        origin = d.origin_step if d else 0
        self._pi, self._pj, self._pz, nb = _advance(
            self._R,
            self._W,
            self._F,
            self._T,
            self.is_wall,
            self.radius,
            self.mass,
            self.inertia,
            self._wall_x0,
            self.params,
            self.gravity,
            drive,
            bool(self.shaking and d is not None),
            int(self.step),
            int(origin),
            int(nsteps),
            float(self.dt),
            float(self.skin),
            self._pi,
            self._pj,
            self._pz,
            self._xbuild,
            self._wbuild,
            self.two_d,
            self._planes,
            self._ymin,
            bool(self.rotation),
            self.period_z,
        )
        self.builds += int(nb)
        self.step += int(nsteps)

    #: the arrays and counters that make up the state between two calls of :meth:`run`
    _STATE = ("_R", "_W", "_F", "_T", "_wall_x0", "_xbuild", "_wbuild", "_pi", "_pj", "_pz")

    def state(self) -> dict[str, np.ndarray]:
        """Everything :meth:`run` reads and writes (Gear history, forces, pair list, wall origins, step, drive):
        :meth:`restore` of it continues bit-identically to an uninterrupted run (the steps do not depend on how
        they are split into calls)."""
        d = self.drive
        out = {name.lstrip("_"): np.array(getattr(self, name), copy=True) for name in self._STATE}
        out["counters"] = np.array([self.step, self.builds, int(self.shaking)], dtype=np.int64)
        out["drive"] = np.array([d.amplitude, d.frequency, d.axis, d.origin_step], dtype=float) if d else np.zeros(0)
        return out

    def restore(self, state: dict[str, np.ndarray]) -> None:
        """Continue from a :meth:`state` of a simulation built from the same initial data."""
        for name in self._STATE:
            value = np.asarray(state[name.lstrip("_")])
            if value.shape != getattr(self, name).shape and name not in ("_pi", "_pj", "_pz"):
                raise ValueError(f"state {name} has shape {value.shape}, not {getattr(self, name).shape}")
            setattr(self, name, np.ascontiguousarray(value, dtype=getattr(self, name).dtype))
        self.step, self.builds, shaking = (int(v) for v in state["counters"])
        self.shaking = bool(shaking)
        d = np.asarray(state["drive"], dtype=float)
        self.drive = WallDrive(float(d[0]), float(d[1]), int(d[2]), int(d[3])) if d.size else None

    @property
    def positions(self) -> np.ndarray:
        """(n, 3) positions (cm)."""
        return self._R[:, 0].copy()

    @property
    def wrapped_positions(self) -> np.ndarray:
        """(n, 3) positions (cm) with z folded into [0, period_z) in a periodic slab (as LAMMPS's box holds them)."""
        x = self.positions
        if self.period_z > 0.0:
            x[:, 2] = np.mod(x[:, 2], self.period_z)
        return x

    @property
    def velocities(self) -> np.ndarray:
        """(n, 3) velocities (cm/s)."""
        return self._R[:, 1] / self.dt

    @property
    def angular_velocities(self) -> np.ndarray:
        """(n, 3) angular velocities (rad/s)."""
        return self._W[:, 0].copy()

    @property
    def forces(self) -> np.ndarray:
        """(n, 3) contact forces of the last step (dyn), gravity excluded."""
        return self._F.copy()

    def kinetic_energy(self, grains_only: bool = True) -> float:
        """Translational plus rotational kinetic energy (erg)."""
        sel = ~self.is_wall if grains_only else np.ones(len(self.radius), bool)
        v = self.velocities[sel]
        w = self._W[:, 0][sel]
        return float(
            0.5 * np.sum(self.mass[sel] * np.sum(v * v, axis=1))
            + 0.5 * np.sum(self.inertia[sel] * np.sum(w * w, axis=1))
        )

    def elastic_energy(self) -> float:
        """Elastic energy stored in the particle contacts, Σ 4/15 Y* √R_eff ξ^{5/2} (erg); flat walls excluded
        (:meth:`wall_elastic_energy`). Periodic images count."""
        x = np.ascontiguousarray(self._R[:, 0])
        pi, pj, pz = build_pairs_z(x, self.radius, self.is_wall, 0.0, self.period_z)
        r_i, r_j = self.radius[pi], self.radius[pj]
        xj = x[pj].copy()
        xj[:, 2] += pz
        xi = r_i + r_j - np.linalg.norm(xj - x[pi], axis=1)
        touching = xi > 0.0
        energy = contact.elastic_energy(
            float(self.params[P_Y_REDUCED]), contact.effective_radius(r_i[touching], r_j[touching]), xi[touching]
        )
        return float(np.sum(energy))

    def wall_elastic_energy(self) -> float:
        """Elastic energy (erg) of the grains' contacts with the flat walls at rest (R_eff = R_i): Σ 4/15 Y* √R_i
        ξ^{5/2}, ξ = R_i − distance, over contacts with 0 < ξ < 2 R_i (the walls' rest positions; a shaken
        container's displacement is not applied)."""
        grains = ~self.is_wall
        x = self._R[grains, 0]
        r = self.radius[grains]
        total = 0.0
        for axis, side, pos in self._planes:
            xi = r - side * (x[:, int(axis)] - pos)
            if int(axis) == 0:
                xi = np.where(x[:, 1] > self._ymin, xi, 0.0)
            hit = (xi > 0.0) & (xi < 2.0 * r)
            total += float(np.sum(contact.elastic_energy(float(self.params[P_Y_REDUCED]), r[hit], xi[hit])))
        return total
