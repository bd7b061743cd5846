"""Tiny campaigns whose outputs must not change under a refactor (issue 25): a ``sweep`` + ``submit`` +
``status`` + ``analyze``, a ``study``, a ``map`` and a ``crosscheck`` on ``examples/tiny.toml``, each through the
CLI, reduced to one JSON-able snapshot: the CLI's stdout and exit codes, and every text file the campaigns write
(manifests, ``status.json``, ``sweep.json``/``study.json``/``map.json``/``crosscheck.json``, the CSV and Markdown
tables, decks, ``spec.toml``), with what legitimately differs between two runs taken out (timestamps, host, pid,
durations, the package version, the temporary folder's name); binary files (dumps, restarts, pictures, NetCDF)
are left out, the initial data file enters as its sha256.

The golden snapshot ``tests/identity/golden.json`` was written by the code before the refactor (main at d809d7c,
which the refactor's branch merged; this file copied into a checkout of it and run there). Regenerate it (only
for an intended change of behaviour, and say so in the commit) with

    .venv/bin/python tests/helpers/identity.py --write

The numbers in the tables follow LAMMPS's trajectories, which are bit-identical on one machine; on another CPU
(another instruction set, C library, LAMMPS or numpy build: :func:`platform_fingerprint`, which the golden
records) they are another draw of a chaotic bed. There the test compares the snapshots with every number masked
(:func:`masked`): the CLI's exit codes, the files written, their keys, columns, rows and words; to compare the
numbers too, regenerate the golden on that machine from the commit before the change.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import re
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"
GOLDEN = REPO / "tests" / "identity" / "golden.json"

# keys whose values differ between two identical runs (wall-clock time, machine, process, software version)
VOLATILE_KEYS = frozenset(
    {
        "created",
        "updated",
        "started",
        "finished",
        "host",
        "hostname",
        "pid",
        "elapsed",
        "elapsed_s",
        "wall_s",
        "wall_seconds",
        "seconds",
        "generated",
        "version",
        "versions",
        "shakerdeck_version",
        "analysed",
        "analyzed",
        "submitted",
        "time",
        "timestamp",
        "date",
        "python",
        "lammps_version",
        "job_id",
        "jobs",
        "mtime",
        "created_at",
        "updated_at",
        "seconds_per_cycle",
        "duration_s",
        "lock",
        "finished_at",
        "started_at",
        "analysis_seconds",
        "run_seconds",
        "runtime_s",
        "when",
        "pid_start",
        "mtime_ns",
        "manifest_sha256",
    }
)
TEXT_SUFFIXES = (".json", ".csv", ".md", ".toml", ".lammps", ".liggghts")
SKIP_PARTS = ("dumps", "restart", "logs")
SKIP_NAMES = ("log.lammps", "log.liggghts")
CSV_VOLATILE = re.compile(r"(seconds|elapsed|wall|updated|started|finished|created|host|time_s)$")
ISO = re.compile(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?([+-]\d\d:\d\d|Z)?")
PROGRESS = re.compile(r"^.*\d+/\d+ \[.*$", re.MULTILINE)


def _env() -> dict[str, str]:
    e = dict(os.environ)
    e["PYTHONPATH"] = str(REPO) + (":" + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    e["COLUMNS"] = "120"
    return e


def _version() -> str:
    from shakerdeck import __version__

    return __version__


def _clean_text(text: str, root: Path) -> str:
    text = text.replace(str(root.resolve()), "<ROOT>").replace(str(root), "<ROOT>")
    text = re.sub(r"(\.\./)*\.\.<REPO>", "<REPO>", text.replace(str(REPO), "<REPO>"))  # relative to the tmp folder
    text = re.sub(r"(?:\.\./)+[^\s`'\"]*?examples/tiny\.toml", "<REPO>/examples/tiny.toml", text)  # the same, elsewhere
    text = ISO.sub("<TIME>", text)
    v = _version()
    return text.replace(f"shakerdeck {v}", "shakerdeck <VERSION>").replace(f'"{v}"', '"<VERSION>"')


def _clean_json(value: Any, root: Path) -> Any:
    if isinstance(value, dict):
        return {k: ("<VOLATILE>" if k in VOLATILE_KEYS else _clean_json(v, root)) for k, v in sorted(value.items())}
    if isinstance(value, list):
        return [_clean_json(v, root) for v in value]
    if isinstance(value, str):
        return _clean_text(value, root)
    return value


def _clean_csv(text: str, root: Path) -> list[dict[str, str]]:
    rows = list(csv.DictReader(io.StringIO(text)))
    return [
        {k: ("<VOLATILE>" if k and CSV_VOLATILE.search(k) else _clean_text(v or "", root)) for k, v in row.items()}
        for row in rows
    ]


def folder_snapshot(folder: Path, root: Path) -> dict[str, Any]:
    """Every text file under ``folder`` (relative path → cleaned content), binary files left out."""
    out: dict[str, Any] = {}
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder)
        if (
            not path.is_file()
            or path.name in SKIP_NAMES
            or any(part in SKIP_PARTS or part.startswith(".") for part in rel.parts)
        ):
            continue
        key = rel.as_posix()
        if path.name == "initial.data":
            out[key] = "sha256:" + hashlib.sha256(path.read_bytes()).hexdigest()
        elif path.suffix == ".json":
            out[key] = _clean_json(json.loads(path.read_text()), root)
        elif path.suffix == ".csv":
            out[key] = _clean_csv(path.read_text(), root)
        elif path.name.startswith("in."):  # a deck: long, and rendered from the manifest's facts
            out[key] = "sha256:" + hashlib.sha256(_clean_text(path.read_text(), root).encode()).hexdigest()
        elif path.suffix in TEXT_SUFFIXES:
            out[key] = _clean_text(path.read_text(), root).splitlines()
    return out


def _cli(root: Path, log: list[dict[str, Any]], *args: str) -> None:
    r = subprocess.run(
        [sys.executable, "-m", "shakerdeck", *args],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=_env(),
        timeout=600,
        check=False,
    )
    stdout = PROGRESS.sub("", _clean_text(r.stdout, root))
    log.append(
        {
            "args": [_clean_text(a, root) for a in args],
            "rc": r.returncode,
            "stdout": [line for line in stdout.splitlines() if line.strip()],
            "stderr": _clean_text(r.stderr, root).strip().splitlines()[-1:] if r.returncode else [],
        }
    )


CAMPAIGNS: dict[str, Callable[[Path, list[dict[str, Any]]], None]] = {}


def _campaign(fn: Callable[[Path, list[dict[str, Any]]], None]) -> Callable[[Path, list[dict[str, Any]]], None]:
    CAMPAIGNS[fn.__name__.removeprefix("_")] = fn
    return fn


@_campaign
def _sweep(root: Path, log: list[dict[str, Any]]) -> None:
    out = str(root / "sweep")
    _cli(root, log, "sweep", str(TINY), "-p", "gamma_n=1e3,1e4", "-o", out, "--no-progress")
    _cli(root, log, "status", out)
    _cli(root, log, "submit", out, "--no-progress", "--max-parallel", "1")
    _cli(root, log, "status", out)
    _cli(root, log, "analyze", out)


@_campaign
def _study(root: Path, log: list[dict[str, Any]]) -> None:
    out = str(root / "study")
    args = [
        "study",
        str(TINY),
        "--vary",
        "amplitude=2",
        "--at",
        "gamma_n=1e3,1e4",
        "-o",
        out,
        "--no-progress",
        "--max-parallel",
        "1",
    ]
    _cli(root, log, *args)
    _cli(root, log, *args)  # a rerun resumes and reruns nothing


@_campaign
def _map(root: Path, log: list[dict[str, Any]]) -> None:
    out = str(root / "map")
    args = [
        "map",
        str(TINY),
        "--x",
        "amplitude=1,4",
        "--y",
        "gamma_n=1e4",
        "-o",
        out,
        "--no-progress",
        "--max-parallel",
        "1",
    ]
    _cli(root, log, *args)
    _cli(root, log, *args, "--report-only")


@_campaign
def _crosscheck(root: Path, log: list[dict[str, Any]]) -> None:
    out = str(root / "crosscheck")
    args = [
        "crosscheck",
        str(TINY),
        "--seeds",
        "3",
        "--variant",
        "engine=lammps",
        "--variant",
        "integrator=stock",
        "-o",
        out,
        "--max-parallel",
        "1",
        "--no-progress",
    ]
    _cli(root, log, *args)
    _cli(root, log, *args, "--report-only")


@_campaign
def _study_reference(root: Path, log: list[dict[str, Any]]) -> None:
    """A study whose points run the reference engine on a LAMMPS deck (the manifest records the run engine)."""
    spec = root / "tiny-particles.toml"
    spec.write_text(TINY.read_text() + '\n[walls]\nupper = "particles"\n')
    out = str(root / "study_reference")
    _cli(
        root,
        log,
        "study",
        str(spec),
        "--engine",
        "reference",
        "--vary",
        "amplitude=2",
        "-o",
        out,
        "--no-progress",
        "--max-parallel",
        "1",
    )


PLATFORM_KEY = "_platform"
NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|\bnan\b|\binf\b")
HASH = re.compile(r"sha256:[0-9a-f]+")


def platform_fingerprint() -> dict[str, Any]:
    """What the snapshot's numbers depend on besides the code: the machine's instruction set, the C library (its
    libm picks FMA or plain code paths by CPU), the LAMMPS and numpy builds and the SIMD paths numpy dispatches
    to (its sums and reductions round by them)."""
    import platform

    import lammps
    import numpy as np

    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_features__ as features
    return {
        "machine": platform.machine(),
        "libc": list(platform.libc_ver()),
        "lammps": str(getattr(lammps, "__version__", "")),
        "numpy": np.__version__,
        "cpu_features": sorted(k for k, on in features.items() if on),
    }


def masked(value: Any) -> Any:
    """``value`` with every number replaced by ``#`` (in strings too; hashes as ``<hash>``): what must not change
    on a machine where the trajectories, and every number drawn from them, are another draw."""
    if isinstance(value, dict):
        return {k: masked(v) for k, v in value.items()}
    if isinstance(value, list):
        return [masked(v) for v in value]
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, int | float):
        return "#"
    if isinstance(value, str):
        return NUMBER.sub("#", HASH.sub("<hash>", value))
    return value


def snapshot(root: Path, names: list[str] | None = None) -> dict[str, Any]:
    """Run the campaigns (all, or ``names``) in ``root``; their cleaned outputs."""
    result: dict[str, Any] = {}
    for name, fn in CAMPAIGNS.items():
        if names is not None and name not in names:
            continue
        log: list[dict[str, Any]] = []
        fn(root, log)
        result[name] = {"cli": log, "files": folder_snapshot(root / name, root)}
    return result


def main(argv: list[str]) -> int:
    names = [a for a in argv if not a.startswith("-")] or None
    with tempfile.TemporaryDirectory(prefix="sd-identity-") as tmp:
        snap: dict[str, Any] = snapshot(Path(tmp), names)
    snap[PLATFORM_KEY] = platform_fingerprint()
    text = json.dumps(snap, indent=1, sort_keys=True) + "\n"
    if "--write" in argv:
        GOLDEN.parent.mkdir(parents=True, exist_ok=True)
        GOLDEN.write_text(text)
        print(f"wrote {GOLDEN} ({len(text)} characters)")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
