"""The fault-injection suite's harness (``tests/faults/``): a tiny run folder, its uninterrupted reference, the
CLI in a subprocess, and the contract every scenario asserts.

The contract after any fault: either the final result is bit-identical to an uninterrupted run (the dump and
``final.dump``, byte for byte), or the command failed with one line on stderr (no traceback) and ``status.json``
says so (or the line says it could not be written); and nothing outside the run folder was touched.

File-system faults use the real thing where this machine allows it (a small tmpfs, a read-only bind mount: the
tests run as root, where ``chmod`` does not stop writes) and an ``OSError`` injected at the write otherwise.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import subprocess
import sys
import uuid
from collections.abc import Iterator
from pathlib import Path

from shakerdeck.deck.render import DUMP_FILES, generate
from shakerdeck.rundir.dumps import FINAL_DUMP
from shakerdeck.specification.schema import load_spec, with_overrides

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"
DUMP = DUMP_FILES["binary"]  # the default averaging dump ([run] dump_format = "binary")
TEXT_DUMP = DUMP_FILES["text"]  # the template_text / reference_text fixtures' dump
#: the tiny spec with a few more averaging cycles, so that faults land in every phase (about 0.5 s of LAMMPS)
CYCLES = {"average_cycles": 4}


def make_run(parent: Path, name: str = "run", **overrides: object) -> Path:
    """A generated tiny run folder ``parent/name``."""
    spec = with_overrides(load_spec(TINY), {**CYCLES, **overrides})
    return generate(spec, parent / name)


def cli(*args: str, timeout: float = 120, cwd: Path = REPO) -> subprocess.CompletedProcess[str]:
    """``python -m shakerdeck ARGS`` in ``cwd`` (the repository root by default)."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(
        [sys.executable, "-m", "shakerdeck", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=timeout,
        check=False,
    )


def python(script: str, *args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """Run a Python script (the faults that need hooks inside the process) with the repository on the path."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(
        [sys.executable, "-c", script, *args],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=env,
        timeout=timeout,
        check=False,
    )


def status(rundir: Path) -> dict:
    """``status.json`` (``{}`` if there is none)."""
    path = rundir / "status.json"
    return json.loads(path.read_text()) if path.is_file() else {}


def assert_identical(rundir: Path, reference: Path) -> None:
    """The run is done and its dump (the manifest's, text or binary) and final state are byte for byte the
    uninterrupted run's, and no continuation of a resumed binary dump is left over."""
    assert status(rundir)["state"] == "done", status(rundir)
    dump = json.loads((rundir / "manifest.json").read_text())["dump"]["file"]
    assert (rundir / dump).read_bytes() == (reference / dump).read_bytes()
    names = [sorted(p.name for p in (run / "dumps").iterdir()) for run in (rundir, reference)]
    assert names[0] == names[1]
    assert (rundir / FINAL_DUMP).read_bytes() == (reference / FINAL_DUMP).read_bytes()


def assert_no_traceback(r: subprocess.CompletedProcess[str]) -> None:
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout, r.stderr


def assert_one_line_failure(r: subprocess.CompletedProcess[str], code: int, *needles: str) -> str:
    """Exit ``code``, no traceback, exactly one line on stderr holding each needle; returns that line."""
    assert_no_traceback(r)
    assert r.returncode == code, (r.returncode, r.stderr)
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def tree(root: Path, skip: Path | None = None) -> dict[str, tuple[int, int]]:
    """``path -> (size, mtime_ns)`` of every file under ``root`` outside ``skip``: what a fault must not touch."""
    out = {}
    for path in sorted(root.rglob("*")):
        if skip is not None and (path == skip or skip in path.parents):
            continue
        with contextlib.suppress(FileNotFoundError):
            st = path.lstat()
            out[str(path.relative_to(root))] = (st.st_size, st.st_mtime_ns) if path.is_file() else (0, 0)
    return out


def copy_run(src: Path, dst: Path) -> Path:
    """A copy of a generated (not yet run) folder."""
    shutil.copytree(src, dst)
    return dst


# ------------------------------------------------------------------------------------------------------------
# file systems


def _mount(*args: str) -> bool:
    """``mount ARGS``; False where mounting is not allowed (or ``SHAKERDECK_FAULTS_NO_MOUNT`` is set, to try the
    injected faults on a machine that could mount)."""
    if os.environ.get("SHAKERDECK_FAULTS_NO_MOUNT") or shutil.which("mount") is None:
        return False
    return subprocess.run(["mount", *args], capture_output=True, check=False).returncode == 0


def _umount(path: Path) -> None:
    subprocess.run(["umount", "-l", str(path)], capture_output=True, check=False)


@contextlib.contextmanager
def small_tmpfs(path: Path, size_kib: int = 1024) -> Iterator[bool]:
    """Mount a ``size_kib`` tmpfs on ``path`` if this machine lets the test (True), else a plain folder (False)."""
    path.mkdir(parents=True, exist_ok=True)
    mounted = _mount("-t", "tmpfs", "-o", f"size={size_kib}k", f"shakerdeck-faults-{uuid.uuid4().hex[:8]}", str(path))
    try:
        yield mounted
    finally:
        if mounted:
            _umount(path)


def fill(fs_root: Path, leave_kib: int) -> Path:
    """Fill the file system of ``fs_root`` up to ``leave_kib`` KiB free; returns the filler file."""
    st = os.statvfs(fs_root)
    free_kib = st.f_bavail * st.f_frsize // 1024
    filler = fs_root / "filler"
    with open(filler, "wb") as fh:
        fh.write(b"\0" * max(0, free_kib - leave_kib) * 1024)
    return filler


@contextlib.contextmanager
def read_only(path: Path) -> Iterator[bool]:
    """Make ``path`` read-only with a read-only bind mount on itself (True), if this machine allows it."""
    ok = _mount("--bind", str(path), str(path))
    if ok and not _mount("-o", "remount,bind,ro", str(path)):
        _umount(path)
        ok = False
    try:
        yield ok
    finally:
        if ok:
            _umount(path)


# ------------------------------------------------------------------------------------------------------------
# interruptions


def interrupted(template: Path, dst: Path, after_chunks: int) -> Path:
    """A copy of ``template`` whose run was cancelled after ``after_chunks`` chunks (restarts written)."""
    from shakerdeck.run import progress as progress_module
    from shakerdeck.run.engine import run_rundir

    rundir = copy_run(template, dst)
    original = progress_module.Progress.chunk
    count = {"n": 0}

    def chunk(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        original(self, *args, **kwargs)
        count["n"] += 1
        if count["n"] >= after_chunks:
            raise KeyboardInterrupt

    progress_module.Progress.chunk = chunk  # type: ignore[method-assign]
    try:
        out = run_rundir(rundir, progress=False)
    finally:
        progress_module.Progress.chunk = original  # type: ignore[method-assign]
    assert out.state == "cancelled", out
    return rundir
