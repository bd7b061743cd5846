"""A run directory's ``manifest.json`` (written once, by ``generate``) as one typed object, :class:`Manifest`.

Every reader of a manifest goes through :meth:`Manifest.read` (or :meth:`Manifest.from_json`): the blocks the
stages use are typed sections (:class:`Phases`, :class:`DriveBlock`, :class:`DumpBlock`, :class:`Types`,
:class:`Container`, :class:`Files`) and the facts stored in more than one place have one accessor each, with the
older layouts that committed folders use as fallbacks (:attr:`Manifest.gamma_n`, :attr:`Manifest.timestep`,
:attr:`Manifest.steps_per_cycle`, :meth:`Manifest.recorded_spec`). A field of the wrong type is a one-line
:class:`~shakerdeck.errors.UserError` naming it; a missing one is ``None`` (stand-alone decks, stand-in runs and
older folders lack some), and :meth:`Manifest.need` turns a missing one into a one-line error where a stage
cannot go on without it.

The file's text is kept as read: :meth:`Manifest.to_json` gives back exactly the object that was read (unknown
keys included), so reading and writing a manifest never changes it. A manifest is also a read-only mapping of
its top-level keys, for the code (lint's facts, the consistency checks) that hands the whole object on.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shakerdeck.errors import UserError

if TYPE_CHECKING:
    from shakerdeck.spec.schema import Spec

MANIFEST_FILE = "manifest.json"
SCHEMA_VERSION = 1
"""The manifest layout this code reads and ``generate`` writes. Files without ``manifest_schema`` are layout 1
(every manifest written so far, with the older keys read as fallbacks); a newer one is refused."""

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
        raise UserError(f"{_where(source, path)} is {cur!r}, not {what}: regenerate the run folder with "
                        "`shakerdeck generate`")
    return cur


def _int(data: Mapping[str, Any], path: str, source: str) -> int | None:
    value = _typed(data, path, _NUMBER, source, "an integer")
    if value is not None and value != int(value):
        raise UserError(f"{_where(source, path)} is {value!r}, not an integer: regenerate the run folder with "
                        "`shakerdeck generate`")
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
        raise UserError(f"{_where(source, path)} is {value!r}, not a list of integers: regenerate the run folder "
                        "with `shakerdeck generate`")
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
    return DumpBlock(file=_str(data, f"{key}.file", source), every_steps=_int(data, f"{key}.every_steps", source),
                     columns=tuple(str(c) for c in columns) if columns is not None else None,
                     group=_str(data, f"{key}.group", source), frames=_int(data, f"{key}.frames", source))


@dataclass(frozen=True)
class Manifest(Mapping[str, Any]):
    """A run folder's manifest: typed sections, one accessor per fact, the file's object kept as read.

    ``path`` is the file it was read from (``None`` for one built in memory or for a folder without one:
    then :attr:`present` is false and every field is ``None``).
    """

    raw: Mapping[str, Any] = field(default_factory=dict, repr=False)
    path: Path | None = None
    present: bool = True
    schema: int = SCHEMA_VERSION
    shakerdeck_version: str | None = None
    created: str | None = None
    seed: int | None = None
    walls_seed: int | None = None
    engine: str | None = None
    model: str | None = None
    dimension: int | None = None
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

    # -- reading and writing -------------------------------------------------------------------------------

    @classmethod
    def from_json(cls, data: Any, *, source: str = MANIFEST_FILE, path: Path | None = None) -> Manifest:
        """The manifest of the JSON object ``data`` (as ``json.loads`` gives it); a one-line UserError for a
        field of the wrong type or a newer layout."""
        if not isinstance(data, dict):
            raise UserError(f"{source} is not a JSON object; regenerate the run directory")
        schema = _int(data, "manifest_schema", source) or SCHEMA_VERSION
        if schema > SCHEMA_VERSION:
            raise UserError(f"{source} has manifest_schema {schema}, newer than this shakerdeck reads "
                            f"({SCHEMA_VERSION}): update shakerdeck")
        s = source
        phases = None
        if _block(data, "phases", s) is not None:
            phases = Phases(**{k: _int(data, f"phases.{k}", s) for k in Phases.__dataclass_fields__})
        drive = None
        if _block(data, "drive", s) is not None:
            drive = DriveBlock(amplitude=_float(data, "drive.amplitude", s),
                               frequency=_float(data, "drive.frequency", s),
                               period=_float(data, "drive.period", s), axis=_str(data, "drive.axis", s),
                               phase_origin_step=_int(data, "drive.phase_origin_step", s))
        types = None
        if _block(data, "types", s) is not None:
            types = Types(grain=_ints(data, "types.grain", s), wall=_ints(data, "types.wall", s))
        container = None
        if _block(data, "container", s) is not None:
            faces = _block(data, "container.inner_faces", s) or {}
            container = Container(width=_float(data, "container.width", s),
                                  wall_height=_float(data, "container.wall_height", s),
                                  n_grains=_int(data, "container.n_grains", s),
                                  n_wall_particles=_int(data, "container.n_wall_particles", s),
                                  inner_faces={k: float(_float(data, f"container.inner_faces.{k}", s) or 0.0)
                                               for k, v in faces.items() if v is not None})
        _block(data, "files", s)
        return cls(
            raw=data, path=path, schema=schema,
            shakerdeck_version=_str(data, "shakerdeck_version", s), created=_str(data, "created", s),
            seed=_int(data, "seed", s), walls_seed=_int(data, "walls_seed", s), engine=_str(data, "engine", s),
            model=_str(data, "model", s), dimension=_int(data, "dimension", s), template=_str(data, "template", s),
            template_hash=_str(data, "template_hash", s), spec=_block(data, "spec", s),
            derived=_block(data, "derived", s), physics=_block(data, "physics", s), walls=_block(data, "walls", s),
            slab=_block(data, "slab", s),
            versions=_block(data, "versions", s), drive=drive, phases=phases,
            dump=_dump_block(data, "dump", s), movie_dump=_dump_block(data, "movie_dump", s), types=types,
            container=container, files=Files(deck=_str(data, "files.deck", s), data=_str(data, "files.data", s)),
            recorded_timestep=_float(data, "timestep", s) if "timestep" in data
            else _float(data, "derived.timestep", s))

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
        """γ_n (g/(cm s √cm)): ``physics.gamma_n``, else the recorded spec's ``material.gamma_n``."""
        value = (self.physics or {}).get("gamma_n")
        if value is None:
            value = self._spec_value("material", "gamma_n")
        return float(value) if value is not None else None

    @property
    def timestep(self) -> float | None:
        """The deck's time step (s): ``timestep``, else (older layouts) ``derived.timestep``."""
        return self.recorded_timestep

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
        since: :func:`shakerdeck.spec.schema.recorded_spec`)."""
        from shakerdeck.spec.schema import recorded_spec

        if self.spec is None:
            raise UserError(f"{self.path or MANIFEST_FILE} records no spec (not written by shakerdeck generate)")
        return recorded_spec(self.spec, source=str(self.path or MANIFEST_FILE))

    def need(self, path: str, *, what: str = "the run folder") -> Any:
        """The value at the dotted ``path`` of the file's object; a one-line UserError if it is missing."""
        cur: Any = self.raw
        for key in path.split("."):
            if not isinstance(cur, Mapping) or key not in cur:
                raise UserError(f"manifest.json has no `{path}`: regenerate {what} with `shakerdeck generate`")
            cur = cur[key]
        return cur


def read_manifest(rundir: str | os.PathLike[str], *, missing: str | None = None) -> dict[str, Any]:
    """The file's JSON object as a new dict (checked by :meth:`Manifest.read`; ``{}`` without a manifest and
    without ``missing``), for tools that edit a manifest. The stages read :class:`Manifest` instead."""
    return Manifest.read(rundir, missing=missing).to_json()
