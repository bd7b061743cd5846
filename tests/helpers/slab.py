"""Specs and run-folder readers of the 3D slab tests (tests/threed): examples/tiny.toml given a depth."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from shakerdeck.resources import examples_dir
from shakerdeck.specification.schema import Spec, load_spec, with_overrides


def slab_spec(**overrides: Any) -> Spec:
    """examples/tiny.toml as a 3D slab (depth "auto" = 6 cm, rough plates, the 2D bed's height) plus
    ``overrides`` (dotted keys with ``__`` for ``.``)."""
    base = {"system.dimension": 3, "system.n_grains_per": "cross_section"}
    base.update({k.replace("__", "."): v for k, v in overrides.items()})
    return with_overrides(load_spec(examples_dir() / "tiny.toml"), base)


def tiny_2d() -> Spec:
    """examples/tiny.toml (2D)."""
    return load_spec(examples_dir() / "tiny.toml")


def read_data_file(path: Path) -> dict[str, np.ndarray]:
    """The atoms of a LAMMPS data file written by shakerdeck (``id type diameter density x y z``), by id."""
    body = path.read_text().split("Atoms # sphere")[1].split()
    a = np.array(body, float).reshape(-1, 7)
    a = a[np.argsort(a[:, 0])]
    return {
        "id": a[:, 0].astype(int),
        "type": a[:, 1].astype(int),
        "radius": a[:, 2] / 2,
        "x": a[:, 4],
        "y": a[:, 5],
        "z": a[:, 6],
    }
