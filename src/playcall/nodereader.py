"""Validated values out of YAML nodes, for every file format playcall reads.

:mod:`playcall.playbook.yamlsrc` composes a YAML text into PyYAML nodes that keep their
line and column. :class:`NodeReader` reads values out of those nodes (mappings without
duplicate keys, lists, strings, numbers, integers, booleans, choices) and reports every
problem as a :class:`~playcall.errors.Diagnostic` with the file, line and column of the
offending node, its field path (``vehicles.uav-1.start``), a stable code and a fix. The
playbook loader and the fleet loader (and the readers that they hand it to: the vehicle
model, the team constraints) read through one NodeReader, and so do the scenario and
classifier files (each with its own codes, :attr:`NodeReader.codes`), so that the same
YAML gets the same diagnostic in every file:

- null is an empty mapping or list only where the caller allows it (``null_ok``), a
  wrong type everywhere else;
- a string field takes any text, timestamps (``2024-01-01``) included; a value that YAML
  reads as a boolean or a number is a wrong type, with the fix to quote it;
- a number or integer written in quotes gets the fix to write it without quotes, and
  YAML 1.1's ``1e-3`` (a string) the spelling that is a number (``1.0e-3``);
- a boolean written in quotes gets the fix to write it without quotes;
- a duplicate key is ``duplicate-key``, a merge key (``<<``) ``yaml-merge-key``, a key
  that is not a scalar ``wrong-type``; tags and recursive aliases are refused by
  :meth:`NodeReader.scan`.

This module knows no file format: the rules of names and references stay with the
loaders.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import ClassVar, Literal

from yaml.constructor import ConstructorError, SafeConstructor
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from playcall.errors import Diagnostic, SourceLocation

STANDARD_TAG_PREFIX = "tag:yaml.org,2002:"
STR_TAG = STANDARD_TAG_PREFIX + "str"
INT_TAG = STANDARD_TAG_PREFIX + "int"
FLOAT_TAG = STANDARD_TAG_PREFIX + "float"
BOOL_TAG = STANDARD_TAG_PREFIX + "bool"
NULL_TAG = STANDARD_TAG_PREFIX + "null"
MERGE_TAG = STANDARD_TAG_PREFIX + "merge"
TIMESTAMP_TAG = STANDARD_TAG_PREFIX + "timestamp"

ALLOWED_STANDARD_TAGS = frozenset(
    STANDARD_TAG_PREFIX + t
    for t in ("str", "int", "float", "bool", "null", "seq", "map", "merge", "timestamp")
)
"""The standard tags a file may carry (implicitly): everything :meth:`NodeReader.scan`
does not refuse."""

Scalar = str | int | float | bool | None
Expected = Literal["mapping", "list", "string", "number", "integer", "boolean", "name"]
"""What a value should have been, for :meth:`NodeReader.wrong_type`."""

_ARTICLE: dict[str, str] = {
    "mapping": "a mapping",
    "list": "a list",
    "string": "a string",
    "number": "a number",
    "integer": "a whole number",
    "boolean": "true or false",
    "name": "a name",
}
_INTEGER_TEXT = re.compile(r"[-+]?[0-9]+")
_NUMBER_TEXT = re.compile(r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")


# --- nodes ---------------------------------------------------------------------------


def node_location(node: Node, source: str, field: str = "") -> SourceLocation:
    mark = node.start_mark
    return SourceLocation(source, mark.line + 1, mark.column + 1, field)


def is_custom_tag(node: Node) -> bool:
    tag = node.tag or ""
    return not tag.startswith(STANDARD_TAG_PREFIX)


def scalar_text(node: ScalarNode) -> str:
    """The text of a scalar as written. ``!Target`` (a YAML tag with an empty value,
    which is what an unquoted negation becomes) gives back ``!Target``."""
    if is_custom_tag(node) and node.value == "" and node.tag:
        return node.tag
    return str(node.value)


_CONSTRUCTOR = SafeConstructor()


def scalar_value(node: ScalarNode) -> Scalar:
    """The Python value of a scalar under YAML 1.1's safe schema; strings for anything
    else (timestamps, custom tags)."""
    tag = node.tag
    if tag in (INT_TAG, FLOAT_TAG, BOOL_TAG, NULL_TAG):
        try:
            value = _CONSTRUCTOR.construct_object(node, deep=True)
        except (ConstructorError, ValueError, OverflowError):
            return scalar_text(node)
        if isinstance(value, bool | int | float) or value is None:
            return value
    return scalar_text(node)


def is_null(node: Node) -> bool:
    return isinstance(node, ScalarNode) and node.tag == NULL_TAG


def describe(node: Node) -> str:
    """What a node is, for 'expected X, got Y' messages."""
    if isinstance(node, MappingNode):
        return "a mapping"
    if isinstance(node, SequenceNode):
        return "a list"
    assert isinstance(node, ScalarNode)
    value = scalar_value(node)
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, int | float):
        return f"the number {node.value}"
    text = value if len(value) <= 40 else value[:37] + "..."
    return f"the string {text!r}"


def plain_int(node: Node) -> int | None:
    """The value of an integer scalar (YAML's booleans are not integers), else None."""
    if isinstance(node, ScalarNode) and node.tag == INT_TAG:
        value = scalar_value(node)
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    return None


def plain_number(node: Node) -> float | None:
    """The value of an integer or float scalar (not a boolean), else None."""
    if isinstance(node, ScalarNode) and node.tag in (INT_TAG, FLOAT_TAG):
        value = scalar_value(node)
        if isinstance(value, int | float) and not isinstance(value, bool):
            return float(value)
    return None


def quoted_integer(node: Node) -> str | None:
    """The digits of a string scalar that is an integer in quotes (``"5"``), else None."""
    if isinstance(node, ScalarNode) and node.tag == STR_TAG:
        text = str(node.value).strip()
        if _INTEGER_TEXT.fullmatch(text):
            return text
    return None


def _quoted_number(node: Node) -> str | None:
    if isinstance(node, ScalarNode) and node.tag == STR_TAG:
        text = str(node.value).strip()
        if _NUMBER_TEXT.fullmatch(text):
            return text
    return None


def yaml_float(text: str) -> str | None:
    """``1e-3`` spelled so that YAML 1.1 reads it as a float (``1.0e-3``), or None."""
    m = re.fullmatch(r"([-+]?[0-9]+)(?:\.([0-9]*))?[eE]([-+]?)([0-9]+)", text.strip())
    if m is None:
        return None
    return f"{m[1]}.{m[2] or '0'}e{m[3] or '+'}{m[4]}"


@dataclass(frozen=True, slots=True)
class Entry:
    """One entry of a YAML mapping: its key (text and node) and its value node."""

    key: str
    key_node: ScalarNode
    value: Node


def join_path(path: str, key: str) -> str:
    """The field path of ``key`` inside ``path`` (``plays`` + ``Search``)."""
    return f"{path}.{key}" if path else key


def leaf_of(path: str) -> str:
    """The last key of a field path (``plays.Search.health`` → ``health``)."""
    return path.rsplit(".", 1)[-1]


def suggest(word: str, candidates: Iterable[str]) -> str | None:
    """The candidate closest to ``word`` (a likely misspelling), or None."""
    close = difflib.get_close_matches(word, list(candidates), n=1, cutoff=0.6)
    return close[0] if close else None


def unknown_key(key: str, allowed: Sequence[str], what: str) -> tuple[str, str]:
    """The message and fix for an unknown key of ``what``, with a did-you-mean."""
    close = suggest(key, allowed)
    message = f"unknown key '{key}' in {what}"
    if close:
        message += f"; did you mean '{close}'?"
    fix = f"rename it to '{close}'" if close else "remove it"
    fix += f" (the keys of {what} are: {', '.join(allowed)})"
    return message, fix


# --- the reader ------------------------------------------------------------------------


class NodeReader:
    """Reads validated values out of the YAML nodes of one file (``source``), collecting
    every problem as a Diagnostic: errors in ``errors``, warnings (severity "warning") in
    ``warnings``. ``document`` names the kind of file in messages ("a playbook").

    A file format with codes of its own (``scenario-type`` for ``wrong-type``) sets
    ``codes`` in its subclass: every diagnostic with a code listed there gets the
    format's code instead."""

    codes: ClassVar[Mapping[str, str]] = {}

    def __init__(self, source: str, document: str = "a playbook") -> None:
        self.source = source
        self.document = document
        self.errors: list[Diagnostic] = []
        self.warnings: list[Diagnostic] = []

    # --- reporting ---------------------------------------------------------------------

    def location(self, where: Node | SourceLocation, path: str) -> SourceLocation:
        if isinstance(where, SourceLocation):
            return replace(where, field=path)
        return node_location(where, self.source, path)

    def loc(self, node: Node, path: str) -> SourceLocation:
        return node_location(node, self.source, path)

    def error(
        self, where: Node | SourceLocation, path: str, code: str, message: str, fix: str = ""
    ) -> None:
        code = self.codes.get(code, code)
        self.errors.append(Diagnostic(self.location(where, path), message, fix, code))

    def warn(
        self, where: Node | SourceLocation, path: str, code: str, message: str, fix: str = ""
    ) -> None:
        code = self.codes.get(code, code)
        self.warnings.append(
            Diagnostic(self.location(where, path), message, fix, code, severity="warning")
        )

    def wrong_type(
        self, node: Node, path: str, what: str, expected: Expected, example: str
    ) -> None:
        """``what`` (at ``path``) is not ``expected``: a ``wrong-type`` error whose fix
        says what to write (quote it, drop the quotes, make it a list, ``example``)."""
        message = f"{what} must be {_ARTICLE[expected]}, not {describe(node)}"
        leaf = leaf_of(path)
        if expected in ("string", "name") and isinstance(node, ScalarNode):
            if is_null(node):
                fix = f"write a value: {leaf}: {example}"
            else:
                message += " (YAML reads yes/no/on/off/true/false as booleans and 1.5 as a number)"
                fix = f'quote it: {leaf}: "{node.value}"'
        elif expected == "list" and isinstance(node, ScalarNode) and not is_null(node):
            fix = f"write it as a list: {leaf}: [{node.value}]"
        elif expected == "boolean" and isinstance(node, ScalarNode) and node.tag == STR_TAG:
            fix = f"write true or false without quotes: {leaf}: {example}"
        elif expected in ("number", "integer") and (
            digits := (quoted_integer(node) if expected == "integer" else _quoted_number(node))
        ):
            fix = f"write it without quotes: {leaf}: {digits}"
        else:
            fix = f"for example {leaf}: {example}"
        self.error(node, path, "wrong-type", message, fix)

    def reject_key(self, key_node: Node, path: str, what: str) -> bool:
        """Report ``key_node`` if it is not a plain name; whether it was reported."""
        if not isinstance(key_node, ScalarNode):
            self.error(
                key_node,
                path,
                "wrong-type",
                f"a key of {what} is {describe(key_node)}; keys must be names",
                "write the key as a plain name",
            )
            return True
        if key_node.tag == MERGE_TAG:
            self.error(
                key_node,
                path,
                "yaml-merge-key",
                f"YAML merge keys (<<) are not supported in {self.document}",
                "write the keys out (an alias *name can still stand for a whole value)",
            )
            return True
        return False

    def missing(self, owner: SourceLocation, path: str, what: str, key: str, example: str) -> None:
        """``what`` has no ``key``: a ``missing-key`` error whose fix adds it. ``example``
        is the value to add, optionally followed by two spaces and a note in parentheses."""
        self.error(
            owner,
            join_path(path, key),
            "missing-key",
            f"{what} has no '{key}'",
            f"add '{key}: {example.split('  (')[0]}'"
            + (f" ({example.split('  (', 1)[1]}" if "  (" in example else ""),
        )

    # --- the node graph ----------------------------------------------------------------

    def scan(self, root: Node) -> bool:
        """Report the tags a file may not use; return False if the node graph has a
        cycle (an alias inside the node it names), which is reported too."""
        stack: list[tuple[Node, str, bool]] = [(root, "", False)]
        on_path: set[int] = set()
        done: set[int] = set()
        while stack:
            node, path, leaving = stack.pop()
            if leaving:
                on_path.discard(id(node))
                done.add(id(node))
                continue
            if id(node) in done:
                continue
            on_path.add(id(node))
            stack.append((node, path, True))
            self._check_tag(node, path)
            children: list[tuple[Node, str]] = []
            if isinstance(node, SequenceNode):
                children = [(c, f"{path}[{i}]") for i, c in enumerate(node.value)]
            elif isinstance(node, MappingNode):
                for k, v in node.value:
                    key = scalar_text(k) if isinstance(k, ScalarNode) else "?"
                    children.append((k, path))
                    children.append((v, join_path(path, key)))
            for child, child_path in reversed(children):
                if id(child) in on_path:
                    self.error(
                        child,
                        child_path,
                        "yaml-recursive-alias",
                        "this alias refers to a node that contains it (a recursive structure)",
                        "replace the alias (*name) by a copy of the value it should stand for",
                    )
                    return False
                if id(child) not in done:
                    stack.append((child, child_path, False))
        return True

    def _check_tag(self, node: Node, path: str) -> None:
        tag = node.tag or ""
        if is_custom_tag(node):
            if isinstance(node, ScalarNode) and node.value == "":
                self.error(
                    node,
                    path,
                    "yaml-tag",
                    f"YAML reads the unquoted '{tag}' as a tag, not as text (a leading '!' "
                    "starts a YAML tag)",
                    f'quote it: "{tag}"',
                )
            else:
                self.error(
                    node,
                    path,
                    "yaml-tag",
                    f"YAML tag '{tag}' is not supported in {self.document}",
                    "remove the tag; if the value starts with '!', quote it",
                )
        elif tag not in ALLOWED_STANDARD_TAGS:
            self.error(
                node,
                path,
                "yaml-tag",
                f"YAML tag '!!{tag.removeprefix(STANDARD_TAG_PREFIX)}' is not supported "
                f"in {self.document}",
                f"remove the tag: {self.document} uses only strings, numbers, booleans, "
                "lists and mappings",
            )

    # --- collections -------------------------------------------------------------------

    def mapping(
        self, node: Node, path: str, what: str, example: str, *, null_ok: bool = False
    ) -> dict[str, Entry] | None:
        """The entries of a mapping node, without duplicate keys (each reported); with
        ``null_ok`` a null (an empty value) is an empty mapping."""
        if null_ok and is_null(node):
            return {}
        if not isinstance(node, MappingNode):
            self.wrong_type(node, path, what, "mapping", example)
            return None
        out: dict[str, Entry] = {}
        for key_node, value in node.value:
            if self.reject_key(key_node, path, what):
                continue
            assert isinstance(key_node, ScalarNode)
            key = scalar_text(key_node)
            if key in out:
                first = out[key].key_node.start_mark.line + 1
                self.error(
                    key_node,
                    join_path(path, key),
                    "duplicate-key",
                    f"'{key}' appears twice in {what} (first at line {first}); YAML would "
                    "silently keep only the last one",
                    f"remove one of the two '{key}' entries or rename one",
                )
                continue
            out[key] = Entry(key, key_node, value)
        return out

    def check_keys(
        self, entries: dict[str, Entry], allowed: Sequence[str], path: str, what: str
    ) -> None:
        """Report every key not in ``allowed``, with a did-you-mean when one is close."""
        for key, entry in entries.items():
            if key in allowed:
                continue
            message, fix = unknown_key(key, allowed, what)
            self.error(entry.key_node, join_path(path, key), "unknown-key", message, fix)

    def seq(
        self, node: Node, path: str, what: str, example: str, *, null_ok: bool = False
    ) -> list[Node] | None:
        """The items of a list node; with ``null_ok`` a null is an empty list."""
        if null_ok and is_null(node):
            return []
        if not isinstance(node, SequenceNode):
            self.wrong_type(node, path, what, "list", example)
            return None
        return list(node.value)

    # --- scalars -----------------------------------------------------------------------

    def string(
        self, node: Node, path: str, what: str, example: str, *, null_ok: bool = False
    ) -> str | None:
        """The text of a string scalar (a timestamp or a tagged scalar is its text);
        with ``null_ok`` a null is the empty string."""
        if isinstance(node, ScalarNode):
            if node.tag in (STR_TAG, TIMESTAMP_TAG) or is_custom_tag(node):
                return scalar_text(node)
            if null_ok and node.tag == NULL_TAG:
                return ""
        self.wrong_type(node, path, what, "string", example)
        return None

    def name(self, node: Node, path: str, what: str, example: str) -> str | None:
        """The text of a name: a string or integer scalar (``7`` names as ``"7"`` does)."""
        if isinstance(node, ScalarNode) and node.tag in (STR_TAG, INT_TAG):
            return scalar_text(node)
        self.wrong_type(node, path, what, "name", example)
        return None

    def number(
        self,
        node: Node,
        path: str,
        what: str,
        example: str,
        *,
        low: float | None = None,
        high: float | None = None,
        strict_low: bool = False,
        finite: bool = False,
    ) -> float | None:
        """The value of a number (an integer or a float, not a boolean). With ``finite``
        or a bound (``low``, excluded with ``strict_low``; ``high``) the number must be
        finite and within the bounds (``out-of-range`` otherwise)."""
        number = plain_number(node)
        if number is None:
            spelled = yaml_float(str(node.value)) if self._is_str(node) else None
            if spelled is not None:
                self.error(
                    node,
                    path,
                    "wrong-type",
                    f"{what} must be a number, not the string '{node.value}' (YAML 1.1 reads "
                    "exponent notation as a number only with a dot and a signed exponent)",
                    f"write {leaf_of(path)}: {spelled}",
                )
            else:
                self.wrong_type(node, path, what, "number", example)
            return None
        if not (finite or low is not None or high is not None):
            return number
        if not math.isfinite(number):
            self.error(
                node,
                path,
                "out-of-range",
                f"{what} must be a finite number",
                f"for example {example}",
            )
            return None
        too_low = low is not None and (number <= low if strict_low else number < low)
        too_high = high is not None and number > high
        if too_low or too_high:
            bounds = []
            if low is not None:
                bounds.append(f"{'above' if strict_low else 'at least'} {low:g}")
            if high is not None:
                bounds.append(f"at most {high:g}")
            self.error(
                node,
                path,
                "out-of-range",
                f"{what} is {number:g}; it must be {' and '.join(bounds)}",
                f"for example {leaf_of(path)}: {example}",
            )
            return None
        return number

    def integer(
        self, node: Node, path: str, what: str, example: str, *, low: int | None = None
    ) -> int | None:
        """The value of an integer scalar, at least ``low`` (``out-of-range`` otherwise)."""
        value = plain_int(node)
        if value is None:
            self.wrong_type(node, path, what, "integer", example)
            return None
        if low is not None and value < low:
            self.error(
                node,
                path,
                "out-of-range",
                f"{what} is {value}; it must be at least {low}",
                f"for example {example}",
            )
            return None
        return value

    def boolean(self, node: Node, path: str, what: str, example: str) -> bool | None:
        if isinstance(node, ScalarNode) and node.tag == BOOL_TAG:
            value = scalar_value(node)
            if isinstance(value, bool):
                return value
        self.wrong_type(node, path, what, "boolean", example)
        return None

    def choice(self, node: Node, path: str, what: str, choices: Sequence[str]) -> str | None:
        """One of ``choices`` (``invalid-value`` with a did-you-mean otherwise)."""
        value = self.string(node, path, what, choices[0])
        if value is None:
            return None
        if value in choices:
            return value
        close = suggest(value, choices)
        message = f"{what} must be one of {', '.join(choices)}, not '{value}'"
        if close:
            message += f"; did you mean '{close}'?"
        self.error(
            node, path, "invalid-value", message, f"write {leaf_of(path)}: {close or choices[0]}"
        )
        return None

    @staticmethod
    def _is_str(node: Node) -> bool:
        return isinstance(node, ScalarNode) and node.tag == STR_TAG
