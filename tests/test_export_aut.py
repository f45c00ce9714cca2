"""The LTLMoP ``.aut`` writer: every state, rank and successor of the controller, values
decodable back to the controller's valuations."""

from __future__ import annotations

import functools
from pathlib import Path

import pytest

from playcall.controller.model import Controller
from playcall.export import unescape_name
from playcall.export.aut import parse_aut, to_aut
from playcall.pipeline import load_spec, synthesize
from playcall.playbook import parse_playbook
from playcall.spec.compiler import compile_playbook

from .test_export_golden import SMALL_PLAYBOOK
from .test_export_syntax import KEYWORD_PLAYBOOK

ROOT = Path(__file__).resolve().parent.parent


@functools.cache
def isr_controller() -> Controller:
    result = synthesize(load_spec(ROOT / "examples" / "isr" / "playbook.yaml").spec, explicit=True)
    assert result.explicit is not None
    return result.explicit


def controller_of(text: str) -> Controller:
    result = synthesize(compile_playbook(parse_playbook(text, "p.yaml")), explicit=True)
    assert result.explicit is not None
    return result.explicit


def decode(controller: Controller, values: dict[str, int], encoding: str) -> tuple[int, ...]:
    """A state's variable values from its ``.aut`` propositions."""
    out: list[int] = []
    for var in controller.spec.variables:
        if var.kind == "bool":
            out.append(values[var.name])
        elif var.role == "region" and encoding == "bits":
            width = (len(var.values) - 1).bit_length()
            index = 0
            for k in range(width):  # bit0 is the most significant bit
                index = index * 2 + values[f"bit{k}"]
            out.append(index)
        else:
            hot = [i for i, v in enumerate(var.values) if values[v]]
            assert len(hot) == 1
            out.append(hot[0])
    return tuple(out)


@pytest.mark.parametrize("encoding", ["bits", "names"])
@pytest.mark.parametrize("which", ["isr", "small", "keywords"])
def test_aut_lists_the_controller(which: str, encoding: str) -> None:
    controller = {
        "isr": isr_controller,
        "small": lambda: controller_of(SMALL_PLAYBOOK),
        "keywords": lambda: controller_of(KEYWORD_PLAYBOOK),
    }[which]()
    text = to_aut(controller, region_encoding=encoding)  # type: ignore[arg-type]
    states = parse_aut(text)
    assert [s.id for s in states] == [s.id for s in controller.states]
    for parsed, state in zip(states, controller.states, strict=True):
        assert parsed.rank == state.goal
        assert parsed.successors == controller.successors[state.id]
        values = {unescape_name(k) if not k.startswith("bit") else k: v for k, v in parsed.values}
        assert decode(controller, values, encoding) == state.values
    assert f"# initial states: {', '.join(map(str, controller.initial))}" in text


def test_aut_region_bits_follow_ltlmop() -> None:
    text = to_aut(isr_controller())
    assert "# region bits (bit0 most significant): R_o = 00, R_CS = 01, R_BC = 10, R_F = 11" in text
    first = text.splitlines()[5]
    assert first.startswith("State 0 with rank 0 -> <TrackTargetBC:0, ")
    assert "bit0:0, bit1:0" in first  # the ISR controller starts in R_o


def test_aut_names_are_escaped_like_the_spec_export() -> None:
    text = to_aut(controller_of(KEYWORD_PLAYBOOK))
    assert "pc_next:" in text and "module:" in text
    assert "#   pc_next = next" in text


def test_parse_aut_rejects_a_state_without_successors_line() -> None:
    with pytest.raises(ValueError, match="no successor line"):
        parse_aut("State 0 with rank 0 -> <a:1>\n")
    states = parse_aut("junk\nState 0 with rank 2 -> <a:1, b:0>\n\tWith no successors.\n")
    assert states[0].successors == () and states[0].rank == 2
