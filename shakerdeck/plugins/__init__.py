"""The LAMMPS side: the compiled plugin (``*plugin.so`` in this folder), where it lives and what it was built
for; ``lammps_runtime`` starts the wheel's LAMMPS (MPICH preloaded, plugin loaded) and finds `lmp`.

Also the target of the ``lammps.plugins`` entry point: the wheel's ``lmp`` calls :func:`plugin_dir` at start-up
and puts the result on ``LAMMPS_PLUGIN_PATH``, so ``pair_style gran/hertz/viscoelastic`` works in plain decks.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from shakerdeck.errors import UserError

STYLE = "gran/hertz/viscoelastic"
PLUGIN_FILE = "gran_hertz_viscoelasticplugin.so"
PLUGIN_ENV = "SHAKERDECK_PLUGIN"


def plugin_dir() -> str:
    """Directory holding the plugin (entry point for the ``lmp`` wrapper; never raises)."""
    return str(Path(__file__).resolve().parent)


def _plugin_location() -> Path:
    override = os.environ.get(PLUGIN_ENV)
    return Path(override) if override else Path(plugin_dir()) / PLUGIN_FILE


def plugin_built() -> bool:
    """Whether the plugin ``.so`` exists (at ``$SHAKERDECK_PLUGIN`` if set)."""
    return _plugin_location().is_file()


def plugin_path() -> Path:
    """Absolute path of the plugin ``.so``; ``$SHAKERDECK_PLUGIN`` overrides the installed one."""
    path = _plugin_location()
    if not path.is_file():
        override = os.environ.get(PLUGIN_ENV)
        where = f"${PLUGIN_ENV}={override}" if override else str(path)
        raise UserError(f"LAMMPS plugin not found at {where}; rebuild it with `make dev` (or `pip install .`)")
    return path.resolve()


def plugin_info() -> dict[str, str]:
    """Path, style name and the LAMMPS version the plugin was compiled against."""
    path = plugin_path()
    match = re.search(rb"shakerdeck-plugin:style=([^;]*);lammps=([^;]*);", path.read_bytes())
    if match is None:
        raise UserError(f"{path} is not a shakerdeck plugin build; rebuild it with `make dev`")
    return {
        "path": str(path),
        "style": match.group(1).decode(),
        "lammps_version": match.group(2).decode(),
    }
