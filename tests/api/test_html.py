"""Notebook display (issue 27): ``_repr_html_`` of the API's objects is a short table of what matters, with every
user string (paths, spec and point names, reasons) escaped."""

from __future__ import annotations

import html.parser
from pathlib import Path

import pytest

import shakerdeck as sd
from shakerdeck.animation.encode import Written
from shakerdeck.api._html import dataclass_html
from shakerdeck.comparison.runner import CrosscheckOutcome
from shakerdeck.regime.runner import MapOutcome
from shakerdeck.reproduction.orchestrate import Outcome as ReproductionOutcome
from shakerdeck.run.outcome import RunOutcome
from shakerdeck.studies.runner import StudyOutcome

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"
HOSTILE = "<img src=x onerror=alert(1)>&\"'"


class _Rows(html.parser.HTMLParser):
    """The (th, td) rows of a table as text (entities decoded), and every tag seen."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: dict[str, str] = {}
        self.tags: list[str] = []
        self._tag: str | None = None
        self._th: str | None = None

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self._tag = tag

    def handle_endtag(self, tag):
        self._tag = None

    def handle_data(self, data):
        if self._tag == "th":
            self._th = data
            self.rows[data] = ""
        elif self._tag == "td" and self._th is not None:
            self.rows[self._th] += data


def _rows(text: str) -> dict[str, str]:
    parser = _Rows()
    parser.feed(text)
    assert set(parser.tags) <= {"table", "caption", "b", "tr", "th", "td"}, parser.tags  # no injected markup
    return parser.rows


@pytest.fixture(scope="module")
def analysed(tmp_path_factory) -> sd.RunFolder:
    run = sd.generate(TINY, tmp_path_factory.mktemp("html") / "tiny")
    run.run(progress=False)
    run.analyze(progress=False)
    return run


def test_a_run_folder(analysed):
    rows = _rows(analysed._repr_html_())
    assert rows["path"] == str(analysed.path)
    assert rows["state"] == "done" and rows["engine"] == "lammps"
    assert rows["grains"] == "50" and rows["γ_n (dyn·s/cm²)"] == "1e+04"
    uy = analysed.analysis.pattern["wall_band_uy"]["both"]["mean"]
    assert rows["analysis"] == f"pattern {analysed.analysis.pattern['pattern']}, wall-band u_y {uy:+.3g} cm/s"


def test_a_run_folder_before_its_run(tmp_path):
    rows = _rows(sd.generate(TINY, tmp_path / "r")._repr_html_())
    assert rows["state"] == "generated" and rows["analysis"].startswith("none")


def test_an_analysis(analysed):
    a = analysed.analysis
    rows = _rows(a._repr_html_())
    band = a.pattern["wall_band_uy"]["both"]
    assert rows["wall-band u_y (cm/s)"] == f"{band['mean']:+.3g} ± {band['sem']:.2g}"
    assert rows["pattern"] == a.pattern["pattern"]
    assert rows["figures"] == ", ".join(a.figures)
    assert rows["surface height (cm)"] == f"{a.pattern['surface_height']:.4g}"


def test_a_hostile_folder_name_is_escaped(tmp_path):
    folder = tmp_path / HOSTILE.replace("/", "")
    run = sd.generate(TINY, folder)
    text = run._repr_html_()
    assert "<img" not in text and "&lt;img src=x onerror=alert(1)&gt;&amp;&quot;&#x27;" in text
    assert _rows(text)["path"] == str(run.path)


def test_a_sweep_and_its_analysis(tmp_path):
    sweep = sd.sweep(TINY, {"amplitude": [2, 4]}, tmp_path / "s", progress=False)
    rows = _rows(sweep._repr_html_())
    assert rows["points"] == "2" and rows["param amplitude"] == "2, 4"
    assert rows["states"] == sweep.summary
    sweep.submit(progress=False)
    analysis = sweep.analyze(progress=False)
    rows = _rows(analysis._repr_html_())
    assert rows["runs"] == "2" and "amplitude" in rows["columns"]
    assert rows["files"] == "csv: sweep.csv, transitions: transitions.json, fig3: fig3.png"


def test_the_outcomes_are_tables():
    for cls in (
        RunOutcome,
        StudyOutcome,
        CrosscheckOutcome,
        MapOutcome,
        ReproductionOutcome,
        Written,
        sd.Submission,
        sd.PointStatus,
        sd.RunStatus,
    ):
        assert cls._repr_html_ is dataclass_html or cls._repr_html_.__qualname__.startswith(cls.__name__), cls
    out = RunOutcome(
        state="failed",
        reason=HOSTILE,
        exit_code=1,
        rundir=Path("/runs") / HOSTILE.replace("/", ""),
        steps_done=1234,
        wall_seconds=0.123456,
    )
    text = out._repr_html_()
    assert "<img" not in text
    rows = _rows(text)
    assert rows == {
        "state": "failed",
        "reason": HOSTILE,
        "exit_code": "1",
        "rundir": str(out.rundir),
        "steps_done": "1234",
        "wall_seconds": "0.1235",
    }  # None fields left out
