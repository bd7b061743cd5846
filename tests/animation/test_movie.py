"""`shakerdeck movie` on a tiny run: frame counts and sizes of GIF, MP4 and PNG, discs drawn where the dump
says with their true radii, wall particles where the drive puts them, the movie dump of `generate`, and one-line
errors."""

from __future__ import annotations

import json
import math
import shutil
import subprocess

import numpy as np
import pytest
from helpers.dumpfiles import frames as dump_frames
from helpers.manifests import manifest_view
from PIL import Image

from shakerdeck.animation.draw import HIGHLIGHT, WALL_FACE
from shakerdeck.animation.encode import still
from shakerdeck.animation.scene import load_scene
from shakerdeck.cli import main
from shakerdeck.deck.render import generate
from shakerdeck.errors import UserError
from shakerdeck.resources import examples_dir
from shakerdeck.run.engine import run_rundir
from shakerdeck.specification.schema import load_spec, with_overrides

TINY = load_spec(examples_dir() / "tiny.toml")
MOVIE_EVERY = 0.005  # s: T/20 at 10 Hz


def _frames(path) -> list[tuple[int, dict[int, tuple[float, ...]]]]:
    """(step, {id: (type, x, y, radius)}) of every frame of a dump (text or binary), parsed here on its own."""
    out = []
    for step, cols, table in dump_frames(path):
        c = {name: cols.index(name) for name in ("id", "type", "x", "y", "radius")}
        atoms = {
            int(r[c["id"]]): (int(r[c["type"]]), float(r[c["x"]]), float(r[c["y"]]), float(r[c["radius"]]))
            for r in table
        }
        out.append((step, atoms))
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Two tiny runs of the same spec and seed: one with a movie dump, one without (3 shaken cycles)."""
    root = tmp_path_factory.mktemp("movie")
    spec = with_overrides(TINY, {"snapshots_per_cycle": 4})  # analysis frames at phases 0, 90, 180, 270 degrees
    plain = generate(spec, root / "plain")
    movie = generate(with_overrides(spec, {"movie_every": MOVIE_EVERY}), root / "movie")
    for rd in (plain, movie):
        assert run_rundir(rd, progress=False).state == "done"
    return plain, movie


def _manifest(rd):
    return manifest_view(rd)


def test_generate_adds_a_movie_dump_and_leaves_the_analysis_dump(runs):
    plain, movie = runs
    mp, mm = _manifest(plain), _manifest(movie)
    assert mp["movie_dump"] is None
    assert mm["dump"] == mp["dump"]
    md = mm["movie_dump"]
    spc = mm["phases"]["steps_per_cycle"]
    assert md["frames_per_cycle"] == spc / md["every_steps"]
    assert abs(md["every_s"] - MOVIE_EVERY) <= 0.1 * MOVIE_EVERY
    deck_p, deck_m = (plain / "in.lammps").read_text(), (movie / "in.lammps").read_text()
    assert [ln for ln in deck_m.splitlines() if " avg " in ln or ln.startswith("undump          avg")] == [
        ln for ln in deck_p.splitlines() if " avg " in ln or ln.startswith("undump          avg")
    ]
    assert f"dump            movie all custom {md['every_steps']} dumps/dump.movie.txt" in deck_m
    assert "movie" not in deck_p.replace("wt-movie", "")
    # the analysis dumps of both runs are the same trajectory, frame for frame
    assert (plain / mp["dump"]["file"]).read_bytes() == (movie / mm["dump"]["file"]).read_bytes()
    frames = _frames(movie / md["file"])
    assert len(frames) == md["frames"]
    assert len(frames[0][1]) == mm["container"]["n_grains"] + mm["container"]["n_wall_particles"]


def test_movie_every_is_checked():
    with pytest.raises(UserError, match=r"movie_every.*must be >= 0"):
        with_overrides(TINY, {"movie_every": -0.01})


@pytest.mark.integration
def test_gif_and_mp4_frame_counts_and_sizes(runs, tmp_path, capsys):
    _, movie = runs
    steps = [s for s, _ in _frames(movie / "dumps/dump.movie.txt")]
    m = _manifest(movie)
    cyc = [(s - m["drive"]["phase_origin_step"]) / m["phases"]["steps_per_cycle"] for s in steps]
    want = [c for c in cyc if 2.0 - 1e-9 <= c < 2.5 - 1e-9][::2]
    assert len(want) >= 4
    gif, mp4, png = tmp_path / "m.gif", tmp_path / "m.mp4", tmp_path / "f.png"
    args = ["movie", str(movie), "--cycles", "2:2.5", "--every", "2", "--no-progress"]
    assert main([*args, "-o", str(gif)]) == 0
    assert main([*args, "-o", str(mp4), "--color", "ux"]) == 0
    assert main(["movie", str(movie), "--frame", "0.21", "-o", str(png)]) == 0
    out = capsys.readouterr().out
    assert f"{len(want)} frames" in out
    size = Image.open(png).size
    with Image.open(gif) as im:
        assert im.n_frames == len(want) and im.size == size
        durations = set()
        for k in range(im.n_frames):
            im.seek(k)
            durations.add(im.info["duration"])
        assert durations == {50}  # 20 fps
    probe = subprocess.run(
        [
            "ffprobe",
            "-v",
            "error",
            "-count_frames",
            "-select_streams",
            "v:0",
            "-show_entries",
            "stream=nb_read_frames,width,height,codec_name",
            "-of",
            "json",
            str(mp4),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    stream = json.loads(probe.stdout)["streams"][0]
    assert stream["codec_name"] == "h264"
    assert (stream["width"], stream["height"]) == size and int(stream["nb_read_frames"]) == len(want)
    assert not list(tmp_path.glob(".*part*"))


def _blob(rgb: np.ndarray, colour: tuple[float, float, float]) -> np.ndarray:
    """Pixels (row, col) within 12/255 of ``colour`` in every channel."""
    target = np.round(np.asarray(colour) * 255)
    return np.argwhere(np.all(np.abs(rgb.astype(int) - target) <= 12, axis=-1))


@pytest.mark.parametrize("which", ["plain", "movie"])
def test_a_grain_is_drawn_where_its_dump_says(runs, tmp_path, which):
    rd = runs[0] if which == "plain" else runs[1]
    scene = load_scene(rd)
    assert scene.source == ("analysis" if which == "plain" else "movie")
    frames = _frames(scene.dump.path)
    k = len(frames) // 2
    step, atoms = frames[k]
    t = (step - _manifest(rd)["drive"]["phase_origin_step"]) * _manifest(rd)["timestep"]
    grains = {i: a for i, a in atoms.items() if a[0] == 1 and 2 < a[2] < 20}
    gid = max(grains, key=lambda i: grains[i][3])  # the largest grain low in the box
    _, x, y, r = grains[gid]
    rgb, painter, index = still(scene, t, color="speed", highlight=[gid])
    assert index == k and rgb.shape == (painter.size[1], painter.size[0], 3)
    px = _blob(rgb, HIGHLIGHT)
    col, row = painter.to_pixel(x, y)
    scale = painter.to_pixel(x + 1.0, y)[0] - col  # pixels per cm (equal aspect)
    assert scale > 5
    assert abs(px[:, 1].mean() - col) < 0.7 and abs(px[:, 0].mean() - row) < 0.7
    area = math.pi * (r * scale) ** 2
    assert abs(len(px) - area) < 0.06 * area  # the disc has its true radius
    # the same picture through the CLI
    png = tmp_path / "f.png"
    assert main(["movie", str(rd), "--frame", repr(t), "--highlight", str(gid), "-o", str(png)]) == 0
    assert np.array_equal(np.asarray(Image.open(png).convert("RGB")), rgb)


def _rest(rd) -> dict[int, tuple[float, float]]:
    """Rest positions (x, y) of the atoms of ``initial.data`` (``id type diameter density x y z``)."""
    rows = [ln.split() for ln in (rd / "initial.data").read_text().splitlines()]
    return {int(w[0]): (float(w[4]), float(w[5])) for w in rows if len(w) == 7 and w[0].isdigit()}


def test_wall_particles_move_with_the_drive(runs):
    """The analysis dump holds no wall particles: they are drawn at their rest position + A sin(2π f t), which
    is where LAMMPS has them in the movie dump of the same run."""
    plain, movie = runs
    m = _manifest(plain)
    amp, f, dt, t0 = m["drive"]["amplitude"], m["drive"]["frequency"], m["timestep"], m["drive"]["phase_origin_step"]
    rest = _rest(plain)
    n_walls = 0
    for step, atoms in _frames(movie / "dumps/dump.movie.txt"):
        shift = amp * math.sin(2 * math.pi * f * (step - t0) * dt)
        for i, (typ, x, y, _) in atoms.items():
            if typ == 2:
                assert abs(rest[i][0] + shift - x) < 2e-3 and abs(rest[i][1] - y) < 2e-3
                n_walls += 1
    assert n_walls > 1000
    scene = load_scene(plain)
    phase = (scene.times() * f) % 1.0
    k = int(np.argmin(np.abs(phase - 0.25)))  # the container at its right turning point, x_wall = +A
    t = float(scene.times()[k])
    shift = amp * math.sin(2 * math.pi * f * t)
    assert shift > 0.99 * amp
    rgb, painter, _ = still(scene, t)
    grey = round(float(WALL_FACE) * 255)
    left = [i for i in rest if i > m["container"]["n_grains"] and rest[i][0] < 0 and 5 < rest[i][1] < 20]
    assert len(left) > 3
    for i in left:
        x, y = rest[i]
        col, row = painter.to_pixel(x + shift, y)
        assert np.all(np.abs(rgb[round(row), round(col)].astype(int) - grey) <= 2), i
        col, row = painter.to_pixel(x, y)  # where it stood at rest: outside the shifted box, background
        assert np.all(rgb[round(row), round(col)] == 255), i


def test_one_line_errors(runs, tmp_path, capsys):
    _, movie = runs
    fresh = generate(TINY, tmp_path / "fresh")
    cases = [
        (["movie", str(fresh)], "has no dumps yet"),
        (["movie", str(tmp_path / "nowhere")], "no such run folder"),
        (["movie", str(movie), "--cycles", "5"], "--cycles must be A:B"),
        (["movie", str(movie), "--cycles", "a:b"], "--cycles must be A:B"),
        (["movie", str(movie), "--cycles", "3:1"], "0 <= A < B"),
        (["movie", str(movie), "--cycles", "50:60"], "no frame there"),
        (["movie", str(movie), "--every", "0"], "--every must be a positive integer"),
        (["movie", str(movie), "--color", "pink"], "--color must be one of speed, ux, uy, type"),
        (["movie", str(movie), "-o", str(tmp_path / "no" / "m.gif")], "does not exist"),
        (["movie", str(movie), "-o", str(tmp_path / "m.avi")], "must end in .gif or .mp4"),
        (["movie", str(movie), "-o", str(tmp_path)], "must end in"),
        (["movie", str(movie), "--frame", "99"], "no frame near that time"),
        (["movie", str(movie), "--frame", "0.2", "-o", str(tmp_path / "f.gif")], "must end in .png"),
        (["movie", str(movie), "--highlight", "x"], "--highlight must be atom ids"),
        (["movie", str(movie), "--highlight", "9999"], "--highlight: no grain has atom id 9999"),
        (
            ["movie", str(movie), "--frame", "0.2", "--highlight", "9999", "-o", str(tmp_path / "f.png")],
            "--highlight: no grain has atom id 9999",
        ),
    ]
    for argv, msg in cases:
        assert main([*argv, "--no-progress"] if "--frame" not in argv else argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and msg in err[0], (argv, err)
    assert not any(p.suffix in (".gif", ".mp4", ".png") for p in tmp_path.rglob("*"))


def test_mp4_without_ffmpeg_is_one_line(runs, tmp_path, capsys, monkeypatch):
    _, movie = runs
    real = shutil.which
    monkeypatch.setattr(shutil, "which", lambda name, *a, **k: None if name == "ffmpeg" else real(name, *a, **k))
    assert main(["movie", str(movie), "--cycles", "2:2.2", "-o", str(tmp_path / "m.mp4"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "needs ffmpeg" in err[0]
    assert not list(tmp_path.iterdir())


def test_movie_dump_interval_rule():
    """T/movie_every frames per period when a divisor of the steps per period is that close, else rounded."""
    from shakerdeck.deck.render import movie_dump
    from shakerdeck.specification.derived import derived

    d = derived(TINY)
    assert d["steps_per_cycle"] == 2970
    assert movie_dump(TINY, d) is None
    md = movie_dump(with_overrides(TINY, {"movie_every": 0.005}), d)
    assert md["every_steps"] == 135 and md["frames_per_cycle"] == 22  # 2970 = 22 x 135; 20 does not divide it
    md = movie_dump(with_overrides(TINY, {"movie_every": 0.25}), d)
    assert md["every_steps"] == 2 * 2970  # above a period: whole periods
    d4 = derived(with_overrides(TINY, {"snapshots_per_cycle": 4}))
    assert d4["steps_per_cycle"] == 2972  # 4 x 743: no divisor near 20
    md = movie_dump(with_overrides(TINY, {"snapshots_per_cycle": 4, "movie_every": 0.005}), d4)
    assert md["every_steps"] == round(0.005 / d4["timestep"])


def test_flat_walls_are_lines_moving_with_the_drive(runs):
    """The manifest's flat side walls (above the rough ones) are drawn at x_plane + A sin(2π f t)."""
    from shakerdeck.animation.draw import FLAT_WALL

    plain, _ = runs
    flat = _manifest(plain)["walls"]["flat"]
    assert flat["xplane"] and flat["ymin"] is not None
    scene = load_scene(plain)
    f, amp = scene.drive.frequency, scene.drive.amplitude
    k = int(np.argmin(np.abs((scene.times() * f) % 1.0 - 0.25)))
    t = float(scene.times()[k])
    shift = amp * math.sin(2 * math.pi * f * t)
    rgb, painter, _ = still(scene, t, ymax=flat["ymin"] + 20.0)
    dark = round(float(FLAT_WALL) * 255)
    y = flat["ymin"] + 10.0
    for x in flat["xplane"]:
        col, row = painter.to_pixel(x + shift, y)
        assert np.all(np.abs(rgb[round(row), round(col)].astype(int) - dark) <= 3), x
        col, row = painter.to_pixel(x, y)  # where the plane stands at rest: nothing there now
        assert np.all(rgb[round(row), round(col)] == 255), x
    col, row = painter.to_pixel(flat["xplane"][0] + shift, flat["ymin"] - 3.0)  # below ymin: no line
    assert not np.all(np.abs(rgb[round(row), round(col)].astype(int) - dark) <= 3)
