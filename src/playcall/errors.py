"""Typed exceptions shared by every stage, source locations, and the wording of counts
(:func:`plural`).

Library code raises these; only :mod:`playcall.cli` prints them. Every user-facing error
carries where it happened (file, line, column, field) and how to fix it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, ClassVar, Literal, TypeAlias

Severity: TypeAlias = Literal["error", "warning"]


@dataclass(frozen=True, slots=True)
class SourceLocation:
    """A place in a user's file. ``line`` and ``column`` are 1-based; 0 means unknown."""

    file: str
    line: int = 0
    column: int = 0
    field: str = ""

    def to_json(self) -> dict[str, Any]:
        """``{"file", "line", "column", "field"}``, as the JSON outputs write a place."""
        return {"file": self.file, "line": self.line, "column": self.column, "field": self.field}

    def __str__(self) -> str:
        where = self.file
        if self.line:
            where += f":{self.line}"
            if self.column:
                where += f":{self.column}"
        return where


@dataclass(frozen=True, slots=True)
class Diagnostic:
    """One problem in an input file: where, what, and how to fix it."""

    location: SourceLocation
    message: str
    fix: str = ""
    code: str = ""  # a stable identifier of the error class, e.g. "unknown-region"
    severity: Severity = "error"  # a warning does not stop the command

    def as_warning(self) -> Diagnostic:
        """The same diagnostic as a warning."""
        return replace(self, severity="warning")

    def render(self) -> str:
        field = f" [{self.location.field}]" if self.location.field else ""
        text = f"{self.location}: {self.severity}{field}: {self.message}"
        if self.fix:
            text += f"\n    fix: {self.fix}"
        return text


class PlaycallError(Exception):
    """Base class of every error playcall raises on purpose. ``exit_code`` is the
    command's exit status when the error ends it (as click's exceptions carry theirs):
    2, invalid input or usage, unless a subclass says otherwise."""

    exit_code: ClassVar[int] = 2


class VerificationFailed(PlaycallError):
    """The independent verifier rejected a synthesized controller (a bug: exit code 3).
    ``result`` is the verifier's result, with the violations."""

    exit_code: ClassVar[int] = 3

    def __init__(self, result: Any) -> None:
        self.result = result
        super().__init__(result.summary())


class InputError(PlaycallError):
    """An input file (playbook, scenario, fleet, spec) is invalid. Exit code 2."""

    def __init__(self, diagnostics: list[Diagnostic] | tuple[Diagnostic, ...]) -> None:
        self.diagnostics = tuple(diagnostics)
        super().__init__(self.render())

    def render(self) -> str:
        return "\n".join(d.render() for d in self.diagnostics)


class BackendError(PlaycallError):
    """A required backend (for example dd.cudd) is missing or misbehaves."""


class UnrealizableError(PlaycallError):
    """Raised where a realizable specification was required but it is not (exit code 1)."""

    exit_code: ClassVar[int] = 1


class VacuousSpecification(PlaycallError):
    """The specification is realizable only vacuously: the vehicle wins without its goals,
    because the assumptions can never hold (:mod:`playcall.verify.vacuity`). ``vacuity``
    (a :class:`~playcall.verify.vacuity.Vacuity`) says why, with a minimal core of the
    playbook's parts. Exit code 1, as for an unrealizable one."""

    exit_code: ClassVar[int] = 1

    def __init__(self, vacuity: Any) -> None:
        self.vacuity = vacuity
        super().__init__(vacuity.describe())


def plural(count: int, noun: str, many: str | None = None, *, grouped: bool = False) -> str:
    """``count`` and ``noun``, the noun in the plural unless the count is one: "1 vehicle",
    "3 vehicles", ``plural(2, "bus", "buses")``; ``grouped`` writes 1,234. Every message
    that prints a count uses it (no "1 vehicles", no "vehicle(s)")."""
    number = f"{count:,}" if grouped else str(count)
    return f"{number} {noun if count == 1 else (many or noun + 's')}"
