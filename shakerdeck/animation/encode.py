"""Writing the pictures: a GIF (Pillow, always available), an MP4 (frames piped to ffmpeg, when it is
installed) or one PNG. Every file is written under a hidden ``.NAME.tmp.EXT`` next to the target and renamed
when complete (:func:`shakerdeck.fileio.replaced_atomically`), so an interrupted movie never looks finished.

How many frames a smooth movie needs: the container moves by A ω Δt between frames Δt apart; at the paper's
drive (A = 4 cm, f = 10 Hz) and 20 frames per cycle that is ≈ 1.3 cm, about one grain radius, and the drive's
sine reads as smooth. The analysis dump's 2 frames per cycle (phases 0 and π) give a stroboscopic movie
instead: the container stands still and the grains creep along the convection rolls. ``[run] movie_every`` =
T/20 (0.005 s at 10 Hz) in the spec makes ``generate`` add such a movie dump.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from shakerdeck.animation.draw import Painter, check_color
from shakerdeck.animation.scene import Scene, check_rundir, load_scene, read_frames
from shakerdeck.animation.selection import nearest_frame, select_frames
from shakerdeck.errors import UserError
from shakerdeck.fileio import replaced_atomically

MOVIE_SUFFIXES = (".gif", ".mp4")
STILL_SUFFIXES = (".png",)
DEFAULT_FPS = 20
MAX_GIF_FRAMES = 1000  # Pillow holds every GIF frame in memory (≈ 0.5 MB each); MP4s stream


@dataclass(frozen=True)
class Written:
    """What was written: the file, its frame count and size (px), the dump read and its kind."""

    path: Path
    frames: int
    size: tuple[int, int]
    dump: Path
    source: str
    first_time: float
    last_time: float


def check_output(path: str | os.PathLike[str], suffixes: Sequence[str]) -> Path:
    """The output path, if its suffix is one of ``suffixes`` and its folder exists and is writable."""
    out = Path(path)
    if out.suffix.lower() not in suffixes:
        raise UserError(f"-o {out}: the file must end in {' or '.join(suffixes)}")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise UserError(f"-o {out}: folder {parent} does not exist; create it or choose another -o")
    if out.is_dir():
        raise UserError(f"-o {out} is a folder; give a file name ending in {' or '.join(suffixes)}")
    if not os.access(parent, os.W_OK | os.X_OK) or (out.exists() and not os.access(out, os.W_OK)):
        raise UserError(f"-o {out}: cannot write there (permission denied); choose another -o")
    return out


def _check_fps(fps: float) -> float:
    if isinstance(fps, bool) or not isinstance(fps, int | float) or not 0 < fps <= 100:
        raise UserError(f"--fps must be a number in (0, 100] frames per second (got {fps!r})")
    return float(fps)


class _Gif:
    """GIF frames as palette images (Pillow), saved at the end."""

    def __init__(self, path: Path, fps: float, size: tuple[int, int]) -> None:
        self.path, self.duration = path, max(20, round(1000.0 / fps / 10) * 10)
        self.frames: list[Any] = []  # PIL images, imported when the first frame comes

    def add(self, rgb: np.ndarray) -> None:
        from PIL import Image

        self.frames.append(Image.fromarray(rgb, "RGB").quantize(colors=255))

    def close(self) -> None:
        first, rest = self.frames[0], self.frames[1:]
        first.save(self.path, format="GIF", save_all=True, append_images=rest, duration=self.duration, loop=0)

    def abort(self) -> None:
        self.frames.clear()


class _Mp4:
    """H.264 MP4 from raw RGB frames piped to ffmpeg."""

    def __init__(self, path: Path, fps: float, size: tuple[int, int]) -> None:
        exe = shutil.which("ffmpeg")
        if exe is None:
            raise UserError(
                "writing an .mp4 needs ffmpeg, which is not on PATH: install it (Debian: "
                "apt-get install ffmpeg) or write a .gif"
            )
        w, h = size
        cmd = [
            exe,
            "-y",
            "-loglevel",
            "error",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-s",
            f"{w}x{h}",
            "-r",
            f"{fps:g}",
            "-i",
            "-",
            "-an",
            "-vcodec",
            "libx264",
            "-pix_fmt",
            "yuv420p",
            "-f",
            "mp4",
            str(path),
        ]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        assert self.proc.stdin is not None and self.proc.stderr is not None  # both are pipes
        self.stdin, self.stderr = self.proc.stdin, self.proc.stderr

    def add(self, rgb: np.ndarray) -> None:
        try:
            self.stdin.write(np.ascontiguousarray(rgb).tobytes())
        except BrokenPipeError:
            self.close()

    def close(self) -> None:
        with contextlib.suppress(BrokenPipeError):
            self.stdin.close()
        err = self.stderr.read().decode(errors="replace").strip().splitlines()
        if self.proc.wait() != 0:
            raise UserError(f"ffmpeg failed: {err[-1] if err else 'exit ' + str(self.proc.returncode)}")

    def abort(self) -> None:
        self.proc.kill()
        self.proc.wait()


def _bar(total: int, show: bool, desc: str):
    from tqdm.auto import tqdm

    return tqdm(
        total=total, desc=desc, unit="frame", disable=not show, file=sys.stderr, dynamic_ncols=True, mininterval=0.5
    )


def make_movie(
    rundir: str | os.PathLike[str],
    output: str | os.PathLike[str] | None = None,
    *,
    cycles: str | None = None,
    every: int = 1,
    color: str = "speed",
    fps: float = DEFAULT_FPS,
    ymax: float | None = None,
    highlight: Sequence[int] = (),
    progress: bool = True,
) -> Written:
    """Render a run folder's dump frames into a GIF or an MP4 (by the suffix of ``output``).

    Parameters
    ----------
    rundir
        A run folder with dumps (``shakerdeck run`` wrote them, any engine).
    output
        ``*.gif`` or ``*.mp4``; default ``RUNDIR/movie.gif``.
    cycles
        ``"A:B"``: frames with A <= drive cycles since the shake start < B (either end may be left out).
    every
        Every K-th of the selected frames.
    color
        ``speed``, ``ux``, ``uy`` (container frame, cm/s) or ``type``.
    fps
        Frames per second of the movie.
    ymax
        Top of the view (cm); default three settled bed heights.
    highlight
        Atom ids drawn in magenta (tracers).
    progress
        Show a progress bar (stderr).

    Raises
    ------
    UserError
        Any bad input (one line), before anything is written.
    """
    check_color(color)
    fps = _check_fps(fps)
    root = check_rundir(rundir)
    out = check_output(root / "movie.gif" if output is None else output, MOVIE_SUFFIXES)
    scene = load_scene(root)
    indices = select_frames(scene.cycles(), cycles, every)
    if out.suffix.lower() == ".gif" and len(indices) > MAX_GIF_FRAMES:
        raise UserError(
            f"{len(indices)} frames are too many for a GIF (at most {MAX_GIF_FRAMES}); choose fewer "
            "with --cycles A:B or --every K, or write an .mp4"
        )
    painter = Painter(scene, color, ymax=ymax, highlight=highlight)
    times = scene.times()
    try:
        with replaced_atomically(out) as part:
            writer = (_Gif if out.suffix.lower() == ".gif" else _Mp4)(part, fps, painter.size)
            try:
                with _bar(len(indices), progress, f"movie {out.name}") as bar:
                    for frame in read_frames(scene, indices):
                        writer.add(painter.draw(frame))
                        bar.update(1)
                writer.close()
            except BaseException:
                writer.abort()
                raise
    except OSError as exc:
        raise UserError(
            f"-o {out}: cannot write the movie ({exc.strerror or exc}); choose another -o", exit_code=1
        ) from exc
    return Written(
        path=out,
        frames=len(indices),
        size=painter.size,
        dump=scene.dump.path,
        source=scene.source,
        first_time=float(times[indices[0]]),
        last_time=float(times[indices[-1]]),
    )


def still(
    scene: Scene, time: float, *, color: str = "speed", ymax: float | None = None, highlight: Sequence[int] = ()
) -> tuple[np.ndarray, Painter, int]:
    """The picture of the frame nearest to ``time`` (s since the shake start): RGB pixels, the painter that
    drew them (its :meth:`Painter.to_pixel` maps cm to pixels) and the frame's index."""
    index = nearest_frame(scene.times(), time)
    painter = Painter(scene, color, ymax=ymax, highlight=highlight)
    frame = next(read_frames(scene, [index]))
    return painter.draw(frame), painter, index


def make_still(
    rundir: str | os.PathLike[str],
    time: float,
    output: str | os.PathLike[str] | None = None,
    *,
    color: str = "speed",
    ymax: float | None = None,
    highlight: Sequence[int] = (),
) -> Written:
    """Write one PNG of the frame nearest to ``time`` (s since the shake start); default
    ``RUNDIR/frame-T.png``. Parameters as :func:`make_movie`."""
    from PIL import Image

    check_color(color)
    root = check_rundir(rundir)
    if not isinstance(time, int | float) or time != time:
        raise UserError(f"--frame must be a time in s since the shake start (got {time!r})")
    out = check_output(root / f"frame-{time:.4f}.png" if output is None else output, STILL_SUFFIXES)
    scene = load_scene(root)
    rgb, painter, index = still(scene, time, color=color, ymax=ymax, highlight=highlight)
    try:
        with replaced_atomically(out) as part:
            Image.fromarray(rgb, "RGB").save(part, format="PNG")
    except OSError as exc:
        raise UserError(
            f"-o {out}: cannot write the picture ({exc.strerror or exc}); choose another -o", exit_code=1
        ) from exc
    t = float(scene.times()[index])
    return Written(
        path=out, frames=1, size=painter.size, dump=scene.dump.path, source=scene.source, first_time=t, last_time=t
    )
