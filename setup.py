"""Build step: compile the LAMMPS pair-style plugin and bundle the Jinja templates and examples.

The plugin (``custom_pair/``) is compiled with the MPICH ``mpicxx`` wrapper of the ``mpich`` wheel against the
headers and ``liblammps.so.0`` of the ``lammps`` wheel found in the build environment (the same version pin as
the runtime dependency), and linked with an RPATH to ``site-packages/lammps``.
"""

from __future__ import annotations

import importlib.metadata as md
import importlib.util
import os
import shutil
import subprocess
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
PLUGIN_NAME = "gran_hertz_viscoelasticplugin"
MONTHS = ["Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"]


def lammps_dir() -> Path:
    spec = importlib.util.find_spec("lammps")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("the lammps wheel is not installed in the build environment")
    return Path(next(iter(spec.submodule_search_locations)))


def lammps_version_string() -> str:
    """'22 Jul 2025' from the wheel version 2025.7.22.x (what LAMMPS_VERSION holds)."""
    year, month, day = md.version("lammps").split(".")[:3]
    return f"{int(day)} {MONTHS[int(month) - 1]} {year}"


def mpicxx() -> str:
    """The MPICH wheel's C++ wrapper (never a system OpenMPI one: a different MPI_Comm)."""
    for f in md.files("mpich") or []:
        if f.name == "mpicxx":
            return str(f.locate())
    raise RuntimeError("mpicxx of the mpich wheel not found; install lammps[mpi]")


class BuildPlugin(build_ext):
    """Compile the plugin as a plain shared object named ``*plugin.so`` (LAMMPS auto-loads that suffix)."""

    def get_ext_filename(self, fullname: str) -> str:
        return os.path.join(*fullname.split(".")) + ".so"

    def build_extension(self, ext: Extension) -> None:
        out = Path(self.get_ext_fullpath(ext.name))
        out.parent.mkdir(parents=True, exist_ok=True)
        lmp = lammps_dir()
        cmd = [
            mpicxx(),
            "-std=c++17",
            "-O3",
            "-fno-math-errno",
            "-fPIC",
            "-shared",
            "-Wall",
            "-Wextra",
            "-DLAMMPS_SMALLBIG",
            f'-DLAMMPS_VERSION="{lammps_version_string()}"',
            f"-I{lmp / 'include' / 'lammps'}",
            f"-I{ROOT / 'custom_pair'}",
            *[str(ROOT / s) for s in ext.sources],
            "-o",
            str(out),
            str(lmp / "liblammps.so.0"),
            # plugin in site-packages/shakerdeck/plugins/, liblammps in site-packages/lammps/
            "-Wl,-rpath,$ORIGIN/../../lammps",
            f"-Wl,-rpath,{lmp}",
        ]
        self.announce(" ".join(cmd), level=2)
        subprocess.run(cmd, check=True)


class BuildPyWithResources(build_py):
    """Copy the top-level ``templates/`` and ``examples/`` into the package."""

    def run(self) -> None:
        super().run()
        for name in ("templates", "examples"):
            src = ROOT / name
            dst = Path(self.build_lib) / "shakerdeck" / name
            if src.is_dir():
                shutil.copytree(src, dst, dirs_exist_ok=True)


setup(
    ext_modules=[
        Extension(
            f"shakerdeck.plugins.{PLUGIN_NAME}",
            sources=sorted(str(p.relative_to(ROOT)) for p in (ROOT / "custom_pair").glob("*.cpp")),
            depends=[str(p.relative_to(ROOT)) for p in (ROOT / "custom_pair").glob("*.h")],
        )
    ],
    cmdclass={"build_ext": BuildPlugin, "build_py": BuildPyWithResources},
)
