"""The shortest contact a deck's grains can have, for the time-step rule (deck units; s and cm in cgs).

Only type pairs that can meet count: both types have atoms (two at least for a pair of one type), and not both
are frozen or moved; a frozen or moved partner is infinitely heavy (the contact has the other grain's mass). Each
pair uses its contact law's own duration: Hooke (kn known) half an oscillation period π √(m_eff/kn), whatever the
speed; Hertz (Y* known) :func:`shakerdeck.model.contact.hertz_contact_time` at the impact speed (shorter when
faster), skipped when no speed is known.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shakerdeck.deckcheck.material import Material, Particles
from shakerdeck.model.contact import effective_radius, hertz_contact_time


@dataclass(frozen=True)
class Contact:
    """One type pair's contact: its duration ``tc``, the types, the law (``hooke``/``hertz``), radii and mass."""

    tc: float
    a: int
    b: int
    law: str
    ra: float
    rb: float
    heavy: bool

    @property
    def where(self) -> str:
        """``types a-b, radii ra and rb`` (and the heavy partner), for messages."""
        extra = " (a frozen or moved partner: infinitely heavy)" if self.heavy else ""
        return f"types {self.a}-{self.b}, radii {self.ra:g} and {self.rb:g}{extra}"


def _can_meet(parts: Particles, a: int, b: int, heavy: frozenset[int]) -> bool:
    if a in heavy and b in heavy:
        return False
    if a == b:
        return parts.count.get(a, 0) >= 2
    return parts.count.get(a, 0) >= 1 and parts.count.get(b, 0) >= 1


def contacts(
    parts: Particles, material: Material, speed: float | None, heavy: frozenset[int] = frozenset()
) -> list[Contact]:
    """The contact of every type pair that can meet and whose radii, densities and stiffness are known (values
    so extreme that the formulas overflow give none)."""
    with np.errstate(all="ignore"):
        try:
            return _contacts(parts, material, speed, heavy)
        except (OverflowError, ZeroDivisionError):
            return []


def _contacts(parts: Particles, material: Material, speed: float | None, heavy: frozenset[int]) -> list[Contact]:
    out: list[Contact] = []
    types = sorted(t for t in parts.rmin if parts.count.get(t, 0) > 0 or not parts.count)
    for a in types:
        for b in types:
            if b < a or (parts.count and not _can_meet(parts, a, b, heavy)):
                continue
            ra, rb = parts.rmin[a], parts.rmin[b]
            ma, mb = parts.mass(a, ra), parts.mass(b, rb)
            if ma is None or mb is None or not (0 < ma < math.inf and 0 < mb < math.inf):
                continue
            meff = ma if b in heavy else mb if a in heavy else ma * mb / (ma + mb)
            y = material.y_reduced(a, b, parts.ntypes)
            if y is not None and y > 0 and math.isfinite(y):
                if speed is None or speed <= 0:
                    continue
                tc, law = float(hertz_contact_time(speed, effective_radius(ra, rb), meff, y)), "hertz"
            else:
                kn = material.pair_value(material.hooke, a, b)
                if kn is None or kn <= 0:
                    continue
                tc, law = math.pi * math.sqrt(meff / kn), "hooke"
            if tc > 0 and math.isfinite(tc):
                out.append(Contact(tc, a, b, law, ra, rb, a in heavy or b in heavy))
    return out


def shortest(
    parts: Particles, material: Material, speed: float | None, heavy: frozenset[int] = frozenset()
) -> Contact | None:
    """The shortest of :func:`contacts`, ``None`` if none is known."""
    found = contacts(parts, material, speed, heavy)
    return min(found, key=lambda c: c.tc) if found else None


def shortest_contact(
    parts: Particles, material: Material, speed: float | None, heavy: frozenset[int] = frozenset()
) -> tuple[float, str] | None:
    """(t_c, ``types a-b, radii ...``) of :func:`shortest`."""
    c = shortest(parts, material, speed, heavy)
    return (c.tc, c.where) if c else None
