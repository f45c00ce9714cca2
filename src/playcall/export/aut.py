"""Write a :class:`Controller` in LTLMoP's ``.aut`` format (the explicit strategy JTLV and
slugs print for LTLMoP), and read such a file back (for tests and tools).

One block per state::

    State 3 with rank 1 -> <Target:0, Fuel:1, bit0:1, bit1:0, SearchArea:0, ...>
        With successors : 4, 7

``rank`` is the goal counter (the index of the system liveness goal the strategy pursues,
:attr:`ControllerState.goal`); a state without successors (no admissible input) ends with
``With no successors.``. Propositions, as in :mod:`playcall.export.ltlmop`: inputs first,
then outputs, in the spec's order. The region enum variable is LTLMoP's region bits
``bit0 ... bit{w-1}`` holding the region's index (its position among the playbook's
regions) in binary with ``bit0`` the most significant bit, as LTLMoP's
``parseEnglishToLTL.bitEncoding``; ``region_encoding="names"`` writes one proposition per
region instead (LTLMoP without ``use_region_bit_encoding``). Other enum variables are one
proposition per value; integer variables are their binary bits ``x@k`` (escaped, least
significant first). Names are escaped with LTLMoP's scheme, like the ``.spec`` export.

Lines that are not state or successor lines are comments for LTLMoP (its reader looks
only for those two patterns); the header names the playbook, playcall's version and the
initial states.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Literal, TypeAlias

from playcall.controller.model import Controller
from playcall.export.ltlmop import SCHEME
from playcall.export.names import NameTable, header_lines
from playcall.spec.bits import BitLayout
from playcall.spec.model import Variable

__all__ = ["AutState", "RegionEncoding", "parse_aut", "to_aut"]

RegionEncoding: TypeAlias = Literal["bits", "names"]


def _region_variable(controller: Controller) -> Variable | None:
    enums = [v for v in controller.spec.variables if v.kind == "enum" and v.owner == "sys"]
    return next((v for v in enums if v.role == "region"), None)


def _columns(controller: Controller, encoding: RegionEncoding) -> list[tuple[str, int, str, int]]:
    """``(proposition, variable position, how, parameter)`` for every column."""
    region = _region_variable(controller)
    cols: list[tuple[str, int, str, int]] = []
    layout = BitLayout.of(controller.spec)
    for placed in (*layout.inputs, *layout.outputs):
        var, i = placed.variable, placed.position
        if var.kind == "bool":
            cols.append((var.name, i, "bool", 0))
        elif var is region and encoding == "bits":
            width = placed.width  # LTLMoP: ceil(log2(#regions))
            for k in range(width):
                cols.append((f"bit{k}", i, "msb", width - 1 - k))
        elif var.kind == "enum":
            for index, value in enumerate(var.values):
                cols.append((value, i, "value", index))
        else:
            for k, name in enumerate(placed.names):
                cols.append((name, i, "bit", k))
    return cols


def to_aut(
    controller: Controller, *, region_encoding: RegionEncoding = "bits", header: bool = True
) -> str:
    """The controller as LTLMoP ``.aut`` text."""
    spec = controller.spec
    names = NameTable(SCHEME, spec.source or spec.name)
    cols = _columns(controller, region_encoding)
    for prop, _, how, _ in cols:
        # LTLMoP's own region bits are written as they are
        if how != "msb":
            names.add(prop)
    printed = [prop if how == "msb" else names(prop) for prop, _, how, _ in cols]
    variables = spec.variables
    out: list[str] = []
    if header:
        out.extend(header_lines(spec, "LTLMoP automaton", "#", names))
        initial = ", ".join(str(s) for s in controller.initial) or "-"
        out.append(f"# initial states: {initial}")
        region = _region_variable(controller)
        if region is not None and region_encoding == "bits":
            width = sum(1 for _, _, how, _ in cols if how == "msb")
            codes = ", ".join(
                f"{v} = {format(k, f'0{width}b') if width else '-'}"
                for k, v in enumerate(region.values)
            )
            out.append(f"# region bits (bit0 most significant): {codes}")
        out.append("")
    for state in controller.states:
        values: list[str] = []
        for (_, pos, how, param), name in zip(cols, printed, strict=True):
            raw = state.values[pos]
            var = variables[pos]
            if how == "bool":
                bit = raw
            elif how == "msb":
                bit = (raw >> param) & 1
            elif how == "value":
                bit = int(raw == param)
            else:
                bit = ((raw - var.low) >> param) & 1
            values.append(f"{name}:{int(bit)}")
        out.append(f"State {state.id} with rank {state.goal} -> <{', '.join(values)}>")
        succ = controller.successors[state.id]
        if succ:
            out.append("\tWith successors : " + ", ".join(str(s) for s in succ))
        else:
            out.append("\tWith no successors.")
    return "\n".join(out) + "\n"


@dataclass(frozen=True, slots=True)
class AutState:
    id: int
    rank: int
    values: tuple[tuple[str, int], ...]
    successors: tuple[int, ...]


_STATE = re.compile(r"State (\d+) with rank (\d+) -> <(.*)>\s*$")
_SUCC = re.compile(r"\s*With successors : (.*)$")
_NONE = re.compile(r"\s*With no successors\.?\s*$")


def parse_aut(text: str) -> list[AutState]:
    """The states of an ``.aut`` text (the two line patterns LTLMoP reads; other lines
    are skipped). Raises ``ValueError`` for a state without a successor line."""
    states: list[AutState] = []
    pending: tuple[int, int, tuple[tuple[str, int], ...]] | None = None
    for line in text.splitlines():
        m = _STATE.match(line)
        if m:
            if pending is not None:
                raise ValueError(f"state {pending[0]} has no successor line")
            pairs = []
            for item in m.group(3).split(","):
                if item.strip():
                    key, _, value = item.strip().partition(":")
                    pairs.append((key, int(value)))
            pending = (int(m.group(1)), int(m.group(2)), tuple(pairs))
            continue
        if pending is None:
            continue
        s = _SUCC.match(line)
        if s or _NONE.match(line):
            succ = tuple(int(x) for x in s.group(1).split(",") if x.strip()) if s else ()
            states.append(AutState(pending[0], pending[1], pending[2], succ))
            pending = None
    if pending is not None:
        raise ValueError(f"state {pending[0]} has no successor line")
    return states
