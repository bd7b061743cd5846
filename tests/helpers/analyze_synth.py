"""Synthetic dumps from prescribed stream functions, for the analysis tests.

The prescribed flow lives in the container frame on [0, L] × [0, H]: u = ∂ψ/∂y, v = −∂ψ/∂x, ψ = 0 on the
boundary, so grains advected by it (RK4) stay in the bed and its density stays uniform. The dump positions add the
container's oscillation A sin(2π f t) and Gaussian jitter; wall particles (type 2) sit on the walls and move with
the container.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from shakerdeck.analysis.dump import write_dump

L = 100.0
H = 60.0
U0 = 5.0  # cm/s, peak speed scale of the prescribed flows


def flow(kind: str) -> Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Velocity field (cm/s) of a named stream function.

    ``two``: ψ = S sin(2πx/L) sin(πy/H) — two bulk rolls, down at both walls (left ccw, right cw);
    ``four``: ψ = S sin(2πx/L) sin(2πy/H) — bulk rolls below, counter-rotating surface rolls above;
    ``surface``: −ψ of ``two`` — rolls rising at the walls; ``none``: no mean flow.
    """
    s = U0 * L / (2 * math.pi)
    kx = 2 * math.pi / L
    if kind == "none":
        return lambda x, y: (np.zeros_like(x), np.zeros_like(y))
    sign = -1.0 if kind == "surface" else 1.0
    ky = (2 * math.pi if kind == "four" else math.pi) / H

    def vel(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        u = sign * s * ky * np.sin(kx * x) * np.cos(ky * y)
        v = -sign * s * kx * np.cos(kx * x) * np.sin(ky * y)
        return u, v

    return vel


def write_synthetic(
    path: Path,
    kind: str,
    *,
    n_grains: int = 1250,
    cycles: int = 200,
    per_cycle: int = 2,
    frequency: float = 10.0,
    amplitude: float = 4.0,
    timestep: float = 1e-5,
    phase0: float = 0.7,
    noise: float = 0.3,
    seed: int = 1,
    shake_start_step: int = 5000,
    columns: tuple[str, ...] = ("id", "type", "x", "y", "z", "radius", "vx", "c_extra"),
    bounds_flags: str = "pp ff pp",
    substeps: int = 10,
    diffusion: float = 0.2,
) -> dict:
    """Write a dump of ``cycles × per_cycle`` frames; returns the drive parameters used.

    Frames start at drive phase ``phase0`` (rad), so the container is displaced at the sampled phases.
    Besides the flow, grains take Gaussian random steps of ``diffusion`` cm per frame (reflected at the bed's
    edges). ``columns`` is the column list of ``ITEM: ATOMS`` in file order (other than id/type/x/y/z/radius/vx: zeros).
    """
    rng = np.random.default_rng(seed)
    vel = flow(kind)
    period = 1.0 / frequency
    steps_per_frame = round(period / per_cycle / timestep)
    dt_frame = steps_per_frame * timestep
    first = shake_start_step + round(phase0 / (2 * math.pi) * period / timestep)
    radius = rng.uniform(0.6, 1.4, n_grains)
    x = rng.uniform(0.5, L - 0.5, n_grains)
    y = rng.uniform(0.5, H - 0.5, n_grains)
    wy = np.arange(1.0, H + 20.0, 2.0)
    wall_x = np.concatenate([np.full(len(wy), -1.0), np.full(len(wy), L + 1.0)])
    wall_y = np.concatenate([wy, wy])
    n_wall = len(wall_x)
    ids = np.arange(1, n_grains + n_wall + 1)
    types = np.concatenate([np.ones(n_grains, int), np.full(n_wall, 2)])
    radii = np.concatenate([radius, np.ones(n_wall)])
    h = dt_frame / substeps
    box = [(-A_BOX, L + A_BOX), (0.0, 500.0), (-1.0, 1.0)]
    with open(path, "w") as fh:
        for k in range(cycles * per_cycle):
            step = first + k * steps_per_frame
            t = (step - shake_start_step) * timestep
            shift = amplitude * math.sin(2 * math.pi * frequency * t)
            gx = x + shift + rng.normal(0, noise, n_grains)
            gy = y + rng.normal(0, noise, n_grains)
            pos = np.zeros((len(ids), 3))
            pos[:, 0] = np.concatenate([gx, wall_x + shift])
            pos[:, 1] = np.concatenate([gy, wall_y])
            perm = rng.permutation(len(ids))  # LAMMPS dumps are not sorted by id
            extra = {c: np.zeros(len(ids)) for c in columns if c not in ("id", "type", "x", "y", "z")}
            if "radius" in extra:
                extra["radius"] = radii[perm]
            if "vx" in extra:
                extra["vx"] = rng.normal(0, 1, len(ids))
            write_dump(
                fh, step, ids[perm], types[perm], pos[perm], box, extra=extra, bounds_flags=bounds_flags, order=columns
            )
            for _ in range(substeps):  # RK4 advection to the next frame
                k1 = vel(x, y)
                k2 = vel(x + 0.5 * h * k1[0], y + 0.5 * h * k1[1])
                k3 = vel(x + 0.5 * h * k2[0], y + 0.5 * h * k2[1])
                k4 = vel(x + h * k3[0], y + h * k3[1])
                x = x + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
                y = y + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            if diffusion > 0:
                x = _reflect(x + rng.normal(0, diffusion, n_grains), 0.0, L)
                y = _reflect(y + rng.normal(0, diffusion, n_grains), 0.0, H)
    return {
        "frequency": frequency,
        "amplitude": amplitude,
        "timestep": timestep,
        "shake_start_step": shake_start_step,
        "width": L,
    }


A_BOX = 10.0


def _reflect(v: np.ndarray, lo: float, hi: float) -> np.ndarray:
    v = np.where(v < lo, 2 * lo - v, v)
    return np.where(v > hi, 2 * hi - v, v)


# -- phase-dependent motions (half-period averaging, phase-resolved analysis) -------------------------------------
DRIVE = {"frequency": 10.0, "amplitude": 4.0, "timestep": 1e-5, "shake_start_step": 5000, "width": L}


def write_frames(
    path: Path, positions, radii: np.ndarray, *, per_cycle: int, phase0: float = 0.0, drive: dict = DRIVE
) -> dict:
    """Write container-frame positions (an iterable over frames k of (n, 2) arrays, cm) as a dump in the lab
    frame (x + A sin 2πft); frame k is at drive phase ``phase0`` (rad) + 2πk/per_cycle. Returns the drive."""
    period = 1.0 / drive["frequency"]
    steps_per_frame = round(period / per_cycle / drive["timestep"])
    first = drive["shake_start_step"] + round(phase0 / (2 * math.pi) * period / drive["timestep"])
    box = [(-A_BOX, L + A_BOX), (0.0, 500.0), (-1.0, 1.0)]
    with open(path, "w") as fh:
        for k, xy in enumerate(positions):
            step = first + k * steps_per_frame
            t = (step - drive["shake_start_step"]) * drive["timestep"]
            pos = np.zeros((len(xy), 3))
            pos[:, 0] = xy[:, 0] + drive["amplitude"] * math.sin(2 * math.pi * drive["frequency"] * t)
            pos[:, 1] = xy[:, 1]
            n = len(xy)
            write_dump(fh, step, np.arange(1, n + 1), np.ones(n, int), pos, box, extra={"radius": radii})
    return dict(drive)


def breathing_wall_positions(
    cycles: int, v: float, *, a: float = 1.0, b: float = 3.0, n_wall: int = 60, n_bulk: int = 600, seed: int = 4
) -> tuple[list[np.ndarray], np.ndarray]:
    """Two frames per cycle. Grains near each wall sit at ``a`` cm from it in even frames and at ``b`` in odd
    ones (an oscillation with no net horizontal motion) and move up by ``v T/2`` from an even to the next odd
    frame and down by ``(v/2) T/2`` from an odd to the next even one; the bulk is at rest. Container frame, cm."""
    rng = np.random.default_rng(seed)
    period = 1.0 / DRIVE["frequency"]
    y_wall = rng.uniform(10.0, 30.0, n_wall)
    side = np.where(np.arange(n_wall) % 2 == 0, 0, 1)  # 0 = left, 1 = right
    bulk = np.column_stack([rng.uniform(10.0, L - 10.0, n_bulk), rng.uniform(1.0, 40.0, n_bulk)])
    frames = []
    y = y_wall.copy()
    for k in range(2 * cycles):
        d = a if k % 2 == 0 else b
        x = np.where(side == 0, d, L - d)
        frames.append(np.vstack([np.column_stack([x, y]), bulk]))
        y = y + (v if k % 2 == 0 else -0.5 * v) * period / 2
    radii = np.full(n_wall + n_bulk, 1.0)  # cells of 2 cm: a and b in the first two columns
    return frames, radii


def left_compresses(phase: float) -> bool:
    """True while the left wall (x = A sin 2πφ) moves towards the bed: cos 2πφ > 0."""
    return math.cos(2 * math.pi * phase) > 0


def phase_flow_positions(
    cycles: int,
    per_cycle: int,
    up: float,
    down: float,
    *,
    n_band: int = 120,
    n_bulk: int = 600,
    jitter: float = 0.1,
    seed: int = 5,
) -> tuple[list[np.ndarray], np.ndarray]:
    """Grains in the wall bands (1.5–4.5 cm from each wall) rise at ``up`` cm/s while their wall compresses and
    sink at ``down`` cm/s while it expands (the left wall compresses for cos 2πφ > 0, the right one for
    cos 2πφ < 0), frames at phases k/per_cycle from phase 0; the bulk (8 ≤ x ≤ 92, y ≤ 50) is at rest. Gaussian
    jitter of ``jitter`` cm on every coordinate of every frame. Container frame, cm."""
    rng = np.random.default_rng(seed)
    period = 1.0 / DRIVE["frequency"]
    dt = period / per_cycle
    side = np.arange(n_band) % 2  # 0 = left, 1 = right
    xb = np.where(side == 0, rng.uniform(1.5, 4.5, n_band), L - rng.uniform(1.5, 4.5, n_band))
    yb = rng.uniform(8.0, 36.0, n_band)
    bulk = np.column_stack([rng.uniform(8.0, L - 8.0, n_bulk), rng.uniform(0.5, 50.0, n_bulk)])
    frames = []
    for k in range(cycles * per_cycle):
        xy = np.vstack([np.column_stack([xb, yb]), bulk])
        frames.append(xy + rng.normal(0.0, jitter, xy.shape))
        # exact motion over [k dt, (k+1) dt]: integrate the prescribed velocity on a fine sub-grid of phases
        sub = (k + (np.arange(64) + 0.5) / 64) / per_cycle
        comp_left = np.mean([left_compresses(p) for p in sub])
        comp = np.where(side == 0, comp_left, 1.0 - comp_left)
        yb = yb + (comp * up - (1.0 - comp) * down) * dt
    radii = np.full(n_band + n_bulk, 1.0)  # cells of 2 cm: wall bands 6 cm wide
    return frames, radii


def gap_width(phase: float, side: str) -> float:
    """The prescribed wall gaps (cm) of :func:`breathing_bed_positions`."""
    c = math.cos(2 * math.pi * phase)
    return 1.0 + 0.5 * c if side == "left" else 1.0 - 0.5 * c


def breathing_bed_positions(
    cycles: int, per_cycle: int, *, rows: int = 25, per_row: int = 30, radius: float = 1.0
) -> tuple[list[np.ndarray], np.ndarray]:
    """A bed of ``rows`` rows (one per 2 cm, y ≤ 50) squeezed horizontally between gaps
    :func:`gap_width` at each wall: grain i of a row sits at ``r + G_L + s_i (L − 2r − G_L − G_R)``,
    ``s_i`` evenly spaced in [0, 1], so every row's nearest grain edges are exactly ``G_L`` and ``G_R`` from
    the walls. No vertical motion. Container frame, cm."""
    s = np.linspace(0.0, 1.0, per_row)
    y = np.repeat(1.0 + 2.0 * np.arange(rows), per_row)
    frames = []
    for k in range(cycles * per_cycle):
        phase = (k / per_cycle) % 1.0
        gl, gr = gap_width(phase, "left"), gap_width(phase, "right")
        x = radius + gl + np.tile(s, rows) * (L - 2 * radius - gl - gr)
        frames.append(np.column_stack([x, y]))
    return frames, np.full(rows * per_row, radius)
