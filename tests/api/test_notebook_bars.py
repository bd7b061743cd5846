"""Progress bars in a notebook (issue 27): ``tqdm.auto`` picks widget bars where ipywidgets is installed (the
``notebook`` extra); without it the bars fall back to text, and no ``TqdmWarning`` reaches the user."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"

#: a Jupyter kernel as tqdm.autonotebook recognises one (``ipykernel.zmqshell`` imported), without ipywidgets
KERNEL = textwrap.dedent("""
    import sys, types
    shell = type("ZMQInteractiveShell", (), {})()
    sys.modules["IPython"] = types.SimpleNamespace(get_ipython=lambda: shell)
    sys.modules["ipykernel.zmqshell"] = types.ModuleType("ipykernel.zmqshell")
    sys.modules["ipywidgets"] = None   # not installed
""")


def _in_kernel(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", KERNEL + textwrap.dedent(code)], capture_output=True, text=True, timeout=120, cwd=REPO
    )


def test_the_fake_kernel_is_one_that_tqdm_warns_in():
    """The control: plain ``tqdm.auto`` in this kernel does warn, so the quiet run below means something."""
    done = _in_kernel("import tqdm.auto")
    assert done.returncode == 0, done.stderr
    assert "TqdmWarning" in done.stderr and "IProgress not found" in done.stderr


def test_bars_fall_back_to_text_without_a_warning(tmp_path):
    done = _in_kernel(f"""
        import shakerdeck as sd
        sd.sweep({str(TINY)!r}, {{"gamma_n": [1e3, 1e4]}}, {str(tmp_path / "s")!r}, progress=True)
        import tqdm.auto, tqdm.notebook
        assert not issubclass(tqdm.auto.tqdm, tqdm.notebook.tqdm)    # text bars, not widgets
    """)
    assert done.returncode == 0, done.stderr
    assert "generate" in done.stderr and "2/2" in done.stderr  # the text bar
    assert "Warning" not in done.stderr and "IProgress" not in done.stderr, done.stderr


def test_the_notebook_extra_brings_ipywidgets():
    extras = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert any(req.startswith("ipywidgets") for req in extras["notebook"])
