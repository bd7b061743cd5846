"""Spec -> run directory: initial data file, rendered deck, manifest (cgs units).

:func:`generate` writes ``RUNDIR`` atomically (a temporary sibling, renamed at the end), so a run directory
that exists is complete. Decks follow the marker contract of docs/CONTRACTS.md (``# shakerdeck:system-begin``
/ ``-end``, ``# shakerdeck:phase NAME`` each ending with one ``run N``).
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import json
import os
import shutil
import warnings
from pathlib import Path
from typing import Any

import jinja2
import numpy as np

from shakerdeck import __version__
from shakerdeck.deck import geometry, meshes
from shakerdeck.deck.manifest_layout import MANIFEST_FILE, MANIFEST_SCHEMA
from shakerdeck.deck.stock import class_ids, flat_plate_coefficients, liggghts_matrices, stock_coefficients
from shakerdeck.deck.strings import deck_text, deck_word, escaped_strings
from shakerdeck.errors import UserError, refuse_dangling_link
from shakerdeck.fileio import staging_folder
from shakerdeck.lockfile import is_locked, run_lock
from shakerdeck.resources import templates_dir
from shakerdeck.specification import sizes
from shakerdeck.specification.derived import derived as compute_derived
from shakerdeck.specification.limits import check_limits
from shakerdeck.specification.schema import Spec

ENGINES = ("lammps", "liggghts")
MODELS = ("exact", "stock")
#: the averaging dump's file per ``[run] dump_format`` (LAMMPS writes a dump whose name ends in .bin as binary)
DUMP_FILES = {"binary": "dumps/dump.avg.bin", "text": "dumps/dump.avg.txt"}
DUMP_COLUMNS = ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", "mass", "omegaz"]
MOVIE_FILE = "dumps/dump.movie.txt"
MOVIE_COLUMNS = ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius"]
DATA_NAME = "initial.data"
WALL_DENSITY_FACTOR = 1.0e9  # stock models: wall particles ~infinitely heavy, so m_eff -> grain mass


def dump_format(spec: Spec, engine: str) -> str:
    """The averaging dump's format: ``[run] dump_format``, text for LIGGGHTS (whose binary layout, that of
    LAMMPS before 2020, has no column names and is not read here)."""
    return "text" if engine == "liggghts" else spec.run.dump_format


def dump_file(spec: Spec, engine: str) -> str:
    """The averaging dump's file, relative to the run folder."""
    return DUMP_FILES[dump_format(spec, engine)]


def template_name(engine: str, model: str) -> str:
    """Template file for an engine/model pair."""
    if engine == "liggghts":
        return "liggghts.in.j2"
    return f"lammps_{model}.in.j2"


def template_files(engine: str, model: str) -> list[str]:
    """The template and the templates it extends (all of them enter the template hash)."""
    name = template_name(engine, model)
    return [name, "lammps_exact.in.j2"] if name == "lammps_stock.in.j2" else [name]


def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(templates_dir())),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=False,
        autoescape=False,
    )


def box_bounds(spec: Spec, H: float) -> dict[str, float]:
    """Simulation box (cm): the container with its wall particles, swept by the drive, plus a margin."""
    s, A = spec.system, spec.drive.amplitude
    pad = 3.0 * s.radius_max
    box = {"xlo": -A - pad, "xhi": s.width + A + pad, "ylo": -pad, "yhi": H + pad}
    if s.dimension == 3:  # plates z = 0 and z = D (their particles outside), or the period D
        D = sizes.depth(spec)
        box.update({"zlo": 0.0, "zhi": D} if spec.walls.front == "periodic" else {"zlo": -pad, "zhi": D + pad})
    return box


def interior_bounds(spec: Spec, H: float) -> dict[str, float]:
    """Container interior at rest (cm) widened by r_max; a grain centre outside it has left the container."""
    r = spec.system.radius_max
    out = {"xlo": -r, "xhi": spec.system.width + r, "ylo": -r, "yhi": H + r}
    if spec.system.dimension == 3 and spec.walls.front != "periodic":  # between the plates
        out.update({"zlo": -r, "zhi": sizes.depth(spec) + r})
    return out


def _versions(engine: str, model: str) -> dict[str, str]:
    versions = {"shakerdeck": __version__}
    if engine == "lammps":
        from shakerdeck.plugins.lammps_runtime import lammps_version

        try:
            versions["lammps"] = lammps_version()
        except Exception as exc:  # LAMMPS missing or broken: record, do not fail generation
            versions["lammps"] = f"unavailable ({exc.__class__.__name__})"
        if model == "exact":
            from shakerdeck.plugins import plugin_info

            info = plugin_info()
            versions["plugin"] = f"{info['style']} for LAMMPS {info['lammps_version']} ({info['path']})"
    else:
        versions["liggghts"] = "3.8.0 (Debian package, not probed at generation)"
    return versions


PAPER_TORQUE_WARNING = (
    'DIAGNOSTIC ONLY, NOT THE PHYSICAL MODEL: material.torque = "paper" gives the torques as '
    "the paper prints them, M_i = F R_i, M_j = -F R_j (the sphere of the higher atom id gets "
    "the opposite of its physical torque, which anti-damps its spin and depends on pair "
    "order); a flat wall contact has one sphere, whose torque stays the physical one"
)


def flat_planes(spec: Spec, conf: geometry.Configuration) -> dict[str, Any] | None:
    """Planes of the deck's ``fix wall/hertz/viscoelastic`` (cm), ``None`` if it has none.

    ``xplane`` [lo, hi]: the side walls, at the inner faces with ``walls.side = "smooth"``, else (with
    ``walls.upper = "smooth"``) just outside the rough walls' deepest cusp, acting above ``ymin`` = the topmost
    side-wall particle's centre (null: at every height); ``yplane`` [lo, hi]: the floor (``walls.bottom =
    "smooth"``) and the lid (``walls.upper = "smooth"``), null for a missing one; 3D only: ``zplane`` [lo, hi]:
    the front and back plates (``walls.front = "smooth"``: z = 0 and D; ``"rough"`` with ``upper = "smooth"``: just
    outside the rough plates' deepest hole, at every height, so that they continue the plates above the rough
    height and no grain in a hole ever touches them), null with ``"periodic"``.
    """
    w, L = spec.walls, spec.system.width
    xplane, ymin = None, None
    if w.side == "smooth":
        xplane = [0.0, L]
    elif w.upper == "smooth":
        off = geometry.flat_wall_offset(spec)
        xplane, ymin = [-off, L + off], conf.rough_top
    ylo = 0.0 if w.bottom == "smooth" else None
    yhi = conf.wall_height if w.upper == "smooth" else None
    yplane = None if ylo is None and yhi is None else [ylo, yhi]
    zplane = None
    if spec.system.dimension == 3 and w.front == "smooth":
        zplane = [0.0, conf.depth]
    elif spec.system.dimension == 3 and w.front == "rough" and w.upper == "smooth":
        off = max(geometry.plate_cusp_depth(spec), 0.0) + 0.05 * spec.system.radius_min
        zplane = [-off, conf.depth + off]
    if xplane is None and yplane is None and zplane is None:
        return None
    if spec.system.dimension == 3:  # a 2D manifest keeps exactly its keys
        return {"xplane": xplane, "ymin": ymin, "yplane": yplane, "zplane": zplane}
    return {"xplane": xplane, "ymin": ymin, "yplane": yplane}


def _walls_why(spec: Spec) -> str:
    w = spec.walls
    parts = []
    if w.side == "smooth":
        parts.append("flat side walls at the inner faces x = 0 and x = L at every height (walls.side = smooth)")
    elif w.upper == "smooth":
        parts.append(
            "rough particle side walls up to rough_height (clear of the settled bed, which therefore "
            "only touches rough walls); flat walls with the same contact law above them, which cost "
            "nothing while no grain is there"
        )
    else:
        parts.append("attached particles all the way up to the lid (walls.upper = particles)")
    parts.append("a flat lid moving with the drive" if w.upper == "smooth" else "a lid of attached particles")
    parts.append(
        "a flat floor at y = 0 (walls.bottom = smooth)"
        if w.bottom == "smooth"
        else "a rough bottom of attached particles"
    )
    return "; ".join(parts)


def movie_dump(spec: Spec, d: dict[str, Any]) -> dict[str, Any] | None:
    """The optional movie dump (``[run] movie_every`` s > 0): all atoms during the averaged cycles, about every
    ``movie_every`` seconds: a whole number of frames per drive period where a divisor of ``steps_per_cycle``
    lies within 10 % of T / movie_every (whole periods above T), else ``movie_every`` rounded to whole steps;
    ``None`` without one. The analysis dump is apart and unchanged."""
    every_s = spec.run.movie_every
    if every_s <= 0:
        return None
    spc = d["steps_per_cycle"]
    target = d["period"] / every_s
    if target < 1.0:
        every = spc * max(1, round(1.0 / target))
    else:
        divisors = [n for n in range(1, spc + 1) if spc % n == 0]
        n = min(divisors, key=lambda k: (abs(k - target), -k))
        every = spc // n if abs(n - target) <= 0.1 * target else max(1, round(every_s / d["timestep"]))
    return {
        "file": MOVIE_FILE,
        "every_steps": every,
        "every_s": every * d["timestep"],
        "frames_per_cycle": spc / every,
        "columns": MOVIE_COLUMNS,
        "group": "all",
        "frames": d["average_steps"] // every + 1,
    }


def walls_block(spec: Spec, conf: geometry.Configuration) -> dict[str, Any]:
    """The container's walls as the deck and the manifest describe them (cm)."""
    bed = sizes.bed_height_estimate(spec)
    w = spec.walls
    return {
        "side": w.side,
        "bottom": w.bottom,
        "side_radius": w.side_radius,
        "bottom_radius": w.bottom_radius,
        "side_radius_range": list(sizes.wall_radius_range(spec, "side")),
        "bottom_radius_range": list(sizes.wall_radius_range(spec, "bottom")),
        "upper": w.upper,
        "height": conf.wall_height,
        "rough_height": conf.rough_height,
        # the flat walls, stored once: the planes of the deck's fix wall/hertz/viscoelastic
        "flat": flat_planes(spec, conf),
        "bed_height": bed,
        "rough_factor": conf.rough_height / bed,
        "height_factor": conf.wall_height / bed,
        "why": _walls_why(spec),
    }


#: the keys of :func:`walls_block` and :func:`slab_block` (which the deck header prints) whose values the manifest
#: holds elsewhere: the spec's ``[walls]`` and ``[system]`` inputs, ``derived.wall_height``,
#: ``derived.bed_height_estimate`` and ``derived.depth`` (:mod:`shakerdeck.deck.manifest_layout`)
WALLS_ELSEWHERE = ("side", "bottom", "side_radius", "bottom_radius", "upper", "height", "bed_height")
SLAB_ELSEWHERE = ("depth", "front", "n_grains_per")


def slab_block(
    spec: Spec, conf: geometry.Configuration, model: str = "exact", engine: str = "lammps"
) -> dict[str, Any] | None:
    """A 3D slab as the deck header and the manifest describe it (cm); ``None`` in 2D. ``model``, ``engine``: the
    deck's (the stock LAMMPS deck's smooth plates are a region's faces, the LIGGGHTS deck's two meshes)."""
    if spec.system.dimension == 2:
        return None
    front = spec.walls.front
    n_plates = int(np.count_nonzero(np.isin(conf.side, ("front", "back"))))
    above = (
        ", continued above by flat plates"
        if spec.walls.upper == "smooth"
        else " up to the lid (walls.upper = particles)"
    )
    why = {
        "rough": "attached particles of the side walls' radii on square lattices tangent to z = 0 and z = D, "
        f"moved with the side walls (fix move wiggle, z held){above}",
        "smooth": (
            "flat plates z = 0 and z = D of the same contact law (the flat walls' zplane), moving with the drive"
            if model == "exact"
            else "flat plates z = 0 and z = D, two triangle meshes (STL files in meshes/) moving with the drive "
            "(fix move/mesh, fix wall/gran mesh: the stock law, see the deviation below)"
            if engine == "liggghts"
            else "flat plates z = 0 and z = D, the z faces of a region "
            "moving with the drive (fix wall/gran/region: the stock law, see the deviation below)"
        ),
        "periodic": "no plates: z is periodic with period D (the limit of an infinitely deep box)",
    }[str(front)]
    s = spec.system
    n_2d = sizes.grain_count(
        dataclasses.replace(spec, system=dataclasses.replace(s, dimension=2, depth=None, n_grains_per=None))
    )
    n_walls_2d = len(geometry._walls_2d(spec, np.random.default_rng(0), conf.wall_height)[0])
    return {
        "depth": conf.depth,
        "depth_diameters": conf.depth / (s.radius_min + s.radius_max),
        "front": front,
        "rows": len(geometry.wall_rows(spec)),
        "n_plates": n_plates,
        "n_side": conf.n_walls - n_plates,
        "why": why,
        "n_grains_per": s.n_grains_per,
        "cost_ratio": conf.n / max(1, n_2d + n_walls_2d),
    }


#: the header's remark on a 3D slab's work per grain (the ``expected cost`` line), by its plates and deck; each
#: is the text after "the atoms of the 2D box of the same spec, ", its lines broken as the header's ("\n#   ")
_PAPER_SLAB = (
    "the paper's slab at D = 3 mean diameters between rough plates ran a shaken cycle in ~17 x the 2D\n"
    "#   box's time, 2990 grains and 28993 wall particles on one core"
)
_SLAB_WORK = {
    "rough": (
        "and more work per grain (in a thin\n#   slab every grain has plate particles within its cutoff; the paper's "
        "slab at D = 3 mean diameters ran a shaken\n#   cycle in ~17 x the 2D box's time, 2990 grains and 28993 wall "
        "particles on one core)"
    ),
    "smooth-exact": "and the work per grain of a 3D\n#   packing (the plates are the plugin's flat walls, no plate "
    "particles: each grain near a plate is tested against\n#   its plane each step;\n#   ",
    "smooth-stock-lammps": "and the work per grain of a 3D\n#   packing (the plates are a region's faces, no plate "
    "particles: every grain is tested against the region each step,\n#   once per radius class's fix;\n#   ",
    "smooth-stock-liggghts": "and the work per grain of a 3D\n#   packing (the plates are two meshes, no plate "
    "particles: every grain is tested against their 4 triangles each step;\n#   ",
    "periodic": "and the work per grain of a 3D\n#   packing (no plates: the grains near z = 0 and z = D interact "
    "with the ghost images of those across the period;\n#   ",
}


def slab_work(spec: Spec, engine: str, model: str) -> str:
    """The deck header's remark on a 3D slab's work per grain, true of its plates (``walls.front``) and of the deck
    (``engine``, ``model``: the smooth plates are the plugin's walls, a region's faces or two meshes)."""
    front = str(spec.walls.front)
    if front == "rough":
        return _SLAB_WORK["rough"]
    key = front if front == "periodic" else f"smooth-{model}" if model == "exact" else f"smooth-stock-{engine}"
    return _SLAB_WORK[key] + _PAPER_SLAB + ")"


def stock_plates(spec: Spec, d: dict[str, Any], model: str) -> dict[str, Any] | None:
    """The stock decks' smooth front and back plates (3D, ``walls.front = "smooth"``): the planes z = 0 and z = D
    (cm) moving with the drive (stock LAMMPS: the faces of a moving region; LIGGGHTS: two moving meshes,
    :mod:`shakerdeck.deck.meshes`), and each radius class's coefficients against them
    (:func:`shakerdeck.deck.stock.flat_plate_coefficients`); ``None`` otherwise."""
    if model != "stock" or spec.system.dimension == 2 or spec.walls.front != "smooth":
        return None
    return {"zplane": [0.0, sizes.depth(spec)], **flat_plate_coefficients(spec, d)}


def _particle_walls_only(spec: Spec, engine: str, model: str) -> Spec:
    """Stock and LIGGGHTS decks have no plugin fix for flat walls: they keep particle walls up to the lid, and
    cannot express a smooth side or bottom, nor the paper's torques (one-line errors)."""
    if engine != "liggghts" and model != "stock":
        return spec
    deck = "the LIGGGHTS deck" if engine == "liggghts" else "the stock LAMMPS deck"
    w, src = spec.walls, spec.source
    for key in ("side", "bottom"):
        if getattr(w, key) == "smooth":
            raise UserError(
                f'{src}: [walls] {key} = "smooth" cannot be expressed by {deck} (no flat wall with '
                "the paper's contact law); use --engine lammps --model exact or rough walls"
            )
    if spec.material.torque == "paper":
        raise UserError(
            f'{src}: [material] torque = "paper" cannot be expressed by {deck} (its pair style has '
            'no such torque); use --engine lammps --model exact or torque = "physical"'
        )
    if w.upper == "smooth":
        return dataclasses.replace(spec, walls=dataclasses.replace(w, upper="particles"))
    return spec


def fused_integrator(spec: Spec, engine: str, model: str) -> bool:
    """Whether the deck uses the plugin's fix shaker/integrate (``[run] integrator = "fused"``): only the exact
    LAMMPS deck, the one that loads the plugin; the stock-model and LIGGGHTS decks keep the stock fixes."""
    return spec.run.integrator == "fused" and engine == "lammps" and model == "exact"


def render(
    spec: Spec,
    d: dict[str, Any],
    conf: geometry.Configuration,
    *,
    seed: int,
    engine: str,
    model: str,
    stock: dict[str, Any] | None,
) -> tuple[str, str]:
    """Rendered deck text and the template's sha256."""
    name = template_name(engine, model)
    env = _environment()
    template = env.get_template(name)
    plugin_path = ""
    if engine == "lammps" and model == "exact":
        from shakerdeck.plugins import plugin_path as _pp

        plugin_path = deck_word(_pp(), "the plugin file (or $SHAKERDECK_PLUGIN)")
    H = conf.wall_height
    walls = walls_block(spec, conf)
    plates = stock_plates(spec, d, model)
    plate_meshes = meshes.plates(spec, H, conf.depth) if engine == "liggghts" else []
    # the LIGGGHTS plates' material: one type past the grains' and walls', declared by the data file, no atom's
    mesh_type = stock["n_types"] + 1 if plate_meshes and stock is not None else None
    if stock is not None:  # the stock decks have no plugin flat walls: their plates are a region's walls
        walls = {**walls, "flat": None}
    ctx = {
        "walls": walls,
        "plates": plates,
        "slab": slab_block(spec, conf, model, engine),
        "slab_work": slab_work(spec, engine, model) if spec.system.dimension == 3 else "",
        "meshes": plate_meshes,  # Plate objects: the template reads .file, .fix_id, .x, .y
        "mesh_type": mesh_type,
        "version": __version__,
        # every string a user controls passes deck_text (control characters escaped): the spec's values, and
        # the spec file's name, which the header keeps readable
        "spec": escaped_strings(spec.to_dict()),
        "spec_source": deck_text(spec.source),
        "seed": seed,
        "template_name": name,
        "d": d,
        "n_grains": conf.n_grains,
        "n_walls": conf.n_walls,
        "data_name": DATA_NAME,
        "deck_name": "in.liggghts" if engine == "liggghts" else "in.lammps",
        "plugin_path": plugin_path,
        "fused": fused_integrator(spec, engine, model),
        "density_keyword": "density/disc" if spec.system.mass_model == "disc" else "density",
        "wall_density": spec.system.density * WALL_DENSITY_FACTOR,
        "interior": {k: f"{v:.10g}" for k, v in interior_bounds(spec, H).items()},
        "paper_torque_warning": PAPER_TORQUE_WARNING,
        "dump_file": dump_file(spec, engine),
        "dump_binary": dump_format(spec, engine) == "binary",
        "dump_columns": DUMP_COLUMNS,
        "movie": movie_dump(spec, d),
        "stock": stock,
        "class_ids": class_ids(conf, stock) if stock is not None else {},
        "matrices": liggghts_matrices(stock, plates if mesh_type else None) if stock is not None else {},
        "n_material_types": mesh_type or (stock["n_types"] if stock is not None else 0),
    }
    text = template.render(**ctx)
    hasher = hashlib.sha256()
    for used in template_files(engine, model):
        hasher.update((templates_dir() / used).read_bytes())
    digest = hasher.hexdigest()
    return text, f"sha256:{digest}"


def generate(
    spec: Spec,
    rundir: str | os.PathLike[str],
    *,
    seed: int | None = None,
    engine: str = "lammps",
    model: str = "exact",
    force: bool = False,
    run_engine: str | None = None,
) -> Path:
    """Write a complete run directory for ``spec``; returns its path.

    Parameters
    ----------
    spec
        A validated spec.
    rundir
        Target directory; it must not exist unless ``force``: then it must be a run directory (it holds
        ``manifest.json``) that no live run holds, and it is replaced (under its run lock). Any other folder is
        a :class:`UserError` and is left as it was; an unwritable parent is a :class:`UserError` with exit 1.
    seed
        Seed of the initial configuration (default ``spec.run.seed``).
    engine, model
        ``lammps`` with ``exact`` (plugin) or ``stock`` (``pair granular``); ``liggghts`` (stock only).
    run_engine
        The engine ``shakerdeck run RUNDIR`` runs, recorded as the manifest's ``engine`` (default: the deck's
        ``engine``; a study's reference points have a LAMMPS deck and ``reference`` here). The manifest is
        written once, here, and nothing else rewrites it.
    """
    if engine not in ENGINES:
        raise UserError(f"--engine must be one of {', '.join(ENGINES)} (got {engine!r})")
    if model not in MODELS:
        raise UserError(f"--model must be one of {', '.join(MODELS)} (got {model!r})")
    if engine == "liggghts" and model == "exact":
        model = "stock"  # LIGGGHTS has no run-time plugins: its deck is always an approximation
    if engine == "liggghts" and spec.system.mass_model != "sphere":
        raise UserError(
            f'{spec.source}: [system] mass_model = "{spec.system.mass_model}" is not available '
            "for LIGGGHTS decks (sphere masses only); use --engine lammps or mass_model = sphere"
        )
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 1):
        raise UserError(f"--seed must be a positive integer (got {seed!r})")
    seed = spec.run.seed if seed is None else seed
    refuse_dangling_link(rundir)
    target = Path(rundir).resolve()
    _check_target(target, force)

    spec = _particle_walls_only(spec, engine, model)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)  # an overflow is refused by check_limits, by name
        d = compute_derived(spec)
    check_limits(spec, d)
    conf = geometry.build(spec, seed=seed)
    stock = stock_coefficients(spec, d) if model == "stock" else None
    text, template_hash = render(spec, d, conf, seed=seed, engine=engine, model=model, stock=stock)
    deck_name = "in.liggghts" if engine == "liggghts" else "in.lammps"
    box = box_bounds(spec, conf.wall_height)

    grain_types = [c["type"] for c in stock["classes"]] if stock is not None else [1]
    # schema 2 (docs/CONTRACTS.md): each fact once, the inputs in `spec`, the derived quantities in `derived`
    walls = {k: v for k, v in walls_block(spec, conf).items() if k not in WALLS_ELSEWHERE}
    slab = slab_block(spec, conf, model, engine)
    plate_meshes = meshes.plates(spec, conf.wall_height, conf.depth) if engine == "liggghts" else []
    files: dict[str, Any] = {"deck": deck_name, "data": DATA_NAME}
    if plate_meshes:  # the LIGGGHTS deck's smooth plates: STL files the deck reads
        files["meshes"] = [p.file for p in plate_meshes]
    manifest: dict[str, Any] = {
        "manifest_schema": MANIFEST_SCHEMA,
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "seed": seed,
        "walls_seed": geometry.walls_seed(spec, seed),
        "engine": engine if run_engine is None else run_engine,
        "model": model,
        "spec": spec.to_dict(),
        "derived": d,
        "drive": {"axis": "x"},
        "types": {"grain": grain_types, "wall": [2]},
        "box": box,
        "container": {"n_wall_particles": conf.n_walls},
        "walls": walls,
        **({"slab": {k: v for k, v in slab.items() if k not in SLAB_ELSEWHERE}} if slab is not None else {}),
        "dump": {"file": dump_file(spec, engine), "columns": DUMP_COLUMNS, "group": "grains"},
        "movie_dump": movie_dump(spec, d),
        "restart": {"dir": "restart"},
        "versions": _versions(engine, model),
        "template": template_name(engine, model),
        "template_hash": template_hash,
        "files": files,
    }
    if stock is not None:
        manifest["approximation"] = {
            "radius_classes": stock["classes"],
            "pairs": stock["pairs"],
            "deviation": stock["deviation"],
        }
        plates = stock_plates(spec, d, model)
        if plates is not None:
            manifest["approximation"]["flat_plates"] = plates
    if spec.material.torque == "paper":
        manifest["diagnostic"] = PAPER_TORQUE_WARNING

    tmp = _staging_folder(target)
    try:
        wall_density = spec.system.density * (WALL_DENSITY_FACTOR if stock is not None else 1.0)
        geometry.write_data(
            conf,
            tmp / DATA_NAME,
            box=box,
            density=spec.system.density,
            wall_density=wall_density,
            # LIGGGHTS: one more type for the plates' meshes (a mesh's material needs an atom type)
            n_types=stock["n_types"] + (1 if plate_meshes else 0) if engine == "liggghts" and stock else 2,
            title=f"shakerdeck {__version__} initial configuration, seed {seed}",
        )
        (tmp / deck_name).write_text(text)
        meshes.write_plates(tmp, plate_meshes)
        (tmp / "dumps").mkdir()
        (tmp / "restart").mkdir()
        (tmp / MANIFEST_FILE).write_text(json.dumps(manifest, indent=1, allow_nan=False) + "\n")
        os.chmod(tmp, 0o755)
        if target.exists():
            _check_target(target, force)
            old = target.with_name(f".{target.name}.old-{os.getpid()}")
            # the mesh folder is generate's even where the new deck has none (an old LIGGGHTS smooth-plate deck's)
            kept = user_entries(target, {p.name for p in tmp.iterdir()} | {meshes.MESH_DIR})
            with run_lock(target):  # no run can start in the old folder while it is swapped out
                target.rename(old)
                tmp.rename(target)
                for name in kept:  # the user's own files stay (moved in before the old folder goes)
                    (old / name).rename(target / name)
            shutil.rmtree(old, ignore_errors=True)
            if kept:
                warnings.warn(
                    f"{target}: --force kept {', '.join(kept)} (not written by shakerdeck) in the new run folder",
                    stacklevel=2,
                )
        else:
            tmp.rename(target)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise UserError(
            f"cannot write the run directory {target} ({exc.strerror or exc}); nothing was written", exit_code=1
        ) from exc
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return target


#: what a run, an analysis or a movie writes into a run folder (``generate --force`` replaces these with the
#: rest of the old folder; anything else is the user's and is kept)
RUN_OUTPUTS = (
    "status.json",
    ".run.lock",
    "log.lammps",
    "log.liggghts",
    "engine.in",
    "final.dump",
    "analysis*",
    "movie.gif",
    "movie.mp4",
    "frame-*.png",
    "*.part",
    ".*.tmp",
    "*.tmp",
)


def user_entries(rundir: Path, generated: set[str]) -> list[str]:
    """Top-level names in ``rundir`` that neither ``generate`` (``generated``) nor a run, analysis or movie
    (:data:`RUN_OUTPUTS`) writes: the user's own files, sorted."""
    import fnmatch

    return sorted(
        p.name
        for p in rundir.iterdir()
        if p.name not in generated and not any(fnmatch.fnmatch(p.name, pat) for pat in RUN_OUTPUTS)
    )


def _check_target(target: Path, force: bool) -> None:
    """``-o`` may name a new folder, or with ``force`` a run folder (``manifest.json``) that no run holds."""
    if not target.exists():
        return
    if not force:
        raise UserError(f"run directory {target} exists; choose another -o or pass --force to replace it")
    if not target.is_dir():
        raise UserError(f"{target} is a file, not a run directory; --force replaces run directories only")
    if not (target / MANIFEST_FILE).is_file():
        raise UserError(
            f"{target} is not a run directory (no {MANIFEST_FILE}); --force replaces only folders "
            "made by `shakerdeck generate`, so nothing in it was touched: choose another -o"
        )
    if is_locked(target):
        raise UserError(
            f"{target} is being run right now; --force would delete it under the running process: "
            "wait for the run or stop it first"
        )


def _staging_folder(target: Path) -> Path:
    """A fresh temporary sibling of ``target`` (its parent created), or a one-line UserError."""
    for up in (target.parent, *target.parent.parents):
        if up.exists():
            if not up.is_dir():
                raise UserError(f"cannot create {target}: {up} is a file, not a folder; choose another -o")
            break
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        return staging_folder(target, "tmp")
    except OSError as exc:
        raise UserError(
            f"cannot create {target} ({exc.strerror or exc}: {exc.filename or target.parent}); choose a writable -o",
            exit_code=1,
        ) from exc
