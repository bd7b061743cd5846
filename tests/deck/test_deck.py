"""Run directories from specs: files, manifest, markers, reproducibility, atomicity, and decks that run."""

from __future__ import annotations

import hashlib
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers.dumpfiles import frames as dump_frames
from helpers.manifests import manifest_view

from shakerdeck.deck import geometry
from shakerdeck.deck import render as deck
from shakerdeck.errors import UserError
from shakerdeck.plugins.lammps_runtime import new_lammps
from shakerdeck.resources import examples_dir, templates_dir
from shakerdeck.specification.derived import derived
from shakerdeck.specification.schema import load_spec, with_overrides

TINY = load_spec(examples_dir() / "tiny.toml")
PAPER = load_spec(examples_dir() / "paper.toml")
MANIFEST_KEYS = {
    "shakerdeck_version",
    "created",
    "seed",
    "engine",
    "model",
    "spec",
    "derived",
    "drive",
    "types",
    "dimension",
    "box",
    "timestep",
    "phases",
    "dump",
    "versions",
    "template_hash",
    "files",
    "physics",
}
PHYSICS_KEYS = {
    "y_reduced",
    "B",
    "gamma_n",
    "gamma_s",
    "mu",
    "limit_damping",
    "wall_mass",
    "mass_model",
    "density",
    "gravity",
    "dimension",
    "amplitude",
    "frequency",
    "rotation",
    "torque",
}


def _phases(text: str) -> list[tuple[str, list[int]]]:
    """(phase name, run lengths) in deck order, from the marker comments."""
    out: list[tuple[str, list[int]]] = []
    for line in text.splitlines():
        m = re.match(r"#\s*shakerdeck:phase\s+(\w+)", line)
        if m:
            out.append((m.group(1), []))
        m = re.match(r"run\s+(\d+)", line)
        if m:
            assert out, "a run before the first phase marker"
            out[-1][1].append(int(m.group(1)))
    return out


def _run_short(rundir: Path, steps: int, monkeypatch) -> object:
    """Run the deck in-process from RUNDIR with every `run N` shortened to `run steps`."""
    text = (rundir / "in.lammps").read_text()
    monkeypatch.chdir(rundir)
    lmp = new_lammps(load_plugin=False)
    lmp.commands_string(re.sub(r"^run\s+\d+", f"run {steps}", text, flags=re.MULTILINE))
    return lmp


def test_generate_exact_rundir(tmp_path):
    rd = deck.generate(TINY, tmp_path / "run")
    assert sorted(p.name for p in rd.iterdir()) == ["dumps", "in.lammps", "initial.data", "manifest.json", "restart"]
    man = manifest_view(rd)
    assert set(man) >= MANIFEST_KEYS
    assert set(man["physics"]) == PHYSICS_KEYS
    d = derived(TINY)
    assert man["derived"]["steps_per_cycle"] == d["steps_per_cycle"] and man["timestep"] == d["timestep"]
    assert man["physics"]["B"] == pytest.approx(1e-4) and man["physics"]["gamma_n"] == 1e4
    assert man["spec"] == TINY.to_dict() and man["seed"] == TINY.run.seed
    assert (man["engine"], man["model"]) == ("lammps", "exact")
    assert man["types"] == {"grain": [1], "wall": [2]}
    assert man["files"] == {"deck": "in.lammps", "data": "initial.data"}
    assert set(man["versions"]) >= {"shakerdeck", "lammps", "plugin"}
    assert "2025" in man["versions"]["lammps"]
    digest = hashlib.sha256((templates_dir() / "lammps_exact.in.j2").read_bytes()).hexdigest()
    assert man["template_hash"] == f"sha256:{digest}"
    ph = man["phases"]
    assert ph["shake_start_step"] == ph["settle_steps"] == d["settle_steps"]
    assert ph["settle_steps"] % d["steps_per_cycle"] == 0
    assert man["dump"]["every_steps"] * TINY.run.snapshots_per_cycle == d["steps_per_cycle"]
    assert {"id", "type", "x", "y", "z", "vx", "vy", "vz", "radius"} <= set(man["dump"]["columns"])
    assert man["drive"]["phase_origin_step"] == ph["shake_start_step"]


def test_deck_markers_and_commands(tmp_path):
    rd = deck.generate(with_overrides(TINY, {"integrator": "stock"}), tmp_path / "run")  # the stock-fix deck
    text = (rd / "in.lammps").read_text()
    man = manifest_view(rd)
    lines = text.splitlines()
    assert lines.count("# shakerdeck:system-begin") == 1 and lines.count("# shakerdeck:system-end") == 1
    begin, end = lines.index("# shakerdeck:system-begin"), lines.index("# shakerdeck:system-end")
    assert begin < end and any(ln.startswith("read_data") for ln in lines[begin:end])
    assert any(ln.startswith("plugin load") for ln in lines[:begin])
    phases = _phases(text)
    ph = man["phases"]
    spc = man["derived"]["steps_per_cycle"]
    assert phases == [
        ("settle", [ph["settle_steps"]]),
        ("transient", [ph["transient_cycles"] * spc]),
        ("average", [ph["average_cycles"] * spc]),
    ]
    for needle in (
        "comm_modify     vel yes",
        "fix             planar grains enforce2d",
        "atom_style      sphere",
        "dimension       2",
        "pair_style      gran/hertz/viscoelastic wall walls wall_mass infinite",
        "pair_coeff      * * 100000000.0 0.0 0.0001 1000.0 0.5",
        "exclude group walls walls",
        "fix             integrate grains nve/sphere\n",
        "move wiggle 4.0 0.0 NULL 0.1 units box",
        "dump            avg grains custom",
    ):
        assert needle in text, needle
    shake = text.index("move wiggle")
    assert text.index("# shakerdeck:phase settle") < shake < text.index("# shakerdeck:phase average")
    assert "#   (1) F_N" in text and "(3) F_S" in text  # eqs. cited


def test_disc_and_limit_damping_variants(tmp_path):
    s = with_overrides(TINY, {"mass_model": "disc", "limit_damping": True, "wall_mass": "own"})
    text = (deck.generate(s, tmp_path / "run") / "in.lammps").read_text()
    assert "nve/sphere disc" in text and "set             type 1 density/disc 2.0" in text
    assert "gran/hertz/viscoelastic limit_damping wall walls wall_mass own" in text


def test_seed_reproduces_identical_files(tmp_path):
    a = deck.generate(TINY, tmp_path / "a", seed=11)
    b = deck.generate(TINY, tmp_path / "b", seed=11)
    c = deck.generate(TINY, tmp_path / "c", seed=12)
    for name in ("in.lammps", "initial.data"):
        assert (a / name).read_bytes() == (b / name).read_bytes()
    ma, mb = (manifest_view(p) for p in (a, b))
    ma.pop("created"), mb.pop("created")
    assert ma == mb and ma["seed"] == 11
    assert (a / "initial.data").read_bytes() != (c / "initial.data").read_bytes()


def test_existing_rundir_and_force(tmp_path):
    rd = deck.generate(TINY, tmp_path / "run")
    (rd / "marker").write_text("old")
    with pytest.raises(UserError, match="exists"):
        deck.generate(TINY, rd)
    with pytest.warns(UserWarning, match="kept marker"):  # the user's file stays, named (issue 24)
        deck.generate(TINY, rd, force=True)
    assert (rd / "marker").read_text() == "old" and (rd / "manifest.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_failure_leaves_no_rundir(tmp_path, monkeypatch):
    def broken(*_a, **_k):
        raise OSError("disk full")

    monkeypatch.setattr(geometry, "write_data", broken)
    with pytest.raises(UserError, match="disk full") as err:  # one line, exit 1 (not a traceback)
        deck.generate(TINY, tmp_path / "run")
    assert err.value.exit_code == 1
    assert list(tmp_path.iterdir()) == []


def test_bad_engine_model_seed(tmp_path):
    with pytest.raises(UserError, match="--engine"):
        deck.generate(TINY, tmp_path / "r", engine="gromacs")
    with pytest.raises(UserError, match="--model"):
        deck.generate(TINY, tmp_path / "r", model="approx")
    with pytest.raises(UserError, match="--seed"):
        deck.generate(TINY, tmp_path / "r", seed=0)
    from shakerdeck.specification.schema import with_overrides

    with pytest.raises(UserError, match="mass_model"):
        deck.generate(with_overrides(TINY, {"mass_model": "disc"}), tmp_path / "r", engine="liggghts")
    assert not (tmp_path / "r").exists()


def test_stock_coefficients_and_deviation(tmp_path):
    rd = deck.generate(TINY, tmp_path / "run", model="stock")
    man = manifest_view(rd)
    text = (rd / "in.lammps").read_text()
    K = TINY.material.radius_classes
    classes = man["approximation"]["radius_classes"]
    assert [c["type"] for c in classes] == [1, *range(3, K + 2)]
    assert man["types"] == {"grain": [1, *range(3, K + 2)], "wall": [2]}
    assert classes[0]["r_lo"] == 0.6 and classes[-1]["r_hi"] == pytest.approx(1.4)
    rep = {c["type"]: c["r_rep"] for c in classes}
    for p in man["approximation"]["pairs"]:
        assert p["kn"] == pytest.approx(2 / 3 * 1e8)
        if p["i"] == 2 or p["j"] == 2:  # wall contact, infinite wall mass: m_eff = grain mass
            r = rep[p["j"] if p["i"] == 2 else p["i"]]
            m_eff = 4 / 3 * np.pi * r**3 * 2.0
        else:
            mi, mj = (4 / 3 * np.pi * rep[t] ** 3 * 2.0 for t in (p["i"], p["j"]))
            m_eff = mi * mj / (mi + mj)
        assert p["eta_n0"] * m_eff == pytest.approx(1e4)  # damping exact for the representatives
        line = (
            f"pair_coeff      {p['i']} {p['j']} hertz {p['kn']:.10g} {p['eta_n0']:.10g} damping viscoelastic "
            f"tangential linear_nohistory {p['x_gamma_t']:.10g} 0.5"
        )
        assert line in text
    dev = man["approximation"]["deviation"]
    assert 0 < dev["epsilon_v0_max_abs_error"] < 0.2
    assert "DEVIATION FROM EQS. (1)-(4)" in text and f"{dev['epsilon_v0_max_abs_error']:.4f}" in text
    assert "plugin load" not in text
    # more classes, smaller deviation
    from shakerdeck.specification.schema import with_overrides

    fine = json.loads(
        (
            deck.generate(with_overrides(TINY, {"radius_classes": 16}), tmp_path / "fine", model="stock")
            / "manifest.json"
        ).read_text()
    )
    assert fine["approximation"]["deviation"]["epsilon_v0_max_abs_error"] < dev["epsilon_v0_max_abs_error"]


@pytest.mark.parametrize(("engine", "model"), [("lammps", "exact"), ("lammps", "stock"), ("liggghts", "stock")])
def test_paper_spec_renders_for_all_variants(tmp_path, engine, model):
    rd = deck.generate(PAPER, tmp_path / "run", engine=engine, model=model)
    man = manifest_view(rd)
    text = (rd / man["files"]["deck"]).read_text()
    assert [p for p, _ in _phases(text)] == ["settle", "transient", "average"]
    assert all(len(runs) == 1 for _, runs in _phases(text))
    assert man["container"]["n_grains"] == 1000
    if engine == "liggghts":
        assert "communicate     single vel yes" in text and "newton          off" in text
        assert "pair_style      gran model hertz/stiffness tangential no_history" in text


@pytest.mark.parametrize("model", ["exact", "stock"])
def test_generated_lammps_deck_runs(tmp_path, monkeypatch, model):
    rd = deck.generate(TINY, tmp_path / "run", model=model)
    lmp = _run_short(rd, 150, monkeypatch)  # 3 phases x 150 steps
    try:
        assert lmp.get_thermo("step") == 450
        assert (
            lmp.get_natoms()
            == manifest_view(rd)["container"]["n_grains"] + manifest_view(rd)["container"]["n_wall_particles"]
        )
        assert lmp.extract_variable("n_lost") == 0
    finally:
        lmp.close()


def test_tiny_deck_full_run_dumps_phases_0_and_pi(tmp_path, monkeypatch):
    rd = deck.generate(TINY, tmp_path / "run")
    man = manifest_view(rd)
    monkeypatch.chdir(rd)
    lmp = new_lammps(load_plugin=False)
    try:
        lmp.file("in.lammps")
        assert lmp.extract_variable("n_lost") == 0
        assert lmp.extract_variable("y_max") < man["container"]["wall_height"]
    finally:
        lmp.close()
    frames = dump_frames(rd / man["dump"]["file"])  # the binary default, parsed by the tests on their own
    steps = [step for step, _, _ in frames]
    ph, every = man["phases"], man["dump"]["every_steps"]
    assert steps == [ph["average_start_step"] + k * every for k in range(man["dump"]["frames"])]
    # phase of each frame: 0 or pi of the drive
    t = (np.array(steps) - ph["shake_start_step"]) * man["timestep"]
    assert np.allclose(np.sin(2 * np.pi * man["drive"]["frequency"] * t), 0.0, atol=1e-9)
    assert all(list(cols) == man["dump"]["columns"] for _, cols, _ in frames)


@pytest.mark.liggghts
def test_liggghts_deck_runs(tmp_path):
    exe = shutil.which("liggghts")
    assert exe, "the Debian liggghts binary is needed (make sysdeps)"
    rd = deck.generate(TINY, tmp_path / "run", engine="liggghts")
    text = (rd / "in.liggghts").read_text()
    (rd / "in.short").write_text(re.sub(r"^run\s+\d+", "run 150", text, flags=re.MULTILINE))
    proc = subprocess.run(
        [exe, "-in", "in.short", "-log", "log.short", "-screen", "/dev/null"],
        cwd=rd,
        capture_output=True,
        text=True,
        timeout=120,
    )
    log = (rd / "log.short").read_text()
    assert proc.returncode == 0, log[-2000:]
    assert "ERROR" not in log
    assert re.search(r"^\s+450\s+333\s", log, flags=re.MULTILINE)  # step 450, all 333 atoms kept


@pytest.mark.integration
def test_cli_generate(tmp_path):
    out = tmp_path / "run"
    cmd = [
        sys.executable,
        "-m",
        "shakerdeck",
        "generate",
        str(examples_dir() / "tiny.toml"),
        "-o",
        str(out),
        "--model",
        "stock",
        "--seed",
        "3",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    man = manifest_view(out)
    assert (man["model"], man["seed"]) == ("stock", 3)
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert again.returncode == 2 and "Traceback" not in again.stderr
    assert len(again.stderr.strip().splitlines()) == 1 and "--force" in again.stderr
    forced = subprocess.run([*cmd, "--force"], capture_output=True, text=True, timeout=120)
    assert forced.returncode == 0
