"""Fixes and suggestions speak the user's playbook, never the ISR example's names (issue
12, item 3): the loader's validation messages for every single-point breakage of the
harbor playbook, the warnings, and `explain`'s suggestions on unrealizable variants of it."""

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any

import pytest
import yaml
from click.testing import CliRunner

from playcall.cli import main
from playcall.errors import InputError
from playcall.playbook import parse_playbook

from .conftest import ROOT

HARBOR = ROOT / "examples" / "harbor" / "playbook.yaml"
HARBOR_TEXT = HARBOR.read_text(encoding="utf-8")
HARBOR_DATA: dict[str, Any] = yaml.safe_load(HARBOR_TEXT)

# names of the ISR example (examples/isr/playbook.yaml) and of its paper
ISR_NAMES = re.compile(
    r"\b(SearchArea|SearchForest\w*|SearchPerimeter|TrackTarget\w*|R_o|R_CS|R_BC|R_F|R_B|"
    r"Fuel|Sensor|Target|DataOut|isr-demo|bc-team)\b"
)


def _isr_names(text: str) -> list[str]:
    return sorted({m.group(0) for m in ISR_NAMES.finditer(text)})


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out.extend(_paths(v, (*prefix, k)))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.extend(_paths(v, (*prefix, i)))
    return out


def _broken(op: str, path: tuple[Any, ...]) -> dict[str, Any]:
    data = copy.deepcopy(HARBOR_DATA)
    parent = data
    for p in path[:-1]:
        parent = parent[p]
    key = path[-1]
    current = parent[key]
    if op == "delete":
        del parent[key]
    elif op == "null":
        parent[key] = None
    elif op == "number":
        parent[key] = 3
    elif op == "empty":
        parent[key] = {} if isinstance(current, dict) else []
    elif op == "type":
        parent[key] = (
            list(current)
            if isinstance(current, dict)
            else {"k": current}
            if isinstance(current, list)
            else [current]
        )
    elif op == "unknown":
        parent[key] = "Nowhere"
    return data


def _ops(path: tuple[Any, ...]) -> tuple[str, ...]:
    value: Any = HARBOR_DATA
    for p in path:
        value = value[p]
    if isinstance(value, dict | list):
        return ("delete", "empty", "type")
    return ("null", "number", "unknown")


def _interesting(path: tuple[Any, ...]) -> bool:
    """Every path, but the polygons' points only of the first region (they repeat)."""
    return "polygon" not in path or path[1] == "Dock"


def test_no_validation_message_of_a_broken_harbor_playbook_names_the_isr_example() -> None:
    seen = 0
    bad: list[str] = []
    for path in filter(_interesting, _paths(HARBOR_DATA)):
        for op in _ops(path):
            text = yaml.safe_dump(_broken(op, path), sort_keys=False)
            try:
                playbook = parse_playbook(text, "harbor.yaml")
            except InputError as error:
                diagnostics = error.diagnostics
            else:
                diagnostics = playbook.warnings
            for d in diagnostics:
                seen += 1
                found = _isr_names(f"{d.message}\n{d.fix}")
                if found:
                    bad.append(f"{op} {path}: {d.code}: {d.message} / fix: {d.fix} {found}")
    assert seen > 300
    assert not bad, "\n".join(bad[:20])


@pytest.mark.parametrize(
    "text",
    [
        "",
        "playbook: x\n",
        "[1, 2]\n",
        "playbook: x\nvehicles: []\nregions: {}\nbehaviors: {}\nplays: {}\n",
        "playbook: x\nvehicles: [a]\nregions: {A: {}}\nbehaviors: {B: {task: LoiterTask}}\n"
        "plays: {P: {region_1: A}}\nassumptions: [3]\nguarantees: ['x = 1']\n"
        "adjacency: 5\ncontingencies: [{}]\n",
    ],
)
def test_messages_of_an_almost_empty_playbook_use_placeholders(text: str) -> None:
    with pytest.raises(InputError) as info:
        parse_playbook(text, "x.yaml")
    rendered = info.value.render()
    assert not _isr_names(rendered), rendered


def _variant(tmp_path: Path, name: str, change: dict[str, Any]) -> Path:
    data = copy.deepcopy(HARBOR_DATA)
    data.update(change)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


VARIANTS: dict[str, dict[str, Any]] = {
    "dock-guarantee": {
        "guarantees": [*HARBOR_DATA["guarantees"], "G (!Battery -> !X Dock)"],
    },
    "unmerged": {"options": {"merge_behaviors": False}},
    "exclusive": {
        "options": {"exclusive_behaviors": True},
        "guarantees": [*HARBOR_DATA["guarantees"], "G !BerthA"],
    },
    "cut-berth": {
        "adjacency": {
            "Dock": ["Channel"],
            "Channel": ["Dock", "BerthB", "OpenWater"],
            "BerthA": [],
            "BerthB": ["Channel", "OpenWater"],
            "OpenWater": ["Channel", "BerthB"],
        },
    },
    "far-contact": {
        "assumptions": [],
        "adjacency": {
            "Dock": ["Channel"],
            "Channel": ["Dock", "BerthA"],
            "BerthA": ["Channel", "BerthB"],
            "BerthB": ["BerthA", "OpenWater"],
            "OpenWater": ["BerthB"],
        },
        "plays": {
            "PatrolOpen": HARBOR_DATA["plays"]["PatrolOpen"],
            "EscortIn": HARBOR_DATA["plays"]["EscortIn"],
            "GuardBerths": {
                "behavior_1": "Patrol",
                "region_1": "Dock",
                "mission_sensor": "Contact",
                "behavior_2": "Intercept",
                "region_2": "OpenWater",
                "health": ["Battery"],
            },
        },
    },
    "start-conflict": {"guarantees": [*HARBOR_DATA["guarantees"], "BerthB"]},
}


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_explain_suggestions_on_harbor_variants_use_harbor_names(
    tmp_path: Path, name: str
) -> None:
    path = _variant(tmp_path, name, VARIANTS[name])
    out = CliRunner().invoke(main, ["explain", str(path)])
    assert out.exit_code == 1, out.output
    assert "Suggestions:" in out.output, out.output
    assert not _isr_names(out.output), out.output


def test_check_and_warnings_on_harbor_variants_use_harbor_names(tmp_path: Path) -> None:
    path = _variant(tmp_path, "never-called", {"assumptions": ["G !X EscortIn"]})
    out = CliRunner().invoke(main, ["check", str(path)])
    assert out.exit_code == 0, out.output
    assert "EscortIn can never be called" in out.output
    assert not _isr_names(out.output), out.output
