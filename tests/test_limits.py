"""Bounded input (docs/playbook.md, Limits) and the right exit codes, through the real CLI.

Every limit is exercised by running ``playcall`` as a process on a file just past it:
exit code 2, a message that names the file (and line) and the limit, no traceback, and
an answer within a few seconds (generous for a busy machine; before the limits a 50 MB
file took minutes and a FIFO or /dev/zero never returned). Files just within a limit
still load. Unreadable inputs that used to exit 3 (a controller or scenario that is not
UTF-8, a 5000-digit integer) exit 2, and an output path that cannot be written is
refused before any synthesis, leaving no file behind. The console's draft check is
tested on the real app: the same limits, and a CPU budget that stops a long check.
"""

from __future__ import annotations

import json
import math
import os
import random
import stat
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import psutil
import pytest
from starlette.testclient import TestClient

from playcall.errors import InputError
from playcall.limits import (
    MAX_FORMULA_DEPTH,
    MAX_INT_DIGITS,
    MAX_POLYGON_VERTICES,
    MAX_REGIONS,
    MAX_YAML_BYTES,
    read_text,
)
from playcall.playbook import geometry
from tests.conftest import ROOT

ISR = ROOT / "examples" / "isr" / "playbook.yaml"
SCENARIO = ROOT / "examples" / "isr" / "scenarios" / "fig4-track-then-refuel.yaml"
UNREALIZABLE = ROOT / "tests" / "playbooks" / "unrealizable" / "far-mission-sensor.yaml"
QUICK = 8.0  # seconds: a refusal takes about one (the interpreter's start), here or busy
LONG_INT = "1" * 5000


def playcall(*args: str | Path, cwd: Path | None = None) -> tuple[int, str, float]:
    """Run ``playcall ARGS``: exit code, stderr + stdout, seconds."""
    started = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "playcall.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        cwd=cwd,
    )
    return done.returncode, done.stderr + done.stdout, time.perf_counter() - started


def refused(*args: str | Path, contains: tuple[str, ...] = ()) -> str:
    """Assert that ``playcall ARGS`` exits 2 quickly with a clean message."""
    code, output, seconds = playcall(*args)
    assert code == 2, output
    assert "Traceback" not in output and "internal error" not in output, output
    assert seconds < QUICK, f"{seconds:.1f} s: {output}"
    for text in contains:
        assert text in output, output
    return output


def line_of(text: str) -> int:
    """The line of the ISR playbook that starts with ``text``."""
    lines = ISR.read_text(encoding="utf-8").splitlines()
    return next(i for i, line in enumerate(lines, 1) if line.startswith(text))


def isr_with(old: str, new: str) -> str:
    text = ISR.read_text(encoding="utf-8")
    assert text.count(old) == 1, old
    return text.replace(old, new)


def many_regions(count: int) -> str:
    regions = "".join(f"  R{i}: {{}}\n" for i in range(count))
    return (
        "playbook: big\nvehicles: [v1]\nhub: R0\nregions:\n" + regions + "behaviors:\n"
        "  B: {task: LoiterTask}\nsensors:\n  Fuel: {kind: health}\nplays:\n"
        "  P: {behavior_1: B, region_1: R1, health: [Fuel]}\n"
    )


@pytest.fixture(scope="module")
def controller(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("controller") / "isr.json"
    code, output, _ = playcall("synth", ISR, "-o", path)
    assert code == 0, output
    return path


# --- the kind and size of a file -------------------------------------------------------


def test_a_50_mb_playbook_is_refused_at_once(tmp_path: Path) -> None:
    path = tmp_path / "big.yaml"
    with path.open("wb") as out:  # a real file: the playbook, then 50 MB of comment
        out.write(ISR.read_bytes() + b"# ")
        block = b"x" * (1 << 20)
        for _ in range(50):
            out.write(block)
    refused(
        "spec",
        path,
        contains=(
            f"{path}: error: the playbook file",
            "50.0 MiB",
            "larger than 256 KiB",
            "docs/playbook.md, Limits",
        ),
    )


def test_a_file_just_within_the_limit_is_read(tmp_path: Path) -> None:
    text = ISR.read_text(encoding="utf-8")
    path = tmp_path / "padded.yaml"
    path.write_text(text + "#" * (MAX_YAML_BYTES - len(text.encode()) - 1) + "\n")
    assert path.stat().st_size == MAX_YAML_BYTES
    code, output, _ = playcall("spec", path)
    assert code == 0, output
    with path.open("a") as out:
        out.write("#")
    refused("spec", path, contains=("larger than 256 KiB",))


def test_limits_of_the_reader_itself(tmp_path: Path) -> None:
    path = tmp_path / "f.yaml"
    path.write_bytes(b"0123456789")
    assert read_text(path, "playbook", 10) == "0123456789"
    with pytest.raises(InputError) as info:
        read_text(path, "playbook", 9)
    (d,) = info.value.diagnostics
    assert d.code == "file-too-large" and "10 bytes, larger than 9 bytes" in d.message
    path.write_bytes(b"\xef\xbb\xbfok\n\xff\n")  # a BOM is dropped; 0xff on line 2
    with pytest.raises(InputError) as info:
        read_text(path, "scenario", 100)
    (d,) = info.value.diagnostics
    assert (d.code, d.location.line, d.location.column) == ("file-unreadable", 2, 1)


@pytest.mark.parametrize(
    ("command", "what"),
    [
        (("spec", "{}"), "playbook"),
        (("check", "{}.slugsin"), "slugs"),
        (("verify", "{}"), "controller"),
        (("simulate", str(ISR), "{}"), "scenario"),
        (("status", "--fleet", "{}"), "fleet"),
    ],
    ids=["playbook", "slugs", "controller", "scenario", "fleet"],
)
def test_a_fifo_is_refused_before_reading(
    tmp_path: Path, command: tuple[str, ...], what: str
) -> None:
    fifo = tmp_path / "pipe"
    if command[-1].endswith(".slugsin"):
        fifo = tmp_path / "pipe.slugsin"
    os.mkfifo(fifo)  # nobody writes: reading it would block forever
    args = [part.replace("{}.slugsin", str(fifo)).replace("{}", str(fifo)) for part in command]
    refused(
        *args,
        contains=(f"the {what} file {fifo} is a FIFO (named pipe), not a regular file", "fix: "),
    )
    assert stat.S_ISFIFO(fifo.stat().st_mode)


def test_dev_zero_is_refused() -> None:
    for args in (("spec", "/dev/zero"), ("verify", "/dev/zero")):
        refused(*args, contains=("/dev/zero is a character device, not a regular file",))


def test_large_files_of_every_kind(tmp_path: Path, controller: Path) -> None:
    big = tmp_path / "big"
    big.mkdir()
    sparse = {
        "fleet.yaml": 300 << 10,
        "scenario.yaml": 300 << 10,
        "x.slugsin": 20 << 20,
        "controller.json": 300 << 20,
    }
    for name, size in sparse.items():
        with (big / name).open("wb") as out:
            out.truncate(size)  # the size is checked before a byte is read
    refused("status", "--fleet", big / "fleet.yaml", contains=("the fleet file", "256 KiB"))
    refused("simulate", ISR, big / "scenario.yaml", contains=("the scenario file", "256 KiB"))
    refused("check", big / "x.slugsin", contains=("the slugs file", "larger than 16 MiB"))
    refused(
        "verify",
        big / "controller.json",
        contains=("the controller file", "300 MiB, larger than 256 MiB"),
    )


# --- counts inside a playbook ----------------------------------------------------------


def test_regions(tmp_path: Path) -> None:
    path = tmp_path / "many.yaml"
    path.write_text(many_regions(MAX_REGIONS + 1))
    refused(
        "spec",
        path,
        contains=(
            f"{path}:4:1: error [regions]: the playbook declares "
            f"{MAX_REGIONS + 1} regions; playcall reads at most "
            f"{MAX_REGIONS}",
            "Limits",
            "fix: ",
        ),
    )
    path.write_text(many_regions(MAX_REGIONS))
    code, output, _ = playcall("spec", path)
    assert code == 0, output


def test_polygon_corners(tmp_path: Path) -> None:
    def circle(n: int) -> str:
        points = (
            f"[{10 + 5 * math.cos(2 * math.pi * i / n):.6f}, "
            f"{6 + 5 * math.sin(2 * math.pi * i / n):.6f}]"
            for i in range(n)
        )
        return "[" + ", ".join(points) + "]"

    forest = "R_F:  {polygon: [[13, 6], [19, 6], [19, 11], [13, 11]]"
    path = tmp_path / "round.yaml"
    path.write_text(isr_with(forest, "R_F:  {polygon: " + circle(MAX_POLYGON_VERTICES + 1)))
    refused(
        "spec",
        path,
        contains=(
            "[regions.R_F.polygon]",
            f"{MAX_POLYGON_VERTICES + 1} corners; playcall reads at most {MAX_POLYGON_VERTICES}",
        ),
    )
    path.write_text(isr_with(forest, "R_F:  {polygon: " + circle(2000)))
    code, output, _ = playcall("spec", path)
    assert code == 0, output


def test_formula_depth(tmp_path: Path) -> None:
    path = tmp_path / "deep.yaml"
    depth = MAX_FORMULA_DEPTH - 3  # G, F and the proposition make 3 levels
    path.write_text(isr_with("guarantees: []", f'guarantees: ["G F ({"!" * (depth + 1)}R_o)"]'))
    refused(
        "spec",
        path,
        contains=(
            "error [guarantees[0]]: guarantee 1 does not parse: the "
            f"formula nests operators more than {MAX_FORMULA_DEPTH} "
            "deep",
        ),
    )
    # one level less goes through everything (spec, synthesis, verification, code)
    path.write_text(isr_with("guarantees: []", f'guarantees: ["G F ({"!" * depth}R_o)"]'))
    out = tmp_path / "deep.json"
    for args in (
        ("check", path),
        ("synth", path, "-o", out),
        ("verify", out, path),
        ("codegen", out, "--lang", "c", "--mode", "bdd", "-o", tmp_path / "c"),
    ):
        code, output, _ = playcall(*args)
        assert code == 0, output


def test_a_5000_digit_integer_exits_2_not_3(tmp_path: Path, controller: Path) -> None:
    path = tmp_path / "int.yaml"
    path.write_text(isr_with("guarantees: []", f'guarantees: ["x = {LONG_INT}"]'))
    where = f"{path}:{line_of('guarantees:')}:19: error"
    refused(
        "spec",
        path,
        contains=(where, "an integer with 5000 digits", f"at most {MAX_INT_DIGITS} digits"),
    )
    path.write_text(isr_with("[0, 0], [20, 0]", f"[0, 0], [{LONG_INT}, 0]"))
    refused("spec", path, contains=(f"{path}:{line_of('  R_o:')}:", "an integer with 5000 digits"))
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(f"steps: 5\nevents:\n  - {{at: {LONG_INT}, call: TrackTargetBC}}\n")
    refused("simulate", ISR, scenario, contains=(f"{scenario}:3:10: error",))
    data = json.loads(controller.read_text())
    data["symbolic"]["winning"] = int("9" * 120)
    bad = tmp_path / "int.json"
    bad.write_text(json.dumps(data))
    refused("verify", bad, contains=("an integer with 120 digits",))
    slugs = tmp_path / "int.structuredslugs"
    slugs.write_text(f"[INPUT]\nx:0...3\n[OUTPUT]\ny\n[SYS_TRANS]\nx = {LONG_INT}\n")
    refused("check", slugs, contains=(f"{slugs}:6:5: error [SYS_TRANS]: a number of 5000 digits",))


def test_slugs_nesting_and_memory_references(tmp_path: Path) -> None:
    head = "[INPUT]\na\n[OUTPUT]\nb\n[SYS_TRANS]\n"
    path = tmp_path / "deep.slugsin"
    path.write_text(head + "! " * 100_000 + "b'\n")
    refused("check", path, contains=("more than 100 deep",))
    # a chain of 5000 conjuncts is flat (one And): fine, and parsed without recursion
    path.write_text(head + "& b' " * 5000 + "a\n")
    code, output, _ = playcall("check", path)
    assert code in (0, 1) and "limit" not in output, output
    # each '? i' doubles the formula: 2^40 copies of 'a' from a 300-character line
    doubling = " ".join(f"& ? {i} ? {i}" for i in range(40))
    path.write_text(head + f"$ 41 a {doubling}\n")
    refused("check", path, contains=("more than 1,000,000 operators and variables",))


def test_scenario_steps(tmp_path: Path) -> None:
    path = tmp_path / "long.yaml"
    path.write_text("steps: 100001\nevents: []\n")
    refused("simulate", ISR, path, contains=("steps: 100001 is more than 100000",))


# --- not UTF-8: exit 2 with the file and a fix ------------------------------------------


def test_controller_and_scenario_not_utf8(tmp_path: Path, controller: Path) -> None:
    bad = tmp_path / "latin1.json"
    bad.write_bytes(controller.read_bytes().replace(b'"format"', b'"f\xe9rmat"', 1))
    message = f"{bad}:1:4: error: the controller file is not UTF-8 text (byte 3: 0xe9)"
    for args in (
        ("verify", bad),
        ("codegen", bad, "--lang", "c", "-o", tmp_path / "c"),
        ("simulate", bad, SCENARIO),
    ):
        refused(*args, contains=(message, "fix: regenerate it with `playcall synth`"))
    scenario = tmp_path / "latin1.yaml"
    scenario.write_bytes(b"title: caf\xe9\nsteps: 3\n")
    refused(
        "simulate",
        ISR,
        scenario,
        contains=(
            f"{scenario}:1:11: error: the scenario file is not UTF-8",
            "fix: save the file as UTF-8",
        ),
    )
    fleet = tmp_path / "fleet.yaml"
    fleet.write_text(
        'fleet: t\nkey: "0123456789abcdef0123"\nvehicles:\n'
        f"  uav-1: {{controller: {bad}, start: [5, 6]}}\n"
    )
    refused("fleet", fleet, "--duration", "1", contains=(message,))


# --- output paths: checked before the synthesis, never half written -------------------


def test_output_paths_are_checked_first(tmp_path: Path, controller: Path) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    under = blocker / "x"
    cases = [
        # an unrealizable playbook: checked after the synthesis it would exit 1, not 2
        ("synth", UNREALIZABLE, "-o", under / "x.json"),
        ("synth", ISR, "-o", tmp_path / "ok.json", "--dot", under / "x.dot"),
        ("explain", UNREALIZABLE, "--output", under),
        ("spec", ISR, "-o", under / "spec.txt"),
        ("codegen", controller, "--lang", "c", "-o", under),
        ("simulate", ISR, SCENARIO, "--output", under),
    ]
    for args in cases:
        refused(*args, contains=(f"cannot create the folder {blocker}", "is a file", "fix: "))
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    refused("spec", ISR, "-o", fifo, contains=("is not a regular file",))
    assert stat.S_ISFIFO(fifo.stat().st_mode)  # not replaced by a regular file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file", "fifo"]  # nothing else
    code, output, _ = playcall("synth", ISR, "-o", tmp_path / "new" / "dir" / "isr.json")
    assert code == 0, output  # missing folders are still created
    assert [p.name for p in (tmp_path / "new" / "dir").iterdir()] == ["isr.json"]


# --- the spatial index of the map gives what comparing every pair gave ------------------


def test_near_pairs_find_every_pair_that_touches() -> None:
    rnd = random.Random(5)
    for _ in range(40):
        shapes = []
        for i in range(rnd.randint(2, 30)):
            if rnd.random() < 0.5:  # a grid of squares with tiny gaps and overlaps
                x, y = (i % 5) * 10, (i // 5) * 10
                w = 10 + rnd.choice([0, 0, 1e-9, -1e-9, 1e-5, -0.5, 0.5])
                points = [(x, y), (x + w, y), (x + w, y + 10), (x, y + 10)]
            else:
                cx, cy, r, k = rnd.uniform(0, 50), rnd.uniform(0, 50), rnd.uniform(1, 9), 7
                points = [
                    (cx + r * math.cos(2 * math.pi * j / k), cy + r * math.sin(2 * math.pi * j / k))
                    for j in range(k)
                ]
            shapes.append(geometry.Polygon(points))
        tol = rnd.choice([1e-6 * 50, 0.01, 1.0])
        touching = {
            (i, j)
            for i in range(len(shapes))
            for j in range(i + 1, len(shapes))
            if geometry._overlap_area(shapes[i], shapes[j], tol) > 0
            or geometry._shared_length(shapes[i], shapes[j], tol) > 0
        }
        near = geometry._near_pairs(shapes, tol)
        assert near == sorted(near) and touching <= set(near)


# --- the console's draft check, on the real app ---------------------------------------


@pytest.fixture(scope="module")
def client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    from tests.test_console_helpers import start

    backend, console = start(
        tmp_path_factory.mktemp("console"), allowed_hosts=["127.0.0.1", "localhost"]
    )
    try:
        with TestClient(console.app, base_url="http://127.0.0.1") as client:
            yield client
    finally:
        backend.close()


def check_draft(client: TestClient, text: str) -> tuple[int, dict[str, object], float]:
    started = time.perf_counter()
    response = client.post("/api/playbooks/check", json={"yaml": text})
    return response.status_code, response.json(), time.perf_counter() - started


def test_draft_limits(client: TestClient) -> None:
    status, body, seconds = check_draft(client, "# " + "x" * (MAX_YAML_BYTES - 1) + "\n")
    assert status == 400 and seconds < QUICK
    assert "larger than 256 KiB, the limit for a playbook" in str(body["error"])
    status, body, seconds = check_draft(client, many_regions(MAX_REGIONS + 1))
    assert status == 400 and seconds < QUICK, body
    (diagnostic,) = body["diagnostics"]  # type: ignore[misc]
    assert diagnostic["code"] == "limit-exceeded"
    assert f"declares {MAX_REGIONS + 1} regions" in diagnostic["message"]
    assert diagnostic["location"]["line"] == 4
    status, body, _ = check_draft(client, UNREALIZABLE.read_text(encoding="utf-8"))
    assert status == 200 and body["realizable"] is False


def test_a_draft_over_its_cpu_budget_is_stopped(
    client: TestClient, monkeypatch: pytest.MonkeyPatch
) -> None:
    from benchmarks.generators import grid_playbook_yaml

    from playcall.console import design

    monkeypatch.setattr(design, "DRAFT_CPU_SECONDS", 1.0)  # this grid's check needs about 6 s
    before = {p.pid for p in psutil.Process().children(recursive=True)}
    status, body, seconds = check_draft(client, grid_playbook_yaml(20, 20, 48, seed=0))
    assert status == 400, body
    assert "too large to check here: its check used more than 1 s of CPU time" in str(body["error"])
    assert seconds < 15
    after = {p.pid for p in psutil.Process().children(recursive=True)}
    assert after <= before  # the worker is gone
    monkeypatch.setattr(design, "DRAFT_CPU_SECONDS", 100.0)
    monkeypatch.setattr(design, "DRAFT_WALL_SECONDS", 0.5)  # and a deadline on the clock
    status, body, _ = check_draft(client, grid_playbook_yaml(20, 20, 48, seed=0))
    assert status == 400 and "its check took more than 0.5 s" in str(body["error"]), body
