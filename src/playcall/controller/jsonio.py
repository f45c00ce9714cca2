"""The controller file: a documented, versioned JSON format (docs/controller-format.md).

Version 2 (written by playcall now) holds the symbolic controller
(:class:`~playcall.controller.symbolic.SymbolicController`) as a node table
(:mod:`playcall.symbolic.nodetable`), and the explicit machine only when it was asked
for::

    {
      "format": "playcall-controller",
      "version": 2,
      "playcall": "0.1.0",                  # the version that wrote it
      "name": "isr-demo",
      "vehicles": ["uav-1", ...],           # vehicle IDs allowed to load it
      "goals": ["play:TrackTargetBC:liveness", ...],   # system liveness, counter order
      "metadata": {"semantics": "slugs", ...},
      "spec": { ... playcall-spec version 1, see docs/spec-json.md ... },
      "variables": ["TrackTargetBC", ..., "region", "SearchArea", ...],
      "symbolic": {
        "semantics": "slugs",
        "bits": ["region@1", "region@1'", ...],   # BDD variables, top level first
        "nodes": [level, low, high, ...],         # the node table
        "winning": 5, "initial": 9, "env_safety": 0,   # references into the table
        "moves": [...], "goals": [...], "goal_has_next": [...], "rings": [[...], ...]
      },
      "explicit": null                      # or {"initial": [...], "states": [...]}
    }

Version 1 files (the explicit machine only: ``initial`` and ``states`` at the top level,
the ``explicit`` part's format) still load, as :class:`~playcall.controller.model.Controller`.
A state's ``values`` are in ``variables`` order (booleans 0/1, enumerations the value's
index); ``view`` repeats the state in playbook terms for people and other tools (it is
ignored on load). A file is self-contained: running it needs no solver.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import orjson

from playcall import __version__
from playcall.controller.model import Controller, ControllerState
from playcall.controller.symbolic import AnyController, SymbolicController
from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.limits import (
    LIMITS_DOC,
    MAX_CONTROLLER_BYTES,
    MAX_INT_DIGITS,
    limit_error,
    long_digits,
    read_text,
)
from playcall.spec.jsonio import spec_from_json
from playcall.spec.model import GR1Spec
from playcall.spec.render import spec_to_json

CONTROLLER_FORMAT = "playcall-controller"
CONTROLLER_VERSION = 2
READABLE_VERSIONS = (1, 2)


def _explicit_json(controller: Controller) -> dict[str, Any]:
    views: dict[tuple[int, ...], dict[str, Any]] = {}  # a view depends on the values only
    states = []
    for state in controller.states:
        shown = views.get(state.values)
        if shown is None:
            view = controller.view(state.id)
            shown = views[state.values] = {
                "play": view.play,
                "region": view.region,
                "behaviors": list(view.behaviors),
                "sensors": dict(view.sensors),
                **({"other": dict(view.other)} if view.other else {}),
            }
        states.append(
            {
                "id": state.id,
                "goal": state.goal,
                "values": list(state.values),
                "view": shown,
                "successors": list(controller.successors[state.id]),
            }
        )
    return {"initial": list(controller.initial), "states": states}


def _symbolic_json(controller: SymbolicController) -> dict[str, Any]:
    from playcall.symbolic.nodetable import dump_nodes

    roots = controller.roots()
    table = dump_nodes(controller.context.bdd, roots)
    refs = list(table.roots)
    n = len(controller.goals)
    winning, initial, env_safety = refs[0], refs[1], refs[2]
    moves = refs[3 : 3 + n]
    goals = refs[3 + n : 3 + 2 * n]
    rest = refs[3 + 2 * n :]
    rings: list[list[int]] = []
    for goal_rings in controller.rings:
        rings.append(rest[: len(goal_rings)])
        rest = rest[len(goal_rings) :]
    return {
        "semantics": controller.semantics,
        "bits": list(table.bits),
        "nodes": list(table.nodes),
        "winning": winning,
        "initial": initial,
        "env_safety": env_safety,
        "moves": moves,
        "goals": goals,
        "goal_has_next": list(controller.goal_has_next),
        "rings": rings,
    }


def controller_to_json(controller: AnyController) -> dict[str, Any]:
    """The file's JSON value: version 2 for a symbolic controller (with its explicit
    machine when it has one), version 1 for an explicit controller alone."""
    head: dict[str, Any] = {
        "format": CONTROLLER_FORMAT,
        "version": 1,
        "playcall": __version__,
        "name": controller.name,
        "vehicles": list(controller.vehicles),
    }
    if isinstance(controller, SymbolicController):
        head["version"] = 2
        head["goals"] = list(controller.goal_labels)
        head["metadata"] = dict(controller.metadata)
        head["spec"] = spec_to_json(controller.spec)
        head["variables"] = [v.name for v in controller.spec.variables]
        head["symbolic"] = _symbolic_json(controller)
        head["explicit"] = (
            _explicit_json(controller.explicit) if controller.explicit is not None else None
        )
        return head
    head["goals"] = list(controller.goals)
    head["metadata"] = dict(controller.metadata)
    head["spec"] = spec_to_json(controller.spec)
    head["variables"] = [v.name for v in controller.spec.variables]
    head.update(_explicit_json(controller))
    return head


def dump_bytes(controller: AnyController) -> bytes:
    """The file's bytes (UTF-8): version 2 compact, written by orjson (ten times faster
    than the standard library on large explicit machines); version 1 indented."""
    data = controller_to_json(controller)
    if data["version"] == 2:
        try:
            return orjson.dumps(data, option=orjson.OPT_APPEND_NEWLINE)
        except orjson.JSONEncodeError:  # an integer beyond 64 bits
            return (json.dumps(data, separators=(",", ":"), ensure_ascii=False) + "\n").encode()
    return (json.dumps(data, indent=1, ensure_ascii=False) + "\n").encode()


def dumps(controller: AnyController) -> str:
    """The file's text (see :func:`dump_bytes`)."""
    return dump_bytes(controller).decode("utf-8")


def save_controller(controller: AnyController, path: str | Path) -> Path:
    """Write atomically (never a half-written file, see :mod:`playcall.files`)."""
    from playcall.files import write_atomic

    return write_atomic(path, dump_bytes(controller))


def _bad(source: str, message: str, fix: str = "regenerate it with `playcall synth`") -> InputError:
    return InputError([Diagnostic(SourceLocation(source), message, fix, "bad-controller")])


def _explicit_from_json(data: Any, spec: GR1Spec, source: str, head: dict[str, Any]) -> Controller:
    names = [v.name for v in spec.variables]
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
    return Controller(
        name=str(head.get("name", "")),
        spec=spec,
        states=tuple(states),
        initial=initial,
        successors=tuple(successors),
        vehicles=tuple(str(v) for v in head.get("vehicles", ())),
        goals=tuple(str(g) for g in head.get("goals", ())),
        metadata=tuple((str(k), str(v)) for k, v in dict(head.get("metadata", {})).items()),
    )


def _symbolic_from_json(
    data: Any, spec: GR1Spec, source: str, head: dict[str, Any]
) -> SymbolicController:
    from playcall.symbolic.context import ContextOptions, SymbolicContext
    from playcall.symbolic.nodetable import NodeTable, NodeTableError, load_nodes

    semantics = str(data["semantics"])
    if semantics not in ("slugs", "robotics"):
        raise _bad(source, f"unknown semantics {semantics!r}")
    moves = [int(r) for r in data["moves"]]
    goals = [int(r) for r in data["goals"]]
    has_next = tuple(bool(x) for x in data["goal_has_next"])
    rings = [[int(r) for r in ring] for ring in data["rings"]]
    n = len(moves)
    if n == 0 or len(goals) != n or len(has_next) != n or len(rings) != n:
        raise _bad(source, "the symbolic controller needs moves, goals and rings per goal")
    refs = [int(data["winning"]), int(data["initial"]), int(data["env_safety"])]
    refs += moves + goals + [r for ring in rings for r in ring]
    table = NodeTable(
        tuple(str(b) for b in data["bits"]), tuple(int(x) for x in data["nodes"]), tuple(refs)
    )
    try:
        context = SymbolicContext(
            spec.variables, ContextOptions(reordering="off"), levels=table.bits
        )
        nodes = load_nodes(context.bdd, table)
    except (NodeTableError, ValueError) as error:
        raise _bad(source, f"malformed symbolic controller: {error}") from None
    winning, initial, env_safety = nodes[0], nodes[1], nodes[2]
    move_nodes = tuple(nodes[3 : 3 + n])
    goal_nodes = tuple(nodes[3 + n : 3 + 2 * n])
    rest = nodes[3 + 2 * n :]
    ring_nodes: list[tuple[Any, ...]] = []
    for ring in rings:
        ring_nodes.append(tuple(rest[: len(ring)]))
        rest = rest[len(ring) :]
    explicit = None
    if head.get("explicit") is not None:
        explicit = _explicit_from_json(head["explicit"], spec, source, head)
    return SymbolicController(
        name=str(head.get("name", "")),
        spec=spec,
        context=context,
        semantics=semantics,
        moves=move_nodes,
        goals=goal_nodes,
        goal_has_next=has_next,
        rings=tuple(ring_nodes),
        winning=winning,
        initial=initial,
        env_safety=env_safety,
        vehicles=tuple(str(v) for v in head.get("vehicles", ())),
        goal_labels=tuple(str(g) for g in head.get("goals", ())),
        metadata=tuple((str(k), str(v)) for k, v in dict(head.get("metadata", {})).items()),
        explicit=explicit,
    )


def controller_from_json(data: Any, source: str = "<controller>") -> AnyController:
    """A controller from its JSON value: version 1 gives the explicit
    :class:`Controller`, version 2 the :class:`SymbolicController`."""
    if not isinstance(data, dict) or data.get("format") != CONTROLLER_FORMAT:
        raise _bad(source, f"not a playcall controller file (format {CONTROLLER_FORMAT!r})")
    version = data.get("version")
    if version not in READABLE_VERSIONS:
        raise _bad(
            source,
            f"controller format version {version!r} is not supported "
            f"(this playcall reads versions {', '.join(map(str, READABLE_VERSIONS))})",
        )
    spec = spec_from_json(data["spec"], source)
    try:
        names = [v.name for v in spec.variables]
        if list(data["variables"]) != names:
            raise _bad(source, "the variable list does not match the embedded specification")
        if version == 1:
            return _explicit_from_json(data, spec, source, data)
        return _symbolic_from_json(data["symbolic"], spec, source, data)
    except (KeyError, TypeError, ValueError, AttributeError) as error:
        if isinstance(error, InputError):
            raise
        raise _bad(source, f"malformed controller file: {error}") from None


def explicit_of(controller: AnyController) -> Controller | None:
    """The explicit machine of a controller, if it has one."""
    if isinstance(controller, SymbolicController):
        return controller.explicit
    return controller


def load_controller(path: str | Path) -> AnyController:
    """Read the controller file at ``path`` (either format version). A file that is not
    a regular file, larger than MAX_CONTROLLER_BYTES, not UTF-8, not JSON, nested too
    deeply, with an integer of more than MAX_INT_DIGITS digits or not a controller is an
    :class:`InputError` (exit code 2) naming the file."""
    file = Path(path)
    text = read_text(
        file, "controller", MAX_CONTROLLER_BYTES, fix="regenerate it with `playcall synth`"
    )
    return controller_from_json(_parse_json(text, str(file)), str(file))


_LONG_DIGITS = re.compile(rf"\d{{{MAX_INT_DIGITS + 1},}}")


def _parse_json(text: str, source: str) -> Any:
    """``json.loads`` with InputErrors for what the decoder refuses, nesting deeper than
    its recursion allows, and integers longer than MAX_INT_DIGITS digits (checked by a
    slower second parse only when the text has such a run of digits somewhere)."""

    def bounded_int(digits: str) -> int:
        if long_digits(digits):
            raise _LongInteger(digits)
        return int(digits)

    try:
        if _LONG_DIGITS.search(text) is None:
            return json.loads(text)
        return json.loads(text, parse_int=bounded_int)
    except json.JSONDecodeError as error:
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(source, error.lineno, error.colno),
                    f"invalid JSON: {error.msg}",
                    "regenerate it with `playcall synth`",
                    "bad-controller",
                )
            ]
        ) from None
    except RecursionError:
        raise _bad(source, "the JSON is nested too deeply to be a controller file") from None
    except _LongInteger as error:
        index = text.find(error.digits)
        line = text.count("\n", 0, index) + 1
        column = index - text.rfind("\n", 0, index)
        raise limit_error(
            SourceLocation(source, line, column),
            f"an integer with {len(error.digits.lstrip('-'))} digits; playcall reads "
            f"integers of at most {MAX_INT_DIGITS} digits ({LIMITS_DOC})",
            "regenerate it with `playcall synth`",
        ) from None
    except ValueError as error:  # e.g. Python's own limit on integer digits
        raise _bad(source, f"invalid JSON: {error}") from None


class _LongInteger(ValueError):
    def __init__(self, digits: str) -> None:
        super().__init__(digits)
        self.digits = digits
