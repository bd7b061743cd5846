"""In-house reference integrator: the paper's model (eqs. 1–4) with a Gear 6-value predictor-corrector.

Independent of LAMMPS (nothing here imports it). :func:`run_reference` runs a generated run directory and writes
the same dump file as the LAMMPS deck; :class:`Simulation` integrates any set of spheres.
"""

from shakerdeck.reference import _cache

_cache.refresh()

from shakerdeck.reference.contact import contact_force, param_vector  # noqa: E402
from shakerdeck.reference.integrator import Simulation, WallDrive, mass_and_inertia  # noqa: E402
from shakerdeck.reference.rundir import ReferenceRunError, run_reference  # noqa: E402
from shakerdeck.rundir.datafile import read_data  # noqa: E402

__all__ = [
    "ReferenceRunError",
    "Simulation",
    "WallDrive",
    "contact_force",
    "mass_and_inertia",
    "param_vector",
    "read_data",
    "run_reference",
]
