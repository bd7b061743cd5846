"""Start LAMMPS from the ``lammps`` wheel, in-process or as ``[mpiexec -n N] lmp``, with the plugin available.

The wheel's ``liblammps.so`` has no RPATH to the MPICH wheel's ``libmpi.so.12``: it is loaded here first with
``RTLD_GLOBAL``. The ``lmp`` executable gets ``LD_LIBRARY_PATH`` and ``LAMMPS_PLUGIN_PATH`` from :func:`lmp_env`.
"""

from __future__ import annotations

import ctypes
import functools
import importlib.metadata as md
import importlib.util
import os
import shutil
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from shakerdeck.errors import UserError
from shakerdeck.plugins import plugin_built, plugin_path


@functools.cache
def mpich_lib_dir() -> Path:
    """Directory of the MPICH wheel's ``libmpi.so.12``."""
    for f in md.files("mpich") or []:
        if f.name == "libmpi.so.12":
            return Path(str(f.locate())).parent
    raise UserError("the mpich wheel is missing: reinstall shakerdeck (it depends on lammps[mpi])")


@functools.cache
def preload_mpich() -> None:
    """Load MPICH globally so that ``liblammps.so`` resolves its MPI symbols."""
    ctypes.CDLL(str(mpich_lib_dir() / "libmpi.so.12"), mode=ctypes.RTLD_GLOBAL)


def lammps_package_dir() -> Path:
    """``site-packages/lammps`` of the installed wheel."""
    spec = importlib.util.find_spec("lammps")
    if spec is None or not spec.submodule_search_locations:
        raise UserError("the lammps Python module is not installed: pip install 'lammps[mpi]==2025.7.22.*'")
    return Path(next(iter(spec.submodule_search_locations)))


def lammps_module() -> Any:
    """The ``lammps`` Python module, imported without its side effect on this process's environment.

    Its first import puts the ``lammps.plugins`` entry points' folders on ``LAMMPS_PLUGIN_PATH`` and MPICH on
    ``LD_LIBRARY_PATH`` in ``os.environ``; both are undone here (``new_lammps`` loads the plugin itself, MPICH is
    preloaded, and ``lmp`` gets its own environment from :func:`lmp_env`), so a later lint of a deck still sees
    the environment the user set.
    """
    saved = dict(os.environ)
    try:
        import lammps
    finally:
        for key in [k for k in os.environ if k not in saved]:
            del os.environ[key]
        os.environ.update(saved)
    return lammps


def new_lammps(
    cmdargs: Sequence[str] = (),
    *,
    load_plugin: bool = True,
    screen: bool = False,
    log: str | os.PathLike[str] | None = None,
) -> Any:
    """A ``lammps.lammps`` instance with MPICH preloaded and (by default) the plugin loaded.

    Parameters
    ----------
    cmdargs
        Extra LAMMPS command-line arguments.
    load_plugin
        Issue ``plugin load <path>`` right away.
    screen
        Keep LAMMPS's screen output (otherwise ``-screen none``).
    log
        Log file; ``None`` gives ``-log none``.
    """
    preload_mpich()
    lammps = lammps_module().lammps

    args = ["-nocite", "-log", str(log) if log else "none"]
    if not screen:
        args += ["-screen", "none"]
    lmp = lammps(cmdargs=[*args, *cmdargs])
    if load_plugin:
        lmp.command(f"plugin load {plugin_path()}")
    return lmp


def lmp_binary() -> Path:
    """The wheel's real ``lmp`` executable (not the Python console-script wrapper)."""
    exe = lammps_package_dir() / "lmp"
    if not exe.is_file():
        raise UserError(f"the LAMMPS executable is missing at {exe}: reinstall the lammps wheel")
    return exe


def mpiexec_binary() -> Path:
    """The MPICH wheel's ``mpiexec`` (next to the interpreter in the venv)."""
    candidate = Path(sys.executable).parent / "mpiexec"
    if candidate.is_file():
        return candidate
    found = shutil.which("mpiexec")
    if found is None:
        raise UserError("mpiexec not found: install lammps[mpi] into this environment")
    return Path(found)


def lmp_env(base: dict[str, str] | None = None, *, require_plugin: bool = False) -> dict[str, str]:
    """Environment for ``lmp``: MPICH on ``LD_LIBRARY_PATH``, the plugin's folder on ``LAMMPS_PLUGIN_PATH``.

    Parameters
    ----------
    base
        Environment to extend (default: this process's).
    require_plugin
        The deck uses the plugin's pair style: a plugin that is not built is a :class:`UserError`. Otherwise
        (stock decks) the plugin's folder is added only where the plugin is built.
    """
    env = dict(os.environ if base is None else base)
    ld = env.get("LD_LIBRARY_PATH", "")
    env["LD_LIBRARY_PATH"] = f"{mpich_lib_dir()}:{ld}" if ld else str(mpich_lib_dir())
    if not (require_plugin or plugin_built()):
        return env
    plugin_folder = str(plugin_path().parent)
    pp = env.get("LAMMPS_PLUGIN_PATH", "")
    env["LAMMPS_PLUGIN_PATH"] = f"{plugin_folder}:{pp}" if pp else plugin_folder
    return env


def lmp_argv(np: int = 1) -> list[str]:
    """Argument vector prefix for ``lmp`` (through ``mpiexec -n np`` when np > 1)."""
    if np < 1:
        raise UserError(f"--np must be at least 1 (got {np})")
    exe = str(lmp_binary())
    return [exe] if np == 1 else [str(mpiexec_binary()), "-n", str(np), exe]


@functools.cache
def lammps_version() -> str:
    """LAMMPS version string of the wheel, e.g. ``'22 Jul 2025'``."""
    lmp = new_lammps(load_plugin=False)
    try:
        return str(lmp.version_string()) if hasattr(lmp, "version_string") else str(lmp.version())
    finally:
        lmp.close()
