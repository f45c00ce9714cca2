"""The design view's data: a playbook as the paper's tables, its GR(1) specification with
provenance, its realizability and, when unrealizable, why (:func:`~playcall.verify.
explain.explain`: a minimal core, a counter-play and suggestions).

The plays table has the columns of the paper's Tables 5-7 (Command, Behavior 1,
Region 1, Mission Sensor, Behavior 2, Region 2, Health Sensors), the contingency table
those of Table 4 (Health False, Health True, Contingency Behavior, Region).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from playcall.errors import Diagnostic, SourceLocation
from playcall.limits import LIMITS_DOC, MAX_YAML_BYTES, size_text
from playcall.playbook.model import Playbook

MAX_DRAFT_BYTES = MAX_YAML_BYTES
"""The largest draft (UTF-8 bytes): the limit of a playbook file, 256 KiB. The draft's
regions, polygons, formulas and integers have the limits of a playbook file too
(docs/playbook.md, Limits)."""

DRAFT_CPU_SECONDS = 20.0
"""The CPU time a draft check may use (starting the worker, parsing, compiling,
realizability, the explanation or the controller). The check runs in a worker process
that the operating system stops when it has used this much (RLIMIT_CPU)."""

DRAFT_WALL_SECONDS = 60.0
"""The wall-clock time the console waits for a draft check (on a busy machine the CPU
budget lasts longer than its seconds); then the worker is killed."""

PLAY_COLUMNS = (
    "Command",
    "Behavior 1",
    "Region 1",
    "Mission Sensor",
    "Behavior 2",
    "Region 2",
    "Health Sensors",
)
CONTINGENCY_COLUMNS = ("Name", "Health False", "Health True", "Contingency Behavior", "Region")


def _location(location: SourceLocation | None) -> dict[str, Any] | None:
    return None if location is None else location.to_json()


def diagnostic_json(diagnostic: Diagnostic) -> dict[str, Any]:
    return {
        "code": diagnostic.code,
        "message": diagnostic.message,
        "fix": diagnostic.fix,
        "severity": diagnostic.severity,
        "location": _location(diagnostic.location),
        "text": diagnostic.render(),
    }


def playbook_tables(playbook: Playbook) -> dict[str, Any]:
    """The playbook as tables (lists of rows; ``None`` cells print as "-")."""
    plays = [
        {
            "Command": p.command,
            "Behavior 1": p.behavior_1,
            "Region 1": p.region_1,
            "Mission Sensor": str(p.mission_sensor) if p.mission_sensor else None,
            "Behavior 2": p.behavior_2,
            "Region 2": p.region_2,
            "Health Sensors": ", ".join(p.health) or None,
            "description": p.description,
            "line": p.where().line,
        }
        for p in playbook.plays
    ]
    contingencies = [
        {
            "Name": c.label,
            "Health False": ", ".join(c.health_false) or None,
            "Health True": ", ".join(c.health_true) or None,
            "Contingency Behavior": c.behavior,
            "Region": c.region,
            "line": c.where().line,
        }
        for c in playbook.contingencies
    ]
    return {
        "play_columns": list(PLAY_COLUMNS),
        "plays": plays,
        "contingency_columns": list(CONTINGENCY_COLUMNS),
        "contingencies": contingencies,
        "behaviors": [
            {"name": b.name, "task": b.task, "description": b.description}
            for b in playbook.behaviors
        ],
        "sensors": [
            {"name": s.name, "kind": s.kind, "description": s.description} for s in playbook.sensors
        ],
        "regions": [
            {
                "name": r.name,
                "description": r.description,
                "neighbours": list(playbook.neighbours(r.name)),
                "hub": r.name == playbook.hub,
                "polygon": [list(p) for p in r.polygon] if r.polygon else None,
            }
            for r in playbook.regions
        ],
        "hub": playbook.hub,
        "start": playbook.start,
        "adjacency": playbook.adjacency_mode,
        "assumptions": [f.text for f in playbook.assumptions],
        "guarantees": [f.text for f in playbook.guarantees],
    }


def _controller_summary(spec: Any, playbook: Playbook) -> dict[str, Any]:
    """The symbolic controller (from the controller cache, else synthesized and verified)
    in a few numbers."""
    from playcall.pipeline import synthesized_controller

    controller = synthesized_controller(spec, vehicles=playbook.vehicles)
    return {
        "kind": "symbolic",
        "bdd_nodes": controller.node_count,
        "move_nodes": controller.move_nodes,
        "goals": controller.goal_count,
        "verified": True,
    }


def analyse(playbook: Playbook) -> dict[str, Any]:
    """Tables, specification, realizability and (unrealizable) explanation."""
    from playcall.spec.compiler import compile_playbook
    from playcall.spec.render import spec_to_json
    from playcall.synthesis import SolverOptions, solve
    from playcall.verify.explain import explain

    t0 = time.perf_counter()
    spec = compile_playbook(playbook)
    realizable = solve(spec, options=SolverOptions(realizability_only=True)).realizable
    t1 = time.perf_counter()
    explanation = None if realizable else explain(spec, playbook).to_json()
    controller = _controller_summary(spec, playbook) if realizable else None
    t2 = time.perf_counter()
    return {
        "name": playbook.name,
        "source": playbook.source,
        "description": playbook.description,
        "vehicles": list(playbook.vehicles),
        "tables": playbook_tables(playbook),
        "spec": spec_to_json(spec),
        "realizable": realizable,
        "explanation": explanation,
        "controller": controller,
        "warnings": [diagnostic_json(d) for d in playbook.warnings],
        "timings": {"realizability_s": round(t1 - t0, 4), "explain_s": round(t2 - t1, 4)},
    }


class DraftError(Exception):
    """A draft playbook that cannot be analysed (too big, or invalid)."""

    def __init__(self, message: str, diagnostics: tuple[Diagnostic, ...] = ()) -> None:
        super().__init__(message)
        self.message = message
        self.diagnostics = diagnostics


def analyse_text(text: str, source: str = "<draft>") -> dict[str, Any]:
    """:func:`analyse` a playbook given as YAML text (a draft pasted in the browser).

    Anyone who can reach the console may send a draft, so the check is bounded: a draft
    over MAX_DRAFT_BYTES is refused at once, and the check runs in a worker process with
    a budget of DRAFT_CPU_SECONDS of CPU time (DRAFT_WALL_SECONDS on the clock); a check
    over budget is stopped and answered with a :class:`DraftError` that says the draft is
    too large to check here. An invalid draft is a :class:`DraftError` with its
    diagnostics."""
    size = len(text.encode("utf-8"))
    if size > MAX_DRAFT_BYTES:
        raise DraftError(
            f"the draft is {size_text(size)}, larger than {size_text(MAX_DRAFT_BYTES)}, the "
            f"limit for a playbook ({LIMITS_DOC})"
        )
    outcome = _in_worker(text, source, DRAFT_CPU_SECONDS, DRAFT_WALL_SECONDS)
    if outcome[0] == "ok":
        result: dict[str, Any] = outcome[1]
        return result
    if outcome[0] == "invalid":
        diagnostics: tuple[Diagnostic, ...] = outcome[1]
        count = len(diagnostics)
        raise DraftError(f"the playbook has {count} error{'s' if count != 1 else ''}", diagnostics)
    if outcome[0] == "budget":
        raise DraftError(
            f"the draft is too large to check here: its check {outcome[1]}, the console's "
            "budget for a draft; check it on your machine with `playcall check FILE` (and "
            "`playcall explain FILE`)"
        )
    raise RuntimeError(f"the draft check failed: {outcome[1]}")


def _in_worker(text: str, source: str, cpu_seconds: float, wall_seconds: float) -> tuple[Any, ...]:
    """Check the draft in a fresh worker process (``python -m
    playcall.console.draftworker``; a fork of the console, with its threads, would be
    unsafe): ``("ok", analysis)``, ``("invalid", diagnostics)``, ``("budget", why)`` when
    the worker was stopped (its CPU limit, the deadline, memory) or ``("error", text)``
    for a bug. The worker never outlives the call."""
    package_root = str(Path(__file__).resolve().parents[2])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
    request = json.dumps({"text": text, "source": source, "cpu_seconds": cpu_seconds})
    worker = subprocess.Popen(
        [sys.executable, "-m", "playcall.console.draftworker"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
    )
    try:
        out, err = worker.communicate(request.encode("utf-8"), timeout=wall_seconds)
    except subprocess.TimeoutExpired:
        return ("budget", f"took more than {wall_seconds:g} s")
    finally:
        if worker.poll() is None:
            worker.kill()
            worker.communicate()
    if worker.returncode == -signal.SIGXCPU:
        return ("budget", f"used more than {cpu_seconds:g} s of CPU time")
    if worker.returncode == -signal.SIGKILL:  # the kernel's out-of-memory killer
        return ("budget", "ran out of memory")
    try:
        answer = json.loads(out.decode("utf-8"))
    except ValueError:
        tail = err.decode("utf-8", "replace").strip().splitlines()[-1:] or [""]
        return ("error", f"the worker exited with code {worker.returncode}: {tail[0]}")
    if answer["outcome"] == "invalid":
        return ("invalid", tuple(_diagnostic(d) for d in answer["diagnostics"]))
    if answer["outcome"] == "ok":
        return ("ok", answer["analysis"])
    return ("error", str(answer.get("error", "")))


def _diagnostic(data: dict[str, Any]) -> Diagnostic:
    """A diagnostic back from :func:`diagnostic_json`."""
    where = data["location"] or {}
    location = SourceLocation(
        str(where.get("file", "")),
        int(where.get("line", 0)),
        int(where.get("column", 0)),
        str(where.get("field", "")),
    )
    diagnostic = Diagnostic(location, str(data["message"]), str(data["fix"]), str(data["code"]))
    return diagnostic.as_warning() if data.get("severity") == "warning" else diagnostic


@dataclass(frozen=True, slots=True)
class DesignEntry:
    ident: str
    playbook: Playbook
    vehicles: tuple[str, ...]  # the fleet's vehicles that fly it (none: a design file)


class DesignLibrary:
    """The playbooks the design view shows: the fleet's, and extra design files.
    Analyses are computed once, on first request, one at a time."""

    def __init__(self) -> None:
        self.entries: dict[str, DesignEntry] = {}
        self._cache: dict[str, dict[str, Any]] = {}
        self._lock = threading.Lock()
        self.busy = threading.Lock()  # drafts: one analysis at a time

    def add(self, playbook: Playbook, vehicles: tuple[str, ...] = ()) -> str:
        for entry in self.entries.values():
            if entry.playbook.source == playbook.source and entry.playbook.name == playbook.name:
                merged = tuple(dict.fromkeys(entry.vehicles + vehicles))
                self.entries[entry.ident] = DesignEntry(entry.ident, entry.playbook, merged)
                return entry.ident
        base = "".join(ch if ch.isalnum() or ch in "-_." else "-" for ch in playbook.name)
        ident, n = base or "playbook", 2
        while ident in self.entries:
            ident, n = f"{base}-{n}", n + 1
        self.entries[ident] = DesignEntry(ident, playbook, vehicles)
        return ident

    def listing(self) -> list[dict[str, Any]]:
        return [
            {
                "id": e.ident,
                "name": e.playbook.name,
                "source": e.playbook.source,
                "vehicles": list(e.vehicles),
                "plays": list(e.playbook.commands),
                "in_fleet": bool(e.vehicles),
            }
            for e in self.entries.values()
        ]

    def analysis(self, ident: str) -> dict[str, Any]:
        entry = self.entries[ident]
        with self._lock:
            if ident not in self._cache:
                result = analyse(entry.playbook)
                result["id"] = ident
                result["fleet_vehicles"] = list(entry.vehicles)
                self._cache[ident] = result
            return self._cache[ident]


__all__ = [
    "CONTINGENCY_COLUMNS",
    "PLAY_COLUMNS",
    "DesignLibrary",
    "DraftError",
    "analyse",
    "analyse_text",
    "diagnostic_json",
    "playbook_tables",
]
