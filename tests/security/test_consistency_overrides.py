"""Overrides that conflict (issue 24): ``B`` with ``gamma_n``, or one field under two spellings, are refused with
the spec file's one-line error by the API, ``sweep -p``, ``study``, ``map`` and ``crosscheck``; and the spec/API
input checks (numpy scalars, a spec that is no path, ``np`` that is no integer, the field memory blames)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from helpers.batch_helpers import map_plan

import shakerdeck as sd
from shakerdeck.cli import main
from shakerdeck.specification.derived import derived
from shakerdeck.specification.limits import check_limits
from shakerdeck.specification.schema import EXCLUSIVE, load_spec, spec_from_dict, with_overrides

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"
NOT_BOTH = "give gamma_n or B, not both"


def _one_error(capsys: pytest.CaptureFixture[str], code: int, argv: list[str]) -> str:
    assert main(argv) == code
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("shakerdeck: error: "), err
    return err[0]


@pytest.mark.parametrize(
    "overrides",
    [
        {"B": 1e-4, "gamma_n": 1e3},
        {"material.B": 1e-4, "gamma_n": 1e3},
        {"gamma_n": 1e3, "material.B": 2e-5},
    ],
)
def test_api_refuses_b_with_gamma_n(overrides: dict) -> None:
    spec = sd.load_spec(TINY)
    with pytest.raises(sd.UserError) as exc:
        spec.with_overrides(overrides)
    msg = str(exc.value)
    assert NOT_BOTH in msg and "\n" not in msg
    assert "B = " in msg and "gamma_n = " in msg  # both values, so the user sees which one they meant
    with pytest.raises(sd.UserError, match=NOT_BOTH):  # the keyword form too
        spec.with_overrides(**{k.rpartition(".")[2]: v for k, v in overrides.items()})


def test_the_spec_file_and_the_overrides_refuse_the_same_pairs(tmp_path: Path) -> None:
    """One table (``EXCLUSIVE``) behind both refusals, with the same words."""
    assert ("material.B", "material.gamma_n") in [(a, b) for a, b, _ in EXCLUSIVE]
    with pytest.raises(sd.UserError, match=NOT_BOTH) as from_file:
        spec_from_dict({"material": {"B": 1e-4, "gamma_n": 1e3}}, source="s.toml")
    with pytest.raises(sd.UserError, match=NOT_BOTH) as from_overrides:
        with_overrides(load_spec(TINY), {"B": 1e-4, "gamma_n": 1e3})
    assert (
        str(from_file.value).split(NOT_BOTH)[1].split(";")[-1]
        == str(from_overrides.value).split(NOT_BOTH)[1].split(";")[-1]
    )


def test_one_field_under_two_spellings_is_refused() -> None:
    with pytest.raises(sd.UserError, match=r"same spec field material\.gamma_n"):
        with_overrides(load_spec(TINY), {"gamma_n": 1e3, "material.gamma_n": 3e3})


def test_b_alone_and_gamma_n_alone_still_work() -> None:
    spec = sd.load_spec(TINY)
    assert spec.with_overrides(B=1e-5).material.gamma_n == pytest.approx(1e-5 * spec.material.y_reduced)
    assert spec.with_overrides(gamma_n=3e3).material.gamma_n == 3e3


def test_sweep_p_b_with_gamma_n_is_refused_before_anything_is_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "swB"
    line = _one_error(
        capsys, 2, ["sweep", str(TINY), "-p", "B=1e-4", "-p", "gamma_n=1e3,3e3", "-o", str(out), "--no-progress"]
    )
    assert NOT_BOTH in line
    assert not out.exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["study", str(TINY), "--vary", "gamma_n=1e3,3e3", "--at", "B=1e-4"],
        ["study", str(TINY), "--vary", "B=1e-5,2e-5", "--at", "gamma_n=1e3"],
        ["map", str(TINY), "--x", "amplitude=2,4", "--y", "gamma_n=1e3,3e3", "--at", "B=1e-4"],
        ["map", str(TINY), "--x", "B=1e-5,2e-5", "--y", "gamma_n=1e3,3e3"],
        ["crosscheck", str(TINY), "--seeds", "3", "--at", "B=1e-4", "--at", "gamma_n=1e3"],
    ],
)
def test_study_map_crosscheck_refuse_b_with_gamma_n(
    argv: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    line = _one_error(capsys, 2, [*argv, "-o", str(out)])
    assert NOT_BOTH in line
    assert not out.exists()


def test_map_at_a_drive_field_its_derived_axis_sets_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``--x gamma=...`` (frequency held) sets the amplitude at each point: ``--at amplitude=3`` was dropped."""
    out = tmp_path / "out"
    line = _one_error(
        capsys,
        2,
        ["map", str(TINY), "--x", "gamma=4,8", "--y", "gamma_n=1e3,3e3", "--at", "amplitude=3", "-o", str(out)],
    )
    assert "--at drive.amplitude=3" in line and "the axes set drive.amplitude" in line and "--hold amplitude" in line
    assert not out.exists()
    held = map_plan(TINY, "gamma=4,8", "gamma_n=1e3,3e3", at=["amplitude=3"], hold="amplitude")
    assert {p.params["drive.amplitude"] for p in held.grid()} == {3.0}  # held: the --at value is used


# ------------------------------------------------------------------------------------------------------------
# spec and API input checks


def test_numpy_scalars_are_accepted_as_overrides() -> None:
    spec = sd.load_spec(TINY).with_overrides(n_grains=np.int64(40), mu=np.float64(0.3), rotation=np.bool_(False))
    assert spec.system.n_grains == 40 and type(spec.system.n_grains) is int
    assert spec.material.mu == 0.3 and spec.material.rotation is False


@pytest.mark.parametrize("bad", [5, None, 1.5])
def test_load_spec_of_no_path_is_a_user_error(bad: object) -> None:
    with pytest.raises(sd.UserError, match="must be given as a path"):
        sd.load_spec(bad)  # type: ignore[arg-type]
    with pytest.raises(sd.UserError, match="must be given as a path"):
        load_spec(bad)  # type: ignore[arg-type]


def test_a_device_or_fifo_as_spec_is_not_called_missing(tmp_path: Path) -> None:
    fifo = tmp_path / "spec.fifo"
    os.mkfifo(fifo)
    for path in (Path("/dev/null"), fifo):
        with pytest.raises(sd.UserError, match=r"is (a device|a named pipe).*, not a spec file") as exc:
            sd.load_spec(path)
        assert "not found" not in str(exc.value)


def test_run_np_of_no_integer_is_a_user_error(tmp_path: Path) -> None:
    folder = sd.generate(TINY, tmp_path / "r")
    for bad in ("2", 2.0, True):
        with pytest.raises(sd.UserError, match=r"^np= must be a whole number"):
            folder.run(np=bad, progress=False)  # type: ignore[arg-type]
    assert not (tmp_path / "r" / "status.json").exists()


@pytest.mark.parametrize(
    ("section", "field", "value", "named"),
    [
        ("system", "width", 1e308, "width = 1e+308 cm"),
        ("system", "radius_min", 1e-9, "radius_min = 1e-09 cm"),
    ],
)
def test_memory_of_the_walls_names_their_fields_not_n_grains(
    section: str, field: str, value: float, named: str
) -> None:
    spec = spec_from_dict({"system": {"n_grains": 50}, section: {field: value}}, source="s.toml")
    with pytest.raises(sd.UserError) as exc:
        check_limits(spec, derived(spec), memory=2.0**34)
    msg = str(exc.value)
    assert named in msg and "wall particles" in msg and "n_grains" not in msg, msg
