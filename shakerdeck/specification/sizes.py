"""Sizes derived from a spec before any particle is placed: initial lattice, fill height, bed height, wall height,
wall particle radii, and in 3D the slab's depth and grain count (cm).

3D (``[system] dimension = 3``): the slab's depth D is ``[system] depth`` (cm; "auto" = 3 mean diameters,
6 r̄). Its settled bed height is N · 4/3 π⟨r³⟩ / (φ₃ L D) with the volume fraction φ₃ = 0.60 of a settled
polydisperse sphere bed; the 2D bed's is N₂ π⟨r²⟩ / (φ₂ L), φ₂ = 0.82. Equal heights give the rule of
``n_grains_per = "cross_section"`` (:func:`slab_grains`): N₃ = N₂ · (φ₃/φ₂) · D · π⟨r²⟩ / (4/3 π⟨r³⟩), N scaling
with the depth (paper radii, D = 6 cm: N₃ ≈ 2.9 N₂).

They live with the spec (not with the geometry that uses them) so that derived quantities and the geometry both
import them and nothing imports back.
"""

from __future__ import annotations

import math

from shakerdeck.errors import UserError
from shakerdeck.specification.schema import AUTO, GRAINS, Spec

CELL_FACTOR = 2.2  # lattice cell side in units of r_max
PACKING_ESTIMATE = 0.82  # 2D area fraction of a settled polydisperse bed (for the bed-height estimate)
PACKING_ESTIMATE_3D = 0.60  # 3D volume fraction of a settled polydisperse sphere bed
AUTO_DEPTH_DIAMETERS = 3.0  # [system] depth = "auto": this many mean grain diameters
AUTO_WALL_FACTOR = 25.0  # wall_height = "auto": this many settled bed heights
AUTO_ROUGH_FACTOR = 3.5  # walls.rough_height = "auto": this many settled bed heights of rough side walls


def wall_radius_range(spec: Spec, wall: str) -> tuple[float, float]:
    """(smallest, largest) radius (cm) of the particles of the ``"side"`` (also lid) or ``"bottom"`` wall.

    ``walls.side_radius`` / ``bottom_radius`` = "grains": the grains' [radius_min, radius_max]; a number: that
    one radius.
    """
    value = {"side": spec.walls.side_radius, "bottom": spec.walls.bottom_radius}[wall]
    if value == GRAINS:
        return spec.system.radius_min, spec.system.radius_max
    return float(value), float(value)


def mean_square_radius(r_min: float, r_max: float) -> float:
    """<r²> of radii uniform in [r_min, r_max] (cm²)."""
    return (r_min**2 + r_min * r_max + r_max**2) / 3.0


def mean_cube_radius(r_min: float, r_max: float) -> float:
    """<r³> of radii uniform in [r_min, r_max] (cm³)."""
    return (r_min + r_max) * (r_min**2 + r_max**2) / 4.0


def depth(spec: Spec) -> float:
    """Inner depth D of a 3D slab (cm): ``[system] depth``, "auto" = 3 mean diameters; 0 in 2D."""
    s = spec.system
    if s.dimension == 2:
        return 0.0
    if s.depth is None or isinstance(s.depth, str):  # AUTO (the schema's 3D default for an unset depth)
        return AUTO_DEPTH_DIAMETERS * (s.radius_min + s.radius_max)
    return float(s.depth)


def slab_grains(n_2d: int, spec: Spec) -> int:
    """Grains of a slab of depth ``depth(spec)`` whose settled bed is as high as that of ``n_2d`` grains in
    the 2D box of the same width: N₃ = N₂ (φ₃/φ₂) D π⟨r²⟩ / (4/3 π⟨r³⟩), rounded (at least 1)."""
    s = spec.system
    area = math.pi * mean_square_radius(s.radius_min, s.radius_max)
    volume = 4.0 / 3.0 * math.pi * mean_cube_radius(s.radius_min, s.radius_max)
    return max(1, round(n_2d * PACKING_ESTIMATE_3D / PACKING_ESTIMATE * depth(spec) * area / volume))


def grain_count(spec: Spec) -> int:
    """Number of grains placed: ``n_grains``, or in 3D with ``n_grains_per = "cross_section"`` the slab's
    :func:`slab_grains` of it."""
    s = spec.system
    if s.dimension == 3 and s.n_grains_per == "cross_section":
        return slab_grains(s.n_grains, spec)
    return s.n_grains


def bed_height_estimate(spec: Spec) -> float:
    """Settled bed height (cm): grain area N π <r²> at area fraction 0.82 over the width L; in 3D grain volume
    N 4/3 π <r³> at volume fraction 0.60 over L D."""
    s = spec.system
    if s.dimension == 3:
        volume = grain_count(spec) * 4.0 / 3.0 * math.pi * mean_cube_radius(s.radius_min, s.radius_max)
        return volume / (PACKING_ESTIMATE_3D * s.width * depth(spec))
    area = s.n_grains * math.pi * mean_square_radius(s.radius_min, s.radius_max)
    return area / (PACKING_ESTIMATE * s.width)


def depth_cells(spec: Spec) -> tuple[float, int]:
    """The initial lattice along z in 3D: cell depth (cm, at least the cell side) and cells across the depth
    (1, 1 in 2D). A depth below one cell side, 2.2 r_max, is a ``UserError``."""
    s = spec.system
    if s.dimension == 2:
        return 1.0, 1
    cell, slab = CELL_FACTOR * s.radius_max, depth(spec)
    if slab < cell:
        raise UserError(
            f"{spec.source}: [system] depth ({slab:g} cm) must be at least 2.2 radius_max "
            f'({cell:g} cm) to hold a grain; raise it or use "auto" (3 mean diameters)'
        )
    nz = int(slab // cell)
    return slab / nz, nz


def lattice(spec: Spec) -> tuple[float, int, int]:
    """Initial lattice: cell side (cm), cells per row (along x), rows (layers of ``depth_cells`` rows in 3D)."""
    s = spec.system
    cell = CELL_FACTOR * s.radius_max
    per_row = int(s.width // cell)
    rows = math.ceil(grain_count(spec) / (per_row * depth_cells(spec)[1]))
    return cell, per_row, rows


def fill_height(spec: Spec) -> float:
    """Top of the initial grain lattice (cm)."""
    cell, _, rows = lattice(spec)
    return rows * cell


def wall_height(spec: Spec) -> float:
    """Resolved wall height H (cm): explicit, or 25 settled bed heights (at least fill height + 10 r_max)."""
    s = spec.system
    top = fill_height(spec)
    if s.wall_height == AUTO:
        return float(math.ceil(max(AUTO_WALL_FACTOR * bed_height_estimate(spec), top + 10 * s.radius_max)))
    h = float(s.wall_height)
    if h < top + s.radius_max:
        raise UserError(
            f"{spec.source}: [system] wall_height ({h} cm) must exceed the initial fill height "
            f'({top + s.radius_max:.1f} cm) for {grain_count(spec)} grains; raise it or use "auto"'
        )
    return h


def rough_wall_height(spec: Spec) -> float:
    """Top of the rough particle side walls (cm).

    With ``walls.upper = "particles"`` the rough walls reach the lid (the wall height). With ``"smooth"``:
    explicit, or 3.5 settled bed heights (at least the initial fill height + 10 r_max), never above the wall
    height. It must clear the settled bed by 2 r_max, so that the bed itself only touches rough walls.
    With ``walls.side = "smooth"`` there are no rough side walls: 0.
    """
    s, w = spec.system, spec.walls
    H = wall_height(spec)
    if w.side == "smooth":
        return 0.0
    if w.upper == "particles":
        return H
    if w.rough_height == AUTO:
        auto = max(AUTO_ROUGH_FACTOR * bed_height_estimate(spec), fill_height(spec) + 10 * s.radius_max)
        return float(min(math.ceil(auto), H))
    h = float(w.rough_height)
    low = bed_height_estimate(spec) + 2 * s.radius_max
    if h < low:
        raise UserError(
            f"{spec.source}: [walls] rough_height ({h} cm) must clear the settled bed "
            f"(estimated top {bed_height_estimate(spec):.1f} cm + 2 radius_max = {low:.1f} cm); "
            'raise it or use "auto"'
        )
    if h > H:
        raise UserError(
            f"{spec.source}: [walls] rough_height ({h} cm) exceeds the container height "
            f"[system] wall_height ({H} cm); lower it or raise wall_height"
        )
    return h
