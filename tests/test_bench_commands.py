"""The commands table of ``./run bench`` (``benchmarks/commands.py``): the row builders, the
parsing of slugs' verdict, the ratios and the table on fake measurements, and real cells
(playcall on the ISR playbook; slugs on a small file when it is built in ``.slugs/``)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks import commands  # noqa: E402
from benchmarks.commands import (  # noqa: E402
    Prepared,
    Tools,
    aggregate,
    corpus_reason,
    difference,
    extension_sections,
    format_ratio,
    format_seconds,
    has_option,
    interpret,
    markdown,
    measure_row,
    prepare,
    ratio,
    row_ratios,
    slugs_verdict,
    time_process,
    verdict_text,
)
from benchmarks.generators import arbiter  # noqa: E402
from benchmarks.rows import Row, select  # noqa: E402

from playcall.pipeline import load_spec  # noqa: E402

SLUGS = commands.LOCAL_SLUGS
TREE = SLUGS.parent.parent
needs_slugs = pytest.mark.skipif(
    not SLUGS.exists(),
    reason=f"slugs is not built ({SLUGS} missing: sh build-slugs.sh .slugs, or --slugs auto)",
)
TINY_SLUGSIN = "[INPUT]\nr\n\n[OUTPUT]\ng\n\n[SYS_TRANS]\n| ! r' g'\n\n[SYS_LIVENESS]\ng\n"


def _tools(**kwargs: Any) -> Tools:
    return Tools(commands.playcall_command(), **kwargs)


# --- the rows' files --------------------------------------------------------------------------


def test_grid_row_writes_a_loadable_playbook(tmp_path: Path) -> None:
    row = Row("grid", "4x4/4", {"width": 4, "height": 4, "plays": 4, "seed": 0})
    prepared = prepare(row, _tools(), tmp_path)
    assert prepared.skip is None and prepared.file is not None
    assert prepared.file.suffix == ".yaml" and prepared.slugsin is None  # no slugs: no slugsin
    loaded = load_spec(prepared.file)
    assert loaded.playbook is not None and loaded.spec.inputs


def test_generated_row_round_trips_through_structuredslugs(tmp_path: Path) -> None:
    prepared = prepare(Row("arbiter", "4", {"n": 4}), _tools(), tmp_path)
    assert prepared.file is not None and prepared.file.name == "arbiter_4.structuredslugs"
    spec = load_spec(prepared.file).spec
    want = arbiter(4)
    assert [v.name for v in spec.variables] == [v.name for v in want.variables]
    for part in ("env_init", "env_safety", "sys_safety", "env_liveness", "sys_liveness"):
        assert len(spec.part(part)) == len(want.part(part)), part


def test_playbook_rows_read_the_examples_in_place(tmp_path: Path) -> None:
    for family in ("isr", "harbor"):
        path = f"examples/{family}/playbook.yaml"
        prepared = prepare(Row(family, "demo", {"path": path}), _tools(), tmp_path)
        assert prepared.file == ROOT / path and prepared.skip is None
    missing = prepare(Row("isr", "demo", {"path": "examples/none.yaml"}), _tools(), tmp_path)
    assert missing.skip is not None and "does not exist" in missing.skip


def test_corpus_rows_without_slugs_examples_are_skipped_with_the_reason(tmp_path: Path) -> None:
    prepared = prepare(Row("slugs-examples", "*", {}), _tools(), tmp_path)
    assert prepared.skip is not None and "--slugs" in prepared.skip
    assert [r.label for r in commands.full_rows(None)][-1] == "slugs-examples *"


def test_corpus_files_and_their_reasons(tmp_path: Path) -> None:
    examples = tmp_path / "examples"
    (examples / "fastslow").mkdir(parents=True)
    (examples / "benchmark_generators").mkdir()
    (examples / "plain.slugsin").write_text(TINY_SLUGSIN)
    (examples / "plain.cost").write_text("0 1\n")
    (examples / "two_customer_waiter.txt").write_text(TINY_SLUGSIN)
    (examples / "notes.txt").write_text("not a spec")
    (examples / "typo.structureslugs").write_text("[INPUT]\nr\n\n[OUTPUT]\ng\n")
    (examples / "benchmark_generators" / "x.slugsin").write_text(TINY_SLUGSIN)
    fast = examples / "fastslow" / "iros.slugsin"
    fast.write_text("[INPUT]\na\n\n[OUTPUT_F]\nb\n\n[OUTPUT_S]\nc\n\n[observable_input]\nd\n")
    found = [p.relative_to(examples).as_posix() for p in commands.corpus_files(examples)]
    assert found == [
        "fastslow/iros.slugsin",
        "plain.slugsin",
        "two_customer_waiter.txt",
        "typo.structureslugs",
    ]
    assert extension_sections(fast.read_text()) == ["OUTPUT_F", "OUTPUT_S", "OBSERVABLE_INPUT"]
    reason = corpus_reason(fast)
    assert reason is not None and "[OUTPUT_F], [OUTPUT_S]" in reason
    assert "--IROSfastslow" in reason and "--computeIncompleteInformationEstimator" in reason
    assert corpus_reason(examples / "plain.slugsin") is None

    tools = _tools(tree=tmp_path)  # tmp_path plays slugs' source tree (examples/, no tools/)
    out = prepare(commands._corpus("plain.slugsin"), tools, tmp_path)
    assert out.file == examples / "plain.slugsin" and out.slugsin is None
    assert any(".cost" in note for note in out.notes)
    waiter = commands._corpus("two_customer_waiter.txt")
    out = prepare(waiter, tools, tmp_path)
    assert out.file is not None and out.file.suffix == ".slugsin"  # playcall picks by suffix
    assert load_spec(out.file).spec.name
    typo = prepare(commands._corpus("typo.structureslugs"), tools, tmp_path)
    assert typo.file is not None and typo.file.suffix == ".structuredslugs"
    iros = prepare(commands._corpus("fastslow/iros.slugsin"), tools, tmp_path)
    assert iros.skip is not None and iros.skip.startswith("not plain GR(1)")


def test_quick_rows_and_only() -> None:
    quick = [r.label for r in commands.quick_rows()]
    assert quick == [
        "isr demo",
        "harbor demo",
        "arbiter 16",
        "slugs-examples two_customer_waiter.txt",
    ]
    full = commands.full_rows(None)
    fams = commands.COMMAND_FAMILIES
    assert [r.label for r in select(commands.quick_rows(), full, "harbor", fams)] == ["harbor demo"]
    picked = select(commands.quick_rows(), full, "isr,amba:4,moving_obstacle:8x8/1", fams)
    assert [r.label for r in picked] == ["isr demo", "amba 4", "moving_obstacle 8x8/1"]
    # with both tables, the other table's names are ignored (checked against both before)
    assert select(commands.quick_rows(), full, "omega,arbiter:4", fams, lenient=True) == []
    with pytest.raises(SystemExit):
        select(commands.quick_rows(), full, "arbiter:4", fams)
    with pytest.raises(SystemExit):
        select(commands.quick_rows(), full, "nope", fams)


# --- parsing ----------------------------------------------------------------------------------


def test_slugs_verdict_line() -> None:
    banner = "SLUGS: SmaLl bUt complete Gr(1) Synthesis tool (see the documentation).\n"
    assert slugs_verdict(banner + "RESULT: Specification is realizable.\n") is True
    assert slugs_verdict(banner + "RESULT: Specification is unrealizable.\n") is False
    assert slugs_verdict(banner + "Error: Aborted.\n") is None
    assert slugs_verdict("") is None


def test_error_lines_lose_the_folders() -> None:
    import tempfile

    temp = Path(tempfile.gettempdir()) / "playcall-bench-x1" / "grid_10x10_32"
    line = f"{temp}/grid.yaml:3:1: error; {ROOT}/examples/isr/playbook.yaml"
    assert commands.short_paths(line) == "grid.yaml:3:1: error; examples/isr/playbook.yaml"


def test_help_options_are_whole_words() -> None:
    text = "  --explicit-below INTEGER\n  --max-states N\n  --realizability-only  Only ...\n"
    assert has_option(text, "--realizability-only")
    assert not has_option(text, "--explicit")
    assert has_option(text + "  --explicit   Also enumerate\n", "--explicit")


def test_interpret_exit_codes() -> None:
    out = "x: REALIZABLE\n  variables: 7 inputs (7 bits), 6 outputs (8 bits)\n"
    ok = interpret("playcall", {"status": "done", "wall_s": 1.5, "rc": 0, "stdout": out})
    assert ok["status"] == "ok" and ok["realizable"] is True and ok["bits"] == "7/8"
    one = "x: REALIZABLE\n  variables: 1 input (1 bit), 2 outputs (3 bits)\n"
    single = interpret("playcall", {"status": "done", "wall_s": 1.0, "rc": 0, "stdout": one})
    assert single["bits"] == "1/3"  # counts of one are singular
    no = interpret("playcall", {"status": "done", "wall_s": 1.0, "rc": 1, "stdout": ""})
    assert no["status"] == "ok" and no["realizable"] is False
    vacuous_out = "f (f.slugsin): VACUOUS: the assumptions can never hold: ...\n"
    vacuous = interpret(
        "playcall", {"status": "done", "wall_s": 1.0, "rc": 1, "stdout": vacuous_out}
    )  # slugs, which has no vacuity check, says realizable: the verdicts agree
    assert vacuous["realizable"] is True and "vacuous" in vacuous["note"]
    bad = interpret(
        "playcall", {"status": "done", "wall_s": 0.4, "rc": 2, "stderr": "f:1: error: nope\n"}
    )
    assert bad["status"] == "rejected" and "error: nope" in bad["note"]
    assert format_seconds(bad) == "exit 2"
    crash = interpret("playcall", {"status": "done", "wall_s": 0.4, "rc": 3, "stderr": "boom"})
    assert crash["status"] == "error" and format_seconds(crash) == "exit 3"
    slugs = interpret(
        "slugs",
        {
            "status": "done",
            "wall_s": 0.1,
            "rc": 0,
            "stderr": "RESULT: Specification is realizable.",
        },
    )
    assert slugs["status"] == "ok" and slugs["realizable"] is True
    aborted = interpret("slugs", {"status": "done", "wall_s": 0.1, "rc": 1, "stderr": "Error: X"})
    assert aborted["status"] == "error" and "Error: X" in aborted["note"]
    assert interpret("slugs", {"status": "timeout", "wall_s": 9.0}) == {
        "status": "timeout",
        "wall_s": 9.0,
    }


# --- ratios, medians, the table -----------------------------------------------------------------


def _ok(seconds: float, realizable: bool = True, **extra: Any) -> dict[str, Any]:
    return {"status": "ok", "wall_s": seconds, "realizable": realizable, **extra}


def test_median_and_verdicts_over_runs() -> None:
    cell = aggregate([_ok(3.0), _ok(1.0), _ok(2.0)])
    assert cell["wall_s"] == 2.0 and cell["runs"] == 3
    mixed = aggregate([_ok(1.0), _ok(1.0, realizable=False)])
    assert mixed["realizable"] is None and "differs" in mixed["note"]
    assert aggregate([{"status": "timeout", "wall_s": 5.0}])["status"] == "timeout"


def test_ratio_bounds() -> None:
    assert ratio((4.0, False), (2.0, False)) == (2.0, "=")
    assert ratio((120.0, True), (2.0, False)) == (60.0, ">")
    upper = ratio((2.0, False), (120.0, True))
    assert upper is not None and upper[1] == "<" and upper[0] == pytest.approx(1 / 60)
    assert ratio((120.0, True), (120.0, True)) is None
    assert ratio(None, (1.0, False)) is None
    assert difference((3.0, False), (1.0, False)) == (2.0, False)
    assert difference((1.0, False), (3.0, False)) is None  # noise: not a time
    assert difference((120.0, True), (1.0, False)) == (119.0, True)
    assert difference((3.0, False), (120.0, True)) is None
    assert format_ratio((2.5, "="), target=2.0) == "2.50 ✗"
    assert format_ratio((1.5, "="), target=2.0) == "1.50"
    assert format_ratio((60.0, ">"), target=2.0) == "> 60.00 ✗"
    assert format_ratio((250.0, "<")) == "< 250"
    assert format_ratio(None) == "–"


FAKE: list[dict[str, Any]] = [
    {
        "family": "isr",
        "size": "demo",
        "notes": [],
        "cells": {
            "realizability": _ok(1.0, bits="7/7"),
            "check": _ok(1.5),
            "synth_explicit": _ok(3.0),
            "slugs": _ok(0.5),
            "slugs_explicit": _ok(1.5),
        },
    },
    {
        "family": "arbiter",
        "size": "16",
        "notes": ["a | note"],
        "cells": {
            "realizability": _ok(2.0),
            "check": {"status": "timeout", "wall_s": 120.0},
            "synth_explicit": {"status": "n/a", "note": "no synth --explicit"},
            "slugs": _ok(0.5, realizable=False),
            "slugs_explicit": _ok(0.6, realizable=False),
        },
    },
    {"family": "slugs-examples", "size": "fast.slugsin", "skip": "not plain GR(1)", "cells": {}},
]


def test_row_ratios_on_fake_measurements() -> None:
    first = row_ratios(FAKE[0], 120.0)
    assert first["check_over_realizability"] == (1.5, "=")
    assert first["realizability_over_slugs"] == (2.0, "=")
    # (slugs explicit − slugs) / (synth --explicit − realizability) = 1.0 / 2.0
    assert first["extraction_slugs_over_playcall"] == (0.5, "=")
    assert first["explicit_slugs_over_playcall"] == (0.5, "=")
    second = row_ratios(FAKE[1], 120.0)
    assert second["check_over_realizability"] == (60.0, ">")
    assert second["extraction_slugs_over_playcall"] is None  # unrealizable: nothing to extract
    assert verdict_text(FAKE[0]["cells"]) == "yes"
    assert verdict_text(FAKE[1]["cells"]) == "MISMATCH playcall=yes slugs=no"


def test_markdown_table_on_fake_measurements() -> None:
    text = markdown(FAKE, timeout=120.0, slugs=True, explicit=True)
    lines = text.splitlines()
    assert lines[0].startswith("| family | row | in/out bits | realizable | realizability (s) |")
    assert "| extraction slugs / playcall | explicit slugs / playcall | notes |" in lines[0]
    width = lines[0].count("|")
    assert all(line.count("|") - line.count("\\|") == width for line in lines[1:5])
    isr = "| isr | demo | 7/7 | yes | 1.00 | 1.50 | 1.50 | 0.50 | 2.00 | 3.00 | 1.50 | 0.50 |"
    assert isr in text
    arb = "| arbiter | 16 | – | MISMATCH playcall=yes slugs=no | 2.00 | timeout | > 60.00 ✗ |"
    assert arb in text
    assert "a \\| note; check: timeout after 120 s" in text
    assert "| slugs-examples | fast.slugsin | n/a |" in text and "not plain GR(1) |" in text
    assert "check / realizability ≤ 2 on 1 of 2 rows." in text
    plain = markdown(FAKE[:1], timeout=120.0, slugs=False, explicit=False)
    assert "slugs" not in plain.splitlines()[0] and "synth" not in plain.splitlines()[0]


def test_measure_row_repeats_side_by_side_and_stops_after_a_timeout(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[str] = []

    def fake(argv: list[str], timeout: float, **kwargs: Any) -> dict[str, Any]:
        name = "slugs" if "slugs" in argv[0] else argv[1] + (" -r" if len(argv) > 3 else "")
        calls.append(name)
        if name == "check":
            return {"status": "timeout", "wall_s": timeout}
        if name == "slugs":
            verdict = "RESULT: Specification is realizable."
            return {"status": "done", "wall_s": 0.1, "rc": 0, "stderr": verdict}
        return {"status": "done", "wall_s": 0.2, "rc": 0, "stdout": ""}

    tools = _tools(realizability_only=True, slugs=Path("/opt/slugs"))
    row = Row("isr", "demo", {"path": "examples/isr/playbook.yaml"})
    monkeypatch.setattr(
        commands, "prepare", lambda r, t, w: Prepared(file=ROOT / "x.yaml", slugsin=w / "x.slug")
    )
    entry = measure_row(row, tools, tmp_path, repeat=3, timeout=7.0, explicit=False, runner=fake)
    assert calls == ["check -r", "check", "slugs", "check -r", "slugs", "check -r", "slugs"]
    cells = entry["cells"]
    assert cells["realizability"]["runs"] == 3 and cells["check"]["status"] == "timeout"
    assert cells["slugs"]["realizable"] is True
    assert "synth_explicit" not in cells


# --- real cells --------------------------------------------------------------------------------


def test_real_playcall_cells_on_isr(tmp_path: Path) -> None:
    tools = commands.detect(commands.playcall_command())
    row = Row("isr", "demo", {"path": "examples/isr/playbook.yaml"})
    entry = measure_row(row, tools, tmp_path, repeat=1, timeout=90.0, explicit=False)
    check = entry["cells"]["check"]
    assert check["status"] == "ok", check
    assert check["realizable"] is True and check["wall_s"] > 0
    if not tools.realizability_only:
        pytest.skip("playcall check has no --realizability-only yet (the check cell ran)")
    quick = entry["cells"]["realizability"]
    assert quick["status"] == "ok" and quick["realizable"] is True
    assert "–" not in format_ratio(row_ratios(entry, 90.0)["check_over_realizability"])


@needs_slugs
def test_real_slugs_cells(tmp_path: Path) -> None:
    tiny = tmp_path / "tiny.slugsin"
    tiny.write_text(TINY_SLUGSIN)
    cell = interpret("slugs", time_process([str(SLUGS), str(tiny)], 30.0))
    assert cell["status"] == "ok" and cell["realizable"] is True
    unrealizable = tmp_path / "no.slugsin"
    unrealizable.write_text("[INPUT]\nr\n\n[OUTPUT]\ng\n\n[SYS_TRANS]\n! g'\n\n[SYS_LIVENESS]\ng\n")
    cell = interpret("slugs", time_process([str(SLUGS), str(unrealizable)], 30.0))
    assert cell["status"] == "ok" and cell["realizable"] is False
    # a generated row, through slugs' own structuredslugs compiler
    tools = _tools(slugs=SLUGS, tree=TREE)
    prepared = prepare(Row("arbiter", "4", {"n": 4}), tools, tmp_path)
    assert prepared.slugsin is not None, prepared.slugs_skip
    out = tmp_path / "strategy.json"
    argv = [str(SLUGS), "--explicitStrategy", "--jsonOutput", str(prepared.slugsin)]
    done = time_process(argv, 30.0, stdout_path=out)
    assert interpret("slugs", done)["realizable"] is True
    assert out.read_text().lstrip().startswith("{")


def test_time_process_kills_on_timeout() -> None:
    done = time_process([sys.executable, "-c", "import time; time.sleep(30)"], 0.5)
    assert done["status"] == "timeout" and done["wall_s"] < 10
