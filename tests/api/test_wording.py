"""Messages speak Python to a Python caller (issue 27): ``force=True`` where the CLI says ``--force``."""

from __future__ import annotations

import inspect
from pathlib import Path

import pytest

import shakerdeck as sd
from shakerdeck import cli
from shakerdeck.api._wording import CLI_ONLY, pythonic

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"


@pytest.fixture
def generated(tmp_path) -> sd.RunFolder:
    return sd.generate(TINY, tmp_path / "tiny")


def test_generate_over_an_existing_folder_names_force_true(generated):
    with pytest.raises(sd.UserError) as err:
        sd.generate(TINY, generated.path)
    msg = str(err.value)
    assert "force=True" in msg and "--force" not in msg and " -o" not in msg, msg


def test_the_cli_still_names_the_flag(generated, capsys):
    assert cli.main(["generate", str(TINY), "-o", str(generated.path)]) == 2
    err = capsys.readouterr().err
    assert "--force" in err and "force=True" not in err, err


def test_resume_and_force_together(generated, capsys):
    with pytest.raises(sd.UserError, match=r"^resume=True and force=True exclude each other: resume=True "):
        generated.run(resume=True, force=True, progress=False)
    assert cli.main(["run", str(generated.path), "--resume", "--force"]) == 2
    assert "--resume and --force exclude each other" in capsys.readouterr().err


def test_a_flag_with_its_value(generated):
    with pytest.raises(sd.UserError) as err:
        generated.run(np=0, progress=False)
    assert str(err.value).startswith("np= must be at least 1"), err.value
    with pytest.raises(sd.UserError) as err:
        sd.analyze([generated.path, generated.path.parent], phases=4, outdir=generated.path.parent / "out")
    assert str(err.value).startswith("phases= works on one run folder"), err.value


def test_a_command_line_becomes_the_call(tmp_path):
    with pytest.raises(sd.UserError) as err:
        sd.open_run(tmp_path / "none")
    assert "`sd.generate(SPEC, DIR)`" in str(err.value), err.value


@pytest.mark.parametrize(
    ("cli_text", "python_text"),
    [
        ("use --force to run it again", "use force=True to run it again"),
        ("--phases 7 needs snapshots_per_cycle >= 7", "phases=7 needs snapshots_per_cycle >= 7"),
        (
            "continue it with --resume or start over with --force",
            "continue it with resume=True or start over with force=True",
        ),
        ("with `shakerdeck run /r/x --resume`", "with `sd.open_run('/r/x').run(resume=True)`"),
        (
            "then shakerdeck run /r --resume (or --force to start over)",
            "then sd.open_run('/r').run(resume=True) (or force=True to start over)",
        ),
        (
            "regenerate with `shakerdeck generate SPEC -o /r --engine liggghts`",
            "regenerate with `sd.generate(SPEC, '/r', engine='liggghts')`",
        ),
        ("--at frequency=5: takes one value", "at={'frequency': 5}: takes one value"),
        ("--param amplitude=2,,4: empty value", "params={'amplitude': '2,,4'}: empty value"),
        ("pass --frequency --amplitude (or a run folder)", "pass frequency= amplitude= (or a run folder)"),
        ("--seeds 1,2,3: repeated", "seeds=[1, 2, 3]: repeated"),
        ("--time '5x': write minutes", "time_limit='5x': write minutes"),
        ("use --quick or --full", "use mode='quick' or mode='full'"),
        ("use --engine lammps --model exact", "use engine='lammps' model='exact'"),
        ("--no-progress", "progress=False"),
        ("--select: unknown rule 'x'", "select: unknown rule 'x'"),
        ("see `shakerdeck lint --list-rules`", "see `shakerdeck lint --list-rules`"),  # no API spelling: the shell's
        ("pass --max-points 40 to go past it", "pass max_points=40 to go past it"),
    ],
)
def test_pythonic(cli_text, python_text):
    assert pythonic(cli_text) == python_text


def test_output_is_the_functions_own_argument():
    assert pythonic("choose another -o or pass --force", "rundir") == "choose another rundir or pass force=True"
    assert pythonic("-o /a/b.gif: cannot write", "output") == "output='/a/b.gif': cannot write"
    assert pythonic("choose a new -o folder", "folder") == "choose a new folder"


def _api_parameters() -> set[str]:
    names: set[str] = set()
    for name in sd.__all__:
        obj = getattr(sd, name)
        members = [obj, *(v for v in vars(obj).values() if callable(v))] if isinstance(obj, type) else [obj]
        for member in members:
            try:
                names |= set(inspect.signature(member).parameters)
            except (TypeError, ValueError):
                continue
    return names


def test_every_cli_flag_is_spelled_as_an_api_argument():
    """The translation table is kept in step with the CLI: each flag of every sub-command turns into a parameter that
    some public API function takes (or is one the API has no use for, listed in CLI_ONLY)."""
    parser = cli.build_parser()
    subparsers = next(a for a in parser._actions if a.choices and isinstance(a.choices, dict))
    params = _api_parameters()
    wrong = []
    for sub in subparsers.choices.values():
        for action in sub._actions:
            for flag in action.option_strings:
                if not flag.startswith("--") or flag.removeprefix("--") in CLI_ONLY:
                    continue
                spelled = pythonic(flag)
                if spelled.startswith("--") or spelled.split("=")[0] not in params:
                    wrong.append(f"{flag} -> {spelled}")
    assert not wrong, wrong


def test_max_points_is_an_argument_too(tmp_path):
    """The point limit's message names ``max_points=``, which every campaign function of the API takes."""
    with pytest.raises(sd.UserError) as err:
        sd.sweep(TINY, {"seed": "1..5"}, tmp_path / "s", max_points=3)
    assert str(err.value).endswith("or pass max_points=5 to go past it"), err.value
    assert not (tmp_path / "s").exists()
    with pytest.raises(sd.UserError, match=r"^the study would have \d+ points, more than the limit of 1"):
        sd.study(TINY, {"mu": [0, 1]}, tmp_path / "st", max_points=1)
    with pytest.raises(sd.UserError, match=r"^max_points= must be a whole number of at least 1, or None"):
        sd.sweep(TINY, {"seed": "1..2"}, tmp_path / "s", max_points=0)
    assert len(sd.sweep(TINY, {"seed": "1..3"}, tmp_path / "s", max_points=None, progress=False).points) == 3


def test_a_warning_speaks_python_too(generated, capsys):
    (generated.path / "notes.txt").write_text("mine")
    with pytest.warns(UserWarning, match=r"force=True kept notes\.txt") as caught:
        sd.generate(TINY, generated.path, force=True)
    assert not any("--force" in str(w.message) for w in caught)
    assert Path(caught[0].filename).name != "_state.py"  # still shown where it was issued
    assert cli.main(["generate", str(TINY), "-o", str(generated.path), "--force"]) == 0
    err = capsys.readouterr().err
    assert "--force kept notes.txt" in err and "force=True" not in err, err
