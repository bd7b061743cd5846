"""The map's error model and its decided rule (issue 29).

* **A point with n ≥ 2 seeds**: its value is the seeds' plain mean ū of u_y (both walls); its SE is the larger of
  the SE of that mean from the seeds' spread, sd(u)/√n, and the blocked SEs combined and inflated by the map's
  excess, √k·√(Σ s_i²)/n (with 2 or 3 seeds the spread is itself uncertain and can come out small by chance; the
  pooled excess is the floor). ``source``: which of the two it is (``spread`` / ``inflated``).
* **A point with 1 seed**: its blocked SE inflated by the excess, √k·s (``source`` ``inflated``; ``blocked`` where
  k = 1 because no point has ≥ 2 seeds to measure it).
* **The excess** k = max(1, Σχ²/Σν) over the map's points with ≥ 2 seeds (a Birge ratio): χ² = Σ (u_i − ū_w)²/s_i²
  of the seeds about their inverse-variance weighted mean ū_w, ν = n − 1 (χ²_ν under the blocked SEs alone). It
  measures how much more the seeds scatter (each seed has its own floor and its own trajectory) than one run's
  blocked SE says.
* **Decided**: |ū| ≥ z·SE, z two-sided from a Bonferroni bound on the N points tested: α = E/N per point,
  z = Φ⁻¹(1 − α/2), so that if u_y were 0 at every point the expected number of false decisions is N·α = E
  (:data:`EXPECTED_FALSE` = 0.5, below 1); never below 2 (then fewer). For the 7 × 8 grid of the 10 Hz map,
  N = 56: z = 2.62. The map takes N = its grid's points (fixed when it is planned, so a
  resumed map decides as before); :func:`expected_false_decisions` gives N′·α for the N′ positions of the final
  table (refinement adds some), which ``map.md`` states.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass
from typing import TypeVar

Key = TypeVar("Key", bound=Hashable)  # what names a map's point (its position)

EXPECTED_FALSE = 0.5
"""E: the expected number of false decisions over the N points of a map under u_y = 0 everywhere."""


Z_MIN = 2.0
"""z is never below the old rule's 2 (a map of fewer than 12 points would otherwise get a laxer rule)."""


def decided_z(n_tests: int, expected_false: float = EXPECTED_FALSE) -> float:
    """z of the decided rule for ``n_tests`` points: two-sided α = E/N (Bonferroni), z = Φ⁻¹(1 − α/2), at least
    :data:`Z_MIN`."""
    if n_tests < 1:
        raise ValueError("n_tests must be >= 1")
    alpha = min(1.0, expected_false / n_tests)
    return max(Z_MIN, statistics.NormalDist().inv_cdf(1.0 - alpha / 2.0))


def false_rate(z: float) -> float:
    """Two-sided probability that a normal u with mean 0 has |u| ≥ z SE."""
    return 2.0 * (1.0 - statistics.NormalDist().cdf(z))


def expected_false_decisions(n_points: int, z: float) -> float:
    """Expected false decisions among ``n_points`` tests at ``z`` when u_y = 0 at all of them: N·α(z)."""
    return n_points * false_rate(z)


def is_decided_z(mean: float | None, se: float | None, z: float) -> bool:
    """|mean| ≥ z SE (a missing SE is no evidence: undecided)."""
    return mean is not None and se is not None and abs(mean) >= z * se


@dataclass(frozen=True)
class PointStats:
    """One point's seeds: n, plain mean, SE of the error model and its source, χ² about the weighted mean and ν,
    the SE from the spread alone (``None`` with one seed) and the blocked SEs combined (√Σs²/n)."""

    n: int
    mean: float
    se: float | None
    source: str
    chi2: float | None
    dof: int
    spread_se: float | None
    blocked_se: float | None


def seeds_chi2(us: Sequence[float], sems: Sequence[float | None]) -> tuple[float | None, int]:
    """χ² of the seeds' u about their inverse-variance weighted mean and ν = n − 1; ``None`` with one seed or a
    missing or zero SE."""
    n = len(us)
    if n < 2 or any(s is None or s <= 0 for s in sems):
        return None, max(n - 1, 0)
    w = [1.0 / (s * s) for s in sems]  # type: ignore[operator]
    mw = sum(wi * u for wi, u in zip(w, us, strict=True)) / sum(w)
    return sum(wi * (u - mw) ** 2 for wi, u in zip(w, us, strict=True)), n - 1


def excess(stats: Sequence[PointStats]) -> tuple[float, float, int]:
    """(k, Σχ², Σν) over the points with ≥ 2 seeds and a χ²; k = max(1, Σχ²/Σν), 1 where there are none."""
    chi = [(s.chi2, s.dof) for s in stats if s.chi2 is not None and s.dof > 0]
    tot, dof = sum(c for c, _ in chi), sum(d for _, d in chi)
    return (max(1.0, tot / dof) if dof else 1.0), tot, dof


def raw_stats(us: Sequence[float], sems: Sequence[float | None]) -> PointStats:
    """The point's seeds before the excess is known (``se``: the blocked SEs combined)."""
    n = len(us)
    mean = statistics.fmean(us)
    known = [s for s in sems if s is not None]
    blocked = math.sqrt(sum(s * s for s in known)) / n if len(known) == len(sems) else None
    spread = statistics.stdev(us) / math.sqrt(n) if n > 1 else None
    chi2, dof = seeds_chi2(us, sems)
    return PointStats(n, mean, blocked, "blocked", chi2, dof, spread, blocked)


def with_excess(s: PointStats, k: float, measured: bool) -> PointStats:
    """The point's SE under the excess ``k`` (see the module docstring); ``measured``: k comes from the map's
    multi-seed points (else the 1-seed SE stays the blocked one, ``source`` ``blocked``)."""
    inflated = None if s.blocked_se is None else math.sqrt(k) * s.blocked_se
    if s.spread_se is not None and (inflated is None or s.spread_se >= inflated):
        return PointStats(s.n, s.mean, s.spread_se, "spread", s.chi2, s.dof, s.spread_se, s.blocked_se)
    return PointStats(
        s.n, s.mean, inflated, "inflated" if measured else "blocked", s.chi2, s.dof, s.spread_se, s.blocked_se
    )


def map_stats(
    points: Mapping[Key, tuple[Sequence[float], Sequence[float | None]]],
) -> tuple[dict[Key, PointStats], float, float, int]:
    """Every point's :class:`PointStats` (key → (the seeds' u, their blocked SEs)), the excess k, Σχ², Σν."""
    raw = {key: raw_stats(us, sems) for key, (us, sems) in points.items() if us}
    k, tot, dof = excess(list(raw.values()))
    return {key: with_excess(s, k, dof > 0) for key, s in raw.items()}, k, tot, dof


def chi2_sf(chi2: float, dof: int) -> float | None:
    """P(χ²_ν ≥ chi2); ``None`` for ν = 0."""
    if dof <= 0:
        return None
    from scipy.stats import chi2 as dist

    return float(dist.sf(chi2, dof))
