"""The signed messages' envelope (fleet, sender, seq, ts_ms, nonce): every parser checks it
the same way, and a message's body parses back to the message."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from playcall.fleet.messages import (
    Call,
    Directive,
    Rejected,
    SensorUpdate,
    TeamStatus,
    parse_call,
    parse_directive,
    parse_sensors,
    parse_team_status,
)

ENVELOPE = {"fleet": "test", "sender": "op-1", "seq": 3, "ts_ms": 1000, "nonce": "ab12"}

MESSAGES: list[tuple[Any, Callable[[dict[str, Any]], Any]]] = [
    (Call(**ENVELOPE, call_id="c-1", play="SearchForest", vehicle="uav-1"), parse_call),
    (SensorUpdate(**ENVELOPE, vehicle="uav-1", values=(("Fuel", False),)), parse_sensors),
    (
        Directive(**ENVELOPE, vehicle="uav-1", step=4, state=2, values=(("region", 1),)),
        parse_directive,
    ),
]


@pytest.mark.parametrize(("message", "parse"), MESSAGES)
def test_a_body_parses_back(message: Any, parse: Callable[[dict[str, Any]], Any]) -> None:
    assert parse(message.body()) == message


ENVELOPE_ONLY = [*MESSAGES, (TeamStatus(**ENVELOPE, status={}), parse_team_status)]
"""A team status's own fields are checked after the envelope (tests/test_team_runtime.py
checks them): an envelope defect is found first even in an empty status."""


@pytest.mark.parametrize(("message", "parse"), ENVELOPE_ONLY)
@pytest.mark.parametrize(
    ("field", "value", "detail"),
    [
        ("seq", -1, "seq and ts_ms must be >= 0"),
        ("ts_ms", -5, "seq and ts_ms must be >= 0"),
        ("seq", "3", "field 'seq' has the wrong type"),
        ("seq", True, "field 'seq' has the wrong type"),
        ("fleet", None, "missing field 'fleet'"),
        ("nonce", None, "missing field 'nonce'"),
        ("sender", "x" * 5000, "field 'sender' is too long"),
    ],
)
def test_every_parser_checks_the_envelope(
    message: Any, parse: Callable[[dict[str, Any]], Any], field: str, value: Any, detail: str
) -> None:
    body = message.body()
    if value is None:
        del body[field]
    else:
        body[field] = value
    with pytest.raises(Rejected) as caught:
        parse(body)
    assert caught.value.reason == "malformed" and caught.value.detail == detail


def test_a_directive_step_must_not_be_negative() -> None:
    body = MESSAGES[2][0].body()
    body["step"] = -1
    with pytest.raises(Rejected, match="step must be >= 0"):
        parse_directive(body)
