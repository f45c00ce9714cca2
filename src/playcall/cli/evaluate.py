"""``playcall evaluate PLAYBOOK --runs N --seed S [--classifier FILE] [--format text|json]
[-o FILE.json] [--plot FILE.png]``: bounded simulated missions with sampled classifier
errors, their metrics with 95 % confidence intervals, with and without ``confirm:``
(docs/evaluate.md).

Exit codes as everywhere: 0 done, 1 a variant is unrealizable, 2 invalid input (a bad
classifier file names file, line and field), 3 internal error. Only this module prints.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import click

from playcall.cli._common import format_option

DEFAULT_RATES = "0,0.02,0.05,0.1,0.2"
MAX_RUNS = 10_000


def _rates(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(part) for part in text.split(",") if part.strip())
    except ValueError as error:
        raise click.BadParameter(f"{text!r} is not a list of numbers ({error})") from error
    if not values or any(not 0.0 <= v <= 1.0 for v in values):
        raise click.BadParameter(f"{text!r}: give rates from 0 to 1, e.g. {DEFAULT_RATES}")
    return values


def evaluation(
    playbook: Any,
    classifier: Any,
    *,
    runs: int,
    seed: int,
    duration: float,
    plays: Sequence[str],
    confirm: int,
    rates: Sequence[float] = (),
) -> dict[str, Any]:
    """The evaluation's JSON document: both variants at the classifier's rates, and the
    sweep over ``rates`` (none: no sweep)."""
    from playcall.evaluate.run import (
        confirms_of,
        run_missions,
        summarize,
        with_confirm,
        with_false_positive,
    )
    from playcall.pipeline import synthesized_controller
    from playcall.spec.compiler import compile_playbook

    written = confirms_of(playbook)
    if written is None:
        variants = [
            ("no confirm (as written)", playbook, None),
            (f"confirm: {confirm}", with_confirm(playbook, confirm), confirm),
        ]
    else:
        variants = [
            ("no confirm", with_confirm(playbook, None), None),
            (f"confirm: {written} (as written)", playbook, written),
        ]
    controllers = [synthesized_controller(compile_playbook(v)) for _, v, _ in variants]
    out: list[dict[str, Any]] = []
    for (label, variant, k), controller in zip(variants, controllers, strict=True):
        results = run_missions(
            variant, controller, classifier, runs=runs, seed=seed, duration=duration, plays=plays
        )
        out.append(
            {
                "label": label,
                "confirm": k,
                "summary": summarize(results).to_json(),
                "runs": [r.to_json() for r in results],
            }
        )
    sweep: list[dict[str, Any]] = []
    for rate in rates:
        model = with_false_positive(classifier, playbook, plays, rate)
        for (label, variant, _), controller in zip(variants, controllers, strict=True):
            results = run_missions(
                variant, controller, model, runs=runs, seed=seed, duration=duration, plays=plays
            )
            sweep.append({"rate": rate, "variant": label, "summary": summarize(results).to_json()})
    return {
        "playbook": playbook.name,
        "source": playbook.source,
        "runs": runs,
        "seed": seed,
        "duration": duration,
        "plays": list(plays),
        "classifier": classifier.to_json(),
        "variants": out,
        "sweep": sweep,
    }


def _cell(estimate: dict[str, Any], unit: str) -> str:
    mean, low, high = estimate["mean"], estimate["low"], estimate["high"]
    if mean is None:
        return "-"
    if unit == "share":
        return f"{100 * mean:.0f} % [{100 * low:.0f}, {100 * high:.0f}]"
    return f"{mean:.2f} [{low:.2f}, {high:.2f}]"


def render_text(document: dict[str, Any]) -> str:
    """The report ``playcall evaluate`` prints: headline, classifier, one table."""
    from playcall.evaluate.run import METRICS

    classifier = document["classifier"]
    errors = ", ".join(
        f"{name} fp {e['false_positive']:g} fn {e['false_negative']:g}"
        + (f" latency {e['latency']}" if e["latency"] else "")
        + (f" flicker {e['flicker']:g}" if e["flicker"] != 1 else "")
        for name, e in classifier["sensors"].items()
    )
    lines = [
        f"{document['playbook']} ({document['source']}): {document['runs']} missions of "
        f"{document['duration']:g} s per variant, seed {document['seed']}, "
        f"play{'s' if len(document['plays']) > 1 else ''} {', '.join(document['plays'])}",
        f"  classifier: {classifier['classifier'] or classifier['source']}; "
        f"{errors or 'no sensor errs'}; one sample every {classifier['period']:g} s",
        "",
    ]
    header = ("metric (mean [95 % interval])", *(v["label"] for v in document["variants"]))
    rows = []
    for key, name, unit in METRICS:
        suffix = {"s": " (s)", "/run": " per run", "share": ""}[unit]
        rows.append(
            (f"{name}{suffix}", *(_cell(v["summary"][key], unit) for v in document["variants"]))
        )
    widths = [max(len(r[k]) for r in [header, *rows]) for k in range(len(header))]
    for row in [header, *rows]:
        lines.append("  " + "  ".join(c.ljust(widths[k]) for k, c in enumerate(row)).rstrip())
    firsts = [v["summary"]["first_correct"]["n"] for v in document["variants"]]
    happened = f"{min(firsts)}" if min(firsts) == max(firsts) else f"{min(firsts)}-{max(firsts)}"
    lines += [
        "",
        f"  the mission event (behavior 2 called for) came in {happened} of "
        f"{document['runs']} runs;",
        "  the time to first correct behavior is measured from it",
    ]
    if document["sweep"]:
        rates = sorted({row["rate"] for row in document["sweep"]})
        lines.append(
            f"  sweep: false-positive rates {', '.join(f'{r:g}' for r in rates)} of the "
            "mission sensors (see the plot and the JSON document)"
        )
    return "\n".join(lines) + "\n"


@click.command("evaluate", short_help="Simulated missions with erring sensors: metrics, confirm: k")
@click.argument("playbook_file", metavar="PLAYBOOK", type=click.Path(dir_okay=False))
@click.option(
    "--runs",
    type=click.IntRange(1, MAX_RUNS),
    default=100,
    show_default=True,
    help="Missions per variant (and per point of the sweep).",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of every draw.")
@click.option(
    "--classifier",
    "classifier_file",
    type=click.Path(dir_okay=False),
    help="The classifier file (per-sensor false_positive, false_negative, latency, flicker); "
    "default: false_positive 0.05 on the evaluated plays' mission sensors.",
)
@click.option(
    "--play",
    "plays",
    multiple=True,
    help="A play to call (repeat for several, one per run at random); default: every play "
    "with a mission sensor.",
)
@click.option(
    "--duration",
    type=click.FloatRange(1.0, 3600.0),
    default=120.0,
    show_default=True,
    help="Seconds of simulated flight per mission.",
)
@click.option(
    "--confirm",
    type=click.IntRange(2, 16),
    default=2,
    show_default=True,
    help="The confirm: k to compare with, when the playbook confirms nothing.",
)
@click.option(
    "--rates",
    default=DEFAULT_RATES,
    show_default=True,
    help="False-positive rates of the mission sensors for the sweep of --plot.",
)
@format_option("The report on standard output: a table, or the JSON document.")
@click.option(
    "-o", "--output", type=click.Path(dir_okay=False), help="Write the JSON document to FILE."
)
@click.option(
    "--plot",
    "plot_file",
    type=click.Path(dir_okay=False),
    help="Sweep the false-positive rate (--rates) and draw the metrics against it, with and "
    "without confirm (PNG).",
)
def evaluate_command(
    playbook_file: str,
    runs: int,
    seed: int,
    classifier_file: str | None,
    plays: tuple[str, ...],
    duration: float,
    confirm: int,
    rates: str,
    fmt: str,
    output: str | None,
    plot_file: str | None,
) -> None:
    """Fly N simulated missions of PLAYBOOK with sensors that err, and measure.

    Each mission calls a play, lets the world make its mission event (a target appears,
    the storage fills) and reads the sensors through the classifier, one sample every
    period. Reported per variant, each with a 95 % confidence interval: time to the first
    correct behavior, wrong-behavior time, wrong switches and false alarms, fallbacks and
    assumption violations, fuel incidents, mission success. The variants are the playbook
    as written and the same with (or without) confirm: on its plays. docs/evaluate.md
    defines every metric.
    """
    from playcall.cli._common import check_output, write_atomic
    from playcall.evaluate.run import check_plays, default_classifier
    from playcall.playbook import load_playbook, render_warning
    from playcall.sim.classifier import load_classifier

    check_output(output)
    check_output(plot_file)
    sweep = _rates(rates) if plot_file is not None else ()
    playbook = load_playbook(playbook_file)
    for warning in playbook.warnings:
        click.echo(render_warning(warning), err=True)
    chosen = check_plays(playbook, plays)
    if classifier_file is not None:
        classifier = load_classifier(classifier_file, sensors=playbook.sensor_names)
    else:
        classifier = default_classifier(playbook, chosen)
    document = evaluation(
        playbook,
        classifier,
        runs=runs,
        seed=seed,
        duration=duration,
        plays=chosen,
        confirm=confirm,
        rates=sweep,
    )
    text = json.dumps(document, indent=2) + "\n"
    click.echo(text if fmt == "json" else render_text(document), nl=False)
    if output is not None:
        write_atomic(Path(output), text)
        click.echo(f"wrote {output}", err=True)
    if plot_file is not None:
        from playcall.evaluate.plot import plot_sweep

        labels = [v["label"] for v in document["variants"]]
        title = (
            f"{playbook.name}: {runs} missions of {duration:g} s per point, seed {seed}, "
            f"{', '.join(chosen)}"
        )
        for written in plot_sweep(document["sweep"], labels, title, plot_file):
            click.echo(f"wrote {written}", err=True)


__all__ = ["evaluate_command", "evaluation", "render_text"]
