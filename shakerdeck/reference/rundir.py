"""Run a generated run directory with the reference integrator (``shakerdeck run RUNDIR --engine reference``).

Reads ``manifest.json`` through :class:`~shakerdeck.rundir.manifest.Manifest` (its ``physics``, ``phases``,
``drive``, ``timestep``, ``dump`` and ``types`` sections, the same for every layout) and
``initial.data`` and writes the same ``dump custom`` file, at the same steps, as the LAMMPS deck does (text, or
LAMMPS's binary layout where the manifest's ``dump.file`` ends in ``.bin``, as LAMMPS decides it):
settle with the walls at rest, then shake them as x0 + A sin(2π f (step − shake_start_step) dt), and during
the average phase write a frame at every step that is a multiple of ``dump.every_steps`` (as LAMMPS's ``dump``
does, the first one at the start of the phase). The dump is written to ``<file>.part`` and renamed when the
last frame is out, so an interrupted run never leaves a dump that looks complete. The flat walls of the
deck's ``fix wall/hertz/viscoelastic`` come from the manifest's ``walls.flat`` block (:func:`flat_walls`).
Each deck step is ``derived.reference_substeps`` Gear steps, which keeps the Gear integrator inside its far
smaller stability region for the damping terms (see :mod:`shakerdeck.specification.derived`); steps in the dump,
progress and errors are deck steps. ``physics.rotation`` false keeps ω = 0, ``physics.torque`` "paper" gives
the paper's printed torques (a diagnostic).

An interrupted run (whatever ``between`` raises after a chunk: a pending Ctrl-C or SIGTERM) saves its state to
``restart/reference.npz`` (the simulation's arrays, the deck step, the dump's length, and a hash of
``manifest.json`` and the data file) and keeps its ``.part`` dump; ``resume=True`` continues from there.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import math
import os
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from shakerdeck.errors import UserError
from shakerdeck.fileio import write_bytes_atomic
from shakerdeck.reference.contact import param_vector
from shakerdeck.reference.integrator import FlatWalls, Simulation, WallDrive, mass_and_inertia
from shakerdeck.rundir import binary_dump
from shakerdeck.rundir.datafile import read_data
from shakerdeck.rundir.manifest import DriveBlock, DumpBlock, Manifest, Phases

Progress = Callable[[int, int], None]
COLUMNS = (
    "id",
    "type",
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "radius",
    "diameter",
    "mass",
    "omegax",
    "omegay",
    "omegaz",
    "fx",
    "fy",
    "fz",
)


class ReferenceRunError(RuntimeError):
    """The reference run failed (lost grains, non-finite state)."""


def _get(m: Manifest, value: Any, path: str) -> Any:
    """``value`` (read through ``m``), or the one-line error that the manifest lacks ``path``."""
    return m.need(path, what="the run directory") if value is None else value


def flat_walls(manifest: Manifest) -> FlatWalls | None:
    """The flat walls of a run directory's deck, from ``manifest["walls"]`` (cm); ``None`` without any.

    ``walls.flat`` lists the planes of the deck's ``fix wall/hertz/viscoelastic``: ``xplane`` [lo, hi] and
    ``ymin`` (side walls acting above it; null: at every height), ``yplane`` [lo, hi] (floor, lid), ``zplane``
    [lo, hi] (a 3D slab's front and back plates); null for a missing plane. Manifests written before that
    block have ``upper = "smooth"`` with ``flat_xlo``,
    ``flat_xhi``, ``flat_ymin`` and the lid at ``height``.
    """
    walls = manifest.walls
    if walls is None:
        return None
    flat = walls.get("flat")
    if flat is None and walls.get("upper") == "smooth":
        flat = {
            "xplane": [walls["flat_xlo"], walls["flat_xhi"]],
            "ymin": walls["flat_ymin"],
            "yplane": [None, walls["height"]],
        }
    if not flat:
        return None
    try:
        xlo, xhi = flat.get("xplane") or (None, None)
        ylo, yhi = flat.get("yplane") or (None, None)
        zlo, zhi = flat.get("zplane") or (None, None)
        out = FlatWalls(xlo=xlo, xhi=xhi, ylo=ylo, yhi=yhi, ymin=flat.get("ymin"), zlo=zlo, zhi=zhi)
        n_planes = len(out.planes())
        out.ymin_value  # noqa: B018 (checks the type)
    except (TypeError, ValueError, AttributeError):
        raise UserError(
            "manifest.json walls.flat is malformed: regenerate the run directory with `shakerdeck generate`"
        ) from None
    return out if n_planes else None


def load_plan(rundir: str | os.PathLike[str]) -> dict[str, Any]:
    """The parts of ``manifest.json`` the reference engine needs, checked."""
    m = Manifest.read(rundir, missing=f"is {rundir} a run directory written by `shakerdeck generate`?")
    phases, dump, drive = m.phases or Phases(), m.dump or DumpBlock(), m.drive or DriveBlock()
    plan = {
        "physics": _get(m, m.physics, "physics"),
        "dt": float(_get(m, m.timestep, "timestep")),
        "settle_steps": int(_get(m, phases.settle_steps, "phases.settle_steps")),
        "shake_start_step": int(_get(m, phases.shake_start_step, "phases.shake_start_step")),
        "transient_steps": int(_get(m, phases.transient_steps, "phases.transient_steps")),
        "average_steps": int(_get(m, phases.average_steps, "phases.average_steps")),
        "dump_every": int(_get(m, dump.every_steps, "dump.every_steps")),
        "dump_file": str(_get(m, dump.file, "dump.file")),
        "columns": list(_get(m, dump.columns, "dump.columns")),
        "dump_group": dump.group or "all",
        "wall_types": [int(t) for t in _get(m, m.types.wall if m.types else None, "types.wall")],
        "data": m.data_file,
        "axis": drive.axis or "x",
        "origin_step": int(
            drive.phase_origin_step
            if drive.phase_origin_step is not None
            else _get(m, phases.shake_start_step, "phases.shake_start_step")
        ),
        "flat_walls": flat_walls(m),
        "substeps": int(1 if m.derived_value("reference_substeps") is None else m.derived_value("reference_substeps")),
    }
    for key in (
        "y_reduced",
        "B",
        "gamma_s",
        "mu",
        "limit_damping",
        "wall_mass",
        "mass_model",
        "density",
        "gravity",
        "dimension",
        "amplitude",
        "frequency",
    ):
        _get(m, plan["physics"].get(key), f"physics.{key}")
    bad = [c for c in plan["columns"] if c not in COLUMNS]
    if bad:
        raise UserError(
            f"manifest dump.columns {bad} are not supported by the reference engine (supported: {', '.join(COLUMNS)})"
        )
    if plan["dt"] <= 0 or plan["dump_every"] <= 0 or plan["substeps"] < 1:
        raise UserError(
            "manifest timestep, dump.every_steps and derived.reference_substeps must be positive: regenerate the run"
        )
    if plan["axis"] not in ("x", "y", "z"):
        raise UserError(f"manifest drive.axis must be x, y or z (got {plan['axis']!r})")
    if plan["dump_group"] not in ("all", "grains"):
        raise UserError(f"manifest dump.group must be 'all' or 'grains' (got {plan['dump_group']!r})")
    return plan


def z_period(data: dict[str, Any], dimension: int) -> float:
    """The z period (cm) of a 3D run's box whose z boundary is periodic (``bounds_flags`` "pp": a slab with
    ``walls.front = "periodic"``), else 0."""
    flags = str(data.get("bounds_flags", "ff ff pp")).split()
    if dimension != 3 or len(flags) < 3 or flags[2] != "pp":
        return 0.0
    lo, hi = data["box"][2]
    return float(hi) - float(lo)


def build_simulation(plan: dict[str, Any], data: dict[str, Any]) -> Simulation:
    """The reference :class:`Simulation` of a run directory's initial state.

    Its time step is the deck's divided by ``plan["substeps"]``, and its step counter counts those Gear steps.
    In 3D (``physics.dimension`` 3) every component of position and spin is integrated, the front and back
    plates are the flat walls' ``zplane`` (rough plates: their particles, in the data file, and the flat
    plates behind them), and a periodic z boundary (``data["bounds_flags"]``) makes z periodic with the box's
    z length.
    """
    ph = plan["physics"]
    is_wall = np.isin(data["types"], plan["wall_types"])
    m, inertia = mass_and_inertia(data["radius"], float(ph["density"]), str(ph["mass_model"]))
    if int(ph["dimension"]) not in (2, 3):
        raise UserError(f"manifest physics.dimension must be 2 or 3 (got {ph['dimension']!r}): regenerate the run")
    if int(ph["dimension"]) == 2 and np.any(data["x"][:, 2] != 0.0):
        raise UserError("initial.data has z != 0 in a 2D run: regenerate the run directory")
    params = param_vector(
        float(ph["y_reduced"]),
        float(ph["B"]),
        float(ph["gamma_s"]),
        float(ph["mu"]),
        bool(ph["limit_damping"]),
        str(ph["wall_mass"]),
        str(ph.get("torque", "physical")),
    )
    rotation = bool(ph.get("rotation", True))
    skin = 0.15 * float(np.max(data["radius"]))
    k = int(plan.get("substeps", 1))
    spins = rotation & ~is_wall[:, None]
    return Simulation(
        x=data["x"],
        v=np.where(is_wall[:, None], 0.0, data["v"]),
        omega=np.where(spins, data["omega"], 0.0),
        radius=data["radius"],
        mass=m,
        inertia=inertia,
        is_wall=is_wall,
        params=params,
        dt=plan["dt"] / k,
        gravity=np.array([0.0, -float(ph["gravity"]), 0.0]),
        skin=skin,
        step=(plan["shake_start_step"] - plan["settle_steps"]) * k,
        walls=plan.get("flat_walls"),
        rotation=rotation,
        period_z=z_period(data, int(ph["dimension"])),
    )


def _frame(
    sim: Simulation, step: int, data: dict[str, Any], sel: np.ndarray, columns: list[str], fh, binary: bool = False
) -> None:
    """Append the frame of deck step ``step`` to ``fh``: text (values as ``%.10g``, as the LAMMPS deck's
    ``dump_modify format float %.10g``) or, with ``binary`` (``fh`` opened in binary mode), LAMMPS's binary
    ``dump custom`` frame, every value a double (:func:`shakerdeck.rundir.binary_dump.frame_bytes`)."""
    x = sim.positions[sel]
    if sim.period_z > 0.0:  # folded into the box, as LAMMPS's periodic z holds the atoms
        zlo = float(data["box"][2][0])
        x[:, 2] = zlo + np.mod(x[:, 2] - zlo, sim.period_z)
    v = sim.velocities[sel]
    w = sim.angular_velocities[sel]
    f = sim.forces[sel]
    cols = {
        "id": data["ids"][sel],
        "type": data["types"][sel],
        "x": x[:, 0],
        "y": x[:, 1],
        "z": x[:, 2],
        "vx": v[:, 0],
        "vy": v[:, 1],
        "vz": v[:, 2],
        "radius": sim.radius[sel],
        "diameter": 2.0 * sim.radius[sel],
        "mass": sim.mass[sel],
        "omegax": w[:, 0],
        "omegay": w[:, 1],
        "omegaz": w[:, 2],
        "fx": f[:, 0],
        "fy": f[:, 1],
        "fz": f[:, 2],
    }
    if binary:
        table = np.column_stack([np.asarray(cols[c], dtype=np.float64) for c in columns])
        fh.write(binary_dump.frame_bytes(step, columns, table, data["box"], data["bounds_flags"]))
        return
    fh.write(
        f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{int(sel.sum())}\nITEM: BOX BOUNDS {data['bounds_flags']}\n"
    )
    for lo, hi in data["box"]:
        fh.write(f"{lo:.10g} {hi:.10g}\n")
    fh.write("ITEM: ATOMS " + " ".join(columns) + "\n")
    table = np.column_stack([cols[c] for c in columns])
    fmt = " ".join("%d" if c in ("id", "type") else "%.10g" for c in columns)
    np.savetxt(fh, table, fmt=fmt)


def _check(sim: Simulation, step: int, data: dict[str, Any], two_d: bool) -> None:
    x = sim.positions
    if not np.all(np.isfinite(x)):
        raise ReferenceRunError(f"non-finite positions at step {step}: the time step is too large")
    grains = ~sim.is_wall
    lost = 0
    for d, (lo, hi) in enumerate(data["box"][: 2 if two_d else 3]):
        if data["bounds_flags"].split()[d] == "pp":
            continue
        lost = max(lost, int(np.sum(grains & ((x[:, d] < lo) | (x[:, d] > hi)))))
    if lost:
        raise ReferenceRunError(
            f"{lost} grain(s) left the box at step {step} (LAMMPS would stop with "
            "'Lost atoms'): raise system.wall_height"
        )


CHECKPOINT = "restart/reference.npz"


def _fingerprint(root: Path, plan: dict[str, Any]) -> str:
    """sha256 of ``manifest.json`` and the data file: a checkpoint belongs to exactly these inputs."""
    h = hashlib.sha256()
    for name in ("manifest.json", plan["data"]):
        h.update((root / name).read_bytes())
    return h.hexdigest()


def _save_checkpoint(
    root: Path, sim: Simulation, done: int, step: int, dump_bytes: int | None, fingerprint: str
) -> None:
    """Write :data:`CHECKPOINT` (temporary file, renamed): the state after ``done`` deck steps."""
    path = root / CHECKPOINT
    path.parent.mkdir(exist_ok=True)
    buf = io.BytesIO()
    # the arrays by name (typed Any: numpy's stubs would take a name for savez's keyword allow_pickle)
    arrays: dict[str, Any] = {
        **sim.state(),
        "position": np.array([done, step, -1 if dump_bytes is None else dump_bytes]),
        "fingerprint": np.array(fingerprint),
    }
    np.savez(buf, **arrays)
    write_bytes_atomic(path, buf.getvalue(), durable=False)


def _load_checkpoint(root: Path, fingerprint: str) -> dict[str, np.ndarray] | None:
    """The checkpoint's arrays if it exists, is readable and belongs to these inputs; else ``None``."""
    path = root / CHECKPOINT
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            state = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile):
        return None
    if str(state.get("fingerprint")) != fingerprint or "position" not in state:
        return None
    return state


def run_reference(
    rundir: str | os.PathLike[str],
    progress: Progress | None = None,
    chunk_steps: int = 2000,
    *,
    resume: bool = False,
    between: Callable[[], None] | None = None,
) -> Path:
    """Run a run directory with the reference engine; returns the dump file's path.

    Parameters
    ----------
    rundir
        Directory written by ``shakerdeck generate``.
    progress
        Called as ``progress(steps_done, steps_total)`` after every chunk.
    chunk_steps
        Steps between progress calls (and lost-grain checks); the result does not depend on it.
    resume
        Continue from the checkpoint ``restart/reference.npz`` that an interrupted run left (the dump is cut back
        to what it held then; the checkpoint stays until the run is done, so a resumed run killed again resumes
        from it): the result is bit-identical to an uninterrupted run. Without a usable checkpoint (none, damaged,
        other inputs, its dump gone) the run starts over.
    between
        Called after every chunk, outside the compiled code, where the run can be continued: whatever it raises
        (a pending Ctrl-C or SIGTERM) propagates once the state is saved to the checkpoint.
    """
    root = Path(rundir)
    plan = load_plan(root)
    data = read_data(root / plan["data"])
    two_d = int(plan["physics"]["dimension"]) == 2
    data["bounds_flags"] = _boundary_flags(root, two_d)
    sim = build_simulation(plan, data)
    sub = int(plan["substeps"])
    sel = ~sim.is_wall if plan["dump_group"] == "grains" else np.ones(len(sim.radius), bool)
    settle, transient = plan["settle_steps"], plan["transient_steps"]
    total = settle + transient + plan["average_steps"]
    fingerprint = _fingerprint(root, plan)
    out = root / plan["dump_file"]
    part = out.with_name(out.name + ".part")
    done = 0
    step = plan["shake_start_step"] - settle  # deck steps; the simulation counts sub times more
    dump_bytes: int | None = None  # bytes of the dump written so far (None: not started)
    saved = _load_checkpoint(root, fingerprint) if resume else None
    if saved is not None:
        done, step, nbytes = (int(v) for v in saved["position"])
        sim.restore(saved)
        if nbytes >= 0:
            if not part.is_file() or part.stat().st_size < nbytes:
                saved = None  # the dump it continues is gone: start over
                sim = build_simulation(plan, data)
                done, step = 0, plan["shake_start_step"] - settle
            else:
                dump_bytes = nbytes
    if saved is None:  # a fresh start: an older checkpoint must not be continued later
        (root / CHECKPOINT).unlink(missing_ok=True)
    fh = None

    def advance(n: int) -> None:
        nonlocal done, step
        while n > 0:
            k = min(n, chunk_steps)
            sim.run(k * sub)
            n -= k
            done += k
            step += k
            _check(sim, step, data, two_d)
            if progress is not None:
                progress(done, total)
            if between is not None:
                try:
                    between()
                except BaseException:
                    with contextlib.suppress(OSError):  # no room for it: the interruption still stands
                        if fh is not None:
                            fh.flush()
                        _save_checkpoint(root, sim, done, step, None if fh is None else fh.tell(), fingerprint)
                    raise

    try:
        advance(max(0, settle - done))
        if not sim.shaking:
            ph = plan["physics"]
            sim.start_shaking(
                WallDrive(
                    amplitude=float(ph["amplitude"]),
                    frequency=float(ph["frequency"]),
                    axis="xyz".index(plan["axis"]),
                    origin_step=plan["origin_step"] * sub,
                )
            )
        advance(max(0, settle + transient - done))
        out.parent.mkdir(parents=True, exist_ok=True)
        every = plan["dump_every"]
        end = step + (total - done)
        if dump_bytes is not None:
            with open(part, "r+b") as cut:
                cut.truncate(dump_bytes)
        binary = binary_dump.is_binary_name(out)
        with open(part, ("w" if dump_bytes is None else "a") + ("b" if binary else "")) as fh:
            while True:
                if step % every == 0:
                    _frame(sim, step, data, sel, plan["columns"], fh, binary)
                if step >= end:
                    break
                nxt = min(end, (step // every + 1) * every)
                advance(nxt - step)
        fh = None
        os.replace(part, out)
        (root / CHECKPOINT).unlink(missing_ok=True)
    except BaseException:
        if not (root / CHECKPOINT).is_file():  # nothing to continue from: no partial dump either
            part.unlink(missing_ok=True)
        raise
    return out


def _boundary_flags(root: Path, two_d: bool) -> str:
    """``ITEM: BOX BOUNDS`` flags from the deck's ``boundary`` line (default ``ff ff pp``)."""
    deck = root / "in.lammps"
    flags = ["f", "f", "p" if two_d else "f"]
    if deck.is_file():
        for line in deck.read_text().splitlines():
            w = line.split("#")[0].split()
            if len(w) == 4 and w[0] == "boundary":
                flags = w[1:]
    return " ".join(f if len(f) == 2 else f * 2 for f in flags)


def estimate_seconds(rundir: str | os.PathLike[str], atom_steps_per_second: float = 5e6) -> float:
    """Rough wall time (s) of a reference run at the given speed (atom-steps per second of Gear steps)."""
    plan = load_plan(rundir)
    data = read_data(Path(rundir) / plan["data"])
    steps = (plan["settle_steps"] + plan["transient_steps"] + plan["average_steps"]) * plan["substeps"]
    return float(len(data["ids"]) * steps / atom_steps_per_second) if math.isfinite(steps) else math.inf
