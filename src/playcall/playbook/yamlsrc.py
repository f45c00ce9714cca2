"""YAML text → PyYAML nodes with positions, and positions inside scalars.

PyYAML's ``compose`` (with the safe resolver) gives a node tree whose every node has a
start mark (0-based line and column, character index). We keep the nodes instead of
constructing Python objects so that every value keeps its place in the file, and so that
duplicate mapping keys (which the constructor silently overwrites) can be reported.
Reading validated values out of the nodes is :class:`playcall.nodereader.NodeReader`'s
job (its names are re-exported here for the modules that import them from here).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from playcall.errors import Diagnostic, SourceLocation
from playcall.limits import CODE as LIMIT_CODE
from playcall.limits import LIMITS_DOC, MAX_INT_DIGITS, MAX_YAML_BYTES, long_digits, read_text
from playcall.nodereader import (
    BOOL_TAG,
    FLOAT_TAG,
    INT_TAG,
    MERGE_TAG,
    NULL_TAG,
    STANDARD_TAG_PREFIX,
    STR_TAG,
    Entry,
    Expected,
    NodeReader,
    Scalar,
    describe,
    is_custom_tag,
    is_null,
    join_path,
    node_location,
    scalar_text,
    scalar_value,
    suggest,
)

__all__ = [
    "BOOL_TAG",
    "FLOAT_TAG",
    "INT_TAG",
    "MERGE_TAG",
    "NULL_TAG",
    "STANDARD_TAG_PREFIX",
    "STR_TAG",
    "Composed",
    "Entry",
    "Expected",
    "NodeReader",
    "Scalar",
    "ScalarPositions",
    "compose",
    "describe",
    "is_custom_tag",
    "is_null",
    "join_path",
    "node_location",
    "position_of_index",
    "read_source",
    "scalar_text",
    "scalar_value",
    "suggest",
]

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


def read_source(path: str | Path, what: str, limit: int = MAX_YAML_BYTES) -> str:
    """The text of the ``what`` file (e.g. "playbook", "fleet") at ``path``; a missing,
    unreadable, non-regular (FIFO, device), too large (over ``limit`` bytes, 1 MiB by
    default) or non-UTF-8 file becomes an InputError with file, line and a fix
    (:func:`playcall.limits.read_text`)."""
    return read_text(path, what, limit)
