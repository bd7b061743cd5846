"""fix shaker/integrate (``[run] integrator = "fused"``): the fused deck follows the stock-fix deck's trajectory
bit for bit, and a resumed fused run equals the uninterrupted one.

Tolerance: none. The fused fix performs, atom by atom, the same floating-point expressions in the same order as
the five stock fixes it replaces (fix nve/sphere, gravity, enforce2d, wall/hertz/viscoelastic, move wiggle); with
the same neighbour settings (the stock-fix deck is given the fused deck's) the pair forces are summed in the same
order, so the trajectories are identical to the last bit. A chaotic bed turns a difference of one ulp into a
visible one within a few thousand steps (the same comparison without equal neighbour settings fails), so a
tolerance would hide a real difference behind chaos and prove little. This holds where the plugin is compiled as
the wheel is, without fused multiply-add contraction (x86-64 without ``-march``: the build of ``setup.py``); a
build that contracts ``a*b + c`` on one side only would differ by round-off from the first step on.
"""

from __future__ import annotations

import functools
import shutil
from pathlib import Path

import numpy as np
import pytest
from helpers.manifests import manifest_view

from shakerdeck.deck.parse import read_commands
from shakerdeck.deck.render import generate
from shakerdeck.run import inprocess
from shakerdeck.run.engine import run_rundir
from shakerdeck.rundir import restarts
from shakerdeck.rundir.dumps import FINAL_DUMP, read_final_dump
from shakerdeck.rundir.restarts import list_restarts
from shakerdeck.rundir.status import write_status
from shakerdeck.specification.schema import load_spec, with_overrides

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "examples" / "tiny.toml"
COLUMNS = ("x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz")

#: knobs that change which code paths of the fix run: rough particle walls with flat ones above (the paper's
#: container), flat side walls and floor everywhere (every grain touches a flat wall), disc inertia, no spin
CASES = {
    "rough": {},
    "smooth": {"side": "smooth", "bottom": "smooth"},
    "disc": {"mass_model": "disc", "side": "smooth"},
    "no-spin": {"rotation": False, "limit_damping": True},
    # the pair style's 3D loop (DIAGNOSTIC torques): the fix keeps the 2D constraint's stores in its loop
    "paper-torque": {"torque": "paper"},
}


def _rundir(root: Path, name: str, integrator: str, **overrides: object) -> Path:
    spec = with_overrides(load_spec(TINY), {"integrator": integrator, **overrides})
    return generate(spec, root / name)


def _same_neighbor_lists(stock: Path, fused: Path) -> None:
    """Give the stock-fix deck the fused deck's neighbour settings (the fused deck has its own, see
    ``spec/derived.py: neighbor_settings``): the lists' order sets the order in which pair forces are summed,
    and this test compares the integration fixes, not the lists."""
    words = ("neighbor ", "neigh_modify ")
    wanted = [ln for ln in (fused / "in.lammps").read_text().splitlines() if ln.startswith(words)]
    lines = (stock / "in.lammps").read_text().splitlines(keepends=True)
    at = [k for k, ln in enumerate(lines) if ln.startswith(words)]
    assert len(at) == len(wanted) == 2
    for k, ln in zip(at, wanted, strict=True):
        lines[k] = ln + "\n"
    (stock / "in.lammps").write_text("".join(lines))


def _fix_styles(rundir: Path) -> set[str]:
    return {c.words[3] for c in read_commands(rundir / "in.lammps") if c.name == "fix"}


def _assert_same_state(a: Path, b: Path) -> None:
    fa, fb = read_final_dump(a / FINAL_DUMP), read_final_dump(b / FINAL_DUMP)
    assert np.array_equal(fa["id"], fb["id"])
    for col in COLUMNS:
        assert np.array_equal(fa[col], fb[col]), col


@pytest.mark.parametrize("case", sorted(CASES))
def test_fused_deck_follows_the_stock_fix_trajectory(tmp_path: Path, case: str) -> None:
    """Settle (~9000 steps), one transient and two averaged cycles (~9000 shaken steps) from one data file."""
    stock = _rundir(tmp_path, "stock", "stock", **CASES[case])
    fused = _rundir(tmp_path, "fused", "fused", **CASES[case])
    assert (stock / "initial.data").read_bytes() == (fused / "initial.data").read_bytes()
    assert _fix_styles(fused) == {"shaker/integrate"}
    assert {"gravity", "enforce2d", "move"} <= _fix_styles(stock)
    _same_neighbor_lists(stock, fused)
    for rundir in (stock, fused):
        assert run_rundir(rundir, progress=False).state == "done"
    _assert_same_state(stock, fused)
    dump = "dumps/dump.avg.bin"
    assert (stock / dump).read_bytes() == (fused / dump).read_bytes()


def test_an_end_of_step_fix_sees_the_same_atoms_in_both_decks(tmp_path: Path) -> None:
    """Between two steps the fused fix may do the next step's first half-step early, but not where something
    reads the atoms in between: an end_of_step fix (fix ave/time of the highest grain, every 7 steps, all
    digits) records the same values with the fused deck as with the stock one, and the trajectories agree."""
    probe = "fix             probe grains ave/time 7 1 7 v_y_max file probe.txt format %.17g\n"
    decks = {name: _rundir(tmp_path, name, name, transient_cycles=1, average_cycles=1) for name in ("stock", "fused")}
    _same_neighbor_lists(decks["stock"], decks["fused"])
    for rundir in decks.values():
        lines = (rundir / "in.lammps").read_text().splitlines(keepends=True)
        at = next(k for k, ln in enumerate(lines) if ln.startswith("# shakerdeck:phase settle"))
        (rundir / "in.lammps").write_text("".join([*lines[:at], probe, *lines[at:]]))
        assert run_rundir(rundir, progress=False).state == "done"
    _assert_same_state(decks["stock"], decks["fused"])
    recorded = [(rundir / "probe.txt").read_text() for rundir in decks.values()]
    assert recorded[0] == recorded[1]
    assert len(recorded[0].splitlines()) > 1000


@pytest.mark.parametrize("where", ["mid-transient", "end-of-settle"])
def test_fused_run_resumed_from_a_restart_equals_the_uninterrupted_run(
    tmp_path: Path, where: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The drive's phase origin and the wall particles' original positions survive write_restart/read_restart:
    mid-transient the wall particles are displaced (x0 must come from the restart file, not from x), at the
    end of the settle phase the fix is redefined with its drive right after the restart point."""
    # keep every restart file of the reference run (the engine keeps the last two)
    monkeypatch.setattr(inprocess, "record_restart", functools.partial(restarts.record_restart, keep=100))
    ref = _rundir(tmp_path, "ref", "fused", side="rough", transient_cycles=3, average_cycles=1)
    assert run_rundir(ref, progress=False).state == "done"
    points = list_restarts(ref)
    spc = manifest_view(ref)["derived"]["steps_per_cycle"]
    if where == "mid-transient":
        keep = next(p for p in points if p.run_index == 1 and 0 < p.offset < 3 * spc)
    else:
        keep = next(p for p in points if p.run_index == 0)
    resumed = tmp_path / "resumed"
    shutil.copytree(ref, resumed)
    for p in list_restarts(resumed):
        if (p.run_index, p.offset) > (keep.run_index, keep.offset):
            p.file.unlink()
            p.file.with_name(p.file.name + ".json").unlink(missing_ok=True)
    (resumed / FINAL_DUMP).unlink()
    write_status(resumed, "cancelled", engine="lammps", reason="test: resume from an earlier restart")
    assert [(p.run_index, p.offset) for p in list_restarts(resumed)][-1] == (keep.run_index, keep.offset)
    assert run_rundir(resumed, resume=True, progress=False).state == "done"
    _assert_same_state(ref, resumed)
    assert (ref / FINAL_DUMP).read_bytes() == (resumed / FINAL_DUMP).read_bytes()


@pytest.mark.parametrize(
    ("overrides", "words"),
    [
        ({}, ["gravity 981.0", "flat 100000000.0 0.0 0.0001 1000.0 0.5", "yplane NULL"]),
        ({"mass_model": "disc", "limit_damping": True}, ["inertia disc", "0.5 limit_damping xplane"]),
        ({"rotation": False}, ["spin no"]),
        ({"side": "smooth", "bottom": "smooth"}, ["xplane 0 20", "yplane 0 "]),
    ],
)
def test_fused_deck_carries_the_knobs(tmp_path: Path, overrides: dict[str, object], words: list[str]) -> None:
    """The default deck is the fused one; its fix carries the knobs the stock fixes carry, the drive from the
    transient phase on (same amplitude and period as fix move), and its header says what it replaces."""
    rundir = generate(with_overrides(load_spec(TINY), overrides), tmp_path / "run")
    text = (rundir / "in.lammps").read_text()
    fixes = [c for c in read_commands(rundir / "in.lammps") if c.name == "fix"]
    assert [c.words[1:4] for c in fixes] == [("integrate", "grains", "shaker/integrate")] * 2
    settle, shaken = (c.text for c in fixes)
    for word in words:
        assert word in settle and word in shaken, word
    assert "wiggle" not in settle and shaken.endswith(" wiggle walls x 4.0 0.1")
    assert "integrator = fused: the plugin's fix shaker/integrate replaces fix nve/sphere" in text
    assert manifest_view(rundir)["spec"]["run"]["integrator"] == "fused"


@pytest.mark.parametrize("front", ["rough", "smooth"])
def test_fused_slab_follows_the_stock_fix_trajectory(tmp_path: Path, front: str) -> None:
    """The 3D slab (tests/helpers/slab.py; rough plates of wall particles, or flat zplane walls): the fused
    fix's 3D loop (gravity, flat walls, no 2D constraint) against fix nve/sphere, gravity, wall/hertz/viscoelastic
    and move, bit for bit."""
    from helpers.slab import slab_spec

    decks = {
        name: generate(slab_spec(integrator=name, walls__front=front), tmp_path / name) for name in ("stock", "fused")
    }
    stock, fused = decks["stock"], decks["fused"]
    assert _fix_styles(fused) == {"shaker/integrate"}
    assert {"gravity", "move"} <= _fix_styles(stock) and "enforce2d" not in _fix_styles(stock)
    _same_neighbor_lists(stock, fused)
    for rundir in (stock, fused):
        assert run_rundir(rundir, progress=False).state == "done"
    _assert_same_state(stock, fused)
