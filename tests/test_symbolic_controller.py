"""The symbolic controller: the same moves as the engine's strategy, file format version 2
round trips, the bulk explicit machine equals the per-transition one, the cache."""

from __future__ import annotations

import json
import random
from dataclasses import replace
from pathlib import Path

import pytest
from click.testing import CliRunner

from playcall.cli import main
from playcall.controller import cache as controller_cache
from playcall.controller.build import controller_from_machine, symbolic_controller
from playcall.controller.extract import (
    StateLimitExceeded,
    explicit_controller,
    reachable_bound,
    reachable_count,
)
from playcall.controller.jsonio import (
    controller_from_json,
    controller_to_json,
    load_controller,
    save_controller,
)
from playcall.controller.model import Controller
from playcall.controller.symbolic import SymbolicController
from playcall.errors import InputError
from playcall.pipeline import load_spec, synthesize, synthesized_controller
from playcall.symbolic.nodetable import NodeTable, NodeTableError, dump_nodes
from playcall.synthesis import explicit_machine, solve

from .conftest import ISR, ROOT
from .support.randspec import random_spec

HARBOR = ROOT / "examples" / "harbor" / "playbook.yaml"
GEOMETRY = ROOT / "tests" / "playbooks" / "geometry.yaml"


def _pair(spec, semantics="slugs"):  # type: ignore[no-untyped-def]
    solution = solve(spec, semantics=semantics)
    return solution, symbolic_controller(solution)


def _same_machine(a: Controller, b: Controller) -> bool:
    return a.states == b.states and a.initial == b.initial and a.successors == b.successors


# --- the moves ------------------------------------------------------------------------


@pytest.mark.parametrize("path", [ISR, HARBOR, GEOMETRY], ids=lambda p: p.stem)
@pytest.mark.parametrize("semantics", ["slugs", "robotics"])
def test_bulk_explicit_machine_equals_the_per_transition_one(path: Path, semantics: str) -> None:
    spec = load_spec(path).spec
    solution, controller = _pair(spec, semantics)
    old = controller_from_machine(spec, explicit_machine(solution))
    new = explicit_controller(controller)
    assert _same_machine(old, new)
    assert reachable_count(controller) == len(new.states)
    assert len(new.states) <= reachable_bound(controller)


def test_random_specs_same_moves_as_the_engine_strategy() -> None:
    checked = 0
    for seed in range(60):
        for liveness_next in (False, True):
            spec = random_spec(seed + 300, liveness_next=liveness_next)
            for semantics in ("slugs", "robotics"):
                solution = solve(spec, semantics=semantics)  # type: ignore[arg-type]
                if not solution.realizable:
                    continue
                controller = symbolic_controller(solution)
                old = controller_from_machine(spec, explicit_machine(solution))
                new = explicit_controller(controller)
                assert _same_machine(old, new), (seed, liveness_next, semantics)
                checked += 1
    assert checked > 40


def test_successor_steps_like_the_explicit_machine() -> None:
    spec = load_spec(HARBOR).spec
    _, controller = _pair(spec)
    machine = explicit_controller(controller)
    rng = random.Random(3)
    inputs = [v.name for v in spec.inputs]
    for state in rng.sample(machine.states, 60):
        values = machine.valuation(state.id)
        for succ in machine.successors[state.id][:20]:
            target = machine.valuation(succ)
            found = controller.successor(values, state.goal, {n: target[n] for n in inputs})
            assert found == (target, machine.states[succ].goal)


def test_inadmissible_inputs_have_no_successor() -> None:
    spec = load_spec(ISR).spec
    _, controller = _pair(spec)
    start = controller.initial_state({v.name: 0 for v in spec.inputs} | {"Fuel": 1, "Sensor": 1})
    assert start is not None
    values, goal = start
    two_plays = {v.name: 0 for v in spec.inputs} | {
        "Fuel": 1,
        "Sensor": 1,
        "TrackTargetBC": 1,
        "SearchForest": 1,
    }
    assert controller.successor(values, goal, two_plays) is None


def test_state_limit_is_checked_before_enumerating() -> None:
    _, controller = _pair(load_spec(HARBOR).spec)
    assert reachable_bound(controller) <= 8 * 500  # small enough for the global method
    with pytest.raises(StateLimitExceeded) as caught:
        explicit_controller(controller, max_states=500)
    assert caught.value.states == 875  # counted, not enumerated
    assert "875 states" in str(caught.value) and "--explicit" in str(caught.value)
    with pytest.raises(StateLimitExceeded) as caught:  # state by state, stops at the limit
        explicit_controller(controller, max_states=100)
    assert caught.value.states is None and "more than the limit of 100" in str(caught.value)


def test_state_by_state_and_all_at_once_give_the_same_machine() -> None:
    from playcall.controller import extract

    for path in (ISR, HARBOR):
        _, controller = _pair(load_spec(path).spec)
        a = extract._all_at_once(controller, 10**6, None)
        b = extract._state_by_state(controller, 10**6, None)
        assert _same_machine(a, b)


# --- the file -----------------------------------------------------------------------


def test_version_2_round_trip_keeps_the_bdds_and_the_moves(tmp_path: Path) -> None:
    spec = load_spec(HARBOR).spec
    _, controller = _pair(spec)
    path = save_controller(controller, tmp_path / "harbor.json")
    data = json.loads(path.read_text())
    assert data["version"] == 2 and data["explicit"] is None
    loaded = load_controller(path)
    assert isinstance(loaded, SymbolicController)
    assert loaded.context.bdd is not controller.context.bdd
    before = dump_nodes(controller.context.bdd, controller.roots())
    after = dump_nodes(loaded.context.bdd, loaded.roots())
    assert before == after
    assert loaded.goal_has_next == controller.goal_has_next
    assert loaded.semantics == controller.semantics and loaded.vehicles == controller.vehicles
    assert _same_machine(explicit_controller(loaded), explicit_controller(controller))


def test_version_2_with_the_explicit_machine_and_version_1_still_load(tmp_path: Path) -> None:
    result = synthesize(load_spec(ISR).spec, explicit=True)
    assert result.controller is not None and result.explicit is not None
    both = load_controller(save_controller(result.controller, tmp_path / "both.json"))
    assert isinstance(both, SymbolicController) and both.explicit is not None
    assert _same_machine(both.explicit, result.explicit)
    old = save_controller(result.explicit, tmp_path / "v1.json")
    assert json.loads(old.read_text())["version"] == 1
    v1 = load_controller(old)
    assert isinstance(v1, Controller) and _same_machine(v1, result.explicit)


def _damaged(tmp_path: Path, change) -> Path:  # type: ignore[no-untyped-def]
    _, controller = _pair(load_spec(ISR).spec)
    data = controller_to_json(controller)
    change(data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize(
    "change",
    [
        lambda d: d.update(version=7),
        lambda d: d["symbolic"]["nodes"].__setitem__(1, 10**6),
        lambda d: d["symbolic"].update(moves=[]),
        lambda d: d["symbolic"].update(bits=d["symbolic"]["bits"][:-2]),
        lambda d: d["symbolic"].update(semantics="other"),
        lambda d: d["symbolic"].pop("rings"),
    ],
    ids=["version", "node", "moves", "bits", "semantics", "rings"],
)
def test_damaged_files_are_clear_input_errors(tmp_path: Path, change) -> None:  # type: ignore[no-untyped-def]
    path = _damaged(tmp_path, change)
    with pytest.raises(InputError) as caught:
        load_controller(path)
    assert caught.value.diagnostics[0].code == "bad-controller"
    result = CliRunner().invoke(main, ["verify", str(path)])
    assert result.exit_code == 2 and "Traceback" not in result.output


def test_node_table_check_refuses_forward_references() -> None:
    table = NodeTable(("a", "a'"), (0, 0, 4), (2,))
    with pytest.raises(NodeTableError):
        table.check()
    good = NodeTable(("a", "a'"), (0, 1, 0), (2,))
    good.check()
    assert good.evaluate(2, {"a": True}) and not good.evaluate(2, {"a": False})
    assert not good.evaluate(3, {"a": True})


def test_controller_from_json_of_version_1_is_the_explicit_controller() -> None:
    result = synthesize(load_spec(GEOMETRY).spec, explicit=True)
    assert result.explicit is not None
    back = controller_from_json(controller_to_json(result.explicit))
    assert isinstance(back, Controller) and _same_machine(back, result.explicit)


# --- the cache ------------------------------------------------------------------------


def test_cache_shares_one_synthesis_and_notices_changes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PLAYCALL_CACHE_DIR", str(tmp_path / "cache"))
    spec = load_spec(ISR).spec
    key = controller_cache.cache_key(spec, "slugs", ("uav-1",))
    assert controller_cache.cache_key(spec, "robotics", ("uav-1",)) != key
    assert controller_cache.cache_key(spec, "slugs", ("uav-2",)) != key
    first = synthesized_controller(spec, vehicles=("uav-1",))
    stored = controller_cache.cached_path(key)
    assert stored.is_file()
    stamp = stored.stat().st_mtime_ns
    second = synthesized_controller(spec, vehicles=("uav-1",))
    assert second is not first and stored.stat().st_mtime_ns == stamp
    assert dump_nodes(second.context.bdd, second.roots()) == dump_nodes(
        first.context.bdd, first.roots()
    )
    stored.write_text("{not json")
    third = synthesized_controller(spec, vehicles=("uav-1",))
    assert isinstance(third, SymbolicController)
    assert json.loads(stored.read_text())["version"] == 2  # replaced
    monkeypatch.setenv("PLAYCALL_CACHE", "off")
    other = tmp_path / "cache" / "none"
    monkeypatch.setenv("PLAYCALL_CACHE_DIR", str(other))
    synthesized_controller(spec, vehicles=("uav-1",))
    assert not other.exists()


# --- the commands -------------------------------------------------------------------


def test_check_is_symbolic_and_explicit_on_request() -> None:
    runner = CliRunner()
    result = runner.invoke(main, ["check", str(HARBOR)])
    assert result.exit_code == 0, result.output
    assert "controller: symbolic" in result.output and "BDD nodes" in result.output
    assert "verified symbolically" in result.output and "explicit:" not in result.output
    result = runner.invoke(main, ["check", str(HARBOR), "--explicit"])
    assert result.exit_code == 0, result.output
    assert "explicit: 875 states, 47,112 transitions" in result.output
    result = runner.invoke(main, ["check", str(HARBOR), "--explicit", "--max-states", "500"])
    assert result.exit_code == 2 and "875 states" in result.output
    result = runner.invoke(main, ["check", str(HARBOR), "--realizability-only"])
    assert result.exit_code == 0 and "REALIZABLE" in result.output


def test_synth_writes_version_2_and_verify_reads_it(tmp_path: Path) -> None:
    runner = CliRunner()
    out = tmp_path / "harbor.json"
    result = runner.invoke(main, ["synth", str(HARBOR), "-o", str(out), "--explicit-below", "0"])
    assert result.exit_code == 0, result.output
    assert json.loads(out.read_text())["explicit"] is None
    result = runner.invoke(main, ["verify", str(out), str(HARBOR)])
    assert result.exit_code == 0, result.output
    assert "verified symbolically" in result.output
    result = runner.invoke(main, ["codegen", str(out), "--lang", "c", "-o", str(tmp_path / "c")])
    assert result.exit_code == 2 and "--explicit" in result.output
    dot = tmp_path / "harbor.dot"
    result = runner.invoke(main, ["synth", str(HARBOR), "-o", str(out), "--dot", str(dot)])
    assert result.exit_code == 0, result.output
    assert json.loads(out.read_text())["explicit"]["states"] and dot.is_file()


def test_a_corrupted_file_fails_verification(tmp_path: Path) -> None:
    _, controller = _pair(load_spec(ISR).spec)
    ctx = controller.context
    broken = replace(controller, moves=(ctx.false, *controller.moves[1:]))
    path = save_controller(broken, tmp_path / "broken.json")
    result = CliRunner().invoke(main, ["verify", str(path)])
    assert result.exit_code == 1 and "NOT verified" in result.output
