"""The Python API wraps the stages with the CLI's checks: results equal the library's, errors are one-line
:class:`shakerdeck.UserError` (never ``SystemExit``), and nothing is written by a call that fails."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from helpers.batch_helpers import BAD_LINE, corrupt_deck

import shakerdeck as sd
from shakerdeck.deckcheck.runner import lint as library_lint
from shakerdeck.specification import schema

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"


@pytest.fixture(scope="module")
def done_run(tmp_path_factory) -> sd.RunFolder:
    """A finished, unanalysed tiny run."""
    run = sd.generate(TINY, tmp_path_factory.mktemp("runs") / "tiny")
    run.run(progress=False)
    return run


def test_with_overrides_is_the_schemas(tmp_path):
    spec = sd.load_spec(TINY)
    new = spec.with_overrides({"drive.amplitude": 2.0}, gamma_n=500.0)
    same = schema.with_overrides(schema.load_spec(TINY), {"drive.amplitude": 2.0, "gamma_n": 500.0})
    assert isinstance(new, sd.Spec) and new == same and hash(new) == hash(same)
    assert (new.drive.amplitude, new.material.gamma_n, new.B) == (2.0, 500.0, 500.0 / 1e8)
    assert spec.material.gamma_n == 1e4  # unchanged: specs are immutable
    assert sd.load_spec(new.save(tmp_path / "s.toml")) == new


def _one_line(exc: pytest.ExceptionInfo) -> str:
    text = str(exc.value)
    assert text and "\n" not in text
    return text


@pytest.mark.parametrize(
    ("call", "needle"),
    [
        (lambda tmp: sd.load_spec(tmp / "missing.toml"), "spec file not found"),
        (lambda tmp: sd.load_spec(TINY).with_overrides(gamma_n=-1.0), "gamma_n"),
        (lambda tmp: sd.load_spec(TINY).with_overrides(nonsense=1), "unknown spec field 'nonsense'"),
        (lambda tmp: sd.generate(TINY, tmp, seed=0), "seed= must be a positive integer"),
        (lambda tmp: sd.open_run(tmp / "none"), "does not exist"),
        (lambda tmp: sd.open_run(tmp).manifest, "manifest.json not found"),
        (lambda tmp: sd.open_sweep(tmp), "is not a sweep folder"),
        (lambda tmp: sd.sweep(TINY, {"gamma_n": "log:1:2"}, tmp / "s"), "log:START:STOP:COUNT"),
        (lambda tmp: sd.sweep(TINY, ["gamma_n=1,2"], tmp / "s"), "must be a mapping"),
        (lambda tmp: sd.sweep(sd.load_spec(TINY).with_overrides(gamma_n=5.0), {"mu": "-1,1"}, tmp / "s"), "mu"),
        (lambda tmp: sd.analyze(tmp / "nothing"), "no such file or folder"),
        (lambda tmp: sd.analyze([TINY]), "dump files need the drive"),
        (lambda tmp: sd.lint(TINY.with_name("none.lammps")), "none.lammps"),
        (lambda tmp: sd.reproduce(tmp, report_only=True), "holds no reproduction"),
        (lambda tmp: sd.reproduce(tmp, mode="medium"), "mode must be one of"),
        (lambda tmp: sd.study(TINY, {"no_such_knob": [1]}, tmp / "st"), "no_such_knob"),
    ],
)
def test_bad_input_is_one_line_user_error(tmp_path, call, needle):
    with pytest.raises(sd.UserError) as exc:
        call(tmp_path)
    assert needle in _one_line(exc)
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # nothing written, not even a spec file


def test_a_failed_run_raises_run_error_with_the_engines_message(tmp_path):
    run = sd.generate(TINY, tmp_path / "bad")
    corrupt_deck(run.path)
    with pytest.raises(sd.RunError) as exc:
        run.run(progress=False)
    assert BAD_LINE in _one_line(exc) and exc.value.exit_code == 1 and exc.value.outcome.state == "failed"
    assert run.status.state == "failed"
    out = run.run(progress=False, check=False)
    assert (out.state, out.exit_code) == ("failed", 1) and BAD_LINE in out.reason


def test_a_done_run_is_not_rerun(done_run):
    with pytest.raises(sd.UserError) as exc:
        done_run.run(progress=False)
    assert "already done" in _one_line(exc)
    with pytest.raises(sd.UserError, match="no complete analysis"):
        _ = done_run.analysis


def test_lint_is_the_librarys(done_run, tmp_path):
    deck = tmp_path / "in.lammps"
    deck.write_text(
        "\n".join(
            ln for ln in (done_run.path / "in.lammps").read_text().splitlines() if not ln.startswith("comm_modify")
        )
        + "\n"
    )
    (tmp_path / "initial.data").symlink_to(done_run.path / "initial.data")
    findings = sd.lint(deck)
    assert findings == library_lint(deck) and "comm-vel" in {f.rule for f in findings}
    assert sd.lint(deck, select="comm-vel,timestep") == library_lint(deck, select=["comm-vel", "timestep"])
    assert done_run.lint() == library_lint(done_run.path) == []


def test_a_sweep_of_a_spec_file_names_that_file(tmp_path):
    spec = sd.load_spec(TINY)  # as loaded: its own file is the sweep's spec
    a = sd.sweep(spec, {"gamma_n": [2000.0, 1e4], "seed": "1..2"}, tmp_path / "a", progress=False)
    assert a.params == {"gamma_n": [2000.0, 1e4], "seed": [1, 2]} and len(a.points) == 4
    assert json.loads((a.path / "sweep.json").read_text())["spec_path"] == str(TINY)
    assert not (a.path / "spec.toml").exists()  # the file is named, not copied
    again = sd.sweep(TINY, {"gamma_n": "2000,10000", "seed": "1..2"}, tmp_path / "a", progress=False)
    assert again.path == a.path and again.points == a.points
    assert [s.state for s in a.status] == ["pending"] * 4


def test_a_sweep_of_another_spec_is_refused_and_its_spec_file_kept(tmp_path):
    first = sd.load_spec(TINY).with_overrides(mu=0.3)
    s = sd.sweep(first, {"gamma_n": [1e4]}, tmp_path / "s", progress=False)
    spec_file = s.path / "spec.toml"  # no file holds it: the folder keeps its own
    assert json.loads((s.path / "sweep.json").read_text())["spec_path"] == str(spec_file)
    assert sd.load_spec(spec_file) == first
    text = spec_file.read_text()
    with pytest.raises(sd.UserError) as exc:
        sd.sweep(first.with_overrides(mu=0.4), {"gamma_n": [1e4]}, tmp_path / "s", progress=False)
    assert "another spec" in _one_line(exc)
    assert spec_file.read_text() == text


def test_study_of_an_overridden_spec(tmp_path):
    spec = sd.load_spec(TINY).with_overrides({"walls.upper": "particles"}, average_cycles=1)
    out = sd.study(spec, {"mu": [0.0]}, tmp_path / "st", progress=False)
    spec_file = out.root / "spec.toml"
    assert sd.load_spec(spec_file) == spec
    assert len(out.results) == 2 and not out.failed and not out.waiting
    assert [(r.point.key, r.point.value) for r in out.results] == [(None, None), ("material.mu", 0.0)]
    assert all(r.pattern is not None for r in out.results)
    assert os.path.relpath(spec_file, out.root) in out.paths["md"].read_text()  # study.md: relative to its folder
