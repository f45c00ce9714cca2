"""The compiler reproduces equations (1)-(8) of the paper for the demo, with the fixes."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

from click.testing import CliRunner

from playcall.cli import main
from playcall.ltl.ast import Iff, Var
from playcall.ltl.parser import parse
from playcall.ltl.printers import to_ascii
from playcall.playbook import load_playbook, parse_playbook
from playcall.spec.compiler import compile_playbook, paper_literal
from playcall.spec.render import full_formula, render_latex, render_text, spec_to_json

from .conftest import ISR, ROOT

GOLDEN = ROOT / "tests" / "golden" / "isr-spec-formulas.json"


def _formulas(spec):  # type: ignore[no-untyped-def]
    return {
        part: [to_ascii(full_formula(part, f.formula)) for f in items]
        for part, items in spec.parts()
    }


def test_isr_spec_matches_golden() -> None:
    spec = compile_playbook(load_playbook(ISR))
    # To update after a deliberate change: playcall spec examples/isr/playbook.yaml --format json
    assert _formulas(spec) == json.loads(GOLDEN.read_text())


def test_isr_key_formulas_are_the_fixed_templates() -> None:
    spec = compile_playbook(load_playbook(ISR))
    safety = {f.label: f.formula for f in spec.sys_safety}
    # docs/semantics.md, fix 2: one merged biconditional for SearchArea, used by two plays
    assert safety["behavior:SearchArea"] == parse(
        "SearchArea <-> (TrackTargetBC & Fuel & Sensor & R_BC & !Target)"
        " | (SearchForest & Fuel & Sensor & R_F & !DataOut)"
    )
    # docs/semantics.md, fix 3: contingency triggered by the failed sensor
    assert safety["behavior:Refuel"] == parse("Refuel <-> R_CS & !Fuel")
    # (8) star map, and exactly one region instead of a parity chain (fix 1)
    assert safety["map:R_F"] == parse("R_F -> X R_F | X R_o")
    assert safety["map:exactly-one"] == parse("one(X R_o, X R_CS, X R_BC, X R_F)")
    # (5) one play at a time
    env = {f.label: f.formula for f in spec.env_safety}
    assert env["mutex:SearchForest"] == parse(
        "X SearchForest -> !X TrackTargetBC & !X SearchForestPerimeter"
    )
    # (4) liveness
    live = {f.label: f.formula for f in spec.sys_liveness}
    assert live["play:TrackTargetBC:liveness"] == parse(
        "TrackTargetBC & Fuel & Sensor -> SearchArea | TrackTarget"
    )
    assert live["contingency:refuel:liveness"] == parse("!Fuel -> Refuel")
    # the region is one enumeration variable
    region = spec.variable("region")
    assert region.kind == "enum" and region.values == ("R_o", "R_CS", "R_BC", "R_F")


def test_merged_formula_keeps_every_source() -> None:
    spec = compile_playbook(load_playbook(ISR))
    merged = next(f for f in spec.sys_safety if f.label == "behavior:SearchArea")
    names = [p.name for p in merged.provenance]
    assert names == ["TrackTargetBC", "SearchForest"]
    assert all(p.template == "(4)" for p in merged.provenance)
    lines = [p.location.line for p in merged.provenance if p.location]
    text = ISR.read_text().splitlines()
    assert [text[line - 1].split("#")[0].strip() for line in lines] == [
        "TrackTargetBC:",
        "SearchForest:",
    ]


def test_paper_literal_keeps_separate_biconditionals() -> None:
    spec = paper_literal(load_playbook(ISR))
    search = [
        f.formula
        for f in spec.sys_safety
        if isinstance(f.formula, Iff) and f.formula.left == Var("SearchArea")
    ]
    assert len(search) == 2
    refuel = next(
        f.formula
        for f in spec.sys_safety
        if isinstance(f.formula, Iff) and f.formula.left == Var("Refuel")
    )
    assert refuel == parse("Refuel <-> R_CS")  # (7) as printed: Ht is empty


def test_exclusive_behaviors_make_one_enumeration() -> None:
    playbook = load_playbook(ISR)
    playbook = replace(playbook, options=replace(playbook.options, exclusive_behaviors=True))
    spec = compile_playbook(playbook)
    behavior = spec.variable("behavior")
    assert behavior.values[0] == "Idle" and "Refuel" in behavior.values
    assert not any(v.name == "SearchArea" for v in spec.variables)


def test_minimal_and_region_templates() -> None:
    text = """
playbook: small
vehicles: [v1]
hub: A
regions: {A: {}, B: {}}
adjacency: star
behaviors: {Loiter: {task: LoiterTask}, Search: {task: AreaSearchTask}}
sensors: {Ok: {kind: health}}
plays:
  Hold: {behavior_1: Loiter, health: []}
  Look: {behavior_1: Search, region_1: B, health: [Ok]}
"""
    spec = compile_playbook(parse_playbook(text, "small.yaml"))
    safety = {f.label: f for f in spec.sys_safety}
    assert safety["behavior:Loiter"].formula == parse("Loiter <-> Hold")
    assert safety["behavior:Loiter"].provenance[0].template == "(2)"
    assert safety["behavior:Search"].formula == parse("Search <-> Look & B & Ok")
    assert safety["behavior:Search"].provenance[0].template == "(3)"
    assert spec.sys_init[0].formula == parse("!Loiter & !Search & !B & A")


def test_renderings() -> None:
    spec = compile_playbook(load_playbook(ISR))
    text = render_text(spec)
    assert "□(R_F → ◯R_F ∨ ◯R_o)" in text
    assert "play TrackTargetBC (4)" in text
    latex = render_latex(spec)
    assert r"\square" in latex and r"\phi_t^s" in latex
    data = spec_to_json(spec)
    assert data["format"] == "playcall-spec" and data["version"] == 1
    assert set(data["parts"]) == {
        "env_init",
        "env_safety",
        "env_liveness",
        "sys_init",
        "sys_safety",
        "sys_liveness",
    }
    first = data["parts"]["sys_liveness"][0]
    assert first["provenance"][0]["kind"] == "play"
    assert parse(first["formula"]) == spec.sys_liveness[0].formula


def test_spec_json_round_trip() -> None:
    from playcall.spec.jsonio import spec_from_json

    spec = compile_playbook(load_playbook(ISR))
    back = spec_from_json(spec_to_json(spec))
    assert back.variables == spec.variables
    for part, items in spec.parts():
        assert [f.formula for f in back.part(part)] == [f.formula for f in items]
        assert [f.provenance for f in back.part(part)] == [f.provenance for f in items]


def test_cli_spec_formats(tmp_path: Path) -> None:
    runner = CliRunner()
    for fmt in ("text", "latex", "json"):
        result = runner.invoke(main, ["spec", str(ISR), "--format", fmt])
        assert result.exit_code == 0, result.output
    result = runner.invoke(
        main, ["spec", str(ISR), "--format", "json", "-o", str(tmp_path / "s.json")]
    )
    assert result.exit_code == 0
    assert json.loads((tmp_path / "s.json").read_text())["name"] == "isr-demo"


def test_cli_spec_invalid_playbook_exits_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "playbook: x\nvehicles: [v]\nregions: {A: {}}\nplays: {P: {behavior_1: Nope, health: []}}\n"
    )
    result = CliRunner().invoke(main, ["spec", str(bad)])
    assert result.exit_code == 2
    assert "bad.yaml:4" in result.output
    assert "Traceback" not in result.output


def test_cli_spec_exports_every_format(tmp_path: Path) -> None:
    runner = CliRunner()
    for fmt in ("structuredslugs", "slugsin", "spectra", "tlsf", "ltlmop"):
        result = runner.invoke(main, ["spec", str(ISR), "--format", fmt])
        assert result.exit_code == 0, result.output
        assert "playcall" in result.output.splitlines()[0]  # the header names the tool
    out = tmp_path / "isr.structuredslugs"
    assert (
        runner.invoke(
            main, ["spec", str(ISR), "--format", "structuredslugs", "-o", str(out)]
        ).exit_code
        == 0
    )
    # a spec written by playcall is read back by `check`
    check = runner.invoke(main, ["check", str(out)])
    assert check.exit_code == 0 and "REALIZABLE" in check.output


def test_cli_synth_writes_aut_and_dot(tmp_path: Path) -> None:
    out = tmp_path / "c.json"
    result = CliRunner().invoke(
        main,
        [
            "synth",
            str(ISR),
            "-o",
            str(out),
            "--aut",
            str(tmp_path / "c.aut"),
            "--dot",
            str(tmp_path / "c.dot"),
        ],
    )
    assert result.exit_code == 0, result.output
    assert "State 0 with rank" in (tmp_path / "c.aut").read_text()
    assert (tmp_path / "c.dot").read_text().startswith("digraph")
