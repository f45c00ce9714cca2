"""The size limits of every user file, and the one function that reads such a file.

playcall reads playbooks, fleet files, scenarios, controller files and slugs files. Each
is read through :func:`read_text`, which refuses what is not a regular file (a FIFO, a
device such as ``/dev/zero``, a socket) before reading a byte, reads at most the limit of
its kind plus one byte, and decodes UTF-8; every refusal is an :class:`InputError` naming
the file and the limit (exit code 2). The other limits (regions, polygon corners,
formula depth, integer digits, scenario steps) are checked where the file is parsed and
named in the same way. The numbers are far above anything a real playbook needs (the
paper's demo has 4 regions, 4-corner polygons, formulas 4 deep); they exist so that a
wrong or hostile file is refused in a second instead of running for minutes or until
memory runs out. docs/playbook.md ("Limits") lists them.
"""

from __future__ import annotations

import codecs
import os
import stat
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Final, TypeVar

from playcall.errors import Diagnostic, InputError, SourceLocation

MAX_YAML_BYTES: Final = 256 << 10
"""Playbooks, fleet files and scenario files: 1 MiB (the paper's demo playbook is 3.5 KB;
PyYAML reads about 150 KB a second)."""

MAX_CONTROLLER_BYTES: Final = 256 << 20
"""Controller files (JSON): 256 MiB, room for an explicit machine of the largest size
``--max-states`` allows by default."""

MAX_SLUGS_BYTES: Final = 16 << 20
"""``.structuredslugs`` and ``.slugsin`` files: 16 MiB."""

MAX_REGIONS: Final = 500
"""Regions of one playbook."""

MAX_POLYGON_VERTICES: Final = 10_000
"""Corners of one region's polygon."""

MAX_FORMULA_DEPTH: Final = 100
"""Nesting of operators in one formula (``!!!a`` is 4 deep, ``a & b & c`` 2): every later
stage walks formulas recursively."""

MAX_FORMULA_NODES: Final = 1_000_000
"""Nodes of one formula written out in full (slugs' ``$``/``?`` memory references can
make a short line stand for an exponentially large formula)."""

MAX_INT_DIGITS: Final = 100
"""Digits of one integer literal (in a formula, a YAML value, a JSON number, a slugs
range)."""

MAX_SCENARIO_STEPS: Final = 100_000
"""``steps:`` of one scenario."""

LIMITS_DOC: Final = "docs/playbook.md, Limits"
"""Where the limits are documented (for fixes)."""

CODE: Final = "limit-exceeded"
"""The diagnostic code of a count or size beyond a limit (file sizes: ``file-too-large``)."""


def size_text(count: int) -> str:
    """``count`` bytes in the largest whole binary unit (``1 MiB``, ``300 KiB``, ``12
    bytes``)."""
    for unit, shift in (("GiB", 30), ("MiB", 20), ("KiB", 10)):
        if count >= 1 << shift:
            value = count / (1 << shift)
            return f"{value:.0f} {unit}" if value == int(value) else f"{value:.1f} {unit}"
    return f"{count} byte{'s' if count != 1 else ''}"


def limit_error(
    location: SourceLocation, message: str, fix: str = "", code: str = CODE
) -> InputError:
    """An :class:`InputError` with one diagnostic about a limit; ``fix`` defaults to the
    pointer to the documented limits."""
    return InputError([Diagnostic(location, message, fix or f"see {LIMITS_DOC}", code)])


_KINDS: Final = (
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _kind(mode: int) -> str:
    for test, name in _KINDS:
        if test(mode):
            return name
    return "not a regular file"  # pragma: no cover - every other kind is listed above


def read_bytes(path: str | Path, what: str, limit: int) -> bytes:
    """The bytes of the ``what`` file (e.g. "playbook") at ``path``, at most ``limit``.

    The file is opened without blocking (a FIFO without a writer does not hang) and
    refused unless it is a regular file; its size is checked before reading and at most
    ``limit + 1`` bytes are read (a file that grows while it is read is refused too).
    Every refusal is an :class:`InputError` with the file, the reason and a fix."""
    source = str(path)

    def fail(message: str, how: str, code: str = "file-unreadable") -> InputError:
        return InputError([Diagnostic(SourceLocation(source), message, how, code)])

    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(source, flags)
    except FileNotFoundError:
        raise fail(
            f"{what} file not found: {source}",
            "check the path (relative paths are relative to the current directory)",
            "file-not-found",
        ) from None
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise fail(
            f"cannot read the {what} file {source}: {reason}",
            f"check the file's permissions, or pass a readable {what} file",
        ) from None
    try:
        info = os.fstat(fd)
        if stat.S_ISDIR(info.st_mode):
            raise fail(
                f"cannot read the {what} file {source}: it is a directory",
                f"pass the {what} file itself, not its directory",
            )
        if not stat.S_ISREG(info.st_mode):
            raise fail(
                f"the {what} file {source} is {_kind(info.st_mode)}, not a regular file; "
                "playcall reads only regular files",
                f"save the {what} to a file and pass that file",
            )
        limit_text = f"{size_text(limit)}, the limit for {what} files ({LIMITS_DOC})"
        how = f"check that this is the right file: {what} files are far smaller"
        if info.st_size > limit:
            raise fail(
                f"the {what} file {source} is {size_text(info.st_size)}, larger than {limit_text}",
                how,
                "file-too-large",
            )
        chunks: list[bytes] = []
        size = 0
        while size <= limit:
            try:
                chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            except OSError as exc:
                raise fail(
                    f"cannot read the {what} file {source}: {exc.strerror or exc}",
                    f"pass a readable {what} file",
                ) from None
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > limit:  # it grew while it was read
            raise fail(
                f"the {what} file {source} is larger than {limit_text}", how, "file-too-large"
            )
        return b"".join(chunks)
    finally:
        os.close(fd)


def read_text(path: str | Path, what: str, limit: int, *, fix: str = "") -> str:
    """:func:`read_bytes`, decoded as UTF-8 (a byte order mark is dropped). A file that is
    not UTF-8 is an :class:`InputError` with the line and byte of the first bad byte;
    ``fix`` replaces the generic "save the file as UTF-8"."""
    data = read_bytes(path, what, limit)
    bom = len(codecs.BOM_UTF8) if data.startswith(codecs.BOM_UTF8) else 0
    try:
        return data[bom:].decode("utf-8")
    except UnicodeDecodeError as exc:
        start = bom + exc.start  # in the file
        line = data[:start].count(b"\n") + 1
        column = start - (data.rfind(b"\n", 0, start) + 1) + 1
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(str(path), line, column),
                    f"the {what} file is not UTF-8 text (byte {start}: 0x{data[start]:02x})",
                    fix or "save the file as UTF-8",
                    "file-unreadable",
                )
            ]
        ) from None


T = TypeVar("T")


def tree_depth(root: T, children: Callable[[T], Iterable[T]], limit: int) -> T | None:
    """The first node of the tree under ``root`` that lies deeper than ``limit`` (the root
    is at depth 1), or ``None``. Iterative, so a tree of any depth is measured without
    recursion; shared subtrees are visited once per depth at which they occur first."""
    stack: list[tuple[T, int]] = [(root, 1)]
    seen: dict[int, int] = {}
    while stack:
        node, depth = stack.pop()
        if depth > limit:
            return node
        key = id(node)
        if seen.get(key, 0) >= depth:
            continue
        seen[key] = depth
        stack.extend((child, depth + 1) for child in children(node))
    return None


def long_digits(text: str) -> bool:
    """Whether the integer literal ``text`` (an optional sign, digits, maybe ``_``) has
    more than :data:`MAX_INT_DIGITS` digits."""
    return sum(ch.isdigit() for ch in text) > MAX_INT_DIGITS


__all__ = [
    "CODE",
    "LIMITS_DOC",
    "MAX_CONTROLLER_BYTES",
    "MAX_FORMULA_DEPTH",
    "MAX_FORMULA_NODES",
    "MAX_INT_DIGITS",
    "MAX_POLYGON_VERTICES",
    "MAX_REGIONS",
    "MAX_SCENARIO_STEPS",
    "MAX_SLUGS_BYTES",
    "MAX_YAML_BYTES",
    "limit_error",
    "long_digits",
    "read_bytes",
    "read_text",
    "size_text",
    "tree_depth",
]
