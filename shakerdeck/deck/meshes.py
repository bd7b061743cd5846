"""The LIGGGHTS deck's smooth front and back plates (3D slab, ``walls.front = "smooth"``) as STL meshes (cm).

LIGGGHTS moves only mesh walls (``fix move/mesh``), so its smooth plates are two meshes that ``generate``
writes into the run folder: the planes z = 0 (front) and z = D (back), two triangles each, their normals into
the slab. Each plate spans the container's x extent [0, L] and its height [0, H] widened by
:data:`MARGIN_RADII` largest grain radii on every side. It moves with the container (the drive's x = A sin(2 pi
f t), like the side walls), so a grain, whose centre stays within r_max of the container's inner faces, always
lies over it; and it stays inside the simulation box (:func:`shakerdeck.deck.render.box_bounds`: A + 3 r_max
beyond the container in x, 3 r_max in y) at every phase of the drive, where LIGGGHTS keeps mesh elements.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from shakerdeck.specification.schema import Spec

MESH_DIR = "meshes"
MARGIN_RADII = 2.0  # plate margin beyond the container's faces, in r_max (< the box's 3 r_max)


@dataclass(frozen=True)
class Plate:
    """One smooth plate: the rectangle [x_lo, x_hi] x [y_lo, y_hi] at z (cm), its mesh file and fix ID."""

    name: str  # "front" (z = 0) or "back" (z = D)
    file: str  # relative to the run folder
    z: float
    normal: float  # +1: normal +z (the front plate faces the slab), -1: -z (the back plate)
    x: tuple[float, float]
    y: tuple[float, float]

    @property
    def fix_id(self) -> str:
        """The deck's ``fix mesh/surface`` ID of this plate."""
        return f"plate_{self.name}"


def plates(spec: Spec, wall_height: float, depth: float) -> list[Plate]:
    """The front and back plates of a 3D slab with smooth plates of depth ``depth`` and wall height
    ``wall_height`` (cm); an empty list for any other spec."""
    if spec.system.dimension != 3 or spec.walls.front != "smooth":
        return []
    pad = MARGIN_RADII * spec.system.radius_max
    x = (-pad, spec.system.width + pad)
    y = (-pad, wall_height + pad)
    return [
        Plate("front", f"{MESH_DIR}/plate_front.stl", 0.0, 1.0, x, y),
        Plate("back", f"{MESH_DIR}/plate_back.stl", depth, -1.0, x, y),
    ]


def _vertex(x: float, y: float, z: float) -> str:
    return f"      vertex {x:.10g} {y:.10g} {z:.10g}"


def stl_text(plate: Plate) -> str:
    """ASCII STL of ``plate``: two triangles, counter-clockwise seen from the side its normal points to."""
    (x0, x1), (y0, y1), z = plate.x, plate.y, plate.z
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    triangles = [(0, 1, 2), (0, 2, 3)] if plate.normal > 0 else [(0, 2, 1), (0, 3, 2)]
    lines = [f"solid {plate.fix_id}"]
    for tri in triangles:
        lines += [f"  facet normal 0 0 {plate.normal:.0f}", "    outer loop"]
        lines += [_vertex(*corners[k], z) for k in tri]
        lines += ["    endloop", "  endfacet"]
    lines.append(f"endsolid {plate.fix_id}")
    return "\n".join(lines) + "\n"


def write_plates(folder: Path, plates_: list[Plate]) -> None:
    """Write each plate's STL file under ``folder`` (the run folder being generated)."""
    for plate in plates_:
        path = folder / plate.file
        path.parent.mkdir(exist_ok=True)
        path.write_text(stl_text(plate))
