"""``playcall derive PLAYBOOK [--fleet FLEET] [--format text|json] [-o FILE]``: the fuel
thresholds of a playbook's fuel sensor by region, derived from its vehicle model and its
regions' geometry, with the argument for each and the sensors that cannot work
(docs/derive.md).

Exit codes as everywhere: 0 every region has a threshold, 1 the fuel sensor cannot work
as designed (a play-design error found before the mission, like an unrealizable
playbook: the problems say why, with the numbers), 2 invalid input (a bad vehicle model,
no fuel sensor, no charging region, a region without a polygon), 3 internal error. Only
this module prints.
"""

from __future__ import annotations

import json
import os
import sys
import textwrap
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any, TypeVar

import click

from playcall.cli._common import format_option

F = TypeVar("F", bound=Callable[..., Any])

EXIT_PROBLEMS = 1
WIDTH = 92


def _table(header: tuple[str, ...], rows: Sequence[tuple[str, ...]], right: set[int]) -> list[str]:
    widths = [max([len(header[k]), *(len(r[k]) for r in rows)]) for k in range(len(header))]

    def line(cells: tuple[str, ...]) -> str:
        parts = [
            c.rjust(widths[k]) if k in right else c.ljust(widths[k]) for k, c in enumerate(cells)
        ]
        return "  " + "  ".join(parts).rstrip()

    return [line(header)] + [line(r) for r in rows]


def _wrap(text: str, first: str = "  ", rest: str = "    ") -> str:
    return textwrap.fill(text, WIDTH, initial_indent=first, subsequent_indent=rest)


def _model_line(result: Any) -> str:
    model = result.model
    burns = ", ".join(f"{name} {rate:g}/s" for name, rate in model.burn)
    return (
        f"  vehicle{f' {model.name}' if model.name else ''}: speed {model.speed:g} u/s, tank "
        f"{model.fuel_capacity:g}, burn {model.fuel_burn:g}/s in transit"
        + (f" ({burns})" if burns else "")
        + f", refuel {model.refuel_rate:g}/s, margin {100 * model.margin:g} %; "
        f"{result.sensor} read every {result.dt:g} s"
    )


def render_text(result: Any, *, arguments: bool = True) -> str:
    """The report ``playcall derive`` prints: headline, table, arguments, problems."""
    lines = [
        f"{result.playbook} ({result.source}): fuel thresholds of {result.sensor}; "
        f"{result.contingency} flies to {result.charging_region} and runs "
        f"{result.charging_behavior}",
        _model_line(result),
    ]
    if result.vehicles:
        lines.append(f"  for the fleet's vehicles {', '.join(result.vehicles)}")
    lines.append("")
    rows = []
    for a in result.arguments:
        route = " -> ".join(a.chain) if len(a.chain) > 1 else "(charging region)"
        rows.append(
            (
                a.region,
                f"{a.threshold:.2f}",
                f"{100 * a.share:.1f}%",
                route,
                f"{a.length:.2f}",
                f"{a.necessary:.2f}",
                "-" if a.endurance is None else f"{max(0.0, a.endurance):.0f}",
            )
        )
    header = ("region", "threshold", "tank", "worst route", "length", "necessary", "work s")
    lines += _table(header, rows, {1, 2, 4, 5, 6})
    if arguments and result.arguments:
        lines += ["", "  the argument for each threshold:"]
        lines += [_wrap(a.explain(), "  - ", "    ") for a in result.arguments]
    if result.notes:
        lines += ["", "  assumptions beyond the model:"]
        lines += [_wrap(note, "  - ", "    ") for note in result.notes]
    lines.append("")
    if result.ok:
        lines.append(
            f"  OK: every reachable region has a threshold; {result.sensor} must read false "
            "at or below it"
        )
    else:
        count = len(result.problems)
        lines.append(
            f"  {count} problem{'s' if count != 1 else ''}: {result.sensor} cannot work as designed"
        )
        for problem in result.problems:
            where = f"{problem.location}: " if problem.location else ""
            lines.append(_wrap(f"{where}{problem.message}", "  - ", "    "))
            lines.append(_wrap(f"fix: {problem.fix}", "    ", "      "))
    return "\n".join(lines) + "\n"


def _fleet_model(fleet_file: str, playbook_file: str) -> tuple[Any, Any, tuple[str, ...], Any]:
    """The playbook as the fleet loads it, the model its vehicles fly (the world's under
    the playbook's ``vehicle:``, at the slowest vehicle's speed), their ids and the
    world."""
    from playcall.errors import Diagnostic, InputError, SourceLocation
    from playcall.fleet.loader import load_fleet

    fleet = load_fleet(fleet_file)
    wanted = Path(playbook_file).resolve()
    specs = [v for v in fleet.vehicles if v.playbook is not None and v.playbook.resolve() == wanted]
    playbook = fleet.playbook_of(specs[0].id) if specs else None
    if playbook is None:
        flown = sorted({str(v.playbook) for v in fleet.vehicles if v.playbook is not None})
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(fleet_file, field="vehicles"),
                    f"no vehicle of {fleet_file} flies {playbook_file}",
                    "derive for a playbook the fleet flies"
                    + (f": {', '.join(flown)}" if flown else ""),
                    "unknown-playbook",
                )
            ]
        )
    world = fleet.world
    model = world.vehicle_model()
    if playbook.vehicle is not None:
        model = model.overlay(playbook.vehicle)
    speeds = [spec.speed if spec.speed is not None else model.speed for spec in specs]
    if min(speeds) != model.speed:
        # fuel per unit of distance is burn / speed: the slowest vehicle needs the most
        model = replace(model, speed=min(speeds))
    return playbook, model, tuple(spec.id for spec in specs), world


def _in_use(result: Any, playbook: Any) -> Any:
    """``result`` with a problem for every threshold the playbook's ``vehicle:`` sets
    (``fuel_thresholds``) below the derived one: the runtime would fly with it."""
    from playcall.derive.model import Problem

    vehicle = playbook.vehicle
    if vehicle is None or not vehicle.fuel_thresholds:
        return result
    given = dict(vehicle.fuel_thresholds)
    low = [
        (a.region, given[a.region], a.threshold)
        for a in result.arguments
        if a.region in given and given[a.region] < a.threshold - 1e-9
    ]
    missing = [a.region for a in result.arguments if a.region not in given]
    if not low and not missing:
        return result
    source = vehicle.thresholds_source or "the inline fuel_thresholds"
    parts = [f"{r} {used:.2f} < {needed:.2f}" for r, used, needed in low]
    parts += [f"{r} none (the global fuel_reserve applies)" for r in missing]
    problem = Problem(
        "thresholds-too-low",
        low[0][0] if low else missing[0],
        f"the thresholds {result.sensor} reads with ({source}) are below the derived ones: "
        + ", ".join(parts)
        + "; a vehicle there can run dry on the way home",
        f"write the derived thresholds: playcall derive {result.source} -o "
        + (vehicle.thresholds_source or "FILE, then vehicle: {fuel_thresholds: FILE}"),
        vehicle.where("fuel_thresholds") if vehicle.locations else None,
    )
    return replace(result, problems=(*result.problems, problem))


@click.command("derive", short_help="Derive fuel thresholds by region from a vehicle model")
@click.argument("playbook_file", metavar="PLAYBOOK", type=click.Path(dir_okay=False))
@click.option(
    "--fleet",
    "fleet_file",
    type=click.Path(dir_okay=False),
    help="Derive for the fleet's vehicles of this playbook: the fleet's world: under the "
    "playbook's vehicle:, at the slowest vehicle's speed, the world's time step and roles.",
)
@format_option("The report on standard output: a table with the arguments, or the JSON document.")
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False),
    help="Write the thresholds file (JSON) that vehicle: {fuel_thresholds: FILE} reads; "
    "only when every region has a threshold.",
)
@click.option(
    "--plot",
    "plot_file",
    type=click.Path(dir_okay=False),
    help="Draw the map shaded by threshold, with the worst route from each region (PNG).",
)
def derive_command(
    playbook_file: str,
    fleet_file: str | None,
    fmt: str,
    output: str | None,
    plot_file: str | None,
) -> None:
    """Derive the fuel thresholds of PLAYBOOK's fuel sensor, region by region.

    The vehicle model is the playbook's `vehicle:` section (speed, fuel_capacity,
    fuel_burn, burn per behavior, refuel_rate, margin) over the defaults, or with
    --fleet the fleet's `world:` under it. For every region the worst route home to the
    charging region of the fuel contingency is measured on the region polygons, as the
    simulator's router flies it; its fuel, with the margin and one step of reaction, is
    the threshold. docs/derive.md gives the derivation.

    Exit code 0 when every reachable region has a threshold, 1 when the fuel sensor
    cannot work as designed (the problems say why, with the numbers), 2 for invalid
    input (a bad vehicle model, no charging region, a region without a polygon).
    """
    from playcall.cli._common import check_output, write_atomic
    from playcall.derive.fuel import DEFAULT_DT, derive_fuel
    from playcall.playbook import load_playbook, render_warning

    check_output(output)
    check_output(plot_file)
    vehicles: tuple[str, ...] = ()
    if fleet_file is not None:
        playbook, model, vehicles, world = _fleet_model(fleet_file, playbook_file)
        result = derive_fuel(playbook, model, dt=world.dt, roles=world.roles)
    else:
        playbook = load_playbook(playbook_file)
        result = derive_fuel(playbook, dt=DEFAULT_DT)
    for warning in playbook.warnings:
        click.echo(render_warning(warning), err=True)
    result = _in_use(replace(result, vehicles=vehicles), playbook)
    document = json.dumps(result.to_json(), indent=2) + "\n"
    if fmt == "json":
        click.echo(document, nl=False)
    else:
        click.echo(render_text(result), nl=False)
    if output is not None:
        if result.ok:
            write_atomic(Path(output), document)
            folder = Path(playbook.source).parent
            relative = os.path.relpath(Path(output).resolve(), folder.resolve())
            if relative.startswith(".."):
                relative = str(Path(output).resolve())
            click.echo(
                f"wrote {output}: the fuel sensor reads it with vehicle: "
                f"{{fuel_thresholds: {relative}}} in {playbook.source}",
                err=True,
            )
        else:
            click.echo(f"{output} not written: the thresholds are not safe (problems)", err=True)
    if plot_file is not None:
        from playcall.derive.plot import plot_thresholds

        for written in plot_thresholds(playbook, result, plot_file):
            click.echo(f"wrote {written}", err=True)
    if not result.ok:
        sys.exit(EXIT_PROBLEMS)


__all__ = ["derive_command", "render_text"]
