"""``shakerdeck reproduce --quick`` on the tiny spec, end to end: interrupted, resumed, reported, re-reported.

One reproduction (module fixture) is interrupted with SIGINT while its first sweep runs, then completed by the same
command; the tests then read its folder: finished points untouched by the rerun, identical points linked and run
once, the report's numbers following the sweeps' own files, the HTML's images decoding, modes never mixing.
"""

from __future__ import annotations

import base64
import io
import json
import os
import re
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from shakerdeck.campaigns.batch.records import load_jobs
from shakerdeck.campaigns.plan import load_sweep
from shakerdeck.cli import main
from shakerdeck.reproduction.report import write_report

pytestmark = pytest.mark.integration  # every test here reads the real reproduction of the `repro` fixture

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"
SHAKERDECK = Path(sys.executable).parent / "shakerdeck"


def _states(root: Path) -> dict[str, str]:
    out = {}
    for sweep in ("fig2", "fig3", "seeds"):
        for d in sorted((root / sweep).glob("p*")):
            status = d / "status.json"
            out[f"{sweep}/{d.name}"] = json.loads(status.read_text())["state"] if status.is_file() else "generated"
    return out


def _dump_mtimes(root: Path) -> dict[str, int]:
    return {str(p.relative_to(root)): p.stat().st_mtime_ns for p in root.glob("*/p*/dumps/*") if p.is_file()}


@pytest.fixture(scope="module")
def repro(tmp_path_factory: pytest.TempPathFactory) -> dict:
    root = tmp_path_factory.mktemp("repro") / "quick"
    cmd = [str(SHAKERDECK), "reproduce", "--quick", "--spec", str(TINY), "-o", str(root), "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if (root / "fig2").is_dir() and "done" in _states(root).values():
            break
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()[0].decode()
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the batch layer cancels the running points, resumably
    out = proc.communicate(timeout=120)[0].decode()
    interrupted = _states(root)
    before = _dump_mtimes(root)
    assert main(["reproduce", "--quick", "--spec", str(TINY), "-o", str(root), "--no-progress"]) == 0
    return {"root": root, "rc": proc.returncode, "out": out, "interrupted": interrupted, "before": before}


def test_interrupted_reproduction_resumes_without_redoing_finished_points(repro: dict) -> None:
    root, interrupted = repro["root"], repro["interrupted"]
    assert repro["rc"] == 130, repro["out"]
    assert "done" in interrupted.values() and set(interrupted.values()) != {"done"}
    after = _states(root)
    assert set(after.values()) == {"done"}
    done_before = {k for k, v in interrupted.items() if v == "done"}
    now = _dump_mtimes(root)
    for path, mtime in repro["before"].items():
        if path.split("/dumps/")[0] in done_before:
            assert now[path] == mtime, f"{path} was rewritten by the rerun"
    record = json.loads((root / "reproduction.json").read_text())
    assert [s["outcome"] for s in record["sessions"]] == ["interrupted", "report"]


def test_identical_points_are_linked_and_run_once(repro: dict) -> None:
    root = repro["root"]
    # fig3 repeats the four Fig. 2 values; the seed sweep repeats 1e4 and 50 at the spec's seed
    linked = sorted(str(p.relative_to(root)) for p in root.glob("*/p*") if p.is_symlink())
    assert linked == ["fig3/p0000", "fig3/p0001", "fig3/p0002", "fig3/p0003", "seeds/p0000", "seeds/p0006"]
    assert (root / "fig3" / "p0000").resolve() == (root / "fig2" / "p0000").resolve()
    assert (root / "seeds" / "p0006").resolve() == (root / "fig3" / "p0004").resolve()
    # the fig3 sweep submitted only its own point (50); the linked ones ran in fig2
    assert {i for sub in load_jobs(load_sweep(root / "fig3")) for i in sub["tasks"]} == {4}


def test_report_files_and_html_images_decode(repro: dict) -> None:
    from PIL import Image

    root = repro["root"]
    html = (root / "report.html").read_text()
    md = (root / "report.md").read_text()
    uris = re.findall(r'src="data:image/png;base64,([^"]+)"', html)
    linked = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(uris) == len(linked) == 4  # Fig. 2, averaging, Fig. 3, sections
    for data in uris:
        img = Image.open(io.BytesIO(base64.b64decode(data)))
        img.load()
        assert img.size[0] > 100 and img.size[1] > 100
    for rel in linked:
        assert (root / rel).is_file()
    assert '<img src="figures/' not in html and "http" not in "".join(re.findall(r'src="([^"]{0,20})', html))
    verdicts = json.loads((root / "verdicts.json").read_text())
    assert {c["verdict"] for c in verdicts["claims"]} <= {"agrees", "disagrees", "inconclusive"}
    assert len(verdicts["claims"]) >= 9


def _claim_row(md: str, name: str) -> str:
    return next(line for line in md.splitlines() if line.startswith(f"| {name} |"))


def test_report_numbers_follow_pattern_json_and_transitions_json(repro: dict) -> None:
    root = repro["root"]
    pattern_file = root / "fig2" / "p0000" / "analysis" / "pattern.json"
    trans_file = root / "fig3" / "analysis" / "transitions.json"
    saved = pattern_file.read_text(), trans_file.read_text()
    try:
        pat = json.loads(saved[0])
        pat.update(
            n_bulk_rolls=2,
            n_surface_rolls=0,
            pattern="bulk",
            wall_flow={"left": "down", "right": "down"},
            surface_height=61.5,
        )
        pattern_file.write_text(json.dumps(pat))
        trans = json.loads(saved[1])
        trans["surface_rolls_appear"] = {"status": "found", "gamma_n": 1581.14, "between": [2500.0, 1000.0]}
        trans_file.write_text(json.dumps(trans))
        md = write_report(root)["md"].read_text()
        row = _claim_row(md, "high_damping")
        assert "seed 7: bulk (2 bulk, 0 surface rolls), wall flow down/down" in row
        assert "| 10000 | 7 | bulk | 2 | 0 | down/down |" in md
        assert "61.5" in _claim_row(md, "free_surface")
        assert "fig3 pattern.json: at γ_n ≈ 1581 (between 2500 and 1000)" in _claim_row(md, "surface_rolls")
    finally:
        pattern_file.write_text(saved[0])
        trans_file.write_text(saved[1])
    md = write_report(root)["md"].read_text()
    assert "61.5" not in _claim_row(md, "free_surface")
    assert "1581" not in _claim_row(md, "surface_rolls")


def test_restitution_table_is_read_from_restitution_json(repro: dict) -> None:
    root = repro["root"]
    f = root / "restitution.json"
    saved = f.read_text()
    try:
        data = json.loads(saved)
        for r in data["rows"]:
            if r["gamma_n"] == 1e4 and r["contact"] == "grain-wall":
                r["eta"]["lammps"] = r["eta"]["reference"] = 0.1
        f.write_text(json.dumps(data))
        md = write_report(root)["md"].read_text()
        row = _claim_row(md, "eta_1e4")
        assert "10.0% … 10.0%" in row and "| disagrees |" in row
    finally:
        f.write_text(saved)
    assert "| agrees |" in _claim_row(write_report(root)["md"].read_text(), "eta_1e4")


def test_quick_and_full_never_mix(repro: dict, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root = repro["root"]
    assert main(["reproduce", "--full", "--spec", str(TINY), "-o", str(root), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "holds a --quick reproduction" in err and "--quick" in err
    full = tmp_path / "full"
    full.mkdir()
    (full / "reproduction.json").write_text(json.dumps({"mode": "full", "spec_hash": "x", "seeds": 3}))
    assert main(["reproduce", "--quick", "-o", str(full), "--no-progress"]) == 2
    assert "holds a --full reproduction" in capsys.readouterr().err
    assert not (full / "fig2").exists()
    assert main(["reproduce", "--full", "-o", str(root), "--report-only"]) == 2
    assert "holds a --quick reproduction" in capsys.readouterr().err
    # another --seeds or another spec on the same folder is refused too, before anything runs
    assert main(["reproduce", "--quick", "--spec", str(TINY), "--seeds", "3", "-o", str(root)]) == 2
    assert "--seeds 2" in capsys.readouterr().err
    assert main(["reproduce", "--quick", "--spec", str(REPO / "examples" / "paper.toml"), "-o", str(root)]) == 2
    assert "is a reproduction of another spec" in capsys.readouterr().err


def test_make_demo_runs_reproduce_quick_on_the_tiny_spec(repro: dict) -> None:
    """``make demo``'s command is the fixture's; on the finished folder it only rewrites the report."""
    root = repro["root"]
    dry = subprocess.run(
        [
            "make",
            "--no-print-directory",
            "-n",
            "demo",
            f"BIN={SHAKERDECK.parent}",
            f"DEMO_ARGS=--spec {TINY} -o {root} --no-progress",
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=True,
    )
    command = dry.stdout.strip().splitlines()[-1]
    assert command.startswith(f"{SHAKERDECK} reproduce --quick ")
    before = _dump_mtimes(root)
    (root / "report.html").unlink()
    r = subprocess.run(shlex.split(command), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert (root / "report.html").is_file() and str(root / "report.md") in r.stdout
    assert _dump_mtimes(root) == before  # nothing reran


def test_a_folder_made_before_new_spec_fields_continues(repro: dict) -> None:
    """A reproduction written by a shakerdeck without some spec field: the field's default keeps the old
    behaviour, so the same command continues the folder (nothing is rerun) instead of refusing it."""
    root = repro["root"]
    record = json.loads((root / "reproduction.json").read_text())
    record["spec_hash"] = "sha256:" + "0" * 64
    (root / "reproduction.json").write_text(json.dumps(record))
    spec_toml = root / "spec.toml"
    spec_toml.write_text(re.sub(r"(?m)^upper = .*\n", "", spec_toml.read_text()))
    for sweep in ("fig2", "fig3", "seeds"):
        data = json.loads((root / sweep / "sweep.json").read_text())
        data["spec_hash"] = "sha256:" + "1" * 64
        (root / sweep / "sweep.json").write_text(json.dumps(data))
        for p in data["points"]:
            man_path = root / sweep / p["rundir"] / "manifest.json"
            man = json.loads(man_path.read_text())
            man["spec"]["walls"].pop("upper", None)
            man_path.write_text(json.dumps(man))
    before = _dump_mtimes(root)
    assert main(["reproduce", "--quick", "--spec", str(TINY), "-o", str(root), "--no-progress"]) == 0
    assert _dump_mtimes(root) == before
    assert json.loads((root / "reproduction.json").read_text())["spec_hash"] != "sha256:" + "0" * 64


def test_report_html_in_a_real_browser(repro: dict, tmp_path: Path) -> None:
    """Headless Chromium opens report.html: every embedded image decodes at the size of its PNG, and the page
    it draws is not blank (text and figures: many non-white and dark pixels)."""
    import numpy as np
    from helpers.browser import image_sizes, screenshot
    from PIL import Image

    page = repro["root"] / "report.html"
    uris = re.findall(r'<img[^>]*src="data:image/png;base64,([^"]+)"', page.read_text())
    expected = [Image.open(io.BytesIO(base64.b64decode(u))).size for u in uris]
    sizes = image_sizes(page, tmp_path)
    assert len(sizes) == len(expected) == 4
    assert [(w, h) for w, h, _ in sizes] == expected and all(done for *_, done in sizes)
    assert all(w > 0 and h > 0 for w, h, _ in sizes)
    shot = np.asarray(Image.open(screenshot(page, tmp_path / "report.png", (1280, 3000))).convert("L"), float)
    assert shot.shape == (3000, 1280)
    assert shot.std() > 20 and (shot < 250).mean() > 0.05 and (shot < 80).mean() > 0.005


def test_reports_name_paths_relative_to_their_folder(repro: dict) -> None:
    """No absolute path of the machine in the report, the verdicts or the sweep's map files."""
    root = repro["root"]
    for name in (
        "report.md",
        "report.html",
        "verdicts.json",
        "fig3/analysis/sweep.csv",
        "fig3/analysis/transitions.json",
    ):
        text = (root / name).read_text()
        for absolute in (root.parent, REPO):  # as an absolute path, not inside a relative one (../../work/...)
            assert not re.search(rf"(?<![\w.]){re.escape(str(absolute))}", text), (name, absolute)
    md = (root / "report.md").read_text()
    assert "| fig2 | p0000 |" in md and "fig2/p0000" in md and "-o . --report-only" in md
    rows = (root / "fig3/analysis/sweep.csv").read_text().splitlines()
    assert rows[1].startswith("../p0")
