"""Hold ``lint`` to a corpus of real decks: per-deck expected findings reviewed by hand, planted mistakes, and
inputs that must not crash it (the corpus itself is ``tests/deckcheck/corpus/``; see its README). The harness of
``tests/deckcheck/test_lint_corpus.py`` and ``python -m benchmarks lint_corpus``; not part of the package.

The corpus folder holds ``decks.json`` (each deck: path, engine, whether the engine accepts it and how that is
known, ``-var`` values), one ``expected/<deck>.txt`` per deck and ``sources.json`` (where each file came from).
An expected file has one line per finding, ``LINE SEVERITY RULE right|false | reason``; ``#`` starts a comment.
"""

from __future__ import annotations

import json
import os
import tempfile
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shakerdeck.deckcheck.finding import Finding, Severity
from shakerdeck.deckcheck.runner import lint_deck
from shakerdeck.errors import UserError


@dataclass(frozen=True)
class Expected:
    """One hand-reviewed finding: where, how bad, which rule, whether it is right, and why."""

    line: int
    severity: str
    rule: str
    right: bool
    reason: str

    @property
    def key(self) -> tuple[int, str, str]:
        """``(line, severity, rule)``, what a finding is compared by."""
        return (self.line, self.severity, self.rule)


@dataclass(frozen=True)
class Deck:
    """A corpus deck: its path, engine, whether the engine accepts it (and the evidence), ``-var`` values."""

    path: Path
    rel: str
    engine: str
    accepted: bool
    evidence: str
    variables: dict[str, str]

    @property
    def expected_file(self) -> Path:
        """``expected/<deck path with / as __>.txt`` next to ``decks.json``."""
        root = self.path.parents[len(Path(self.rel).parts) - 1]
        return root / "expected" / (self.rel.replace("/", "__") + ".txt")

    @property
    def engine_expected_file(self) -> Path:
        """``expected/<deck>.engine.txt``: the reviewed findings of ``--engine-check`` (rule ``engine``)."""
        return self.expected_file.with_suffix(".engine.txt")


def load_decks(root: Path) -> list[Deck]:
    """The decks ``root/decks.json`` lists."""
    data = json.loads((root / "decks.json").read_text())
    return [
        Deck(root / d["deck"], d["deck"], d["engine"], bool(d["accepted"]), d["evidence"], dict(d.get("vars", {})))
        for d in data["decks"]
    ]


def read_expected(path: Path) -> list[Expected]:
    """The reviewed findings of an expected file.

    Raises
    ------
    UserError
        For a line that is not ``LINE SEVERITY RULE right|false | reason`` (a reason is required).
    """
    out = []
    for n, raw in enumerate(path.read_text().splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        head, sep, reason = line.partition("|")
        words = head.split()
        if (
            not sep
            or len(words) != 4
            or not words[0].isdigit()
            or words[3] not in ("right", "false")
            or not reason.strip()
        ):
            raise UserError(f"{path}:{n}: expected `LINE SEVERITY RULE right|false | reason`, got {raw!r}")
        out.append(Expected(int(words[0]), words[1], words[2], words[3] == "right", reason.strip()))
    return out


def lint_corpus_deck(deck: Deck) -> list[Finding]:
    """Lint one corpus deck as its engine would read it (its ``-var`` values), without the engine."""
    return lint_deck(deck.path, engine=deck.engine, env={}, variables=deck.variables)


def engine_corpus_deck(deck: Deck) -> list[Finding]:
    """The ``engine`` findings of ``--engine-check`` on one corpus deck, by line and severity."""
    from shakerdeck.deckcheck.engine_check import engine_parse

    found = engine_parse(deck.path, engine=deck.engine, variables=deck.variables or None)
    return sorted(found, key=lambda f: (f.line, str(f.severity)))


def key(f: Finding) -> tuple[int, str, str]:
    """``(line, severity, rule)`` of a finding."""
    return (f.line, str(f.severity), f.rule)


# ------------------------------------------------------------------------------------------------------------
# planted mistakes: one per copy of a valid deck


@dataclass(frozen=True)
class Plant:
    """A mistake planted into a copy of corpus deck ``deck``: ``old`` replaced by ``new``; ``rule`` must report
    it on the first line of the changed deck that starts with ``needle``."""

    name: str
    deck: str
    old: str
    new: str
    rule: str
    needle: str
    severity: str = "error"


PLANTS: tuple[Plant, ...] = (
    Plant(
        "no ghost velocities with a granular pair style",
        "lammps/pour/in.pour.2d",
        "comm_modify\tvel yes\n",
        "",
        "comm-vel",
        "pair_style",
        "error",
    ),
    Plant(
        "double integration",
        "lammps/granular/in.pour.flatwall",
        "fix             1 all nve/sphere\n",
        "fix             1 all nve/sphere\nfix             1b all nve/sphere\n",
        "double-integration",
        "fix             1b",
        "error",
    ),
    Plant(
        "moved and integrated",
        "lammps/granular/in.sync_verlet",
        "fix             1 fine nve/sphere\n",
        "fix             1 fine nve/sphere\nfix             lift fine move linear 0 0 0.01 units box\n",
        "move-integrated",
        "fix             lift",
        "error",
    ),
    Plant(
        "2D without enforce2d",
        "lammps/pour/in.pour.2d",
        "fix             3 all enforce2d\n",
        "",
        "enforce2d",
        "dimension",
        "warning",
    ),
    Plant(
        "units box missing after a lattice that sets a spacing",
        "lammps/pour/in.pour.2d",
        "region          slab block 1.0 99.0 30 34.5 -0.5 0.5 units box",
        "lattice         sq 0.5\nregion          slab block 1.0 99.0 30 34.5 -0.5 0.5",
        "units-box",
        "region          slab",
        "warning",
    ),
    Plant(
        "time step far too large, radii from fix pour (defaults)",
        "lammps/pour/in.pour",
        "timestep\t0.001",
        "timestep\t0.01",
        "timestep",
        "timestep",
        "error",
    ),
    Plant(
        "time step far too large, radii from create_atoms + set",
        "lammps/granular/in.chute",
        "timestep            0.05",
        "timestep            1.0",
        "timestep",
        "timestep",
        "error",
    ),
    Plant(
        "time step far too large, radii from a LIGGGHTS particletemplate",
        "liggghts/packing/in.packing",
        "timestep\t0.00001",
        "timestep\t0.0005",
        "timestep",
        "timestep",
        "error",
    ),
    Plant(
        "LIGGGHTS granular deck without communicate vel yes",
        "liggghts/cohesion/in.cohesion",
        "communicate\t\tsingle vel yes\n",
        "",
        "liggghts-comm",
        "pair_style",
        "error",
    ),
    Plant(
        "a variable used before it is defined",
        "lammps/granular/in.pour.flatwall",
        "variable        boxx equal 20\n",
        "",
        "undefined-variable",
        "variable        xc1",
        "error",
    ),
)
# in.chute sets its diameters from a random per-atom variable, which no static check can know: its planted copy
# sets them to the distribution's mean first, as a deck using `create_atoms` + `set diameter` does
BASE_EDITS = {
    "lammps/granular/in.chute": (
        "set                 group all diameter v_diameters",
        "set                 group all diameter 0.5",
    )
}


def planted_text(root: Path, plant: Plant) -> tuple[str, str]:
    """(base text, planted text) of ``plant``'s deck."""
    base = (root / plant.deck).read_text()
    if plant.deck in BASE_EDITS:
        old, new = BASE_EDITS[plant.deck]
        base = base.replace(old, new, 1)
    if plant.old not in base:
        raise UserError(f"planted mistake {plant.name!r}: {plant.old!r} is not in {plant.deck}")
    return base, base.replace(plant.old, plant.new, 1)


def _lint_text(root: Path, rel: str, text: str, deck: Deck | None) -> list[Finding]:
    """Lint ``text`` written next to corpus deck ``rel`` (so that its data files are found), then remove it."""
    folder = (root / rel).parent
    fd, name = tempfile.mkstemp(prefix=".planted-", dir=folder)
    path = Path(name)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        return lint_deck(path, engine=deck.engine if deck else None, env={}, variables=deck.variables if deck else None)
    finally:
        path.unlink(missing_ok=True)


def plant_result(root: Path, plant: Plant, decks: dict[str, Deck]) -> tuple[bool, list[Finding]]:
    """Whether ``plant`` is found (a new finding of its rule and severity on the planted line), and the findings
    the planted copy has beyond those of its base."""
    base_text, text = planted_text(root, plant)
    deck = decks.get(plant.deck)
    before = {(f.rule, f.line) for f in _lint_text(root, plant.deck, base_text, deck)}
    after = _lint_text(root, plant.deck, text, deck)
    line = next(k for k, ln in enumerate(text.splitlines(), 1) if ln.lstrip().startswith(plant.needle))
    new = [f for f in after if (f.rule, f.line) not in before]
    found = any(f.rule == plant.rule and f.line == line and str(f.severity) == plant.severity for f in new)
    return found, new


# ------------------------------------------------------------------------------------------------------------
# inputs that must not crash lint


def hostile_inputs() -> Iterator[tuple[str, bytes]]:
    """(name, content) of decks with physically meaningless values, binary and empty files."""
    pour = (
        "units lj\natom_style sphere\nregion b block 0 10 0 10 0 10\ncreate_box 1 b\ncomm_modify vel yes\n"
        "pair_style granular\npair_coeff * * hertz/material {y} 0.5 {nu} tangential linear_history 1 1 0.5\n"
        "fix p all pour 100 1 1 region b diam one {d}\nfix g all gravity 1 vector 0 0 -1\ntimestep 0.001\n"
    )
    for y, nu, d in (
        (1e5, 1.0, 1.0),
        (1e5, -1.0, 1.0),
        (0.0, 0.3, 1.0),
        (1e5, 0.3, -1.0),
        (-1e5, 0.3, 0.0),
        (1e300, 0.3, 1e300),
        (float("inf"), 0.3, float("nan")),
    ):
        yield f"lammps hertz/material Y={y:g} nu={nu:g} diam={d:g}", pour.format(y=y, nu=nu, d=d).encode()
    ligg = (
        "units si\natom_style granular\nnewton off\ncommunicate single vel yes\nregion b block 0 1 0 1 0 1 "
        "units box\ncreate_box 2 b\nfix m1 all property/global youngsModulus peratomtype {y} {y}\n"
        "fix m2 all property/global poissonsRatio peratomtype {nu} {nu}\npair_style gran model hertz "
        "tangential history\npair_coeff * *\nfix t all particletemplate/sphere 1 atom_type 1 density constant "
        "{rho} radius constant {r}\nfix d all particledistribution/discrete 1 1 t 1.0\nfix i all insert/pack "
        "seed 1 distributiontemplate d insert_every once overlapcheck yes particles_in_region 10 region b\n"
        "timestep 1e-5\n"
    )
    for y, nu, r, rho in (
        (5e6, 1.0, 0.01, 2500),
        (5e6, -1.0, 0.01, 2500),
        (0.0, 0.3, 0.01, 2500),
        (5e6, 0.3, -0.01, 2500),
        (5e6, 0.3, 0.01, 0.0),
    ):
        yield f"liggghts Y={y:g} nu={nu:g} r={r:g} rho={rho:g}", ligg.format(y=y, nu=nu, r=r, rho=rho).encode()
    data = (
        "test\n\n2 atoms\n1 atom types\n\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nAtoms # sphere\n\n"
        "1 1 -0.1 2500 0.5 0.5 0.5\n2 1 0.0 -3 0.2 0.2 0.2\n"
    )
    yield "data file with negative and zero radii", data.encode()
    yield "empty file", b""
    yield "binary file", bytes(range(256)) * 16
    yield "not UTF-8", "units si\ntimestep 1e-5 \u00e9\u00e8\n".encode("latin-1") + b"\xff\xfe\n"
    yield "unbalanced quotes and braces", b'variable a string "unterminated\nprint ${a\nregion r block $( 1 2\n'
    yield "include loop", b"include in.deck\n"
    yield "absurd sizes", b"create_box 1e300 b\ngroup g type 1*99999999999\ndimension 1e400\nneigh_modify every nan\n"


def crash_free(root: Path | None = None) -> list[str]:
    """Lint every :func:`hostile_inputs` deck (data-file cases next to a deck that reads them); the tracebacks
    (not one-line :class:`~shakerdeck.errors.UserError`) as text, empty when none crashed."""
    crashes = []
    with tempfile.TemporaryDirectory(prefix="shakerdeck-hostile-") as tmp:
        folder = Path(tmp)
        for name, content in hostile_inputs():
            deck = folder / "in.deck"
            if name.startswith("data file"):
                (folder / "bad.data").write_bytes(content)
                deck.write_text(
                    "units si\natom_style sphere\ncomm_modify vel yes\nread_data bad.data\n"
                    "pair_style granular\npair_coeff * * hooke 1e4 0.5 tangential linear_history 1 1 0.5\n"
                    "timestep 1e-5\n"
                )
            else:
                deck.write_bytes(content)
            try:
                lint_deck(deck, env={})
            except UserError:
                pass
            except Exception:  # the point: catch every traceback
                crashes.append(f"{name}: {traceback.format_exc(limit=3)}")
    return crashes


# ------------------------------------------------------------------------------------------------------------
# the targets


@dataclass
class Score:
    """The corpus targets: errors on accepted decks, false warnings, crashes, recall on planted mistakes."""

    decks: int = 0
    accepted: int = 0
    errors_on_accepted: int = 0
    warnings: int = 0
    false_warnings: int = 0
    mismatched: list[str] | None = None
    crashes: list[str] | None = None
    planted: int = 0
    planted_found: int = 0
    timestep_checked: int = 0
    granular: int = 0

    def as_json(self) -> dict[str, Any]:
        """The score as a JSON object."""
        return dict(self.__dict__)


def score(root: Path, progress: Callable[[str], None] | None = None) -> Score:
    """Lint the whole corpus at ``root`` and compute :class:`Score`."""
    from shakerdeck.deckcheck.contact_time import shortest
    from shakerdeck.deckcheck.facts import gather
    from shakerdeck.deckcheck.rules import _impact_speed

    decks = load_decks(root)
    sc = Score(mismatched=[], crashes=[])
    for deck in decks:
        if progress:
            progress(deck.rel)
        sc.decks += 1
        found = lint_corpus_deck(deck)
        expected = read_expected(deck.expected_file)
        if [key(f) for f in found] != [e.key for e in expected]:
            sc.mismatched.append(deck.rel)  # type: ignore[union-attr]
        if deck.accepted:
            sc.accepted += 1
            sc.errors_on_accepted += sum(f.severity is Severity.ERROR for f in found)
        verdict = {e.key: e.right for e in expected}
        for f in found:
            if f.severity is Severity.WARNING:
                sc.warnings += 1
                sc.false_warnings += not verdict.get(key(f), False)
        facts = gather(deck.path, engine=deck.engine, env={}, variables=deck.variables)
        if facts.granular:
            sc.granular += 1
            sp = _impact_speed(facts)
            if shortest(facts.particles, facts.material, sp.value if sp else None, facts.heavy_types()):
                sc.timestep_checked += 1
    by_rel = {d.rel: d for d in decks}
    for plant in PLANTS:
        if progress:
            progress(f"planted: {plant.name}")
        sc.planted += 1
        sc.planted_found += plant_result(root, plant, by_rel)[0]
    sc.crashes = crash_free()
    return sc
