"""The "commands" table of ``./run bench``: the user's commands, each a whole process.

One row per input FILE. Every cell is one command run as a subprocess and timed with the
wall clock (process start, imports, loading and compiling the file, the work, writing the
output, exit); the cells of a row run one after another, so the tools share the machine's
state, and with ``--repeat N`` the row is run N times in turn and each cell shows the
median. A cell past ``--command-timeout`` seconds (120) is killed and shows ``timeout``.

Cells (the playcall command is the ``playcall`` console script of this environment):

* "realizability": ``playcall check --realizability-only FILE`` (load, compile, decide
  realizability); ``n/a`` while ``playcall check`` has no such flag;
* "check": ``playcall check FILE`` (realizability, strategy, verification);
* "slugs" (with ``--slugs PATH``): ``slugs FILE.slugsin``, realizability only; its verdict
  is read from the ``RESULT:`` line and compared with playcall's;
* with ``--explicit``: "synth --explicit": ``playcall synth --explicit -o OUT.json FILE``
  (``n/a`` while synth has no such flag) and, with ``--slugs``, "slugs explicit":
  ``slugs --explicitStrategy --jsonOutput FILE.slugsin > OUT.json``.

Ratios (of medians of runs made side by side in this run):

* check / realizability: what the strategy and its verification cost on top of the
  answer (target: at most 2.0 on every row);
* realizability / slugs: playcall's realizability over slugs' (below 1: playcall faster);
* extraction slugs / playcall: (slugs explicit − slugs) / (synth --explicit −
  realizability): the explicit-strategy part of each tool (above 1: playcall faster);
* explicit slugs / playcall: the two explicit commands as whole processes (above 1:
  playcall faster).

A ratio with a timed-out side is a bound (``> x`` or ``< x``). playcall reads the row's
file as a user would (playbook YAML, ``.structuredslugs``, ``.slugsin``); slugs reads the
same specification as ``.slugsin``: ``playcall spec FILE --format slugsin`` for playbooks,
slugs' own structuredslugs compiler for ``.structuredslugs`` files (neither is timed).
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.rows import Row  # noqa: E402

COMMAND_FAMILIES = (
    "arbiter",
    "genbuf",
    "amba",
    "grid",
    "isr",
    "harbor",
    "moving_obstacle",
    "slugs-examples",
)
CELLS = ("realizability", "check", "synth_explicit", "slugs", "slugs_explicit")
CHECK_TARGET = 2.0
DEFAULT_TIMEOUT = 120.0
PREPARE_TIMEOUT = 600.0  # writing a row's files (playcall spec, slugs' compiler): not timed
BUILD_SCRIPTS = (
    ROOT.parent / "shared" / "anchors" / "build-slugs.sh",
    Path("/work/shared/anchors/build-slugs.sh"),
)
LOCAL_SLUGS = ROOT / ".slugs" / "slugs" / "src" / "slugs"
# the sections of plain GR(1) slugs input; anything else is one of slugs' extensions
PLAIN_SECTIONS = frozenset(
    {
        "INPUT",
        "OUTPUT",
        "ENV_INIT",
        "SYS_INIT",
        "ENV_TRANS",
        "SYS_TRANS",
        "ENV_LIVENESS",
        "SYS_LIVENESS",
    }
)
# slugs' extension sections and the option that reads them
EXTENSION_SECTIONS = {
    "OUTPUT_F": "--IROSfastslow",
    "OUTPUT_S": "--IROSfastslow",
    "OUTPUT_A": "--analyzeInterleaving",
    "OUTPUT_B": "--analyzeInterleaving",
    "OBSERVABLE_INPUT": "--computeIncompleteInformationEstimator",
    "UNOBSERVABLE_INPUT": "--computeIncompleteInformationEstimator",
    "CONTROLLABLE_INPUT": "--computeIncompleteInformationEstimator",
}
CORPUS_SUFFIXES = (".slugsin", ".structuredslugs", ".structureslugs")
CORPUS_TXT = re.compile(r"^(two_customer_waiter|unrealizable_waiter\d*)\.txt$")
VERDICT = re.compile(r"RESULT:\s*Specification is (realizable|unrealizable)\.")
VARIABLES = re.compile(r"variables: \d+ inputs? \((\d+) bits?\), \d+ outputs? \((\d+) bits?\)")
MOVING_OBSTACLE = ((8, 8, 0), (8, 8, 1))


# --- rows -------------------------------------------------------------------------------------


def _moving(x: int, y: int, glitches: int) -> Row:
    return Row("moving_obstacle", f"{x}x{y}/{glitches}", {"x": x, "y": y, "glitches": glitches})


def _corpus(relative: str) -> Row:
    return Row("slugs-examples", relative, {"path": relative})


def corpus_files(examples: Path) -> list[Path]:
    """slugs' example specifications: every ``.slugsin``, ``.structuredslugs`` and
    ``.structureslugs`` file under ``examples`` (the benchmark generators' folder aside),
    plus the waiter examples stored as ``.txt`` (slugsin text)."""
    found = []
    for path in sorted(examples.rglob("*")):
        if not path.is_file() or "benchmark_generators" in path.parts:
            continue
        if path.suffix in CORPUS_SUFFIXES or CORPUS_TXT.match(path.name):
            found.append(path)
    return found


def full_rows(examples: Path | None) -> list[Row]:
    rows = [
        *(Row("arbiter", str(n), {"n": n}) for n in (16, 32)),
        *(Row("genbuf", str(n), {"n": n}) for n in (12, 16)),
        *(Row("amba", str(n), {"n": n}) for n in (3, 4)),
        Row("grid", "10x10/32", {"width": 10, "height": 10, "plays": 32, "seed": 0}),
        Row("isr", "demo", {"path": "examples/isr/playbook.yaml"}),
        Row("harbor", "demo", {"path": "examples/harbor/playbook.yaml"}),
        *(_moving(*c) for c in MOVING_OBSTACLE),
    ]
    if examples is None:
        rows.append(Row("slugs-examples", "*", {}))
    else:
        rows += [_corpus(p.relative_to(examples).as_posix()) for p in corpus_files(examples)]
    return rows


def quick_rows() -> list[Row]:
    return [
        Row("isr", "demo", {"path": "examples/isr/playbook.yaml"}),
        Row("harbor", "demo", {"path": "examples/harbor/playbook.yaml"}),
        Row("arbiter", "16", {"n": 16}),
        _corpus("two_customer_waiter.txt"),
    ]


# --- tools ------------------------------------------------------------------------------------


@dataclass
class Tools:
    """The commands the table runs and what they support in this checkout."""

    playcall: list[str]
    realizability_only: bool = False
    synth_explicit: bool = False
    slugs: Path | None = None
    tree: Path | None = None  # slugs' source tree (examples/, tools/)
    notes: list[str] = field(default_factory=list)

    @property
    def compiler(self) -> Path | None:
        if self.tree is None:
            return None
        path = self.tree / "tools" / "StructuredSlugsParser" / "compiler.py"
        return path if path.exists() else None

    @property
    def examples(self) -> Path | None:
        if self.tree is None:
            return None
        path = self.tree / "examples"
        return path if path.is_dir() else None


def playcall_command() -> list[str]:
    """The user's ``playcall`` command: this environment's console script (or ``python -m
    playcall.cli`` where there is none)."""
    script = Path(sys.executable).parent / "playcall"
    if script.exists():
        return [str(script)]
    return [sys.executable, "-m", "playcall.cli"]


def has_option(help_text: str, option: str) -> bool:
    """Whether ``option`` (e.g. ``--explicit``) is an option in a ``--help`` text (and not
    only the prefix of a longer one)."""
    return re.search(rf"(?<![\w-]){re.escape(option)}(?![\w-])", help_text) is not None


def detect(playcall: list[str]) -> Tools:
    tools = Tools(playcall)
    for command, option, attribute in (
        ("check", "--realizability-only", "realizability_only"),
        ("synth", "--explicit", "synth_explicit"),
    ):
        done = subprocess.run(
            [*playcall, command, "--help"], capture_output=True, text=True, check=False
        )
        if done.returncode != 0:
            tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
            tools.notes.append(f"`playcall {command} --help` failed: {tail}")
        elif has_option(done.stdout, option):
            setattr(tools, attribute, True)
        else:
            tools.notes.append(f"`playcall {command}` has no `{option}` yet: its cells are n/a")
    return tools


def slugs_tree_of(binary: Path) -> Path | None:
    """The source tree around a slugs binary built in place (``TREE/src/slugs``)."""
    tree = binary.resolve().parent.parent
    return tree if (tree / "examples").is_dir() or (tree / "tools").is_dir() else None


def resolve_slugs(value: str) -> Path:
    """``--slugs PATH`` or ``--slugs auto`` (build slugs into ``.slugs/`` if missing)."""
    if value != "auto":
        path = Path(value).expanduser()
        if not (path.is_file() and os.access(path, os.X_OK)):
            raise SystemExit(f"run.py: --slugs {value}: not an executable file")
        return path.resolve()
    if LOCAL_SLUGS.exists():
        return LOCAL_SLUGS
    script = next((s for s in BUILD_SCRIPTS if s.exists()), None)
    if script is None:
        raise SystemExit("run.py: --slugs auto: build-slugs.sh not found; pass --slugs PATH")
    print(f"  building slugs with {script} (a few minutes)", file=sys.stderr, flush=True)
    done = subprocess.run(
        ["sh", str(script), str(ROOT / ".slugs")], capture_output=True, text=True, check=False
    )
    lines = done.stdout.strip().splitlines()
    path = Path(lines[-1]) if lines else LOCAL_SLUGS
    if done.returncode != 0 or not path.exists():
        tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise SystemExit(f"run.py: building slugs failed: {tail}")
    return path.resolve()


def make_tools(slugs: str | None) -> Tools:
    tools = detect(playcall_command())
    if slugs is not None:
        tools.slugs = resolve_slugs(slugs)
        tools.tree = slugs_tree_of(tools.slugs)
    if tools.tree is None and LOCAL_SLUGS.exists():
        tools.tree = slugs_tree_of(LOCAL_SLUGS)  # the corpus rows need only the examples
    return tools


# --- preparing a row's files --------------------------------------------------------------------


@dataclass
class Prepared:
    """A row's input files: ``file`` for playcall, ``slugsin`` for slugs."""

    file: Path | None = None
    slugsin: Path | None = None
    skip: str | None = None  # the row cannot run at all
    slugs_skip: str | None = None  # slugs cannot run on it
    notes: list[str] = field(default_factory=list)


def extension_sections(text: str) -> list[str]:
    """The sections of a slugs file that plain GR(1) does not have (``[OUTPUT_F]``,
    ``[OBSERVABLE_INPUT]``, ...), in order of appearance."""
    found: list[str] = []
    for match in re.finditer(r"^\s*\[([A-Za-z_]+)\]", text, re.MULTILINE):
        name = match.group(1).upper()
        if name not in PLAIN_SECTIONS and name not in found:
            found.append(name)
    return found


def corpus_reason(path: Path) -> str | None:
    """Why a corpus file is not plain GR(1) (None if it is)."""
    sections = extension_sections(path.read_text(encoding="utf-8", errors="replace"))
    if not sections:
        return None
    options = sorted({EXTENSION_SECTIONS.get(s, "") for s in sections} - {""})
    used = ", ".join(f"[{s}]" for s in sections)
    how = f" (slugs {' / '.join(options)})" if options else ""
    return f"not plain GR(1): uses {used}{how}"


def _error_line(text: str) -> str:
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    for line in lines:
        if "error" in line.lower():
            return line
    return lines[-1] if lines else "no output"


def compile_structuredslugs(compiler: Path, source: Path, target: Path) -> str | None:
    """slugs' structuredslugs → slugsin compiler; returns an error message or None."""
    with target.open("w", encoding="utf-8") as out:
        done = subprocess.run(
            [sys.executable, str(compiler), str(source)],
            stdout=out,
            stderr=subprocess.PIPE,
            text=True,
            timeout=PREPARE_TIMEOUT,
            check=False,
        )
    if done.returncode != 0 or target.stat().st_size == 0:
        return f"slugs' compiler failed: {_error_line(done.stderr)}"
    return None


def export_slugsin(playcall: list[str], source: Path, target: Path) -> str | None:
    """``playcall spec FILE --format slugsin -o X.slugsin``; an error message or None."""
    done = subprocess.run(
        [*playcall, "spec", str(source), "--format", "slugsin", "-o", str(target)],
        capture_output=True,
        text=True,
        timeout=PREPARE_TIMEOUT,
        check=False,
    )
    if done.returncode != 0 or not target.exists():
        return f"`playcall spec --format slugsin` failed: {_error_line(done.stderr)}"
    return None


def _slugsin_from_structured(tools: Tools, prepared: Prepared, source: Path, work: Path) -> None:
    if tools.slugs is None:
        return
    if tools.compiler is None:
        prepared.slugs_skip = "slugs' structuredslugs compiler not found"
        return
    target = work / f"{source.stem}.slugsin"
    prepared.slugs_skip = compile_structuredslugs(tools.compiler, source, target)
    if prepared.slugs_skip is None:
        prepared.slugsin = target


def _moving_obstacle_dir(tools: Tools, work: Path) -> Path | None:
    """Run slugs' moving-obstacle generator once (it writes all its configurations, as
    ``.structuredslugs`` and ``.slugsin``, into the current folder; about a second)."""
    folder = work / "moving_obstacle"
    if folder.is_dir():
        return folder
    if tools.examples is None:
        return None
    script = tools.examples / "benchmark_generators" / "moving_obstacle_evasion.py"
    if not script.exists():
        return None
    folder.mkdir()
    subprocess.run(
        [sys.executable, str(script)],
        cwd=folder,
        capture_output=True,
        text=True,
        timeout=PREPARE_TIMEOUT,
        check=False,
    )
    return folder


def prepare(row: Row, tools: Tools, work: Path) -> Prepared:
    """Write (or find) the row's file for playcall and its ``.slugsin`` for slugs."""
    out = Prepared()
    family, p = row.family, row.params
    if family in ("arbiter", "genbuf", "amba"):
        from benchmarks.generators import generate
        from benchmarks.slugs_text import to_structuredslugs

        out.file = work / f"{family}_{p['n']}.structuredslugs"
        out.file.write_text(to_structuredslugs(generate(family, int(p["n"]))), encoding="utf-8")
        _slugsin_from_structured(tools, out, out.file, work)
    elif family in ("grid", "isr", "harbor"):
        if family == "grid":
            from benchmarks.generators import grid_playbook_yaml

            text = grid_playbook_yaml(
                int(p["width"]), int(p["height"]), int(p["plays"]), int(p["seed"])
            )
            out.file = work / f"grid_{p['width']}x{p['height']}_{p['plays']}.yaml"
            out.file.write_text(text, encoding="utf-8")
        else:
            out.file = ROOT / str(p["path"])
            if not out.file.exists():
                out.skip = f"{p['path']} does not exist"
                return out
        if tools.slugs is not None:
            target = work / f"{family}_{row.size.replace('/', '_')}.slugsin"
            out.slugs_skip = export_slugsin(tools.playcall, out.file, target)
            if out.slugs_skip is None:
                out.slugsin = target
    elif family == "moving_obstacle":
        folder = _moving_obstacle_dir(tools, work)
        stem = f"moving_obstacle_{p['x']}x{p['y']}_{p['glitches']}glitches"
        if folder is None or not (folder / f"{stem}.structuredslugs").exists():
            out.skip = "slugs' moving_obstacle_evasion.py not found or failed (--slugs PATH)"
            return out
        out.file = folder / f"{stem}.structuredslugs"
        if tools.slugs is not None:
            out.slugsin = folder / f"{stem}.slugsin"
            if not out.slugsin.exists():
                out.slugsin, out.slugs_skip = None, "the generator wrote no .slugsin"
    elif family == "slugs-examples":
        _prepare_corpus(row, tools, work, out)
    else:
        raise ValueError(f"unknown family {family!r}")
    return out


def _prepare_corpus(row: Row, tools: Tools, work: Path, out: Prepared) -> None:
    if tools.examples is None or "path" not in row.params:
        out.skip = "slugs' examples not found: pass --slugs PATH or --slugs auto"
        return
    source = tools.examples / str(row.params["path"])
    if not source.exists():
        out.skip = f"{row.params['path']} is not in slugs' examples"
        return
    reason = corpus_reason(source)
    if reason is not None:
        out.skip = reason
        return
    if source.with_suffix(".cost").exists():
        out.notes.append(
            f"{source.stem}.cost (slugs --twoDimensionalCost) not used: plain GR(1) timed"
        )
    safe = row.size.replace("/", "__")
    if source.suffix == ".slugsin":
        out.file = source
        out.slugsin = source if tools.slugs is not None else None
    elif source.suffix == ".txt":  # slugsin text; playcall picks the format by suffix
        out.file = work / f"{Path(safe).stem}.slugsin"
        shutil.copyfile(source, out.file)
        out.slugsin = source if tools.slugs is not None else None
        out.notes.append("slugsin text: given to playcall as a .slugsin copy")
    else:  # .structuredslugs, or the misspelt .structureslugs
        out.file = source
        if source.suffix != ".structuredslugs":
            out.file = work / f"{Path(safe).stem}.structuredslugs"
            shutil.copyfile(source, out.file)
            out.notes.append(f"{source.suffix} file: given to playcall as .structuredslugs")
        _slugsin_from_structured(tools, out, source, work)


# --- measuring --------------------------------------------------------------------------------


def time_process(
    argv: Sequence[str],
    timeout: float,
    *,
    stdout_path: Path | None = None,
    cwd: Path | None = None,
) -> dict[str, Any]:
    """Run ``argv`` as a process; its wall clock from start to exit. On timeout the whole
    process group is killed. Returns ``status`` ``"done"`` (with ``rc``, ``stdout``,
    ``stderr``) or ``"timeout"``, and ``wall_s``.

    The process runs as on a user's install, with Python's bytecode cache: a
    ``PYTHONDONTWRITEBYTECODE`` of the benchmark's own environment is dropped (with it,
    every playcall process would compile its modules again, about 0.1 s; the untimed
    warm-up run writes the cache)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    sink: Any = stdout_path.open("wb") if stdout_path is not None else subprocess.PIPE
    try:
        started = time.perf_counter()
        process = subprocess.Popen(
            list(argv),
            stdout=sink,
            stderr=subprocess.PIPE,
            stdin=subprocess.DEVNULL,
            cwd=cwd,
            env=env,
            start_new_session=True,
        )
        try:
            out, err = process.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            with_group = getattr(os, "killpg", None)
            try:
                if with_group is not None:
                    with_group(process.pid, signal.SIGKILL)
                else:  # pragma: no cover
                    process.kill()
            except ProcessLookupError:
                pass
            process.communicate()
            return {"status": "timeout", "wall_s": time.perf_counter() - started}
        wall = time.perf_counter() - started
    finally:
        if stdout_path is not None:
            sink.close()
    return {
        "status": "done",
        "wall_s": wall,
        "rc": process.returncode,
        "stdout": (out or b"").decode("utf-8", "replace"),
        "stderr": (err or b"").decode("utf-8", "replace"),
    }


def slugs_verdict(stderr: str) -> bool | None:
    """slugs' verdict from its ``RESULT: Specification is (un)realizable.`` line."""
    found = VERDICT.findall(stderr)
    if not found:
        return None
    return bool(found[-1] == "realizable")


def interpret(tool: str, raw: dict[str, Any]) -> dict[str, Any]:
    """A cell from one run: ``status`` ok / timeout / rejected / error, ``realizable``,
    ``wall_s``, a ``note`` when something went wrong."""
    cell: dict[str, Any] = {"status": raw["status"], "wall_s": raw["wall_s"]}
    if raw["status"] == "timeout":
        return cell
    rc, stdout, stderr = raw["rc"], raw.get("stdout", ""), raw.get("stderr", "")
    cell["rc"] = rc
    if tool == "slugs":
        verdict = slugs_verdict(stderr)
        if rc == 0 and verdict is not None:
            return {**cell, "status": "ok", "realizable": verdict}
        return {**cell, "status": "error", "note": f"slugs exit {rc}: {_error_line(stderr)}"}
    if rc in (0, 1):  # playcall: 0 realizable, 1 unrealizable (or vacuous)
        vacuous = rc == 1 and "): VACUOUS" in stdout
        # a vacuous specification is realizable (slugs says so: it has no vacuity check);
        # playcall refuses to call it a controller, which the row's note says
        cell.update(status="ok", realizable=rc == 0 or vacuous)
        if vacuous:
            cell["note"] = "playcall: vacuous (the assumptions can be broken by the system)"
        bits = VARIABLES.search(stdout)
        if bits:
            cell["bits"] = f"{bits.group(1)}/{bits.group(2)}"
        return cell
    # 2: the input is invalid or over a limit; 3: an internal error
    status = "rejected" if rc == 2 else "error"
    return {**cell, "status": status, "note": f"playcall exit {rc}: {_error_line(stderr)}"}


def aggregate(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Median wall clock over the ok runs of one cell (the first run if none is ok)."""
    ok = [r for r in runs if r.get("status") == "ok"]
    if not ok:
        return dict(runs[0])
    out = dict(ok[0])
    out["wall_s"] = statistics.median(r["wall_s"] for r in ok)
    out["runs"] = len(ok)
    out["all_s"] = [round(r["wall_s"], 4) for r in ok]
    if len(ok) < len(runs):
        out["note"] = f"{len(runs) - len(ok)} of {len(runs)} runs failed"
    if len({r.get("realizable") for r in ok}) > 1:
        out["realizable"] = None
        out["note"] = "the verdict differs between runs"
    return out


def row_commands(
    tools: Tools, prepared: Prepared, work: Path, explicit: bool
) -> dict[str, tuple[list[str], Path | None] | str]:
    """The row's cells: each a command (and a file for its stdout) or why it is n/a."""
    cells: dict[str, tuple[list[str], Path | None] | str] = {}
    file = str(prepared.file)
    pc = tools.playcall
    cells["realizability"] = (
        ([*pc, "check", "--realizability-only", file], None)
        if tools.realizability_only
        else "no --realizability-only"
    )
    cells["check"] = ([*pc, "check", file], None)
    if explicit:
        cells["synth_explicit"] = (
            ([*pc, "synth", "--explicit", "-o", str(work / "playcall-out.json"), file], None)
            if tools.synth_explicit
            else "no synth --explicit"
        )
    if tools.slugs is not None:
        if prepared.slugsin is None:
            reason = prepared.slugs_skip or "no .slugsin"
            cells["slugs"] = reason
            if explicit:
                cells["slugs_explicit"] = reason
        else:
            slugs, slugsin = str(tools.slugs), str(prepared.slugsin)
            cells["slugs"] = ([slugs, slugsin], None)
            if explicit:
                cells["slugs_explicit"] = (
                    [slugs, "--explicitStrategy", "--jsonOutput", slugsin],
                    work / "slugs-out.json",
                )
    return cells


def measure_row(
    row: Row,
    tools: Tools,
    work: Path,
    *,
    repeat: int,
    timeout: float,
    explicit: bool,
    runner: Callable[..., dict[str, Any]] = time_process,
) -> dict[str, Any]:
    """Prepare the row's files and run its cells one after another, ``repeat`` times."""
    folder = work / re.sub(r"[^\w.-]+", "_", row.label)
    folder.mkdir(parents=True, exist_ok=True)
    try:
        prepared = prepare(row, tools, folder)
    except Exception as exc:  # a generator or a copy failed: reported in the row
        prepared = Prepared(skip=f"preparing the row failed: {type(exc).__name__}: {exc}")
    entry: dict[str, Any] = {
        "family": row.family,
        "size": row.size,
        "file": str(prepared.file) if prepared.file else None,
        "slugsin": str(prepared.slugsin) if prepared.slugsin else None,
        "notes": list(prepared.notes),
        "cells": {},
    }
    if prepared.skip is not None:
        entry["skip"] = prepared.skip
        return entry
    commands = row_commands(tools, prepared, folder, explicit)
    runs: dict[str, list[dict[str, Any]]] = {name: [] for name in commands}
    for _ in range(repeat):
        for name, command in commands.items():
            if isinstance(command, str):
                continue
            if runs[name] and runs[name][-1]["status"] != "ok":
                continue  # a timeout or a failure will not improve on repetition
            argv, stdout_path = command
            tool = "slugs" if name.startswith("slugs") else "playcall"
            runs[name].append(
                interpret(tool, runner(argv, timeout, stdout_path=stdout_path, cwd=folder))
            )
    for name, command in commands.items():
        if isinstance(command, str):
            entry["cells"][name] = {"status": "n/a", "note": command}
        else:
            entry["cells"][name] = aggregate(runs[name])
            entry["cells"][name]["command"] = " ".join(
                Path(a).name if i == 0 else a for i, a in enumerate(command[0])
            )
    return entry


# --- ratios and the table ---------------------------------------------------------------------

# A measured value: (seconds, is_lower_bound). A timed-out cell is at least its timeout.
Value = tuple[float, bool]


def value(cell: dict[str, Any] | None, timeout: float) -> Value | None:
    if not cell:
        return None
    if cell.get("status") == "ok" and isinstance(cell.get("wall_s"), int | float):
        return (float(cell["wall_s"]), False)
    if cell.get("status") == "timeout":
        return (timeout, True)
    return None


def difference(a: Value | None, b: Value | None) -> Value | None:
    """a − b; a bound when a is one (b must be exact); None when not positive."""
    if a is None or b is None or b[1]:
        return None
    d = a[0] - b[0]
    return (d, a[1]) if d > 0 else None


def ratio(a: Value | None, b: Value | None) -> tuple[float, str] | None:
    """a / b with its kind: ``"="`` exact, ``">"`` a lower bound, ``"<"`` an upper bound."""
    if a is None or b is None or b[0] <= 0 or (a[1] and b[1]):
        return None
    kind = ">" if a[1] else "<" if b[1] else "="
    return (a[0] / b[0], kind)


def format_ratio(r: tuple[float, str] | None, *, target: float | None = None) -> str:
    if r is None:
        return "–"
    number, kind = r
    text = f"{number:.2f}" if number < 100 else f"{number:.0f}"
    if kind != "=":
        text = f"{kind} {text}"
    if target is not None and number > target and kind != "<":
        text += " ✗"
    return text


def format_seconds(cell: dict[str, Any] | None) -> str:
    if not cell:
        return "–"
    status = cell.get("status")
    if status == "ok":
        s = float(cell["wall_s"])
        return f"{s:.2f}" if s < 100 else f"{s:.0f}"
    if status in ("rejected", "error") and isinstance(cell.get("rc"), int):
        return f"exit {cell['rc']}"
    return {"timeout": "timeout", "n/a": "n/a"}.get(str(status), "error")


def verdict_text(cells: dict[str, dict[str, Any]]) -> str:
    """The row's verdict: ``yes`` / ``no``, or ``MISMATCH`` with each tool's answer."""
    answers: dict[str, bool] = {}
    for name, cell in cells.items():
        if cell.get("status") == "ok" and cell.get("realizable") is not None:
            answers[name] = bool(cell["realizable"])
    if not answers:
        return "–"
    if len(set(answers.values())) > 1:
        playcall = {v for k, v in answers.items() if not k.startswith("slugs")}
        slugs = {v for k, v in answers.items() if k.startswith("slugs")}
        if len(playcall) == 1 and len(slugs) == 1:
            return f"MISMATCH playcall={_yn(playcall.pop())} slugs={_yn(slugs.pop())}"
        return "MISMATCH " + " ".join(f"{k}={_yn(v)}" for k, v in answers.items())
    return _yn(next(iter(answers.values())))


def _yn(b: bool) -> str:
    return "yes" if b else "no"


def row_ratios(entry: dict[str, Any], timeout: float) -> dict[str, tuple[float, str] | None]:
    cells = entry.get("cells", {})
    v = {name: value(cells.get(name), timeout) for name in CELLS}
    realizable = all(
        cells.get(n, {}).get("realizable") is not False for n in ("slugs", "synth_explicit")
    )
    out = {
        "check_over_realizability": ratio(v["check"], v["realizability"]),
        "realizability_over_slugs": ratio(v["realizability"], v["slugs"]),
        "extraction_slugs_over_playcall": None,
        "explicit_slugs_over_playcall": None,
    }
    if realizable:  # an unrealizable spec has nothing to extract
        out["extraction_slugs_over_playcall"] = ratio(
            difference(v["slugs_explicit"], v["slugs"]),
            difference(v["synth_explicit"], v["realizability"]),
        )
        out["explicit_slugs_over_playcall"] = ratio(v["slugs_explicit"], v["synth_explicit"])
    return out


def _escape(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def short_paths(text: str) -> str:
    """Error lines without the checkout's and the temporary folder's prefixes."""
    text = text.replace(f"{ROOT}{os.sep}", "")
    temp = re.escape(str(Path(tempfile.gettempdir()) / "playcall-bench-"))
    return re.sub(temp + r"[^/\\\s]+[/\\][^/\\\s]+[/\\]", "", text)


def markdown(
    entries: Iterable[dict[str, Any]], *, timeout: float, slugs: bool, explicit: bool
) -> str:
    """The commands table, with footnotes for the cells that did not run to the end."""
    columns = [
        "family",
        "row",
        "in/out bits",
        "realizable",
        "realizability (s)",
        "check (s)",
        f"check / realizability (≤ {CHECK_TARGET:g})",
    ]
    if slugs:
        columns += ["slugs (s)", "realizability / slugs"]
    if explicit:
        columns += ["synth --explicit (s)"]
        if slugs:
            columns += [
                "slugs explicit (s)",
                "extraction slugs / playcall",
                "explicit slugs / playcall",
            ]
    columns.append("notes")
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    footnotes: dict[str, int] = {}
    checked = met = 0

    def footnote(text: str) -> str:
        if text not in footnotes:
            footnotes[text] = len(footnotes) + 1
        return f"[{footnotes[text]}]"

    for entry in entries:
        cells: dict[str, dict[str, Any]] = entry.get("cells", {})
        notes = list(entry.get("notes", []))
        if entry.get("skip"):
            blank = ["n/a"] * (len(columns) - 3)
            lines.append(
                "| "
                + " | ".join(
                    [entry["family"], _escape(entry["size"]), *blank, _escape(entry["skip"])]
                )
                + " |"
            )
            continue
        for name in CELLS:
            cell = cells.get(name)
            if cell and cell.get("note") and cell.get("status") != "n/a":
                notes.append(f"{name.replace('_', ' ')}: {footnote(cell['note'])}")
            elif cell and cell.get("status") == "timeout":
                notes.append(f"{name.replace('_', ' ')}: timeout after {timeout:g} s")
        ratios = row_ratios(entry, timeout)
        r = ratios["check_over_realizability"]
        if r is not None:
            checked += 1
            met += r[0] <= CHECK_TARGET and r[1] != ">"
        bits = next((c["bits"] for c in cells.values() if c.get("bits")), "–")
        row = [
            entry["family"],
            _escape(entry["size"]),
            bits,
            verdict_text(cells),
            format_seconds(cells.get("realizability")),
            format_seconds(cells.get("check")),
            format_ratio(r, target=CHECK_TARGET),
        ]
        if slugs:
            row += [
                format_seconds(cells.get("slugs")),
                format_ratio(ratios["realizability_over_slugs"]),
            ]
        if explicit:
            row += [format_seconds(cells.get("synth_explicit"))]
            if slugs:
                row += [
                    format_seconds(cells.get("slugs_explicit")),
                    format_ratio(ratios["extraction_slugs_over_playcall"]),
                    format_ratio(ratios["explicit_slugs_over_playcall"]),
                ]
        row.append(_escape("; ".join(notes)) if notes else "")
        lines.append("| " + " | ".join(row) + " |")
    lines.append("")
    if checked:
        lines.append(f"check / realizability ≤ {CHECK_TARGET:g} on {met} of {checked} rows.")
    else:
        lines.append(f"check / realizability (target ≤ {CHECK_TARGET:g}): no row measured.")
    if footnotes:
        lines += ["", "Notes:"]
        lines += [f"- [{n}] {_escape(short_paths(text))}" for text, n in footnotes.items()]
    return "\n".join(lines)


def warm_up(tools: Tools, work: Path, timeout: float) -> None:
    """Run each tool once on a two-variable spec, untimed, so that the first row does not
    pay for the cold file cache (the interpreter, dd, CUDD, slugs' binary)."""
    tiny = work / "warm-up.slugsin"
    tiny.write_text(
        "[INPUT]\nr\n\n[OUTPUT]\ng\n\n[SYS_TRANS]\n| ! r' g'\n\n[SYS_LIVENESS]\ng\n",
        encoding="utf-8",
    )
    time_process([*tools.playcall, "check", str(tiny)], timeout)
    if tools.slugs is not None:
        time_process([str(tools.slugs), str(tiny)], timeout)


def run_table(
    rows: Sequence[Row],
    tools: Tools,
    *,
    repeat: int = 1,
    timeout: float = DEFAULT_TIMEOUT,
    explicit: bool = False,
    progress: bool = True,
) -> list[dict[str, Any]]:
    entries = []
    with tempfile.TemporaryDirectory(prefix="playcall-bench-") as name:
        work = Path(name)
        warm_up(tools, work, timeout)
        for row in rows:
            entries.append(
                measure_row(row, tools, work, repeat=repeat, timeout=timeout, explicit=explicit)
            )
            if progress:
                print(f"  done: {row.label} (commands)", file=sys.stderr, flush=True)
    return entries
