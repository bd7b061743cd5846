"""``docs/tutorial.ipynb`` runs from a clean kernel, top to bottom, so it cannot go stale; its figures are not blank,
and its own per-frame analysis (an ``AnalysisBase`` subclass over ``RunFolder.universe()``) is right."""

from __future__ import annotations

import base64
import io
import os
from pathlib import Path

import matplotlib
import nbformat
import numpy as np
import pytest
from helpers.dumpfiles import frames as dump_frames
from nbclient import NotebookClient
from PIL import Image

REPO = Path(__file__).resolve().parents[2]
NOTEBOOK = REPO / "docs" / "tutorial.ipynb"
pytestmark = pytest.mark.slow

#: the figures the tutorial writes (PNG in tutorial-output/) and the axes each shows
FIGURES = {"field.png": ("fig_field", 2), "damping.png": ("fig_damping", 2), "per_frame.png": ("fig_frames", 2)}
#: a picture whose grey levels spread less than this (0-255) is taken for blank
MIN_STD = 12.0


def _grey_std(data: bytes) -> float:
    return float(np.asarray(Image.open(io.BytesIO(data)).convert("L"), dtype=float).std())


def test_the_notebook_is_committed_without_outputs():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    cells = [c for c in nb.cells if c.cell_type == "code"]
    assert cells and all(c.outputs == [] and c.execution_count is None for c in cells)


def test_a_blank_picture_is_told_from_a_figure():
    """The pixel statistic below: a white PNG fails it, a drawn one passes."""
    blank, drawn = io.BytesIO(), io.BytesIO()
    Image.new("RGB", (200, 100), "white").save(blank, format="PNG")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(3, 2))
    fig.add_subplot().plot([0, 1], [0, 1])
    fig.savefig(drawn, format="png")
    assert _grey_std(blank.getvalue()) < MIN_STD < _grey_std(drawn.getvalue())


def test_the_tutorial_runs_from_a_clean_kernel(tmp_path, monkeypatch):
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")])))
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()

    out = tmp_path / "tutorial-output"
    assert (out / "run" / "analysis" / "pattern.json").is_file()
    assert (out / "sweep" / "analysis" / "fig3.png").is_file()
    for name in [*FIGURES, "frame.png"]:
        assert _grey_std((out / name).read_bytes()) > MIN_STD, name
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    text = "\n".join(o.get("text", "") for o in outputs)
    assert "done in" in text and "0 grains escaped" in text and "2 points: 2 done" in text
    assert "Warning" not in text and not [o for o in outputs if o.get("name") == "stderr"], text
    images = [base64.b64decode(o["data"]["image/png"]) for o in outputs if "image/png" in o.get("data", {})]
    # the field and sections, the package's fig2 and sections, the movie frame, the damping, the per-frame analysis
    assert len(images) == 6
    for i, image in enumerate(images):
        assert _grey_std(image) > MIN_STD, f"embedded image {i} is blank"


@pytest.fixture(scope="module")
def executed(tmp_path_factory) -> dict:
    """The tutorial's code cells run in this process (in a fresh folder), their variables kept."""
    matplotlib.use("Agg")
    folder = tmp_path_factory.mktemp("tutorial")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    namespace: dict = {"__name__": "tutorial"}
    cwd = Path.cwd()
    os.chdir(folder)
    try:
        for cell in nb.cells:
            if cell.cell_type == "code":
                exec(compile(cell.source, f"{NOTEBOOK.name} cell", "exec"), namespace)
    finally:
        os.chdir(cwd)
    namespace["_folder"] = folder
    return namespace


@pytest.mark.parametrize("name", FIGURES)
def test_its_figures_are_written_and_not_blank(executed, name):
    variable, n_axes = FIGURES[name]
    png = executed["_folder"] / "tutorial-output" / name
    assert _grey_std(png.read_bytes()) > MIN_STD
    fig = executed[variable]
    assert len(fig.axes) == n_axes
    assert all(ax.lines or ax.collections for ax in fig.axes)  # every axes has drawn something
    assert Image.open(png).size == tuple(round(v * 100) for v in fig.get_size_inches())


def test_its_per_frame_analysis_is_the_dumps_centre_of_mass(executed):
    """The tutorial's ``AnalysisBase`` subclass against a numpy reading of the dump file itself."""
    run, com = executed["run"], executed["com"]
    m = run.manifest
    grain_types = set(m["types"]["grain"])
    expected = []
    for _, columns, table in dump_frames(run.path / m["dump"]["file"]):  # text or binary, parsed on its own
        grains = np.isin(table[:, columns.index("type")], list(grain_types))
        mass, xy = table[grains, columns.index("mass")], table[grains][:, [columns.index("x"), columns.index("y")]]
        expected.append(mass @ xy / mass.sum())
    assert len(expected) == com.n_frames == m.dump.frames > 1
    np.testing.assert_allclose(com.results.com, np.array(expected), atol=1e-4)
    times = run.frame_times()
    np.testing.assert_allclose(com.results.phase, times["drive_phase"])
    np.testing.assert_allclose(com.results.time, times["time"])
