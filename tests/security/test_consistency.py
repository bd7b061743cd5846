"""Cross-checks between a run folder's files (issue 24).

* The manifest against the deck in ``run`` (every engine), ``analyze`` and ``lint RUNDIR``: a manifest edited after
  ``generate`` (γ_n 1e4 → 100 while the deck keeps B = 1e-4) is one line naming the field, both values and
  ``generate --force``; a fresh folder of every engine, model and wall kind has no mismatch, and ``study``'s
  rewrite of ``manifest["engine"]`` trips nothing.
* The dump against the manifest in ``analyze``: a dump of another run folder, and a done run's dump cut short.
* Steps per drive cycle at ``generate`` (a unit slip, ``frequency = 1e5``) and a warning for an absurd Γ.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from helpers.manifests import manifest_view

from shakerdeck.cli import main
from shakerdeck.deck.parse import read_commands
from shakerdeck.deck.render import generate
from shakerdeck.deckcheck import lint
from shakerdeck.run.engine import run_rundir
from shakerdeck.rundir.consistency import deck_mismatches, dump_mismatch
from shakerdeck.rundir.manifest import read_manifest
from shakerdeck.specification.derived import MIN_STEPS_PER_CYCLE, derived
from shakerdeck.specification.schema import load_spec, spec_from_dict, with_overrides

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"
DUMP = "dumps/dump.avg.txt"


def _text_spec():
    """The tiny spec with the text averaging dump: these cases read and splice its frames as text."""
    return with_overrides(load_spec(TINY), {"dump_format": "text"})


@pytest.fixture(scope="module")
def finished(finished_text: Path) -> Path:
    """The text-dump variant of the shared finished run (see ``_text_spec``)."""
    return finished_text


REGENERATE = "generate SPEC -o"


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns(".run.lock", "analysis"))
    return dst


def _edit_manifest(rundir: Path, **paths: object) -> None:
    """Set dotted manifest paths (``physics__gamma_n=100``: ``__`` for the dots), as a user editing it would."""
    m = read_manifest(rundir)
    for path, value in paths.items():
        *parents, leaf = path.split("__")
        node = m
        for key in parents:
            node = node[key]
        node[leaf] = value
    (rundir / "manifest.json").write_text(json.dumps(m, indent=2))


def _one_error(capsys: pytest.CaptureFixture[str], code: int, argv: list[str]) -> str:
    assert main(argv) == code
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("shakerdeck: error: "), err
    return err[0]


def _gamma_n_edited(rundir: Path) -> None:
    """γ_n 1e4 → 100 in the manifest (where schema 2 stores it, and B = γ_n/Y with it), the deck left with
    B = 1e-4."""
    _edit_manifest(rundir, spec__material__gamma_n=100.0, derived__B=1e-6)


def _as_layout1(rundir: Path) -> None:
    """Rewrite the folder's manifest in schema 1 (the layout of the folders written before schema 2)."""
    (rundir / "manifest.json").write_text(json.dumps(manifest_view(rundir), indent=1))


# ------------------------------------------------------------------------------------------------------------
# the manifest against the deck


@pytest.mark.parametrize("engine", ["lammps", "reference"])
def test_run_refuses_a_manifest_edited_after_generate(
    engine: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rundir = generate(_text_spec(), tmp_path / "run")
    _gamma_n_edited(rundir)
    line = _one_error(capsys, 2, ["run", str(rundir), "--engine", engine, "--no-progress"])
    assert "derived.B = 1e-06" in line and "0.0001" in line and "pair_coeff" in line
    assert "spec.material.gamma_n" in line and f"{REGENERATE} {rundir} --force" in line
    assert not (rundir / "status.json").exists() and not (rundir / DUMP).exists()


def test_an_edited_schema_1_manifest_is_refused_too(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A folder in the older layout (its copies of γ_n in ``physics``) is compared at every copy."""
    rundir = generate(load_spec(TINY), tmp_path / "run")
    _as_layout1(rundir)
    assert deck_mismatches(read_commands(rundir / "in.lammps"), read_manifest(rundir)) == []
    _edit_manifest(rundir, physics__gamma_n=100.0, physics__B=1e-6)
    line = _one_error(capsys, 2, ["run", str(rundir), "--no-progress"])
    assert "physics.B = 1e-06" in line and "physics.gamma_n" in line and "pair_coeff" in line


@pytest.mark.parametrize(
    ("layout", "edit", "field", "manifest_value", "deck_value"),
    [
        (2, {"spec__drive__amplitude": 2.0}, "spec.drive.amplitude", "2", "4"),
        (2, {"derived__period": 0.2}, "derived.period", "0.2", "0.1"),
        (2, {"spec__drive__frequency": 5.0}, "spec.drive.frequency", "5", "10"),
        (2, {"derived__timestep": 2e-5}, "derived.timestep", "2e-05", "3.367003367e-05"),
        (2, {"spec__material__mu": 0.3}, "spec.material.mu", "0.3", "0.5"),
        (2, {"spec__material__gamma_s": 10.0}, "spec.material.gamma_s", "10", "1000"),
        (2, {"spec__material__y_reduced": 1e7}, "spec.material.y_reduced", "10000000", "100000000"),
        (2, {"spec__material__limit_damping": True}, "spec.material.limit_damping", "True", "False"),
        (2, {"spec__system__gravity": 100.0}, "spec.system.gravity", "100", "981"),
        (2, {"derived__average_steps": 2970}, "derived.average_steps", "2970", "5940"),
        (2, {"walls__flat__ymin": 30.0}, "walls.flat.ymin", "30", "40.34493735"),
        (2, {"derived__dump_every_steps": 990}, "derived.dump_every_steps", "990", "1485"),
        (1, {"drive__amplitude": 2.0}, "drive.amplitude", "2", "4"),
        (1, {"drive__frequency": 5.0, "drive__period": 0.2}, "drive.period", "0.2", "0.1"),
        (1, {"physics__frequency": 5.0}, "physics.frequency", "5", "10"),
        (1, {"timestep": 2e-5}, "timestep", "2e-05", "3.367003367e-05"),
        (1, {"physics__mu": 0.3}, "physics.mu", "0.3", "0.5"),
        (1, {"physics__gamma_s": 10.0}, "physics.gamma_s", "10", "1000"),
        (1, {"physics__y_reduced": 1e7}, "physics.y_reduced", "10000000", "100000000"),
        (1, {"physics__limit_damping": True}, "physics.limit_damping", "True", "False"),
        (1, {"physics__gravity": 100.0}, "physics.gravity", "100", "981"),
        (1, {"phases__average_steps": 2970}, "phases.average_steps", "2970", "5940"),
        (1, {"dump__every_steps": 990}, "dump.every_steps", "990", "1485"),
    ],
)
@pytest.mark.parametrize("integrator", ["fused", "stock"])
def test_each_physical_field_is_compared(
    layout: int, edit: dict, field: str, manifest_value: str, deck_value: str, integrator: str, tmp_path: Path
) -> None:
    """Both per-step decks: the fused fix's keywords and the five stock fixes say the same quantities, in
    either manifest layout (schema 2: the value's one home; schema 1: each copy)."""
    rundir = generate(with_overrides(load_spec(TINY), {"integrator": integrator}), tmp_path / "run")
    if layout == 1:
        _as_layout1(rundir)
    _edit_manifest(rundir, **edit)
    found = deck_mismatches(read_commands(rundir / "in.lammps"), read_manifest(rundir))
    hit = next((m for m in found if m.field == field), None)
    assert hit is not None, [m.field for m in found]
    assert f"says {field} = {manifest_value} but in.lammps:" in hit.text() and hit.text().endswith(deck_value)


def test_analyze_refuses_a_manifest_edited_after_the_run(
    finished: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rundir = _copy(finished, tmp_path / "run")
    _gamma_n_edited(rundir)
    line = _one_error(capsys, 2, ["analyze", str(rundir), "--no-progress"])
    assert "derived.B = 1e-06" in line and "spec.material.gamma_n" in line and "--force" in line
    assert not (rundir / "analysis").exists()  # nothing labelled gamma_n = 100


def test_lint_of_the_run_folder_reports_the_edited_manifest(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rundir = generate(load_spec(TINY), tmp_path / "run")
    assert not [f for f in lint(rundir) if f.rule == "manifest"]
    _gamma_n_edited(rundir)
    found = [f for f in lint(rundir) if f.rule == "manifest"]
    assert found and all(f.severity == "error" for f in found)
    assert any("spec.material.gamma_n = 100" in f.message and "10000" in f.message for f in found)
    assert main(["lint", str(rundir)]) == 1
    assert "[manifest]" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("engine", "model", "overrides"),
    [
        ("lammps", "exact", {}),
        ("lammps", "exact", {"walls.side": "smooth"}),
        ("lammps", "exact", {"walls.bottom": "smooth", "walls.upper": "particles"}),
        (
            "lammps",
            "exact",
            {
                "limit_damping": True,
                "wall_mass": "own",
                "torque": "paper",
                "mass_model": "disc",
                "gamma_n": 2345.0,
                "snapshots_per_cycle": 4,
            },
        ),
        ("lammps", "stock", {"walls.upper": "particles"}),
        ("liggghts", "stock", {"walls.upper": "particles"}),
    ],
)
def test_fresh_folders_have_no_mismatch(engine: str, model: str, overrides: dict, tmp_path: Path) -> None:
    spec = with_overrides(load_spec(TINY), overrides) if overrides else load_spec(TINY)
    rundir = generate(spec, tmp_path / "run", engine=engine, model=model)
    manifest = read_manifest(rundir)
    deck = rundir / manifest["files"]["deck"]
    assert deck_mismatches(read_commands(deck), manifest) == []
    manifest["engine"] = "reference"  # what generate(run_engine="reference") writes for a study
    assert deck_mismatches(read_commands(deck), manifest) == []


def test_a_study_point_run_by_the_reference_engine_is_not_tripped(
    finished: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rundir = _copy(finished, tmp_path / "run")
    _edit_manifest(rundir, engine="reference")
    assert main(["analyze", str(rundir), "--no-progress"]) == 0
    assert main(["lint", str(rundir), "--select", "manifest"]) == 0


# ------------------------------------------------------------------------------------------------------------
# the dump against the manifest


def _frames(dump: Path) -> list[str]:
    lines = dump.read_text().splitlines(keepends=True)
    n = int(lines[3]) + 9
    return ["".join(lines[i : i + n]) for i in range(0, len(lines), n)]


def test_a_dump_of_another_run_folder_is_refused(
    finished: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The other run settles 0.1 s instead of 0.3 s: its frames lie before this run's average phase."""
    other = generate(with_overrides(_text_spec(), {"settle_time": 0.1}), tmp_path / "other")
    assert run_rundir(other, progress=False).state == "done"
    rundir = _copy(finished, tmp_path / "run")
    shutil.copy(other / DUMP, rundir / DUMP)
    line = _one_error(capsys, 2, ["analyze", str(rundir), "--no-progress"])
    m = manifest_view(rundir)
    start = m["phases"]["average_start_step"]
    assert "belongs to another run" in line and DUMP in line
    assert f"average phase is steps {start}..{start + m['phases']['average_steps']}" in line
    assert f"({m['dump']['frames']} frames)" in line
    assert not (rundir / "analysis").exists()


def test_a_done_runs_dump_cut_short_is_refused(
    finished: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rundir = _copy(finished, tmp_path / "run")
    frames = _frames(rundir / DUMP)
    total = manifest_view(rundir)["dump"]["frames"]
    assert len(frames) == total
    (rundir / DUMP).write_text("".join(frames[:3]))
    line = _one_error(capsys, 2, ["analyze", str(rundir), "--no-progress"])
    assert f"holds 3 of the {total} frames" in line and "the run is done" in line and "--force" in line
    (rundir / DUMP).write_text("".join(frames)[:-40])  # cut inside the last frame: one frame short
    assert main(["analyze", str(rundir), "--no-progress"]) == 2
    warning, error = capsys.readouterr().err.strip().splitlines()
    assert "truncated" in warning and f"holds {total - 1} of the {total} frames" in error


def test_an_unfinished_runs_partial_dump_is_still_analysed(
    finished: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rundir = _copy(finished, tmp_path / "run")
    frames = _frames(rundir / DUMP)
    (rundir / DUMP).write_text("".join(frames[:4]))
    status = json.loads((rundir / "status.json").read_text())
    (rundir / "status.json").write_text(json.dumps({**status, "state": "cancelled"}))
    assert main(["analyze", str(rundir), "--no-progress"]) == 0
    assert "not 'done'" in capsys.readouterr().err


def test_dump_mismatch_rule() -> None:
    m = {"phases": {"average_start_step": 100, "average_steps": 40}, "dump": {"every_steps": 10}}
    assert dump_mismatch([100, 110, 120, 130, 140], m, done=True) is None
    assert dump_mismatch([100, 110, 120, 120, 130, 140], m, done=True) is None  # a resumed run's repeat
    assert dump_mismatch([100, 110], m, done=False) is None
    assert "2 of the 5 frames" in dump_mismatch([100, 110], m, done=True)
    assert "another run" in dump_mismatch([100, 115], m, done=False)  # off the dump interval
    assert "another run" in dump_mismatch([60, 70, 80, 90, 100], m, done=False)  # before the average phase
    assert dump_mismatch([1, 2], {}, done=True) is None  # nothing to compare


# ------------------------------------------------------------------------------------------------------------
# steps per drive cycle, and an absurd drive


def test_a_drive_of_too_few_steps_per_cycle_is_refused_at_generate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "slip.toml"
    spec.write_text(TINY.read_text().replace("frequency = 10.0", "frequency = 1e5"))
    assert derived(load_spec(spec))["steps_per_cycle"] == 2  # what would have run
    line = _one_error(capsys, 2, ["generate", str(spec), "-o", str(tmp_path / "r")])
    assert "[drive] frequency = 100000 Hz" in line and "only 2 steps" in line
    assert f"fewer than the {MIN_STEPS_PER_CYCLE}" in line and "Hz" in line
    assert not (tmp_path / "r").exists()


def test_the_minimum_is_the_time_step_rule_s(tmp_path: Path) -> None:
    """At the minimum a period is accepted; one step fewer is not (an explicit time step sets the count)."""
    base = {
        "system": {"n_grains": 50, "width": 20.0},
        "drive": {"frequency": 10.0},
        "run": {"settle_time": 0.3, "transient_cycles": 1, "average_cycles": 2, "force_timestep": True},
    }
    for steps, ok in ((MIN_STEPS_PER_CYCLE, True), (MIN_STEPS_PER_CYCLE - 2, False)):
        data = json.loads(json.dumps(base))
        data["run"]["timestep"] = 0.1 / steps
        spec = spec_from_dict(data, source="s.toml")
        assert derived(spec)["steps_per_cycle"] == steps
        if ok:
            generate(spec, tmp_path / f"r{steps}")
        else:
            with pytest.raises(Exception, match=f"only {steps} steps"):
                generate(spec, tmp_path / f"r{steps}")


def test_an_absurd_gamma_is_warned_about(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "fast.toml"
    spec.write_text(TINY.read_text().replace("frequency = 10.0", "frequency = 100"))
    assert main(["generate", str(spec), "-o", str(tmp_path / "r")]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("shakerdeck: warning: ") and "Gamma" in err[0], err
    assert "1.61e+03 g" in err[0] and "frequency = 100 Hz" in err[0]
    assert main(["generate", str(TINY), "-o", str(tmp_path / "paper-like")]) == 0
    assert "warning" not in capsys.readouterr().err  # Γ = 16 of the paper's drive is fine
    assert main(["sweep", str(TINY), "-p", "frequency=100", "-o", str(tmp_path / "sw"), "--no-progress"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("shakerdeck: warning: ") and "1.61e+03 g" in err[0], err


def test_a_sweep_points_manifest_swapped_with_anothers_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A garbled point: p0000 holds p0001's manifest (γ_n 3000 where its deck says 1000)."""
    sweepdir = tmp_path / "sw"
    assert main(["sweep", str(TINY), "-p", "gamma_n=1e3,3e3", "-o", str(sweepdir), "--no-progress"]) == 0
    capsys.readouterr()
    shutil.copy(sweepdir / "p0001" / "manifest.json", sweepdir / "p0000" / "manifest.json")
    line = _one_error(capsys, 2, ["run", str(sweepdir / "p0000"), "--no-progress"])
    assert "derived.B = 3e-05" in line and "1e-05" in line and "--force" in line
    assert not (sweepdir / "p0000" / "status.json").exists()
