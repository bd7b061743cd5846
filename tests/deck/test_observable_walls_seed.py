"""``[walls] seed``: the wall and floor particles get a seed of their own, so that the floor's quenched disorder and
the grains' trajectory can be varied apart (issue 29); its default, the run's seed, keeps every earlier run's walls.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers.manifests import manifest_view

from shakerdeck.deck import geometry
from shakerdeck.deck.render import generate
from shakerdeck.errors import UserError
from shakerdeck.resources import examples_dir
from shakerdeck.specification.schema import load_spec, with_overrides

TINY = load_spec(examples_dir() / "tiny.toml")


def _grains(conf: geometry.Configuration) -> np.ndarray:
    g = ~conf.is_wall
    return np.column_stack([conf.x[g], conf.y[g], conf.radius[g]])


def _walls(conf: geometry.Configuration) -> np.ndarray:
    w = conf.is_wall
    return np.column_stack([conf.x[w], conf.y[w], conf.radius[w]])


def test_a_walls_seed_changes_the_wall_particles_and_nothing_of_the_grains():
    base = geometry.build(TINY)
    other = geometry.build(with_overrides(TINY, {"walls.seed": TINY.run.seed + 4}))
    np.testing.assert_array_equal(_grains(other), _grains(base))  # the same grains, bit for bit
    assert not np.array_equal(other.radius[other.is_wall][: base.n_walls], base.radius[base.is_wall][: other.n_walls])
    for conf in (base, other):  # both floors are complete, gap-free containers of the grains' radii
        r = conf.radius[conf.is_wall]
        assert r.min() >= TINY.system.radius_min and r.max() <= TINY.system.radius_max
        assert geometry.min_gap(conf) > 0
        assert np.any(conf.side == "bottom")


def test_the_default_walls_seed_is_the_runs_seed():
    """ "run" draws the walls of the run's seed: what one generator gave for grains and walls before the field."""
    spec3 = with_overrides(TINY, {"seed": 3})
    explicit = geometry.build(with_overrides(TINY, {"walls.seed": TINY.run.seed}))
    default = geometry.build(TINY)
    for key in ("x", "y", "radius", "is_wall", "side"):
        np.testing.assert_array_equal(getattr(explicit, key), getattr(default, key))
    # the walls of run seed 3 are the walls that walls.seed = 3 gives the grains of seed 1, and the reverse
    walls_of_3 = geometry.build(spec3)
    floor_3 = geometry.build(with_overrides(TINY, {"walls.seed": 3}))
    np.testing.assert_array_equal(_walls(floor_3), _walls(walls_of_3))
    np.testing.assert_array_equal(_grains(floor_3), _grains(default))
    # generate's --seed is the run's seed too
    assert geometry.walls_seed(TINY, seed=9) == 9
    assert geometry.walls_seed(with_overrides(TINY, {"walls.seed": 4}), seed=9) == 4


def test_fixed_floor_with_other_grain_seeds():
    """The design of issue 29's variance components: one floor, several grain seeds."""
    floor = with_overrides(TINY, {"walls.seed": 11})
    a, b = geometry.build(floor, seed=1), geometry.build(floor, seed=2)
    np.testing.assert_array_equal(_walls(a), _walls(b))
    assert not np.array_equal(_grains(a), _grains(b))


def test_data_files_differ_only_in_the_wall_lines(tmp_path):
    base = generate(TINY, tmp_path / "base")
    other = generate(with_overrides(TINY, {"walls.seed": 5}), tmp_path / "other")
    n = TINY.system.n_grains
    la = (base / "initial.data").read_text().splitlines()
    lb = (other / "initial.data").read_text().splitlines()
    start = la.index("Atoms # sphere") + 2
    assert la[start : start + n] == lb[start : start + n]  # the grains' lines, byte for byte
    assert la[start + n :] != lb[start + n :]
    assert manifest_view(other)["walls_seed"] == 5
    assert manifest_view(base)["walls_seed"] == TINY.run.seed


def test_walls_seed_is_checked_and_the_bare_seed_stays_the_runs():
    with pytest.raises(UserError, match=r"\[walls\] seed"):
        with_overrides(TINY, {"walls.seed": 0})
    assert with_overrides(TINY, {"seed": 5}).run.seed == 5
    assert with_overrides(TINY, {"seed": 5}).walls.seed == "run"
