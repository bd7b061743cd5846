"""How a run fails: LAMMPS's and the OS's errors are a failed run with one line; a shakerdeck bug propagates with
its traceback after ``status.json`` says failed; stock decks need no plugin."""

from __future__ import annotations

from pathlib import Path

import pytest

from shakerdeck.cli import main
from shakerdeck.deck.render import generate
from shakerdeck.errors import UserError
from shakerdeck.plugins import PLUGIN_ENV, plugin_path
from shakerdeck.plugins.lammps_runtime import lmp_env
from shakerdeck.run import external, inprocess
from shakerdeck.run.engine import run_rundir
from shakerdeck.rundir.dumps import FINAL_DUMP
from shakerdeck.rundir.status import read_status
from shakerdeck.specification.schema import load_spec, with_overrides

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "examples" / "tiny.toml"
SHORT = {"settle_time": 0.1, "transient_cycles": 0, "average_cycles": 1}
DRIVER_MODULES = {1: inprocess, 2: external}


def tiny(tmp_path: Path, model: str = "exact") -> Path:
    return generate(with_overrides(load_spec(TINY), SHORT), tmp_path / "run", model=model)


def _bug(*_: object, **__: object) -> None:
    raise TypeError("injected bug")


@pytest.mark.parametrize("np_", [1, 2])
def test_shakerdeck_bug_propagates_and_marks_run_failed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, np_: int
) -> None:
    rundir = tiny(tmp_path)
    monkeypatch.setattr(DRIVER_MODULES[np_], "record_restart", _bug)
    with pytest.raises(TypeError, match="injected bug"):
        run_rundir(rundir, np=np_, progress=False)
    status = read_status(rundir)
    assert status["state"] == "failed"
    assert "internal error" in status["reason"] and "TypeError" in status["reason"]
    assert not (rundir / FINAL_DUMP).exists()
    # the CLI does not turn it into an exit code either: the traceback reaches the user
    with pytest.raises(TypeError):
        main(["run", str(rundir), "--np", str(np_), "--no-progress", "--force"])


def test_bug_in_progress_reporting_propagates(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A bug outside the LAMMPS calls but inside the driver's loop is not mistaken for a LAMMPS error."""
    rundir = tiny(tmp_path)
    monkeypatch.setattr("shakerdeck.run.progress.Progress.chunk", lambda *a: [][1])
    with pytest.raises(IndexError):
        run_rundir(rundir, progress=False)
    assert read_status(rundir)["state"] == "failed"


def test_os_error_is_a_failed_run_with_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    rundir = tiny(tmp_path)

    def disk_full(*_: object, **__: object) -> None:
        raise OSError(28, "No space left on device", str(rundir / "restart" / "restart.1.json"))

    monkeypatch.setattr(inprocess, "record_restart", disk_full)
    assert main(["run", str(rundir), "--no-progress"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "No space left on device" in err[0]
    status = read_status(rundir)
    assert status["state"] == "failed" and "No space left on device" in status["reason"]


def test_lammps_error_type_is_what_the_wheel_raises(tmp_path: Path) -> None:
    """The guard converts exactly the wheel's exception for LAMMPS's ERROR (a plain Exception)."""
    session = inprocess.LammpsSession(load_plugin=False)
    try:
        with pytest.raises(inprocess.EngineError, match=r"^ERROR: Unknown command: bogus_command"):
            session.command("bogus_command 1 2")
        with pytest.raises(KeyError), session.guard():  # not LAMMPS's: left alone
            raise KeyError("x")
    finally:
        session.close()


# ------------------------------------------------------------------------------------------------------------
# the plugin is needed only by decks that use its pair style


def test_lmp_env_requires_the_plugin_only_when_asked(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    built = lmp_env({})
    assert built["LAMMPS_PLUGIN_PATH"] == str(plugin_path().parent)
    monkeypatch.setenv(PLUGIN_ENV, str(tmp_path / "missing.so"))
    env = lmp_env({})
    assert "LAMMPS_PLUGIN_PATH" not in env and env["LD_LIBRARY_PATH"] == built["LD_LIBRARY_PATH"]
    with pytest.raises(UserError, match="plugin not found"):
        lmp_env({}, require_plugin=True)


@pytest.mark.parametrize("np_", [1, 2])
def test_stock_deck_runs_without_the_plugin(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, np_: int) -> None:
    rundir = tiny(tmp_path, model="stock")
    assert "gran/hertz/viscoelastic" not in (rundir / "in.lammps").read_text()
    monkeypatch.setenv(PLUGIN_ENV, str(tmp_path / "missing.so"))
    monkeypatch.delenv("LAMMPS_PLUGIN_PATH", raising=False)
    out = run_rundir(rundir, np=np_, progress=False)
    assert (out.state, out.exit_code) == ("done", 0), out.reason
    assert read_status(rundir)["escaped_grains"] == 0


@pytest.mark.parametrize("np_", [1, 2])
def test_plugin_deck_without_the_plugin_is_a_user_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], np_: int
) -> None:
    rundir = tiny(tmp_path)
    deck = rundir / "in.lammps"
    lines = deck.read_text().splitlines(keepends=True)
    deck.write_text("".join(ln for ln in lines if not ln.startswith("plugin load")))  # relies on the path
    monkeypatch.setenv(PLUGIN_ENV, str(tmp_path / "missing.so"))
    assert main(["run", str(rundir), "--np", str(np_), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "plugin not found" in err[0] and "make dev" in err[0]
    assert read_status(rundir)["state"] == "failed"
