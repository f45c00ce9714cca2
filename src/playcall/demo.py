"""The paper's demonstration (section V), end to end, as a library function.

Playbook → spec → controller (synthesized and independently verified) → the four
scenarios of Figures 2–5 → pictures, files and a report. :func:`run_demo` returns what it
did; the CLI prints the summary.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

from playcall.controller.dot import render_dot, to_dot
from playcall.controller.jsonio import save_controller
from playcall.files import write_atomic
from playcall.pipeline import Synthesis, load_spec, synthesize
from playcall.sim.discrete import simulate
from playcall.sim.scenario import load_scenario
from playcall.sim.trace import Trace, TraceStep
from playcall.spec.render import render_json, render_latex, render_text
from playcall.verify.checker import VerificationResult

EXAMPLE = Path("examples") / "isr" / "playbook.yaml"


def find_example() -> Path:
    """The shipped ISR playbook: in the working directory's checkout, else beside the
    installed package's source tree."""
    if (Path.cwd() / EXAMPLE).exists():
        return EXAMPLE
    return Path(__file__).resolve().parents[2] / EXAMPLE


@dataclass(frozen=True)
class ScenarioRun:
    name: str
    title: str
    trace: Trace
    initial: TraceStep
    files: tuple[Path, ...]


@dataclass(frozen=True)
class DemoResult:
    output: Path
    playbook: Path
    synthesis: Synthesis
    verification: VerificationResult | None
    scenarios: tuple[ScenarioRun, ...]
    files: tuple[Path, ...]
    seconds: float
    timings: tuple[tuple[str, float], ...] = field(default=())


def _write(path: Path, text: str) -> Path:
    return write_atomic(path, text)


def run_demo(output: Path, playbook: Path | None = None, *, pictures: bool = True) -> DemoResult:
    from playcall.errors import UnrealizableError

    start = time.perf_counter()
    timings: list[tuple[str, float]] = []
    source = playbook or find_example()
    loaded = load_spec(source)
    assert loaded.playbook is not None
    spec = loaded.spec
    files: list[Path] = []
    files.append(_write(output / "spec.txt", render_text(spec)))
    files.append(_write(output / "spec.tex", render_latex(spec)))
    files.append(_write(output / "spec.json", render_json(spec)))

    synthesis = synthesize(
        spec, vehicles=loaded.playbook.vehicles, explicit=True, verify_explicit=True
    )
    timings.extend(synthesis.timings)
    if synthesis.controller is None or synthesis.explicit is None:
        raise UnrealizableError(f"the playbook {source} is unrealizable")
    controller = synthesis.controller
    verification: VerificationResult | None = synthesis.explicit_verification
    files.append(save_controller(controller, output / "controller.json"))
    dot = to_dot(synthesis.explicit)
    files.append(_write(output / "controller.dot", dot))
    rendered = render_dot(dot, output / "controller.dot", "svg")
    if rendered is not None:
        files.append(rendered)

    commands = tuple(p.command for p in loaded.playbook.plays)
    sensors = tuple(s.name for s in loaded.playbook.sensors)
    runs: list[ScenarioRun] = []
    t0 = time.perf_counter()
    scenario_dir = source.parent / "scenarios"
    for path in sorted(scenario_dir.glob("*.yaml")):
        scenario = load_scenario(path, commands=commands, sensors=sensors)
        trace, initial = simulate(controller, scenario)
        name = path.stem
        written: list[Path] = [
            _write(output / "traces" / f"{name}.json", json.dumps(trace.to_json(), indent=1) + "\n")
        ]
        if pictures:
            from playcall.sim.plots import plot_map, plot_timeline

            written.extend(plot_timeline(trace, output / "figures" / f"{name}-timeline"))
            written.extend(plot_map(loaded.playbook, trace, output / "figures" / f"{name}-map"))
        files.extend(written)
        runs.append(ScenarioRun(name, trace.title, trace, initial, tuple(written)))
    timings.append(("scenarios", time.perf_counter() - t0))
    report = _report(source, synthesis, verification, runs, output)
    files.append(_write(output / "report.md", report))
    return DemoResult(
        output,
        source,
        synthesis,
        verification,
        tuple(runs),
        tuple(files),
        time.perf_counter() - start,
        tuple(timings),
    )


def _trace_table(run: ScenarioRun) -> str:
    rows = ["| step | play | sensors on | region | behaviors |", "|---|---|---|---|---|"]
    for step in run.trace.steps:
        on = [n for n, v in step.sensors if v]
        rows.append(
            f"| {step.step} | {step.play or '-'} | {', '.join(on) or '-'} | {step.region} | "
            f"{', '.join(step.behaviors) or '-'}"
            + (f" ({', '.join(step.events)})" if step.events else "")
            + " |"
        )
    return "\n".join(rows)


def _report(
    source: Path,
    synthesis: Synthesis,
    verification: VerificationResult | None,
    runs: list[ScenarioRun],
    output: Path,
) -> str:
    controller = synthesis.explicit
    symbolic = synthesis.controller
    assert controller is not None and symbolic is not None
    lines = [
        "# playcall demonstration: the ISR mission of section V",
        "",
        f"Playbook: `{source}`. Specification: [spec.txt](spec.txt) "
        "([LaTeX](spec.tex), [JSON](spec.json)).",
        "",
        "## Synthesis",
        "",
        f"- realizable: **{'yes' if synthesis.realizable else 'no'}**",
        f"- controller: {len(controller.states)} states, {controller.transition_count} "
        "transitions ([controller.json](controller.json), [DOT](controller.dot)); "
        f"symbolic: {symbolic.node_count} BDD nodes",
    ]
    for name, seconds in synthesis.timings:
        lines.append(f"- {name}: {seconds * 1000:.1f} ms")
    if synthesis.verification is not None:
        lines.append(f"- independent verification: {synthesis.verification.summary()}")
    if verification is not None:
        lines.append(f"- explicit verification: {verification.summary()}")
    lines.append("")
    for run in runs:
        lines.append(f"## {run.title}")
        lines.append("")
        lines.append(
            f"Initial state: {run.initial.region}, no play, behaviors "
            f"{', '.join(run.initial.behaviors) or 'none'}. "
            f"Regions visited: {' → '.join(run.trace.regions_visited)}."
        )
        lines.append("")
        for file in run.files:
            if file.suffix == ".png":
                rel = file.relative_to(output)
                lines.append(f"![{file.stem}]({rel.as_posix()})")
        lines.append("")
        lines.append(_trace_table(run))
        lines.append("")
    return "\n".join(lines)
