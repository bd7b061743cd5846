"""What a lint rule reports: a :class:`Finding` with its rule name and severity."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

from shakerdeck.errors import escape_controls


class Severity(StrEnum):
    """How bad a finding is (as in shellcheck and ruff).

    ``error``: LAMMPS will fail or the physics is wrong; ``warning``: legal but probably not meant; ``info``: fine
    for LAMMPS, but ``shakerdeck analyze`` cannot use what the deck writes.
    """

    ERROR = "error"
    WARNING = "warning"
    INFO = "info"


@dataclass(frozen=True)
class Finding:
    """One finding: where (file, 1-based line), which rule, how bad, what to do."""

    file: Path
    line: int
    rule: str
    severity: Severity
    message: str

    def __str__(self) -> str:
        """``file:line: severity: message [rule]`` on one line (control characters from the deck escaped)."""
        return escape_controls(f"{self.file}:{self.line}: {self.severity}: {self.message} [{self.rule}]")

    def as_json(self) -> dict[str, Any]:
        """The finding as a JSON object: file, line, rule, severity, message."""
        return {
            "file": str(self.file),
            "line": self.line,
            "rule": self.rule,
            "severity": str(self.severity),
            "message": self.message,
        }
