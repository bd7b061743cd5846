"""The 3D slab's approximate decks (issue 28): LIGGGHTS (``hertz/stiffness``) and stock LAMMPS (``pair granular``)
from the tiny slab spec. Both are 3D (no enforce2d), move the rough plates' particles with the side walls (fix
move wiggle, z held 0.0), run in their engine with no grain lost or escaped, every grain between the plates,
grains exploring the depth and the wall particles keeping their z; their settled bed height is the exact deck's;
their header states N, D, the wall particles and the expected cost as the exact deck's, and the work per grain
their plates cost. Smooth plates: the stock deck's are the z faces of a region moving with the drive, the LIGGGHTS
deck's two STL meshes (written by generate) moved by fix move/mesh from the side walls' step; both checked against
eqs. (1) and (3) against a plate moving in phase with the side walls."""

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
from shakerdeck.plugins.lammps_runtime import new_lammps
from shakerdeck.run.engine import run_rundir
from shakerdeck.rundir.dumps import read_final_dump
from shakerdeck.specification import sizes

ENGINES = ["liggghts", "lammps"]  # both with model = "stock" (LIGGGHTS has no other)
FRONTS = ["rough", "periodic"]
VARIANTS = [(e, f) for e in ENGINES for f in [*FRONTS, "smooth"]]  # engine, walls.front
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
    assert any(" wall/gran/region " in c for c in cmds) == (front == "smooth" and engine == "lammps")
    meshes = [c for c in cmds if " mesh/surface " in c]
    assert len(meshes) == (2 if front == "smooth" and engine == "liggghts" else 0)
    assert (rundir / "meshes").exists() == bool(meshes)
    if front == "rough":
        assert data["y"][plates].max() == pytest.approx(m["container"]["wall_height"])
    else:
        assert not plates.any()


def _slab_header(deck: str) -> list[str]:
    lines = deck.splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("# 3D slab:"))
    end = next(i for i in range(k, len(lines)) if "28993 wall particles on one core" in lines[i])
    return lines[k : end + 1]


def _work_remark(head: list[str]) -> str:
    """The header's words on the work per grain: from the expected cost line's "x the atoms of the 2D box of the
    same spec, " to the end of the slab block, comment marks and line breaks taken out."""
    k = next(i for i, ln in enumerate(head) if "expected cost" in ln)
    text = " ".join(ln.removeprefix("#").strip() for ln in head[k:])
    return text.split("x the atoms of the 2D box of the same spec, ")[1]


#: what each deck's plates cost per grain, as its header must say it (rough plates and the periodic z: every deck alike)
WORK = {
    "smooth-exact": "the plates are the plugin's flat walls, no plate particles: each grain near a plate is tested",
    "rough": "in a thin slab every grain has plate particles within its cutoff",
    "periodic": "no plates: the grains near z = 0 and z = D interact with the ghost images",
    "smooth-lammps": "the plates are a region's faces, no plate particles: every grain is tested against the region",
    "smooth-liggghts": "the plates are two meshes, no plate particles: every grain is tested against their 4 triangles",
}


@pytest.mark.parametrize("front", [*FRONTS, "smooth"])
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
        # the work per grain of this deck's plates, and no other deck's words
        work = _work_remark(head)
        key = f"{front}-{engine}" if f"{front}-{engine}" in WORK else front
        assert [k for k, words in WORK.items() if words in work] == [key], (engine, work)
        assert "2990 grains and 28993 wall particles on one core" in work  # the measured rough slab, as reference
    # the same walls in the exact deck (particles up to the lid): the same lines, the work remark of its own plates
    exact_deck = generate(slab_spec(walls__front=front, walls__upper="particles"), tmp_path / "exact") / "in.lammps"
    exact = _slab_header(exact_deck.read_text())
    key = "smooth-exact" if front == "smooth" else front
    assert [k for k, words in WORK.items() if words in _work_remark(exact)] == [key]
    if front == "rough":
        assert _slab_header(decks["liggghts"]) == _slab_header(decks["lammps"]) == exact
    else:  # the lines before the plates' description are the exact deck's
        for engine in ENGINES:
            assert _slab_header(decks[engine])[:2] == exact[:2]
        if front == "periodic":
            assert _slab_header(decks["liggghts"]) == _slab_header(decks["lammps"])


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


def _liggghts(rundir: Path, name: str) -> None:
    """Run ``rundir/in.NAME`` in LIGGGHTS (log ``log.NAME``); its log's tail if it fails."""
    proc = subprocess.run(
        ["liggghts", "-in", f"in.{name}", "-log", f"log.{name}", "-screen", "/dev/null"],
        cwd=rundir,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, (rundir / f"log.{name}").read_text(errors="replace")[-2000:]


def _settled(rundir: Path, engine: str) -> dict[str, np.ndarray]:
    """The grains at the end of the deck's settle phase: the deck up to its transient phase, then a dump."""
    text = (rundir / DECK[engine]).read_text().split("# shakerdeck:phase transient")[0]
    (rundir / "in.settle").write_text(
        text + "write_dump grains custom settled.dump id type x y z vx vy vz radius modify sort id\n"
    )
    if engine == "liggghts":
        _liggghts(rundir, "settle")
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


def _stl_triangles(path: Path) -> np.ndarray:
    """The triangles of an ASCII STL file, shape (n, 3, 3) (cm)."""
    vertices = [ln.split()[1:4] for ln in path.read_text().splitlines() if ln.split()[:1] == ["vertex"]]
    return np.array(vertices, float).reshape(-1, 3, 3)


def test_liggghts_smooth_plates_are_two_meshes_that_cover_the_container(tmp_path: Path) -> None:
    """The STL files generate writes: planes z = 0 and z = D facing the slab, two triangles each, covering the
    container's x and y extent plus r_max at every phase of the drive (they move with the container) and inside
    the simulation box at the drive's extremes; named by the deck's fix mesh/surface lines and the manifest."""
    rundir = _generate(tmp_path / "R", "liggghts", walls__front="smooth")
    m, spec = _manifest(rundir), slab_spec()
    L, H, D, r, A = spec.system.width, m["container"]["wall_height"], 6.0, spec.system.radius_max, 4.0
    assert m["files"]["meshes"] == ["meshes/plate_front.stl", "meshes/plate_back.stl"]
    assert sorted(p.name for p in (rundir / "meshes").iterdir()) == ["plate_back.stl", "plate_front.stl"]
    cmds = _commands((rundir / "in.liggghts").read_text())
    n_types = int(next(c for c in cmds if c.startswith("fix m_kn ")).split()[6])
    assert f"{n_types} atom types" in (rundir / "initial.data").read_text()  # the mesh's type is declared
    box = m["box"]
    for name, z, normal in (("front", 0.0, 1.0), ("back", D, -1.0)):
        assert f"fix plate_{name} grains mesh/surface file meshes/plate_{name}.stl type {n_types}" in cmds
        tri = _stl_triangles(rundir / "meshes" / f"plate_{name}.stl")
        assert tri.shape == (2, 3, 3) and np.all(tri[:, :, 2] == z)
        normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        assert np.all(np.sign(normals[:, 2]) == normal)  # counter-clockwise seen from the slab
        area = 0.5 * np.abs(normals[:, 2]).sum()
        lo, hi = tri.reshape(-1, 3).min(axis=0), tri.reshape(-1, 3).max(axis=0)
        assert area == pytest.approx((hi[0] - lo[0]) * (hi[1] - lo[1]), rel=1e-12)  # a full rectangle
        assert lo[0] < -r and hi[0] > L + r and lo[1] < -r and hi[1] > H + r  # every grain centre, at rest
        assert lo[0] - A > box["xlo"] and hi[0] + A < box["xhi"] and box["ylo"] < lo[1] and hi[1] < box["yhi"]
    (wall,) = [c for c in cmds if " wall/gran " in c]
    assert wall == (
        "fix plates grains wall/gran model hertz/stiffness tangential no_history mesh n_meshes 2 meshes "
        "plate_front plate_back"
    )
    # moved from the transient phase on, right after the side walls' drive, with the same amplitude and period
    text = (rundir / "in.liggghts").read_text()
    transient = _commands(text.split("# shakerdeck:phase transient")[1].split("\nrun ")[0])
    assert transient == [
        "fix shake walls move wiggle 4.0 0.0 0.0 0.1 units box",
        "fix plate_front_shake all move/mesh mesh plate_front wiggle amplitude 4.0 0.0 0.0 period 0.1",
        "fix plate_back_shake all move/mesh mesh plate_back wiggle amplitude 4.0 0.0 0.0 period 0.1",
    ]
    assert not any(" move/mesh " in c for c in _commands(text.split("# shakerdeck:phase transient")[0]))


def test_generate_force_replaces_the_plate_meshes(tmp_path: Path) -> None:
    """``generate --force`` over a LIGGGHTS smooth-plate folder: the new deck's meshes, or none (no stale plates
    kept as if they were the user's), while a file of the user's stays."""
    import warnings

    rundir = _generate(tmp_path / "R", "liggghts", walls__front="smooth")
    (rundir / "meshes" / "plate_front.stl").write_text("solid stale\nendsolid stale\n")
    (rundir / "notes.txt").write_text("mine")
    with pytest.warns(UserWarning, match="kept notes.txt"):
        generate(slab_spec(walls__front="smooth"), rundir, engine="liggghts", model="stock", force=True)
    assert _stl_triangles(rundir / "meshes" / "plate_front.stl").shape == (2, 3, 3)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        generate(slab_spec(walls__front="rough"), rundir, engine="liggghts", model="stock", force=True)
    assert not (rundir / "meshes").exists() and (rundir / "notes.txt").read_text() == "mine"
    assert [str(w.message).split(": ", 1)[1] for w in caught] == [
        "--force kept notes.txt (not written by shakerdeck) in the new run folder"
    ]
    assert "meshes" not in _manifest(rundir)["files"]


def _liggghts_probe(
    rundir: Path, atoms: list[str], steps: int, *, run: list[str], dt: float | None = None, drive: bool = True
) -> None:
    """Run LIGGGHTS in ``rundir`` on a box of ``atoms`` (``create_atoms``/``set`` lines) with the deck's own
    per-type-pair coefficients, pair style, plates and (``drive``) drive lines, no gravity, the grains integrated
    by the deck's integrator only without the drive (else held where the atoms put them), ``steps`` steps after
    the drive's lines, then the ``run`` lines."""
    m = _manifest(rundir)
    cmds = [ln for ln in (rundir / "in.liggghts").read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    pick = ("fix             m_", "pair_style", "pair_coeff", "neighbor", "neigh_modify")
    setup = [ln for ln in cmds if ln.startswith(pick)]
    plates = [ln for ln in cmds if " mesh/surface " in ln or " wall/gran " in ln]
    moves = [ln for ln in cmds if ln.startswith("fix             shake") or " move/mesh " in ln]
    integrate = [ln for ln in cmds if ln.startswith("fix             integrate")]
    n_types = int(setup[0].split()[6])
    b = m["box"]
    lines = [
        "units cgs",
        "dimension 3",
        "atom_style granular",
        "atom_modify map array",
        "boundary f f f",
        "newton off",
        "communicate single vel yes",
        f"region box block {b['xlo']} {b['xhi']} {b['ylo']} {b['yhi']} {b['zlo']} {b['zhi']} units box",
        f"create_box {n_types} box",
        *atoms,
        "group grains type 1",
        "group walls type 2",
        *setup,
        *plates,
        f"timestep {dt or m['derived']['timestep']!r}",
        *(moves if drive else integrate),
        f"run {steps}",
        *run,
    ]
    (rundir / "in.probe").write_text("\n".join(lines) + "\n")
    _liggghts(rundir, "probe")


@pytest.mark.integration
@pytest.mark.liggghts
def test_liggghts_smooth_plate_is_the_law_against_a_plate_moving_with_the_side_walls(tmp_path: Path) -> None:
    """Grains of the first class's representative radius held (not integrated) pressed into each mesh plate by
    the Hertz compression of an impact at v0 = A omega, moving into it at 10 cm/s and sliding 5 cm/s faster than
    the side walls move at that step (one also over the shared edge of the plate's two triangles), with the
    deck's own coefficient, plate and drive lines, 437 steps after the drive starts: the force of eq. (1) (elastic
    and damping, exact for r_rep) and the viscous shear force of eq. (3), gamma_s m v_rel, against a plate whose
    velocity is the side walls' A omega cos(omega t), read off a wall particle moved by the deck's fix move (a
    plate a quarter period out, A omega sin, would give 10 times that force); the meshes' x (dump mesh/stl)
    is LIGGGHTS's Euler sum of that velocity, within A omega dt of A sin(omega t) and far from A cos."""
    _liggghts_present("liggghts")
    rundir = _generate(tmp_path / "R", "liggghts", walls__front="smooth")
    m, spec = _manifest(rundir), slab_spec()
    d = m["derived"]
    r = m["approximation"]["radius_classes"][0]["r_rep"]
    mass = 4.0 / 3.0 * np.pi * r**3 * spec.system.density
    from shakerdeck.model import contact

    xi = float(contact.hertz_max_compression(d["v_drive"], r, mass, spec.material.y_reduced))
    D, A, omega, dt, n = 6.0, spec.drive.amplitude, d["omega"], d["timestep"], 437
    v_w = float(A * omega * np.cos(omega * n * dt))
    v_g, vz_in = v_w + 5.0, 10.0
    # (x, y, z, vz): front plate, back plate, back plate over the diagonal of its triangles, one touching nothing
    x0, y0 = _stl_triangles(rundir / "meshes" / "plate_back.stl").reshape(-1, 3).min(axis=0)[:2]
    x1, y1 = _stl_triangles(rundir / "meshes" / "plate_back.stl").reshape(-1, 3).max(axis=0)[:2]
    on_edge = (10.0, float(y0 + (10.0 - x0) * (y1 - y0) / (x1 - x0)))
    grains: list[tuple[float, ...]] = [
        (5.0, 5.0, r - xi, -vz_in),
        (12.0, 3.0, D - r + xi, vz_in),
        (*on_edge, D - r + xi, vz_in),
    ]
    grains.append((10.0, 30.0, 3.0, 0.0))
    atoms = []
    for k, (x, y, z, vz) in enumerate(grains, start=1):
        atoms += [f"create_atoms 1 single {x!r} {y!r} {z!r} units box", f"set atom {k} vx {v_g!r} vz {vz!r}"]
    atoms += ["create_atoms 2 single 10.0 100.0 3.0 units box", f"set group all diameter {2 * r!r}"]
    atoms.append(f"set group all density {spec.system.density!r}")
    fmt = " ".join(["%d %d"] + ["%.17g"] * 9)
    _liggghts_probe(
        rundir,
        atoms,
        n,
        run=[
            f'write_dump all custom f.dump id type x y z vx vy vz fx fy fz modify sort id format "{fmt}"',
            "dump plates all mesh/stl 1 plates_*.stl plate_front plate_back",
            "run 0",
            "undump plates",
            "run 1000",  # later in the cycle: at 0.48 T where the step above is at 0.15 T
            "dump plates all mesh/stl 1 plates_*.stl plate_front plate_back",
            "run 0",
        ],
    )
    out = read_final_dump(rundir / "f.dump")
    force = np.stack([out["fx"], out["fy"], out["fz"]], axis=1)
    # the side walls' velocity at this step: the deck's drive, in phase with the meshes' below
    assert out["vx"][4] == pytest.approx(v_w, rel=1e-12) and abs(v_w) > 100.0
    f_n = spec.material.y_reduced * np.sqrt(r) * (2.0 / 3.0 * xi**1.5 + d["B"] * np.sqrt(xi) * vz_in)  # eq. (1)
    f_t = -spec.material.gamma_s * mass * (v_g - v_w)  # eq. (3), the viscous branch
    assert abs(f_t) < spec.material.mu * f_n
    want = np.array([[f_t, 0.0, f_n], [f_t, 0.0, -f_n], [f_t, 0.0, -f_n], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(force[:4], want, rtol=1e-9, atol=1e-9 * f_n)
    quarter = -spec.material.gamma_s * mass * (v_g - A * omega * np.sin(omega * n * dt))
    assert abs(quarter - f_t) > 9 * abs(f_t)
    # the meshes' x at two phases: both plates moved alike, by LIGGGHTS's sum of A omega cos(omega k dt) dt over
    # k = 1..step, within A omega dt of the walls' A sin(omega t); a quarter period out (-+A cos) is centimetres off
    rest = _stl_triangles(rundir / "meshes" / "plate_front.stl")[:, :, 0].min()
    for step in (n, n + 1000):
        moved = _stl_triangles(rundir / f"plates_{step}.stl")
        euler = A * omega * dt * np.cos(omega * dt * np.arange(1, step + 1)).sum()
        assert moved.shape == (4, 3, 3)
        np.testing.assert_allclose(moved[:, :, 0].min(axis=1) - rest, euler, atol=2e-5)  # the dump's 6 digits
        assert abs(euler - A * np.sin(omega * step * dt)) <= A * omega * dt
    assert abs(euler - A * np.cos(omega * step * dt)) > 4.0 and abs(euler + A * np.cos(omega * n * dt)) > 2.0


@pytest.mark.integration
@pytest.mark.liggghts
def test_liggghts_smooth_plate_stops_a_grain_and_throws_it_back(tmp_path: Path) -> None:
    """A grain of the first class's representative radius thrown head on at the resting front plate at v0 = A
    omega (integrated, no gravity, the deck's coefficients and plates, a 20 times finer step): it is stopped and
    thrown back with the restitution of eq. (1)'s normal force against a flat, heavy wall (R_eff = r, m_eff = m;
    the contact ends at zero overlap: LIGGGHTS without limitForce), integrated here independently."""
    from scipy.integrate import solve_ivp

    _liggghts_present("liggghts")
    rundir = _generate(tmp_path / "R", "liggghts", walls__front="smooth")
    m, spec = _manifest(rundir), slab_spec()
    d = m["derived"]
    r = m["approximation"]["radius_classes"][0]["r_rep"]
    mass = 4.0 / 3.0 * np.pi * r**3 * spec.system.density
    v0, dt = d["v_drive"], d["timestep"] / 20.0
    atoms = [
        f"create_atoms 1 single 5.0 5.0 {r + 2.0 * v0 * dt!r} units box",
        f"set atom 1 vz {-v0!r}",
        f"set group all diameter {2 * r!r}",
        f"set group all density {spec.system.density!r}",
    ]
    steps = round(3.0 * d["t_contact_min"] * 4 / dt)  # a few contact times: the grain is gone again
    fmt = " ".join(["%d %d"] + ["%.17g"] * 9)
    dump = f'write_dump all custom b.dump id type x y z vx vy vz fx fy fz modify sort id format "{fmt}"'
    _liggghts_probe(rundir, atoms, steps, run=[dump], dt=dt, drive=False)  # the plate at rest
    out = read_final_dump(rundir / "b.dump")
    y, b = spec.material.y_reduced, d["B"]

    def rhs(_t: float, s: np.ndarray) -> list[float]:
        xi, v = max(s[0], 0.0), s[1]
        return [v, -y * np.sqrt(r) * (2.0 / 3.0 * xi**1.5 + b * np.sqrt(xi) * v) / mass]

    def ends(_t: float, s: np.ndarray) -> float:
        return s[0]

    ends.terminal, ends.direction = True, -1
    sol = solve_ivp(rhs, (0.0, 1.0), [1e-300, v0], events=ends, rtol=1e-11, atol=1e-16, max_step=1e-6)
    eps = -sol.y_events[0][0][1] / v0
    assert 0.3 < eps < 0.95 and out["z"][0] > r  # it came back, off the plate
    assert out["vz"][0] / v0 == pytest.approx(eps, abs=2e-4)  # measured 3e-5 off; the Pade form (force-ends) 1.4e-2
    assert np.all(out["fz"] == 0.0) and out["vx"][0] == 0.0


KILL_AFTER_CHUNK = r"""
import os, signal, sys
from pathlib import Path
from shakerdeck.run import progress
from shakerdeck.run.engine import run_rundir

rundir, n = Path(sys.argv[1]), int(sys.argv[2])
calls = {"n": 0}
orig_chunk = progress.Progress.chunk
def chunk(self, *a, **k):
    orig_chunk(self, *a, **k)
    calls["n"] += 1
    if calls["n"] >= n:
        os.kill(os.getpid(), signal.SIGKILL)
progress.Progress.chunk = chunk
run_rundir(rundir, progress=False)
"""


def m_shake(rundir: Path) -> int:
    """The step the drive starts at."""
    return int(_manifest(rundir)["derived"]["shake_start_step"])


def _frames(path: Path) -> dict[int, str]:
    """A text dump's frames by step (the frame's text)."""
    return {int(b.split("\n", 1)[0]): b for b in path.read_text().split("ITEM: TIMESTEP\n")[1:]}


@pytest.mark.integration
@pytest.mark.liggghts
def test_liggghts_smooth_plates_resume(tmp_path: Path) -> None:
    """kill -9 after a chunk, then ``run --resume``. In the settle phase (plates at rest) the resumed run is byte
    for byte the uninterrupted one. Once the drive runs, LIGGGHTS's restart files hold the meshes' positions and
    the drive's time but not the meshes' velocity (a property it does not restart), so the first half step after
    the resume sees the plates at rest and the run goes on along another trajectory: the frames up to the restart
    are the uninterrupted run's, and the run ends with every grain between the plates."""
    _liggghts_present("liggghts")
    import sys

    ref = _generate(tmp_path / "ref", "liggghts", walls__front="smooth")
    assert run_rundir(ref, progress=False).state == "done"
    for n, identical in ((2, True), (5, False)):  # 3 settle chunks, 1 transient, 2 averaged
        rundir = _generate(tmp_path / f"k{n}", "liggghts", walls__front="smooth")
        killed = subprocess.run(
            [sys.executable, "-c", KILL_AFTER_CHUNK, str(rundir), str(n)], capture_output=True, text=True, timeout=300
        )
        assert killed.returncode == -9, killed.stderr[-2000:]
        # the newest restart the run recorded (its side file): where the resume starts
        restart_step = max(int(f.name.split(".")[1]) for f in (rundir / "restart").glob("restart.*.json"))
        outcome = run_rundir(rundir, resume=True, progress=False)
        assert outcome.state == "done" and outcome.lost_atoms in (0, None) and outcome.escaped_grains == 0
        same = (rundir / "final.dump").read_bytes() == (ref / "final.dump").read_bytes()
        assert same == identical, n
        frames, ref_frames = _frames(rundir / "dumps/dump.avg.txt"), _frames(ref / "dumps/dump.avg.txt")
        assert sorted(frames) == sorted(ref_frames)
        assert all(frames[s] == ref_frames[s] for s in frames if identical or s <= restart_step)
        assert identical or restart_step > m_shake(rundir)  # the second kill: after the drive started
        end = read_final_dump(rundir / "final.dump")
        g = end["type"] != 2
        assert np.all((end["z"][g] > 0.0) & (end["z"][g] < 6.0))
