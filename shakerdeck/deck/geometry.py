"""Initial configuration: grains on a jittered lattice in a closed container of rough particle walls (cgs).

The container's inner faces are the lines x = 0, x = L (side walls), y = 0 (bottom) and y = H (lid,
H = wall height). Wall particles (radii from the grains' distribution, the paper's "attached particles of the
same radii and material", or one fixed radius per wall: ``walls.side_radius`` for the side walls, the lid and
the top corners, ``walls.bottom_radius`` for the bottom and its corners) sit outside these lines, each tangent
to its line, neighbours touching, so no gap is left; the corner particles are tangent to two lines. A smooth
wall (``walls.side`` / ``walls.bottom`` = "smooth") has no particles (the deck's flat walls stand there);
the bottom corners then belong to the other wall, and vanish when both are smooth. Grains start on a lattice
of square cells of side 2.2 r_max above the bottom, each with a random radius and a random offset inside its
own cell, so no two grains and no grain and wall particle overlap. Everything is reproducible from the seeds:
the run's seed draws the grains, ``[walls] seed`` (default: the run's) the wall and floor particles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shakerdeck.specification.schema import RUN_SEED, Spec
from shakerdeck.specification.sizes import (
    AUTO_ROUGH_FACTOR,
    bed_height_estimate,
    depth,
    depth_cells,
    fill_height,
    grain_count,
    lattice,
    rough_wall_height,
    wall_height,
    wall_radius_range,
)


@dataclass(frozen=True)
class Configuration:
    """Particles of the initial configuration; grains first (ids 1..n_grains), then wall particles."""

    x: np.ndarray
    y: np.ndarray
    radius: np.ndarray
    is_wall: np.ndarray
    wall_height: float
    rough_height: float  # design top of the rough particle side walls (cm); = wall_height for a closed box
    rough_top: float  # centre height of the lower of the two topmost side-wall particles (cm; 0: none)
    width: float
    side: np.ndarray  # per particle: "" grain, "corner", "bottom", "lid", "left", "right"; 3D: "front", "back"
    z: np.ndarray | None = None  # 3D only (None: every particle at z = 0)
    depth: float = 0.0  # 3D: the slab's inner depth D (cm; plates at z = 0 and z = D); 0 in 2D

    @property
    def zs(self) -> np.ndarray:
        """z of every particle (cm; zeros in 2D)."""
        return np.zeros_like(self.x) if self.z is None else self.z

    @property
    def n(self) -> int:
        return int(self.x.size)

    @property
    def n_grains(self) -> int:
        return int(np.count_nonzero(~self.is_wall))

    @property
    def n_walls(self) -> int:
        return int(np.count_nonzero(self.is_wall))


def _chain(
    rng: np.random.Generator, r_lo: float, r_hi: float, s0: float, r0: float, s1: float, r1: float
) -> tuple[list[float], list[float]]:
    """Interior particles of a chain tangent to one line, from a particle (s0, r0) to one at (s1, r1).

    Neighbours touch: two spheres tangent to the same line with radii a, b touch at an along-line distance
    2 √(a b). Particles are added until the last one touches or overlaps the end particle.
    """
    pos: list[float] = []
    rad: list[float] = []
    s, r = s0, r0
    while s1 - s > 2.0 * math.sqrt(r * r1):
        r_new = float(rng.uniform(r_lo, r_hi))
        s = s + 2.0 * math.sqrt(r * r_new)
        r = r_new
        pos.append(s)
        rad.append(r)
    return pos, rad


def cusp_depth(r: float, a: float) -> float:
    """How far (cm) a grain of radius r resting between two touching wall particles of radius a reaches past
    the wall's inner face (the particles are tangent to it from outside): a + r − √(r² + 2 r a).

    It grows with a and falls with r, so ``cusp_depth(r_min, a_max)`` bounds it for a wall of radii up to a_max.
    """
    return a + r - math.sqrt(r * r + 2.0 * r * a)


def flat_wall_offset(spec: Spec) -> float:
    """Distance (cm) of the flat upper side walls outside the inner faces: the deepest cusp of the rough side
    wall plus 5 % of r_min, so that a grain rising from the rough wall into the flat one never starts that
    contact with an overlap; 0 with ``walls.side = "smooth"`` (flat side walls at the inner faces)."""
    s = spec.system
    if spec.walls.side == "smooth":
        return 0.0
    return cusp_depth(s.radius_min, wall_radius_range(spec, "side")[1]) + 0.05 * s.radius_min


def walls_seed(spec: Spec, seed: int | None = None) -> int:
    """Seed of the wall and floor particles: ``[walls] seed``, or the run's seed (``seed``, else
    ``spec.run.seed``) when it is ``"run"``."""
    run_seed = spec.run.seed if seed is None else seed
    return run_seed if spec.walls.seed == RUN_SEED else int(spec.walls.seed)


def _grain_draws(rng: np.random.Generator, n: int, lo: float, hi: float, dimension: int = 2) -> tuple[np.ndarray, ...]:
    """The grains' random numbers, in the order they are drawn: radii, x and y offsets (in [-1, 1)), and in 3D
    z offsets (drawn last, so that a 2D configuration is the one it always was)."""
    r_g = rng.uniform(lo, hi, n)
    ux = rng.uniform(-1.0, 1.0, n)
    uy = rng.uniform(-1.0, 1.0, n)
    if dimension == 3:
        return r_g, ux, uy, rng.uniform(-1.0, 1.0, n)
    return r_g, ux, uy, np.zeros(n)


def build(spec: Spec, seed: int | None = None) -> Configuration:
    """The initial configuration for ``spec`` (seed defaults to ``spec.run.seed``).

    The grains come from the run's seed; the wall and floor particles from :func:`walls_seed`. Their stream is
    that seed's generator *after* the grains' draws, so with ``[walls] seed = "run"`` (or equal to the run's
    seed) every number is the one a single generator gave before the field existed; another wall seed changes
    the wall particles and nothing of the grains.
    """
    s = spec.system
    run_seed = spec.run.seed if seed is None else seed
    rng = np.random.default_rng(run_seed)
    L, H = s.width, wall_height(spec)
    lo, hi = s.radius_min, s.radius_max
    n_g = grain_count(spec)

    # grains: one per lattice cell, row by row from the bottom (3D: each row a layer of depth_cells rows in z)
    cell, per_row, _ = lattice(spec)
    cell_z, nz = depth_cells(spec)
    idx = np.arange(n_g)
    col, row = idx % per_row, idx // (per_row * nz)
    r_g, ux, uy, uz = _grain_draws(rng, n_g, lo, hi, s.dimension)
    slack = 0.95 * (cell / 2.0 - r_g)
    margin = (L - per_row * cell) / 2.0
    gx = margin + (col + 0.5) * cell + ux * slack
    gy = (row + 0.5) * cell + uy * slack
    gz = ((idx // per_row) % nz + 0.5) * cell_z + uz * 0.95 * (cell_z / 2.0 - r_g)
    w_seed = walls_seed(spec, seed)
    if w_seed != run_seed:
        rng = np.random.default_rng(w_seed)
        _grain_draws(rng, n_g, lo, hi, s.dimension)  # the same position in the stream as the walls of the run's seed

    if s.dimension == 2:
        wx, wy, wr, side, rough_top = _walls_2d(spec, rng, H)
        wz: list[float] = []
    else:
        wx, wy, wz, wr, side, rough_top = _walls_3d(spec, rng, H)
    n_w = len(wr)
    return Configuration(
        x=np.concatenate([gx, np.asarray(wx)]),
        y=np.concatenate([gy, np.asarray(wy)]),
        radius=np.concatenate([r_g, np.asarray(wr)]),
        is_wall=np.concatenate([np.zeros(n_g, bool), np.ones(n_w, bool)]),
        wall_height=H,
        rough_height=rough_wall_height(spec),
        rough_top=rough_top,
        width=L,
        side=np.asarray([""] * n_g + side),
        z=None if s.dimension == 2 else np.concatenate([gz, np.asarray(wz)]),
        depth=depth(spec),
    )


def _walls_2d(
    spec: Spec, rng: np.random.Generator, H: float
) -> tuple[list[float], list[float], list[float], list[str], float]:
    """The wall particles of one cross-section (x, y, radius, side, ``rough_top``), drawn from ``rng``."""
    L = spec.system.width
    # walls: corner particles, then chains bottom, lid, left, right. With walls.upper = "particles" the side
    # chains close on top corners at the lid; with "smooth" they end at the rough height (no lid particles:
    # the flat walls of the deck take over above it). A smooth side or bottom has no chain. With the
    # defaults the same random numbers are drawn either way.
    H_rough = rough_wall_height(spec)
    w = spec.walls
    closed = w.upper == "particles"
    side_rough, bottom_rough = w.side == "rough", w.bottom == "rough"
    s_lo, s_hi = wall_radius_range(spec, "side")
    b_lo, b_hi = wall_radius_range(spec, "bottom")
    c_lo, c_hi = (b_lo, b_hi) if bottom_rough else (s_lo, s_hi)  # the bottom corners' wall
    # bottom-left, bottom-right, top-left, top-right
    rc = rng.uniform(np.array([c_lo, c_lo, s_lo, s_lo]), np.array([c_hi, c_hi, s_hi, s_hi]))
    corners = ([0, 1] if side_rough or bottom_rough else []) + ([2, 3] if closed else [])
    wx = [[-rc[0], L + rc[1], -rc[2], L + rc[3]][k] for k in corners]
    wy = [[-rc[0], -rc[1], H + rc[2], H + rc[3]][k] for k in corners]
    wr = [float(rc[k]) for k in corners]
    chain_sizes: list[int] = []
    p, r = _chain(rng, b_lo, b_hi, -rc[0], rc[0], L + rc[1], rc[1]) if bottom_rough else ([], [])  # along x
    chain_sizes.append(len(p))
    wx += p
    wy += [-q for q in r]
    wr += r
    p, r = _chain(rng, s_lo, s_hi, -rc[2], rc[2], L + rc[3], rc[3]) if closed else ([], [])  # lid, along x
    chain_sizes.append(len(p))
    wx += p
    wy += [H + q for q in r]
    wr += r
    if closed:  # side chains end on the top corners
        top_l, top_r = (H + rc[2], rc[2]), (H + rc[3], rc[3])
    else:  # side chains end below the rough height
        top_l = top_r = (H_rough, s_lo)
    p, r = _chain(rng, s_lo, s_hi, -rc[0], rc[0], *top_l) if side_rough else ([], [])  # left, along y
    left_y = p or [-rc[0]]
    chain_sizes.append(len(p))
    wx += [-q for q in r]
    wy += p
    wr += r
    p, r = _chain(rng, s_lo, s_hi, -rc[1], rc[1], *top_r) if side_rough else ([], [])  # right, along y
    right_y = p or [-rc[1]]
    chain_sizes.append(len(p))
    wx += [L + q for q in r]
    wy += p
    wr += r

    side = ["corner"] * len(corners)
    for name, n in zip(("bottom", "lid", "left", "right"), chain_sizes, strict=True):
        side += [name] * n
    rough_top = H if closed else (float(min(max(left_y), max(right_y))) if side_rough else 0.0)
    return [float(v) for v in wx], [float(v) for v in wy], wr, side, rough_top


def wall_rows(spec: Spec) -> np.ndarray:
    """z (cm) of the rows of side-wall and floor particles across a 3D slab's depth: 2 r_lo apart at most
    (r_lo the smallest wall radius), so that neighbouring rows touch and no grain slips between them; from
    z = 0 to z = D with plates, at (k + 1/2) D/n with a periodic z."""
    D = depth(spec)
    r_lo = min(wall_radius_range(spec, "side")[0], wall_radius_range(spec, "bottom")[0])
    if spec.walls.front == "periodic":
        n = max(1, math.ceil(D / (2.0 * r_lo)))
        return (np.arange(n) + 0.5) * D / n
    return np.linspace(0.0, D, math.ceil(D / (2.0 * r_lo)) + 1)


def plate_spacing(spec: Spec) -> float:
    """Lattice spacing (cm) of a rough plate's particles (a square lattice in x and y): 0.9 √2 (r_min + a_lo),
    a_lo the smallest side-wall radius, so that the hole between four plate particles (half-diagonal
    0.9 (r_min + a_lo)) lets no grain through."""
    return 0.9 * math.sqrt(2.0) * (spec.system.radius_min + wall_radius_range(spec, "side")[0])


def plate_cusp_depth(spec: Spec) -> float:
    """How far (cm) a grain of radius r_min in a hole of four smallest plate particles reaches past the plate's
    inner face: a + r − √((r + a)² − h²), h = spacing/√2 (the deepest hole: larger particles lift the grain)."""
    r, a = spec.system.radius_min, wall_radius_range(spec, "side")[0]
    h = plate_spacing(spec) / math.sqrt(2.0)
    return a + r - math.sqrt((r + a) ** 2 - h * h)


def _walls_3d(
    spec: Spec, rng: np.random.Generator, H: float
) -> tuple[list[float], list[float], list[float], list[float], list[str], float]:
    """A 3D slab's wall particles (x, y, z, radius, side, ``rough_top``): the cross-section's walls in every
    row of :func:`wall_rows` (each row drawn anew), then with ``walls.front = "rough"`` the two plates: square
    lattices of :func:`plate_spacing` tangent to z = 0 (outside, at z = -a) and z = D (at z = D + a), covering
    x in [0, L] and y in [0, rough height] (the flat plates of the deck continue them above)."""
    wx: list[float] = []
    wy: list[float] = []
    wz: list[float] = []
    wr: list[float] = []
    side: list[str] = []
    rough_top = 0.0
    for z in wall_rows(spec):
        x, y, r, sd, rough_top = _walls_2d(spec, rng, H)
        wx += x
        wy += y
        wz += [float(z)] * len(x)
        wr += r
        side += sd
    if spec.walls.front == "rough":
        s_lo, s_hi = wall_radius_range(spec, "side")
        L, D, sp = spec.system.width, depth(spec), plate_spacing(spec)
        if spec.walls.upper == "particles":
            top = H
        elif spec.walls.side == "rough":
            top = rough_top
        else:  # no rough side walls: as high as the rough height "auto" would be
            top = min(
                H, max(AUTO_ROUGH_FACTOR * bed_height_estimate(spec), fill_height(spec) + 10 * spec.system.radius_max)
            )
        nx, ny = math.ceil(L / sp) + 1, math.ceil(top / sp) + 1
        gx, gy = np.meshgrid(np.linspace(0.0, L, nx), np.linspace(0.0, top, ny), indexing="ij")
        for name, z0, sign in (("front", 0.0, -1.0), ("back", D, 1.0)):
            radii = rng.uniform(s_lo, s_hi, gx.size)
            wx += [float(v) for v in gx.ravel()]
            wy += [float(v) for v in gy.ravel()]
            wz += [float(z0 + sign * a) for a in radii]
            wr += [float(a) for a in radii]
            side += [name] * gx.size
    return wx, wy, wz, wr, side, rough_top


def write_data(
    conf: Configuration,
    path,
    *,
    box: dict[str, float],
    density: float,
    wall_density: float | None = None,
    n_types: int = 2,
    title: str = "shakerdeck initial configuration",
) -> None:
    """Write a LAMMPS data file, ``atom_style sphere`` (``id type diameter density x y z``), 2D (z = 0, the box
    -0.5 ... 0.5 in z) or 3D (``conf.z``, the box's ``zlo`` ... ``zhi``).

    Type 1: grains, type 2: wall particles; ``n_types`` > 2 declares more (unused) types for decks that
    split the grains into radius classes. Densities in g/cm³ (the deck sets the masses again).
    """
    wd = density if wall_density is None else wall_density
    lines = [
        f"# {title}",
        "",
        f"{conf.n} atoms",
        f"{n_types} atom types",
        "",
        f"{box['xlo']:.10g} {box['xhi']:.10g} xlo xhi",
        f"{box['ylo']:.10g} {box['yhi']:.10g} ylo yhi",
        f"{box['zlo']:.10g} {box['zhi']:.10g} zlo zhi" if conf.z is not None else "-0.5 0.5 zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
    zs = [f"{v:.12g}" for v in conf.z] if conf.z is not None else ["0"] * conf.n
    for i in range(conf.n):
        t = 2 if conf.is_wall[i] else 1
        rho = wd if conf.is_wall[i] else density
        lines.append(f"{i + 1} {t} {2.0 * conf.radius[i]:.12g} {rho:.10g} {conf.x[i]:.12g} {conf.y[i]:.12g} {zs[i]}")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def min_gap(conf: Configuration, which: str = "all") -> float:
    """Smallest surface gap |r_i - r_j| - R_i - R_j (cm) among grain pairs and grain-wall pairs.

    ``which``: "grains" (grain-grain only), "walls" (grain-wall only), "all". Negative means overlap.
    """
    g = ~conf.is_wall
    z = conf.zs
    gx, gy, gz, gr = conf.x[g], conf.y[g], z[g], conf.radius[g]
    best = math.inf
    targets = []
    if which in ("grains", "all"):
        targets.append((gx, gy, gz, gr, True))
    if which in ("walls", "all"):
        w = conf.is_wall
        targets.append((conf.x[w], conf.y[w], z[w], conf.radius[w], False))
    for tx, ty, tz, tr, same in targets:
        for i in range(gx.size):
            d = np.sqrt((tx - gx[i]) ** 2 + (ty - gy[i]) ** 2 + (tz - gz[i]) ** 2) - tr - gr[i]
            if same:
                d[i] = math.inf
            best = min(best, float(d.min()))
    return best
