"""The dump files of a run directory (trimmed past the restart step on resume, repeated frames dropped
afterwards), the final-state dump ``final.dump`` and the count of grains that left the container.

Text dumps and LAMMPS binary dumps (a file name ending in ``.bin``, :mod:`shakerdeck.rundir.binary_dump`) are
trimmed and deduplicated alike: the same frames are kept, so a resumed run's dump equals an uninterrupted run's.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shakerdeck.deck.parse import Command, Variables, resolved_words
from shakerdeck.fileio import replaced_atomically, write_bytes_atomic
from shakerdeck.rundir import binary_dump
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
    """Cut a dump at its first frame with step > ``after_step`` (a binary dump also at its first frame that is
    cut off or unreadable); returns the frames removed."""
    if binary_dump.is_binary_name(path):
        return _trim_binary(path, after_step)
    frames = list(_frames(path))
    removed = 0
    for k, (step, start, _) in enumerate(frames):
        if step > after_step or step < 0:
            with open(path, "r+b") as fh:
                fh.truncate(start)
            removed = len(frames) - k
            break
    with open(path, "r+b") as fh:  # a cut-off last line must not swallow the next frame's header
        fh.seek(0, os.SEEK_END)
        if fh.tell() > 0:
            fh.seek(-1, os.SEEK_END)
            if fh.read(1) != b"\n":
                fh.write(b"\n")
    return removed


def _trim_binary(path: Path, after_step: int) -> int:
    spans = binary_dump.frame_spans(path)
    for k, span in enumerate(spans):
        if span.step > after_step or not span.complete:
            with open(path, "r+b") as fh:
                fh.truncate(span.start)
            return len(spans) - k
    return 0


def _dedupe_binary(path: Path) -> int:
    """:func:`dedupe_dump` of a binary dump, copied frame by frame (the file is not read into memory)."""
    spans = binary_dump.frame_spans(path)
    keep: list[binary_dump.Span] = []
    for span in spans:
        if keep and keep[-1].step == span.step:
            if not keep[-1].complete and span.complete:
                keep[-1] = span
            continue
        keep.append(span)
    removed = len(spans) - len(keep)
    if removed:
        with replaced_atomically(path) as tmp, open(path, "rb") as src, open(tmp, "wb") as dst:
            for span in keep:
                src.seek(span.start)
                _copy(src, dst, span.end - span.start)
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
    if binary_dump.is_binary_name(path):
        return _dedupe_binary(path)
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
        write_bytes_atomic(path, data[: frames[0][1]] + b"".join(keep), durable=False)
    return removed


def continued_binary(d: DumpDef) -> bool:
    """Whether a resumed run writes this dump to its continuation file (:func:`continuation_name`): a single
    binary file, which LAMMPS cannot append to (``dump_modify append yes`` is ignored for binary dumps: the file
    is opened anew, checked with LAMMPS 22 Jul 2025)."""
    return binary_dump.is_binary_name(d.file) and not any(c in d.file for c in "*%")


def continuation_name(file: str) -> str:
    """The file a resumed run writes a binary dump ``file`` to (``dumps/dump.avg.bin`` ->
    ``dumps/.dump.avg.resume.bin``); its frames are moved onto ``file`` when the run ends or resumes again."""
    path = Path(file)
    return str(path.with_name(f".{path.name.removesuffix(binary_dump.SUFFIX)}.resume{binary_dump.SUFFIX}"))


def _cut_incomplete(path: Path) -> list[binary_dump.Span]:
    """Cut a binary dump at its first frame that is cut off or unreadable; its complete frames."""
    spans = binary_dump.frame_spans(path)
    if spans and not spans[-1].complete:
        with open(path, "r+b") as fh:
            fh.truncate(spans[-1].start)
        spans.pop()
    return spans


def merge_continuation(path: Path, continuation: Path) -> int:
    """Append the complete frames of ``continuation`` whose step is past the last frame of ``path`` to ``path``
    (cut first at its own first incomplete frame), then delete ``continuation``; returns the frames appended.

    Safe to repeat after a kill at any point: a frame already moved is not moved again, and the continuation
    goes only once its frames are in ``path``."""
    if not continuation.is_file():
        return 0
    if not path.exists():
        path.touch()
    last = max((s.step for s in _cut_incomplete(path)), default=None)
    moved = [s for s in binary_dump.frame_spans(continuation) if s.complete and (last is None or s.step > last)]
    if moved:
        with open(continuation, "rb") as src, open(path, "ab") as dst:
            src.seek(moved[0].start)
            _copy(src, dst, moved[-1].end - moved[0].start)
            dst.flush()
            os.fsync(dst.fileno())
    continuation.unlink()
    return len(moved)


def _copy(src, dst, n: int) -> None:
    while n > 0:
        block = src.read(min(n, 1 << 24))
        if not block:
            break
        dst.write(block)
        n -= len(block)


def prepare_dumps(rundir: Path, commands: list[Command], resume: RestartPoint | None) -> None:
    """Fresh start: delete old dump files (and binary continuations). Resume: trim frames past the restart step
    (a binary dump first takes back the frames of an earlier resume's continuation file)."""
    for d in deck_dumps(commands):
        continued = rundir / continuation_name(d.file) if continued_binary(d) else None
        if continued is not None:
            if resume is None:
                continued.unlink(missing_ok=True)
            else:
                merge_continuation(rundir / d.file, continued)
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
    """After a run: move a resumed binary dump's continuation onto it, and remove repeated frames from the
    deck's dump files (a resumed run writes its restart step's frame again)."""
    for d in deck_dumps(commands):
        if continued_binary(d):
            merge_continuation(rundir / d.file, rundir / continuation_name(d.file))
        if "*" not in d.file:
            for path in _dump_paths(rundir, d.file):
                dedupe_dump(path)


# ------------------------------------------------------------------------------------------------------------
# final state


def count_escaped(
    types: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    grain_types: tuple[int, ...],
    wall_types: tuple[int, ...],
    ceiling: float | None = None,
    z: np.ndarray | None = None,
    plates: tuple[float, float] | None = None,
) -> int | None:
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
    data = np.array([ln.split() for ln in lines[k + 1 :] if ln.strip()], dtype=float).reshape(-1, len(cols))
    out = {c: data[:, i] for i, c in enumerate(cols)}
    order = np.argsort(out["id"]) if "id" in out else slice(None)
    return {c: v[order] for c, v in out.items()}
