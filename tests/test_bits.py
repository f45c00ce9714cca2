"""BitLayout: one place for the widths, names and offsets of a spec's bits, and every user
(the BDD context, the slugs and TLSF exporters, LTLMoP's automaton, codegen, the command
line's summary) agrees with it."""

from __future__ import annotations

import re

from playcall.cli._common import variables_line
from playcall.codegen.nodes import StepBits
from playcall.codegen.symbolic import build_symbolic_table
from playcall.export import export_spec, unescape_name
from playcall.export.aut import to_aut
from playcall.pipeline import load_spec, synthesize
from playcall.spec.bits import BitLayout, bit_name, width_for
from playcall.spec.model import GR1Spec, Variable
from playcall.symbolic.context import SymbolicContext

from .conftest import ISR

VARIABLES = (
    Variable("flag", "env"),
    Variable("mode", "sys", kind="enum", high=2, values=("a", "b", "c")),
    Variable("only", "sys", kind="enum", high=0, values=("x",)),
    Variable("level", "env", kind="int", low=3, high=3),
    Variable("count", "env", kind="int", low=-4, high=11),
    Variable("go", "sys"),
)


def test_widths_names_and_offsets_of_every_kind_of_variable() -> None:
    layout = BitLayout.of(GR1Spec("mixed", VARIABLES))
    rows = [(b.name, b.width, b.names, b.offset, b.owner_offset) for b in layout]
    assert rows == [
        ("flag", 1, ("flag",), 0, 0),
        ("mode", 2, ("mode@0", "mode@1"), 1, 0),
        ("only", 0, (), 3, 2),  # a single value is a constant: no bit
        ("level", 0, (), 3, 1),
        ("count", 4, ("count@0", "count@1", "count@2", "count@3"), 3, 1),
        ("go", 1, ("go",), 7, 2),
    ]
    assert (layout.input_bits, layout.output_bits, layout.state_bits) == (5, 3, 8)
    assert [b.name for b in layout.inputs] == ["flag", "level", "count"]
    assert [b.name for b in layout.outputs] == ["mode", "only", "go"]
    assert layout["count"].msb_first == ("count@3", "count@2", "count@1", "count@0")
    assert layout["count"].code_bits(-3) == (True, False, False, False)  # offset 1
    assert layout.names("mode") == VARIABLES[1].bit_names
    assert [width_for(n) for n in (1, 2, 3, 4, 5, 34)] == [0, 1, 2, 2, 3, 6]
    assert bit_name("region", 2) == "region@2"


def test_the_bdd_context_declares_the_layouts_bits() -> None:
    spec = load_spec(ISR).spec
    layout = BitLayout.of(spec)
    ctx = SymbolicContext(spec.variables)
    assert ctx.layout == layout
    for placed in layout:
        assert ctx.encoding(placed.name).bits == placed.msb_first
    assert len(ctx.current_bits) == layout.state_bits
    assert len(ctx.env_bits) == layout.input_bits and len(ctx.sys_bits) == layout.output_bits


def test_the_exporters_write_the_layouts_bits() -> None:
    spec = GR1Spec("mixed", VARIABLES)
    layout = BitLayout.of(spec)
    slugsin = export_spec(spec, "slugsin", header=False)
    inputs = slugsin.split("[INPUT]\n")[1].split("\n\n")[0].splitlines()
    want = [
        f"{n}.{b.low}.{b.variable.high}" if k == 0 and b.variable.kind != "bool" else n
        for b in layout.inputs
        for k, n in enumerate(b.names)
    ]
    assert inputs == want
    tlsf = export_spec(spec, "tlsf", header=False)
    signals = tlsf.split("INPUTS {\n")[1].split("}")[0].split()
    assert [unescape_name(n.rstrip(";")) for n in signals] == [
        n for b in layout.inputs for n in b.names
    ]


def test_the_summary_line_counts_the_layouts_bits() -> None:
    spec = GR1Spec("mixed", VARIABLES)
    assert variables_line(spec) == "  variables: 3 inputs (5 bits), 3 outputs (3 bits)"


def test_codegen_and_the_automaton_place_bits_by_the_layout() -> None:
    spec = load_spec(ISR).spec
    layout = BitLayout.of(spec)
    result = synthesize(spec, explicit=True)
    assert result.controller is not None and result.explicit is not None
    table = build_symbolic_table(result.controller)
    step = StepBits.of(layout, len(result.controller.goals))
    assert (table.current, table.goal, table.next_inputs) == (
        step.current,
        step.goal,
        step.next_inputs,
    )
    assert table.bit_count == layout.state_bits + width_for(table.goal_count) + layout.input_bits
    region = next(b for b in layout.outputs if b.variable.role == "region")
    first = to_aut(result.explicit).split("State 0 with rank")[1].splitlines()[0]
    bits = re.findall(r"\bbit(\d+):", first)
    assert [int(k) for k in bits] == list(range(region.width))
