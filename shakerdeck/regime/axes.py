"""The two axes of a map (``--x KEY=VALUES``, ``--y KEY=VALUES``), the held drive quantity (``--hold``) and the
drive of a point.

A key is any key ``shakerdeck study`` accepts (:mod:`shakerdeck.studies.knobs`: a spec field as a leaf name or
``section.field``, or ``model``), except ``seed`` (use ``--seeds``) and ``engine`` (use ``--engine``), or one of the
two **derived drive keys**:

* ``gamma``: Γ = A ω² / g (ω = 2π f, g = ``system.gravity``);
* ``drive_velocity``: A ω / √(g L) (L = ``system.width``).

The drive has two degrees of freedom (A, f). A point's drive is fixed by the drive quantities among its axes —
``amplitude``, ``frequency``, ``gamma``, ``drive_velocity`` — and by the held one (``--hold``, at the spec's value):
any two of the four give A and f (:func:`drive_from`), which are then both written into the point's spec (and so
into its manifest, with the derived Γ and Aω/√(gL)). With one derived axis and no ``--hold`` the frequency is held.
``--hold`` with a plain drive axis computes the other drive field too: ``--x frequency=... --hold drive_velocity``
is a map over f at the spec's Aω/√(gL). Values are in the spec's units (cgs; Γ and Aω/√(gL) are dimensionless).

An axis is log-spaced (drawn on log axes, bisected geometrically) when its values are positive and either given as
``log:A:B:N`` or their successive ratios are more even than their successive differences (:func:`log_spaced`).
"""

from __future__ import annotations

import itertools
import math
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from shakerdeck.campaigns.plan import Value, check_value, format_value, parse_values
from shakerdeck.errors import UserError
from shakerdeck.specification.schema import Spec
from shakerdeck.studies.knobs import knob_of, parse_knob

AMPLITUDE, FREQUENCY, GAMMA, DRIVE_VELOCITY = "drive.amplitude", "drive.frequency", "gamma", "drive_velocity"
DERIVED_KEYS = (GAMMA, DRIVE_VELOCITY)
DRIVE_KEYS = (AMPLITUDE, FREQUENCY, GAMMA, DRIVE_VELOCITY)
"""The four drive quantities (canonical keys); any two fix the drive."""
HOLD_NAMES = {
    "amplitude": AMPLITUDE,
    "frequency": FREQUENCY,
    "gamma": GAMMA,
    "drive_velocity": DRIVE_VELOCITY,
    AMPLITUDE: AMPLITUDE,
    FREQUENCY: FREQUENCY,
}
DAMPING_KEYS = ("material.gamma_n", "material.B")
AXIS_KEYS_REFUSED = {"seed": "give seeds with --seeds K", "engine": "give the engine with --engine"}


@dataclass(frozen=True)
class Axis:
    """One axis: ``key`` canonical, ``name`` as written, ``values`` (spec units), ``text`` the whole option,
    ``log`` whether it is log-spaced."""

    key: str
    name: str
    values: tuple[Value, ...]
    text: str
    log: bool

    @property
    def numeric(self) -> bool:
        """Whether every value is a number (words and booleans are categories)."""
        return all(isinstance(v, int | float) and not isinstance(v, bool) for v in self.values)

    @property
    def is_drive(self) -> bool:
        return self.key in DRIVE_KEYS

    @property
    def role(self) -> str:
        """``drive`` (a drive quantity), ``damping`` (γ_n or B) or ``other`` — recorded in ``map.json``."""
        return role_of(self.key)

    def to_json(self) -> dict:
        return {"key": self.key, "name": self.name, "values": list(self.values), "log": self.log, "role": self.role}


def role_of(key: str) -> str:
    """``drive`` (a drive quantity), ``damping`` (γ_n or B) or ``other``, of a canonical key."""
    return "drive" if key in DRIVE_KEYS else "damping" if key in DAMPING_KEYS else "other"


def log_spaced(values: Sequence[Value], declared: bool = False) -> bool:
    """Whether positive numeric ``values`` are log-spaced: ``declared`` (given as ``log:``), or (three or more)
    their sorted successive log-differences vary less (coefficient of variation) than their differences, or
    (two) they span a factor of 10 or more."""
    if not values or not all(isinstance(v, int | float) and not isinstance(v, bool) and v > 0 for v in values):
        return False
    if declared:
        return True
    v = sorted(float(a) for a in values)
    if len(v) == 2:
        return v[1] / v[0] >= 10.0
    if len(v) < 2:
        return False

    def cv(d: list[float]) -> float:
        m = statistics.fmean(d)
        return statistics.pstdev(d) / m if m > 0 else math.inf

    lin = [b - a for a, b in itertools.pairwise(v)]
    log = [math.log(b / a) for a, b in itertools.pairwise(v)]
    return cv(log) < cv(lin)


def axis_of(name: str, values: Sequence[Value], flag: str, text: str | None = None, declared_log: bool = False) -> Axis:
    """The axis of ``flag`` (``--x`` or ``--y``) from its key and values (objects in the spec's units, as the API
    passes them); ``text`` names it in messages (default ``FLAG NAME=VALUES``); ``declared_log``: the values were
    given as ``log:`` (log-spaced whatever their number)."""
    where = text or f"{flag} {name}={','.join(format_value(v) for v in values)}"
    leaf = name.removeprefix("drive.")
    if leaf in DERIVED_KEYS:
        if isinstance(values, str) or not isinstance(values, Sequence) or not values:
            raise UserError(f"{where}: give the values as a list of at least one")
        vals = [check_value(v, where) for v in values]
        bad = [v for v in vals if isinstance(v, bool) or not isinstance(v, int | float) or v <= 0]
        if bad:
            raise UserError(f"{where}: {leaf} must be a number > 0 (got {bad[0]!r})")
        if len({repr(v) for v in vals}) != len(vals):
            raise UserError(f"{where}: values repeat; give each value once")
        key = leaf
    else:
        if name in AXIS_KEYS_REFUSED:
            raise UserError(f"{where}: {name} is no map axis; {AXIS_KEYS_REFUSED[name]}")
        knob = knob_of(name, values, flag, where)
        key, vals = knob.key, list(knob.values)
    if len(vals) < 2 and flag == "--x":  # a crossing needs two x values; one y value is a one-row map
        raise UserError(f"{where}: the x axis needs at least two values")
    return Axis(key, name, tuple(vals), where, log_spaced(vals, declared_log))


def parse_axis(text: str, flag: str) -> Axis:
    """``KEY=VALUES`` of ``--x`` or ``--y`` (the command line's text) → :class:`Axis` (a :class:`UserError`
    names the option)."""
    where = f"{flag} {text}"
    name, sep, values = text.partition("=")
    name = name.strip()
    if not sep or not name or not values.strip():
        raise UserError(
            f"{where}: write {flag} KEY=VALUES, e.g. {flag} amplitude=1,2,4 or {flag} gamma_n=log:1e2:1e5:4"
        )
    if name.removeprefix("drive.") in DERIVED_KEYS:
        try:
            vals = parse_values(values, where)
        except UserError as exc:
            raise UserError(str(exc).removeprefix("--param "), exc.exit_code) from None
    else:
        if name in AXIS_KEYS_REFUSED:
            raise UserError(f"{where}: {name} is no map axis; {AXIS_KEYS_REFUSED[name]}")
        vals = list(parse_knob(text, flag).values)
    return axis_of(name, vals, flag, where, values.strip().startswith("log:"))


def parse_hold(text: str | None) -> str | None:
    """``--hold`` → canonical drive key (``None`` when not given)."""
    if text is None:
        return None
    key = HOLD_NAMES.get(text.strip())
    if key is None:
        raise UserError(f"--hold {text}: hold one of amplitude, frequency, gamma, drive_velocity")
    return key


def check_axes(x: Axis, y: Axis, hold: str | None) -> str | None:
    """The two axes and ``--hold`` together; returns the held key in force (``None``: the drive is not derived)."""
    if x.key == y.key:
        raise UserError(f"{y.text}: the same key as {x.text}; give two different knobs")
    drive = [a for a in (x, y) if a.is_drive]
    derived = [a for a in drive if a.key in DERIVED_KEYS]
    if hold is not None:
        if not drive:
            raise UserError(
                f"--hold {hold.removeprefix('drive.')}: neither axis is a drive quantity (amplitude, "
                "frequency, gamma, drive_velocity); drop --hold"
            )
        same = next((a for a in drive if a.key == hold), None)
        if same is not None:
            raise UserError(
                f"--hold {hold.removeprefix('drive.')}: it is the axis {same.text}; hold another drive quantity"
            )
        if len(drive) == 2:
            raise UserError(
                f"--hold {hold.removeprefix('drive.')}: both axes are drive quantities, which fix the "
                "drive already; drop --hold"
            )
        return hold
    if derived and len(drive) == 1:
        return FREQUENCY
    return None


def omega_of(frequency: float) -> float:
    """ω = 2π f (rad/s)."""
    return 2.0 * math.pi * frequency


def drive_quantities(amplitude: float, frequency: float, gravity: float, width: float) -> dict[str, float]:
    """The four drive quantities of a drive (A cm, f Hz) in a container of width L (cm) under gravity g (cm/s²)."""
    w = omega_of(frequency)
    return {
        AMPLITUDE: amplitude,
        FREQUENCY: frequency,
        GAMMA: amplitude * w * w / gravity,
        DRIVE_VELOCITY: amplitude * w / math.sqrt(gravity * width),
    }


def drive_from(given: Mapping[str, float], gravity: float, width: float) -> tuple[float, float]:
    """(A cm, f Hz) from exactly two of the drive quantities (canonical keys), g (cm/s²) and L (cm).

    Γ = A ω²/g and v = A ω/√(gL): A and Γ give ω = √(Γ g/A); A and v give ω = v √(gL)/A; f and Γ give A = Γ g/ω²;
    f and v give A = v √(gL)/ω; Γ and v give ω = (Γ/v) √(g/L), then A = v √(gL)/ω.
    """
    if len(given) != 2 or not set(given) <= set(DRIVE_KEYS):
        raise ValueError(f"need two drive quantities, got {sorted(given)}")
    root = math.sqrt(gravity * width)
    if AMPLITUDE in given and FREQUENCY in given:
        return float(given[AMPLITUDE]), float(given[FREQUENCY])
    if AMPLITUDE in given:
        a = float(given[AMPLITUDE])
        w = math.sqrt(given[GAMMA] * gravity / a) if GAMMA in given else given[DRIVE_VELOCITY] * root / a
        return a, w / (2.0 * math.pi)
    if FREQUENCY in given:
        f = float(given[FREQUENCY])
        w = omega_of(f)
        a = given[GAMMA] * gravity / w**2 if GAMMA in given else given[DRIVE_VELOCITY] * root / w
        return a, f
    w = given[GAMMA] / given[DRIVE_VELOCITY] * math.sqrt(gravity / width)
    return given[DRIVE_VELOCITY] * root / w, w / (2.0 * math.pi)


def resolve(spec: Spec, values: Mapping[str, Value], hold: str | None) -> dict[str, Value]:
    """The spec overrides of a point whose axes have ``values`` (canonical key → value).

    Plain keys are overrides as they are; with a derived drive (``hold`` set), A and f are computed from the drive
    quantities among ``values`` and the held one (its value in ``spec``, with gravity and width of the point) and
    both written as ``drive.amplitude`` / ``drive.frequency``.
    """
    plain = {k: v for k, v in values.items() if k not in DERIVED_KEYS}
    drive = {k: float(v) for k, v in values.items() if k in DRIVE_KEYS}
    if hold is None and len(drive) < 2 and not any(k in DERIVED_KEYS for k in values):
        return plain
    s = spec.system
    gravity = float(plain.get("system.gravity", s.gravity))
    width = float(plain.get("system.width", s.width))
    if hold is not None:
        held = drive_quantities(spec.drive.amplitude, spec.drive.frequency, gravity, width)[hold]
        drive[hold] = held
    a, f = drive_from(drive, gravity, width)
    out = {k: v for k, v in plain.items() if k not in (AMPLITUDE, FREQUENCY)}
    return {**out, AMPLITUDE: a, FREQUENCY: f}
