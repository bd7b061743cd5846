"""The points of a cross-check: every ``--at`` combination × seed × variant, as a study folder.

The points are a :class:`shakerdeck.studies.plan.StudyPlan` (so the study folder, the batch layer, resume and the
per-point analyses are the study's): its one knob is ``variant`` (values: the variants' labels) and its ``--at``
keys are the user's plus ``seed``. Points of one seed and ``--at`` combination share the spec apart from
``timestep``, ``reference_substeps`` and ``integrator``, none of which changes ``initial.data``: they are paired.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from shakerdeck.campaigns.plan import GENERATE_KEYS, MAX_POINTS, Value, check_point_count, parse_values, point_id
from shakerdeck.comparison.variants import Variant
from shakerdeck.errors import UserError
from shakerdeck.specification.derived import derived
from shakerdeck.specification.schema import AUTO, Spec, with_overrides
from shakerdeck.studies.knobs import Knob
from shakerdeck.studies.plan import StudyPlan, StudyPoint, format_value

VARIANT_KEY = "variant"
MIN_SEEDS = 3


def check_seeds(seeds: Sequence[Any], where: str | None = None) -> list[int]:
    """The seeds of a cross-check: integers >= 1, none twice, at least :data:`MIN_SEEDS`; ``where`` names them
    in messages (default ``--seeds S1,S2,...``)."""
    where = where or "--seeds " + ",".join(str(s) for s in seeds)
    if not all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in seeds):
        raise UserError(f"{where}: seeds are integers >= 1")
    out = [int(v) for v in seeds]
    if len(set(out)) != len(out):
        raise UserError(f"{where}: a seed is given twice")
    if len(out) < MIN_SEEDS:
        raise UserError(f"{where}: a paired ensemble needs at least {MIN_SEEDS} seeds for a standard error")
    return out


def seeds_text(seeds: Sequence[int]) -> str:
    """The ``--seeds`` text of ``seeds``: ``K`` for 1..K, else the list."""
    return str(len(seeds)) if list(seeds) == list(range(1, len(seeds) + 1)) else ",".join(map(str, seeds))


def parse_seeds(text: str) -> list[int]:
    """``K`` (seeds 1..K) or a list/range of seeds (``3,4,5``, ``1..8``)."""
    where = f"--seeds {text}"
    if text.strip().isdigit():
        return check_seeds(list(range(1, int(text) + 1)), where)
    try:
        values = parse_values(text, "seeds")
    except UserError as exc:
        raise UserError(f"{where}: {exc}") from None
    return check_seeds(values, where)


@dataclass
class CrosscheckPlan(StudyPlan):
    """A study plan whose knob is the variant; ``variants`` and ``seeds`` as given."""

    variants: Sequence[Variant] = ()
    seeds: Sequence[int] = ()
    at_keys: Sequence[Knob] = ()

    def combos(self) -> list[dict[str, Value]]:
        """The user's ``--at`` combinations (without the seed), in order."""
        return _combos(self.at_keys)

    def points_of(self, combo: dict[str, Value], variant_index: int) -> list[StudyPoint]:
        """The points of one ``--at`` combination and variant, in seed order."""
        label = self.variants[variant_index].label
        return [p for p in self.points if p.value == label and all(p.params.get(k) == v for k, v in combo.items())]


def _combos(ats: Sequence[Knob]) -> list[dict[str, Value]]:
    return [dict(zip([a.key for a in ats], c, strict=True)) for c in itertools.product(*(a.values for a in ats))]


def _variant_params(spec: Spec, variant: Variant, where: str) -> dict[str, Value]:
    params: dict[str, Value] = {}
    if variant.timestep != AUTO:
        params["timestep"] = variant.timestep_value(derived(spec)["t_contact_min"])
    if variant.reference_substeps != AUTO:
        params["reference_substeps"] = int(variant.reference_substeps)
    if variant.integrator != AUTO:
        params["integrator"] = variant.integrator
    try:
        with_overrides(spec, {f"run.{k}": v for k, v in params.items()})
    except UserError as exc:
        raise UserError(f"{where}: {exc}", exc.exit_code) from None
    return {f"run.{k}": v for k, v in params.items()}


def plan_crosscheck(
    spec: Spec,
    variants: Sequence[Variant],
    seeds: Sequence[int],
    at: Sequence[Knob] = (),
    max_points: int | None = MAX_POINTS,
) -> CrosscheckPlan:
    """Every ``--at`` combination × seed × variant (``at``: the ``--at`` knobs; a bad key or value is a
    :class:`UserError` here, and so are more than ``max_points`` points, counted before any is built)."""
    ats = list(at)
    check_point_count(math.prod(len(a.values) for a in ats) * len(seeds) * len(variants), max_points, "the cross-check")
    for a in ats:
        if a.key in ("seed", *[f"run.{k}" for k in ("timestep", "reference_substeps", "integrator")]):
            raise UserError(f"{a.text}: {a.name} is set by --seeds / --variant, not --at")
    seed_knob = Knob("seed", "seed", tuple(seeds), "--seeds " + ",".join(map(str, seeds)))
    variant_knob = Knob(
        VARIANT_KEY, VARIANT_KEY, tuple(v.label for v in variants), " ".join(f"--variant {v.label}" for v in variants)
    )
    raw: list[tuple[dict, str, str]] = []
    for combo in _combos(ats):
        overrides = {k: v for k, v in combo.items() if k not in GENERATE_KEYS}
        where = "--at " + ", ".join(f"{k}={format_value(v)}" for k, v in combo.items()) if combo else "the spec"
        try:
            combo_spec = with_overrides(spec, overrides) if overrides else spec
        except UserError as exc:
            raise UserError(f"{where}: {exc}", exc.exit_code) from None
        per_variant = [_variant_params(combo_spec, v, f"--variant {v.label} at {where}") for v in variants]
        for seed in seeds:
            for v, vparams in zip(variants, per_variant, strict=True):
                params = {**combo, "seed": seed, **vparams}
                if v.engine != "lammps":
                    params["engine"] = v.engine
                raw.append((params, v.label, v.engine))
    n = len(raw)
    all_ats = [*ats, seed_knob]
    points = [
        StudyPoint(
            i, point_id(i, n), VARIANT_KEY, VARIANT_KEY, label, {a.name: params[a.key] for a in all_ats}, params, engine
        )
        for i, (params, label, engine) in enumerate(raw)
    ]
    return CrosscheckPlan(
        spec, "lammps", [variant_knob], all_ats, points, [], variants=list(variants), seeds=list(seeds), at_keys=ats
    )
