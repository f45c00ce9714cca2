"""pipeline.controller_for: the one way the commands and the fleet get a controller."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from playcall.controller.jsonio import controller_to_json, save_controller
from playcall.controller.symbolic import SymbolicController
from playcall.errors import UnrealizableError
from playcall.pipeline import (
    ControllerMismatch,
    controller_for,
    is_controller_path,
)
from playcall.playbook import load_playbook

from .conftest import ROOT

ISR = ROOT / "examples" / "isr" / "playbook.yaml"
UNREALIZABLE = ROOT / "tests" / "playbooks" / "unrealizable" / "far-mission-sensor.yaml"


def test_a_playbook_file_and_a_loaded_playbook_give_the_same_controller() -> None:
    from_file = controller_for(ISR)
    from_object = controller_for(load_playbook(ISR))
    assert isinstance(from_file.controller, SymbolicController)
    assert from_file.playbook is not None and from_file.playbook.name == "isr-demo"
    assert from_file.controller.vehicles == from_object.controller.vehicles
    assert from_file.controller.goal_labels == from_object.controller.goal_labels
    # the second comes from the controller cache (its BDDs live in another manager):
    # the same node tables say it is the same controller
    first, second = (controller_to_json(c.controller) for c in (from_file, from_object))
    assert first["symbolic"] == second["symbolic"] and first["spec"] == second["spec"]


def test_a_controller_file_is_loaded_and_checked_against_the_vehicle(tmp_path: Path) -> None:
    found = controller_for(ISR)
    path = tmp_path / "controller.data"  # not .json: recognized by its first character
    save_controller(found.controller, path)
    assert is_controller_path(path) and not is_controller_path(ISR)
    loaded = controller_for(path, vehicle=found.controller.vehicles[0])
    assert loaded.playbook is None and loaded.controller.name == found.controller.name
    with pytest.raises(ControllerMismatch, match="is not for vehicle ugv-9: it lists uav-1"):
        controller_for(path, vehicle="ugv-9")
    save_controller(replace(found.controller, vehicles=()), path)
    with pytest.raises(ControllerMismatch, match="no vehicle at all"):
        controller_for(path, vehicle="uav-1")


def test_an_unrealizable_playbook_names_itself_and_explain() -> None:
    with pytest.raises(UnrealizableError) as caught:
        controller_for(UNREALIZABLE)
    assert str(UNREALIZABLE) in str(caught.value)
    assert f"run `playcall explain {UNREALIZABLE}`" in str(caught.value)
    assert caught.value.exit_code == 1
