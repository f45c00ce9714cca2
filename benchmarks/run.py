"""The benchmark tables: ``./run bench [--quick] [--only FAMILY|FAMILY:SIZE,...]
[--repeat N] [--json [PATH]] [--table both|engine|commands] [--timeout S]
[--source generated|reference] [--engines playcall,omega] [--explicit-states N]
[--explicit-budget S] [--slugs PATH|auto] [--explicit] [--command-timeout S]``.

Two tables: the engine table (below) and then the commands table, the user's commands
as whole processes, side by side with slugs when ``--slugs`` is given (see
``benchmarks/commands.py``). ``--table engine|commands`` runs only one of them.

The engine table.

For every row (arbiter n = 4, 8, 16, 32; GenBuf n = 4, 8, 12, 16; AMBA n = 2, 3, 4; the
ISR demo playbook; scaled grid playbooks; team n = 2, 3, 4: the joint product of n ISR
UAVs under the team constraints, ``benchmarks/team.py``) and every engine (playcall and
omega, on the same GR1Spec in the same run), one fresh worker process builds the spec,
solves it, builds the strategy and reports its times and its peak resident memory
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
  medians of N runs and memory is the largest peak; a row's cells run in turn N times.
* with ``--slugs PATH|auto``: "playcall load" (the row's file to a GR1Spec, timed after
  one untimed load), "slugs" (``slugs FILE.slugsin``, a whole process, on the same spec:
  slugs' compiler on the row's ``.structuredslugs`` file, playcall's exporter for
  playbooks) and (load + realizability) / slugs with its ≤ 0.5 mark.

Rows whose ingredients are missing (the playbook compiler, the playcall engine) are
reported as skipped with the reason, not as failures.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

RESULT_MARK = "@@bench-result "
FAMILIES = ("arbiter", "genbuf", "amba", "isr", "harbor", "grid", "team")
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
    Row("harbor", "demo", {"path": "examples/harbor/playbook.yaml"}),
    _grid(4, 4, 4),
    _grid(8, 8, 8),
    _grid(10, 10, 32),
    _grid(12, 12, 16),
    _grid(16, 16, 32),
    *(Row("team", str(n), {"n": n}) for n in (2, 3, 4)),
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


GENERATED = ("arbiter", "genbuf", "amba")
PLAYBOOKS = ("isr", "harbor")


def reference_file(row: Row) -> Path:
    """The reference ``.structuredslugs`` file of an arbiter / genbuf / amba row."""
    name = f"{row.family}_{int(row.params['n'])}.structuredslugs"
    for folder in REFERENCE_DIRS:
        if (folder / name).exists():
            return folder / name
    raise Skip(f"no reference file {name}")


def spec_loader(row: Row, source: str) -> Callable[[], Any]:
    """What a user of the library calls to get the row's GR1Spec from its file (the
    untimed part, writing the file's text, is done here): ``load_slugs`` of the
    reference file, ``parse_structuredslugs`` of the generated spec's
    ``.structuredslugs`` text, or loading and compiling the playbook."""
    if row.family in GENERATED:
        from playcall.export.slugs_import import load_slugs, parse_structuredslugs

        n = int(row.params["n"])
        if source == "reference":
            path = reference_file(row)
            return lambda: load_slugs(path)
        from benchmarks.generators import generate
        from benchmarks.slugs_text import to_structuredslugs

        text = to_structuredslugs(generate(row.family, n))
        return lambda: parse_structuredslugs(text, f"{row.family}_{n}.structuredslugs")
    try:
        from playcall.playbook import load_playbook, parse_playbook
        from playcall.spec.compiler import compile_playbook
    except ImportError as exc:
        raise Skip(f"the playbook compiler is not available yet ({exc})") from None
    if row.family in PLAYBOOKS:
        path = ROOT / str(row.params["path"])
        if not path.exists():
            raise Skip(f"{row.params['path']} does not exist")
        return lambda: compile_playbook(load_playbook(path))
    if row.family == "team":  # n ISR UAVs under examples/isr/team.yaml's constraints
        from benchmarks.team import isr_team_spec

        size = int(row.params["n"])
        return lambda: isr_team_spec(size)
    if row.family == "grid":
        from benchmarks.generators import grid_playbook_yaml

        p = row.params
        text = grid_playbook_yaml(int(p["width"]), int(p["height"]), int(p["plays"]), p["seed"])
        return lambda: compile_playbook(parse_playbook(text, f"<grid {row.size}>"))
    raise ValueError(f"unknown family {row.family!r}")


def build_spec(row: Row, source: str) -> Any:
    """The row's GR1Spec."""
    return spec_loader(row, source)()


def _peak_mb() -> float:
    from benchmarks.engines import peak_rss_mb

    return peak_rss_mb()


def worker(request: dict[str, Any]) -> dict[str, Any]:
    """Measure one cell. Never raises: problems are reported in ``status``."""
    row = Row(request["family"], request["size"], request["params"])
    engine = request["engine"]
    if engine == "slugsin":  # write the row's .slugsin (a worker, so that the parent stays
        # small: a child's ru_maxrss starts from its parent's resident size at fork)
        compiler = request.get("compiler")
        made = prepare_slugsin(
            row,
            str(request.get("source", "generated")),
            Path(request["work"]),
            Path(compiler) if compiler else None,
        )
        return {k: str(v) if isinstance(v, Path) else v for k, v in made.items()}
    out: dict[str, Any] = {"row": row.label, "engine": engine}
    try:
        from benchmarks import engines

        load = spec_loader(row, request.get("source", "generated"))
        load()  # untimed: imports, parser tables, schemas (first-use costs of the process)
        t0 = time.perf_counter()
        spec = load()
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


SLUGS_TARGET = 0.5


def slugs_ratio(p: dict[str, Any], s: dict[str, Any]) -> tuple[float, str] | None:
    """(playcall load + realizability) / slugs, as ``(value, kind)``: ``"="`` exact,
    ``"<"`` an upper bound (slugs timed out), ``">"`` a lower bound (playcall did)."""
    if p.get("status") == "ok" and s.get("status") == "timeout":
        mine = float(p.get("spec_s") or 0.0) + float(p["realizability_s"])
        return (mine / float(s["wall_s"]), "<")
    if p.get("status") != "ok" or s.get("status") != "ok":
        return None
    mine = float(p.get("spec_s") or 0.0) + float(p["realizability_s"])
    theirs = float(s["realizability_s"])
    return (mine / theirs, "=") if theirs > 0 else None


def _slugs_ratio_text(r: tuple[float, str] | None) -> str:
    if r is None:
        return "–"
    value, kind = r
    text = f"{value:.2f}" if kind == "=" else f"{kind} {value:.2f}"
    return text + (" ✓" if value <= SLUGS_TARGET and kind != ">" else " ✗")


def markdown(table: list[dict[str, Any]]) -> str:
    with_slugs = any("slugs" in entry["cells"] for entry in table)
    head = (
        "| family | size | in/out | realizable | playcall realizability (s) "
        "| playcall strategy (s) | playcall explicit states | playcall peak (MB) "
        "| omega realizability (s) | omega strategy (s) | omega peak (MB) "
        "| realizability ratio | strategy ratio |"
    )
    columns = 13
    if with_slugs:
        head += (
            f" playcall load (s) | slugs (s) | (load + realizability) / slugs "
            f"(≤ {SLUGS_TARGET:g}) |"
        )
        columns += 3
    lines = [head, "|" + "---|" * columns]
    notes: dict[tuple[str, str], list[str]] = {}
    measured = met = 0
    for entry in table:
        row: Row = entry["row"]
        p, o = entry["cells"]["playcall"], entry["cells"]["omega"]
        sizes = next(
            (f"{c['inputs']}/{c['outputs']}" for c in (p, o) if "inputs" in c),
            "–",
        )
        states = p.get("explicit_states", "–") if p.get("status") == "ok" else _cell(p, "")
        fields = [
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
        if with_slugs:
            s = entry["cells"].get("slugs", {"status": "skipped"})
            r = slugs_ratio(p, s)
            if r is not None:
                measured += 1
                met += r[0] <= SLUGS_TARGET and r[1] != ">"
            fields += [_cell(p, "spec_s"), _cell(s, "realizability_s"), _slugs_ratio_text(r)]
        lines.append("| " + " | ".join(fields) + " |")
        for name, cell in entry["cells"].items():
            if cell.get("note"):
                notes.setdefault((name, cell["note"]), []).append(row.label)
    if with_slugs:
        lines += [
            "",
            f"(load + realizability) / slugs ≤ {SLUGS_TARGET:g} on {met} of {measured} rows.",
        ]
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
        help="both tables: also time slugs, a whole process on the same spec (the binary "
        "at PATH; 'auto': build it into .slugs/ with build-slugs.sh if missing)",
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


def prepare_slugsin(row: Row, source: str, work: Path, compiler: Path | None) -> dict[str, Any]:
    """The row's ``.slugsin`` for the slugs column (untimed): ``{"path": ..., "made_by":
    ...}`` or ``{"skip": reason}``. arbiter / genbuf / amba: the row's ``.structuredslugs``
    file (the reference file, or the generated spec's text) through slugs' compiler;
    playbooks: playcall's exporter on the compiled spec (``playcall spec --format
    slugsin``)."""
    from benchmarks.engines import write_slugsin

    target = work / (re.sub(r"[^\w.-]+", "_", row.label) + ".slugsin")
    try:
        structured: Path | None = None
        spec: Any = None
        if row.family in GENERATED:
            if source == "reference":
                structured = reference_file(row)
            else:
                from benchmarks.generators import generate
                from benchmarks.slugs_text import to_structuredslugs

                spec = generate(row.family, int(row.params["n"]))
                structured = target.with_suffix(".structuredslugs")
                structured.write_text(to_structuredslugs(spec), encoding="utf-8")
        if spec is None and (structured is None or compiler is None):
            spec = build_spec(row, source)
        made_by = write_slugsin(spec, target, structured=structured, compiler=compiler)
    except Skip as skip:
        return {"skip": str(skip)}
    except Exception as exc:  # reported in the row, the run goes on
        return {"skip": f"writing the .slugsin failed: {type(exc).__name__}: {exc}"}
    return {"path": target, "made_by": made_by}


def run_engine_table(
    args: argparse.Namespace, rows: list[Row], timeout: float, progress: bool
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Every row's cells, side by side: with ``--repeat N`` the row's cells (playcall,
    omega, slugs) run in turn N times, so that the tools share the machine's state."""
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
    slugs: Path | None = None
    compiler: Path | None = None
    if args.slugs is not None:
        from benchmarks import commands

        slugs = commands.resolve_slugs(args.slugs)
        tree = commands.slugs_tree_of(slugs)
        compiler = commands.Tools([], tree=tree).compiler
    table: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory(prefix="playcall-bench-engine-") as name:
        work = Path(name)
        if slugs is not None:
            from benchmarks.engines import SLUGS_WARM_UP, run_slugs

            tiny = work / "warm-up.slugsin"
            tiny.write_text(SLUGS_WARM_UP, encoding="utf-8")
            run_slugs(slugs, tiny, timeout)  # untimed: the binary into the file cache
        for row in rows:
            request = {
                "family": row.family,
                "size": row.size,
                "params": row.params,
                "source": args.source,
                "explicit_states": explicit,
                "explicit_budget_s": budget,
            }
            cells = _engine_row(
                row, request, engines_wanted, args.repeat, timeout, work, slugs, compiler
            )
            table.append({"row": row, "cells": cells})
            if progress:
                print(f"  done: {row.label}", file=sys.stderr, flush=True)
    options = {"explicit_states": explicit, "explicit_budget_s": budget}
    return table, options


def _slugsin_in_worker(
    request: dict[str, Any], work: Path, compiler: Path | None, timeout: float
) -> dict[str, Any]:
    """:func:`prepare_slugsin` in a worker process (see :func:`worker`)."""
    asked = {
        **request,
        "engine": "slugsin",
        "work": str(work),
        "compiler": str(compiler) if compiler else None,
    }
    command = [sys.executable, str(Path(__file__).resolve()), "--worker", json.dumps(asked)]
    try:
        done = subprocess.run(
            command, capture_output=True, text=True, timeout=timeout, cwd=ROOT, check=False
        )
    except subprocess.TimeoutExpired:
        return {"skip": f"writing the .slugsin took more than {timeout:g} s"}
    for line in reversed(done.stdout.splitlines()):
        if line.startswith(RESULT_MARK):
            made: dict[str, Any] = json.loads(line[len(RESULT_MARK) :])
            if "path" in made:
                made["path"] = Path(made["path"])
            return made
    tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
    return {"skip": f"writing the .slugsin failed: {tail}"}


def _engine_row(
    row: Row,
    request: dict[str, Any],
    wanted: list[str],
    repeat: int,
    timeout: float,
    work: Path,
    slugs: Path | None,
    compiler: Path | None,
) -> dict[str, dict[str, Any]]:
    """A row's cells (playcall, omega and, with ``slugs``, slugs), run in turn ``repeat``
    times; each cell is the aggregate of its runs."""
    from benchmarks.engines import run_slugs

    names = [*ENGINE_NAMES, *(["slugs"] if slugs is not None else [])]
    runs: dict[str, list[dict[str, Any]]] = {name: [] for name in names}
    cells: dict[str, dict[str, Any]] = {}
    for name in ENGINE_NAMES:
        if name not in wanted:
            cells[name] = {"status": "skipped", "note": "not requested (--engines)"}
    slugs_file: dict[str, Any] = {}
    if slugs is not None:
        slugs_file = _slugsin_in_worker(request, work, compiler, timeout)
        if "skip" in slugs_file:
            cells["slugs"] = {"status": "skipped", "note": slugs_file["skip"]}
    for _ in range(repeat):
        for name in names:
            if name in cells or (runs[name] and runs[name][-1].get("status") != "ok"):
                continue  # not asked for, or a timeout / skip that will not improve
            if name == "slugs":
                assert slugs is not None
                runs[name].append(run_slugs(slugs, slugs_file["path"], timeout))
            else:
                runs[name].append(run_cell({**request, "engine": name}, timeout))
    for name in names:
        if name not in cells:
            cells[name] = aggregate(runs[name])
    if "slugs" in cells and "made_by" in slugs_file:
        cells["slugs"]["slugsin"] = slugs_file["made_by"]
        cells["slugs"].setdefault("note", f"the .slugsin was written by {slugs_file['made_by']}")
    return cells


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
