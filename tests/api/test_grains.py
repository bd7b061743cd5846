"""Into the grains: a run folder's dump as an MDAnalysis ``Universe`` (``grains``, ``walls``, frames with time and
drive phase) and its thermo log as a DataFrame."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from helpers.dumpfiles import frames as dump_frames

import shakerdeck as sd
from shakerdeck.analysis.dump import scan_dump

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"


@pytest.fixture(scope="module")
def done_run(tmp_path_factory) -> sd.RunFolder:
    """A finished tiny run with a movie dump (all atoms) besides the analysis dump (grains only)."""
    spec = sd.load_spec(TINY).with_overrides(movie_every=0.05)
    run = sd.generate(spec, tmp_path_factory.mktemp("grains") / "tiny")
    run.run(progress=False)
    return run


def test_universe_groups_are_the_manifests(done_run):
    m = done_run.manifest.as_layout1()
    u = done_run.universe()
    assert len(u.grains) == m["container"]["n_grains"] == len(u.atoms)
    assert len(u.walls) == 0  # the analysis dump holds the grains only
    movie = done_run.universe(dump="movie")
    assert len(movie.grains) == m["container"]["n_grains"]
    assert len(movie.walls) == m["container"]["n_wall_particles"] > 0
    assert set(movie.walls.types.astype(int)) == set(m["types"]["wall"])


@pytest.mark.parametrize("dump", ["analysis", "movie"])
def test_frames_carry_time_and_drive_phase(done_run, dump):
    m = done_run.manifest.as_layout1()
    entry = m["dump"] if dump == "analysis" else m["movie_dump"]
    info = scan_dump(done_run.path / entry["file"])
    u = done_run.universe(dump=dump)
    assert u.trajectory.n_frames == info.n_frames == entry["frames"]
    times = done_run.frame_times(dump=dump)
    assert list(times["step"]) == list(info.steps)
    origin, period, dt = m["drive"]["phase_origin_step"], m["drive"]["period"], m["timestep"]
    for ts, step in zip(u.trajectory, info.steps, strict=True):
        assert ts.data["step"] == step
        assert ts.time == pytest.approx(step * dt)
        expected = ((step - origin) * dt / period) % 1.0
        assert min(abs(ts.data["drive_phase"] - expected), 1 - abs(ts.data["drive_phase"] - expected)) < 1e-9
        assert ts.data["phase"] == "average"
    assert times["time"].to_numpy() == pytest.approx(info.steps * dt)
    assert set(times["phase"]) == {"average"}


def test_positions_are_the_dumps_own(done_run):
    """MDAnalysis shifts positions to the box origin; the universe gives the dump's coordinates (cm) back."""
    path = done_run.path / done_run.manifest["dump"]["file"]
    _, columns, table = dump_frames(path)[0]  # the dump (binary by default) parsed on its own
    n = len(table)
    first = table[np.argsort(table[:, 0])][:, [columns.index(c) for c in "xyz"]]
    u = done_run.universe()
    u.trajectory[0]
    assert u.atoms.positions == pytest.approx(first, abs=1e-4)
    assert "radius" in u.trajectory.ts.data and len(u.trajectory.ts.data["radius"]) == n


def test_thermo_is_every_run_section(done_run):
    thermo = done_run.thermo
    assert {"Step", "Time", "c_ke_grains", "v_wall_x", "phase"} <= set(thermo.columns)
    steps = thermo["Step"].to_numpy()
    assert (np.diff(steps) > 0).all()
    p = done_run.manifest.as_layout1()["phases"]
    assert steps[0] == 0 and steps[-1] == p["average_start_step"] + p["average_steps"]
    assert thermo["Time"].to_numpy() == pytest.approx(steps * done_run.manifest.timestep, rel=1e-6, abs=1e-12)
    assert list(dict.fromkeys(thermo["phase"])) == ["settle", "transient", "average"]
    assert (thermo.loc[thermo["phase"] == "settle", "Step"] < p["shake_start_step"]).all()


def test_thermo_after_a_resume_keeps_the_redone_rows(done_run, tmp_path):
    """A resumed run appends the steps it did again: the later rows are the ones kept, in step order."""
    copy = tmp_path / "run"
    copy.mkdir()
    for name in ("manifest.json", "status.json"):
        (copy / name).write_text((done_run.path / name).read_text())
    log = (done_run.path / "log.lammps").read_text()
    redo = (
        "   Step          Time       c_ke_grains\n      2970   0.1   5\n      5940   0.2   6\n"
        "Loop time of 0.1 on 1 procs for 2970 steps with 106 atoms\n"
    )
    (copy / "log.lammps").write_text(log + redo)
    thermo = sd.open_run(copy).thermo
    assert (np.diff(thermo["Step"]) > 0).all()
    assert thermo.set_index("Step").loc[5940, "c_ke_grains"] == 6


def test_thermo_and_universe_say_what_is_missing(tmp_path):
    run = sd.generate(TINY, tmp_path / "fresh")
    with pytest.raises(sd.UserError, match=r"no log\.lammps yet"):
        _ = run.thermo
    with pytest.raises(sd.UserError, match="no analysis dump yet"):
        run.universe()
    with pytest.raises(sd.UserError, match="no movie dump"):
        run.universe(dump="movie")
    with pytest.raises(sd.UserError, match="dump must be one of"):
        run.universe(dump="final")
    status = json.loads((run.path / "status.json").read_text()) if (run.path / "status.json").exists() else {}
    status.update(state="done", engine="reference")
    (run.path / "status.json").write_text(json.dumps(status))
    (run.path / "log.lammps").write_text("an older LAMMPS run's log\n")
    with pytest.raises(sd.UserError, match="reference engine writes no thermo log"):
        _ = run.thermo


def test_an_analysisbase_subclass_runs_on_the_universe(done_run):
    """One's own per-frame analysis, the MDAnalysis way: the frames carry the dump's heights and their drive."""
    from MDAnalysis.analysis.base import AnalysisBase

    class BedHeight(AnalysisBase):
        def __init__(self, grains):
            super().__init__(grains.universe.trajectory)
            self.grains = grains

        def _prepare(self):
            self.results.height, self.results.drive_phase = [], []

        def _single_frame(self):
            self.results.height.append(float(self.grains.positions[:, 1].max()))
            self.results.drive_phase.append(self._ts.data["drive_phase"])

    u = done_run.universe()
    heights = BedHeight(u.grains).run().results
    expected = [f.positions[:, 1].max() for f in _frames(done_run)]
    assert heights.height == pytest.approx(expected, abs=1e-4)
    assert heights.drive_phase == pytest.approx(list(done_run.frame_times()["drive_phase"]))


def _frames(run: sd.RunFolder):
    from shakerdeck.analysis.dump import iter_frames

    return list(iter_frames(run.path / run.manifest["dump"]["file"]))


def test_binary_and_text_universes_of_one_run_agree(done_run, tmp_path):
    """The same spec with ``dump_format = "text"`` (MDAnalysis's own LAMMPSDUMP parser and reader) and the
    default binary dump (dumpbin's parser and reader): the same topology and frames, to the text's %.10g."""
    assert done_run.manifest["dump"]["file"].endswith(".bin")
    spec = sd.load_spec(TINY).with_overrides(movie_every=0.05, dump_format="text")
    text_run = sd.generate(spec, tmp_path / "text")
    text_run.run(progress=False)
    ub, ut = done_run.universe(), text_run.universe()
    assert type(ub.trajectory).__name__ == "BinaryDumpReader" and type(ut.trajectory).__name__ != "BinaryDumpReader"
    assert np.array_equal(ub.atoms.ids, ut.atoms.ids) and list(ub.atoms.types) == list(ut.atoms.types)
    assert ub.atoms.masses == pytest.approx(ut.atoms.masses, rel=1e-9)  # the mass column (g)
    assert len(ub.atoms.residues) == len(ut.atoms.residues) == 1 and list(ub.atoms.segids) == list(ut.atoms.segids)
    assert ub.trajectory.n_frames == ut.trajectory.n_frames == done_run.manifest.dump.frames
    for tb, tt in zip(ub.trajectory, ut.trajectory, strict=True):
        assert tb.data["step"] == tt.data["step"] and tb.time == pytest.approx(tt.time)
        assert tb.dimensions == pytest.approx(tt.dimensions)
        assert ub.atoms.positions == pytest.approx(ut.atoms.positions, abs=1e-5)  # float32, as MDAnalysis
        assert ub.atoms.velocities == pytest.approx(ut.atoms.velocities, rel=1e-6, abs=1e-4)  # float32 too
        for key in ("radius", "omegaz", "drive_phase", "wall_x", "phase"):
            assert (
                tb.data[key] == pytest.approx(tt.data[key], rel=1e-9, abs=1e-12)
                if key != "phase"
                else tb.data[key] == tt.data[key]
            )
    # random access and a second pass read the same frames
    ub.trajectory[2]
    step = ub.trajectory.ts.data["step"]
    assert [ts.data["step"] for ts in ub.trajectory][2] == step
