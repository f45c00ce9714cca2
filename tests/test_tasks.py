"""Behaviors as CMASI task messages: the Fig. 4 sequence, field names per task type,
parameters, cancel on turn-off, stable IDs, coordinate frames, JSON."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from playcall.playbook import load_playbook, parse_playbook
from playcall.playbook.model import Playbook
from playcall.runtime.executor import Executor
from playcall.runtime.tasks import (
    GeoFrame,
    TaskEmitter,
    TaskError,
    centroid,
    entity_id,
    task_id,
    task_message,
)

from .test_codegen_differential import isr_controller

ROOT = Path(__file__).resolve().parent.parent
ISR = ROOT / "examples" / "isr" / "playbook.yaml"


def isr_playbook() -> Playbook:
    return load_playbook(ISR)


def fig4_messages() -> list[tuple[int, dict[str, Any]]]:
    """Fig. 4: TrackTargetBC at 0, Target at 4, Fuel low at 7, Target gone at 10, Fuel back
    at 14; 22 steps. Returns (step, message) for every message the emitter sent."""
    ex = Executor(isr_controller())
    inputs = {v.name: 0 for v in ex.spec.inputs}
    inputs.update(Fuel=1, Sensor=1)
    ex.reset(inputs)
    emitter = TaskEmitter(isr_playbook(), vehicle="uav-2")
    out = [(0, m) for m in emitter.update_view(ex.view())]
    events = {
        0: {"TrackTargetBC": 1},
        4: {"Target": 1},
        7: {"Fuel": 0},
        10: {"Target": 0},
        14: {"Fuel": 1},
    }
    for step in range(22):
        inputs.update(events.get(step, {}))
        result = ex.step(inputs)
        assert not result.events
        out += [(step + 1, m) for m in emitter.update_view(ex.view())]
    out += [(23, m) for m in emitter.cancel_all()]
    return out


def _summary(messages: list[tuple[int, dict[str, Any]]]) -> list[tuple[str, str, str | None]]:
    return [(m["type"], m["behavior"], m["region"]) for _, m in messages]


def test_fig4_sequence_starts_and_cancels_tasks() -> None:
    messages = fig4_messages()
    summary = _summary(messages)
    assert summary[0] == ("start", "SearchArea", "R_BC")
    # the target is found: searching stops, tracking starts, in the building complex
    k = summary.index(("start", "TrackTarget", "R_BC"))
    assert summary[k - 1] == ("cancel", "SearchArea", "R_BC")
    # fuel low: tracking stops, the vehicle refuels at the control station
    k = summary.index(("start", "Refuel", "R_CS"))
    assert ("cancel", "TrackTarget", "R_BC") in summary[:k]
    assert summary.index(("cancel", "Refuel", "R_CS")) > k
    # fuel back: back to the search (the target is gone)
    assert summary.count(("start", "SearchArea", "R_BC")) == 2
    # every start is cancelled exactly once, with the same TaskID
    started = [m["TaskID"] for _, m in messages if m["type"] == "start"]
    cancelled = [m["TaskID"] for _, m in messages if m["type"] == "cancel"]
    assert sorted(started) == sorted(cancelled)
    # the messages are JSON
    text = json.dumps([m for _, m in messages])
    assert json.loads(text) == [m for _, m in messages]


def test_area_search_task_fields() -> None:
    playbook = isr_playbook()
    message = task_message(playbook, "SearchArea", "R_BC", vehicle="uav-3")
    assert message["type"] == "start" and message["datatype"] == "afrl.cmasi.AreaSearchTask"
    task = message["task"]
    for field in (
        "TaskID",
        "Label",
        "EligibleEntities",
        "RevisitRate",
        "Parameters",
        "Priority",
        "Required",
        "DesiredWavelengthBands",
        "DwellTime",
        "GroundSampleDistance",
        "SearchArea",
        "ViewAngleList",
    ):
        assert field in task, field
    assert task["EligibleEntities"] == [3]
    points = task["SearchArea"]["Polygon"]["BoundaryPoints"]
    polygon = playbook.region("R_BC").polygon
    assert polygon is not None
    # x, y are Longitude, Latitude by default
    assert [(p["Longitude"], p["Latitude"]) for p in points] == [
        (float(x), float(y)) for x, y in polygon
    ]
    assert all(set(p) == {"Latitude", "Longitude", "Altitude", "AltitudeType"} for p in points)
    assert {"Key": "playcall.region", "Value": "R_BC"} in task["Parameters"]


def test_line_point_loiter_and_must_fly_fields() -> None:
    playbook = isr_playbook()
    line = task_message(playbook, "SearchPerimeter", "R_F")["task"]
    assert line["PointList"][0] == line["PointList"][-1]  # the closed perimeter
    assert len(line["PointList"]) == 5 and "UseInertialViewAngles" in line
    loiter = task_message(playbook, "Refuel", "R_CS")["task"]
    action = loiter["DesiredAction"]
    for field in (
        "LoiterType",
        "Radius",
        "Axis",
        "Length",
        "Direction",
        "Duration",
        "Airspeed",
        "Location",
    ):
        assert field in action, field
    assert action["LoiterType"] == "Circular" and action["Duration"] == -1
    assert action["Location"]["Longitude"] == pytest.approx(2.5)  # the centroid of R_CS
    assert action["Location"]["Latitude"] == pytest.approx(2.5)
    assert action["AssociatedTaskList"] == [loiter["TaskID"]]
    text = """
playbook: kinds
vehicles: ["7"]
hub: O
regions:
  O: {polygon: [[0, 0], [1000, 0], [1000, 1000], [0, 1000]]}
  A: {polygon: [[0, 0], [100, 0], [100, 100], [0, 100]]}
behaviors:
  Look: {task: PointSearchTask, parameters: {StandoffDistance: 50, DwellTime: 3000}}
  Fly: {task: MustFlyTask}
  Orbit:
    task: LoiterTask
    parameters: {LoiterType: Racetrack, Radius: 250, Duration: 60000, Altitude: 300,
                 Direction: Clockwise, Note: keep clear of the tower}
  Scan:
    task: AreaSearchTask
    parameters:
      DesiredWavelengthBands: [EO, IR]
      ViewAngleList: [{AzimuthCenterline: 0, VerticalCenterline: -45, AzimuthExtent: 30,
                       VerticalExtent: 20}]
plays:
  P: {behavior_1: Look, region_1: A, health: []}
  Q: {behavior_1: Fly, region_1: A, health: []}
  R: {behavior_1: Orbit, region_1: A, health: []}
  S: {behavior_1: Scan, region_1: A, health: []}
"""
    playbook = parse_playbook(text, "<kinds>")
    frame = GeoFrame(mode="local", origin=(45.0, 7.0))
    look = task_message(playbook, "Look", "A", frame=frame)["task"]
    assert look["StandoffDistance"] == 50 and look["DwellTime"] == 3000
    assert look["EligibleEntities"] == [7]
    here = look["SearchLocation"]
    assert here["Latitude"] == pytest.approx(45.0 + math.degrees(50 / 6_378_137.0))
    assert here["Latitude"] > 45.0 and here["Longitude"] > 7.0
    fly = task_message(playbook, "Fly", "A", frame=frame)["task"]
    assert fly["Position"] == here and fly["UseAltitude"] is True
    orbit = task_message(playbook, "Orbit", "A", frame=frame)["task"]
    action = orbit["DesiredAction"]
    assert action["LoiterType"] == "Racetrack" and action["Radius"] == 250
    assert action["Duration"] == 60000 and action["Direction"] == "Clockwise"
    assert action["Location"]["Altitude"] == 300.0
    assert {"Key": "Note", "Value": "keep clear of the tower"} in orbit["Parameters"]
    scan = task_message(playbook, "Scan", "A", frame=frame)["task"]
    assert scan["DesiredWavelengthBands"] == ["EO", "IR"]
    assert scan["ViewAngleList"] == [
        {
            "AzimuthCenterline": 0,
            "VerticalCenterline": -45,
            "AzimuthExtent": 30,
            "VerticalExtent": 20,
        }
    ]
    # without a Radius parameter a loiter circles the region: its circumradius, in metres
    radius = task_message(
        parse_playbook(text.replace("Radius: 250, ", ""), "<k>"), "Orbit", "A", frame=frame
    )["task"]["DesiredAction"]["Radius"]
    assert radius == pytest.approx(math.hypot(50, 50))
    json.dumps([look, fly, orbit, scan])


def test_region_change_and_turn_off() -> None:
    emitter = TaskEmitter(isr_playbook())
    first = emitter.update(["SearchArea"], "R_BC")
    assert _summary([(0, m) for m in first]) == [("start", "SearchArea", "R_BC")]
    assert emitter.update(["SearchArea"], "R_BC") == []  # nothing changed
    moved = emitter.update(["SearchArea"], "R_F")
    assert _summary([(0, m) for m in moved]) == [
        ("cancel", "SearchArea", "R_BC"),
        ("start", "SearchArea", "R_F"),
    ]
    off = emitter.update([], "R_F")
    assert off[0]["CancelTask"] == {"Vehicles": [1], "CanceledTasks": [moved[1]["TaskID"]]}
    assert emitter.active == {}


def test_task_ids_are_stable_and_distinct() -> None:
    ids = {
        task_id(v, b, r)
        for v in ("uav-1", "uav-2")
        for b in ("SearchArea", "Refuel")
        for r in ("R_BC", "R_CS", None)
    }
    assert len(ids) == 12 and all(0 < i < 2**48 for i in ids)
    assert task_id("uav-1", "SearchArea", "R_BC") == task_id("uav-1", "SearchArea", "R_BC")
    a = task_message(isr_playbook(), "SearchArea", "R_BC")
    b = task_message(isr_playbook(), "SearchArea", "R_BC")
    assert a == b and a["TaskID"] == task_id("uav-1", "SearchArea", "R_BC")
    assert entity_id("12", 0) == 12 and entity_id("uav-3", 0) == 3 and entity_id("alpha", 4) == 5


def test_unknown_names_and_missing_geometry() -> None:
    playbook = isr_playbook()
    with pytest.raises(TaskError, match="unknown behavior"):
        task_message(playbook, "Dance", "R_BC")
    with pytest.raises(TaskError, match="unknown region"):
        TaskEmitter(playbook).update(["SearchArea"], "R_X")
    nowhere = task_message(playbook, "SearchArea", None)
    assert nowhere["task"]["SearchArea"] is None and nowhere["region"] is None
    assert centroid(((0, 0), (2, 0), (2, 2), (0, 2))) == pytest.approx((1.0, 1.0))
    assert centroid(((0, 0), (1, 1), (2, 2))) == pytest.approx((1.0, 1.0))  # flat
