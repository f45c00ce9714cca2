"""YAML text → PyYAML nodes with positions, and positions inside scalars.

PyYAML's ``compose`` (with the safe resolver) gives a node tree whose every node has a
start mark (0-based line and column, character index). We keep the nodes instead of
constructing Python objects so that every value keeps its place in the file, and so that
duplicate mapping keys (which the constructor silently overwrites) can be reported.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

import yaml
from yaml.constructor import ConstructorError, SafeConstructor
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from playcall.errors import Diagnostic, SourceLocation
from playcall.limits import CODE as LIMIT_CODE
from playcall.limits import LIMITS_DOC, MAX_INT_DIGITS, MAX_YAML_BYTES, long_digits, read_text

STANDARD_TAG_PREFIX = "tag:yaml.org,2002:"
STR_TAG = STANDARD_TAG_PREFIX + "str"
INT_TAG = STANDARD_TAG_PREFIX + "int"
FLOAT_TAG = STANDARD_TAG_PREFIX + "float"
BOOL_TAG = STANDARD_TAG_PREFIX + "bool"
NULL_TAG = STANDARD_TAG_PREFIX + "null"
MERGE_TAG = STANDARD_TAG_PREFIX + "merge"

Scalar = str | int | float | bool | None
Expected = Literal["mapping", "list", "string", "number", "integer", "boolean", "name"]
"""What a value should have been, for :meth:`NodeReader.wrong_type`."""

_LINE_BREAKS = "\n\r\x85\u2028\u2029"


@dataclass(frozen=True, slots=True)
class Composed:
    """The result of composing a YAML text: a root node or one syntax diagnostic."""

    root: Node | None
    error: Diagnostic | None = None


def _syntax_fix(problem: str) -> str:
    p = problem.lower()
    if "\\t" in p or "tab" in p:
        return "YAML does not allow tabs for indentation: indent with spaces"
    if "mapping values are not allowed" in p:
        return (
            "a plain value may not contain ': '; quote it (\"...\") or check the "
            "indentation of this line"
        )
    if "could not find expected ':'" in p or "expected <block end>" in p:
        return "check the indentation: keys of one mapping must start in the same column"
    if "single document" in p:
        return "a playbook is one YAML document: remove the second '---' and what follows"
    if "undefined alias" in p:
        return "define the anchor (&name) before using the alias (*name)"
    if "found unexpected end of stream" in p or "while scanning a quoted scalar" in p:
        return "close the quote or bracket that starts here"
    if "expected ',' or ']'" in p or "expected ',' or '}'" in p:
        return "separate flow items with ', ' and close the bracket"
    return "check the YAML syntax here (indentation, quotes, brackets, ': ' after keys)"


_FAST_LOADER: Any = getattr(yaml, "CSafeLoader", None)
"""libyaml's safe loader, when PyYAML was built with it (the wheels are): it composes the
same nodes with the same marks (line, column, character index; plain scalars have style
``''`` where the Python loader has ``None``, which no reader tells apart) about 30 times
faster, which is most of the fixed cost of a small playbook's ``check``."""


def compose(text: str, source: str) -> Composed:
    """Compose ``text`` with PyYAML's safe loader; YAML errors become a Diagnostic.

    The text is composed by libyaml when it is available; a text libyaml refuses is
    composed again by the Python loader, whose error messages the diagnostics (and their
    fixes) are written for, so that a syntax error reads the same either way."""
    root: Node | None = None
    fast = False
    if _FAST_LOADER is not None:
        try:
            root = yaml.compose(text, Loader=_FAST_LOADER)
            fast = True
        except yaml.YAMLError:
            pass  # the Python loader says what is wrong, below
    try:
        if not fast:
            root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem_text = exc.problem or ""
        if "end of stream" in problem_text and exc.context_mark is not None:
            # an unclosed quote or bracket: where it opens is more useful than the end
            mark = exc.context_mark
        line = mark.line + 1 if mark is not None else 0
        column = mark.column + 1 if mark is not None else 0
        problem = exc.problem or "invalid YAML"
        message = f"YAML syntax error: {problem}"
        if exc.context:
            where = ""
            if exc.context_mark is not None and exc.context_mark is not mark:
                where = f" (line {exc.context_mark.line + 1})"
            message += f", {exc.context}{where}"
        return Composed(
            None,
            Diagnostic(
                SourceLocation(source, line, column),
                message,
                _syntax_fix(f"{problem} {exc.context or ''}"),
                "yaml-syntax",
            ),
        )
    except yaml.reader.ReaderError as exc:
        line, column = position_of_index(text, exc.position)
        return Composed(
            None,
            Diagnostic(
                SourceLocation(source, line, column),
                f"YAML syntax error: {exc.reason} (character {exc.character!r})",
                "remove the control character or save the file as UTF-8 text",
                "yaml-syntax",
            ),
        )
    except yaml.YAMLError as exc:  # pragma: no cover - every PyYAML error is one of above
        return Composed(
            None,
            Diagnostic(SourceLocation(source, 1, 1), f"YAML error: {exc}", "", "yaml-syntax"),
        )
    except RecursionError:
        return Composed(
            None,
            Diagnostic(
                SourceLocation(source, 1, 1),
                "YAML nesting is too deep to read",
                "a playbook needs at most a few levels of nesting; flatten the structure",
                "yaml-syntax",
            ),
        )
    if root is not None and (long := _long_integer(root)) is not None:
        digits = sum(ch.isdigit() for ch in str(long.value))
        return Composed(
            None,
            Diagnostic(
                node_location(long, source),
                f"an integer with {digits} digits; playcall reads integers of at most "
                f"{MAX_INT_DIGITS} digits ({LIMITS_DOC})",
                'write a smaller number, or quote it if it is a name ("...")',
                LIMIT_CODE,
            ),
        )
    return Composed(root)


def _long_integer(root: Node) -> ScalarNode | None:
    """The first integer scalar with more than MAX_INT_DIGITS digits (Python refuses to
    convert integers of more than 4300 digits; none of playcall's values needs 100)."""
    stack: list[Node] = [root]
    seen: set[int] = set()
    while stack:
        node = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, ScalarNode):
            if node.tag == INT_TAG and long_digits(str(node.value)):
                return node
        elif isinstance(node, SequenceNode):
            stack.extend(reversed(node.value))
        elif isinstance(node, MappingNode):
            for key, value in reversed(node.value):
                stack.extend((value, key))
    return None


def _is_break(text: str, i: int) -> bool:
    """Whether text[i] ends a line (a CR directly before an LF does not)."""
    ch = text[i]
    if ch not in _LINE_BREAKS:
        return False
    return not (ch == "\r" and i + 1 < len(text) and text[i + 1] == "\n")


def position_of_index(text: str, index: int) -> tuple[int, int]:
    """1-based (line, column) of character ``index`` in ``text``, counting line breaks
    as PyYAML's reader does."""
    line, column = 1, 1
    i = 0
    end = min(index, len(text))
    while i < end:
        ch = text[i]
        if _is_break(text, i):
            line += 1
            column = 1
        elif ch != "\ufeff":
            column += 1
        i += 1
    return line, column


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


# --- positions inside a scalar -------------------------------------------------------


def _raw_offsets(value: str, raw: str, style: str | None) -> list[int]:
    """For each character of a scalar's value, its index in the raw source text of the
    scalar (``raw`` spans start mark to end mark). Greedy alignment that understands
    quotes, '' in single quotes, backslash escapes in double quotes, and folded line
    breaks; it never fails (characters it cannot place get the last known position)."""
    offsets: list[int] = []
    ri = 0
    if style in ('"', "'"):
        ri = 1
    elif style in ("|", ">"):
        while ri < len(raw) and raw[ri] not in "\n\r":
            ri += 1
        ri += 1
    last = max(0, ri - 1)
    for ch in value:
        placed = -1
        while ri < len(raw):
            r = raw[ri]
            if style == '"' and r == "\\":
                esc = raw[ri + 1] if ri + 1 < len(raw) else ""
                if esc in ("\n", "\r"):  # an escaped line break produces nothing
                    ri += 2
                    continue
                # every other escape produces exactly one character: this one
                placed = ri
                ri += {"x": 4, "u": 6, "U": 10}.get(esc, 2)
                break
            if r == ch or (ch in " \n" and r in "\n\r"):
                placed = ri
                ri += 1
                break
            ri += 1
        if placed < 0:
            placed = last
        offsets.append(placed)
        last = placed
    return offsets


@dataclass(frozen=True, slots=True)
class ScalarPositions:
    """Maps character positions in a scalar's value back to (line, column) in the file."""

    node: ScalarNode
    text: str  # the whole YAML text the node came from

    def _offsets(self) -> list[int]:
        start, end = self.node.start_mark.index, self.node.end_mark.index
        return _raw_offsets(str(self.node.value), self.text[start:end], self.node.style)

    def at_index(self, index: int) -> tuple[int, int]:
        """1-based (line, column) in the file of value character ``index`` (an index at
        or past the end gives the position just after the last character)."""
        value = str(self.node.value)
        offsets = self._offsets()
        start = self.node.start_mark.index
        if not offsets:
            raw_index = start + (1 if self.node.style in ('"', "'") else 0)
        elif index < len(offsets):
            raw_index = start + offsets[max(0, index)]
        else:
            raw_index = start + offsets[-1] + 1 + max(0, index - len(value))
        return self._line_column(raw_index)

    def at_line_column(self, line: int, column: int) -> tuple[int, int]:
        """(line, column) in the file of a 1-based (line, column) inside the value."""
        value = str(self.node.value)
        index = 0
        for _ in range(max(0, line - 1)):
            nl = value.find("\n", index)
            if nl < 0:
                break
            index = nl + 1
        return self.at_index(index + max(0, column - 1))

    def _line_column(self, raw_index: int) -> tuple[int, int]:
        mark = self.node.start_mark
        line, column = mark.line + 1, mark.column + 1
        text = self.text
        i = mark.index
        while i < raw_index and i < len(text):
            if _is_break(text, i):
                line += 1
                column = 1
            else:
                column += 1
            i += 1
        return line, column


# --- reading validated values from nodes --------------------------------------------


@dataclass(frozen=True, slots=True)
class Entry:
    """One entry of a YAML mapping: its key (text and node) and its value node."""

    key: str
    key_node: ScalarNode
    value: Node


def join_path(path: str, key: str) -> str:
    """The field path of ``key`` inside ``path`` (``plays`` + ``Search``)."""
    return f"{path}.{key}" if path else key


def suggest(word: str, candidates: Iterable[str]) -> str | None:
    """The candidate closest to ``word`` (a likely misspelling), or None."""
    close = difflib.get_close_matches(word, list(candidates), n=1, cutoff=0.6)
    return close[0] if close else None


class NodeReader:
    """Reads mappings, lists and booleans out of YAML nodes, collecting every problem as a
    Diagnostic in ``errors``. Subclasses say how a wrong type and a key that is not a
    plain name are reported (:meth:`wrong_type`, :meth:`reject_key`)."""

    null_is_empty = False
    """Whether a null (an empty value) always reads as an empty mapping or list; when
    False only with ``null_ok=True``."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.errors: list[Diagnostic] = []

    # --- reporting ---------------------------------------------------------------------

    def location(self, where: Node | SourceLocation, path: str) -> SourceLocation:
        if isinstance(where, SourceLocation):
            return replace(where, field=path)
        return node_location(where, self.source, path)

    def error(
        self, where: Node | SourceLocation, path: str, code: str, message: str, fix: str = ""
    ) -> None:
        self.errors.append(Diagnostic(self.location(where, path), message, fix, code))

    def wrong_type(
        self, node: Node, path: str, what: str, expected: Expected, example: str
    ) -> None:
        raise NotImplementedError  # pragma: no cover - every reader reports its own way

    def reject_key(self, key_node: Node, path: str, what: str) -> bool:
        """Report ``key_node`` if it is not a plain name; whether it was reported."""
        raise NotImplementedError  # pragma: no cover - every reader reports its own way

    # --- node readers ------------------------------------------------------------------

    def mapping(
        self, node: Node, path: str, what: str, example: str, *, null_ok: bool = False
    ) -> dict[str, Entry] | None:
        """The entries of a mapping node, without duplicate keys (each reported)."""
        if (null_ok or self.null_is_empty) and is_null(node):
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
            close = suggest(key, allowed)
            message = f"unknown key '{key}' in {what}"
            if close:
                message += f"; did you mean '{close}'?"
            fix = f"rename it to '{close}'" if close else "remove it"
            fix += f" (the keys of {what} are: {', '.join(allowed)})"
            self.error(entry.key_node, join_path(path, key), "unknown-key", message, fix)

    def seq(
        self, node: Node, path: str, what: str, example: str, *, null_ok: bool = False
    ) -> list[Node] | None:
        if (null_ok or self.null_is_empty) and is_null(node):
            return []
        if not isinstance(node, SequenceNode):
            self.wrong_type(node, path, what, "list", example)
            return None
        return list(node.value)

    def boolean(self, node: Node, path: str, what: str, example: str) -> bool | None:
        if isinstance(node, ScalarNode) and node.tag == BOOL_TAG:
            value = scalar_value(node)
            if isinstance(value, bool):
                return value
        self.wrong_type(node, path, what, "boolean", example)
        return None


def read_source(path: str | Path, what: str, limit: int = MAX_YAML_BYTES) -> str:
    """The text of the ``what`` file (e.g. "playbook", "fleet") at ``path``; a missing,
    unreadable, non-regular (FIFO, device), too large (over ``limit`` bytes, 1 MiB by
    default) or non-UTF-8 file becomes an InputError with file, line and a fix
    (:func:`playcall.limits.read_text`)."""
    return read_text(path, what, limit)
