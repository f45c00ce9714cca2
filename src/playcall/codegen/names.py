"""Identifier escaping for generated code.

Specification names come from playbooks (``[A-Za-z_][A-Za-z0-9_]*``) or from imported
slugs files (which allow dots and other characters), so they are escaped once, the same
way for every use:

* every character outside ``[A-Za-z0-9_]`` becomes ``_``;
* a name that would start with a digit (or is empty) gets the prefix ``v_``;
* a name that is a keyword of the target language, or starts with ``_`` followed by an
  upper-case letter or a second ``_`` (reserved in C), gets a trailing ``_``;
* names that collide after escaping get a suffix ``_2``, ``_3`` ... in specification order.
"""

from __future__ import annotations

import keyword
import re
from collections.abc import Iterable

C_KEYWORDS = frozenset(
    [
        "auto",
        "break",
        "case",
        "char",
        "const",
        "continue",
        "default",
        "do",
        "double",
        "else",
        "enum",
        "extern",
        "float",
        "for",
        "goto",
        "if",
        "inline",
        "int",
        "long",
        "register",
        "restrict",
        "return",
        "short",
        "signed",
        "sizeof",
        "static",
        "struct",
        "switch",
        "typedef",
        "union",
        "unsigned",
        "void",
        "volatile",
        "while",
        "_Bool",
        "_Complex",
        "_Imaginary",
        "alignas",
        "alignof",
        "bool",
        "false",
        "true",
        "static_assert",
        "thread_local",
        "nullptr",
        "typeof",
        "constexpr",
        "NULL",
        "errno",
        "assert",
        "main",
        "int8_t",
        "int16_t",
        "int32_t",
        "int64_t",
        "uint8_t",
        "uint16_t",
        "uint32_t",
        "uint64_t",
    ]
)

PYTHON_RESERVED = frozenset(keyword.kwlist) | frozenset(keyword.softkwlist)

_INVALID = re.compile(r"[^A-Za-z0-9_]")


def _escape_one(name: str, reserved: frozenset[str]) -> str:
    text = _INVALID.sub("_", name)
    if not text or text[0].isdigit():
        text = "v_" + text
    if text in reserved or re.match(r"_[A-Z_]", text):
        text += "_"
    return text


def escape_all(names: Iterable[str], *, language: str, taken: Iterable[str] = ()) -> list[str]:
    """Escape ``names`` for ``language`` (``"c"`` or ``"python"``), unique among themselves
    and distinct from ``taken``; the result is in the same order."""
    reserved = C_KEYWORDS if language == "c" else PYTHON_RESERVED
    used = set(taken)
    out: list[str] = []
    for name in names:
        base = _escape_one(name, reserved)
        candidate = base
        k = 2
        while candidate in used:
            candidate = f"{base}_{k}"
            k += 1
        used.add(candidate)
        out.append(candidate)
    return out


def prefix_for(name: str) -> str:
    """A valid lower-case identifier prefix made of a controller name (``isr-demo`` →
    ``isr_demo``)."""
    text = _INVALID.sub("_", name).strip("_").lower()
    text = re.sub(r"_+", "_", text)
    if not text or text[0].isdigit():
        text = "pc_" + text
    if text in C_KEYWORDS or text in PYTHON_RESERVED:
        text += "_"
    return text


def c_string(text: str) -> str:
    """A C string literal (ASCII only, other characters as octal escapes)."""
    out = ['"']
    for byte in text.encode("utf-8"):
        ch = chr(byte)
        if ch in '"\\':
            out.append("\\" + ch)
        elif 32 <= byte < 127 and ch != "?":  # '?' avoids trigraphs
            out.append(ch)
        else:
            out.append(f"\\{byte:03o}")
    out.append('"')
    return "".join(out)


def c_comment(text: str) -> str:
    """Text safe inside a C block comment (one line, no comment delimiters)."""
    cleaned = text.replace("*/", "* /").replace("/*", "/ *").replace("\\", "/")
    cleaned = "".join(ch if 32 <= ord(ch) < 127 else "." for ch in cleaned)
    while "??" in cleaned:  # no trigraphs
        cleaned = cleaned.replace("??", "?.")
    return " ".join(cleaned.split())
