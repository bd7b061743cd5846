"""A Jupyter user can trust what the API hands back (issue 27): no stale analysis, no knob lost from a sweep table,
no state left behind by one call for the next.

One tiny run (LAMMPS, in-process) is made per module; each test works on its own copy (``copytree`` keeps the
files' modification times, so a copy's analysis is as current as the original's).
"""

from __future__ import annotations

import json
import os
import shutil
import warnings
from pathlib import Path

import pytest
from helpers.manifests import manifest_view

import shakerdeck as sd

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"


@pytest.fixture(scope="module")
def analysed(tmp_path_factory) -> Path:
    """A finished tiny LAMMPS run with its analysis (phases=2)."""
    run = sd.generate(TINY, tmp_path_factory.mktemp("trust") / "tiny")
    run.run(progress=False)
    run.analyze(phases=2, progress=False)
    return run.path


@pytest.fixture
def run(analysed, tmp_path) -> sd.RunFolder:
    target = tmp_path / "tiny"
    shutil.copytree(analysed, target)
    return sd.open_run(target)


def _uy(analysis: sd.Analysis) -> float:
    return float(analysis.pattern["wall_band_uy"]["both"]["mean"])


# --- no stale analysis ------------------------------------------------------------------------------------------


def test_a_rerun_with_another_engine_makes_the_analysis_stale(run):
    lammps = run.analysis
    assert lammps.made_from["engine"] == "lammps" and lammps.made_from["run_state"] == "done"
    run.run(engine="reference", force=True, progress=False)
    for reopened in (run, sd.open_run(run.path)):
        with pytest.raises(sd.UserError, match=r"made from a done lammps run.*now holds a done reference run"):
            reopened.analysis  # noqa: B018 -- the property is the check
    fresh = run.analyze(progress=False)
    assert fresh.made_from["engine"] == "reference"
    served = run.analysis
    assert served.made_from["engine"] == "reference" and _uy(served) == _uy(fresh)
    assert _uy(served) != _uy(lammps)  # another trajectory: the old number would have been wrong


def test_a_changed_dump_or_manifest_makes_the_analysis_stale(run):
    from shakerdeck.analysis import provenance

    assert provenance.stale_reason(run.path) is None
    dump = run.path / "dumps" / "dump.avg.bin"
    st = dump.stat()
    os.utime(dump, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))
    assert "dump.avg.bin changed" in provenance.stale_reason(run.path)
    with pytest.raises(sd.UserError, match=r"dump.avg.bin changed.*run.analyze\(phases=2\)"):
        run.analysis  # noqa: B018
    os.utime(dump, ns=(st.st_atime_ns, st.st_mtime_ns))
    assert provenance.is_current(run.path)
    manifest = run.path / "manifest.json"
    manifest.write_text(manifest.read_text().replace("\n}", ', "note": "edited"\n}'))
    assert "manifest.json changed" in provenance.stale_reason(run.path)


def test_the_options_are_part_of_the_check(run):
    from shakerdeck.analysis import provenance

    assert provenance.is_current(run.path, averaging="period", phases=2)
    assert provenance.is_current(run.path, averaging="period", phases=None)  # no phases asked: phases=2 serves
    assert "phases=4" in provenance.stale_reason(run.path, phases=4)
    assert "half-period" in provenance.stale_reason(run.path, averaging="half-period")


def test_an_analysis_that_records_nothing_is_stale_and_redone(run):
    from shakerdeck.analysis import provenance

    pattern_file = run.path / "analysis" / "pattern.json"
    pattern = json.loads(pattern_file.read_text())
    del pattern["made_from"]
    pattern_file.write_text(json.dumps(pattern))
    with pytest.raises(sd.UserError, match="does not record what it was made from"):
        run.analysis  # noqa: B018
    # the sweep summary does not reuse it either: the run folder's analysis is redone
    from shakerdeck.campaigns.summary import analyze_sweep

    analyze_sweep([run.path], run.path.parent / "summary", progress=False)
    assert provenance.is_current(run.path)


def test_reanalysis_removes_the_phase_files_it_no_longer_writes(run):
    adir = run.path / "analysis"
    assert (adir / "phases.json").is_file() and run.analysis.phases is not None
    again = run.analyze(progress=False)
    assert again.phases is None
    assert not any((adir / n).exists() for n in ("phases.nc", "phases.json", "phases.png"))
    reopened = sd.open_run(run.path).analysis
    assert reopened.phases is None and reopened.phase_summary is None
    assert "phases_json" not in reopened.files and "phases" not in reopened.figures


def test_one_check_for_the_whole_package():
    """The study, the reproduction and the sweep summary ask the one check (no copies of their own left)."""
    from shakerdeck.analysis import pipeline, provenance
    from shakerdeck.reproduction import analyses as repro
    from shakerdeck.studies import results

    assert repro.is_current is provenance.is_current
    assert results.is_current is provenance.is_current
    assert pipeline.is_current is provenance.is_current
    assert not hasattr(results, "up_to_date") and not hasattr(pipeline, "_fresh")


def test_the_study_redoes_a_stale_point(run):
    """study.results reads a point's analysis only when it is current (here: after the run was redone)."""
    from shakerdeck.studies.plan import StudyPoint
    from shakerdeck.studies.results import analyse_points

    run.run(engine="reference", force=True, progress=False)
    point = StudyPoint(0, run.path.name, None, None, None, {}, {}, "reference")
    [res] = analyse_points([point], run.path.parent, {run.path.name: ("done", None)}, progress=False)
    assert res.pattern["made_from"]["engine"] == "reference"


# --- every swept knob is a column -------------------------------------------------------------------------------


def test_a_sweep_over_amplitude_has_an_amplitude_column(tmp_path):
    sw = sd.sweep(TINY, {"amplitude": [2, 4]}, tmp_path / "amp", progress=False)
    sw.submit(progress=False)
    table = sw.analyze(progress=False).table
    assert "amplitude" in table.columns
    assert sorted(table["amplitude"]) == [2, 4]
    assert list(table.columns[:3]) == ["rundir", "gamma_n", "amplitude"]
    for _, row in table.iterrows():  # each row's amplitude is its run's own
        manifest = manifest_view(sw.path / "analysis" / row["rundir"])
        assert manifest["spec"]["drive"]["amplitude"] == row["amplitude"]


def test_a_gamma_n_sweep_table_keeps_its_columns(tmp_path):
    """A sweep over γ_n alone gets no further column: committed γ_n tables regenerate identically."""
    from shakerdeck.campaigns.campaign import create_sweep
    from shakerdeck.campaigns.plan import parse_params
    from shakerdeck.campaigns.summary import COLUMNS, sweep_table, swept_knobs
    from shakerdeck.specification.schema import load_spec

    made = create_sweep(
        load_spec(TINY), parse_params(["gamma_n=1e4,1e3"]), tmp_path / "g", spec_path=TINY, progress=False
    )
    dirs = [made.rundir(p) for p in made.points]
    knobs = swept_knobs(dirs)
    assert knobs == {str(d): {} for d in dirs}
    records = [
        {"rundir": str(d), "gamma_n": g, "state": "done", "knobs": knobs[str(d)]}
        for d, g in zip(dirs, (1e4, 1e3), strict=True)
    ]
    assert list(sweep_table(records).columns) == COLUMNS


def test_run_folders_of_no_sweep_get_the_fields_that_differ(tmp_path):
    from shakerdeck.campaigns.summary import swept_knobs

    a = sd.generate(TINY, tmp_path / "a")
    b = sd.generate(sd.load_spec(TINY).with_overrides(mu=0.3, gamma_n=500.0), tmp_path / "b", seed=3)
    knobs = swept_knobs([a.path, b.path])
    assert knobs[str(a.path)] == {"mu": 0.5, "seed": 7}
    assert knobs[str(b.path)] == {"mu": 0.3, "seed": 3}


# --- nothing left behind ----------------------------------------------------------------------------------------

LEAK_SCRIPT = """
import json, os, sys, warnings
import shakerdeck as sd
work = sd.generate(sys.argv[1], sys.argv[2] + "/tiny")
deck = sys.argv[2] + "/no-plugin-load.lammps"
with open(work.path / "in.lammps") as f:
    text = "".join(ln for ln in f if not ln.startswith("plugin load"))
with open(deck, "w") as f:
    f.write(text)
before = [f.rule for f in sd.lint(deck)]
env, cwd, filters = dict(os.environ), os.getcwd(), list(warnings.filters)
work.run(progress=False)
work.analyze(progress=False)
after = [f.rule for f in sd.lint(deck)]
changed = sorted(k for k in {*env, *os.environ} if env.get(k) != os.environ.get(k))
print(json.dumps({"before": before, "after": after, "env": changed, "cwd": os.getcwd() == cwd,
                  "filters": list(warnings.filters) == filters}))
"""


def test_lint_finds_the_same_before_and_after_an_in_process_run(tmp_path):
    """In a fresh interpreter (the first ``import lammps`` is the one that touched the environment)."""
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "LAMMPS_PLUGIN_PATH"}
    out = subprocess.run(
        [sys.executable, "-c", LEAK_SCRIPT, str(TINY), str(tmp_path)],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=300,
        check=True,
    )
    seen = json.loads(out.stdout.strip().splitlines()[-1])
    assert "plugin" in seen["before"]
    assert seen["after"] == seen["before"]
    assert seen["env"] == [] and seen["cwd"] and seen["filters"]


def test_the_lammps_module_is_imported_without_touching_the_environment():
    import subprocess
    import sys

    code = (
        "import os, json; before = dict(os.environ); "
        "from shakerdeck.plugins.lammps_runtime import lammps_module; lammps_module(); "
        "print(json.dumps(sorted(k for k in {*before, *os.environ} if before.get(k) != os.environ.get(k))))"
    )
    env = {k: v for k, v in os.environ.items() if k != "LAMMPS_PLUGIN_PATH"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert json.loads(out.stdout) == []


def test_a_call_restores_environment_cwd_and_warnings_filters(tmp_path):
    from shakerdeck.api._state import api_call

    @api_call
    def messy() -> str:
        os.environ["SHAKERDECK_TEST_LEAK"] = "1"
        os.chdir(tmp_path)
        warnings.simplefilter("ignore")
        return "done"

    env, cwd, filters = dict(os.environ), os.getcwd(), list(warnings.filters)
    assert messy() == "done"
    assert dict(os.environ) == env and os.getcwd() == cwd and list(warnings.filters) == filters
