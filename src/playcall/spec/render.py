"""Renderings of a GR1Spec: grouped text with provenance, LaTeX, and stable JSON.

The JSON structure (``format: playcall-spec``, ``version: 1``) is documented in
``docs/spec-json.md`` and is a stable interface for tests and other tools::

    {
      "format": "playcall-spec", "version": 1,
      "name": "isr-demo", "source": "examples/isr/playbook.yaml",
      "options": {"contingency": "triggered", ...},
      "variables": [{"name": "TrackTargetBC", "owner": "env", "kind": "bool",
                     "role": "command", "low": 0, "high": 1, "values": []}, ...],
      "parts": {"env_init": [{"label": "init:env", "formula": "<ascii>",
                              "unicode": "<paper notation>", "latex": "...",
                              "provenance": [{"kind": "initial", "name": "R_o",
                                              "template": "(6)", "file": "...",
                                              "line": 7, "column": 8, "field": "start",
                                              "detail": "..."}]}],
                "env_safety": [...], "env_liveness": [...],
                "sys_init": [...], "sys_safety": [...], "sys_liveness": [...]}
    }

Safety formulas are printed with their □ and liveness with □◇ in text and LaTeX; the
JSON ``formula`` field holds the stored body (see :mod:`playcall.spec.model`) and
``formula_full`` the whole temporal formula.
"""

from __future__ import annotations

import json
import re
from typing import Any

from playcall.ltl.ast import Always, Eventually, Formula
from playcall.ltl.printers import to_ascii, to_latex, to_unicode
from playcall.spec.model import GR1Spec, Part, Provenance, SpecFormula

SPEC_FORMAT = "playcall-spec"
SPEC_VERSION = 1

PART_TITLES: dict[Part, str] = {
    "env_init": "Environment initial condition (θe)",
    "env_safety": "Environment safety (□ρe)",
    "env_liveness": "Environment liveness (□◇Je)",
    "sys_init": "System initial condition (θs)",
    "sys_safety": "System safety (□ρs)",
    "sys_liveness": "System liveness (□◇Js)",
}

LATEX_PART: dict[Part, str] = {
    "env_init": r"\phi_i^e",
    "env_safety": r"\phi_t^e",
    "env_liveness": r"\phi_g^e",
    "sys_init": r"\phi_i^s",
    "sys_safety": r"\phi_t^s",
    "sys_liveness": r"\phi_g^s",
}


def full_formula(part: Part, body: Formula) -> Formula:
    """The temporal formula a stored body stands for in ``part``."""
    if part.endswith("safety"):
        return Always(body)
    if part.endswith("liveness"):
        return Always(Eventually(body))
    return body


def _provenance_text(provenance: tuple[Provenance, ...]) -> str:
    return "; ".join(p.describe() for p in provenance)


def render_text(spec: GR1Spec) -> str:
    lines = [f"GR(1) specification {spec.name}" + (f"  ({spec.source})" if spec.source else "")]
    if spec.options:
        lines.append("options: " + ", ".join(f"{k}={v}" for k, v in spec.options))
    lines.append("")
    lines.append("Variables")
    for var in spec.variables:
        if var.kind == "enum":
            domain = "{" + ", ".join(var.values) + "}"
        elif var.kind == "int":
            domain = f"{var.low}..{var.high}"
        else:
            domain = "bool"
        lines.append(f"  {var.owner}  {var.name:<24} {domain:<14} {var.role}")
    lines.append("")
    lines.append("(θe ∧ □ρe ∧ ⋀□◇Je) → (θs ∧ □ρs ∧ ⋀□◇Js)")
    for part, formulas in spec.parts():
        lines.append("")
        lines.append(f"{PART_TITLES[part]}: {len(formulas)}")
        for item in formulas:
            lines.append(f"  {to_unicode(full_formula(part, item.formula))}")
            if item.provenance:
                lines.append(f"      ← {_provenance_text(item.provenance)}")
    return "\n".join(lines) + "\n"


LATEX_WIDTH = 80  # visible symbols per row of a display (about one column of an article)

_LATEX_BREAKS = (r" \leftrightarrow ", r" \rightarrow ", r" \wedge ", r" \vee ")


def _visible_length(tex: str) -> int:
    """About how many symbols ``tex`` shows: a command counts one, braces none."""
    text = re.sub(r"\\math(?:it|rm)\{", "", tex)
    text = re.sub(r"\\[A-Za-z]+ ?", "#", text)
    return len(text.replace("{", "").replace("}", ""))


def wrap_latex(tex: str, width: int = LATEX_WIDTH) -> list[str]:
    """Cut a formula's LaTeX into rows of about ``width`` visible symbols, before a binary
    operator outside any brace group (parentheses may span rows: they are plain, never
    ``\\left``/``\\right``). A piece with no such operator stays whole."""
    pieces: list[str] = []  # each starts with its operator (but the first)
    depth = 0
    start = 0
    index = 0
    while index < len(tex):
        char = tex[index]
        if char == "{":
            depth += 1
        elif char == "}":
            depth -= 1
        elif char == " " and depth == 0:
            found = next((op for op in _LATEX_BREAKS if tex.startswith(op, index)), None)
            if found is not None:
                pieces.append(tex[start:index])
                start = index + 1  # the row starts with the operator
                index += len(found)
                continue
        index += 1
    pieces.append(tex[start:])
    rows: list[str] = []
    for piece in pieces:
        if rows and _visible_length(rows[-1]) + _visible_length(piece) + 1 <= width:
            rows[-1] += " " + piece
        else:
            rows.append(piece)
    return rows


def render_latex(spec: GR1Spec) -> str:
    """One display per part, in the paper's notation: ``\\[ \\begin{aligned} ...
    \\end{aligned} \\]`` (math mode; needs ``amsmath``), every conjunct on its own row
    and long conjuncts wrapped (:func:`wrap_latex`), so the output pastes into a document."""
    out = [
        f"% GR(1) specification {spec.name}, generated by playcall",
        "% one display per part; needs \\usepackage{amsmath} (aligned) and amssymb (\\square)",
    ]
    for part, formulas in spec.parts():
        if not formulas:
            continue
        out.append(r"\[")
        out.append(r"\begin{aligned}")
        rows = []
        for index, item in enumerate(formulas):
            head = f"{LATEX_PART[part]} &= " if index == 0 else "&\\wedge "
            first, *rest = wrap_latex(to_latex(full_formula(part, item.formula)))
            rows.append(head + first)
            rows.extend("&\\quad " + row for row in rest)
        out.append(" \\\\\n".join(rows))
        out.append(r"\end{aligned}")
        out.append(r"\]")
    return "\n".join(out) + "\n"


def _provenance_json(p: Provenance) -> dict[str, Any]:
    loc = p.location
    return {
        "kind": p.kind,
        "name": p.name,
        "template": p.template,
        "file": loc.file if loc else "",
        "line": loc.line if loc else 0,
        "column": loc.column if loc else 0,
        "field": loc.field if loc else "",
        "detail": p.detail,
    }


def _formula_json(part: Part, item: SpecFormula) -> dict[str, Any]:
    full = full_formula(part, item.formula)
    return {
        "label": item.label,
        "formula": to_ascii(item.formula),
        "formula_full": to_ascii(full),
        "unicode": to_unicode(full),
        "latex": to_latex(full),
        "provenance": [_provenance_json(p) for p in item.provenance],
    }


def spec_to_json(spec: GR1Spec) -> dict[str, Any]:
    return {
        "format": SPEC_FORMAT,
        "version": SPEC_VERSION,
        "name": spec.name,
        "source": spec.source,
        "options": dict(spec.options),
        "variables": [
            {
                "name": v.name,
                "owner": v.owner,
                "kind": v.kind,
                "role": v.role,
                "low": v.low,
                "high": v.high,
                "values": list(v.values),
                "description": v.description,
            }
            for v in spec.variables
        ],
        "parts": {
            part: [_formula_json(part, f) for f in formulas] for part, formulas in spec.parts()
        },
    }


def render_json(spec: GR1Spec) -> str:
    return json.dumps(spec_to_json(spec), indent=2, ensure_ascii=False) + "\n"
