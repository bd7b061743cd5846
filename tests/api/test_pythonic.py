"""The API speaks Python (issue 27): paths are paths, reprs are one short line, annotations resolve, progress bars
have one off switch, the wall bands are a DataFrame."""

from __future__ import annotations

import os
import typing
from pathlib import Path

import pytest
from helpers.public_api import public_members

import shakerdeck as sd

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"


def _annotated() -> list[tuple[str, object]]:
    """Every public name, and every public method and property of the public classes."""
    return public_members(with_init=True)


@pytest.mark.parametrize(("name", "obj"), _annotated(), ids=[n for n, _ in _annotated()])
def test_get_type_hints_works_on_every_public_name(name, obj):
    typing.get_type_hints(obj)


def test_the_hints_are_the_real_types():
    import pandas as pd
    import xarray as xr

    assert typing.get_type_hints(sd.Analysis.fields.func)["return"] is xr.Dataset
    assert typing.get_type_hints(sd.SweepAnalysis.table.func)["return"] is pd.DataFrame
    assert typing.get_type_hints(sd.RunFolder.lint)["return"] == list[sd.Finding]


@pytest.fixture(scope="module")
def analysed(tmp_path_factory) -> sd.RunFolder:
    run = sd.generate(TINY, tmp_path_factory.mktemp("py") / "tiny")
    run.run(progress=False)
    run.analyze(progress=False)
    return run


def test_a_run_folder_is_its_path(analysed):
    assert str(analysed) == os.fspath(analysed) == str(analysed.path)
    assert isinstance(analysed, os.PathLike)
    assert Path(analysed) == analysed.path
    assert f"shakerdeck analyze {analysed}" == f"shakerdeck analyze {analysed.path}"


def test_reprs_are_one_short_line(analysed, tmp_path):
    sweep = sd.sweep(TINY, {"gamma_n": [1e4, 1e3]}, tmp_path / "s", progress=False)
    for obj in (analysed, analysed.analysis, sweep):
        text = repr(obj)
        assert "\n" not in text and len(text) < 120 + len(str(analysed.path)), text
    assert str(sweep) == os.fspath(sweep) == str(sweep.path)
    assert repr(analysed).endswith("state='done')")
    assert "pattern=" in repr(analysed.analysis) and "wall_band_uy=" in repr(analysed.analysis)


def test_the_wall_bands_are_a_dataframe(analysed):
    bands = analysed.analysis.wall_bands
    pattern = analysed.analysis.pattern["wall_band_uy"]
    assert list(bands.index) == list(pattern)
    for side in pattern:
        assert bands.loc[side, "mean"] == pattern[side]["mean"]
        assert bands.loc[side, "sem"] == pattern[side]["sem"]


def test_set_progress_false_switches_every_bar_off(analysed, capfd):
    analysed.analyze()
    assert "frame" in capfd.readouterr().err  # a bar, so its absence below means something
    sd.set_progress(False)
    try:
        analysed.analyze()
        analysed.run(force=True)
        assert capfd.readouterr().err == ""
    finally:
        sd.set_progress(True)
