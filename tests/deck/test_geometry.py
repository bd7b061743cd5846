"""Initial configuration: no overlaps, closed rough walls, reproducible from the seed (cgs units)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shakerdeck.deck import geometry
from shakerdeck.errors import UserError
from shakerdeck.resources import examples_dir
from shakerdeck.specification import sizes
from shakerdeck.specification.schema import load_spec, with_overrides

PAPER = load_spec(examples_dir() / "paper.toml")
TINY = load_spec(examples_dir() / "tiny.toml")


@pytest.fixture(scope="module")
def paper_conf() -> geometry.Configuration:
    return geometry.build(PAPER)


@pytest.fixture(scope="module")
def closed_conf() -> geometry.Configuration:
    """The first round's container: attached particles all the way up and as the lid."""
    return geometry.build(with_overrides(PAPER, {"walls.upper": "particles"}))


def _min_gap_bruteforce(x, y, r, xs, ys, rs, same: bool) -> float:
    d = np.hypot(x[:, None] - xs[None, :], y[:, None] - ys[None, :]) - r[:, None] - rs[None, :]
    if same:
        np.fill_diagonal(d, np.inf)
    return float(d.min())


def test_no_overlaps(paper_conf):
    c = paper_conf
    g, w = ~c.is_wall, c.is_wall
    assert c.n_grains == 1000
    assert _min_gap_bruteforce(c.x[g], c.y[g], c.radius[g], c.x[g], c.y[g], c.radius[g], True) > 0
    assert _min_gap_bruteforce(c.x[g], c.y[g], c.radius[g], c.x[w], c.y[w], c.radius[w], False) > 0
    assert geometry.min_gap(c) > 0


def test_grains_inside_container(paper_conf):
    c = paper_conf
    g = ~c.is_wall
    assert np.all(c.x[g] - c.radius[g] > 0) and np.all(c.x[g] + c.radius[g] < c.width)
    assert np.all(c.y[g] - c.radius[g] > 0) and np.all(c.y[g] + c.radius[g] < c.wall_height)


def test_radii_from_the_distribution(paper_conf):
    c = paper_conf
    assert np.all((c.radius >= 0.6) & (c.radius <= 1.4))
    for sel in (~c.is_wall, c.is_wall):  # uniform in [0.6, 1.4]: mean 1.0, sd 0.8/sqrt(12)
        assert c.radius[sel].mean() == pytest.approx(1.0, abs=5 * 0.231 / math.sqrt(sel.sum()))


def test_walls_are_closed_chains_tangent_to_the_inner_faces(closed_conf):
    c = closed_conf
    L, H = c.width, c.wall_height
    assert c.rough_height == H
    w = c.is_wall
    x, y, r = c.x, c.y, c.radius
    corners = np.flatnonzero(c.side == "corner")
    assert len(corners) == 4
    lines = {  # side: (along-line coordinate, distance from the inner face, tolerance check)
        "bottom": (x, -y),
        "lid": (x, y - H),
        "left": (y, -x),
        "right": (y, x - L),
    }
    for side, (along, depth) in lines.items():
        idx = np.flatnonzero(c.side == side)
        assert idx.size > 0
        # every particle touches the inner face from outside
        np.testing.assert_allclose(depth[idx], r[idx], rtol=0, atol=1e-9)
        # with both corner particles of this side, consecutive particles touch: no gap for any grain
        ends = [k for k in corners if abs(depth[k] - r[k]) < 1e-9]
        assert len(ends) == 2
        chain = np.concatenate([idx, ends])
        chain = chain[np.argsort(along[chain])]
        dist = np.hypot(np.diff(x[chain]), np.diff(y[chain]))
        assert np.all(dist <= r[chain][1:] + r[chain][:-1] + 1e-9)
    assert w.sum() == c.n_walls == np.count_nonzero(c.side != "")


def test_open_top_rough_walls_end_at_the_rough_height(paper_conf, closed_conf):
    """walls.upper = smooth: bottom chain and side chains up to the rough height, no lid, same grains."""
    c = paper_conf
    bed = sizes.bed_height_estimate(PAPER)
    assert c.rough_height == math.ceil(max(3.5 * bed, sizes.fill_height(PAPER) + 10 * 1.4))
    assert not np.any(c.side == "lid") and np.count_nonzero(c.side == "corner") == 2
    x, y, r = c.x, c.y, c.radius
    for side, (along, depth) in {"left": (y, -x), "right": (y, x - c.width)}.items():
        idx = np.flatnonzero((c.side == side) | ((c.side == "corner") & (np.abs(depth - r) < 1e-9)))
        idx = idx[np.argsort(along[idx])]
        np.testing.assert_allclose(depth[idx], r[idx], rtol=0, atol=1e-9)
        dist = np.hypot(np.diff(x[idx]), np.diff(y[idx]))
        assert np.all(dist <= r[idx][1:] + r[idx][:-1] + 1e-9)  # no gap from floor to top
        top = along[idx].max()
        assert c.rough_height - 2 * 1.4 <= top <= c.rough_height  # ends just below the rough height
    # the grains do not depend on the wall mode (the walls draw their random numbers after the grains)
    g, gc = ~c.is_wall, ~closed_conf.is_wall
    np.testing.assert_array_equal(c.x[g], closed_conf.x[gc])
    np.testing.assert_array_equal(c.radius[g], closed_conf.radius[gc])
    assert c.n_walls < closed_conf.n_walls / 4


def test_rough_height_checks():
    assert geometry.build(with_overrides(PAPER, {"rough_height": 200.0})).rough_height == 200.0
    with pytest.raises(UserError, match=r"\[walls\] rough_height .* must clear the settled bed"):
        geometry.build(with_overrides(PAPER, {"rough_height": 30.0}))
    with pytest.raises(UserError, match=r"exceeds the container height"):
        geometry.build(with_overrides(PAPER, {"rough_height": 2000.0}))


def test_auto_wall_height_is_25_bed_heights():
    area = 1000 * math.pi * (0.6**2 + 0.6 * 1.4 + 1.4**2) / 3
    bed = area / (0.82 * 100)
    assert sizes.bed_height_estimate(PAPER) == pytest.approx(bed)
    assert sizes.wall_height(PAPER) == math.ceil(25 * bed)
    assert sizes.wall_height(PAPER) > 10 * 60  # far above the paper's free surface at y ~ 60


def test_explicit_wall_height_and_too_low(tmp_path):
    assert geometry.build(with_overrides(TINY, {"wall_height": 80.0})).wall_height == 80.0
    with pytest.raises(UserError, match="wall_height"):
        geometry.build(with_overrides(TINY, {"wall_height": 10.0}))


def test_seed_reproduces_and_changes():
    a, b = geometry.build(TINY, seed=3), geometry.build(TINY, seed=3)
    for name in ("x", "y", "radius", "is_wall"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    c = geometry.build(TINY, seed=4)
    assert not np.array_equal(a.radius[:50], c.radius[:50])
    assert geometry.build(TINY).radius.tolist() == geometry.build(TINY, seed=TINY.run.seed).radius.tolist()


def test_data_file(tmp_path):
    c = geometry.build(TINY)
    box = {"xlo": -10.0, "xhi": 30.0, "ylo": -5.0, "yhi": c.wall_height + 5}
    path = tmp_path / "initial.data"
    geometry.write_data(c, path, box=box, density=2.0)
    lines = path.read_text().splitlines()
    assert f"{c.n} atoms" in lines and "2 atom types" in lines
    start = lines.index("Atoms # sphere") + 2
    rows = np.array([[float(v) for v in ln.split()] for ln in lines[start : start + c.n]])
    np.testing.assert_array_equal(rows[:, 0], np.arange(1, c.n + 1))
    np.testing.assert_array_equal(rows[:, 1], np.where(c.is_wall, 2, 1))
    np.testing.assert_allclose(rows[:, 2], 2 * c.radius, rtol=1e-11)
    np.testing.assert_allclose(rows[:, 4], c.x, rtol=1e-11, atol=1e-11)
    assert np.all(rows[:, 6] == 0)
