"""The engine table of ``./run bench`` (``benchmarks/run.py``) with its slugs column: the
ratio and its ≤ 0.5 mark on fake cells, the ``.slugsin`` each row gives slugs, and real
runs (playcall's worker, slugs when it is built in ``.slugs/``)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks import commands, run  # noqa: E402
from benchmarks.engines import SLUGS_WARM_UP, run_slugs, write_slugsin  # noqa: E402
from benchmarks.rows import Row  # noqa: E402

from playcall.export.slugs_import import load_slugs  # noqa: E402
from playcall.synthesis import solve  # noqa: E402

SLUGS = commands.LOCAL_SLUGS
needs_slugs = pytest.mark.skipif(
    not SLUGS.exists(),
    reason=f"slugs is not built ({SLUGS} missing: sh build-slugs.sh .slugs, or --slugs auto)",
)


def _ok(realizability: float, **extra: Any) -> dict[str, Any]:
    return {"status": "ok", "realizable": True, "realizability_s": realizability, **extra}


def _entry(label: str, cells: dict[str, dict[str, Any]]) -> dict[str, Any]:
    family, size = label.split(" ", 1)
    return {"row": Row(family, size), "cells": cells}


FAKE = [
    _entry(
        "arbiter 16",
        {
            "playcall": _ok(0.2, spec_s=0.05, inputs=16, outputs=16, strategy_s=0.3),
            "omega": _ok(1.0, strategy_s=2.0),
            "slugs": _ok(1.0, wall_s=1.0),
        },
    ),
    _entry(
        "genbuf 12",
        {
            "playcall": _ok(0.6, spec_s=0.1),
            "omega": _ok(3.0),
            "slugs": _ok(1.0, wall_s=1.0, realizable=False),
        },
    ),
    _entry(
        "amba 4",
        {
            "playcall": _ok(2.0, spec_s=0.0),
            "omega": {"status": "timeout", "wall_s": 600.0},
            "slugs": {"status": "timeout", "wall_s": 100.0},
        },
    ),
    _entry(
        "isr demo",
        {
            "playcall": _ok(0.01, spec_s=0.01),
            "omega": _ok(0.02),
            "slugs": {"status": "skipped", "note": "no slugsin"},
        },
    ),
]


def test_slugs_ratio_counts_load_and_realizability_and_bounds_timeouts() -> None:
    p, s = FAKE[0]["cells"]["playcall"], FAKE[0]["cells"]["slugs"]
    assert run.slugs_ratio(p, s) == pytest.approx((0.25, "="))
    timed_out = FAKE[2]["cells"]
    assert run.slugs_ratio(timed_out["playcall"], timed_out["slugs"]) == pytest.approx((0.02, "<"))
    assert run.slugs_ratio(p, {"status": "skipped"}) is None
    assert run.slugs_ratio({"status": "timeout", "wall_s": 9.0}, s) is None


def test_markdown_has_the_slugs_columns_only_when_slugs_ran() -> None:
    text = run.markdown(FAKE)
    head = text.splitlines()[0]
    assert head.endswith(
        "| playcall load (s) | slugs (s) | (load + realizability) / slugs (≤ 0.5) |"
    )
    width = head.count("|")
    assert all(line.count("|") == width for line in text.splitlines()[1:5])
    assert "| 0.050 | 1.000 | 0.25 ✓ |" in text
    assert "| 0.100 | 1.000 | 0.70 ✗ |" in text  # over the target
    assert "| MISMATCH playcall=yes omega=yes slugs=no |" in text
    assert "| timeout | < 0.02 ✓ |" in text  # slugs timed out: an upper bound
    assert "| n/a | – |" in text
    assert "(load + realizability) / slugs ≤ 0.5 on 2 of 3 rows." in text
    plain = run.markdown(
        [{**e, "cells": {k: v for k, v in e["cells"].items() if k != "slugs"}} for e in FAKE]
    )
    assert "slugs" not in plain.splitlines()[0]


def test_rows_of_the_issue_are_in_the_engine_table() -> None:
    labels = [r.label for r in run.select_rows(False, "isr,harbor,grid:10x10/32,arbiter:16")]
    assert labels == ["arbiter 16", "isr demo", "harbor demo", "grid 10x10/32"]


def test_write_slugsin_exports_the_spec_playcall_solves(tmp_path: Path) -> None:
    spec = run.build_spec(Row("harbor", "demo", {"path": "examples/harbor/playbook.yaml"}), "")
    target = tmp_path / "harbor.slugsin"
    made_by = write_slugsin(spec, target, structured=None, compiler=None)
    assert made_by == "playcall's exporter"
    back = load_slugs(target)
    assert solve(back).realizable is solve(spec).realizable is True


def test_worker_times_the_load_of_the_rows_file() -> None:
    request = {"family": "arbiter", "size": "4", "params": {"n": 4}, "engine": "playcall"}
    cell = run.worker({**request, "source": "generated", "explicit_states": 0})
    assert cell["status"] == "ok" and cell["realizable"] is True
    assert cell["spec_s"] > 0 and (cell["inputs"], cell["outputs"]) == (4, 4)


# --- real slugs ------------------------------------------------------------------------------


@needs_slugs
def test_prepare_slugsin_gives_slugs_the_same_spec(tmp_path: Path) -> None:
    compiler = commands.Tools([], tree=commands.slugs_tree_of(SLUGS)).compiler
    for row, made_by in (
        (Row("arbiter", "4", {"n": 4}), "slugs' compiler"),
        (Row("isr", "demo", {"path": "examples/isr/playbook.yaml"}), "playcall's exporter"),
    ):
        prepared = run.prepare_slugsin(row, "generated", tmp_path, compiler)
        assert prepared.get("made_by") == made_by, prepared
        cell = run_slugs(SLUGS, prepared["path"], 60.0)
        assert cell["status"] == "ok" and cell["realizable"] is True
        assert cell["realizability_s"] == cell["wall_s"] > 0
    missing = run.prepare_slugsin(Row("isr", "demo", {"path": "nowhere.yaml"}), "", tmp_path, None)
    assert "nowhere.yaml" in missing["skip"]
    unrealizable = tmp_path / "no.slugsin"
    unrealizable.write_text("[INPUT]\nr\n\n[OUTPUT]\ng\n\n[SYS_TRANS]\n! g'\n\n[SYS_LIVENESS]\ng\n")
    assert run_slugs(SLUGS, unrealizable, 60.0)["realizable"] is False
    warm = tmp_path / "warm.slugsin"
    warm.write_text(SLUGS_WARM_UP)
    assert run_slugs(SLUGS, warm, 60.0)["realizable"] is True


@needs_slugs
def test_engine_table_with_slugs_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "bench.json"
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "benchmarks" / "run.py"),
            "--table",
            "engine",
            "--only",
            "arbiter:4,harbor",
            "--engines",
            "playcall",
            "--explicit-states",
            "0",
            "--repeat",
            "2",
            "--slugs",
            str(SLUGS),
            "--json",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    table = done.stdout
    assert "| (load + realizability) / slugs (≤ 0.5) |" in table.splitlines()[2]
    assert "| arbiter | 4 | 4/4 | yes |" in table and "| harbor | demo |" in table
    assert "MISMATCH" not in table
    assert re.search(r"\(load \+ realizability\) / slugs ≤ 0.5 on [0-2] of 2 rows\.", table)
    report = json.loads(out.read_text())
    for row in report["rows"]:
        slugs = row["cells"]["slugs"]
        assert slugs["status"] == "ok" and slugs["realizable"] is True and slugs["runs"] == 2
        assert row["cells"]["playcall"]["runs"] == 2
