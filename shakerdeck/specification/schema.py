"""The spec of a shaken box: TOML schema, defaults, validation, overrides (cgs units).

Sections and fields (unit, default). Defaults are the paper's values (Salueña & Pöschel 1999) where it gives
one; unknown sections or keys are errors.

``[system]``
    ``n_grains`` (–, 1000), ``dimension`` (–, 2 or 3: a slab between front and back plates, see below),
    ``width`` L (cm, 100),
    ``radius_min`` / ``radius_max`` (cm, 0.6 / 1.4; radii uniform in between), ``density`` (g/cm³, 2),
    ``mass_model`` ("sphere": m = 4/3 π r³ ρ, or "disc": m = π r² ρ), ``gravity`` (cm/s², 981),
    ``wall_height`` ("auto" or cm: height H of the container, closed by a lid at y = H; "auto" = 25 × the
    estimated settled bed height, the paper's "infinite height").
    3D only (refused in 2D; each 2D-only value is refused in 3D): ``depth`` D (cm, "auto" = 3 mean grain
    diameters, 6 r̄; the inner distance of the front and back plates, or the period along z), ``n_grains_per``
    ("slab": ``n_grains`` is the slab's grain count; "cross_section": ``n_grains`` counts the grains of the
    2D cross-section, and the slab holds as many as give the same settled bed height,
    :func:`shakerdeck.specification.sizes.slab_grains`: N₃ = N₂ · (φ₃/φ₂) · D · π⟨r²⟩ / (4/3 π⟨r³⟩)).
``[material]``
    ``y_reduced`` Y/(1-ν²) (dyn/cm², 1e8), ``gamma_n`` γ_n = B·Y/(1-ν²) (dyn·s/cm², 1e4) *or* ``B`` (s) — not
    both —, ``gamma_s`` (1/s, 1e3), ``mu`` (–, 0.5), ``limit_damping`` (bool, false: eq. (1) literal, the
    normal force may turn attractive at the end of a contact), ``wall_mass`` ("infinite": m_eff of a
    grain-wall contact is the grain's mass, or "own"), ``radius_classes`` (–, 8: number of radius classes on
    which the stock LAMMPS and LIGGGHTS approximations set per-type-pair coefficients), ``rotation`` (bool,
    true: grains spin under the contact torques; false: ω stays 0, torques are ignored), ``torque``
    ("physical": R_i n × F_S on i and R_j n × F_S on j, the same sign; "paper": a DIAGNOSTIC only, the
    torques as the paper prints them, M_i = F R_i, M_j = −F R_j, the sphere of the higher atom id getting
    the opposite sign — it anti-damps that sphere's spin and depends on pair order).
``[walls]``
    ``side`` / ``bottom`` ("rough": attached particles; "smooth": no wall particles there, a flat wall of
    the same contact law at the inner face x = 0 and x = L at every height / y = 0, moving with the drive),
    ``side_radius`` / ``bottom_radius`` ("grains": wall particle radii uniform in [radius_min, radius_max],
    the paper's; or one radius in cm for every particle of that wall — smaller is smoother, larger rougher;
    the side radius also serves the lid and its corners, the bottom radius the bottom corners),
    ``upper`` ("smooth" or "particles": what lines the side walls above ``rough_height`` and forms the lid —
    flat walls moving with the drive under the same contact law (``fix wall/hertz/viscoelastic`` of the
    plugin: R_eff = R_i, m_eff = m_i), or attached particles all the way up, the first round's container;
    ``side = "smooth"`` needs ``"smooth"``), ``rough_height`` ("auto" or cm: top of the rough particle side
    walls; "auto" = 3.5 settled bed heights, at least the initial fill height + 10 r_max, with
    ``upper = "smooth"``; the whole wall height with ``upper = "particles"``; none with ``side = "smooth"``),
    ``seed`` ("run" or an integer ≥ 1: the random seed of the wall and floor particles' radii, so that the
    floor's quenched disorder and the grains' trajectory can be varied apart; "run" = the run's seed, which
    draws exactly the walls every run folder had before this field existed).
    3D only: ``front`` ("rough": attached particles of the side walls' radii on the front and back plates
    z = 0 and z = D; "smooth": flat plates of the same contact law, ``zplane`` of the plugin's flat walls (the
    stock LAMMPS deck: a moving region's faces, the stock law; the LIGGGHTS deck: two moving STL meshes);
    "periodic": no plates, z periodic with period D).
``[drive]``
    ``amplitude`` A (cm, 4), ``frequency`` f (Hz, 10); x_wall(t) = A sin(2π f t) along x.
``[run]``
    ``timestep`` ("auto" ≈ t_c/25, lowered where the damping terms need it, see
    :mod:`shakerdeck.specification.derived`; or s: an explicit one larger than t_c/20 or than the damping's stability
    limit is an error unless ``force_timestep = true``), ``force_timestep`` (bool, false), ``reference_substeps``
    ("auto" or an integer ≥ 1: Gear steps of the reference engine per deck step; "auto" keeps a bed of grains
    with six contacts each inside the Gear integrator's stability limit, see :mod:`shakerdeck.specification.derived`;
    LAMMPS ignores it), ``settle_time``
    (s, 1.0; rounded up to whole drive periods), ``transient_cycles`` (–, 20), ``average_cycles`` (–, 200),
    ``snapshots_per_cycle`` (–, 2: phases 0 and π; must be even), ``restart_every_cycles`` (–, 10), ``seed``
    (–, 1), ``movie_every`` (s, 0: none; else an extra dump of all atoms, grains and wall particles, every
    that many seconds, rounded to whole steps, during the averaged cycles, for ``shakerdeck movie``; about
    a twentieth of the drive period gives a smooth movie; the analysis dump is not touched), ``integrator``
    ("fused" or "stock": the exact deck's per-step fixes), ``dump_format`` ("binary": the averaging dump is
    LAMMPS's binary ``dump custom``, ``dumps/dump.avg.bin``, every value a double; or "text":
    ``dumps/dump.avg.txt``, values as ``%.10g``; LIGGGHTS decks always write text, its binary layout predating
    the one shakerdeck reads; run folders generated before the field existed hold text).

In the resolved spec (:meth:`Spec.to_dict`) the damping is always given as ``gamma_n``; ``B`` is derived.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import os
import tomllib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shakerdeck.errors import UserError
from shakerdeck.fileio import write_text_atomic

AUTO = "auto"
GRAINS = "grains"  # walls.side_radius / bottom_radius: the grains' radius distribution
RUN_SEED = "run"  # walls.seed: the run's seed (spec.run.seed, or generate's --seed)


def _meta(
    unit: str,
    doc: str,
    check: Callable[[Any], str | None] | None = None,
    choices: tuple[str, ...] | None = None,
    auto: bool | str = False,
    bare: bool = True,
    legacy: Any = None,
) -> dict[str, Any]:
    """Field metadata; ``auto`` = True lets the field be "auto", a string lets it be that word instead;
    ``bare`` = False: an override names it by its dotted path only (its leaf name belongs to another field);
    ``legacy``: the value a run folder recorded before the field existed ran with, where the default is another
    (:func:`recorded_spec`)."""
    return {
        "unit": unit,
        "doc": doc,
        "check": check,
        "choices": choices,
        "auto": AUTO if auto is True else (auto or None),
        "bare": bare,
        "legacy": legacy,
    }


def _positive(v: Any) -> str | None:
    return None if v > 0 else "must be > 0"


def _non_negative(v: Any) -> str | None:
    return None if v >= 0 else "must be >= 0"


def _at_least_one(v: Any) -> str | None:
    return None if v >= 1 else "must be >= 1"


@dataclass(frozen=True)
class SystemSpec:
    """Container and grains."""

    n_grains: int = field(default=1000, metadata=_meta("", "number of grains", _at_least_one))
    dimension: int = field(
        default=2,
        metadata=_meta(
            "",
            "spatial dimension: 2, or 3 (a slab of depth D between front and back plates)",
            lambda v: None if v in (2, 3) else "must be 2 or 3",
        ),
    )
    width: float = field(default=100.0, metadata=_meta("cm", "inner width L of the container", _positive))
    radius_min: float = field(default=0.6, metadata=_meta("cm", "smallest grain radius", _positive))
    radius_max: float = field(default=1.4, metadata=_meta("cm", "largest grain radius", _positive))
    density: float = field(default=2.0, metadata=_meta("g/cm^3", "material density", _positive))
    mass_model: str = field(
        default="sphere",
        metadata=_meta("", "grain mass: sphere 4/3 pi r^3 rho or disc pi r^2 rho", choices=("sphere", "disc")),
    )
    gravity: float = field(default=981.0, metadata=_meta("cm/s^2", "gravitational acceleration", _positive))
    wall_height: float | str = field(
        default=AUTO,
        metadata=_meta(
            "cm", "container height H (lid at y = H); 'auto' = 25 settled bed heights", _positive, auto=True
        ),
    )
    depth: float | str | None = field(
        default=None,
        metadata=_meta(
            "cm",
            "3D only: inner depth D of the slab (front to back plate, or the z period); 'auto' = 3 mean "
            "grain diameters",
            _positive,
            auto=True,
        ),
    )
    n_grains_per: str | None = field(
        default=None,
        metadata=_meta(
            "",
            "3D only: n_grains counts the grains of the slab, or of the 2D cross-section (the slab then holds "
            "as many as keep the 2D settled bed height)",
            choices=("slab", "cross_section"),
        ),
    )


THREE_D_ONLY: dict[str, tuple[str, Any]] = {
    "system.depth": ("depth", AUTO),
    "system.n_grains_per": ("n_grains_per", "slab"),
    "walls.front": ("front", "rough"),
}
"""The fields a 2D spec must not give: dotted path -> (field, the value a 3D spec without it takes). They default
to None, are dropped from a 2D spec's :meth:`Spec.to_dict` (so every 2D manifest and spec hash is as before) and
are filled in 3D."""


@dataclass(frozen=True)
class WallsSpec:
    """Container walls: rough walls of attached particles, and what continues them above ``rough_height``."""

    side: str = field(
        default="rough",
        metadata=_meta(
            "",
            "side walls: rough (attached particles) or smooth (flat walls at x = 0 and x = L, every height)",
            choices=("rough", "smooth"),
        ),
    )
    bottom: str = field(
        default="rough",
        metadata=_meta(
            "", "bottom: rough (attached particles) or smooth (a flat floor at y = 0)", choices=("rough", "smooth")
        ),
    )
    side_radius: float | str = field(
        default=GRAINS,
        metadata=_meta(
            "cm",
            "radius of the side wall (and lid) particles: 'grains' = uniform in [radius_min, radius_max]",
            _positive,
            auto=GRAINS,
        ),
    )
    bottom_radius: float | str = field(
        default=GRAINS,
        metadata=_meta(
            "cm",
            "radius of the bottom wall particles: 'grains' = uniform in [radius_min, radius_max]",
            _positive,
            auto=GRAINS,
        ),
    )
    upper: str = field(
        default="smooth",
        metadata=_meta(
            "",
            "above rough_height and as lid: smooth (flat, same contact law) or particles",
            choices=("smooth", "particles"),
        ),
    )
    rough_height: float | str = field(
        default=AUTO,
        metadata=_meta(
            "cm", "top of the rough particle side walls ('auto' = 3.5 settled bed heights)", _positive, auto=True
        ),
    )
    seed: int | str = field(
        default=RUN_SEED,
        metadata=_meta(
            "",
            "random seed of the wall and floor particles ('run' = the run's seed: the walls of every earlier "
            "run folder); overrides name it walls.seed (a bare seed is the run's)",
            _at_least_one,
            auto=RUN_SEED,
            bare=False,
        ),
    )
    front: str | None = field(
        default=None,
        metadata=_meta(
            "",
            "3D only: front and back plates z = 0, D: rough (attached particles), smooth (flat plates of the "
            "same contact law) or periodic (no plates, z periodic)",
            choices=("rough", "smooth", "periodic"),
        ),
    )


@dataclass(frozen=True)
class MaterialSpec:
    """Contact law of eqs. (1)-(4)."""

    y_reduced: float = field(default=1.0e8, metadata=_meta("dyn/cm^2", "Y/(1-nu^2)", _positive))
    gamma_n: float = field(
        default=1.0e4,
        metadata=_meta("dyn s/cm^2", "normal damping gamma_n = B Y/(1-nu^2) (give gamma_n or B)", _positive),
    )
    gamma_s: float = field(default=1.0e3, metadata=_meta("1/s", "shear damping (Haff-Werner)", _non_negative))
    mu: float = field(default=0.5, metadata=_meta("", "Coulomb friction coefficient", _non_negative))
    limit_damping: bool = field(
        default=False, metadata=_meta("", "clamp the total normal force at >= 0 (false: eq. 1 literal)")
    )
    wall_mass: str = field(
        default="infinite",
        metadata=_meta("", "m_eff of grain-wall contacts: infinite (grain mass) or own", choices=("infinite", "own")),
    )
    radius_classes: int = field(
        default=8, metadata=_meta("", "radius classes of the stock/LIGGGHTS per-type-pair approximation", _at_least_one)
    )
    rotation: bool = field(
        default=True,
        metadata=_meta("", "grains rotate under the contact torques (false: omega stays 0, torques ignored)"),
    )
    torque: str = field(
        default="physical",
        metadata=_meta(
            "",
            "contact torques: physical (same sign on both spheres) or paper (DIAGNOSTIC: M_i = F R_i, "
            "M_j = -F R_j as printed in the paper)",
            choices=("physical", "paper"),
        ),
    )


@dataclass(frozen=True)
class DriveSpec:
    """Horizontal drive x(t) = A sin(2 pi f t)."""

    amplitude: float = field(default=4.0, metadata=_meta("cm", "drive amplitude A", _positive))
    frequency: float = field(default=10.0, metadata=_meta("Hz", "drive frequency f", _positive))


@dataclass(frozen=True)
class RunSpec:
    """Time step, phases and output."""

    timestep: float | str = field(
        default=AUTO,
        metadata=_meta("s", "time step ('auto' = t_c/25, adjusted to divide the period evenly)", _positive, auto=True),
    )
    force_timestep: bool = field(default=False, metadata=_meta("", "accept an explicit timestep larger than t_c/20"))
    reference_substeps: int | str = field(
        default=AUTO,
        metadata=_meta(
            "",
            "Gear steps of the reference engine per deck step ('auto' = the contact network's stability rule)",
            _at_least_one,
            auto=True,
        ),
    )
    settle_time: float = field(
        default=1.0, metadata=_meta("s", "settling under gravity with the walls at rest", _non_negative)
    )
    transient_cycles: int = field(default=20, metadata=_meta("", "shaken cycles before averaging", _non_negative))
    average_cycles: int = field(default=200, metadata=_meta("", "shaken cycles with dumps", _at_least_one))
    snapshots_per_cycle: int = field(
        default=2,
        metadata=_meta(
            "",
            "dump frames per cycle (even; 2 = phases 0 and pi)",
            lambda v: None if v >= 2 and v % 2 == 0 else "must be an even number >= 2",
        ),
    )
    restart_every_cycles: int = field(default=10, metadata=_meta("", "restart file interval in cycles", _at_least_one))
    seed: int = field(default=1, metadata=_meta("", "random seed of the initial configuration", _at_least_one))
    movie_every: float = field(
        default=0.0,
        metadata=_meta(
            "s",
            "interval of an extra dump of all atoms for `shakerdeck movie` during the averaged cycles "
            "(0 = none; smooth movies need about period/20)",
            _non_negative,
        ),
    )
    integrator: str = field(
        default="fused",
        metadata=_meta(
            "",
            "per-step fixes of the exact LAMMPS deck: fused (the plugin's fix shaker/integrate: integration, "
            "gravity, 2D, flat walls and the wall particles' drive in one fix) or stock (fix nve/sphere, gravity, "
            "enforce2d, wall/hertz/viscoelastic, move: the same trajectory, slower)",
            choices=("fused", "stock"),
            legacy="stock",
        ),
    )
    dump_format: str = field(
        default="binary",
        metadata=_meta(
            "",
            "format of the averaging dump: binary (LAMMPS's binary dump custom, dumps/dump.avg.bin: full "
            "precision, a fraction of the text dump's cost) or text (dumps/dump.avg.txt, %.10g, readable by any "
            "tool); LIGGGHTS decks always write text",
            choices=("binary", "text"),
            legacy="text",
        ),
    )


#: fields that choose how a run writes its output, not what it computes: a campaign folder whose points recorded
#: another value (a folder written before ``dump_format`` existed holds text dumps) is still the same campaign
OUTPUT_ONLY = frozenset({("run", "dump_format")})


def without_output_only(resolved: Mapping[str, Any]) -> dict[str, Any]:
    """A resolved spec (:meth:`Spec.to_dict`) without the :data:`OUTPUT_ONLY` fields."""
    out = {sec: dict(fields) if isinstance(fields, Mapping) else fields for sec, fields in resolved.items()}
    for sec, key in OUTPUT_ONLY:
        if isinstance(out.get(sec), dict):
            out[sec].pop(key, None)
    return out


SECTIONS: dict[str, type] = {
    "system": SystemSpec,
    "material": MaterialSpec,
    "walls": WallsSpec,
    "drive": DriveSpec,
    "run": RunSpec,
}


@dataclass(frozen=True)
class Spec:
    """A validated, fully resolved spec of a shaken box (cgs units).

    Sections ``system``, ``material``, ``walls``, ``drive`` and ``run`` hold every field with its unit, default
    and check (see :mod:`shakerdeck.specification.schema` and ``examples/paper.toml``); ``source`` names where the spec
    came from (two specs that differ only there are equal). A spec is immutable: :meth:`with_overrides` returns a
    new one. Every function of the API that takes a spec also takes the path of a TOML spec file.
    """

    system: SystemSpec = field(default_factory=SystemSpec)
    material: MaterialSpec = field(default_factory=MaterialSpec)
    walls: WallsSpec = field(default_factory=WallsSpec)
    drive: DriveSpec = field(default_factory=DriveSpec)
    run: RunSpec = field(default_factory=RunSpec)
    source: str = field(default="<defaults>", compare=False)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Resolved spec as nested plain dicts (every field filled; damping as ``gamma_n``; a 2D spec without
        the 3D-only fields of :data:`THREE_D_ONLY`)."""
        out = {name: dataclasses.asdict(getattr(self, name)) for name in SECTIONS}
        if self.system.dimension == 2:
            for path in THREE_D_ONLY:
                sec, _, leaf = path.partition(".")
                out[sec].pop(leaf, None)
        return out

    @property
    def B(self) -> float:  # noqa: N802 (the paper's symbol)
        """Dissipative constant B = γ_n / (Y/(1-ν²)) (s)."""
        return self.material.gamma_n / self.material.y_reduced

    def with_overrides(self, overrides: Mapping[str, Any] | None = None, /, **fields: Any) -> Spec:
        """A new spec with some fields replaced, everything checked again.

        Parameters
        ----------
        overrides : mapping, optional
            ``{field: value}``; a field is a unique leaf name (``"gamma_n"``) or a dotted path
            (``"drive.amplitude"``). Values in the field's unit (cgs).
        **fields
            More leaf names and values, e.g. ``gamma_n=2000`` (dyn·s/cm²), ``average_cycles=20``.

        Returns
        -------
        Spec
            The new spec; its ``source`` says it was overridden.

        Raises
        ------
        UserError
            An unknown or ambiguous field, or a value its check refuses (one line naming it).

        Examples
        --------
        >>> import shakerdeck as sd
        >>> spec = sd.load_spec(sd.examples_dir() / "tiny.toml")
        >>> spec.with_overrides(gamma_n=2000, average_cycles=20).material.gamma_n
        2000.0
        >>> spec.with_overrides(gama_n=2000)
        Traceback (most recent call last):
        ...
        shakerdeck.errors.UserError: unknown spec field 'gama_n' in override (did you mean gamma_n?)
        """
        return with_overrides(self, {**(overrides or {}), **fields})

    def to_toml(self) -> str:
        """The spec as TOML text (every field of every section), which :func:`load_spec` reads back."""
        return spec_toml(self)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the spec to ``path`` as TOML (atomically, checked to read back the same); returns the path."""
        return write_spec(self, Path(path))


def _fail(where: str, msg: str) -> UserError:
    return UserError(f"{where}: {msg}")


def _coerce(where: str, f: dataclasses.Field, value: Any) -> Any:
    """Check one TOML value against its field's type and constraints."""
    meta = f.metadata
    ftype = str(f.type)
    word = meta.get("auto")
    if word and isinstance(value, str):
        if value != word:
            raise _fail(where, f'must be "{word}" or a number in {meta["unit"]} (got "{value}")')
        return word
    if ftype.startswith("bool"):
        if not isinstance(value, bool):
            raise _fail(where, f"must be true or false (got {value!r})")
        return value
    if ftype.startswith("int"):
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise _fail(where, f"must be an integer (got {value!r})")
    elif ftype.startswith("float"):
        if isinstance(value, bool) or not isinstance(value, int | float):
            unit = f" in {meta['unit']}" if meta["unit"] else ""
            hint = f' or "{word}"' if word else ""
            raise _fail(where, f"must be a number{unit}{hint} (got {value!r})")
        value = float(value)
        if not math.isfinite(value):
            raise _fail(where, f"must be finite (got {value})")
    elif ftype.startswith("str"):
        if not isinstance(value, str) or value not in (meta["choices"] or ()):
            raise _fail(where, f"must be one of {', '.join(meta['choices'])} (got {value!r})")
        return value
    check = meta.get("check")
    if check is not None:
        problem = check(value)
        if problem:
            raise _fail(where, f"{problem} (got {value})")
    return value


def recorded_spec(data: Mapping[str, Any], source: str = "<manifest>") -> Spec:
    """The spec a run folder's manifest recorded (``manifest["spec"]``), under today's schema.

    A field added since the folder was generated takes its ``legacy`` value where it has one (what such a run
    really did: ``run.integrator`` = "stock" before the fused fix existed), else its default (which then keeps
    the earlier behaviour). Never use :func:`spec_from_dict` on a recorded spec: it would label an old run with
    today's defaults.
    """
    if not isinstance(data, Mapping):
        raise UserError(f"{source}: the recorded spec must be a table of sections {', '.join(SECTIONS)}")
    filled = {name: dict(sec) if isinstance(sec, Mapping) else sec for name, sec in data.items()}
    for name, cls in SECTIONS.items():
        sec = filled.setdefault(name, {})
        if not isinstance(sec, dict):
            continue
        for f in dataclasses.fields(cls):
            legacy = f.metadata.get("legacy")
            if legacy is not None and f.name not in sec:
                sec[f.name] = legacy
    return spec_from_dict(filled, source=source)


def spec_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Spec:
    """Validate a nested mapping (as read from TOML) into a :class:`Spec`; raises :class:`UserError`."""
    if not isinstance(data, Mapping):
        raise UserError(f"{source}: the spec must be a table of sections {', '.join(SECTIONS)}")
    sections: dict[str, Any] = {}
    for name in data:
        if name not in SECTIONS:
            hint = _did_you_mean(str(name), SECTIONS, "[{}]")
            raise UserError(f"{source}: unknown section [{name}]{hint}; allowed: {', '.join(SECTIONS)}")
    for name, cls in SECTIONS.items():
        if not isinstance(data.get(name, {}), Mapping):
            raise UserError(f"{source}: [{name}] must be a table")
        raw = dict(data.get(name, {}))
        fields = {f.name: f for f in dataclasses.fields(cls)}
        values: dict[str, Any] = {}
        if name == "material" and "B" in raw:
            if "gamma_n" in raw:
                raise UserError(exclusive_message(source, ("material.B", "material.gamma_n")))
            b = _coerce(f"{source}: [material] B", fields["gamma_n"], raw.pop("B"))
            y = _coerce(
                f"{source}: [material] y_reduced",
                fields["y_reduced"],
                raw.get("y_reduced", fields["y_reduced"].default),
            )
            raw["gamma_n"] = b * y
        for key, value in raw.items():
            if key not in fields:
                extra = ", B" if name == "material" else ""
                hint = _did_you_mean(str(key), [*fields, *(["B"] if extra else [])])
                raise UserError(f"{source}: unknown key [{name}] {key}{hint}; allowed: {', '.join(fields)}{extra}")
            values[key] = _coerce(f"{source}: [{name}] {key}", fields[key], value)
        sections[name] = cls(**values)
    spec = _resolve_dimension(Spec(**sections, source=source))
    _check_consistency(spec)
    return spec


def _resolve_dimension(spec: Spec) -> Spec:
    """Refuse a 3D-only field in 2D (and a 2D-only value in 3D); fill the 3D-only fields a 3D spec left out."""
    s, src = spec.system, spec.source
    if s.dimension == 2:
        for path, (leaf, _) in THREE_D_ONLY.items():
            sec = path.partition(".")[0]
            if getattr(getattr(spec, sec), leaf) is not None:
                raise UserError(f"{src}: [{sec}] {leaf} is a 3D field: remove it or set [system] dimension = 3")
        return spec
    if s.mass_model == "disc":
        raise UserError(
            f'{src}: [system] mass_model = "disc" is 2D only (discs in a slab are not spheres): '
            'use mass_model = "sphere" or dimension = 2'
        )
    new = {
        sec: {
            leaf: default
            for path, (leaf, default) in THREE_D_ONLY.items()
            if path.startswith(sec + ".") and getattr(getattr(spec, sec), leaf) is None
        }
        for sec in ("system", "walls")
    }
    return dataclasses.replace(
        spec, system=dataclasses.replace(s, **new["system"]), walls=dataclasses.replace(spec.walls, **new["walls"])
    )


def _check_consistency(spec: Spec) -> None:
    s, src = spec.system, spec.source
    if s.radius_min > s.radius_max:
        raise UserError(f"{src}: [system] radius_min ({s.radius_min}) must not exceed radius_max ({s.radius_max})")
    if s.width < 4 * s.radius_max:
        raise UserError(f"{src}: [system] width ({s.width} cm) must be at least 4 radius_max ({4 * s.radius_max} cm)")
    w = spec.walls
    if w.side == "smooth" and w.upper == "particles":
        raise UserError(
            f'{src}: [walls] side = "smooth" has flat side walls up to the lid, which needs '
            'upper = "smooth" (not "particles")'
        )
    if w.side == "smooth" and w.rough_height != AUTO:
        raise UserError(
            f'{src}: [walls] rough_height has no rough side walls to end with side = "smooth": '
            'remove it or use side = "rough"'
        )


def _kind_of(p: Path) -> str:
    """What a path that is neither a folder nor a regular file is, in words."""
    if p.is_fifo():
        return "a named pipe (FIFO)"
    if p.is_char_device() or p.is_block_device():
        return "a device"
    if p.is_socket():
        return "a socket"
    return "not a regular file"


def load_spec(path: str | os.PathLike[str]) -> Spec:
    """Read and validate a TOML spec file."""
    if not isinstance(path, str | os.PathLike):
        raise UserError(
            f"a spec file must be given as a path (got {type(path).__name__} {path!r}); e.g. examples/paper.toml"
        )
    p = Path(path)
    if p.is_dir():
        raise UserError(f"{p} is a directory, not a spec file; give a TOML file such as examples/paper.toml")
    if p.exists() and not p.is_file():
        raise UserError(f"{p} is {_kind_of(p)}, not a spec file; give a TOML file such as examples/paper.toml")
    if not p.is_file():
        raise UserError(f"spec file not found: {p}")
    try:
        data = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{p}: not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise UserError(f"{p}: not a text file") from None
    except OSError as exc:
        raise UserError(f"{p}: cannot read the spec file ({exc.strerror or exc})") from None
    if not data:
        raise UserError(
            f"{p} is empty: it would silently be the full paper system; give at least one section "
            "(e.g. [system] n_grains = ...), or copy examples/paper.toml for the paper's values"
        )
    return spec_from_dict(data, source=str(p))


EXCLUSIVE: tuple[tuple[str, str, str], ...] = (
    ("material.B", "material.gamma_n", "B is gamma_n / y_reduced: one value of the normal damping"),
)
"""Pairs of fields that are one quantity in two spellings: a spec file or one set of overrides gives one of them
(the spec file's ``[material]`` and :func:`with_overrides` both refuse the pair with
:func:`exclusive_message`)."""


def exclusive_message(where: str, pair: tuple[str, str], values: tuple[Any, Any] | None = None) -> str:
    """The one-line refusal of two fields of :data:`EXCLUSIVE` given together (``pair`` as dotted paths)."""
    (sec, a), (_, b) = (k.partition(".")[::2] for k in pair)
    why = next((w for x, y, w in EXCLUSIVE if {x, y} == set(pair)), "")
    got = f" (got {a} = {values[0]!r}, {b} = {values[1]!r})" if values is not None else ""
    return f"{where}: [{sec}] give {b} or {a}, not both{got}; {why}: drop one of them"


def _did_you_mean(word: str, candidates: Iterable[str], form: str = "{}") -> str:
    """`` (did you mean X?)`` for the candidate closest to a misspelt ``word`` (difflib), else ``""``."""
    close = difflib.get_close_matches(word, list(candidates), n=1, cutoff=0.8)
    return f" (did you mean {form.format(close[0])}?)" if close else ""


def _leaf_index(bare_only: bool = False) -> dict[str, list[str]]:
    index: dict[str, list[str]] = {}
    for sec, cls in SECTIONS.items():
        for f in dataclasses.fields(cls):
            if f.metadata.get("bare", True) or not bare_only:
                index.setdefault(f.name, []).append(sec)
    index.setdefault("B", []).append("material")
    return index


def override_path(key: str) -> tuple[str, str]:
    """``(section, field)`` of an override key: a unique leaf name (``"gamma_n"``, ``"B"``; fields marked
    ``bare=False``, such as ``walls.seed``, only by their dotted path, so ``"seed"`` stays ``run.seed``) or a
    dotted path."""
    if not isinstance(key, str):
        raise UserError(f"an override key must be a spec field name, not {type(key).__name__} {key!r}")
    index = _leaf_index()
    if "." in key:
        sec, _, leaf = key.partition(".")
        if sec not in SECTIONS or leaf not in index or sec not in index[leaf]:
            dotted = [f"{s}.{name}" for name, secs in index.items() for s in secs]
            raise UserError(f"unknown spec field {key!r} in override{_did_you_mean(key, dotted)}")
        return sec, leaf
    secs = _leaf_index(bare_only=True).get(key)
    if not secs:
        raise UserError(f"unknown spec field {key!r} in override{_did_you_mean(key, _leaf_index(bare_only=True))}")
    if len(secs) > 1:
        raise UserError(f"ambiguous spec field {key!r}: use one of " + ", ".join(f"{s}.{key}" for s in secs))
    return secs[0], key


def check_override_keys(overrides: Mapping[str, Any], where: str = "overrides") -> dict[str, Any]:
    """``{"section.field": value}`` of ``overrides``; refuses a field given twice (``gamma_n`` and
    ``material.gamma_n``) and a pair of :data:`EXCLUSIVE` (``B`` with ``gamma_n``) with one line.

    This is the one rule behind :func:`with_overrides`, and so behind the API, ``sweep -p``, ``study``,
    ``map`` and ``crosscheck``, which all build a point's spec through it.
    """
    resolved: dict[str, Any] = {}
    spelled: dict[str, str] = {}
    for key, value in overrides.items():
        path = ".".join(override_path(key))
        if path in resolved:
            raise UserError(f"{where}: {spelled[path]!r} and {key!r} are the same spec field {path}: give it once")
        resolved[path], spelled[path] = value, key
    for a, b, _ in EXCLUSIVE:
        if a in resolved and b in resolved:
            raise UserError(exclusive_message(where, (a, b), (resolved[a], resolved[b])))
    return resolved


def _plain(value: Any) -> Any:
    """A numpy scalar (``np.int64(50)``, ``np.float64(0.5)``, ``np.bool_``) as the Python number it holds."""
    item = getattr(value, "item", None)
    if item is not None and type(value).__module__ == "numpy" and getattr(value, "shape", None) == ():
        return item()
    return value


def with_overrides(spec: Spec, overrides: Mapping[str, Any]) -> Spec:
    """A new spec with some fields replaced and everything re-validated.

    Keys are unique leaf names (``"gamma_n"``; ``"seed"`` is ``run.seed``) or dotted paths (``"drive.amplitude"``,
    ``"walls.seed"``). ``B`` replaces the
    damping (γ_n = B · y_reduced with the resulting y_reduced); overriding ``y_reduced`` alone keeps γ_n.
    ``B`` and ``gamma_n`` together, or one field under two spellings, are refused (:func:`check_override_keys`).
    Numpy scalars are taken as the Python numbers they hold.
    """
    if not isinstance(overrides, Mapping):
        raise UserError(f"overrides must be a mapping of spec fields to values (got {type(overrides).__name__})")
    where = f"{spec.source} (overridden)"
    data = spec.to_dict()
    b_value = None
    for path, value in check_override_keys(overrides, where).items():
        sec, _, leaf = path.partition(".")
        value = _plain(value)
        if leaf == "B":
            b_value = value
            continue
        data[sec][leaf] = value
    if b_value is not None:
        data["material"].pop("gamma_n", None)
        data["material"]["B"] = b_value
    return spec_from_dict(data, source=where)


def describe_fields() -> list[dict[str, Any]]:
    """Every field: section, name, unit, default, description (for docs and ``--help`` texts)."""
    return [
        {"section": sec, "name": f.name, "unit": f.metadata["unit"], "default": f.default, "doc": f.metadata["doc"]}
        for sec, cls in SECTIONS.items()
        for f in dataclasses.fields(cls)
    ]


# -- the TOML writer: a resolved spec back as a spec file (a campaign's own spec.toml) ----------------------


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"a spec value must be finite, got {v}")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string: JSON escapes are valid TOML escapes
    raise TypeError(f"cannot write {type(v).__name__} {v!r} into a spec")


def spec_toml(spec: Spec, header: str = "") -> str:
    """TOML text of ``spec`` (every field of every section; ``header`` becomes leading comment lines)."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    for section, values in spec.to_dict().items():
        lines += ["", f"[{section}]"]
        lines += [f"{key} = {_toml_value(v)}" for key, v in values.items()]
    return "\n".join(lines).lstrip("\n") + "\n"


def write_spec(spec: Spec, path: Path, header: str = "") -> Path:
    """Write ``spec`` to ``path`` as TOML (atomically; unchanged text is not rewritten), checking it reads back."""
    text = spec_toml(spec, header)
    if not (path.is_file() and path.read_text() == text):
        write_text_atomic(path, text, durable=False)
    back = load_spec(path)
    if back.to_dict() != spec.to_dict():
        raise AssertionError(f"{path} does not read back as the spec it was written from")
    return path
