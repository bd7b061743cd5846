"""A run directory's ``manifest.json`` (written once, by ``generate``) as one typed object, :class:`Manifest`.

Every reader of a manifest goes through :meth:`Manifest.read` (or :meth:`Manifest.from_json`): the blocks the
stages use are typed sections (:class:`Phases`, :class:`DriveBlock`, :class:`DumpBlock`, :class:`Types`,
:class:`Container`, :class:`Files`) and each fact has one accessor (:attr:`Manifest.gamma_n`,
:attr:`Manifest.timestep`, :attr:`Manifest.steps_per_cycle`, :attr:`Manifest.dimension`,
:meth:`Manifest.recorded_spec`, ...). A field of the wrong type is a one-line
:class:`~shakerdeck.errors.UserError` naming it; a missing one is ``None`` (stand-alone decks, stand-in runs and
older folders lack some), and :meth:`Manifest.need` turns a missing one into a one-line error where a stage
cannot go on without it.

Layouts (:mod:`shakerdeck.deck.manifest_layout`): schema 2 (``"manifest_schema": 2``, what ``generate`` writes)
stores each fact once, the inputs in ``spec`` and the derived quantities in ``derived``; schema 1 (every file
without ``manifest_schema``) also held copies of them in ``physics``, ``drive``, ``timestep``, ``phases``,
``dimension``, ``container``, ``walls``, ``slab``, ``dump`` and ``restart``. The sections are read from one
object in schema 1's shape: the file itself for schema 1, and for schema 2 the file with those blocks rebuilt
from their one home (:func:`layout1`), so both layouts give the same accessor values for the same spec.

The file's text is kept as read: :meth:`Manifest.to_json` gives back exactly the object that was read (unknown
keys included), so reading and writing a manifest never changes it. A manifest is also a read-only mapping of
the file's top-level keys, for the code (lint's facts, the consistency checks) that hands the whole object on.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shakerdeck.deck.manifest_layout import MANIFEST_FILE, MANIFEST_SCHEMA
from shakerdeck.errors import UserError

if TYPE_CHECKING:
    from shakerdeck.specification.schema import Spec

SCHEMA_VERSION = MANIFEST_SCHEMA
"""The newest manifest layout this code reads (the one ``generate`` writes). Files without ``manifest_schema``
are layout 1; a newer one is refused."""

_NUMBER = (int, float)


def _where(source: str, path: str) -> str:
    return f"{source}: `{path}`"


def _typed(data: Mapping[str, Any], path: str, kind: type | tuple[type, ...], source: str, what: str) -> Any:
    """``data[path]`` (dotted) if present and of ``kind``; ``None`` if absent; a one-line UserError otherwise."""
    cur: Any = data
    for key in path.split("."):
        if not isinstance(cur, Mapping) or key not in cur:
            return None
        cur = cur[key]
    if cur is None:
        return None
    if isinstance(cur, bool) and bool not in (kind if isinstance(kind, tuple) else (kind,)):
        ok = False
    else:
        ok = isinstance(cur, kind)
    if not ok:
        raise UserError(
            f"{_where(source, path)} is {cur!r}, not {what}: regenerate the run folder with `shakerdeck generate`"
        )
    return cur


def _int(data: Mapping[str, Any], path: str, source: str) -> int | None:
    value = _typed(data, path, _NUMBER, source, "an integer")
    if value is not None and value != int(value):
        raise UserError(
            f"{_where(source, path)} is {value!r}, not an integer: regenerate the run folder with `shakerdeck generate`"
        )
    return None if value is None else int(value)


def _float(data: Mapping[str, Any], path: str, source: str) -> float | None:
    value = _typed(data, path, _NUMBER, source, "a number")
    return None if value is None else float(value)


def _str(data: Mapping[str, Any], path: str, source: str) -> str | None:
    return _typed(data, path, str, source, "a string")


def _block(data: Mapping[str, Any], path: str, source: str) -> dict[str, Any] | None:
    return _typed(data, path, dict, source, "an object")


def _ints(data: Mapping[str, Any], path: str, source: str) -> tuple[int, ...] | None:
    value = _typed(data, path, list, source, "a list of integers")
    if value is None:
        return None
    if not all(isinstance(v, int) and not isinstance(v, bool) for v in value):
        raise UserError(
            f"{_where(source, path)} is {value!r}, not a list of integers: regenerate the run folder "
            "with `shakerdeck generate`"
        )
    return tuple(value)


@dataclass(frozen=True)
class Phases:
    """``phases``: the step counts of settling, transient and averaging (steps of the deck's time step)."""

    settle_steps: int | None = None
    transient_cycles: int | None = None
    average_cycles: int | None = None
    shake_start_step: int | None = None
    transient_steps: int | None = None
    average_steps: int | None = None
    average_start_step: int | None = None
    steps_per_cycle: int | None = None


@dataclass(frozen=True)
class DriveBlock:
    """``drive``: x(t) = A sin(2π f (t − t₀)) along ``axis``, t₀ at ``phase_origin_step`` (cm, Hz, s)."""

    amplitude: float | None = None
    frequency: float | None = None
    period: float | None = None
    axis: str | None = None
    phase_origin_step: int | None = None


@dataclass(frozen=True)
class DumpBlock:
    """``dump`` (the analysis dump) or ``movie_dump``: file, interval, columns, group, frames."""

    file: str | None = None
    every_steps: int | None = None
    columns: tuple[str, ...] | None = None
    group: str | None = None
    frames: int | None = None


@dataclass(frozen=True)
class Types:
    """``types``: the LAMMPS atom types of the grains and of the wall particles."""

    grain: tuple[int, ...] | None = None
    wall: tuple[int, ...] | None = None


@dataclass(frozen=True)
class Container:
    """``container``: width, wall height (cm), counts, and the inner faces (``left``, ``right``, ``bottom``,
    ``lid``; ``front``, ``back`` for a 3D slab with plates)."""

    width: float | None = None
    wall_height: float | None = None
    n_grains: int | None = None
    n_wall_particles: int | None = None
    inner_faces: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Files:
    """``files``: the deck and the initial data file, relative to the run folder."""

    deck: str | None = None
    data: str | None = None


def _dump_block(data: Mapping[str, Any], key: str, source: str) -> DumpBlock | None:
    if _block(data, key, source) is None:
        return None
    columns = _typed(data, f"{key}.columns", list, source, "a list of column names")
    return DumpBlock(
        file=_str(data, f"{key}.file", source),
        every_steps=_int(data, f"{key}.every_steps", source),
        columns=tuple(str(c) for c in columns) if columns is not None else None,
        group=_str(data, f"{key}.group", source),
        frames=_int(data, f"{key}.frames", source),
    )


def _section(block: Any, key: str) -> dict[str, Any]:
    value = block.get(key) if isinstance(block, Mapping) else None
    return value if isinstance(value, dict) else {}


def _present(*parts: Mapping[str, Any], nullable: tuple[str, ...] = ()) -> dict[str, Any]:
    """``parts`` merged in order (the first value of a key wins), without ``None`` values (a key the file
    lacks stays absent) except for the ``nullable`` keys, whose ``null`` is a value (``walls.flat``)."""
    out: dict[str, Any] = {}
    for part in parts:
        for k, v in part.items():
            if (v is not None or k in nullable) and k not in out:
                out[k] = v
    return out


#: schema 1's ``physics`` block, key by key, and where schema 2 holds each value (the spec's section, or derived)
PHYSICS_HOMES = (
    ("y_reduced", "material"),
    ("B", "derived"),
    ("gamma_n", "material"),
    ("gamma_s", "material"),
    ("mu", "material"),
    ("limit_damping", "material"),
    ("wall_mass", "material"),
    ("mass_model", "system"),
    ("density", "system"),
    ("gravity", "system"),
    ("dimension", "system"),
    ("amplitude", "drive"),
    ("frequency", "drive"),
    ("rotation", "material"),
    ("torque", "material"),
)


#: the numbers of a schema-2 file that the typed sections read (through :func:`layout1`), checked at their home
_HOME_NUMBERS = (
    "derived.timestep",
    "derived.period",
    "derived.wall_height",
    "derived.bed_height_estimate",
    "derived.depth",
    "derived.B",
    "spec.drive.amplitude",
    "spec.drive.frequency",
    "spec.system.width",
    "spec.material.gamma_n",
)
_HOME_INTEGERS = (
    "derived.settle_steps",
    "derived.shake_start_step",
    "derived.transient_steps",
    "derived.average_steps",
    "derived.average_start_step",
    "derived.steps_per_cycle",
    "derived.dump_every_steps",
    "derived.n_dump_frames",
    "derived.restart_every_steps",
    "derived.n_grains_slab",
    "spec.run.transient_cycles",
    "spec.run.average_cycles",
    "spec.system.dimension",
    "spec.system.n_grains",
)


def layout1(data: Mapping[str, Any]) -> dict[str, Any]:
    """A schema-2 manifest object in schema 1's shape: the file's keys, plus the blocks schema 1 also held,
    rebuilt (in schema 1's key order) from the one home of each value, the resolved spec or ``derived``.

    Schema 1 wrote ``physics`` = the spec's material, system and drive inputs with ``derived.B``; ``drive``
    = the spec's amplitude and frequency, ``derived.period`` and the phase origin ``derived.shake_start_step``;
    ``timestep`` = ``derived.timestep``; ``phases`` = the phase steps of ``derived`` with the spec's cycle
    counts; ``dimension``; ``container`` width, wall height, grain count and inner faces; ``walls`` and ``slab``
    with the spec's ``[walls]`` keys, ``derived.wall_height``, ``derived.bed_height_estimate`` and
    ``derived.depth``; the intervals of ``dump`` and ``restart``; ``shakerdeck_version``.
    """
    out = {k: v for k, v in data.items() if k != "manifest_schema"}
    spec, d = _section(data, "spec"), _section(data, "derived")
    system, material = _section(spec, "system"), _section(spec, "material")
    drive, run, walls = _section(spec, "drive"), _section(spec, "run"), _section(spec, "walls")
    versions = _section(data, "versions")
    if "shakerdeck" in versions:
        out["shakerdeck_version"] = versions["shakerdeck"]
    homes = {"material": material, "system": system, "drive": drive, "derived": d}
    out["physics"] = _present({key: homes[home].get(key) for key, home in PHYSICS_HOMES})
    out["drive"] = _present(
        {"amplitude": drive.get("amplitude"), "frequency": drive.get("frequency"), "period": d.get("period")},
        _section(data, "drive"),
        {"phase_origin_step": d.get("shake_start_step")},
    )
    if "dimension" in system:
        out["dimension"] = system["dimension"]
    if "timestep" in d:
        out["timestep"] = d["timestep"]
    out["phases"] = _present(
        {
            "settle_steps": d.get("settle_steps"),
            "transient_cycles": run.get("transient_cycles"),
            "average_cycles": run.get("average_cycles"),
            "shake_start_step": d.get("shake_start_step"),
            "transient_steps": d.get("transient_steps"),
            "average_steps": d.get("average_steps"),
            "average_start_step": d.get("average_start_step"),
            "steps_per_cycle": d.get("steps_per_cycle"),
        }
    )
    width, height, depth = system.get("width"), d.get("wall_height"), d.get("depth")
    faces = _present({"left": 0.0, "right": width, "bottom": 0.0, "lid": height})
    if system.get("dimension") == 3 and walls.get("front") != "periodic" and depth is not None:
        faces.update(front=0.0, back=depth)
    out["container"] = _present(
        {"width": width, "wall_height": height, "n_grains": d.get("n_grains_slab", system.get("n_grains"))},
        _section(data, "container"),
        {"inner_faces": faces},
    )
    if isinstance(data.get("walls"), dict):
        w = data["walls"]
        out["walls"] = _present(
            {
                "side": walls.get("side"),
                "bottom": walls.get("bottom"),
                "side_radius": walls.get("side_radius"),
                "bottom_radius": walls.get("bottom_radius"),
                "side_radius_range": w.get("side_radius_range"),
                "bottom_radius_range": w.get("bottom_radius_range"),
                "upper": walls.get("upper"),
                "height": height,
                "rough_height": w.get("rough_height"),
            },
            {"flat": w["flat"]} if "flat" in w else {},
            {"bed_height": d.get("bed_height_estimate")},
            w,
            nullable=("flat",),
        )
    if isinstance(data.get("slab"), dict):
        sl = data["slab"]
        out["slab"] = _present(
            {"depth": depth, "depth_diameters": sl.get("depth_diameters"), "front": walls.get("front")},
            {k: v for k, v in sl.items() if k != "cost_ratio"},
            {"n_grains_per": system.get("n_grains_per")},
            sl,
        )
    if isinstance(data.get("dump"), dict):
        dump = data["dump"]
        out["dump"] = _present(
            {"file": dump.get("file"), "every_steps": d.get("dump_every_steps")},
            dump,
            {"frames": d.get("n_dump_frames")},
        )
    if isinstance(data.get("restart"), dict):
        out["restart"] = _present(data["restart"], {"every_steps": d.get("restart_every_steps")})
    return out


@dataclass(frozen=True)
class Manifest(Mapping[str, Any]):
    """A run folder's manifest: typed sections, one accessor per fact, the file's object kept as read.

    ``path`` is the file it was read from (``None`` for one built in memory or for a folder without one:
    then :attr:`present` is false and every field is ``None``). ``raw`` is the file's object, ``view`` the
    same in schema 1's shape (:func:`layout1`; ``raw`` itself for a schema-1 file), which the sections are
    read from. ``schema`` is the file's layout (1 without ``manifest_schema``).
    """

    raw: Mapping[str, Any] = field(default_factory=dict, repr=False)
    view: Mapping[str, Any] = field(default_factory=dict, repr=False)
    path: Path | None = None
    present: bool = True
    schema: int = SCHEMA_VERSION
    shakerdeck_version: str | None = None
    created: str | None = None
    seed: int | None = None
    walls_seed: int | None = None
    engine: str | None = None
    model: str | None = None
    template: str | None = None
    template_hash: str | None = None
    spec: dict[str, Any] | None = None
    derived: dict[str, Any] | None = None
    physics: dict[str, Any] | None = None
    walls: dict[str, Any] | None = None
    slab: dict[str, Any] | None = None
    versions: dict[str, Any] | None = None
    drive: DriveBlock | None = None
    phases: Phases | None = None
    dump: DumpBlock | None = None
    movie_dump: DumpBlock | None = None
    types: Types | None = None
    container: Container | None = None
    files: Files = field(default_factory=Files)
    recorded_timestep: float | None = None

    def __post_init__(self) -> None:
        if not self.view and self.raw:  # built in memory from a schema-1 object
            object.__setattr__(self, "view", self.raw)

    # -- reading and writing -------------------------------------------------------------------------------

    @classmethod
    def from_json(cls, data: Any, *, source: str = MANIFEST_FILE, path: Path | None = None) -> Manifest:
        """The manifest of the JSON object ``data`` (as ``json.loads`` gives it); a one-line UserError for a
        field of the wrong type or a newer layout."""
        if not isinstance(data, dict):
            raise UserError(f"{source} is not a JSON object; regenerate the run directory")
        schema = _int(data, "manifest_schema", source) or 1
        if schema > SCHEMA_VERSION:
            raise UserError(
                f"{source} has manifest_schema {schema}, newer than this shakerdeck reads "
                f"({SCHEMA_VERSION}): update shakerdeck"
            )
        for block in ("spec", "derived", "drive", "container", "walls", "slab", "dump", "restart", "versions"):
            _block(data, block, source)  # the blocks layout1() rebuilds from: objects, or a one-line error
        if schema >= 2:  # the homes layout1() copies from: checked where the file holds them, by their path
            for key in _HOME_NUMBERS:
                _float(data, key, source)
            for key in _HOME_INTEGERS:
                _int(data, key, source)
        raw, data = data, (layout1(data) if schema >= 2 else data)
        s = source
        phases = None
        if _block(data, "phases", s) is not None:
            phases = Phases(**{k: _int(data, f"phases.{k}", s) for k in Phases.__dataclass_fields__})
        drive = None
        if _block(data, "drive", s) is not None:
            drive = DriveBlock(
                amplitude=_float(data, "drive.amplitude", s),
                frequency=_float(data, "drive.frequency", s),
                period=_float(data, "drive.period", s),
                axis=_str(data, "drive.axis", s),
                phase_origin_step=_int(data, "drive.phase_origin_step", s),
            )
        types = None
        if _block(data, "types", s) is not None:
            types = Types(grain=_ints(data, "types.grain", s), wall=_ints(data, "types.wall", s))
        container = None
        if _block(data, "container", s) is not None:
            faces = _block(data, "container.inner_faces", s) or {}
            container = Container(
                width=_float(data, "container.width", s),
                wall_height=_float(data, "container.wall_height", s),
                n_grains=_int(data, "container.n_grains", s),
                n_wall_particles=_int(data, "container.n_wall_particles", s),
                inner_faces={
                    k: float(_float(data, f"container.inner_faces.{k}", s) or 0.0)
                    for k, v in faces.items()
                    if v is not None
                },
            )
        _block(data, "files", s)
        _int(data, "dimension", s)
        return cls(
            raw=raw,
            view=data,
            path=path,
            schema=schema,
            shakerdeck_version=_str(data, "shakerdeck_version", s),
            created=_str(data, "created", s),
            seed=_int(data, "seed", s),
            walls_seed=_int(data, "walls_seed", s),
            engine=_str(data, "engine", s),
            model=_str(data, "model", s),
            template=_str(data, "template", s),
            template_hash=_str(data, "template_hash", s),
            spec=_block(data, "spec", s),
            derived=_block(data, "derived", s),
            physics=_block(data, "physics", s),
            walls=_block(data, "walls", s),
            slab=_block(data, "slab", s),
            versions=_block(data, "versions", s),
            drive=drive,
            phases=phases,
            dump=_dump_block(data, "dump", s),
            movie_dump=_dump_block(data, "movie_dump", s),
            types=types,
            container=container,
            files=Files(deck=_str(data, "files.deck", s), data=_str(data, "files.data", s)),
            recorded_timestep=_float(data, "timestep", s)
            if "timestep" in data
            else _float(data, "derived.timestep", s),
        )

    @classmethod
    def read(cls, rundir: str | os.PathLike[str], *, missing: str | None = None) -> Manifest:
        """The manifest of ``rundir``.

        Parameters
        ----------
        missing
            What to tell the user when there is no manifest; ``None`` gives an empty manifest instead
            (:attr:`present` false: for decks that may stand alone).

        Raises
        ------
        UserError
            The manifest is missing (and ``missing`` is given), is not valid JSON, or has a field of the
            wrong type.
        """
        path = Path(rundir) / MANIFEST_FILE
        if not path.is_file():
            if missing is None:
                return cls(present=False)
            raise UserError(f"{path} not found: {missing}")
        try:
            data = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise UserError(f"{path} is not a readable JSON manifest ({exc}); regenerate the run directory") from exc
        if not isinstance(data, dict):
            raise UserError(f"{path} is not a JSON object; regenerate the run directory")
        return cls.from_json(data, source=str(path), path=path)

    def to_json(self) -> dict[str, Any]:
        """The JSON object, exactly as read (or as ``generate`` wrote it)."""
        return json.loads(json.dumps(self.raw))

    def as_layout1(self) -> dict[str, Any]:
        """A copy of the manifest in schema 1's shape (:func:`layout1`), for tools and tests that compare
        layouts."""
        return json.loads(json.dumps(self.view))

    # -- the mapping of the top-level keys (read only) -------------------------------------------------------

    def __getitem__(self, key: str) -> Any:
        return self.raw[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.raw)

    def __len__(self) -> int:
        return len(self.raw)

    def __bool__(self) -> bool:
        return bool(self.raw)

    # -- the facts stored in more than one place: one accessor each ------------------------------------------

    def _spec_value(self, section: str, key: str) -> Any:
        return ((self.spec or {}).get(section) or {}).get(key)

    @property
    def gamma_n(self) -> float | None:
        """γ_n (g/(cm s √cm)): the recorded spec's ``material.gamma_n`` (schema 1: ``physics.gamma_n``, else
        the spec's)."""
        value = (self.physics or {}).get("gamma_n")
        if value is None:
            value = self._spec_value("material", "gamma_n")
        return float(value) if value is not None else None

    @property
    def timestep(self) -> float | None:
        """The deck's time step (s): ``derived.timestep`` (schema 1: ``timestep``, else ``derived.timestep``)."""
        return self.recorded_timestep

    @property
    def dimension(self) -> int | None:
        """2 or 3: the recorded spec's ``system.dimension`` (schema 1: ``physics.dimension``, else
        ``dimension``, else the spec's)."""
        for value in (
            (self.physics or {}).get("dimension"),
            self.view.get("dimension"),
            self._spec_value("system", "dimension"),
        ):
            if isinstance(value, _NUMBER) and not isinstance(value, bool):
                return int(value)
        return None

    @property
    def bed_height(self) -> float | None:
        """The estimated settled bed height (cm): ``derived.bed_height_estimate`` (schema 1 also
        ``walls.bed_height``)."""
        value = (self.walls or {}).get("bed_height")
        if value is None:
            value = self.derived_value("bed_height_estimate")
        return float(value) if isinstance(value, _NUMBER) else None

    @property
    def depth(self) -> float | None:
        """A 3D slab's depth D (cm): ``derived.depth`` (schema 1: ``slab.depth``); ``None`` in 2D."""
        value = (self.slab or {}).get("depth") if self.dimension == 3 else None
        return float(value) if isinstance(value, _NUMBER) and not isinstance(value, bool) else None

    @property
    def slab_front(self) -> str | None:
        """A 3D slab's ``walls.front`` (``rough``, ``smooth``, ``periodic``); ``None`` in 2D."""
        value = (self.slab or {}).get("front") if self.dimension == 3 else None
        return str(value) if value is not None else None

    def provenance(self) -> dict[str, Any]:
        """The run's identity as the analysis records it (``pattern.json``, ``fields.nc``): version, creation,
        seed, engine, model, versions, template hash and the ``physics``, ``phases`` and ``drive`` blocks, in
        schema 1's shape whatever the file's layout (so an analysis output does not depend on it)."""
        return {
            k: self.view.get(k)
            for k in (
                "shakerdeck_version",
                "created",
                "seed",
                "engine",
                "model",
                "versions",
                "template_hash",
                "physics",
                "phases",
                "drive",
            )
        }

    @property
    def steps_per_cycle(self) -> int | None:
        """Steps per drive cycle: ``phases.steps_per_cycle``, else ``derived.steps_per_cycle``."""
        value = self.phases.steps_per_cycle if self.phases is not None else None
        if value is None:
            value = (self.derived or {}).get("steps_per_cycle")
        return int(value) if isinstance(value, _NUMBER) and value else None

    @property
    def width(self) -> float | None:
        """The container's width (cm): ``container.width``, else the recorded spec's ``system.width``."""
        value = self.container.width if self.container is not None else None
        if value is None:
            value = self._spec_value("system", "width")
        return float(value) if value is not None else None

    @property
    def deck_file(self) -> str | None:
        """The deck's file name (``files.deck``)."""
        return self.files.deck

    @property
    def data_file(self) -> str:
        """The initial data file's name (``files.data``, default ``initial.data``)."""
        return self.files.data or "initial.data"

    def derived_value(self, key: str) -> Any:
        """``derived[key]`` (``None`` if absent)."""
        return (self.derived or {}).get(key)

    def spec_value(self, section: str, key: str) -> Any:
        """The recorded spec's ``[section] key`` (``None`` if absent)."""
        return self._spec_value(section, key)

    def recorded_spec(self) -> Spec:
        """The resolved spec the manifest records, read with today's schema (legacy values for fields added
        since: :func:`shakerdeck.specification.schema.recorded_spec`)."""
        from shakerdeck.specification.schema import recorded_spec

        if self.spec is None:
            raise UserError(f"{self.path or MANIFEST_FILE} records no spec (not written by shakerdeck generate)")
        return recorded_spec(self.spec, source=str(self.path or MANIFEST_FILE))

    def need(self, path: str, *, what: str = "the run folder") -> Any:
        """The value at the dotted ``path`` of the manifest in schema 1's shape (:attr:`view`: every path of
        either layout); a one-line UserError if it is missing."""
        cur: Any = self.view
        for key in path.split("."):
            if not isinstance(cur, Mapping) or key not in cur:
                raise UserError(f"manifest.json has no `{path}`: regenerate {what} with `shakerdeck generate`")
            cur = cur[key]
        return cur


def read_manifest(rundir: str | os.PathLike[str], *, missing: str | None = None) -> dict[str, Any]:
    """The file's JSON object as a new dict (checked by :meth:`Manifest.read`; ``{}`` without a manifest and
    without ``missing``), for tools that edit a manifest. The stages read :class:`Manifest` instead."""
    return Manifest.read(rundir, missing=missing).to_json()
