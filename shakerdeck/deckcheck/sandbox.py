"""The engine check's scratch copy: what LAMMPS (``-skiprun``) or LIGGGHTS (``run 0``) reads, made harmless.

``-skiprun`` still executes every command but ``run``/``minimize``, so the copy of each deck file (the deck and
the files it ``include``s or ``jump``s to) is rewritten before the engine sees it:

* commands that run code (:func:`shakerdeck.deckcheck.side_effects.runs_code`: ``shell``, ``python``, Python styles,
  ``plugin load`` of anything but shakerdeck's own plugin, MDI/i-PI) are commented out (``shell mkdir`` of
  folders inside the copy makes them there instead); so are ``if`` and ``run ... every`` when a command they
  carry would be;
* a relative path that leaves the deck's folder (``../DEM/log.liggghts``, ``read_data ../x``) is kept: the copy of
  the deck's folder sits as deep in the scratch folder as the deck's ``..`` paths reach, so such a path lands in
  the scratch folder at the same relative place (with a copy of the file it names where that is readable);
* every other word that names a path outside the deck's folder (absolute, ``~``, more ``..`` than
  :data:`MAX_UP`) is replaced by a file in the scratch folder (a copy where it is a readable file; one file per
  path), so reads still work and writes stay inside;
* ``processors Px Py Pz`` asking for more than one rank becomes ``processors * * *``: the check runs on one rank;
* a file that is not UTF-8 is read as Latin-1 and written back byte for byte;
* a command whose words depend on a variable this module cannot pin down (defined twice, changed by ``next``,
  ``getenv``/``python``/``file`` styles, ...) is commented out unless it is one that never writes or runs code
  (:data:`NO_SIDE_EFFECTS`; ``run`` becomes ``run 0``): its substitution could produce a path or a command.

The engine then runs in a throw-away scratch folder; relative outputs land there and vanish with it. Each
change is reported as an ``info`` finding on the original line.
"""

from __future__ import annotations

import math
import posixpath
import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from shakerdeck.deck.parse import closing_paren, split_words, strip_comment
from shakerdeck.deckcheck.material import number
from shakerdeck.deckcheck.side_effects import (
    INPUT_COMMANDS,
    carried_commands,
    deck_path,
    is_file,
    is_outside,
    runs_code,
)

OUTSIDE_DIR = "_outside"  # where the copy's replacements of outside paths live
COMMENT = "# shakerdeck engine check, not run:"
# commands that neither write files nor run code whatever their words: kept with a variable this check cannot
# pin down (any other such command is commented out; `run` becomes `run 0`)
NO_SIDE_EFFECTS = frozenset(
    {
        "angle_coeff",
        "angle_style",
        "atom_modify",
        "atom_style",
        "bond_coeff",
        "bond_style",
        "boundary",
        "change_box",
        "comm_modify",
        "comm_style",
        "communicate",
        "compute_modify",
        "create_atoms",
        "create_box",
        "delete_atoms",
        "delete_bonds",
        "dielectric",
        "dihedral_coeff",
        "dihedral_style",
        "dimension",
        "displace_atoms",
        "dump_modify",
        "fix_modify",
        "group",
        "improper_coeff",
        "improper_style",
        "kspace_modify",
        "kspace_style",
        "label",
        "lattice",
        "mass",
        "min_modify",
        "min_style",
        "minimize",
        "molecule",
        "neigh_modify",
        "neighbor",
        "newton",
        "next",
        "pair_coeff",
        "pair_modify",
        "processors",
        "read_data",
        "read_dump",
        "read_restart",
        "region",
        "replicate",
        "reset_timestep",
        "run_style",
        "set",
        "special_bonds",
        "thermo",
        "thermo_modify",
        "thermo_style",
        "timestep",
        "uncompute",
        "undump",
        "unfix",
        "units",
        "variable",
        "velocity",
        "compute",
        "create_bonds",
        "reset_atoms",
    }
)
NUMERIC_STYLES = frozenset({"equal", "loop", "uloop", "internal", "timer"})  # substituted as a number
TEXT_STYLES = frozenset({"string", "index", "universe", "world"})  # text, known if one value
MAX_DEPTH = 20
MAX_UP = 6  # the most `..` levels a relative path may climb and still be mirrored into the scratch folder


def decode(data: bytes) -> tuple[str, str]:
    """``(text, encoding)`` of a deck file's bytes: UTF-8, else Latin-1 (which reads any bytes and writes them
    back unchanged)."""
    try:
        return data.decode("utf-8"), "utf-8"
    except UnicodeDecodeError:
        return data.decode("latin-1"), "latin-1"


def first_bad_line(data: bytes) -> int:
    """The 1-based line of the first byte that is not UTF-8."""
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as e:
        return data[: e.start].count(b"\n") + 1
    return 1


def up_levels(word: str) -> int | None:
    """How many folders a relative path climbs above its start (``../a/../../b``: 2); ``None`` for an absolute or
    ``~`` path."""
    if word.startswith(("/", "~")):
        return None
    parts = PurePosixPath(posixpath.normpath(word)).parts
    return next((k for k, part in enumerate(parts) if part != ".."), len(parts))


@dataclass(frozen=True)
class Change:
    """One change made to the scratch copy: the original file and line, and what was done."""

    file: Path
    line: int
    message: str


@dataclass
class _Block:
    """A logical command: its physical lines ``first``..``last`` (0-based, inclusive) and its text."""

    first: int
    last: int
    text: str

    @property
    def words(self) -> tuple[str, ...]:
        return split_words(self.text) if self.text else ()


def blocks(lines: list[str]) -> list[_Block]:
    """Logical commands as LAMMPS joins them: ``&`` continues a line, a triple-quoted string spans lines."""
    out: list[_Block] = []
    i = 0
    while i < len(lines):
        first, raw = i, lines[i]
        while (raw.rstrip().endswith("&") or raw.count('"""') % 2 == 1) and i + 1 < len(lines):
            i += 1
            raw = (raw.rstrip()[:-1] if raw.rstrip().endswith("&") else raw) + " " + lines[i]
        if raw.rstrip().endswith("&"):
            raw = raw.rstrip()[:-1]
        out.append(_Block(first, i, strip_comment(raw).strip()))
        i += 1
    return out


def unquoted(text: str) -> str:
    """``text`` without its quoted parts (triple, double and single quotes), where LAMMPS substitutes ``$``."""
    return re.sub(r'"""[\s\S]*?(?:"""|$)|"[^"]*(?:"|$)|\'[^\']*(?:\'|$)', " ", text)


def _join(words: list[str]) -> str:
    """Words back into a command line, quoted where needed."""
    out = []
    for w in words:
        if w and not re.search(r"[\s#&'\"]", w):
            out.append(w)
        elif '"' not in w:
            out.append(f'"{w}"')
        elif "'" not in w:
            out.append(f"'{w}'")
        else:
            out.append(f'"""{w}"""')
    return " ".join(out)


@dataclass
class Stager:
    """Writes the neutralised copy of a deck and of the deck files it reads into ``dest``."""

    deck: Path
    dest: Path
    variables: dict[str, str] | None = None
    plugin: Path | None = None
    max_bytes: int = 200_000_000
    changes: list[Change] = field(default_factory=list)
    rewritten: dict[str, tuple[Path, int]] = field(default_factory=dict)  # staged line -> original file, line
    names: dict[str, str] = field(default_factory=dict)  # a scratch file -> the outside path it stands for
    _seen: dict[Path, Path] = field(default_factory=dict)
    _outside: int = 0
    _scratch_names: dict[str, str] = field(default_factory=dict)  # outside path -> its scratch file
    encodings: dict[Path, str] = field(default_factory=dict)  # the deck files read as Latin-1
    up: int = field(default=0, init=False)  # how many folders the deck's `..` paths climb (set on reading it)

    def __post_init__(self) -> None:
        self.root = self.deck.parent
        self._trusted_variables()
        # the copy of the deck's folder sits as deep as its `..` paths climb: dest/<last folders>/<deck folder>
        self.scratch = self.dest
        self.up = max(0, min(self.up, MAX_UP, len(self.root.parts) - 2))  # never up to `/` itself
        self.dest = (
            self.scratch / Path(*self.root.parts[len(self.root.parts) - self.up - 1 :])
            if self.up
            else self.scratch / "deck"
        )

    def mirrored(self, word: str) -> bool:
        """Whether ``word`` is a relative path leaving the deck's folder that the scratch copy keeps as it is."""
        lvl = up_levels(word) if is_outside(word) else None
        return lvl is not None and 0 < lvl <= self.up

    # -- variables -----------------------------------------------------------------------------------------

    def _trusted_variables(self) -> None:
        """Sort the deck's variables (over the deck and the files it includes) into those that always give a
        number (``self.numeric``: every definition equal, loop, uloop, internal or timer style) and those whose
        text is known at every use (``self.known``: ``-var`` values, and string or one-valued
        index/universe/world variables defined once, never stepped by ``next``, whose own variables are known);
        any other variable could expand to anything."""
        defs: list[tuple[str, ...]] = []
        styles: dict[str, set[str]] = {}
        stepped: set[str] = set()
        every = self._all_words(self.deck, 0, set())
        for words in every:
            if words[0] == "variable" and len(words) >= 3:
                defs.append(words)
                styles.setdefault(words[1], set()).add(words[2] if words[2] != "delete" else "string")
            elif words[0] == "next":
                stepped.update(words[1:])
        given = self.variables or {}
        self.known: dict[str, str] = dict(given)
        self.numeric = {n for n, st in styles.items() if n not in given and st <= NUMERIC_STYLES}
        count = {n: sum(w[1] == n for w in defs) for n in styles}
        for words in defs:
            name, style = words[1], words[2]
            if name in given or count[name] != 1 or name in stepped or style not in TEXT_STYLES:
                continue  # an index variable's redefinition is ignored by LAMMPS: -var wins
            values = [self._substitute(w) for w in words[3:]]
            if any(x is None or x[1] for x in values) or (style != "string" and len(values) != 1):
                continue
            self.known[name] = " ".join(x[0] for x in values if x is not None)
        levels = []
        for words in every:
            for w in words[1:]:
                sub = self._substitute(w) if "$" in w else (w, False)
                lvl = up_levels(sub[0]) if sub is not None and not sub[1] and is_outside(sub[0]) else None
                if lvl is not None and lvl <= MAX_UP:  # a deeper climb gets a scratch file instead
                    levels.append(lvl)
        self.up = max(levels, default=0)

    def _substitute(self, text: str) -> tuple[str, bool] | None:
        """``text`` with ``$x``, ``${x}`` and ``$(expr)`` replaced: a known variable by its text, a number (a
        numeric variable, an immediate expression) by ``0`` (the flag says so: the text is then only fit for
        checking); ``None`` when a variable could expand to anything."""
        out: list[str] = []
        placeholder = False
        i = 0
        while i < len(text):
            if text[i] != "$" or i + 1 == len(text):
                out.append(text[i])
                i += 1
                continue
            nxt = text[i + 1]
            if nxt == "(":
                j = closing_paren(text, i + 1)
                out.append("0")
                placeholder, i = True, j + 1
                continue
            if nxt == "{":
                j = text.find("}", i + 2)
                if j < 0:
                    return None
                name, i = text[i + 2 : j], j + 1
            else:
                name, i = nxt, i + 2
            if name in self.known:
                out.append(self.known[name])
            elif name in self.numeric:
                out.append("0")
                placeholder = True
            else:
                return None
        return "".join(out), placeholder

    def _all_words(self, file: Path, depth: int, seen: set[Path]) -> list[tuple[str, ...]]:
        if depth > MAX_DEPTH or file in seen:
            return []
        seen.add(file)
        try:
            lines = decode(file.read_bytes())[0].splitlines()
        except OSError:
            return []
        out: list[tuple[str, ...]] = []
        for b in blocks(lines):
            words = b.words
            if not words:
                continue
            out.append(words)
            if words[0] in INPUT_COMMANDS and len(words) > 1 and "$" not in words[1] and words[1] != "SELF":
                src = self._resolved(words[1])
                if src is not None and is_file(src):
                    out += self._all_words(src, depth + 1, seen)
        return out

    def _resolve(self, text: str) -> tuple[str, ...] | None:
        """Words of ``text`` as the engine will see them after substituting ``$`` outside quotes (numbers as
        ``0``), for checking; ``None``: a variable could expand to anything."""
        if "$" not in unquoted(text):
            return split_words(text)
        sub = self._substitute(text)
        return split_words(sub[0]) if sub is not None else None

    # -- files ---------------------------------------------------------------------------------------------

    def _source(self, word: str) -> Path | None:
        return deck_path(word, self.root)

    def _resolved(self, word: str) -> Path | None:
        """``word``'s file, symlinks resolved (``None``: no such path can be formed or resolved)."""
        src = self._source(word)
        try:
            return src.resolve() if src is not None else None
        except (OSError, RuntimeError):
            return None

    def _scratch_file(self, word: str) -> str:
        """A relative name in the scratch copy standing for the outside path ``word`` (a copy if readable; the
        same name for every use of the same path, so that what one command writes the next can read)."""
        if word in self._scratch_names:
            return self._scratch_names[word]
        self._outside += 1
        name = PurePosixPath(word).name or "file"
        rel = f"{OUTSIDE_DIR}/{self._outside}-{name}"
        self.names[rel] = word
        (self.dest / OUTSIDE_DIR).mkdir(exist_ok=True)
        src = self._source(word)
        try:
            if src is not None and is_file(src) and src.stat().st_size <= self.max_bytes:
                shutil.copyfile(src, self.dest / rel)
        except OSError:
            pass
        self._scratch_names[word] = rel
        return rel

    def _copy_read(self, word: str) -> None:
        """Copy an existing file named by ``word`` relative to the deck's folder (a data file, a mesh; also one a
        mirrored ``..`` path names) into the copy; make the folder an output path names where it exists."""
        if not word or "\x00" in word:
            return
        src, dst = self.root / word, Path(posixpath.normpath(self.dest / word))
        try:
            if src.parent.is_dir() and dst.parent != self.dest:
                dst.parent.mkdir(parents=True, exist_ok=True)
            if (
                "*" not in word
                and is_file(src)
                and src.stat().st_size <= self.max_bytes
                and src.resolve() not in self._seen
                and not dst.exists()
            ):
                shutil.copy2(src, dst)
        except (OSError, RuntimeError, ValueError):
            pass

    def stage(self) -> Path:
        """Write the copy of the deck (and what it reads); returns the staged deck."""
        self.dest.mkdir(parents=True, exist_ok=True)
        for sub in self.root.iterdir():
            if sub.is_dir() and not sub.name.startswith("."):
                (self.dest / sub.name).mkdir(exist_ok=True)
        self._stage_file(self.deck, self.deck.name, 0)
        return self.dest / self.deck.name

    def _copy_input(self, word: str, depth: int) -> str:
        """Stage an included file named ``word``; returns the name the copy is read by."""
        outside = is_outside(word) and not self.mirrored(word)
        src = self._resolved(word)
        if src is None or not is_file(src):
            return self._scratch_file(word) if outside else word  # the engine reports it missing
        if src in self._seen:
            return str(self._seen[src])
        rel = self._scratch_file(word) if outside else word
        self._seen[src] = Path(rel)
        self._stage_file(src, rel, depth + 1)
        return rel

    def _stage_file(self, src: Path, rel: str, depth: int) -> None:
        try:
            data = src.read_bytes()
        except OSError:
            return
        text, encoding = decode(data)
        lines = text.splitlines()
        if encoding != "utf-8":  # the static rule `encoding` says so; the engine gets the file's own bytes
            self.encodings[src] = encoding
        self._seen.setdefault(src.resolve(), Path(rel))
        out = list(lines)
        for b in blocks(lines):
            if not b.text:
                continue
            new = self._neutralise(src, b, depth)
            if new is not None:
                out[b.first] = new
                self.rewritten[" ".join(new.split())] = (src, b.first + 1)
                for k in range(b.first + 1, b.last + 1):
                    out[k] = ""
        target = Path(posixpath.normpath(self.dest / rel))
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(("\n".join(out) + "\n").encode(encoding))

    # -- commands ------------------------------------------------------------------------------------------

    def _note(self, src: Path, b: _Block, message: str) -> None:
        self.changes.append(Change(src, b.first + 1, f"engine check: {message}"))

    def _comment(self, src: Path, b: _Block, why: str) -> str:
        self._note(src, b, f"not run in the scratch copy (commented out): {why}")
        return f"{COMMENT} {b.text}".rstrip("&").rstrip()

    def _neutralise(self, src: Path, b: _Block, depth: int) -> str | None:
        """The replacement line of block ``b`` (``None``: kept as it is)."""
        words = self._resolve(b.text)
        raw_name = b.words[0] if b.words else ""
        if words is None:
            name = raw_name
            if "$" in name or name not in NO_SIDE_EFFECTS:
                if name == "run":
                    self._note(src, b, "`run` with a variable this check cannot pin down became `run 0`")
                    return "run 0"
                return self._comment(
                    src,
                    b,
                    f"`{name}` uses a variable whose value this check cannot pin down, "
                    "so it could write a file or run a command",
                )
            return None
        if not words:
            return None
        name = words[0]
        why = self._danger(words)
        if why is not None:
            if name == "shell":
                made = self._mkdir(words)
                if made:
                    self._note(
                        src,
                        b,
                        f"`shell {' '.join(words[1:])}` not run; made the folder(s) "
                        f"{', '.join(made)} in the scratch copy instead",
                    )
                    return f"{COMMENT} {b.text}".rstrip("&").rstrip()
            return self._comment(src, b, why)
        if name == "processors" and len(words) >= 4 and words[1:4] != ("*", "*", "*"):
            grid = [1.0 if w == "*" else number(w) for w in words[1:4]]
            if None in grid or math.prod(grid) != 1:  # type: ignore[arg-type]
                self._note(
                    src,
                    b,
                    f"`processors {' '.join(words[1:4])}` asks for more than one MPI rank; the "
                    "engine check runs on one rank, with `processors * * *`",
                )
                return _join(["processors", "*", "*", "*", *words[4:]])
        new = list(words)
        changed, kept = [], []
        for k, w in enumerate(words[1:], start=1):
            if name == "jump" and k == 1 and w == "SELF":
                continue
            if name in INPUT_COMMANDS and k == 1 and "$" not in w:
                rel = self._copy_input(w, depth)
                if rel != w:
                    new[k] = rel
                    changed.append(w)
                elif self.mirrored(w):
                    kept.append(w)
                continue
            if self.mirrored(w) and not (name == "plugin" and self._our_plugin(words)):
                self._copy_read(w)
                kept.append(w)
            elif is_outside(w) and not (name == "plugin" and self._our_plugin(words)):
                new[k] = self._scratch_file(w)
                changed.append(w)
            elif not is_outside(w):
                self._copy_read(w)
        if kept:
            self._note(
                src,
                b,
                f"{', '.join(kept)} outside the deck's folder: kept, the scratch copy holds the same "
                "relative place (with a copy where it is a readable file), so nothing outside is "
                "written",
            )
        if not changed:
            return None
        sub = self._substitute(b.text) if "$" in unquoted(b.text) else None
        if sub is not None and sub[1]:  # the rewritten line would carry the placeholder numbers
            return self._comment(
                src,
                b,
                f"`{name}` names {', '.join(changed)} outside the deck's folder in a line with numeric variables",
            )
        self._note(
            src,
            b,
            f"{', '.join(changed)} outside the deck's folder: replaced by a file in the "
            "scratch folder (a copy where it is a readable file), so nothing outside is written",
        )
        return _join(new)

    def _danger(self, words: tuple[str, ...]) -> str | None:
        """Why ``words`` must not run (code, or a carried command that could not be checked), else ``None``."""
        if words[0] == "plugin" and words[1:2] == ("load",) and not self._our_plugin(words):
            return f"`plugin load` loads compiled code other than shakerdeck's plugin ({self.plugin or 'not built'})"
        why = runs_code(words)
        if why is not None:
            return f"`{words[0]}` {why}"
        for c in carried_commands(words):
            sub = self._substitute(c)  # the carrier substitutes its commands when it runs them
            inner = split_words(sub[0]) if sub is not None else None
            if inner is None:
                return f"`{words[0]}` carries a command with a variable this check cannot pin down ({c})"
            if not inner:
                continue
            if (
                runs_code(inner)
                or any(is_outside(w) for w in inner[1:])
                or (inner[0] in INPUT_COMMANDS and inner[1:2] != ("SELF",))
            ):
                return f"`{words[0]}` carries `{c}`, which could write outside the scratch copy or run code"
        return None

    def _our_plugin(self, words: tuple[str, ...]) -> bool:
        if self.plugin is None or len(words) < 3 or words[1] != "load":
            return False
        return self._resolved(words[2]) == self.plugin.resolve()

    def _mkdir(self, words: tuple[str, ...]) -> list[str]:
        """``shell mkdir [-p] DIR...`` of folders inside the deck's folder: made in the copy (``[]``: not such)."""
        if len(words) < 3 or words[1] != "mkdir":
            return []
        dirs = [w for w in words[2:] if w != "-p"]
        if not dirs or any(w.startswith("-") or is_outside(w) or "$" in w for w in dirs):
            return []
        for d in dirs:
            (self.dest / d).mkdir(parents=True, exist_ok=True)
        return dirs
