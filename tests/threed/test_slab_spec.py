"""The 3D fields of the spec: refused in 2D (and 2D-only values in 3D) with one line, filled in 3D, absent from a
2D spec's resolved dict (so 2D manifests and spec hashes stay as they were), and the grain-count rule that keeps
the 2D settled bed height."""

from __future__ import annotations

import math

import pytest
from helpers.slab import slab_spec, tiny_2d

from shakerdeck.deck.render import generate
from shakerdeck.errors import UserError
from shakerdeck.specification import sizes
from shakerdeck.specification.schema import spec_from_dict, with_overrides


@pytest.mark.parametrize(
    "key, value, section",
    [
        ("system.depth", 6.0, "system"),
        ("system.depth", "auto", "system"),
        ("system.n_grains_per", "cross_section", "system"),
        ("walls.front", "smooth", "walls"),
    ],
)
def test_3d_fields_are_refused_in_2d(key: str, value: object, section: str) -> None:
    with pytest.raises(UserError) as exc:
        with_overrides(tiny_2d(), {key: value})
    msg = str(exc.value)
    assert "\n" not in msg
    assert f"[{section}] {key.split('.')[1]} is a 3D field" in msg and "dimension = 3" in msg


def test_2d_only_value_is_refused_in_3d() -> None:
    with pytest.raises(UserError, match=r'mass_model = "disc" is 2D only') as exc:
        slab_spec(system__mass_model="disc")
    assert "\n" not in str(exc.value)


def test_3d_defaults_and_round_trip() -> None:
    spec = slab_spec()
    assert (spec.system.depth, spec.walls.front) == ("auto", "rough")
    assert sizes.depth(spec) == pytest.approx(3 * 2 * 1.0)  # 3 mean diameters of radii in [0.6, 1.4]
    again = spec_from_dict(spec.to_dict())
    assert again.to_dict() == spec.to_dict()
    d = spec.to_dict()
    assert d["system"]["depth"] == "auto" and d["walls"]["front"] == "rough"


def test_2d_resolved_spec_has_no_3d_keys() -> None:
    d = tiny_2d().to_dict()
    assert "depth" not in d["system"] and "n_grains_per" not in d["system"] and "front" not in d["walls"]


def test_cross_section_keeps_the_2d_bed_height() -> None:
    two = tiny_2d()
    for depth in (4.0, 6.0, 12.0):
        spec = slab_spec(system__depth=depth)
        n3 = sizes.grain_count(spec)
        assert n3 == sizes.slab_grains(two.system.n_grains, spec)
        one_grain = sizes.bed_height_estimate(spec) / n3
        assert abs(sizes.bed_height_estimate(spec) - sizes.bed_height_estimate(two)) <= one_grain
    # N scales with the depth
    assert sizes.grain_count(slab_spec(system__depth=12.0)) == pytest.approx(
        2 * sizes.grain_count(slab_spec(system__depth=6.0)), abs=1
    )


def test_slab_count_is_n_grains() -> None:
    spec = slab_spec(system__n_grains_per="slab")
    assert sizes.grain_count(spec) == spec.system.n_grains == 50


def test_too_thin_a_slab_is_refused(tmp_path) -> None:
    with pytest.raises(UserError, match=r"\[system\] depth \(2 cm\) must be at least 2.2 radius_max") as exc:
        generate(slab_spec(system__depth=2.0), tmp_path / "R")
    assert "\n" not in str(exc.value) and not (tmp_path / "R").exists()


def test_every_front_has_every_deck(tmp_path) -> None:
    """Each plate kind generates with each engine and model (LIGGGHTS's smooth plates: two mesh files)."""
    for engine, model in (("liggghts", "stock"), ("lammps", "stock"), ("lammps", "exact")):
        for front in ("rough", "smooth", "periodic"):
            rundir = generate(
                slab_spec(walls__front=front), tmp_path / f"{engine}-{model}-{front}", engine=engine, model=model
            )
            assert (rundir / "meshes").is_dir() == (engine == "liggghts" and front == "smooth")


def test_unknown_front_is_refused() -> None:
    with pytest.raises(UserError, match=r"\[walls\] front: must be one of rough, smooth, periodic"):
        slab_spec(walls__front="glass")


def test_depth_in_cm_is_kept() -> None:
    assert math.isclose(sizes.depth(slab_spec(system__depth=7.5)), 7.5)


@pytest.mark.parametrize("front", ["rough", "smooth", "periodic"])
def test_atom_estimate_bounds_the_slab(front: str) -> None:
    from shakerdeck.deck import geometry
    from shakerdeck.specification.limits import atoms_estimate

    spec = slab_spec(walls__front=front)
    n = geometry.build(spec).n
    estimate = atoms_estimate(spec, sizes.wall_height(spec))
    assert n <= estimate  # an upper bound (as in 2D: the side walls counted up to the lid)
    if front == "rough":  # the plates, which dominate, counted up to their top only
        assert estimate <= 4 * n
