"""`playcall step`: stepping the controller by hand, `why` and `options` (issue 12, item 10).

The scripts run through the real command (`--script`) on the ISR and harbor examples;
`options` is checked against the spec's safety formulas encoded again in a fresh BDD
manager (not the one the stepper uses) and the controller's winning region; a saved
scenario is replayed through `playcall simulate`; the interactive prompt runs in a
pseudo-terminal.
"""

from __future__ import annotations

import itertools
import json
import os
import pty
import re
import select
import sys
import time
from dataclasses import replace
from functools import cache
from pathlib import Path

import pytest
from click.testing import CliRunner

from playcall.cli import main
from playcall.controller.jsonio import save_controller
from playcall.controller.symbolic import SymbolicController
from playcall.pipeline import load_spec, synthesize, synthesized_controller
from playcall.runtime.stepper import Stepper, StepperError
from playcall.sim.discrete import trace_step
from playcall.sim.stepsession import StepSession
from playcall.spec.model import GR1Spec, Variable
from playcall.symbolic.game import SymbolicGame, build_game

from .conftest import ISR, ROOT

HARBOR = ROOT / "examples" / "harbor" / "playbook.yaml"

CORRIDOR = """\
playbook: corridor
vehicles: [ugv-1]
start: A
regions:
  A: {description: the depot}
  B: {description: first bend}
  C: {description: second bend}
  D: {description: third bend}
  E: {description: the far end}
adjacency: {A: [B], B: [A, C], C: [B, D], D: [C, E], E: [D]}
behaviors:
  Look: {task: AreaSearchTask}
sensors:
  Ok: {kind: health}
plays:
  Survey: {behavior_1: Look, region_1: E, health: [Ok]}
"""


@cache
def controller(path: Path) -> SymbolicController:
    loaded = load_spec(path)
    vehicles = loaded.playbook.vehicles if loaded.playbook is not None else ()
    return synthesized_controller(loaded.spec, vehicles=vehicles)


@cache
def fresh_game(path: Path) -> SymbolicGame:
    """The spec's formulas in a BDD manager of their own (not the controller's)."""
    return build_game(load_spec(path).spec)


def run_script(playbook: Path, script: str, tmp_path: Path) -> tuple[int, str]:
    file = tmp_path / "session.step"
    file.write_text(script, encoding="utf-8")
    result = CliRunner().invoke(main, ["step", str(playbook), "--script", str(file)])
    return result.exit_code, result.output


def answers(output: str, command: str) -> list[str]:
    """The text each `command` line of a script printed (up to the next prompt)."""
    parts = re.split(r"^step \d+> ", output, flags=re.M)[1:]
    return [p.split("\n", 1)[1] if "\n" in p else "" for p in parts if p.startswith(command)]


def goal_and_distance(why: str) -> tuple[str, int]:
    goal = re.search(r"^goal \d+ of \d+: (\S+)$", why, re.M)
    distance = re.search(r"^  distance (\d+)", why, re.M)
    assert goal is not None and distance is not None, why
    return goal.group(1), int(distance.group(1))


def line_of(path: Path, text: str) -> int:
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if text in line:
            return number
    raise AssertionError(text)


# --- why ---------------------------------------------------------------------------------


def test_isr_why_names_the_refuel_contingency_and_its_distance_falls(tmp_path: Path) -> None:
    script = "call SearchForest\nnext\nset Fuel false\nnext\nwhy\nnext\nwhy\n"
    code, out = run_script(ISR, script, tmp_path)
    assert code == 0, out
    whys = answers(out, "why")
    seen = [goal_and_distance(w) for w in whys]
    assert [g for g, _ in seen] == ["contingency:refuel:liveness"] * 2
    assert [d for _, d in seen] == [1, 0]
    # in the playbook's own words: the contingency, its template and where it is written
    refuel = line_of(ISR, "name: refuel")
    assert f"← contingency refuel (7) @ {ISR}:{refuel}:5" in whys[0]
    assert "G F (!Fuel -> Refuel)" in whys[0]
    # the next move from R_o heads for R_CS and refuels; the map of R_o allows every
    # region, so nothing forbids the others, and SearchArea is forced off by the plays
    assert "next move: region R_CS, behaviors Refuel" in whys[0]
    region = whys[0].split("  region R_CS\n", 1)[1].split("  SearchArea", 1)[0]
    assert "forbidden" not in region
    assert "    R_o: safe and stays winning, but not a move of the strategy" in region
    search = whys[0].split("  SearchArea off, forced by the safety formulas\n", 1)[1]
    assert search.startswith("    on: forbidden by\n      behavior:SearchArea  G (SearchArea <->")
    assert "← play TrackTargetBC (4)" in search.split("\n")[2]


def test_corridor_distance_counts_down_to_the_goal(tmp_path: Path) -> None:
    playbook = tmp_path / "corridor.yaml"
    playbook.write_text(CORRIDOR, encoding="utf-8")
    code, out = run_script(playbook, "call Survey\n" + "next\nwhy\n" * 4, tmp_path)
    assert code == 0, out
    seen = [goal_and_distance(w) for w in answers(out, "why")]
    assert seen == [("play:Survey:liveness", d) for d in (3, 2, 1, 0)]
    # from B the map forbids D and E, and names the formula with its line
    first = answers(out, "why")[0]
    assert "    D, E: forbidden by\n      map:B  G (B -> X B | X A | X C)\n" in first
    assert "    A: safe and stays winning, but not a move of the strategy" in first


def test_harbor_why_names_the_play_and_the_map_that_forbids(tmp_path: Path) -> None:
    script = "call GuardBerths\nnext\nwhy\nnext\nwhy\n"
    code, out = run_script(HARBOR, script, tmp_path)
    assert code == 0, out
    whys = answers(out, "why")
    assert [goal_and_distance(w) for w in whys] == [
        ("play:GuardBerths:liveness", 1),
        ("play:GuardBerths:liveness", 0),
    ]
    guard = line_of(HARBOR, "GuardBerths:")
    assert f"← play GuardBerths (4) @ {HARBOR}:{guard}:3" in whys[0]
    assert "    Dock, BerthA: forbidden by\n      map:BerthB  G (BerthB -> " in whys[1]
    assert f"← map BerthB (1) @ {HARBOR}:" in whys[1]


@pytest.mark.parametrize("path", [ISR, HARBOR], ids=["isr", "harbor"])
def test_forbidden_values_are_forbidden_and_their_blockers_decide(path: Path) -> None:
    """Every value `why` calls forbidden has no safe move (checked in a fresh manager),
    and dropping the formulas it names allows it; a forced output has no allowed
    alternative."""
    ctrl = controller(path)
    game = fresh_game(path)
    ctx = game.context
    stepper = Stepper(ctrl)
    plays = stepper.plays
    checked = 0
    for k in range(6):
        stepper.call(plays[k % len(plays)])
        if k == 3:
            stepper.set(stepper.sensors[-1], False)
        why = stepper.why()
        values = dict(stepper.snapshot().values)
        world = {n: int(v) for n, v in _world(stepper).items()}
        at = ctx.minterm(values) & ctx.minterm(world, next=True)
        for output in why.outputs:
            var = ctrl.spec.variable(output.name)
            assert output.forced == all(a.status == "forbidden" for a in output.alternatives)
            for alt in output.alternatives:
                target = at & ctx.value_cube(var.name, _value_index(var, alt.value), next=True)
                allowed = ctx.conj([target, *(c.node for c in game.sys_safety)])
                if alt.status != "forbidden":
                    assert allowed != ctx.false, (output.name, alt)
                    continue
                assert allowed == ctx.false, (output.name, alt)
                named = {b.label for b in alt.blockers}
                assert named
                rest = [c.node for c in game.sys_safety if c.label not in named]
                assert ctx.conj([target, *rest]) != ctx.false, (output.name, alt, named)
                checked += 1
        stepper.next()
    assert checked > 10


def _world(stepper: Stepper) -> dict[str, int]:
    snapshot = stepper.snapshot()
    world = dict.fromkeys(stepper.plays, 0)
    world.update({p: 1 for p in snapshot.next_plays})
    world.update({s: int(v) for s, v in snapshot.next_sensors})
    return world


def _value_index(var: Variable, name: str) -> int:
    if var.kind == "enum":
        return var.values.index(name)
    return 1 if name in ("on", "true") else 0


# --- options -------------------------------------------------------------------------------


def _all_outputs(spec: GR1Spec) -> list[dict[str, int]]:
    outs = spec.outputs
    return [
        dict(zip((v.name for v in outs), combo, strict=True))
        for combo in itertools.product(*(range(v.low, v.high + 1) for v in outs))
    ]


@pytest.mark.parametrize("path", [ISR, HARBOR], ids=["isr", "harbor"])
def test_options_are_exactly_the_safe_winning_moves_and_hold_the_chosen_one(path: Path) -> None:
    ctrl = controller(path)
    game = fresh_game(path)
    ctx = game.context
    stepper = Stepper(ctrl)
    every = _all_outputs(ctrl.spec)
    plays = stepper.plays
    for k in range(5):
        stepper.call(plays[(2 * k) % len(plays)])
        options = stepper.options()
        values = dict(stepper.snapshot().values)
        world = _world(stepper)
        expected = set()
        for outputs in every:
            nxt = {**world, **outputs}
            safe = all(ctx.evaluate(c.node, values, nxt) for c in game.sys_safety)
            if safe and ctrl.in_domain(nxt):
                expected.add(tuple(sorted(outputs.items())))
        listed = {tuple(sorted(m.values)) for m in options.moves}
        assert options.total == len(expected) == len(options.moves)
        assert listed == expected
        # the strategy's marks are the moves of the goal's relation
        goal = stepper.snapshot().goal
        assert goal is not None
        for move in options.moves:
            nxt = {**world, **dict(move.values)}
            in_relation = ctrl.context.evaluate(ctrl.moves[goal.index], values, nxt)
            assert move.strategy == in_relation
        chosen = [m for m in options.moves if m.chosen]
        assert len(chosen) == 1 and options.moves[0] is chosen[0]
        taken = stepper.next()
        assert dict(chosen[0].values) == {
            n: v for n, v in taken.values if n in dict(chosen[0].values)
        }


def test_options_lists_the_chosen_move_that_next_takes(tmp_path: Path) -> None:
    code, out = run_script(HARBOR, "call InspectA\noptions\nnext\n", tmp_path)
    assert code == 0, out
    listing = answers(out, "options")[0]
    rows = [line for line in listing.splitlines() if line.startswith("  ") and "distance" in line]
    marked = [r for r in rows if r[2] == "*"]
    assert len(marked) == 1
    region = marked[0].split()[1]
    step_row = answers(out, "next")[0].splitlines()[0]
    assert step_row.split()[3] == region == "Channel"
    assert re.search(r"^\d+ moves keep the vehicle in its winning region$", listing, re.M)


# --- back and save ---------------------------------------------------------------------------


def test_back_restores_the_previous_state() -> None:
    stepper = Stepper(controller(ISR))
    stepper.call("TrackTargetBC")
    before = stepper.next()
    stepper.set("Target", True)
    after = stepper.next()
    assert after.view.behaviors == ("TrackTarget",)
    stepper.call(None)  # pending after the step: dropped by back
    back = stepper.back()
    assert back.values == before.values and back.state == before.state
    assert back.goal == before.goal and back.step == before.step
    assert [c.describe() for c in back.pending] == ["set Target true"]
    assert stepper.next() == after
    stepper.back()
    initial = stepper.back()
    assert stepper.steps == 0 and initial.step is None
    fresh = Stepper(controller(ISR)).snapshot()
    assert (initial.values, initial.state, initial.goal) == (fresh.values, fresh.state, fresh.goal)
    assert [c.describe() for c in initial.pending] == ["call TrackTargetBC"]
    assert initial.next_plays == ("TrackTargetBC",)
    with pytest.raises(StepperError, match="nothing to undo"):
        stepper.back()


def test_back_in_a_script_shows_the_previous_row_again(tmp_path: Path) -> None:
    code, out = run_script(ISR, "call SearchForest\nnext\nset DataOut true\nnext\nback\n", tmp_path)
    assert code == 0, out
    first = answers(out, "next")[0].splitlines()[:2]
    back = answers(out, "back")[0].splitlines()
    assert back[0] == "back to after step 0:"
    assert back[1:3] == first
    assert back[3] == "pending for step 1: set DataOut true"


SESSION = """\
call TrackTargetBC
next 3
set Target true
next 2
set Fuel false
next
call SearchForest
back
next 2
set Fuel true
set SearchForest true
next
set SearchForest false
next 2
why
save {out}
"""


@pytest.mark.parametrize("kind", ["symbolic", "explicit"])
def test_a_saved_scenario_replays_to_the_same_trace(tmp_path: Path, kind: str) -> None:
    """A session with calls, sets, a back and two plays at once (fallback, then
    resynchronisation), saved and replayed by `playcall simulate`: the same steps, state
    ids and events; with both executors (a controller file with and without the explicit
    machine)."""
    result = synthesize(load_spec(ISR).spec, explicit=kind == "explicit")
    ctrl = result.controller
    assert ctrl is not None
    if kind == "symbolic":
        ctrl = replace(ctrl, explicit=None)
    file = save_controller(ctrl, tmp_path / "isr.json")
    out = tmp_path / "session.yaml"
    code, text = run_script(file, SESSION.format(out=out), tmp_path)
    assert code == 0, text
    assert f"wrote {out}: 10 steps" in text
    # the same session through the library, for its executor's results
    session = StepSession(Stepper(ctrl))
    for line in SESSION.format(out=tmp_path / "library.yaml").splitlines():
        session.run(line)
    mine = [trace_step(ctrl, r, t).to_json() for t, r in enumerate(session.stepper.history)]
    assert any(s["events"] for s in mine) and any("resynchronized" in s["events"] for s in mine)
    replay = CliRunner().invoke(main, ["simulate", str(file), str(out), "--format", "json"])
    assert replay.exit_code == 0, replay.output
    steps = json.loads(replay.output)["steps"]
    assert steps == mine
    # the rows the script printed are the replay's steps
    rows = [a.splitlines() for a in answers(text, "next")]
    regions = [line.split()[3] for chunk in rows for line in chunk if re.match(r"^\s+\d+  ", line)]
    assert len(regions) == 11  # ten steps, and the one taken back
    assert regions[:5] + regions[6:] == [s["region"] for s in steps]


def test_a_saved_scenario_names_its_playbook(tmp_path: Path) -> None:
    out = tmp_path / "sub" / "walk.yaml"
    code, text = run_script(ISR, f"call SearchForest\nnext 3\nsave {out}\n", tmp_path)
    assert code == 0, text
    saved = out.read_text(encoding="utf-8")
    assert "steps: 3" in saved and "{at: 0, call: SearchForest}" in saved
    replay = CliRunner().invoke(main, ["simulate", str(out)])  # its `playbook:` key
    assert replay.exit_code == 0, replay.output
    assert replay.output.count("SearchForest") >= 3


# --- errors --------------------------------------------------------------------------------


def test_a_bad_command_stops_the_script_with_its_line(tmp_path: Path) -> None:
    code, out = run_script(ISR, "next\n\ncall SerchForest\nnext\n", tmp_path)
    assert code == 2
    assert "session.step:3:1: error [call]: unknown play 'SerchForest'" in out
    assert "did you mean SearchForest?" in out and "Traceback" not in out
    assert out.count("controller: state") == 2  # the banner and the one step before it
    code, out = run_script(ISR, "fly\n", tmp_path)
    assert code == 2 and "unknown command 'fly'" in out
    code, out = run_script(ISR, "set Fuel maybe\n", tmp_path)
    assert code == 2 and "'maybe' is not a value for Fuel" in out
    code, out = run_script(ISR, "save x.yaml\n", tmp_path)
    assert code == 2 and "nothing to save" in out and not (tmp_path / "x.yaml").exists()


def test_invalid_unrealizable_and_explicit_only_inputs(tmp_path: Path) -> None:
    script = tmp_path / "s.step"
    script.write_text("next\n", encoding="utf-8")
    bad = ROOT / "tests" / "playbooks" / "bad" / "isr-typos.yaml"
    result = CliRunner().invoke(main, ["step", str(bad), "--script", str(script)])
    assert result.exit_code == 2 and "error" in result.output
    unreal = ROOT / "tests" / "playbooks" / "unrealizable" / "far-mission-sensor.yaml"
    result = CliRunner().invoke(main, ["step", str(unreal), "--script", str(script)])
    assert result.exit_code == 1 and "UNREALIZABLE" in result.output
    explicit = synthesize(load_spec(ISR).spec, explicit=True).explicit
    assert explicit is not None
    v1 = save_controller(explicit, tmp_path / "v1.json")
    result = CliRunner().invoke(main, ["step", str(v1), "--script", str(script)])
    assert result.exit_code == 2 and "version 1 controller file" in result.output
    missing = CliRunner().invoke(main, ["step", str(ISR), "--script", str(tmp_path / "no")])
    assert missing.exit_code == 2 and "cannot read the script" in missing.output


def test_stdin_is_a_script() -> None:
    result = CliRunner().invoke(
        main, ["step", str(ISR)], input="call SearchForest\nnext\nquit\nnext\n"
    )
    assert result.exit_code == 0, result.output
    assert len(answers(result.output, "next")) == 1  # quit ends the session


# --- the prompt ------------------------------------------------------------------------------


def test_the_completer_knows_commands_plays_and_sensors() -> None:
    from prompt_toolkit.completion import CompleteEvent, NestedCompleter
    from prompt_toolkit.document import Document

    session = StepSession(Stepper(controller(ISR)))
    completer = NestedCompleter.from_nested_dict(session.completion_tree())

    def complete(text: str) -> set[str]:
        doc = Document(text, len(text))
        return {c.text for c in completer.get_completions(doc, CompleteEvent())}

    assert {"why", "which"} & complete("wh") == {"why"}
    assert complete("call Search") == {"SearchForest", "SearchForestPerimeter"}
    assert complete("set F") == {"Fuel"}
    assert complete("set Fuel f") == {"false"}


ANSI = re.compile(rb"\x1b\[[0-9;?]*[A-Za-z]")


def test_the_interactive_prompt_in_a_terminal() -> None:
    exe = Path(sys.executable).with_name("playcall")
    pid, fd = pty.fork()
    if pid == 0:  # pragma: no cover - the child
        os.environ["PROMPT_TOOLKIT_NO_CPR"] = "1"
        os.execv(str(exe), [str(exe), "step", str(ISR)])
    seen = b""

    def wait_for(token: bytes, timeout: float = 15.0) -> bool:
        """Read until ``token`` shows in what the terminal received since the last call."""
        nonlocal seen
        start = len(seen)
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            ready, _, _ = select.select([fd], [], [], 0.1)
            if not ready:
                continue
            try:
                chunk = os.read(fd, 65536)
            except OSError:
                return False
            seen += chunk
            if token in ANSI.sub(b"", seen[start:]):
                return True
        return False

    try:
        assert wait_for(b"step 0>"), seen
        os.write(fd, b"call TrackT")
        assert wait_for(b"TrackTargetBC"), seen  # the completion menu
        os.write(fd, b"\t\r")  # Tab takes the one completion: TrackTargetBC
        assert wait_for(b"pending for step 0: call TrackTargetBC"), seen
        os.write(fd, b"bogus\r")
        assert wait_for(b"unknown command 'bogus'"), seen  # reported; the session goes on
        os.write(fd, b"next\r")
        assert wait_for(b"step 1>"), seen
        os.write(fd, b"quit\r")
        _, status = os.waitpid(pid, 0)
    finally:
        os.close(fd)
    assert os.waitstatus_to_exitcode(status) == 0
    assert b"R_BC" in ANSI.sub(b"", seen)
