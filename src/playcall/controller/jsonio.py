"""The controller file: a documented, versioned JSON format (docs/controller-format.md).

::

    {
      "format": "playcall-controller",
      "version": 1,
      "playcall": "0.1.0",                  # the version that wrote it
      "name": "isr-demo",
      "vehicles": ["uav-1", ...],           # vehicle IDs allowed to load it
      "goals": ["play:TrackTargetBC:liveness", ...],   # system liveness, counter order
      "metadata": {"semantics": "slugs", ...},
      "spec": { ... playcall-spec version 1, see docs/spec-json.md ... },
      "variables": ["TrackTargetBC", ..., "region", "SearchArea", ...],
      "initial": [0],
      "states": [
        {"id": 0, "goal": 0, "values": [0, 0, ..., 0, 0],
         "view": {"play": null, "region": "R_o", "behaviors": [], "sensors": {...}},
         "successors": [1, 2, 3, 4]}
      ]
    }

``values`` are in ``variables`` order (booleans 0/1, enumerations the value's index);
``view`` repeats the state in playbook terms for people and other tools (it is ignored on
load). A file is self-contained: the executor needs nothing else to run it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from playcall import __version__
from playcall.controller.model import Controller, ControllerState
from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.spec.jsonio import spec_from_json
from playcall.spec.render import spec_to_json

CONTROLLER_FORMAT = "playcall-controller"
CONTROLLER_VERSION = 1


def controller_to_json(controller: Controller) -> dict[str, Any]:
    states = []
    for state in controller.states:
        view = controller.view(state.id)
        states.append(
            {
                "id": state.id,
                "goal": state.goal,
                "values": list(state.values),
                "view": {
                    "play": view.play,
                    "region": view.region,
                    "behaviors": list(view.behaviors),
                    "sensors": dict(view.sensors),
                    **({"other": dict(view.other)} if view.other else {}),
                },
                "successors": list(controller.successors[state.id]),
            }
        )
    return {
        "format": CONTROLLER_FORMAT,
        "version": CONTROLLER_VERSION,
        "playcall": __version__,
        "name": controller.name,
        "vehicles": list(controller.vehicles),
        "goals": list(controller.goals),
        "metadata": dict(controller.metadata),
        "spec": spec_to_json(controller.spec),
        "variables": [v.name for v in controller.spec.variables],
        "initial": list(controller.initial),
        "states": states,
    }


def dumps(controller: Controller) -> str:
    return json.dumps(controller_to_json(controller), indent=1, ensure_ascii=False) + "\n"


def save_controller(controller: Controller, path: str | Path) -> Path:
    """Write atomically (never a half-written file)."""
    import os

    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.tmp{os.getpid()}")
    tmp.write_text(dumps(controller), encoding="utf-8")
    os.replace(tmp, target)
    return target


def _bad(source: str, message: str, fix: str = "regenerate it with `playcall synth`") -> InputError:
    return InputError([Diagnostic(SourceLocation(source), message, fix, "bad-controller")])


def controller_from_json(data: Any, source: str = "<controller>") -> Controller:
    if not isinstance(data, dict) or data.get("format") != CONTROLLER_FORMAT:
        raise _bad(source, f"not a playcall controller file (format {CONTROLLER_FORMAT!r})")
    if data.get("version") != CONTROLLER_VERSION:
        raise _bad(
            source,
            f"controller format version {data.get('version')!r} is not supported "
            f"(this playcall reads version {CONTROLLER_VERSION})",
        )
    spec = spec_from_json(data["spec"], source)
    try:
        names = [v.name for v in spec.variables]
        if list(data["variables"]) != names:
            raise _bad(source, "the variable list does not match the embedded specification")
        states = []
        successors = []
        for index, item in enumerate(data["states"]):
            if int(item["id"]) != index:
                raise _bad(source, f"state {index} has id {item['id']}; ids must be 0..n-1")
            values = tuple(int(x) for x in item["values"])
            if len(values) != len(names):
                raise _bad(source, f"state {index} has {len(values)} values, not {len(names)}")
            states.append(ControllerState(index, values, int(item["goal"])))
            successors.append(tuple(int(s) for s in item["successors"]))
        count = len(states)
        for index, succ in enumerate(successors):
            for s in succ:
                if not 0 <= s < count:
                    raise _bad(source, f"state {index} has a successor {s} that does not exist")
        initial = tuple(int(s) for s in data["initial"])
        if any(not 0 <= s < count for s in initial):
            raise _bad(source, "an initial state does not exist")
    except (KeyError, TypeError, ValueError) as error:
        raise _bad(source, f"malformed controller file: {error}") from None
    return Controller(
        name=str(data.get("name", "")),
        spec=spec,
        states=tuple(states),
        initial=initial,
        successors=tuple(successors),
        vehicles=tuple(str(v) for v in data.get("vehicles", ())),
        goals=tuple(str(g) for g in data.get("goals", ())),
        metadata=tuple((str(k), str(v)) for k, v in dict(data.get("metadata", {})).items()),
    )


def load_controller(path: str | Path) -> Controller:
    file = Path(path)
    try:
        text = file.read_text(encoding="utf-8")
    except OSError as error:
        raise _bad(
            str(file), f"cannot read the controller: {error.strerror}", "check the path"
        ) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(str(file), error.lineno, error.colno),
                    f"invalid JSON: {error.msg}",
                    "regenerate it with `playcall synth`",
                    "bad-controller",
                )
            ]
        ) from None
    return controller_from_json(data, str(file))
