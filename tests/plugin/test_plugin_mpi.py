"""``mpiexec -n 2 lmp`` (the wheel's MPICH) gives the forces of a serial run."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers.plugin_cases import build_commands, random_cases

from shakerdeck.plugins import plugin_path
from shakerdeck.plugins.lammps_runtime import lmp_argv, lmp_env

pytestmark = pytest.mark.mpi


def run_deck(tmp: Path, cmds: list[str], np_ranks: int) -> np.ndarray:
    out = tmp / f"forces.{np_ranks}.txt"
    deck = tmp / f"in.{np_ranks}.lammps"
    deck.write_text(
        "\n".join(
            [
                f"plugin load {plugin_path()}",
                *cmds,
                f"write_dump all custom {out} id fx fy fz tqx tqy tqz modify sort id format float %.17g",
            ]
        )
        + "\n"
    )
    proc = subprocess.run(
        [*lmp_argv(np_ranks), "-in", str(deck), "-log", "none", "-nocite"],
        env=lmp_env(),
        cwd=tmp,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert f"on {np_ranks} procs" in proc.stdout or (np_ranks == 1 and "on 1 procs" in proc.stdout)
    return np.loadtxt(out, skiprows=9)


@pytest.mark.parametrize(("dim", "newton"), [(2, "on"), (3, "off")])
def test_two_ranks_equal_serial(tmp_path: Path, dim: int, newton: str) -> None:
    cases = random_cases(np.random.default_rng(dim), 36, dim)
    cmds = build_commands(cases, dim, newton, "limit_damping wall walls")
    serial = run_deck(tmp_path, cmds, 1)
    parallel = run_deck(tmp_path, cmds, 2)
    assert np.array_equal(serial[:, 0], parallel[:, 0])
    scale = np.max(np.abs(serial[:, 1:]))
    assert scale > 0
    assert np.max(np.abs(serial[:, 1:] - parallel[:, 1:])) <= 1e-12 * scale
