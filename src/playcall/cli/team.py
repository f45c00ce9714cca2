"""``playcall team``: team constraints in joint and contracts modes (docs/team.md).

* ``playcall team check FLEET [--team NAME]``: the team's product specification,
  synthesized as one controller and verified; the one-screen summary;
* ``playcall team explain FLEET``: why the team constraints cannot be met: a minimal
  core in team terms, a counter-play per vehicle, suggestions;
* ``playcall team simulate FLEET [--steps N] [--seed S]``: the coordinator runs the
  joint controller against a random environment; every team constraint is checked on
  the run;
* ``playcall team spec FLEET``: the product specification (text or JSON).

``--mode contracts`` (the default above :data:`~playcall.team.contracts.JOINT_MAX_STATE_BITS`
joint state bits) checks, simulates and prints the contracts of
:mod:`playcall.team.contracts` instead: every vehicle synthesized alone and verified, the
contracts discharged.

Exit codes as everywhere: 0 realizable (ok), 1 unrealizable, 2 invalid input or usage,
3 internal error (a synthesized controller that breaks a team constraint is a bug).
Only these commands print.

Why one module of this size: the subcommands of ``playcall team`` share loading the
fleet file and the printers of the team summary; one command group, one module.
"""

from __future__ import annotations

import json
import sys
import time
from typing import Any

import click

from playcall.cli._common import (
    EXIT_INTERNAL,
    EXIT_UNREALIZABLE,
    SEMANTICS_OPTION,
    format_option,
    format_table,
    ms,
    variables_line,
)


def _load(fleet_file: str, team: str | None) -> tuple[Any, Any, float]:
    """The fleet, its team's product and the seconds it took (load, compile, build)."""
    from playcall.fleet.loader import load_fleet
    from playcall.team.product import product_of_fleet

    t0 = time.perf_counter()
    fleet = load_fleet(fleet_file)
    product = product_of_fleet(fleet, team)
    return fleet, product, time.perf_counter() - t0


def _headline(product: Any, fleet_file: str, verdict: str) -> str:
    return (
        f"{product.name} ({fleet_file}): {verdict}, joint controller of "
        f"{', '.join(product.vehicles)}"
    )


def _constraint_lines(product: Any) -> list[str]:
    lines = [f"  team constraints: {len(product.constraints) or 'none'}"]
    for c in product.constraints:
        where = f" (line {c.location.line})" if c.location is not None and c.location.line else ""
        lines.append(f"    - {c.name}: {c.summary()}{where}")
    for c in product.skipped:
        lines.append(f"    - {c.name}: skipped, it concerns none of the team's vehicles")
    return lines


TEAM_OPTION = click.option(
    "--team",
    "team",
    metavar="NAME",
    help="A team of the fleet file (default: every vehicle of the fleet).",
)
MODE_OPTION = click.option(
    "--mode",
    type=click.Choice(["joint", "contracts"]),
    default=None,
    help="joint: one controller for the whole team, from the product of its playbooks "
    "and the team constraints; contracts: one controller per vehicle, with token "
    "contracts for shared regions, discharged soundly (docs/team.md). Default: joint up "
    "to 120 joint state bits (8 ISR UAVs), contracts above.",
)


@click.group("team", context_settings={"help_option_names": ["-h", "--help"]})
def team_command() -> None:
    """Team constraints across vehicles: joint synthesis and contracts (docs/team.md).

    A fleet file's `constraints:` (at_most, coverage, separation, formulas over
    uav-1.R_CS-style names) are guarantees of the whole team. In joint mode the team's
    playbooks and its constraints become one GR(1) specification, synthesized and
    verified as one controller that a coordinator runs for the team. In contracts mode
    (`--mode contracts`, the default above 120 joint state bits) every vehicle is
    synthesized alone against token contracts about its neighbours, and the contracts
    are discharged.
    """


@team_command.command("check", short_help="Synthesize and verify the team's joint controller")
@click.argument("fleet_file", metavar="FLEET", type=click.Path(dir_okay=False))
@TEAM_OPTION
@MODE_OPTION
@SEMANTICS_OPTION
@click.option("--no-verify", is_flag=True, help="Skip the independent verification.")
@click.option(
    "--realizability-only",
    is_flag=True,
    help="Only decide realizability (no controller, no verification).",
)
def check_command(
    fleet_file: str,
    team: str | None,
    mode: str,
    semantics: str,
    no_verify: bool,
    realizability_only: bool,
) -> None:
    """Synthesize and verify the joint controller of FLEET's team; print a summary.

    Exit code 0 when the team constraints can be guaranteed (realizable), 1 when not
    (with an unrealizable core; `playcall team explain` says more), 2 for an invalid
    fleet file.
    """
    from playcall.errors import plural

    _fleet, product, load_seconds = _load(fleet_file, team)
    mode, why = _mode(product, mode)
    if mode == "contracts":
        _check_contracts(
            fleet_file, product, why, semantics, not no_verify, realizability_only, load_seconds
        )
        return
    spec = product.spec
    if realizability_only:
        from playcall.synthesis import SolverOptions, solve

        t0 = time.perf_counter()
        solution = solve(
            spec,
            semantics=semantics,  # type: ignore[arg-type]
            options=SolverOptions(realizability_only=True),
        )
        seconds = time.perf_counter() - t0
        verdict = "REALIZABLE" if solution.realizable else "UNREALIZABLE"
        click.echo(_headline(product, fleet_file, verdict))
        for line in _constraint_lines(product):
            click.echo(line)
        click.echo(variables_line(spec))
        click.echo(f"  time: load+compile {ms(load_seconds)}, realizability {ms(seconds)}")
        if not solution.realizable:
            sys.exit(EXIT_UNREALIZABLE)
        return
    from playcall.pipeline import VacuousSpecification
    from playcall.team.joint import synthesize_team

    try:
        result = synthesize_team(product, semantics=semantics, verify=not no_verify)
    except VacuousSpecification as error:
        click.echo(_headline(product, fleet_file, f"VACUOUS: {error.vacuity.headline}"))
        for element in error.vacuity.core:
            click.echo(f"    - {element.render()}")
        sys.exit(EXIT_UNREALIZABLE)
    synthesis = result.synthesis
    click.echo(
        _headline(product, fleet_file, "REALIZABLE" if result.realizable else "UNREALIZABLE")
    )
    for line in _constraint_lines(product):
        click.echo(line)
    click.echo(variables_line(spec))
    counts = [len(spec.part(p)) for p in ("env_init", "env_safety", "env_liveness")]
    gcounts = [len(spec.part(p)) for p in ("sys_init", "sys_safety", "sys_liveness")]
    click.echo(
        f"  formulas: assumptions {counts[0]} init, {counts[1]} safety, {counts[2]} liveness; "
        f"guarantees {gcounts[0]} init, {gcounts[1]} safety, {gcounts[2]} liveness"
    )
    phases = [("load+compile", load_seconds), *synthesis.timings]
    click.echo("  time: " + ", ".join(f"{n} {ms(s)}" for n, s in phases))
    sizes = result.sizes()
    if result.controller is not None:
        c = result.controller
        click.echo(
            f"  controller: symbolic, {c.node_count:,} BDD nodes (moves {c.move_nodes:,}), "
            f"{plural(c.goal_count, 'goal')}, winning region "
            f"{plural(len(c.winning), 'BDD node', grouped=True)}; solver peak "
            f"{sizes.get('solver peak', 0):,} live nodes"
        )
    if synthesis.verification is not None:
        click.echo(f"  {synthesis.verification.summary()}")
    if not result.realizable:
        from playcall.verify.explain import minimal_core

        # a core within a few seconds (`playcall team explain` finds a minimal one)
        budget = max(3.0, dict(synthesis.timings).get("realizability", 0.0) * 10)
        core, minimal, _checks = minimal_core(spec, semantics, budget_seconds=budget)
        if core:
            label = "unrealizable core" if minimal else "unrealizable subset (not minimized)"
            click.echo(f"  {label}:")
            for element in core:
                click.echo(f"    - {element.render()}")
        click.echo(
            f"  Run `playcall team explain {fleet_file}` for a counter-play and suggestions."
        )
        sys.exit(EXIT_UNREALIZABLE)


def _mode(product: Any, requested: str | None) -> tuple[str, str]:
    from playcall.team.contracts import choose_mode

    return choose_mode(product, requested)


def _decompose(fleet_file: str, product: Any, why: str) -> Any:
    """The contracts of ``product``; when contracts mode was the default (a large team)
    and cannot be used, the error says so and how to force joint mode."""
    from playcall.team.contracts import ContractError, decompose

    try:
        return decompose(product)
    except ContractError as error:
        if why == "asked":
            raise ContractError(f"{fleet_file}: {error}") from None
        raise ContractError(
            f"{fleet_file}: contracts mode is the default for team {product.name} ({why}), "
            f"but {error}. `--mode joint` forces joint synthesis (it may be slow)"
        ) from None


def _ring_line(ring: Any, bound: int) -> str:
    order = " -> ".join((*ring.vehicles, ring.vehicles[0]))
    return (
        f"    - token {ring.key} for {ring.region} ({ring.constraint.name}): {order}, first "
        f"with {ring.holder}, held at most {bound} steps"
    )


def _contract_headline(product: Any, fleet_file: str, verdict: str, why: str) -> str:
    return (
        f"{product.name} ({fleet_file}): {verdict}, contracts of {', '.join(product.vehicles)} "
        f"(mode contracts{'' if why == 'asked' else ', ' + why})"
    )


def _print_discharge(proof: Any, *, verbose: bool) -> None:
    state = "every obligation holds" if proof.ok else f"{len(proof.failures)} FAIL"
    click.echo(
        f"  discharge ({proof.rule}): {len(proof.obligations)} obligations, {state}; "
        f"composed guarantees {proof.bits} state bits, "
        f"{proof.reachable:,} reachable states, "
        f"{ms(proof.seconds)}"
    )
    for obligation in proof.obligations:
        if verbose or not obligation.held:
            mark = "ok  " if obligation.held else "FAIL"
            click.echo(f"    {mark} {obligation.message()}")


def _check_contracts(
    fleet_file: str,
    product: Any,
    why: str,
    semantics: str,
    verify: bool,
    realizability_only: bool,
    load_seconds: float,
) -> None:
    from playcall.errors import plural

    decomposition = _decompose(fleet_file, product, why)
    rows: list[tuple[str, ...]] = []
    unrealizable: list[Any] = []
    if realizability_only:
        from playcall.synthesis import SolverOptions, solve
        from playcall.team.contracts import discharge

        proof = discharge(decomposition)
        for contract in decomposition.contracts:
            t0 = time.perf_counter()
            solution = solve(
                contract.spec,
                semantics=semantics,  # type: ignore[arg-type]
                options=SolverOptions(realizability_only=True),
            )
            seconds = time.perf_counter() - t0
            if not solution.realizable:
                unrealizable.append(contract)
            rows.append(
                (
                    contract.vehicle,
                    _bits_of(contract.spec),
                    "yes" if solution.realizable else "NO",
                    ms(seconds),
                    "",
                    "",
                    "",
                    "",
                )
            )
    else:
        from playcall.team.contracts import synthesize_contracts

        result = synthesize_contracts(decomposition, semantics=semantics, verify=verify)
        proof = result.discharge
        for contract in decomposition.contracts:
            synthesis = result.results[contract.vehicle]
            timings = dict(synthesis.timings)  # type: ignore[attr-defined]
            controller = synthesis.controller  # type: ignore[attr-defined]
            verification = synthesis.verification  # type: ignore[attr-defined]
            if not synthesis.realizable:  # type: ignore[attr-defined]
                unrealizable.append(contract)
            rows.append(
                (
                    contract.vehicle,
                    _bits_of(contract.spec),
                    "yes" if synthesis.realizable else "NO",  # type: ignore[attr-defined]
                    ms(timings.get("realizability", 0.0)),
                    ms(timings.get("strategy", 0.0)) if controller is not None else "",
                    ms(timings.get("verify", 0.0)) if verification is not None else "",
                    f"{controller.node_count:,}" if controller is not None else "",
                    ("yes" if verification.ok else "NO") if verification is not None else "-",
                )
            )
    ok = not unrealizable and proof.ok
    if unrealizable:
        verdict = "UNREALIZABLE (" + ", ".join(c.vehicle for c in unrealizable) + ")"
    elif not proof.ok:
        verdict = "NOT DISCHARGED"
    else:
        verdict = "REALIZABLE and discharged"
    click.echo(_contract_headline(product, fleet_file, verdict, why))
    for line in _constraint_lines(product):
        click.echo(line)
    rings = decomposition.rings
    click.echo(
        f"  contracts: {plural(len(rings), 'token ring')}, each vehicle's inputs from its "
        "neighbours one step late"
    )
    for ring in rings:
        click.echo(_ring_line(ring, decomposition.hold_bound))
    for contract in decomposition.contracts:
        if contract.local:
            click.echo(f"    - {contract.vehicle} gets its part of {', '.join(contract.local)}")
    click.echo("  each vehicle synthesized alone (its own BDD manager) and verified:")
    header = (
        "vehicle",
        "in/out bits",
        "realizable",
        "realizability",
        "strategy",
        "verify",
        "controller nodes",
        "verified",
    )
    for line in format_table(header, rows):
        click.echo("    " + line)
    click.echo(f"  time: load+compile {ms(load_seconds)}")
    _print_discharge(proof, verbose=False)
    if unrealizable:
        from playcall.verify.explain import minimal_core

        for contract in unrealizable:
            core, minimal, _checks = minimal_core(contract.spec, semantics, budget_seconds=3.0)
            label = "unrealizable core" if minimal else "unrealizable subset (not minimized)"
            click.echo(f"  {contract.vehicle}'s contract: {label}:")
            for element in core:
                click.echo(f"    - {element.render()}")
        click.echo(
            "  A vehicle cannot keep its contract alone; `--mode joint` synthesizes the team "
            "as one controller."
        )
    if not ok:
        sys.exit(EXIT_UNREALIZABLE)


def _bits_of(spec: Any) -> str:
    from playcall.spec.bits import BitLayout

    layout = BitLayout.of(spec)
    return f"{layout.input_bits}/{layout.output_bits}"


def _simulate_contracts(
    fleet_file: str, product: Any, why: str, steps: int, seed: int, fmt: str
) -> None:
    from playcall.errors import UnrealizableError
    from playcall.pipeline import synthesized_controller
    from playcall.team.contracts import discharge, simulate_contracts
    from playcall.team.coordinator import check_run

    decomposition = _decompose(fleet_file, product, why)
    proof = discharge(decomposition)
    if not proof.ok:
        click.echo(_contract_headline(product, fleet_file, "NOT DISCHARGED", why), err=True)
        for obligation in proof.failures:
            click.echo(f"  {obligation.message()}", err=True)
        sys.exit(EXIT_UNREALIZABLE)
    controllers = {}
    for contract in decomposition.contracts:
        try:
            controllers[contract.vehicle] = synthesized_controller(
                contract.spec, vehicles=(contract.vehicle,)
            )
        except UnrealizableError:
            click.echo(
                _contract_headline(product, fleet_file, f"UNREALIZABLE ({contract.vehicle})", why)
                + f"; run `playcall team check {fleet_file} --mode contracts`",
                err=True,
            )
            sys.exit(EXIT_UNREALIZABLE)
    result = simulate_contracts(decomposition, controllers, steps=steps, seed=seed)
    run = result.run
    checks = check_run(run)  # type: ignore[arg-type]
    if fmt == "json":
        data = {
            "team": product.name,
            "mode": "contracts",
            "vehicles": list(product.vehicles),
            "seed": seed,
            "steps": [
                {
                    "step": s.step,
                    "vehicles": {v: _view_json(s.views[v]) for v in product.vehicles},
                    "tokens": {k: list(h) for k, h in tokens.items()},
                }
                for s, tokens in zip(run.steps, result.tokens, strict=True)  # type: ignore[attr-defined]
            ],
            "checks": [
                {"constraint": c.constraint.name, "held": c.held, "violations": list(c.violations)}
                for c in checks
            ],
            "fallbacks": [list(f) for f in result.fallbacks],
            "passes": dict(result.passes),
        }
        click.echo(json.dumps(data, indent=1))
    else:
        health = _health(product)
        rows = [
            (
                str(s.step),
                *(_cell(s.views[v], health) for v in product.vehicles),
                " ".join(f"{k}:{','.join(h) or '-'}" for k, h in tokens.items()),
            )
            for s, tokens in zip(run.steps, result.tokens, strict=True)  # type: ignore[attr-defined]
        ]
        click.echo(
            f"{product.name}: every vehicle runs its own contract controller, inputs from its "
            f"neighbours one step late, for {steps} steps (seed {seed})"
        )
        click.echo("  (each vehicle: play region behaviors [sensors off nominal]; token holders)")
        for line in format_table(("step", *product.vehicles, "tokens"), rows):
            click.echo("  " + line)
        _print_checks(checks)
        passes = ", ".join(f"{k} passed {n} times" for k, n in result.passes.items())
        if passes:
            click.echo(f"  tokens: {passes}")
        for step, vehicle, why_fell in result.fallbacks:
            click.echo(f"  step {step}: {vehicle} fell back: {why_fell}")
    if any(not c.held for c in checks) or result.fallbacks:
        click.echo(
            "internal error: the discharged contracts broke a team constraint or an "
            "assumption on the run (a bug in playcall; please report it)",
            err=True,
        )
        sys.exit(EXIT_INTERNAL)


def _cell(view: Any, health: set[str]) -> str:
    sensors = [n for n, v in view.sensors if v and n not in health]
    sensors += [f"!{n}" for n, v in view.sensors if not v and n in health]
    parts = [view.play or "-", view.region or "-", ",".join(view.behaviors) or "-"]
    if sensors:
        parts.append("[" + ",".join(sensors) + "]")
    return " ".join(parts)


def _health(product: Any) -> set[str]:
    return {v.name for m in product.members for v in m.spec.variables if v.role == "health"}


@team_command.command(
    "explain", short_help="Why the team constraints cannot be met: core, counter-play"
)
@click.argument("fleet_file", metavar="FLEET", type=click.Path(dir_okay=False))
@TEAM_OPTION
@MODE_OPTION
@SEMANTICS_OPTION
@format_option("text: the core, the counter-play and suggestions; json: the same.")
def explain_command(fleet_file: str, team: str | None, mode: str, semantics: str, fmt: str) -> None:
    """Explain why FLEET's team constraints cannot be guaranteed, in team terms.

    A minimal unrealizable core (each vehicle's parts named VEHICLE.NAME, the team
    constraints by name and fleet-file line), a counter-play (every vehicle, step by
    step) and suggestions. Exit code 0 when realizable, 1 when not.
    """
    from playcall.team.joint import explain_team

    _fleet, product, _seconds = _load(fleet_file, team)
    if _mode(product, mode)[0] == "contracts":
        from playcall.team.contracts import ContractError

        raise ContractError(
            f"{fleet_file}: `team explain` explains the joint product; run it with --mode "
            f"joint, or `playcall team check {fleet_file} --mode contracts`, which names the "
            "vehicle whose contract cannot be met with its unrealizable core"
        )
    result = explain_team(product, semantics=semantics)
    explanation = result.explanation
    if fmt == "json":
        data = explanation.to_json()
        data["team"] = {
            "vehicles": list(product.vehicles),
            "constraints": [c.name for c in product.constraints],
            "core_constraints": [c.name for c in result.core_constraints()],
        }
        data["suggestions"] = list(data["suggestions"]) + [
            {
                "code": s.code,
                "message": s.message,
                "fix": s.fix,
                "location": None
                if s.location is None
                else {
                    "file": s.location.file,
                    "line": s.location.line,
                    "column": s.location.column,
                },
            }
            for s in result.suggestions
        ]
        click.echo(json.dumps(data, indent=1))
    else:
        _print_explanation(result, fleet_file)
    if not result.realizable:
        sys.exit(EXIT_UNREALIZABLE)


def _print_explanation(result: Any, fleet_file: str) -> None:
    product = result.product
    explanation = result.explanation
    if explanation.vacuity is not None:
        click.echo(_headline(product, fleet_file, f"VACUOUS: {explanation.vacuity.headline}"))
        for element in explanation.vacuity.core:
            click.echo(f"    - {element.render()}")
        return
    if explanation.realizable:
        click.echo(_headline(product, fleet_file, "REALIZABLE") + "; nothing to explain")
        return
    click.echo(_headline(product, fleet_file, "UNREALIZABLE"))
    click.echo("")
    qualifier = "minimal " if explanation.minimal else ""
    click.echo(
        f"A {qualifier}unrealizable core ({len(explanation.core)} of "
        f"{len(explanation.elements)} parts; removing any one of them makes the team "
        "realizable):"
    )
    for element in explanation.core:
        click.echo(f"  - {element.render()}")
    cp = explanation.counterplay
    if cp is not None:
        click.echo("")
        click.echo(f"Counter-play: {cp.summary}")
        health = _health(product)
        rows = []
        for step in cp.steps:
            views = product.views(dict(step.values))
            cells = tuple(_cell(views[v], health) for v in product.vehicles)
            note = f"<- {step.note}" if step.note else ""
            rows.append((str(step.step), *cells, note))
        lines = format_table(("step", *product.vehicles, ""), rows)
        click.echo("  (each vehicle: play region behaviors [sensors off nominal])")
        click.echo("  " + lines[0])
        for step, line in zip(cp.steps, lines[1:], strict=True):
            click.echo("  " + line)
            if step.core:
                click.echo("        [core] " + "; ".join(e.description for e in step.core))
        if cp.reason == "liveness" and cp.loop_start is not None:
            click.echo(f"  ... steps {cp.loop_start}-{len(cp.steps) - 1} repeat forever")
    suggestions = (*explanation.suggestions, *result.suggestions)
    if suggestions:
        click.echo("")
        click.echo("Suggestions:")
        for suggestion in suggestions:
            where = f"{suggestion.location}: " if suggestion.location else ""
            click.echo(f"  - {where}{suggestion.message}")
            click.echo(f"    fix: {suggestion.fix}")


@team_command.command(
    "simulate", short_help="Run the joint controller by a coordinator, random inputs"
)
@click.argument("fleet_file", metavar="FLEET", type=click.Path(dir_okay=False))
@TEAM_OPTION
@MODE_OPTION
@click.option(
    "--steps",
    type=click.IntRange(min=1, max=100_000),
    default=40,
    show_default=True,
    help="Steps of the joint controller.",
)
@click.option(
    "--seed", type=int, default=0, show_default=True, help="Seed of the random environment."
)
@format_option(
    "table: one row per step, one column per vehicle; json: the steps and checks.",
    choices=(
        "table",
        "json",
    ),
)
def simulate_command(
    fleet_file: str, team: str | None, mode: str, steps: int, seed: int, fmt: str
) -> None:
    """Run FLEET's joint controller by a coordinator against a random environment.

    Each step every vehicle's call and sensors may change at random (reproducibly for a
    seed), within the environment assumptions; the coordinator steps the joint
    controller and hands each vehicle its region and behaviors. Every team constraint is
    then checked on the run. Exit code 0; 1 when the team is unrealizable; 3 when a
    constraint is broken (a bug in playcall).
    """
    from playcall.errors import UnrealizableError
    from playcall.pipeline import synthesized_controller
    from playcall.team.coordinator import check_run, simulate_team

    _fleet, product, _seconds = _load(fleet_file, team)
    mode, why = _mode(product, mode)
    if mode == "contracts":
        _simulate_contracts(fleet_file, product, why, steps, seed, fmt)
        return
    try:
        controller = synthesized_controller(product.spec, vehicles=product.vehicles)
    except UnrealizableError:
        click.echo(
            _headline(product, fleet_file, "UNREALIZABLE")
            + f"; run `playcall team explain {fleet_file}`",
            err=True,
        )
        sys.exit(EXIT_UNREALIZABLE)
    run = simulate_team(product, controller, steps=steps, seed=seed)
    checks = check_run(run)
    if fmt == "json":
        data = {
            "team": product.name,
            "vehicles": list(product.vehicles),
            "seed": seed,
            "steps": [
                {
                    "step": s.step,
                    "state": s.state,
                    "vehicles": {v: _view_json(s.views[v]) for v in product.vehicles},
                    "events": [e.describe() for e in s.events],
                }
                for s in run.steps
            ],
            "checks": [
                {"constraint": c.constraint.name, "held": c.held, "violations": list(c.violations)}
                for c in checks
            ],
        }
        click.echo(json.dumps(data, indent=1))
    else:
        health = _health(product)
        rows = [
            (
                str(s.step),
                *(_cell(s.views[v], health) for v in product.vehicles),
                "; ".join(e.describe() for e in s.events),
            )
            for s in run.steps
        ]
        click.echo(
            f"{product.name}: the coordinator runs the joint controller of "
            f"{', '.join(product.vehicles)} for {steps} steps (seed {seed})"
        )
        click.echo("  (each vehicle: play region behaviors [sensors off nominal])")
        for line in format_table(("step", *product.vehicles, ""), rows):
            click.echo("  " + line)
        _print_checks(checks)
    if any(not c.held for c in checks):
        click.echo(
            "internal error: the verified joint controller broke a team constraint (a bug "
            "in playcall; please report it)",
            err=True,
        )
        sys.exit(EXIT_INTERNAL)


@team_command.command("spec", short_help="Print the team's product specification")
@click.argument("fleet_file", metavar="FLEET", type=click.Path(dir_okay=False))
@TEAM_OPTION
@MODE_OPTION
@format_option("text: the parts with provenance; json: docs/spec-json.md.")
def spec_command(fleet_file: str, team: str | None, mode: str, fmt: str) -> None:
    """Print the product specification of FLEET's team (every vehicle's parts renamed
    VEHICLE.NAME, and the team constraints)."""
    from playcall.spec.render import render_json, render_text

    _fleet, product, _seconds = _load(fleet_file, team)
    mode, why = _mode(product, mode)
    if mode == "contracts":
        from playcall.spec.render import spec_to_json

        decomposition = _decompose(fleet_file, product, why)
        if fmt == "json":
            data = {c.vehicle: spec_to_json(c.spec) for c in decomposition.contracts}
            click.echo(json.dumps({"team": product.name, "mode": "contracts", "vehicles": data}))
            return
        for contract in decomposition.contracts:
            click.echo(f"# {contract.vehicle}: its playbook's spec and its contracts")
            click.echo(render_text(contract.spec).rstrip("\n"))
            click.echo("")
        return
    text = render_json(product.spec) if fmt == "json" else render_text(product.spec)
    click.echo(text, nl=not text.endswith("\n"))


__all__ = ["team_command"]


def _print_checks(checks: Any) -> None:
    """Each team constraint's verdict over a simulated run."""
    for c in checks:
        state = "held at every step" if c.held else f"BROKEN at steps {list(c.violations)}"
        click.echo(f"  {c.constraint.name}: {state} ({c.constraint.summary()})")


def _view_json(view: Any) -> dict[str, Any]:
    """One vehicle's state at a step of a team simulation, in playbook terms."""
    return {
        "play": view.play,
        "region": view.region,
        "behaviors": list(view.behaviors),
        "sensors": dict(view.sensors),
    }
