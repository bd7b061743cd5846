"""The ``--variant`` options of a cross-check: what each run of a seed does differently.

A variant is ``KEY=VALUE[,KEY=VALUE…]`` with keys ``engine`` (``lammps`` or ``reference``), ``timestep``
(``auto``, seconds, or ``t_c/N``: the shortest Hertz contact time of the point's spec over N),
``reference_substeps`` (``auto`` or Gear steps per deck step; reference engine only) and ``integrator``
(``auto``: the spec's ``[run] integrator``, ``fused`` or ``stock``; LAMMPS only), e.g.
``engine=reference,reference_substeps=2`` or ``integrator=stock``. The first variant is the one every other
is paired with.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from shakerdeck.errors import UserError
from shakerdeck.specification.schema import AUTO

ENGINES = ("lammps", "reference")
KEYS = ("engine", "timestep", "reference_substeps", "integrator")
INTEGRATORS = ("fused", "stock")
_TC = re.compile(r"^t_c/(\d+(?:\.\d*)?)$")


@dataclass(frozen=True)
class Variant:
    """One way of running a seed: engine, time step (``auto``, s, or ``t_c/N``), reference sub-steps."""

    engine: str = "lammps"
    timestep: str = AUTO
    reference_substeps: str = AUTO
    integrator: str = AUTO

    @property
    def label(self) -> str:
        """Short name, e.g. ``lammps dt=t_c/50`` or ``reference substeps=2``."""
        parts = [self.engine]
        if self.timestep != AUTO:
            parts.append(f"dt={self.timestep}")
        if self.engine == "reference" and self.reference_substeps != AUTO:
            parts.append(f"substeps={self.reference_substeps}")
        if self.integrator != AUTO:
            parts.append(f"integrator={self.integrator}")
        return " ".join(parts)

    def label_option(self) -> str:
        """The ``--variant`` text that gives this variant."""
        parts = [f"engine={self.engine}"]
        if self.timestep != AUTO:
            parts.append(f"timestep={self.timestep}")
        if self.reference_substeps != AUTO:
            parts.append(f"reference_substeps={self.reference_substeps}")
        if self.integrator != AUTO:
            parts.append(f"integrator={self.integrator}")
        return ",".join(parts)

    def timestep_value(self, t_contact: float) -> float | str:
        """The spec's ``timestep`` for a spec whose shortest contact lasts ``t_contact`` (s)."""
        m = _TC.match(self.timestep)
        if m:
            return t_contact / float(m.group(1))
        return AUTO if self.timestep == AUTO else float(self.timestep)

    def to_json(self) -> dict:
        out = {"engine": self.engine, "timestep": self.timestep, "reference_substeps": self.reference_substeps}
        if self.integrator != AUTO:
            out["integrator"] = self.integrator
        return out


DEFAULT_VARIANTS = (Variant("lammps"), Variant("reference"))
"""LAMMPS and the reference engine, both automatic: the variants of a cross-check that names none."""


def _timestep(value: Any, where: str) -> str:
    if isinstance(value, int | float) and not isinstance(value, bool):
        if not (math.isfinite(value) and value > 0):
            raise UserError(f"{where}: timestep must be > 0 (got {value})")
        return repr(float(value))
    text = str(value)
    m = _TC.match(text)
    if text == AUTO or m:
        if m and float(m.group(1)) <= 0:
            raise UserError(f"{where}: t_c/N needs N > 0")
        return text
    try:
        number = float(text)
    except ValueError:
        raise UserError(f"{where}: timestep must be auto, a number of seconds or t_c/N (got {text!r})") from None
    if not number > 0:
        raise UserError(f"{where}: timestep must be > 0 (got {text})")
    return repr(number)


def _substeps(value: Any, where: str) -> str:
    text = str(value) if not isinstance(value, bool) else ""
    if text == AUTO:
        return text
    if not text.isdigit() or int(text) < 1:
        raise UserError(f"{where}: reference_substeps must be auto or an integer >= 1 (got {value!r})")
    return str(int(text))


def _text(value: Any) -> str:
    return repr(value) if isinstance(value, float) else str(value)


def variant_of(fields: Mapping[str, Any], where: str | None = None) -> Variant:
    """A variant from its fields (``{"engine": "reference", "reference_substeps": 2}``, ``{"timestep": 1e-5}``;
    objects, as the API passes them); ``where`` names it in messages (default ``--variant KEY=VALUE,...``)."""
    if where is None:
        where = "--variant " + ",".join(f"{k}={_text(v)}" for k, v in fields.items())
    if not isinstance(fields, Mapping) or not fields:
        raise UserError(f"{where}: expected KEY=VALUE[,KEY=VALUE...] with keys {', '.join(KEYS)}")
    for key in fields:
        if key not in KEYS:
            raise UserError(f"{where}: unknown key {key!r}; a variant sets {', '.join(KEYS)}")
    engine = fields.get("engine", "lammps")
    if engine not in ENGINES:
        raise UserError(f"{where}: engine must be one of {', '.join(ENGINES)} (got {engine!r})")
    substeps = _substeps(fields.get("reference_substeps", AUTO), where)
    if engine != "reference" and substeps != AUTO:
        raise UserError(f"{where}: reference_substeps applies to engine=reference only")
    integrator = fields.get("integrator", AUTO)
    if integrator not in (AUTO, *INTEGRATORS):
        raise UserError(f"{where}: integrator must be auto, {' or '.join(INTEGRATORS)} (got {integrator!r})")
    if engine != "lammps" and integrator != AUTO:
        raise UserError(f"{where}: integrator applies to engine=lammps only")
    return Variant(str(engine), _timestep(fields.get("timestep", AUTO), where), substeps, str(integrator))


def parse_variant(text: str) -> Variant:
    """One ``--variant`` text; a bad key or value is a one-line :class:`UserError`."""
    where = f"--variant {text}"
    fields: dict[str, str] = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not value:
            raise UserError(f"{where}: expected KEY=VALUE[,KEY=VALUE...] with keys {', '.join(KEYS)}")
        if key not in KEYS:
            raise UserError(f"{where}: unknown key {key!r}; a variant sets {', '.join(KEYS)}")
        if key in fields:
            raise UserError(f"{where}: {key} given twice")
        fields[key] = value
    return variant_of(fields, where)


def check_variants(variants: Sequence[Variant], names: Sequence[str] = ()) -> list[Variant]:
    """``variants`` (the defaults without any): at least two, no two alike; ``names``: how each was given, for
    messages (default its ``--variant`` text)."""
    variants = list(variants) or list(DEFAULT_VARIANTS)
    if len(variants) < 2:
        raise UserError("a cross-check compares at least two variants: give --variant twice or more")
    seen: dict[Variant, int] = {}
    for i, v in enumerate(variants):
        if v in seen:
            name = names[i] if i < len(names) else v.label_option()
            raise UserError(f"--variant {name}: the same as variant {seen[v] + 1} ({v.label})")
        seen[v] = i
    return variants


def parse_variants(texts: Sequence[str]) -> list[Variant]:
    """The ``--variant`` options (the defaults without any); at least two, no two alike."""
    return check_variants([parse_variant(t) for t in texts], texts)
