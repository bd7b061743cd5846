"""The 3D slab's deck, data file and geometry: no 2D constraint, the plates (rough, smooth, periodic), wall
particles held in z, grains spread over the depth without overlaps, a header that says N, D and the wall
particles, and lint without a false enforce2d finding."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers.slab import read_data_file, slab_spec

from shakerdeck.deck import geometry
from shakerdeck.deck.render import generate
from shakerdeck.deckcheck.runner import lint
from shakerdeck.specification import sizes


def _deck(tmp_path: Path, **overrides) -> tuple[str, Path]:
    rundir = generate(slab_spec(**overrides), tmp_path / "R")
    return (rundir / "in.lammps").read_text(), rundir


def _commands(deck: str) -> list[str]:
    return [" ".join(ln.split()) for ln in deck.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]


@pytest.mark.parametrize("front", ["rough", "smooth", "periodic"])
def test_3d_deck_has_no_2d_constraint(tmp_path: Path, front: str) -> None:
    deck, _ = _deck(tmp_path, walls__front=front)
    cmds = _commands(deck)
    assert "dimension 3" in cmds
    assert ("boundary f f p" if front == "periodic" else "boundary f f f") in cmds
    assert not any("enforce2d" in c for c in cmds)
    fused = [c for c in cmds if "shaker/integrate" in c]
    assert len(fused) == 2 and "wiggle walls x 4.0 0.1" in fused[1]
    planes = [c for c in fused if "zplane" in c]
    if front == "periodic":
        assert not planes
    else:
        assert len(planes) == 2
        lo, hi = (float(w) for w in fused[0].split("zplane")[1].split()[:2])
        D = sizes.depth(slab_spec())
        if front == "smooth":
            assert (lo, hi) == (0.0, D)
        else:  # outside the plate particles' deepest hole: no grain in a hole touches the flat plate
            cusp = geometry.plate_cusp_depth(slab_spec())
            assert lo < -cusp < 0 and hi > D + cusp


def test_stock_integrator_holds_the_wall_particles_z(tmp_path: Path) -> None:
    deck, _ = _deck(tmp_path, integrator="stock")
    cmds = _commands(deck)
    assert "fix shake walls move wiggle 4.0 0.0 0.0 0.1 units box" in cmds
    assert not any("enforce2d" in c for c in cmds)
    assert any(c.startswith("fix flat grains wall/hertz/viscoelastic") and "zplane" in c for c in cmds)


def test_header_states_n_depth_and_wall_particles(tmp_path: Path) -> None:
    deck, rundir = _deck(tmp_path)
    data = read_data_file(rundir / "initial.data")
    n_g, n_w = int(np.sum(data["type"] == 1)), int(np.sum(data["type"] == 2))
    assert n_g == sizes.grain_count(slab_spec())
    assert f"# 3D slab: N = {n_g} grains, depth D = 6 cm" in deck
    assert f"{n_w} wall particles" in deck.split("# 3D slab:")[1].splitlines()[0]
    assert "expected cost: about" in deck


def test_lint_knows_3d_decks(tmp_path: Path) -> None:
    _, rundir = _deck(tmp_path)
    assert [f for f in lint(rundir) if f.rule == "enforce2d"] == []


@pytest.mark.parametrize("front", ["rough", "smooth", "periodic"])
def test_geometry_spreads_grains_over_the_depth(front: str) -> None:
    spec = slab_spec(walls__front=front, system__depth=9.0)
    conf = geometry.build(spec)
    g = ~conf.is_wall
    z, r = conf.zs[g], conf.radius[g]
    D = sizes.depth(spec)
    assert np.all(z - r > 0.0) and np.all(z + r < D)  # inside the plates
    assert geometry.min_gap(conf) > 0.0  # no overlaps, grains or walls, in 3D
    # random z offsets: no two grains share a z (a layer of equal z would stay one)
    assert len(np.unique(np.round(z, 9))) == z.size
    assert sizes.depth_cells(spec)[1] == 2  # two lattice rows across 9 cm
    sides = set(conf.side[conf.is_wall])
    assert ({"front", "back"} <= sides) == (front == "rough")


def test_rough_plates_are_tangent_to_the_faces_and_dense() -> None:
    spec = slab_spec()
    conf = geometry.build(spec)
    D = sizes.depth(spec)
    front, back = conf.side == "front", conf.side == "back"
    np.testing.assert_allclose(conf.zs[front], -conf.radius[front], rtol=0, atol=1e-12)
    np.testing.assert_allclose(conf.zs[back], D + conf.radius[back], rtol=0, atol=1e-12)
    # the hole between four plate particles lets no grain through: half-diagonal < r_min + smallest wall radius
    h = geometry.plate_spacing(spec) / np.sqrt(2.0)
    assert h < spec.system.radius_min + conf.radius[front].min()
    # side-wall and floor rows across the depth touch each other
    rows = geometry.wall_rows(spec)
    assert rows[0] == 0.0 and rows[-1] == pytest.approx(D) and np.max(np.diff(rows)) <= 2 * 0.6 + 1e-12


def test_data_file_has_the_3d_box(tmp_path: Path) -> None:
    _, rundir = _deck(tmp_path, walls__front="periodic")
    text = (rundir / "initial.data").read_text()
    assert "0 6 zlo zhi" in text
    data = read_data_file(rundir / "initial.data")
    assert np.all((data["z"] > 0) & (data["z"] < 6.0))
