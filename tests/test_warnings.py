"""Suspicious but realizable playbooks get warnings; the ISR paper variants are checked."""

from __future__ import annotations

from click.testing import CliRunner

from playcall.cli import main
from playcall.pipeline import load_spec, synthesize
from playcall.playbook import parse_playbook
from playcall.spec.compiler import compile_playbook, paper_literal
from playcall.synthesis import solve
from playcall.verify.warnings import suspicious, suspicious_symbolic

from .conftest import ISR

BASE = """
playbook: warn
vehicles: [v1]
hub: A
regions: {A: {}, B: {}}
adjacency: star
behaviors: {Look: {task: AreaSearchTask}, Go: {task: LoiterTask}}
sensors: {Ok: {kind: health}}
plays:
  Watch: {behavior_1: Look, region_1: B, health: [Ok]}
  Move: {behavior_1: Go, region_1: A, health: [Ok]}
"""


def _warnings(text: str) -> dict[str, list[str]]:
    playbook = parse_playbook(text, "warn.yaml")
    result = synthesize(compile_playbook(playbook), explicit=True, allow_vacuous=True)
    assert result.realizable and result.controller is not None and result.explicit is not None
    out: dict[str, list[str]] = {}
    for d in suspicious(result.explicit, playbook):
        out.setdefault(d.code, []).append(d.message)
    symbolic: dict[str, list[str]] = {}
    for d in suspicious_symbolic(result.controller, playbook):
        symbolic.setdefault(d.code, []).append(d.message)
    # the symbolic controller's warnings (over all its moves) name the same problems
    assert set(symbolic) == set(out), (symbolic, out)
    for code in ("play-never-performed",):
        assert sorted(m.split(":")[0] for m in symbolic.get(code, [])) == sorted(
            m.split(":")[0] for m in out.get(code, [])
        )
    return out


def test_isr_is_clean_and_realizable_and_the_paper_literal_form_is_not() -> None:
    loaded = load_spec(ISR)
    result = synthesize(loaded.spec, explicit=True)
    assert result.realizable and result.explicit is not None
    assert suspicious(result.explicit, loaded.playbook) == ()
    assert result.controller is not None
    assert suspicious_symbolic(result.controller, loaded.playbook) == ()
    assert loaded.playbook is not None
    # docs/semantics.md, fix 2: separate biconditionals for SearchArea make the demo unrealizable
    assert not solve(paper_literal(loaded.playbook)).realizable
    from dataclasses import replace

    unmerged = replace(
        loaded.playbook, options=replace(loaded.playbook.options, merge_behaviors=False)
    )
    assert not solve(compile_playbook(unmerged)).realizable
    # docs/semantics.md, fix 5: exclusive behaviors keep the demo realizable
    exclusive = replace(
        loaded.playbook, options=replace(loaded.playbook.options, exclusive_behaviors=True)
    )
    assert solve(compile_playbook(exclusive)).realizable


def test_a_play_the_assumptions_never_allow_is_reported() -> None:
    found = _warnings(BASE + 'assumptions: ["G !X Move"]\n')
    assert any("Move can never be called" in m for m in found["play-never-performed"])
    assert not any("Watch" in m for m in found["play-never-performed"])


def test_assumptions_that_stop_the_world_are_vacuous() -> None:
    found = _warnings(BASE + 'assumptions: ["G (X Ok & X !Ok)"]\n')
    assert "vacuous-assumptions" in found


def test_check_prints_the_warnings(tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "warn.yaml"
    path.write_text(BASE + 'assumptions: ["G !X Move"]\n')
    result = CliRunner().invoke(main, ["check", str(path)])
    assert result.exit_code == 0
    assert "Move can never be called" in result.output and "warn.yaml:" in result.output
