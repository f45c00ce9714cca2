"""Read back the stable JSON structure of a GR1Spec (see :mod:`playcall.spec.render`)."""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from typing import Any

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.ltl.ast import Formula
from playcall.ltl.parser import FormulaSyntaxError, parse
from playcall.ltl.rewrite import rename
from playcall.spec.model import PARTS, GR1Spec, Provenance, SpecFormula, Variable
from playcall.spec.render import SPEC_FORMAT, SPEC_VERSION


def _provenance(data: dict[str, Any]) -> Provenance:
    loc = None
    if data.get("file"):
        loc = SourceLocation(
            data["file"],
            int(data.get("line", 0)),
            int(data.get("column", 0)),
            data.get("field", ""),
        )
    return Provenance(
        data.get("kind", ""),
        data.get("name", ""),
        data.get("template", ""),
        loc,
        data.get("detail", ""),
    )


_GRAMMAR_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_.]*\Z")


def _formula_reader(names: Sequence[str], source: str) -> Callable[[str], Formula]:
    """A parser of the spec's formula texts. Variable names the formula grammar cannot
    spell (a team's ``uav-1.R_CS``, a contract's ``one-at-cs.tok``: the printers write
    them as they are) are masked by placeholders before parsing and renamed back."""
    odd = sorted((n for n in set(names) if not _GRAMMAR_NAME.match(n)), key=len, reverse=True)
    if not odd:
        return lambda text: parse(text, source=source)
    taken = set(names)
    masks: dict[str, str] = {}
    for index, name in enumerate(odd):
        mask = f"__masked{index}"
        while mask in taken:
            mask = "_" + mask
        masks[name] = mask
    back = {mask: name for name, mask in masks.items()}
    pattern = re.compile(
        r"(?<![A-Za-z0-9_.\-])(" + "|".join(re.escape(n) for n in odd) + r")(?![A-Za-z0-9_.\-])"
    )

    def read(text: str) -> Formula:
        masked = pattern.sub(lambda m: masks[m.group(1)], text)
        return rename(parse(masked, source=source), back)

    return read


def spec_from_json(data: dict[str, Any], source: str = "<json>") -> GR1Spec:
    """Rebuild a GR1Spec from :func:`playcall.spec.render.spec_to_json` output."""
    where = SourceLocation(source, 0, 0, "spec")
    if data.get("format") != SPEC_FORMAT or data.get("version") != SPEC_VERSION:
        raise InputError(
            [
                Diagnostic(
                    where,
                    f"not a {SPEC_FORMAT} version {SPEC_VERSION} document",
                    "regenerate it with this version of playcall",
                    "bad-format",
                )
            ]
        )
    try:
        variables = tuple(
            Variable(
                v["name"],
                v["owner"],
                v["kind"],
                int(v["low"]),
                int(v["high"]),
                tuple(v.get("values", ())),
                v.get("role", "other"),
                v.get("description", ""),
            )
            for v in data["variables"]
        )
        read = _formula_reader([v.name for v in variables], source)
        parts: dict[str, tuple[SpecFormula, ...]] = {}
        for part in PARTS:
            items = []
            for item in data["parts"][part]:
                formula = read(item["formula"])
                prov = tuple(_provenance(p) for p in item.get("provenance", ()))
                items.append(SpecFormula(formula, prov, item.get("label", "")))
            parts[part] = tuple(items)
    except FormulaSyntaxError as error:
        raise InputError([error.diagnostic]) from None
    except (KeyError, TypeError, ValueError, AssertionError) as error:
        raise InputError(
            [
                Diagnostic(
                    where, f"malformed specification: {error}", "regenerate the file", "bad-format"
                )
            ]
        ) from None
    return GR1Spec(
        name=str(data.get("name", "")),
        variables=variables,
        options=tuple((str(k), str(v)) for k, v in dict(data.get("options", {})).items()),
        source=str(data.get("source", "")),
        **parts,  # type: ignore[arg-type,unused-ignore]
    )
