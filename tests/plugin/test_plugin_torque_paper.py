"""pair_style ... torque paper (a DIAGNOSTIC): the torques as the paper prints them, M_i = F R_i, M_j = -F R_j,
with the lower atom id as the paper's first sphere; forces unchanged; kept in restart files; one-line errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers.paper_model import forces_2d, forces_3d
from helpers.plugin_cases import build_commands, material, random_cases

from shakerdeck.plugins.lammps_runtime import new_lammps


def _run(cmds: list[str], after: list[str] | None = None) -> tuple[np.ndarray, np.ndarray]:
    lmp = new_lammps()
    try:
        lmp.commands_list(cmds + (after or []))
        n = lmp.get_natoms()
        order = np.argsort(np.array(lmp.numpy.extract_atom("id")[:n]))
        return (np.array(lmp.numpy.extract_atom("f")[:n])[order], np.array(lmp.numpy.extract_atom("torque")[:n])[order])
    finally:
        lmp.close()


@pytest.mark.parametrize(("dim", "newton"), [(2, "on"), (2, "off"), (3, "on"), (3, "off")])
def test_paper_torques_flip_the_higher_id(dim: int, newton: str) -> None:
    cases = random_cases(np.random.default_rng(40 + dim), 20, dim)
    f_phys, t_phys = _run(build_commands(cases, dim, newton, "wall walls"))
    f_pap, t_pap = _run(build_commands(cases, dim, newton, "wall walls torque paper"))
    assert np.array_equal(f_pap, f_phys)  # the forces do not change
    seen = 0
    for k, case in enumerate(cases):
        a, b = 2 * k, 2 * k + 1  # atom ids 2k+1 (case.i, the first sphere) and 2k+2
        si = dataclasses.replace(case.i, infinite_mass=case.type_i == 2)
        sj = dataclasses.replace(case.j, infinite_mass=case.type_j == 2)
        mat = material(case.type_i, case.type_j)
        if dim == 2:
            _, _, tzi, tzj, _ = forces_2d(si, sj, mat, False)
            ti, tj = np.array([0.0, 0.0, tzi]), np.array([0.0, 0.0, tzj])
        else:
            _, _, ti, tj, _ = forces_3d(si, sj, mat, False)
            ti, tj = np.asarray(ti), np.asarray(tj)
        scale = 1e-10 * max(np.abs(ti).max(), np.abs(tj).max(), 1e-300)
        assert np.allclose(t_phys[a], ti, rtol=0, atol=scale) and np.allclose(t_phys[b], tj, rtol=0, atol=scale)
        # the paper's M_i = F R_i, M_j = -F R_j: the first sphere keeps its torque, the second's flips
        assert np.allclose(t_pap[a], ti, rtol=0, atol=scale)
        assert np.allclose(t_pap[b], -tj, rtol=0, atol=scale)
        seen += bool(np.abs(tj).max() > 0)
    assert seen >= 10


def test_torque_setting_survives_a_restart(tmp_path) -> None:
    cases = random_cases(np.random.default_rng(5), 6, 2)
    cmds = build_commands(cases, 2, "on", "wall walls torque paper")
    restart = tmp_path / "state.restart"
    _, before = _run(cmds, [f"write_restart {restart}"])
    reread = [
        "units cgs",
        "atom_style sphere",
        "atom_modify map array",
        f"read_restart {restart}",
        "comm_modify vel yes",
        "neighbor 0.5 bin",
        "run 0",
    ]
    _, after = _run(reread)
    assert np.allclose(after, before, rtol=1e-12, atol=0)
    # and a physical pair style reads back as physical
    _, phys = _run(build_commands(cases, 2, "on", "wall walls"))
    restart2 = tmp_path / "phys.restart"
    _run(build_commands(cases, 2, "on", "wall walls"), [f"write_restart {restart2}"])
    _, phys_after = _run([*reread[:3], f"read_restart {restart2}", *reread[4:]])
    assert np.allclose(phys_after, phys, rtol=1e-12, atol=0) and not np.allclose(phys, before)


def test_bad_torque_keyword_is_one_line_error() -> None:
    lmp = new_lammps()
    try:
        with pytest.raises(Exception) as info:
            lmp.commands_list(
                [
                    "units cgs",
                    "atom_style sphere",
                    "region b block 0 1 0 1 0 1",
                    "create_box 1 b",
                    "pair_style gran/hertz/viscoelastic torque sideways",
                ]
            )
    finally:
        lmp.close()
    first = str(info.value).strip().splitlines()[0]
    assert first.startswith("ERROR: Pair gran/hertz/viscoelastic: torque must be 'physical' or 'paper'")
