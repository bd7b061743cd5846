"""The 3D slab's approximate decks (issue 28): LIGGGHTS (``hertz/stiffness``) and stock LAMMPS (``pair granular``)
from the tiny slab spec. Both are 3D (no enforce2d), move the rough plates' particles with the side walls (fix
move wiggle, z held 0.0), run in their engine with no grain lost or escaped, every grain between the plates,
grains exploring the depth and the wall particles keeping their z; their settled bed height is the exact deck's;
their header states N, D, the wall particles and the expected cost as the exact deck's. Smooth plates: the stock
deck's are the z faces of a region moving with the drive (the contact law checked against eqs. (1) and (3)); the
LIGGGHTS deck, which cannot move a flat wall with the drive, refuses them with one line."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers.manifests import manifest_view
from helpers.slab import read_data_file, slab_spec, tiny_2d

from shakerdeck.deck.render import generate
from shakerdeck.errors import UserError
from shakerdeck.plugins.lammps_runtime import new_lammps
from shakerdeck.run.engine import run_rundir
from shakerdeck.rundir.dumps import read_final_dump
from shakerdeck.specification import sizes

ENGINES = ["liggghts", "lammps"]  # both with model = "stock" (LIGGGHTS has no other)
FRONTS = ["rough", "periodic"]
VARIANTS = [(e, f) for e in ENGINES for f in FRONTS] + [("lammps", "smooth")]  # engine, walls.front
DECK = {"liggghts": "in.liggghts", "lammps": "in.lammps"}


def _generate(path: Path, engine: str, **overrides) -> Path:
    return generate(slab_spec(**overrides), path, engine=engine, model="stock")


def _commands(deck: str) -> list[str]:
    return [" ".join(ln.split()) for ln in deck.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]


def _manifest(rundir: Path) -> dict:
    return manifest_view(rundir)


def _liggghts_present(engine: str) -> None:
    if engine == "liggghts":
        assert shutil.which("liggghts"), "the Debian liggghts binary is needed (make sysdeps)"


@pytest.mark.parametrize("engine, front", VARIANTS)
def test_approx_deck_is_3d(tmp_path: Path, engine: str, front: str) -> None:
    rundir = _generate(tmp_path / "R", engine, walls__front=front)
    cmds = _commands((rundir / DECK[engine]).read_text())
    assert "dimension 3" in cmds
    assert ("boundary f f p" if front == "periodic" else "boundary f f f") in cmds
    assert not any("enforce2d" in c for c in cmds)
    assert "fix shake walls move wiggle 4.0 0.0 0.0 0.1 units box" in cmds  # z held: not integrated from forces
    assert not any(c.startswith("plugin") or "hertz/viscoelastic" in c for c in cmds)
    (region,) = [c.split() for c in cmds if c.startswith("region interior block")]
    if front == "periodic":
        assert region[7:9] == ["INF", "INF"]
    else:  # between the plates, widened by r_max as in x and y
        r, D = slab_spec().system.radius_max, sizes.depth(slab_spec())
        assert (float(region[7]), float(region[8])) == pytest.approx((-r, D + r), abs=1e-9)
    if engine == "liggghts":
        assert "atom_style granular" in cmds and "pair_style gran model hertz/stiffness tangential no_history" in cmds
    else:
        assert "pair_style granular" in cmds
    data = read_data_file(rundir / "initial.data")
    w = data["type"] == 2
    plates = w & ((data["z"] < 0.0) | (data["z"] > sizes.depth(slab_spec())))
    # rough plates as high as the walls of particles go (walls.upper = particles, as the 2D approximate decks)
    m = _manifest(rundir)
    assert m["walls"]["upper"] == "particles"
    assert m["walls"]["flat"] == (
        {"xplane": None, "ymin": None, "yplane": None, "zplane": [0.0, 6.0]} if front == "smooth" else None
    )
    assert any(" wall/gran/region " in c for c in cmds) == (front == "smooth")
    if front == "rough":
        assert data["y"][plates].max() == pytest.approx(m["container"]["wall_height"])
    else:
        assert not plates.any()


def _slab_header(deck: str) -> list[str]:
    lines = deck.splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("# 3D slab:"))
    end = next(i for i in range(k, len(lines)) if "28993 wall particles on one core" in lines[i])
    return lines[k : end + 1]


@pytest.mark.parametrize("front", FRONTS)
def test_header_states_n_depth_walls_and_cost(tmp_path: Path, front: str) -> None:
    decks = {e: (_generate(tmp_path / e, e, walls__front=front) / DECK[e]).read_text() for e in ENGINES}
    data = read_data_file(tmp_path / "lammps" / "initial.data")
    n_g, n_w = int(np.sum(data["type"] == 1)), int(np.sum(data["type"] == 2))
    D = sizes.depth(slab_spec())
    n_plates = int(np.sum((data["type"] == 2) & ((data["z"] < 0.0) | (data["z"] > D))))
    rows = len(np.unique(data["z"][(data["type"] == 2) & (data["z"] >= 0.0) & (data["z"] <= D)]))
    # the cost against the 2D box of the same spec and deck, from its own run folder
    m2 = _manifest(generate(tiny_2d(), tmp_path / "two_d", model="stock"))["container"]
    ratio = (n_g + n_w) / (m2["n_grains"] + m2["n_wall_particles"])
    for engine, deck in decks.items():
        head = _slab_header(deck)
        assert head[0].startswith(f"# 3D slab: N = {n_g} grains, depth D = 6 cm") and f"{n_w} wall particles" in head[0]
        assert (f", {n_plates} on the rough front and back plates" in head[1]) == (front == "rough"), engine
        assert f"in {rows} rows" in head[1]
        # the header's estimate draws the 2D box's wall particles anew (another count of random radii): a few %
        cost = re.search(r"expected cost: about ([0-9.]+) x the atoms of the 2D box", "\n".join(head))
        assert cost and float(cost.group(1)) == pytest.approx(ratio, rel=0.05)
        assert "# Horizontally shaken 3D slab" in deck
    # one text for all decks: the exact deck of the same walls (particles up to the lid) writes the same lines
    exact = generate(slab_spec(walls__front=front, walls__upper="particles"), tmp_path / "exact")
    assert (
        _slab_header(decks["liggghts"])
        == _slab_header(decks["lammps"])
        == _slab_header((exact / "in.lammps").read_text())
    )


def test_liggghts_smooth_plates_are_refused_with_one_line(tmp_path: Path) -> None:
    with pytest.raises(UserError, match=r'\[walls\] front = "smooth" cannot be expressed by the LIGGGHTS') as exc:
        _generate(tmp_path / "R", "liggghts", walls__front="smooth")
    assert "\n" not in str(exc.value) and not (tmp_path / "R").exists()


@pytest.fixture(scope="module", params=VARIANTS, ids=lambda p: "-".join(p))
def slab_run(request, tmp_path_factory) -> tuple[str, str, Path]:
    engine, front = request.param
    _liggghts_present(engine)
    rundir = _generate(tmp_path_factory.mktemp(f"{engine}-{front}") / "R", engine, walls__front=front)
    outcome = run_rundir(rundir, progress=False)
    assert outcome.state == "done"
    assert outcome.lost_atoms in (0, None) and outcome.escaped_grains == 0
    return engine, front, rundir


@pytest.mark.integration
def test_grains_stay_between_the_plates(slab_run) -> None:
    _, front, rundir = slab_run
    start, end = read_data_file(rundir / "initial.data"), read_final_dump(rundir / "final.dump")
    assert end["id"].size == start["id"].size  # no atom lost
    D = sizes.depth(slab_spec())
    g = end["type"] != 2
    assert np.count_nonzero(g) == np.count_nonzero(start["type"] == 1)
    assert np.all(end["y"][g] > 0.0) and np.all(np.abs(end["x"][g] - 10.0) < 10.0 + 4.0 + 1.4)
    if front == "periodic":
        assert np.all((end["z"] >= 0.0) & (end["z"] < D))  # wrapped into the period
    else:
        assert np.all(end["z"][g] > 0.0) and np.all(end["z"][g] < D)


@pytest.mark.integration
def test_wall_particles_keep_their_z(slab_run) -> None:
    engine, _, rundir = slab_run
    start, end = read_data_file(rundir / "initial.data"), read_final_dump(rundir / "final.dump")
    w = start["type"] == 2
    assert np.array_equal(end["type"] == 2, w)
    # LAMMPS writes the final dump with 17 digits: exactly the data file's; LIGGGHTS with its 6 (%g)
    tol = {"rtol": 0.0, "atol": 0.0} if engine == "lammps" else {"rtol": 1e-5, "atol": 1e-5}
    np.testing.assert_allclose(end["z"][w], start["z"][w], **tol)
    np.testing.assert_allclose(end["y"][w], start["y"][w], **tol)


@pytest.mark.integration
def test_grains_explore_the_depth(slab_run) -> None:
    _, _, rundir = slab_run
    start, end = read_data_file(rundir / "initial.data"), read_final_dump(rundir / "final.dump")
    g0, g = start["type"] == 1, end["type"] != 2
    # from one lattice layer of random z offsets: the z spread grows and every grain's z has moved, by a good
    # part of a radius on average (with a 2D constraint or z held nothing would move in z)
    assert end["z"][g].std() > 1.3 * start["z"][g0].std()
    dz = np.abs(end["z"][g] - start["z"][g0])
    assert np.all(dz > 0.0) and dz.mean() > 0.3
    assert np.abs(end["vz"][g]).mean() > 0.1 * np.abs(end["vx"][g]).mean() > 0.0


def _settled(rundir: Path, engine: str) -> dict[str, np.ndarray]:
    """The grains at the end of the deck's settle phase: the deck up to its transient phase, then a dump."""
    text = (rundir / DECK[engine]).read_text().split("# shakerdeck:phase transient")[0]
    (rundir / "in.settle").write_text(
        text + "write_dump grains custom settled.dump id type x y z vx vy vz radius modify sort id\n"
    )
    if engine == "liggghts":
        proc = subprocess.run(
            ["liggghts", "-in", "in.settle", "-log", "log.settle", "-screen", "/dev/null"],
            cwd=rundir,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert proc.returncode == 0, (rundir / "log.settle").read_text()[-2000:]
    else:
        here = Path.cwd()
        os.chdir(rundir)
        try:
            lmp = new_lammps(load_plugin=False)  # the exact deck loads the plugin itself
            lmp.file("in.settle")
            lmp.close()
        finally:
            os.chdir(here)
    return read_final_dump(rundir / "settled.dump")


@pytest.mark.integration
@pytest.mark.parametrize("seed", [7, 8])
def test_settled_bed_height_is_the_exact_decks(tmp_path: Path, seed: int) -> None:
    """Mean grain height after 1 s of settling, each approximate deck against the exact one of the same seed.

    The bound, 10 % (about a quarter of a mean diameter here), is generous on purpose: the approximations change
    the normal damping of radii off their class representative (the header's ε error) and the tangential law,
    so the grains land in another random packing of the same grains; the packing's height then varies as
    between two seeds, whose spread is larger (the exact deck's seeds 7, 8, 9: 5.16, 4.54, 5.57 cm; the stock
    and LIGGGHTS decks measured within 0.15 cm of their seed's exact height). A deck that lost grains, mis-set
    gravity, the masses or the walls, or kept the bed from settling, misses it by far more."""
    over = {"settle_time": 1.0}
    exact = _settled(generate(slab_spec(**over), tmp_path / "exact", seed=seed), "lammps")
    h_exact = exact["y"].mean()
    assert np.abs(np.sqrt(exact["vx"] ** 2 + exact["vy"] ** 2 + exact["vz"] ** 2)).mean() < 5.0  # at rest
    assert 3.0 < h_exact < 8.0
    for engine in ENGINES:
        _liggghts_present(engine)
        approx = _settled(
            generate(slab_spec(**over), tmp_path / engine, seed=seed, engine=engine, model="stock"), engine
        )
        assert approx["id"].size == exact["id"].size
        assert abs(approx["y"].mean() - h_exact) < 0.1 * h_exact, (engine, approx["y"].mean(), h_exact)
        assert np.all((approx["z"] > 0.0) & (approx["z"] < 6.0)) and approx["z"].std() > 0.8 * exact["z"].std()


@pytest.mark.parametrize("engine", ENGINES)
def test_2d_decks_are_unchanged_by_the_3d_branches(tmp_path: Path, engine: str) -> None:
    text = (generate(tiny_2d(), tmp_path / "R", engine=engine, model="stock") / DECK[engine]).read_text()
    cmds = _commands(text)
    assert "dimension 2" in cmds and "boundary f f p" in cmds
    assert {"liggghts": "fix planar all enforce2d", "lammps": "fix planar grains enforce2d"}[engine] in cmds
    assert "fix shake walls move wiggle 4.0 0.0 NULL 0.1 units box" in cmds
    assert "3D slab" not in text and "z free in 2D" in text


@pytest.mark.integration
@pytest.mark.liggghts
def test_liggghts_wall_particles_keep_their_z_to_the_last_digit(tmp_path: Path) -> None:
    """The run's final dump has LIGGGHTS's 6 digits, and the stock decks' wall particles are 1e9 times denser
    than the grains, so a z integrated from the grains' forces (a NULL z of fix move) would move them by far
    less than that: the deck's settle and shaken transient, then the wall particles with 17 digits."""
    _liggghts_present("liggghts")
    rundir = _generate(tmp_path / "R", "liggghts")
    text = (rundir / "in.liggghts").read_text().split("# shakerdeck:phase average")[0]
    (rundir / "in.walls").write_text(
        text + 'write_dump walls custom walls.dump id y z modify sort id format "%d %.17g %.17g"\n'
    )
    proc = subprocess.run(
        ["liggghts", "-in", "in.walls", "-log", "log.walls", "-screen", "/dev/null"],
        cwd=rundir,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, (rundir / "log.walls").read_text()[-2000:]
    start, end = read_data_file(rundir / "initial.data"), read_final_dump(rundir / "walls.dump")
    w = start["type"] == 2
    assert np.array_equal(end["id"], start["id"][w])
    assert np.array_equal(end["z"], start["z"][w]) and np.array_equal(end["y"], start["y"][w])


@pytest.mark.integration
def test_stock_smooth_plate_is_the_law_against_a_plate_moving_with_the_drive(tmp_path: Path) -> None:
    """A grain of the first class's representative radius pressed into the front plate of the stock deck (its
    own region, variable and fix lines) by the Hertz compression of an impact at v0 = A omega, sliding 5 cm/s
    faster than the plate: the elastic normal force of eq. (1) and the viscous shear force of eq. (3),
    gamma_s m v_rel, against the plate's velocity at that step (one-step difference of A sin(2 pi f t)); a
    plate at rest would give 30 times that, one a quarter period out of phase (fix wall/gran's wiggle) 10."""
    rundir = _generate(tmp_path / "R", "lammps", walls__front="smooth")
    m = _manifest(rundir)
    cmds = [ln for ln in (rundir / "in.lammps").read_text().splitlines() if not ln.startswith("#")]
    lines = [ln for ln in cmds if ln.startswith(("variable        plate_x", "region          plates"))]
    fixes = [ln for ln in cmds if " wall/gran/region " in ln]
    classes = m["approximation"]["radius_classes"]
    assert len(lines) == 2 and len(fixes) == len(classes) and m["walls"]["flat"]["zplane"] == [0.0, 6.0]
    spec, d = slab_spec(walls__front="smooth"), m["derived"]
    r = classes[0]["r_rep"]
    mass = 4.0 / 3.0 * np.pi * r**3 * spec.system.density
    from shakerdeck.model import contact

    xi = float(contact.hertz_max_compression(d["v_drive"], r, mass, spec.material.y_reduced))
    dt, n0, A, f = d["timestep"], d["shake_start_step"], spec.drive.amplitude, spec.drive.frequency
    step = n0 + 437  # some phase of the drive
    x_w = [A * float(np.sin(2 * np.pi * f * (n - n0) * dt)) for n in (step - 1, step)]
    v_w = (x_w[1] - x_w[0]) / dt
    v_g = v_w + 5.0
    lmp = new_lammps(load_plugin=False)
    try:
        lmp.commands_list(
            [
                "units cgs",
                "dimension 3",
                "atom_style sphere",
                "atom_modify map array",
                "boundary f f f",
                "region box block -10 10 -10 10 -10 10 units box",
                f"create_box {len(classes) + 1} box",
                f"create_atoms 1 single 0.0 5.0 {r - xi!r} units box",
                f"set atom 1 diameter {2 * r!r}",
                f"set type 1 density {spec.system.density!r}",
                f"set atom 1 vx {v_g!r}",
                "pair_style zero 1.0",
                "pair_coeff * *",
                "neighbor 0.5 bin",
                *lines,
                "group plate1 type 1",
                fixes[0],
                f"timestep {dt!r}",
                f"reset_timestep {step - 1}",
                "run 1",
            ]
        )
        force = np.array(lmp.numpy.extract_atom("f")[0])
    finally:
        lmp.close()
    f_n = 2.0 / 3.0 * spec.material.y_reduced * np.sqrt(r) * xi**1.5
    f_t = -spec.material.gamma_s * mass * (v_g - v_w)
    assert abs(f_t) < spec.material.mu * f_n and abs(v_w) > 100.0  # the viscous branch, a fast plate
    np.testing.assert_allclose(force, [f_t, 0.0, f_n], rtol=1e-9, atol=1e-9 * f_n)
