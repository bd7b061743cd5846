"""``shakerdeck movie`` of a 3D slab: the front view (x–y) and under it the top view (x–z); a grain is drawn where
its dump puts it in both, with its true radius; depth shades the front view's colours; the front plate's particles
are left out of the front view."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from helpers.slab import slab_spec

from shakerdeck.animation.draw import DEPTH_SHADE, HIGHLIGHT, Painter
from shakerdeck.animation.encode import still
from shakerdeck.animation.scene import load_scene, read_frames
from shakerdeck.deck.render import generate
from shakerdeck.run.engine import run_rundir

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def slab(tmp_path_factory) -> Path:
    rundir = generate(
        slab_spec(run__settle_time=0.1, run__average_cycles=1),  # rough plates
        tmp_path_factory.mktemp("slab") / "R",
    )
    assert run_rundir(rundir, engine="reference", progress=False).state == "done"
    return rundir


def _blob(rgb: np.ndarray, colour: tuple[float, float, float]) -> np.ndarray:
    target = np.round(np.asarray(colour) * 255)
    return np.argwhere(np.all(np.abs(rgb.astype(int) - target) <= 12, axis=-1))


def test_a_grain_is_drawn_in_both_views(slab: Path) -> None:
    scene = load_scene(slab)
    assert scene.depth == 6.0 and scene.data_z is not None
    t = float(scene.times()[1])
    frame = next(read_frames(scene, [1]))
    grains = np.isin(frame.types, scene.grain_types)
    low = grains & (frame.xy[:, 1] > 2.0) & (frame.xy[:, 1] < 12.0)
    k = int(np.flatnonzero(low)[np.argmax(frame.radius[low])])
    gid, (x, y), z, r = int(frame.ids[k]), frame.xy[k], float(frame.z[k]), float(frame.radius[k])
    rgb, painter, _ = still(scene, t, highlight=[gid])
    px = _blob(rgb, HIGHLIGHT)
    col, row = painter.to_pixel(x, y)
    tcol, trow = painter.to_pixel_top(x, z)
    assert trow > row + 20  # the top view lies under the front view
    front, top = px[px[:, 0] < 0.5 * (row + trow)], px[px[:, 0] >= 0.5 * (row + trow)]
    scale = painter.to_pixel(x + 1.0, y)[0] - col
    for blob, (c, w) in ((front, (col, row)), (top, (tcol, trow))):
        assert abs(blob[:, 1].mean() - c) < 0.7 and abs(blob[:, 0].mean() - w) < 0.7
        area = math.pi * (r * scale) ** 2
        assert abs(len(blob) - area) < 0.06 * area  # true radius in both views (same scale)


def test_depth_shades_the_front_view_and_the_plates_are_not_in_front(slab: Path) -> None:
    scene = load_scene(slab)
    painter = Painter(scene, "uy")
    frame = next(read_frames(scene, [0]))
    painter.draw(frame)
    grains = np.isin(frame.types, scene.grain_types)
    # the colours drawn: the colour map's, blended towards white by DEPTH_SHADE z/D, far grains first
    v = frame.velocity[grains, 1]
    order = np.argsort(-frame.z[grains], kind="stable")
    plain = np.asarray(painter._cmap(painter._norm(v[order])))[:, :3]
    drawn = painter.grains.get_facecolors()[:, :3]
    f = DEPTH_SHADE * np.clip(frame.z[grains][order] / scene.depth, 0.0, 1.0)
    np.testing.assert_allclose(drawn, plain + f[:, None] * (1.0 - plain), atol=1e-12)
    assert f[0] > f[-1]  # the farthest first: the nearer are drawn over it
    # the front view's wall particles are those between the plates; the top view has every wall particle
    walls = ~grains
    inside = walls & (frame.z >= 0.0) & (frame.z <= scene.depth)
    assert 0 < int(inside.sum()) < int(walls.sum()) - 1000  # the rough plates' particles are left out
    assert len(painter.walls.get_offsets()) == int(inside.sum())
    assert len(painter.top_walls.get_offsets()) == int(walls.sum())
