"""The analysis of one run from its binary dump and from its text dump (``[run] dump_format``).

The text dump rounds every value to ``%.10g`` (``dump_modify format float %.10g``) while the binary dump holds
the doubles, so the two cannot agree bit for bit: the binary dump's analysis equals, bit for bit, the analysis
of a lossless text copy of the same frames (``%.17g``), and the ``%.10g`` text dump's agrees with it to the
precision the text keeps."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from helpers.dumpfiles import binary_frames, binary_frames_with_box, text_frames

from shakerdeck.analysis.pipeline import analyze_rundir
from shakerdeck.deck.render import generate
from shakerdeck.run.engine import run_rundir
from shakerdeck.specification.schema import load_spec, with_overrides

pytestmark = pytest.mark.integration

TINY = Path(__file__).resolve().parents[2] / "examples" / "tiny.toml"
BOX_FLAGS = "ff ff pp"


def _lossless_text(binary: Path, out: Path) -> None:
    """The binary dump's frames as a ``dump custom`` text file with every double written exactly (repr)."""
    with open(out, "w") as fh:
        for step, cols, table, b in binary_frames_with_box(binary):
            fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(table)}\nITEM: BOX BOUNDS {BOX_FLAGS}\n")
            fh.writelines(f"{lo!r} {hi!r}\n" for lo, hi in zip(b[::2], b[1::2], strict=True))
            fh.write("ITEM: ATOMS " + " ".join(cols) + "\n")
            fh.writelines(
                " ".join(str(int(v)) if c in ("id", "type") else repr(float(v)) for c, v in zip(cols, row, strict=True))
                + "\n"
                for row in table
            )


def _as_text_folder(src: Path, dst: Path, write) -> Path:
    """A copy of the binary run folder whose manifest and deck name the text dump ``write`` makes."""
    shutil.copytree(src, dst)
    shutil.rmtree(dst / "analysis", ignore_errors=True)
    for name in ("manifest.json", "in.lammps"):
        path = dst / name
        path.write_text(path.read_text().replace("dumps/dump.avg.bin", "dumps/dump.avg.txt"))
    write(dst / "dumps" / "dump.avg.bin", dst / "dumps" / "dump.avg.txt")
    (dst / "dumps" / "dump.avg.bin").unlink()
    return dst


def _tables(rundir: Path) -> tuple[dict, xr.Dataset]:
    pattern = json.loads((rundir / "analysis" / "pattern.json").read_text())
    for key in ("source", "made_from"):  # the file's name and size: not a result
        pattern.pop(key)
    return pattern, xr.load_dataset(rundir / "analysis" / "fields.nc")


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("formats")
    out = {}
    for fmt in ("binary", "text"):
        rundir = generate(with_overrides(load_spec(TINY), {"dump_format": fmt}), root / fmt)
        assert run_rundir(rundir, progress=False).state == "done"
        out[fmt] = rundir
    # the same frames written losslessly as text, in a run folder that names a text dump
    out["lossless"] = _as_text_folder(out["binary"], root / "lossless", _lossless_text)
    for rundir in out.values():
        analyze_rundir(rundir, progress=False)
    return out


def test_the_binary_dumps_analysis_is_the_lossless_texts_bit_for_bit(runs: dict[str, Path]) -> None:
    (pb, fb), (pl, fl) = _tables(runs["binary"]), _tables(runs["lossless"])
    assert json.dumps(pb, sort_keys=True) == json.dumps(pl, sort_keys=True)  # every number, NaN included
    assert set(fb.data_vars) == set(fl.data_vars) and fb.data_vars
    for name in fb.data_vars:
        assert np.array_equal(fb[name].values, fl[name].values, equal_nan=True), name
    for name in fb.coords:
        assert np.array_equal(fb[name].values, fl[name].values), name


def _leaves(value, path=""):
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _leaves(v, f"{path}/{k}")
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _leaves(v, f"{path}[{i}]")
    else:
        yield path, value


def test_the_text_dump_gives_the_same_analysis_to_its_precision(runs: dict[str, Path]) -> None:
    """The ``%.10g`` text dump of the same trajectory (a dump does not change it): every number of the analysis
    agrees with the binary dump's to 1e-5 relative (differences of nearby sums amplify the rounding); the dumps'
    own values to the text's 10 digits."""
    text, binary = runs["text"] / "dumps" / "dump.avg.txt", runs["binary"] / "dumps" / "dump.avg.bin"
    for (st, ct, tt), (sb, cb, tb) in zip(text_frames(text), binary_frames(binary), strict=True):
        assert (st, ct) == (sb, cb)
        assert np.array_equal(np.vectorize(lambda v: float(f"{v:.10g}"))(tb), tt)
    (pt, ft), (pb, fb) = _tables(runs["text"]), _tables(runs["binary"])
    lt, lb = dict(_leaves(pt)), dict(_leaves(pb))
    assert lt.keys() == lb.keys()
    for key, a in lt.items():
        b = lb[key]
        if isinstance(a, float) and isinstance(b, float):
            assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-5, abs=1e-8), key
        else:
            assert a == b, key
    for name in fb.data_vars:
        assert np.allclose(ft[name].values, fb[name].values, rtol=1e-5, atol=1e-8, equal_nan=True), name
