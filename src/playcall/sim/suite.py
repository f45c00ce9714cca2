"""``playcall test``: find the scenario files beside the playbooks, run each, report.

Discovery (docs/testing.md): under a folder, every ``*.yaml`` / ``*.yml`` file in a
folder named ``scenarios`` (at any depth; hidden folders, ``node_modules`` and virtual
environments are skipped), in path order; a scenario file may also be given directly.
Each runs against the playbook of :func:`playcall.sim.scenario.scenario_playbook`: its
``playbook:`` key, else the ``playbook.yaml`` of the folder that holds ``scenarios/``.

A scenario **passes** when it runs and every expectation holds (one without ``expect:``
passes when it runs: a smoke test), **fails** when an expectation fails or its playbook
is unrealizable or vacuous (no controller to run), and is an **error** when a file is
invalid (the diagnostics, exit code 2). Each playbook is synthesized (or read from the
controller cache) once per run. Everything here returns values; the CLI prints.
"""

from __future__ import annotations

import time
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from playcall.controller.symbolic import AnyController
from playcall.errors import Diagnostic, InputError, UnrealizableError, VacuousSpecification
from playcall.sim.discrete import simulate
from playcall.sim.expect import Outcome, Vocabulary, check_expectations
from playcall.sim.scenario import load_scenario, scenario_playbook
from playcall.sim.trace import Trace, TraceStep

Status = Literal["pass", "fail", "error"]
SKIPPED = {"node_modules", "__pycache__", "venv", "site-packages"}


def discover(root: str | Path) -> tuple[Path, ...]:
    """The scenario files under ``root`` (see the module docstring); ``root`` itself when
    it is a file. A missing ``root`` is an InputError."""
    top = Path(root)
    if top.is_file():
        return (top,)
    if not top.is_dir():
        from playcall.errors import SourceLocation

        raise InputError(
            [
                Diagnostic(
                    SourceLocation(str(top)),
                    f"no such folder or file: {top}",
                    "pass a folder that holds playbooks with scenarios/ beside them, or a "
                    "scenario file",
                    "file-not-found",
                )
            ]
        )
    found: list[Path] = []
    for path in sorted(top.rglob("*")):
        if path.suffix not in (".yaml", ".yml") or not path.is_file():
            continue
        parts = path.relative_to(top).parts
        if any(p.startswith(".") or p in SKIPPED for p in parts[:-1]):
            continue
        if path.parent.name == "scenarios":
            found.append(path)
    return tuple(found)


@dataclass(frozen=True)
class ScenarioRun:
    """One scenario's result. ``message`` says why it failed without an expectation
    (an unrealizable playbook) or why it could not run (``diagnostics``, for an error);
    ``trace`` is the run (None when it did not run)."""

    path: Path
    status: Status
    playbook: Path | None = None
    title: str = ""
    outcomes: tuple[Outcome, ...] = ()
    message: str = ""
    diagnostics: tuple[Diagnostic, ...] = ()
    warnings: tuple[Diagnostic, ...] = ()
    seconds: float = 0.0
    trace: Trace | None = None
    initial: TraceStep | None = None

    @property
    def failed(self) -> Outcome | None:
        """The first failed expectation, if any."""
        return next((o for o in self.outcomes if not o.passed), None)


@dataclass(frozen=True)
class Suite:
    """Every scenario's run, in discovery order, and the time they took."""

    runs: tuple[ScenarioRun, ...]
    seconds: float

    def count(self, status: Status) -> int:
        return sum(1 for r in self.runs if r.status == status)

    @property
    def exit_code(self) -> int:
        """2 when any file is invalid, else 1 when any scenario fails, else 0."""
        if self.count("error"):
            return 2
        return 1 if self.count("fail") else 0


@dataclass
class Controllers:
    """The controller of each playbook, loaded or synthesized once (the controller cache
    makes a second run cheap too); a failure is remembered and raised again."""

    found: dict[Path, AnyController | Exception] = field(default_factory=dict)

    def get(self, playbook: Path) -> AnyController:
        key = playbook.resolve()
        if key not in self.found:
            try:
                self.found[key] = _controller(playbook)
            except (InputError, UnrealizableError, VacuousSpecification) as error:
                self.found[key] = error
        value = self.found[key]
        if isinstance(value, Exception):
            raise value
        return value


def _controller(playbook: Path) -> AnyController:
    if playbook.suffix == ".json":
        from playcall.controller.jsonio import load_controller

        return load_controller(playbook)
    from playcall.pipeline import load_spec, synthesized_controller

    loaded = load_spec(playbook)
    vehicles = loaded.playbook.vehicles if loaded.playbook is not None else ()
    return synthesized_controller(loaded.spec, vehicles=vehicles)


def run_scenario(
    path: str | Path,
    playbook: str | Path | None = None,
    *,
    controllers: Controllers | None = None,
) -> ScenarioRun:
    """Run the scenario file at ``path`` against ``playbook`` (default: the scenario's own,
    :func:`scenario_playbook`) and check its expectations. Never raises for bad input:
    invalid files give an ``error`` run with the diagnostics."""
    file = Path(path)
    started = time.perf_counter()
    controllers = controllers or Controllers()
    book: Path | None = Path(playbook) if playbook is not None else None
    try:
        first = load_scenario(file)
        if book is None:
            book = scenario_playbook(first)
        controller = controllers.get(book)
        scenario = load_scenario(file, vocabulary=Vocabulary.of(controller.spec))
    except InputError as error:
        return ScenarioRun(
            file,
            "error",
            book,
            diagnostics=error.diagnostics,
            seconds=time.perf_counter() - started,
        )
    except VacuousSpecification as error:
        return ScenarioRun(
            file,
            "fail",
            book,
            first.title,
            message=f"the playbook {book} is vacuous (no controller to run): {error}",
            warnings=first.warnings,
            seconds=time.perf_counter() - started,
        )
    except UnrealizableError:
        return ScenarioRun(
            file,
            "fail",
            book,
            first.title,
            message=f"the playbook {book} is unrealizable: no controller to run (run "
            f"`playcall explain {book}` to see why)",
            warnings=first.warnings,
            seconds=time.perf_counter() - started,
        )
    trace, initial = simulate(controller, scenario)
    outcomes = check_expectations(trace, scenario.expect, controller.spec)
    status: Status = "pass" if all(o.passed for o in outcomes) else "fail"
    return ScenarioRun(
        file,
        status,
        book,
        trace.title,
        outcomes,
        warnings=scenario.warnings,
        seconds=time.perf_counter() - started,
        trace=trace,
        initial=initial,
    )


def run_suite(paths: Iterable[str | Path]) -> Suite:
    """Run every scenario file of ``paths`` (one :class:`Controllers` for all)."""
    started = time.perf_counter()
    controllers = Controllers()
    runs = tuple(run_scenario(p, controllers=controllers) for p in paths)
    return Suite(runs, time.perf_counter() - started)


# --- reports ------------------------------------------------------------------------------


def describe_outcomes(outcomes: Iterable[Outcome]) -> list[str]:
    """One line per expectation of one scenario: ``PASS line 9  {by: 3, region: R_BC}  met
    at step 0``, or ``FAIL line 9  {…}  failed at step 3: …`` (what was observed)."""
    out: list[str] = []
    for o in outcomes:
        line = o.expectation.location.line if o.expectation.location is not None else 0
        text = f"{'PASS' if o.passed else 'FAIL'} line {line:<3} {o.expectation.flow()}"
        if not o.passed:
            text += f"  failed at step {o.step}: {o.observed}"
        elif o.step is not None:
            text += f"  met at step {o.step}"
        out.append(text)
    return out


def failure_lines(run: ScenarioRun) -> list[str]:
    """What went wrong in a failed or erroneous run, for the failures section."""
    if run.status == "error":
        return [d.render() for d in run.diagnostics]
    if run.message:
        return [run.message]
    lines: list[str] = []
    for outcome in run.outcomes:
        if outcome.passed:
            continue
        lines.append(outcome.headline())
        steps = run.trace.steps if run.trace is not None else ()
        if outcome.step is not None and outcome.step < len(steps):
            step = steps[outcome.step]
            behaviors = ", ".join(step.behaviors) or "none"
            events = f", events {', '.join(step.events)}" if step.events else ""
            lines.append(
                f"    step {step.step}: play {step.play or 'none'}, region {step.region}, "
                f"behaviors {behaviors}{events}"
            )
    return lines


def summary_line(suite: Suite) -> str:
    """``3 passed, 1 failed in 0.42 s`` (errors counted when there are any)."""
    parts = [f"{suite.count('pass')} passed"]
    if suite.count("fail"):
        parts.append(f"{suite.count('fail')} failed")
    if suite.count("error"):
        parts.append(f"{suite.count('error')} error{'s' if suite.count('error') != 1 else ''}")
    return f"{', '.join(parts)} in {suite.seconds:.2f} s"


def junit_xml(suite: Suite, name: str = "playcall") -> str:
    """The suite as JUnit XML (one ``testcase`` per scenario; ``failure`` for a failed
    expectation or an unrealizable playbook, ``error`` for an invalid file), as CI systems
    read it."""
    root = ET.Element(
        "testsuites",
        name=name,
        tests=str(len(suite.runs)),
        failures=str(suite.count("fail")),
        errors=str(suite.count("error")),
        time=f"{suite.seconds:.3f}",
    )
    cases = ET.SubElement(
        root,
        "testsuite",
        name=name,
        tests=str(len(suite.runs)),
        failures=str(suite.count("fail")),
        errors=str(suite.count("error")),
        skipped="0",
        time=f"{suite.seconds:.3f}",
    )
    for run in suite.runs:
        case = ET.SubElement(
            cases,
            "testcase",
            name=run.path.stem,
            classname=".".join(run.path.parent.parts) or ".",
            file=str(run.path),
            time=f"{run.seconds:.3f}",
        )
        if run.status == "fail":
            failed = run.failed
            message = failed.headline() if failed is not None else run.message
            failure = ET.SubElement(
                case,
                "failure",
                message=message,
                type="expectation" if failed is not None else "unrealizable",
            )
            failure.text = "\n".join(failure_lines(run))
        elif run.status == "error":
            first = run.diagnostics[0].render().splitlines()[0] if run.diagnostics else "error"
            error = ET.SubElement(case, "error", message=first, type="invalid-input")
            error.text = "\n".join(failure_lines(run))
        if run.outcomes:
            passed = sum(1 for o in run.outcomes if o.passed)
            out = ET.SubElement(case, "system-out")
            out.text = f"{passed} of {len(run.outcomes)} expectations passed"
    ET.indent(root)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"
