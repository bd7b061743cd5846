"""The shortest contact a deck's grains can have, for the time-step rule (deck units; s and cm in cgs)."""

from __future__ import annotations

import math

from shakerdeck.lint.material import Material, Particles
from shakerdeck.model.contact import effective_mass, effective_radius, hertz_contact_time


def shortest_contact(parts: Particles, material: Material, speed: float | None) -> tuple[float, str] | None:
    """Shortest contact time over the type pairs present at impact speed ``speed``, and which pair gives it.

    Hertz contacts (Y* known) last :func:`shakerdeck.model.contact.hertz_contact_time` (skipped when ``speed``
    is ``None``); Hooke contacts (kn known) half an oscillation period, π √(m_eff/kn), at any speed. Each pair
    is taken at its smallest radii (grain-grain masses, no wall treatment). ``None`` when no pair has radii,
    densities and a stiffness.
    """
    best: tuple[float, str] | None = None
    types = sorted(parts.rmin)
    for a in types:
        for b in types:
            if b < a:
                continue
            ra, rb = parts.rmin[a], parts.rmin[b]
            ma, mb = parts.mass(a, ra), parts.mass(b, rb)
            if ma is None or mb is None:
                continue
            meff = float(effective_mass(ma, mb))
            y = material.y_reduced(a, b, parts.ntypes)
            if y is not None and y > 0:
                if speed is None:
                    continue
                tc = float(hertz_contact_time(speed, effective_radius(ra, rb), meff, y))
            else:
                kn = material.pair_value(material.hooke, a, b)
                if kn is None or kn <= 0:
                    continue
                tc = math.pi * math.sqrt(meff / kn)
            if best is None or tc < best[0]:
                best = (tc, f"types {a}-{b}, radii {ra:g} and {rb:g}")
    return best
