"""The benchmark tables: ``./run bench [--quick] [--only FAMILY|FAMILY:SIZE,...]
[--repeat N] [--json [PATH]] [--table both|engine|commands] [--timeout S]
[--source generated|reference] [--engines playcall,omega] [--explicit-states N]
[--explicit-budget S] [--slugs PATH|auto] [--explicit] [--command-timeout S]``.

Two tables: the engine table (below) and then the commands table, the user's commands
as whole processes, side by side with slugs when ``--slugs`` is given (see
``benchmarks/commands.py``). ``--table engine|commands`` runs only one of them.

The engine table.

For every row (arbiter n = 4, 8, 16, 32; GenBuf n = 4, 8, 12, 16; AMBA n = 2, 3, 4; the
ISR demo playbook; scaled grid playbooks) and every engine (playcall and omega, on the
same GR1Spec in the same run), one fresh worker process builds the spec, solves it, builds
the strategy and reports its times and its peak resident memory
(``resource.getrusage(RUSAGE_SELF).ru_maxrss``: CUDD allocates outside Python, so
tracemalloc would not see it; one process per cell makes the peak that cell's; for
playcall it is taken before the explicit controller is enumerated). A cell
that runs past ``--timeout`` seconds is killed and shown as ``timeout``.

Columns (both engines start from the same GR1Spec; BDD construction is included):

* "realizability": the time to the realizability answer. playcall: ``solve`` with
  ``realizability_only`` (may stop early, keeps no rings); omega: ``solve_streett_game``
  and the initial-condition check.
* "strategy": the time from the spec to a runnable strategy. playcall: ``solve`` keeping
  the rings plus ``SymbolicStrategy(solution)`` (a symbolic strategy, stepped lazily); omega: the
  same solve plus ``make_streett_transducer`` (a symbolic transducer relation).
* "explicit states": playcall's explicit controller (``explicit_machine``), enumerated up
  to ``--explicit-states`` states and ``--explicit-budget`` seconds ("> N" / "> T s" when
  larger; not part of the strategy time); omega has no counterpart.
* ratios are playcall / omega (below 1: playcall is faster). With ``--repeat N`` times are
  medians of N runs and memory is the largest peak.

Rows whose ingredients are missing (the playbook compiler, the playcall engine) are
reported as skipped with the reason, not as failures.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

RESULT_MARK = "@@bench-result "
FAMILIES = ("arbiter", "genbuf", "amba", "isr", "grid")
ENGINE_NAMES = ("playcall", "omega")
REFERENCE_DIRS = (ROOT / "benchmarks" / "reference", Path("/work/shared/benchmarks"))
TABLES = ("both", "engine", "commands")

from benchmarks.rows import Row, check_families, select  # noqa: E402


def _grid(width: int, height: int, plays: int) -> Row:
    return Row(
        "grid",
        f"{width}x{height}/{plays}",
        {"width": width, "height": height, "plays": plays, "seed": 0},
    )


FULL_ROWS: tuple[Row, ...] = (
    *(Row("arbiter", str(n), {"n": n}) for n in (4, 8, 16, 32)),
    *(Row("genbuf", str(n), {"n": n}) for n in (4, 8, 12, 16)),
    *(Row("amba", str(n), {"n": n}) for n in (2, 3, 4)),
    Row("isr", "demo", {"path": "examples/isr/playbook.yaml"}),
    _grid(4, 4, 4),
    _grid(8, 8, 8),
    _grid(12, 12, 16),
    _grid(16, 16, 32),
)
QUICK_ROWS: tuple[Row, ...] = (
    *(Row("arbiter", str(n), {"n": n}) for n in (4, 8)),
    Row("genbuf", "4", {"n": 4}),
    Row("amba", "2", {"n": 2}),
    Row("isr", "demo", {"path": "examples/isr/playbook.yaml"}),
    _grid(3, 3, 3),
)


class Skip(Exception):
    """A row cannot be built in this checkout (an ingredient is missing)."""


# --- the worker: one (row, engine) cell in a fresh process ---------------------------------


def build_spec(row: Row, source: str) -> Any:
    """The row's GR1Spec."""
    if row.family in ("arbiter", "genbuf", "amba"):
        n = int(row.params["n"])
        if source == "reference":
            from playcall.export.slugs_import import load_slugs

            for folder in REFERENCE_DIRS:
                path = folder / f"{row.family}_{n}.structuredslugs"
                if path.exists():
                    return load_slugs(path)
            raise Skip(f"no reference file {row.family}_{n}.structuredslugs")
        from benchmarks.generators import generate

        return generate(row.family, n)
    try:
        from playcall.playbook import load_playbook, parse_playbook
        from playcall.spec.compiler import compile_playbook
    except ImportError as exc:
        raise Skip(f"the playbook compiler is not available yet ({exc})") from None
    if row.family == "isr":
        path = ROOT / str(row.params["path"])
        if not path.exists():
            raise Skip(f"{row.params['path']} does not exist")
        return compile_playbook(load_playbook(path))
    if row.family == "grid":
        from benchmarks.generators import grid_playbook_yaml

        p = row.params
        text = grid_playbook_yaml(int(p["width"]), int(p["height"]), int(p["plays"]), p["seed"])
        return compile_playbook(parse_playbook(text, f"<grid {row.size}>"))
    raise ValueError(f"unknown family {row.family!r}")


def _peak_mb() -> float:
    from benchmarks.engines import peak_rss_mb

    return peak_rss_mb()


def worker(request: dict[str, Any]) -> dict[str, Any]:
    """Measure one cell. Never raises: problems are reported in ``status``."""
    row = Row(request["family"], request["size"], request["params"])
    engine = request["engine"]
    out: dict[str, Any] = {"row": row.label, "engine": engine}
    try:
        from benchmarks import engines

        t0 = time.perf_counter()
        spec = build_spec(row, request.get("source", "generated"))
        out["spec_s"] = time.perf_counter() - t0
        out["inputs"] = len(spec.inputs)
        out["outputs"] = len(spec.outputs)
        if engine == "playcall":
            reason = engines.playcall_unavailable()
            if reason is not None:
                raise Skip(reason)
        engines.warm_up(engine)
        out["baseline_mb"] = _peak_mb()
        explicit = int(request.get("explicit_states", 0))
        budget = float(request.get("explicit_budget_s", 10.0))
        out.update(
            engines.run_engine(engine, spec, explicit_states=explicit, explicit_budget_s=budget)
        )
        out["status"] = "ok"
    except Skip as skip:
        out["status"] = "skipped"
        out["note"] = str(skip)
    except Exception as exc:  # reported in the table, the run goes on
        out["status"] = "error"
        out["note"] = f"{type(exc).__name__}: {exc}"
    out["process_peak_mb"] = _peak_mb()
    # the peak of solving and building the strategy; playcall's explicit controller
    # enumeration comes after and is reported separately (process_peak_mb)
    out["peak_mb"] = out.pop("strategy_peak_mb", out["process_peak_mb"])
    return out


# --- the parent: run cells, aggregate, print ------------------------------------------------


def run_cell(request: dict[str, Any], timeout: float) -> dict[str, Any]:
    command = [sys.executable, str(Path(__file__).resolve()), "--worker", json.dumps(request)]
    base = {"row": f"{request['family']} {request['size']}", "engine": request["engine"]}
    started = time.perf_counter()
    try:
        done = subprocess.run(
            command, capture_output=True, text=True, timeout=timeout, cwd=ROOT, check=False
        )
    except subprocess.TimeoutExpired:
        return {**base, "status": "timeout", "wall_s": time.perf_counter() - started}
    for line in reversed(done.stdout.splitlines()):
        if line.startswith(RESULT_MARK):
            result: dict[str, Any] = json.loads(line[len(RESULT_MARK) :])
            result["wall_s"] = time.perf_counter() - started
            return result
    tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
    return {**base, "status": "error", "note": f"worker exit {done.returncode}: {tail}"}


def aggregate(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Median times and largest peak over repeated runs of one cell."""
    ok = [r for r in runs if r.get("status") == "ok"]
    if not ok:
        return runs[0]
    out = dict(ok[0])
    for key in (
        "spec_s",
        "realizability_s",
        "strategy_s",
        "explicit_s",
        "build_s",
        "fixpoint_s",
        "transducer_s",
        "wall_s",
    ):
        values = [r[key] for r in ok if isinstance(r.get(key), int | float)]
        if values:
            out[key] = statistics.median(values)
    out["peak_mb"] = max(r.get("peak_mb", 0.0) for r in ok)
    out["runs"] = len(ok)
    if len(ok) < len(runs):
        out["note"] = f"{len(runs) - len(ok)} of {len(runs)} runs failed"
    if len({r.get("realizable") for r in ok}) > 1:
        out["realizable"] = None
        out["note"] = "realizability differs between runs"
    return out


def _seconds(value: Any) -> str:
    if not isinstance(value, int | float):
        return "–"
    return f"{value:.3f}" if value < 10 else f"{value:.1f}"


def _cell(result: dict[str, Any], key: str) -> str:
    status = result.get("status")
    if status == "timeout":
        return "timeout"
    if status == "skipped":
        return "n/a"
    if status != "ok":
        return "error"
    if key == "peak_mb":
        return f"{result.get('peak_mb', 0.0):.0f}"
    return _seconds(result.get(key))


def _ratio(a: dict[str, Any], b: dict[str, Any], key: str) -> str:
    x, y = a.get(key), b.get(key)
    if a.get("status") != "ok" or b.get("status") != "ok":
        return "–"
    if not isinstance(x, int | float) or not isinstance(y, int | float) or y <= 0:
        return "–"
    return f"{x / y:.2f}"


def _realizable(cells: dict[str, dict[str, Any]]) -> str:
    answers = {
        name: cell.get("realizable") for name, cell in cells.items() if cell.get("status") == "ok"
    }
    values = {v for v in answers.values() if v is not None}
    if not values:
        return "–"
    if len(values) > 1:
        return "MISMATCH " + " ".join(f"{k}={'yes' if v else 'no'}" for k, v in answers.items())
    return "yes" if values.pop() else "no"


def markdown(table: list[dict[str, Any]]) -> str:
    head = (
        "| family | size | in/out | realizable | playcall realizability (s) "
        "| playcall strategy (s) | playcall explicit states | playcall peak (MB) "
        "| omega realizability (s) | omega strategy (s) | omega peak (MB) "
        "| realizability ratio | strategy ratio |"
    )
    lines = [head, "|" + "---|" * 13]
    notes: dict[tuple[str, str], list[str]] = {}
    for entry in table:
        row: Row = entry["row"]
        p, o = entry["cells"]["playcall"], entry["cells"]["omega"]
        sizes = next(
            (f"{c['inputs']}/{c['outputs']}" for c in (p, o) if "inputs" in c),
            "–",
        )
        states = p.get("explicit_states", "–") if p.get("status") == "ok" else _cell(p, "")
        lines.append(
            "| "
            + " | ".join(
                [
                    row.family,
                    row.size,
                    sizes,
                    _realizable(entry["cells"]),
                    _cell(p, "realizability_s"),
                    _cell(p, "strategy_s"),
                    str(states),
                    _cell(p, "peak_mb"),
                    _cell(o, "realizability_s"),
                    _cell(o, "strategy_s"),
                    _cell(o, "peak_mb"),
                    _ratio(p, o, "realizability_s"),
                    _ratio(p, o, "strategy_s"),
                ]
            )
            + " |"
        )
        for name, cell in entry["cells"].items():
            if cell.get("note"):
                notes.setdefault((name, cell["note"]), []).append(row.label)
    if notes:
        lines += ["", "Notes:"]
        for (name, note), labels in notes.items():
            where = "all rows" if len(labels) == len(table) > 1 else ", ".join(labels)
            lines.append(f"- {name} ({where}): {note}")
    return "\n".join(lines)


def _environment() -> dict[str, Any]:
    versions = {}
    for package in ("dd", "omega", "playcall"):
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = None
    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "cpus": os.cpu_count(),
        "versions": versions,
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }


def select_rows(quick: bool, only: str | None, *, lenient: bool = False) -> list[Row]:
    """The engine table's rows. ``only``: comma-separated families (``arbiter,isr``) or
    single rows (``arbiter:4``, ``grid:8x8/8``); a single row is taken from the full list.
    ``lenient``: names that belong to the commands table only are ignored."""
    return select(QUICK_ROWS if quick else FULL_ROWS, FULL_ROWS, only, FAMILIES, lenient=lenient)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="./run bench", description=__doc__.split("\n\n")[1] if __doc__ else None
    )
    parser.add_argument("--quick", action="store_true", help="small rows only (a minute)")
    parser.add_argument(
        "--only",
        metavar="FAMILY",
        help=f"comma-separated families ({', '.join(FAMILIES)}; commands table: also "
        "harbor, moving_obstacle, slugs-examples) or rows (arbiter:4)",
    )
    parser.add_argument("--repeat", type=int, default=1, metavar="N", help="median of N runs")
    parser.add_argument(
        "--timeout",
        type=float,
        default=None,
        metavar="S",
        help="engine table: seconds per cell (600; 120 with --quick)",
    )
    parser.add_argument(
        "--json",
        nargs="?",
        const="-",
        metavar="PATH",
        help="write the results as JSON to PATH (or, without PATH, to stdout instead of the table)",
    )
    parser.add_argument(
        "--source",
        choices=("generated", "reference"),
        default="generated",
        help="arbiter/genbuf/amba from the generators (default) or the reference files",
    )
    parser.add_argument(
        "--engines",
        default=",".join(ENGINE_NAMES),
        help="comma-separated engines to run (default: playcall,omega)",
    )
    parser.add_argument(
        "--explicit-states",
        type=int,
        default=None,
        metavar="N",
        help="enumerate playcall's explicit controller up to N states (10000; 2000 with "
        "--quick; 0 skips it)",
    )
    parser.add_argument(
        "--explicit-budget",
        type=float,
        default=None,
        metavar="S",
        help="seconds for the explicit controller (10; 2 with --quick)",
    )
    parser.add_argument(
        "--table",
        choices=TABLES,
        default="both",
        help="which table to run: the engine table, the commands table or both (default)",
    )
    parser.add_argument(
        "--slugs",
        metavar="PATH",
        help="commands table: also time slugs (the binary at PATH; 'auto': build it into "
        ".slugs/ with build-slugs.sh if missing)",
    )
    parser.add_argument(
        "--explicit",
        action="store_true",
        help="commands table: also time explicit strategies (playcall synth --explicit; "
        "with --slugs, slugs --explicitStrategy --jsonOutput)",
    )
    parser.add_argument(
        "--command-timeout",
        type=float,
        default=None,
        metavar="S",
        help="commands table: seconds per cell (120)",
    )
    parser.add_argument("--worker", metavar="JSON", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    return args


def run_engine_table(
    args: argparse.Namespace, rows: list[Row], timeout: float, progress: bool
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    engines_wanted = [e.strip() for e in args.engines.split(",") if e.strip()]
    for name in engines_wanted:
        if name not in ENGINE_NAMES:
            raise SystemExit(f"run.py: unknown engine {name!r}")
    explicit = args.explicit_states
    if explicit is None:
        explicit = 2000 if args.quick else 10000
    budget = args.explicit_budget
    if budget is None:
        budget = 2.0 if args.quick else 10.0
    table: list[dict[str, Any]] = []
    for row in rows:
        cells: dict[str, dict[str, Any]] = {}
        for engine in ENGINE_NAMES:
            if engine not in engines_wanted:
                cells[engine] = {"status": "skipped", "note": "not requested (--engines)"}
                continue
            request = {
                "family": row.family,
                "size": row.size,
                "params": row.params,
                "engine": engine,
                "source": args.source,
                "explicit_states": explicit,
                "explicit_budget_s": budget,
            }
            runs = []
            for _ in range(args.repeat):
                result = run_cell(request, timeout)
                runs.append(result)
                if result.get("status") != "ok":
                    break  # a timeout or a skip will not improve on repetition
            cells[engine] = aggregate(runs)
        table.append({"row": row, "cells": cells})
        if progress:
            print(f"  done: {row.label}", file=sys.stderr, flush=True)
    options = {"explicit_states": explicit, "explicit_budget_s": budget}
    return table, options


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.worker is not None:
        result = worker(json.loads(args.worker))
        print(RESULT_MARK + json.dumps(result), flush=True)
        return 0
    from benchmarks import commands

    both = args.table == "both"
    if args.only and both:
        check_families(args.only, tuple(dict.fromkeys((*FAMILIES, *commands.COMMAND_FAMILIES))))
    timeout = args.timeout if args.timeout is not None else (120.0 if args.quick else 600.0)
    command_timeout = (
        args.command_timeout if args.command_timeout is not None else commands.DEFAULT_TIMEOUT
    )
    to_stdout = args.json == "-"
    report: dict[str, Any] = {
        "environment": _environment(),
        "options": {
            "quick": args.quick,
            "only": args.only,
            "repeat": args.repeat,
            "table": args.table,
            "timeout_s": timeout,
            "source": args.source,
            "command_timeout_s": command_timeout,
            "slugs": args.slugs,
            "explicit": args.explicit,
        },
        "rows": [],
    }
    env = report["environment"]
    printed = False
    if args.table in ("both", "engine"):
        rows = select_rows(args.quick, args.only, lenient=both)
        if rows:
            table, options = run_engine_table(args, rows, timeout, not to_stdout)
            report["options"].update(options)
            report["rows"] = [
                {"family": e["row"].family, "size": e["row"].size, "cells": e["cells"]}
                for e in table
            ]
            if not to_stdout:
                print(
                    f"playcall benchmarks — {env['date']}, Python {env['python']}, dd "
                    f"{env['versions']['dd']}, omega {env['versions']['omega']}, "
                    f"{env['cpus']} CPUs; times: median of {args.repeat}; timeout "
                    f"{timeout:.0f} s per cell\n"
                )
                print(markdown(table), flush=True)
                printed = True
    if args.table in ("both", "commands"):
        tools = commands.make_tools(args.slugs)
        full = commands.full_rows(tools.examples)
        rows = select(
            commands.quick_rows() if args.quick else full,
            full,
            args.only,
            commands.COMMAND_FAMILIES,
            lenient=both,
        )
        if rows:
            entries = commands.run_table(
                rows,
                tools,
                repeat=args.repeat,
                timeout=command_timeout,
                explicit=args.explicit,
                progress=not to_stdout,
            )
            report["commands"] = {
                "playcall": tools.playcall,
                "slugs": str(tools.slugs) if tools.slugs else None,
                "realizability_only": tools.realizability_only,
                "synth_explicit": tools.synth_explicit,
                "notes": tools.notes,
                "rows": entries,
                "ratios": [
                    {
                        "family": e["family"],
                        "size": e["size"],
                        **commands.row_ratios(e, command_timeout),
                    }
                    for e in entries
                ],
            }
            if not to_stdout:
                if printed:
                    print()
                slugs = str(tools.slugs) if tools.slugs else "not given (--slugs PATH|auto)"
                print(
                    f"commands — {env['date']}, {env['cpus']} CPUs; each cell one whole "
                    f"process, wall clock, median of {args.repeat}; timeout "
                    f"{command_timeout:.0f} s per cell; playcall: {' '.join(tools.playcall)}; "
                    f"slugs: {slugs}\n"
                )
                for note in tools.notes:
                    print(f"- {note}")
                if tools.notes:
                    print()
                print(
                    commands.markdown(
                        entries,
                        timeout=command_timeout,
                        slugs=tools.slugs is not None,
                        explicit=args.explicit,
                    ),
                    flush=True,
                )
                printed = True
    if not printed and not to_stdout and not report["rows"] and "commands" not in report:
        raise SystemExit(f"run.py: --only {args.only}: no rows selected")
    if printed:
        print(flush=True)  # a blank line before whatever ./run bench prints next
    if args.json is not None:
        text = json.dumps(report, indent=2, default=str)
        if to_stdout:
            print(text)
            return 0
        Path(args.json).write_text(text + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
