"""Names in exported files: one reversible escaping scheme for every target, and the
comment header every exported file starts with.

The escaping scheme
-------------------
A name is written unchanged when the target can take it: it matches the target's
identifier syntax, is not one of its keywords (:class:`NameScheme.reserved`, compared
case-insensitively for targets that read keywords so, like LTLMoP's structured English),
and does not start with the escape prefix ``pc_``. Every other name is written as

    ``pc_`` + the name with each character mangled:
    letters and digits stay, ``_`` becomes ``__``, any other character ``c`` becomes
    ``_<hex code of c>_`` (lowercase hex, e.g. ``-`` → ``_2d_``, ``@`` → ``_40_``).

Examples: ``next`` → ``pc_next`` (a Spectra keyword), ``isr-demo`` → ``pc_isr_2d_demo``,
``x@0.0.3`` → ``pc_x_40_0_2e_0_2e_3``, ``pc_x`` → ``pc_pc__x``. The result is an
identifier in every target (letters, digits and ``_``, starting with a letter), different
from every unescaped name (those never start with ``pc_``) and from every other escaped
name (the mangling is injective), so one file never confuses two names. The scheme does not
depend on the target, so :func:`unescape_name` maps any escaped name back without knowing
where it came from; names that do not start with ``pc_`` are returned unchanged.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field

import playcall
from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.spec.model import GR1Spec

__all__ = [
    "ESCAPE_PREFIX",
    "NameScheme",
    "NameTable",
    "escape_always",
    "header_lines",
    "unescape_name",
    "words",
]

ESCAPE_PREFIX = "pc_"
_HEX = re.compile(r"[0-9a-f]+")


def words(text: str) -> frozenset[str]:
    """The whitespace-separated words of ``text`` (keyword tables)."""
    return frozenset(text.split())


def escape_always(name: str) -> str:
    """``pc_`` + the mangled name (see the module docstring), whatever the target."""
    out = [ESCAPE_PREFIX]
    for ch in name:
        if ch.isascii() and ch.isalnum():
            out.append(ch)
        elif ch == "_":
            out.append("__")
        else:
            out.append(f"_{ord(ch):x}_")
    return "".join(out)


def unescape_name(name: str) -> str:
    """The original of a name written by any playcall exporter (the inverse of the
    escaping); a name without the ``pc_`` prefix is returned unchanged. Raises
    ``ValueError`` for a ``pc_`` name that no exporter can have written."""
    if not name.startswith(ESCAPE_PREFIX):
        return name
    body = name[len(ESCAPE_PREFIX) :]
    out: list[str] = []
    i = 0
    while i < len(body):
        ch = body[i]
        if ch != "_":
            if not (ch.isascii() and ch.isalnum()):
                raise ValueError(f"{name!r} is not an escaped name (character {ch!r})")
            out.append(ch)
            i += 1
            continue
        if body.startswith("__", i):
            out.append("_")
            i += 2
            continue
        end = body.find("_", i + 1)
        code = body[i + 1 : end] if end > 0 else ""
        if not _HEX.fullmatch(code):
            raise ValueError(f"{name!r} is not an escaped name (bad escape at {i})")
        out.append(chr(int(code, 16)))
        i = end + 1
    return "".join(out)


@dataclass(frozen=True, slots=True)
class NameScheme:
    """What names one target accepts."""

    target: str
    valid: re.Pattern[str]
    reserved: frozenset[str] = frozenset()
    case_insensitive: bool = False
    reserved_pattern: re.Pattern[str] | None = None  # more reserved names (e.g. bit0)

    def needs_escape(self, name: str) -> bool:
        key = name.lower() if self.case_insensitive else name
        if key.startswith(ESCAPE_PREFIX):
            return True
        if not self.valid.fullmatch(name):
            return True
        if key in self._reserved_keys:
            return True
        return self.reserved_pattern is not None and bool(self.reserved_pattern.fullmatch(name))

    @property
    def _reserved_keys(self) -> frozenset[str]:
        if self.case_insensitive:
            return frozenset(word.lower() for word in self.reserved)
        return self.reserved

    def escape(self, name: str) -> str:
        return escape_always(name) if self.needs_escape(name) else name


@dataclass
class NameTable:
    """The printed name of every name of one file (variables, enum values, derived names
    such as bits), all through one :class:`NameScheme`; checks that no two differ only
    in the target's eyes."""

    scheme: NameScheme
    source: str = "<spec>"
    printed: dict[str, str] = field(default_factory=dict)
    _owner: dict[str, str] = field(default_factory=dict)

    def add(self, name: str) -> str:
        if name in self.printed:
            return self.printed[name]
        out = self.scheme.escape(name)
        key = out.lower() if self.scheme.case_insensitive else out
        other = self._owner.get(key)
        if other is not None and other != name:
            raise InputError(
                [
                    Diagnostic(
                        SourceLocation(self.source, field=name),
                        f"the names {other!r} and {name!r} would both be written as "
                        f"{out!r} in {self.scheme.target}",
                        "rename one of them",
                        "export-name-clash",
                    )
                ]
            )
        self._owner[key] = name
        self.printed[name] = out
        return out

    def add_all(self, names: Iterable[str]) -> None:
        for name in names:
            self.add(name)

    def __call__(self, name: str) -> str:
        """The printed form of a name already added (adds it if new)."""
        return self.printed[name] if name in self.printed else self.add(name)

    def escaped(self) -> list[tuple[str, str]]:
        """``(original, printed)`` for every name that was escaped, in insertion order."""
        return [(k, v) for k, v in self.printed.items() if k != v]


def _one_line(text: str) -> str:
    return " ".join(text.split())


def header_lines(
    spec: GR1Spec, fmt: str, comment: str, names: NameTable | None = None
) -> list[str]:
    """The comment lines every exported file starts with: the format, the playcall
    version, the playbook (name and source) and the escaped names, if any."""
    source = _one_line(spec.source) or "-"
    lines = [
        f"{comment} {fmt} exported by playcall {playcall.__version__}",
        f"{comment} playbook: {_one_line(spec.name)} (source: {source})",
    ]
    if names is not None:
        escaped = names.escaped()
        if escaped:
            lines.append(
                f"{comment} escaped names (pc_ scheme, playcall.export.unescape_name maps back):"
            )
            for original, printed in escaped:
                lines.append(f"{comment}   {printed} = {_one_line(original)}")
    return lines
