"""One run for identical points: a sweep point whose run would repeat another sweep's point links to it.

Two points are identical when their manifests agree on the resolved spec, the seed, the engine, the model and
the deck template (``generate`` makes the rest from these). The later point's folder — only while it has never
run — is replaced by a relative symlink to the earlier one, so the run happens once and both sweeps read its
dump and analysis. A killed replacement leaves the point without a folder, which the next ``create_sweep``
regenerates and the next link replaces again.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
from collections.abc import Sequence
from pathlib import Path

from shakerdeck.campaigns.plan import SweepRecord, spec_hash
from shakerdeck.rundir.manifest import Manifest
from shakerdeck.rundir.status import read_status


def run_identity(rundir: Path) -> tuple[str, object, object, object, object] | None:
    """What makes two run folders the same run (``None`` if ``rundir`` has no manifest)."""
    m = Manifest.read(rundir)
    if not m:
        return None
    return (spec_hash(m.spec or {}), m.seed, m.engine, m.model, m.template_hash)


def _untouched(rundir: Path) -> bool:
    """Whether the run folder has never been run (state generated, no dump frames yet)."""
    return read_status(rundir)["state"] == "generated" and not any((rundir / "dumps").glob("*"))


def _link(point_dir: Path, target: Path) -> None:
    """Replace the folder ``point_dir`` by a relative symlink to ``target``."""
    trash = point_dir.with_name(f".{point_dir.name}.replaced-{os.getpid()}")
    point_dir.rename(trash)
    os.symlink(os.path.relpath(target, point_dir.parent), point_dir, target_is_directory=True)
    shutil.rmtree(trash)


def link_identical(sweeps: Sequence[SweepRecord]) -> dict[Path, Path]:
    """Link every not-yet-run point of a later sweep to an identical point of an earlier one.

    Returns ``{point folder: the folder it shares}`` for every linked point, earlier links included.
    """
    index: dict[tuple, Path] = {}
    links: dict[Path, Path] = {}
    for sweep in sweeps:
        for point in sweep.points:
            d = sweep.rundir(point)
            if d.is_symlink():
                links[d] = d.resolve()
                continue
            ident = run_identity(d)
            if ident is None:
                continue
            if ident in index and _untouched(d):
                _link(d, index[ident])
                links[d] = index[ident]
            else:
                index.setdefault(ident, d)
    return links


def own_points(sweep: SweepRecord, links: dict[Path, Path]) -> SweepRecord:
    """``sweep`` with only the points it runs itself (a linked point is run by the sweep it links to)."""
    return dataclasses.replace(sweep, points=[p for p in sweep.points if sweep.rundir(p) not in links])
