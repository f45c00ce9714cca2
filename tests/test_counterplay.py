"""`explain`'s counter-play is a play of the whole playbook (issue 12, item 1).

Every step is checked with the explicit evaluator (no BDDs): the first state satisfies both
initial conditions, every move keeps the map and every safety formula of the vehicle and
of the environment, a loop satisfies every assumption's liveness and never reaches the
blocked goal, and a deadlock leaves the vehicle no move. On the six hand-made
unrealizable playbooks, on the harbor repro of the issue and on random unrealizable
mutations of realizable playbooks.
"""

from __future__ import annotations

import itertools
import random
from pathlib import Path
from typing import Any

import pytest
import yaml

from playcall.playbook import parse_playbook
from playcall.playbook.model import Playbook
from playcall.spec.compiler import compile_playbook
from playcall.spec.evaluate import EnumTable, compile_formula, compile_safety, in_domain
from playcall.spec.model import GR1Spec
from playcall.synthesis import SolverOptions, solve
from playcall.verify.explain import CounterPlay, counter_play, explain, minimal_core

from .conftest import ROOT

CASES = ROOT / "tests" / "playbooks" / "unrealizable"
HARBOR = ROOT / "examples" / "harbor" / "playbook.yaml"

Values = dict[str, int]


def harbor_repro_text() -> str:
    """The issue's repro: the harbor playbook (its contingency low-battery recharges at
    Dock) plus the guarantee that the vehicle never heads for Dock on a low battery."""
    text = HARBOR.read_text(encoding="utf-8")
    marker = '  - "G (Escort -> !Inspect)"\n'
    assert marker in text
    return text.replace(marker, marker + '  - "G (!Battery -> !X Dock)"\n')


def check_counterplay(spec: GR1Spec, playbook: Playbook | None, cp: CounterPlay) -> None:
    """Assert that ``cp`` is a play of ``spec`` won by the environment."""
    enums = EnumTable(spec)
    env_init = [compile_formula(f.formula, enums) for f in spec.env_init]
    sys_init = [compile_formula(f.formula, enums) for f in spec.sys_init]
    env_safety = [(f.label, compile_safety(f.formula, enums)) for f in spec.env_safety]
    sys_safety = [(f.label, compile_safety(f.formula, enums)) for f in spec.sys_safety]
    invariants = [
        compile_formula(f.formula, enums)
        for f in (*spec.env_safety, *spec.sys_safety)
        if not _has_next(f.formula)
    ]
    states: list[Values] = [dict(s.values) for s in cp.steps]
    names = [v.name for v in spec.variables]
    for values in states:
        assert sorted(values) == sorted(names)
        assert in_domain(spec, values)
    if cp.reason == "initial":
        assert not states
        return
    assert cp.reason in ("liveness", "deadlock"), cp.reason
    assert states
    first = states[0]
    assert all(c(first, {}) for c in env_init), "the environment's first inputs break θe"
    assert all(c(first, {}) for c in sys_init), "the vehicle's first state breaks θs"
    assert all(c(first, {}) for c in invariants), "the first state breaks an invariant"
    pairs = list(itertools.pairwise(states))
    if cp.reason == "liveness":
        assert cp.loop_start is not None
        pairs.append((states[-1], states[cp.loop_start]))
    region = next((v for v in spec.variables if v.role == "region"), None)
    for t, (now, nxt) in enumerate(pairs):
        for label, check in env_safety:
            assert check(now, nxt), f"step {t}: the environment breaks {label}"
        for label, check in sys_safety:
            assert check(now, nxt), f"step {t}: the vehicle breaks {label}"
        if playbook is not None and region is not None:
            here, there = region.values[now[region.name]], region.values[nxt[region.name]]
            assert there == here or there in playbook.neighbours(here), (
                f"step {t}: {here} -> {there} is not a move of the map"
            )
    if cp.reason == "liveness":
        assert cp.loop_start is not None
        loop = states[cp.loop_start :]
        loop_pairs = pairs[cp.loop_start :]
        for f in spec.env_liveness:
            check = compile_formula(f.formula, enums)
            if _has_next(f.formula):
                assert any(check(a, b) for a, b in loop_pairs), f"{f.label} never holds"
            else:
                assert any(check(s, {}) for s in loop), f"{f.label} never holds in the loop"
        blocked = [
            f for f in spec.sys_liveness if cp.blocked_goal and _describe(f) == cp.blocked_goal
        ]
        for f in blocked:
            check = compile_formula(f.formula, enums)
            if _has_next(f.formula):
                assert not any(check(a, b) for a, b in loop_pairs)
            else:
                assert not any(check(s, {}) for s in loop), f"{f.label} holds in the loop"
    if cp.reason == "deadlock":
        assert cp.final_inputs is not None
        last = states[-1]
        inputs = dict(cp.final_inputs)
        outputs = [v for v in spec.variables if v.owner == "sys"]
        size = 1
        for v in outputs:
            size *= v.domain_size
        if size <= 4096:
            for combo in itertools.product(*(range(v.low, v.high + 1) for v in outputs)):
                nxt = last | inputs | dict(zip((v.name for v in outputs), combo, strict=True))
                if not in_domain(spec, nxt):
                    continue
                assert not all(c(last, nxt) for _, c in sys_safety), "the vehicle had a move"


def _has_next(formula: Any) -> bool:
    from playcall.ltl.ast import has_next

    return bool(has_next(formula))


def _describe(f: Any) -> str:
    return "; ".join(p.describe() for p in f.provenance) or str(f.label)


def _unrealizable(spec: GR1Spec) -> bool:
    return not solve(spec, options=SolverOptions(realizability_only=True)).realizable


@pytest.mark.parametrize("name", sorted(p.stem for p in CASES.glob("*.yaml")))
def test_counterplay_of_the_examples_is_a_play_of_the_whole_playbook(name: str) -> None:
    from playcall.pipeline import load_spec

    loaded = load_spec(CASES / f"{name}.yaml")
    result = explain(loaded.spec, loaded.playbook)
    assert result.counterplay is not None
    check_counterplay(loaded.spec, loaded.playbook, result.counterplay)


def test_harbor_repro_core_and_counterplay(tmp_path: Path) -> None:
    path = tmp_path / "harbor-dock.yaml"
    path.write_text(harbor_repro_text(), encoding="utf-8")
    playbook = parse_playbook(path.read_text(encoding="utf-8"), str(path))
    spec = compile_playbook(playbook)
    result = explain(spec, playbook)
    assert not result.realizable and result.minimal
    assert {e.key for e in result.core} == {("contingency", "low-battery"), ("guarantee", "3")}
    cp = result.counterplay
    assert cp is not None and cp.reason == "liveness"
    check_counterplay(spec, playbook, cp)
    # the environment blocks the core's goal (recharging), and the core is marked where
    # it keeps the vehicle from it: guarantee 3 forbids the step into Dock from Channel
    assert cp.blocked_in_core and "low-battery" in cp.blocked_goal
    assert cp.loop_start is not None
    loop = cp.steps[cp.loop_start :]
    assert all(dict(s.view.sensors)["Battery"] is False for s in loop)
    marked = {e.key for s in loop for e in s.core}
    assert marked == {("contingency", "low-battery"), ("guarantee", "3")}
    for step in cp.steps:
        if ("guarantee", "3") in {e.key for e in step.core}:
            here = step.view.region or ""
            assert here == "Dock" or "Dock" in playbook.neighbours(here)
    assert all(s.view.region != "OpenWater" for s in loop)  # guarantee 1: not on low battery


def test_counterplay_json_marks_the_core(tmp_path: Path) -> None:
    import json

    from click.testing import CliRunner

    from playcall.cli import main

    path = tmp_path / "harbor-dock.yaml"
    path.write_text(harbor_repro_text(), encoding="utf-8")
    text = CliRunner().invoke(main, ["explain", str(path)])
    assert text.exit_code == 1
    assert "[core] no move to the goal: contingency low-battery; guarantee 3" in text.output
    data = json.loads(CliRunner().invoke(main, ["explain", str(path), "--format", "json"]).output)
    steps = data["counterplay"]["steps"]
    assert any({"kind": "guarantee", "name": "3"} in s["core"] for s in steps)
    assert data["counterplay"]["blocked_in_core"] is True


# --- random unrealizable playbooks -------------------------------------------------------

BASES = (
    HARBOR,
    ROOT / "docs" / "tutorial" / "patrol-fixed.yaml",
    ROOT / "examples" / "isr" / "playbook.yaml",
)


def _mutation(rng: random.Random, data: dict[str, Any], playbook: Playbook) -> dict[str, Any]:
    """Add one or two guarantees made of the playbook's names, sometimes cut a map edge."""
    regions = list(playbook.region_names)
    health = [s.name for s in playbook.sensors if s.kind == "health"]
    mission = [s.name for s in playbook.sensors if s.kind == "mission"]
    commands = [p.command for p in playbook.plays]
    behaviors = [b.name for b in playbook.behaviors]
    templates = [
        lambda: f"G !{rng.choice(regions)}",
        lambda: f"G ({rng.choice(commands)} -> !X {rng.choice(regions)})",
        lambda: f"G ({rng.choice(behaviors)} -> !{rng.choice(regions)})",
        lambda: f"G ({rng.choice(regions)} -> X {rng.choice(regions)})",
        lambda: f"G F {rng.choice(regions)}",
    ]
    if health:
        templates.append(lambda: f"G (!{rng.choice(health)} -> !X {rng.choice(regions)})")
    if mission:
        templates.append(lambda: f"G ({rng.choice(mission)} -> X !{rng.choice(regions)})")
    out = dict(data)
    out["guarantees"] = list(data.get("guarantees") or []) + [
        rng.choice(templates)() for _ in range(rng.randint(1, 2))
    ]
    adjacency = data.get("adjacency")
    if isinstance(adjacency, dict) and rng.random() < 0.3:
        cut = {k: list(v) for k, v in adjacency.items()}
        a = rng.choice(sorted(cut))
        if cut[a]:
            b = cut[a].pop(rng.randrange(len(cut[a])))
            if a in cut.get(b, []):
                cut[b].remove(a)
        out["adjacency"] = cut
    return out


def _random_unrealizable(count: int, seed: int = 12) -> list[tuple[str, str]]:
    rng = random.Random(seed)
    bases = [(p, p.read_text(encoding="utf-8")) for p in BASES]
    found: list[tuple[str, str]] = []
    tries = 0
    while len(found) < count and tries < 20 * count:
        tries += 1
        path, text = rng.choice(bases)
        data = yaml.safe_load(text)
        playbook = parse_playbook(text, str(path))
        mutated = _mutation(rng, data, playbook)
        new_text = yaml.safe_dump(mutated, sort_keys=False)
        try:
            spec = compile_playbook(parse_playbook(new_text, "random.yaml"))
        except Exception:  # an invalid mutation (e.g. a name clash): skip it
            continue
        if _unrealizable(spec):
            found.append((f"{path.parent.name}-{tries}", new_text))
    return found


RANDOM = _random_unrealizable(16)


def test_random_unrealizable_playbooks_exist() -> None:
    assert len(RANDOM) == 16


@pytest.mark.parametrize(("name", "text"), RANDOM, ids=[n for n, _ in RANDOM])
def test_counterplay_of_random_unrealizable_playbooks(name: str, text: str) -> None:
    playbook = parse_playbook(text, f"{name}.yaml")
    spec = compile_playbook(playbook)
    core, _minimal, _checks = minimal_core(spec, budget_seconds=1.0)
    cp = counter_play(spec, core=core)
    assert cp is not None
    check_counterplay(spec, playbook, cp)
    keys = {e.key for e in core}
    for step in cp.steps:
        assert {e.key for e in step.core} <= keys

