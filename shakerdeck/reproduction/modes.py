"""The two studies ``shakerdeck reproduce`` runs: ``full`` (the paper's) and ``quick`` (the same report, ≤ 5 min).

A mode is one entry of :data:`MODES`: the γ_n values of Fig. 2 and Fig. 3 (dyn·s/cm²), the γ_n values repeated
with several seeds, the default number of seeds, and caps on the run length (``quick`` only: each capped spec
field becomes the smaller of the spec's value and the cap). Every point is an ordinary sweep point of the spec.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from shakerdeck.campaigns.plan import parse_values
from shakerdeck.errors import UserError
from shakerdeck.specification.schema import Spec, with_overrides

SEED_GAMMAS = (1.0e4, 2000.0, 200.0, 50.0)
"""γ_n values repeated with ``--seeds N`` seeds: around the paper's transitions and at both ends of its range."""


@dataclass(frozen=True)
class Mode:
    """One study: the sweeps' γ_n values, the seeds and the run-length caps (spec field → cap, cgs)."""

    name: str
    fig2: tuple[float, ...]
    fig3: tuple[float, ...]
    seed_gammas: tuple[float, ...]
    seeds: int
    outdir: str
    caps: dict[str, float | int] = field(default_factory=dict)
    summary: str = ""

    def reduced_spec(self, spec: Spec) -> tuple[Spec, dict[str, dict[str, Any]]]:
        """``spec`` with this mode's caps applied, and what was reduced (field → ``{"spec", "used"}``)."""
        run = spec.to_dict()["run"]
        changes = {k: {"spec": run[k], "used": cap} for k, cap in self.caps.items() if run[k] > cap}
        if not changes:
            return spec, {}
        return with_overrides(spec, {f"run.{k}": v["used"] for k, v in changes.items()}), changes


FULL = Mode(
    name="full",
    fig2=tuple(1.0e4 / 2**k for k in range(8)),  # the paper's Fig. 2: 1e4, each frame halved, down to 78.125
    fig3=tuple(float(v) for v in parse_values("log:50:10000:30")),  # the paper's 30 simulations in [50, 1e4]
    seed_gammas=SEED_GAMMAS,
    seeds=3,
    outdir="reproduction",
    summary="the paper's study: Fig. 2 (8 values), Fig. 3 (30 values), seeds, restitution; the spec's run length",
)

QUICK = Mode(
    name="quick",
    fig2=(1.0e4, 2500.0, 625.0, 156.25),  # every second frame of the paper's Fig. 2
    fig3=(1.0e4, 2500.0, 625.0, 156.25, 50.0),
    seed_gammas=SEED_GAMMAS,
    seeds=2,
    outdir="reproduction-quick",
    caps={"settle_time": 0.3, "transient_cycles": 5, "average_cycles": 20, "restart_every_cycles": 5},
    summary="a reduced study (5 γ_n values, 2 seeds, short runs) that finishes in minutes on 2 cores",
)

MODES: dict[str, Mode] = {m.name: m for m in (QUICK, FULL)}


def get_mode(name: str) -> Mode:
    """The mode called ``name`` (a :class:`UserError` naming the choices otherwise)."""
    try:
        return MODES[name]
    except KeyError:
        raise UserError(f"unknown reproduction mode {name!r}: use --quick or --full") from None
