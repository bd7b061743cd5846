"""The dump files of a run directory (trimmed past the restart step on resume, repeated frames dropped
afterwards), the final-state dump ``final.dump`` and the count of grains that left the container."""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shakerdeck.deck.parse import Command, Variables, resolved_words
from shakerdeck.fileio import write_bytes_atomic
from shakerdeck.rundir.restarts import RestartPoint

FINAL_DUMP = "final.dump"


@dataclass(frozen=True)
class DumpDef:
    """A ``dump`` command of the deck."""

    dump_id: str
    file: str
    every: int | None
    position: int


def deck_dumps(commands: list[Command]) -> list[DumpDef]:
    """Every ``dump`` of a deck (files relative to the run directory)."""
    variables = Variables()
    out = []
    for pos, cmd in enumerate(commands):
        if cmd.name == "variable":
            variables.define(resolved_words(cmd, variables) or cmd.words)
        elif cmd.name == "dump":
            words = resolved_words(cmd, variables) or cmd.words
            if len(words) >= 6:
                try:
                    every = int(float(words[4]))
                except ValueError:
                    every = None
                out.append(DumpDef(words[1], words[5], every, pos))
    return out


def _dump_paths(rundir: Path, name: str) -> list[Path]:
    if "*" in name:
        return sorted(rundir.glob(name))
    path = rundir / name
    return [path] if path.exists() else []


_STEP_IN_NAME = re.compile(r"(\d+)")


def _frames(path: Path) -> Iterator[tuple[int, int, int]]:
    """``(step, start_byte, end_byte)`` of each frame of a text dump (last one may be partial)."""
    with open(path, "rb") as fh:
        data = fh.read()
    starts = [m.start() for m in re.finditer(rb"^ITEM: TIMESTEP\s*$", data, flags=re.MULTILINE)]
    for k, start in enumerate(starts):
        end = starts[k + 1] if k + 1 < len(starts) else len(data)
        m = re.match(rb"ITEM: TIMESTEP\s*\n\s*(-?\d+)", data[start:end])
        step = int(m.group(1)) if m else -1
        yield step, start, end


def trim_dump(path: Path, after_step: int) -> int:
    """Cut a text dump at its first frame with step > ``after_step``; returns the frames removed."""
    frames = list(_frames(path))
    removed = 0
    for k, (step, start, _) in enumerate(frames):
        if step > after_step or step < 0:
            with open(path, "r+b") as fh:
                fh.truncate(start)
            removed = len(frames) - k
            break
    with open(path, "r+b") as fh:   # a cut-off last line must not swallow the next frame's header
        fh.seek(0, os.SEEK_END)
        if fh.tell() > 0:
            fh.seek(-1, os.SEEK_END)
            if fh.read(1) != b"\n":
                fh.write(b"\n")
    return removed


def _frame_complete(chunk: bytes) -> bool:
    """Whether a text dump frame holds as many atom lines as its header says."""
    m = re.search(rb"ITEM: NUMBER OF ATOMS\s*\n\s*(\d+)", chunk)
    k = chunk.find(b"ITEM: ATOMS")
    if not m or k < 0:
        return False
    body = chunk[k:].split(b"\n", 1)
    ncols = len(body[0].split()) - 2
    lines = [ln for ln in body[1].split(b"\n") if ln.strip()] if len(body) > 1 else []
    return len(lines) == int(m.group(1)) and all(len(ln.split()) == ncols for ln in lines)


def dedupe_dump(path: Path) -> int:
    """Drop repeated frames of the same step (a resumed dump rewrites the frame of its restart step).

    The first complete copy is kept: it is the one an uninterrupted run writes (same atom order).
    """
    frames = list(_frames(path))
    if len(frames) < 2:
        return 0
    data = path.read_bytes()
    keep: list[bytes] = []
    steps: list[int] = []
    for step, start, end in frames:
        chunk = data[start:end]
        if steps and steps[-1] == step:
            if not _frame_complete(keep[-1]) and _frame_complete(chunk):
                keep[-1] = chunk
            continue
        keep.append(chunk)
        steps.append(step)
    removed = len(frames) - len(keep)
    if removed:
        write_bytes_atomic(path, data[:frames[0][1]] + b"".join(keep), durable=False)
    return removed


def prepare_dumps(rundir: Path, commands: list[Command], resume: RestartPoint | None) -> None:
    """Fresh start: delete old dump files. Resume: trim frames past the restart step."""
    for d in deck_dumps(commands):
        for path in _dump_paths(rundir, d.file):
            if resume is None:
                path.unlink()
            elif "*" in d.file:
                m = _STEP_IN_NAME.findall(path.name)
                if m and int(m[-1]) > resume.step:
                    path.unlink()
            else:
                trim_dump(path, resume.step)
        if "*" not in d.file:
            (rundir / d.file).parent.mkdir(parents=True, exist_ok=True)


def finish_dumps(rundir: Path, commands: list[Command]) -> None:
    """Remove repeated frames from the deck's dump files (after a resume)."""
    for d in deck_dumps(commands):
        if "*" not in d.file:
            for path in _dump_paths(rundir, d.file):
                dedupe_dump(path)


# ------------------------------------------------------------------------------------------------------------
# final state


def count_escaped(types: np.ndarray, x: np.ndarray, y: np.ndarray, grain_types: tuple[int, ...],
                  wall_types: tuple[int, ...], ceiling: float | None = None, z: np.ndarray | None = None,
                  plates: tuple[float, float] | None = None) -> int | None:
    """Grains outside the container: x beyond the outermost wall particles, or y above ``ceiling`` (the lid's
    inner face; default: the highest wall particle, for containers walled with particles all the way up), or in
    a 3D slab with plates (``plates`` = the inner faces (front, back), with ``z``) a centre beyond a plate.
    ``None`` without wall types. Positions in cm."""
    if not wall_types:
        return None
    walls = np.isin(types, wall_types)
    grains = np.isin(types, grain_types) if grain_types else ~walls
    if not walls.any():
        return None
    xlo, xhi = x[walls].min(), x[walls].max()
    yhi = y[walls].max() if ceiling is None else ceiling
    out = grains & ((x < xlo) | (x > xhi) | (y > yhi))
    if plates is not None and z is not None:
        out |= grains & ((z < plates[0]) | (z > plates[1]))
    return int(out.sum())


def read_final_dump(path: Path) -> dict[str, np.ndarray]:
    """Columns of a single-frame ``write_dump`` file, sorted by id."""
    lines = path.read_text().splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("ITEM: ATOMS"))
    cols = lines[k].split()[2:]
    data = np.array([ln.split() for ln in lines[k + 1:] if ln.strip()], dtype=float).reshape(-1, len(cols))
    out = {c: data[:, i] for i, c in enumerate(cols)}
    order = np.argsort(out["id"]) if "id" in out else slice(None)
    return {c: v[order] for c, v in out.items()}
