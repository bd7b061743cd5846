"""Sizes derived from a spec before any particle is placed: initial lattice, fill height, bed height, wall height,
wall particle radii (cm).

They live with the spec (not with the geometry that uses them) so that derived quantities and the geometry both
import them and nothing imports back.
"""

from __future__ import annotations

import math

from shakerdeck.errors import UserError
from shakerdeck.spec.schema import AUTO, GRAINS, Spec

CELL_FACTOR = 2.2        # lattice cell side in units of r_max
PACKING_ESTIMATE = 0.82  # 2D area fraction of a settled polydisperse bed (for the bed-height estimate)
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


def bed_height_estimate(spec: Spec) -> float:
    """Settled bed height (cm): grain area N π <r²> at area fraction 0.82 over the width L."""
    s = spec.system
    area = s.n_grains * math.pi * mean_square_radius(s.radius_min, s.radius_max)
    return area / (PACKING_ESTIMATE * s.width)


def lattice(spec: Spec) -> tuple[float, int, int]:
    """Initial lattice: cell side (cm), cells per row, rows."""
    s = spec.system
    cell = CELL_FACTOR * s.radius_max
    per_row = int(s.width // cell)
    rows = math.ceil(s.n_grains / per_row)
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
        raise UserError(f"{spec.source}: [system] wall_height ({h} cm) must exceed the initial fill height "
                        f"({top + s.radius_max:.1f} cm) for {s.n_grains} grains; raise it or use \"auto\"")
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
        raise UserError(f"{spec.source}: [walls] rough_height ({h} cm) must clear the settled bed "
                        f"(estimated top {bed_height_estimate(spec):.1f} cm + 2 radius_max = {low:.1f} cm); "
                        "raise it or use \"auto\"")
    if h > H:
        raise UserError(f"{spec.source}: [walls] rough_height ({h} cm) exceeds the container height "
                        f"[system] wall_height ({H} cm); lower it or raise wall_height")
    return h
