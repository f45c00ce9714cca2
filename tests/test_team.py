"""Team constraints in joint mode (docs/team.md): the shipped team is realizable and its
joint controller verified; random fleet runs keep at_most and coverage at every step,
and the same playbooks without the constraints do not (so the checks can fail); the
impossible coverage is explained in team terms; bad constraints get exit 2 with their
line from the real command."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import pytest

from playcall.controller.symbolic import SymbolicController
from playcall.fleet.loader import load_fleet
from playcall.team.coordinator import TeamRun, TeamStep, check_run, simulate_team
from playcall.team.joint import explain_team, synthesize_team
from playcall.team.model import AtMost, Coverage
from playcall.team.product import TeamProduct, build_product, product_of_fleet
from playcall.verify.symbolic import verify_symbolic

ROOT = Path(__file__).resolve().parent.parent
TEAM = ROOT / "examples" / "isr" / "team.yaml"
IMPOSSIBLE = ROOT / "tests" / "teams" / "impossible-coverage.yaml"
DECONFLICTED = ROOT / "tests" / "teams" / "deconflicted.yaml"
ISR = ROOT / "examples" / "isr" / "playbook.yaml"
UGV = ROOT / "examples" / "mixed" / "ugv.yaml"
PLAYCALL = Path(sys.executable).with_name("playcall")
SEEDS = (0, 1, 2, 3, 4, 5)
STEPS = 80
BC_TEAM = ("uav-1", "uav-2")
JSON = ["--format", "json"]


@pytest.fixture(scope="module")
def team() -> tuple[TeamProduct, SymbolicController]:
    product = product_of_fleet(load_fleet(TEAM))
    result = synthesize_team(product)
    assert result.realizable and result.controller is not None
    return product, result.controller


@pytest.fixture(scope="module")
def free(team: tuple[TeamProduct, SymbolicController]) -> tuple[TeamProduct, SymbolicController]:
    """The same vehicles and playbooks without any team constraint."""
    product, _ = team
    members = [(m.vehicle, m.playbook) for m in product.members]
    unconstrained = build_product(members, [], name="isr-team-free")
    result = synthesize_team(unconstrained)
    assert result.realizable and result.controller is not None
    return unconstrained, result.controller


def _run(cli: Sequence[str], cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(PLAYCALL), *cli], capture_output=True, text=True, cwd=cwd, timeout=120, check=False
    )


# --- joint check -------------------------------------------------------------------------


def test_isr_team_is_realizable_and_verified(team: tuple[TeamProduct, SymbolicController]) -> None:
    product, controller = team
    assert product.vehicles == ("uav-1", "uav-2", "uav-3")
    assert [c.name for c in product.constraints] == [
        "one-at-cs",
        "bc-watched",
        "refuel-to-full",
        "refuelling-ends",
    ]
    at_most, coverage = product.constraints[:2]
    assert isinstance(at_most, AtMost) and at_most.vehicles == product.vehicles
    assert isinstance(coverage, Coverage) and coverage.vehicles == BC_TEAM
    # the team constraints are part of the spec the controller is verified against
    labels = {f.label for _, items in controller.spec.parts() for f in items}
    team_labels = {label for label in labels if label.startswith("team:")}
    assert {"team:one-at-cs", "team:bc-watched:hold", "team:bc-watched:reach"} <= team_labels
    assert {label.split(":")[1] for label in team_labels} == {
        "one-at-cs",
        "bc-watched",
        "refuel-to-full",
        "refuelling-ends",
    }
    verdict = verify_symbolic(controller)
    assert verdict.ok, verdict.summary()
    assert verdict.goals == len(controller.spec.sys_liveness) == 13


def test_verifier_rejects_a_controller_that_ignores_the_shared_station(
    team: tuple[TeamProduct, SymbolicController], free: tuple[TeamProduct, SymbolicController]
) -> None:
    """The verification is not vacuous: the unconstrained controller, checked against the
    spec with at_most (same variables, same goals), fails on one-at-cs."""
    product, _ = team
    free_product, free_controller = free
    assert verify_symbolic(free_controller).ok
    at_most = [c for c in product.constraints if isinstance(c, AtMost)]
    members = [(m.vehicle, m.playbook) for m in free_product.members]
    with_at_most = build_product(members, at_most, name="isr-team-free")
    claimed = dataclasses.replace(free_controller, spec=with_at_most.spec)
    verdict = verify_symbolic(claimed)
    assert not verdict.ok
    broken = {f for v in verdict.violations for f in v.formulas}
    assert broken and all(f.startswith("team:one-at-cs (team one-at-cs @ ") for f in broken)
    assert {v.kind for v in verdict.violations} == {"safety"}


def test_team_check_command(tmp_path: Path) -> None:
    done = _run(["team", "check", str(TEAM)])
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert "REALIZABLE, joint controller of uav-1, uav-2, uav-3" in out
    assert "one-at-cs: at most 1 of uav-1, uav-2, uav-3 in R_CS (line 25)" in out
    assert "bc-watched: while bc-team run TrackTargetBC, a vehicle of bc-team in R_BC" in out
    assert "verified symbolically" in out


# --- random fleet runs -------------------------------------------------------------------


def _called(step: TeamStep) -> bool:
    return all(step.views[v].play == "TrackTargetBC" for v in BC_TEAM)


def _covered(step: TeamStep) -> bool:
    return any(step.views[v].region == "R_BC" for v in BC_TEAM)


def _calls(run: TeamRun) -> list[tuple[int, int]]:
    """The maximal stretches [start, end) of steps in which bc-team runs TrackTargetBC."""
    out: list[tuple[int, int]] = []
    steps = run.steps
    t = 0
    while t < len(steps):
        if not _called(steps[t]):
            t += 1
            continue
        u = t
        while u < len(steps) and _called(steps[u]):
            u += 1
        out.append((t, u))
        t = u
    return out


def _low_fuel(step: TeamStep) -> int:
    return sum(1 for view in step.views.values() if dict(view.sensors).get("Fuel") == 0)


@pytest.mark.parametrize("seed", SEEDS)
def test_random_runs_keep_the_team_constraints(
    team: tuple[TeamProduct, SymbolicController], seed: int
) -> None:
    """Checked on the vehicles' regions directly (not through the compiled formulas):
    never two UAVs in R_CS; while bc-team tracks, R_BC once covered stays covered, and
    a call of five steps or more is covered at some step of it."""
    product, controller = team
    run = simulate_team(product, controller, steps=STEPS, seed=seed)
    assert len(run.steps) == STEPS + 1
    assert run.fallbacks == ()  # the random environment keeps the assumptions
    for step in run.steps:
        assert len(step.in_region("R_CS")) <= 1, (seed, step.step, step.in_region("R_CS"))
    for before, after in zip(run.steps, run.steps[1:], strict=False):
        if _called(before) and _covered(before) and _called(after):
            assert _covered(after), (seed, after.step)
    for start, end in _calls(run):
        if end - start >= 5:
            assert any(_covered(s) for s in run.steps[start:end]), (seed, start, end)
    # the same verdict from the explicit evaluator on the compiled formulas
    assert all(c.held for c in check_run(run)), seed


def test_random_runs_are_not_trivial(team: tuple[TeamProduct, SymbolicController]) -> None:
    """Over the seeds, UAVs are low on fuel at the same time, the station is used, and
    bc-team tracks with R_BC covered: the constraints are tested where they bite."""
    product, controller = team
    runs = [simulate_team(product, controller, steps=STEPS, seed=seed) for seed in SEEDS]
    steps = [s for run in runs for s in run.steps]
    assert sum(_low_fuel(s) >= 2 for s in steps) >= 10
    assert len({v for s in steps for v in s.in_region("R_CS")}) == 3
    assert sum(_called(s) and _covered(s) for s in steps) >= 50


def test_without_the_constraints_the_same_runs_break_them(
    team: tuple[TeamProduct, SymbolicController], free: tuple[TeamProduct, SymbolicController]
) -> None:
    """The negative control: the unconstrained team's controller, under the same seeds,
    puts two UAVs in R_CS and lets R_BC go uncovered during a call; the checks see it."""
    product, _ = team
    free_product, free_controller = free
    doubled: list[int] = []
    uncovered: list[int] = []
    for seed in SEEDS:
        run = simulate_team(free_product, free_controller, steps=STEPS, seed=seed)
        if any(len(s.in_region("R_CS")) > 1 for s in run.steps):
            doubled.append(seed)
        checks = {c.constraint.name: c for c in check_run(run, product.constraints)}
        assert checks["one-at-cs"].held == (seed not in doubled)
        if not checks["bc-watched"].held:
            uncovered.append(seed)
            step = run.steps[checks["bc-watched"].violations[0]]
            previous = run.steps[step.step - 1]
            assert _called(previous) and _covered(previous) and _called(step)
            assert not _covered(step)
    assert doubled, "no seed put two UAVs in R_CS without the constraint"
    assert uncovered, "no seed left R_BC uncovered without the constraint"


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_separation_and_formulas_hold_in_random_runs(seed: int) -> None:
    """tests/teams/deconflicted.yaml (every kind at once): checked on the regions; the
    unconstrained team breaks separation and the formula under the same seeds."""
    product = product_of_fleet(load_fleet(DECONFLICTED))
    assert [c.kind for c in product.constraints] == [
        "at_most",
        "coverage",
        "separation",
        "guarantee",
    ]
    result = synthesize_team(product)
    assert result.realizable and result.controller is not None
    assert result.synthesis.verification.ok
    run = simulate_team(product, result.controller, steps=STEPS, seed=seed)
    assert run.fallbacks == ()
    for step in run.steps:
        assert len(step.in_region("R_CS")) <= 1
        assert set(BC_TEAM) - set(step.in_region("R_BC")), (seed, step.step)
        assert len(step.in_region("R_F")) < 3, (seed, step.step)
    assert all(c.held for c in check_run(run)), seed


def test_without_constraints_separation_and_formula_break() -> None:
    product = product_of_fleet(load_fleet(DECONFLICTED))
    members = [(m.vehicle, m.playbook) for m in product.members]
    free_product = build_product(members, [], name="free")
    free = synthesize_team(free_product).controller
    assert free is not None
    broken: set[str] = set()
    for seed in SEEDS:
        run = simulate_team(free_product, free, steps=STEPS, seed=seed)
        broken |= {c.constraint.name for c in check_run(run, product.constraints) if not c.held}
    assert {"one-at-cs", "bc-apart", "one-stays-out"} <= broken


# --- explain --------------------------------------------------------------------------


def test_impossible_coverage_is_explained_in_team_terms() -> None:
    product = product_of_fleet(load_fleet(IMPOSSIBLE))
    result = explain_team(product)
    assert not result.realizable
    explanation = result.explanation
    assert explanation.minimal
    kinds = {(e.kind, e.name) for e in explanation.core}
    assert ("team", "bc-watched-by-both") in kinds
    assert any(kind == "contingency" and name.endswith(".refuel") for kind, name in kinds)
    (constraint,) = result.core_constraints()
    assert isinstance(constraint, Coverage)
    assert constraint.location is not None and constraint.location.line == 16
    assert [s.code for s in result.suggestions] == ["team-coverage-conflict"]
    cp = explanation.counterplay
    assert cp is not None and cp.reason == "liveness" and cp.loop_start is not None
    # the loop: both UAVs are called to track, and one of them is out of fuel, so they
    # cannot both stay over R_BC
    for step in cp.steps[cp.loop_start :]:
        views = product.views(dict(step.values))
        assert all(views[v].play == "TrackTargetBC" for v in BC_TEAM)
        assert any(dict(views[v].sensors)["Fuel"] == 0 for v in BC_TEAM)
    # removing the constraint from the core makes the team realizable
    members = [(m.vehicle, m.playbook) for m in product.members]
    assert synthesize_team(build_product(members, [])).realizable
    one = dataclasses.replace(constraint, count=1)
    assert synthesize_team(build_product(members, [one])).realizable


def test_team_explain_command() -> None:
    done = _run(["team", "explain", str(IMPOSSIBLE.relative_to(ROOT))])
    assert done.returncode == 1, done.stderr
    out = done.stdout
    assert "UNREALIZABLE, joint controller of uav-1, uav-2" in out
    assert (
        "team constraint bc-watched-by-both: while bc-team run TrackTargetBC, 2 vehicles of "
        "bc-team in R_BC (tests/teams/impossible-coverage.yaml:16:5)"
    ) in out
    assert "Counter-play:" in out and "repeat forever" in out
    assert "fix: lower its count to 1, or add a vehicle to bc-team" in out


# --- bad constraints --------------------------------------------------------------------

HEAD = """\
fleet: bad
key: "isr-demo-key-change-me-0123456789abcdef"
vehicles:
  uav-1: {{playbook: {isr}, start: [5, 6]}}
  uav-2: {{playbook: {isr}, start: [5, 8]}}
  ugv-1: {{playbook: {ugv}, start: [2, 9]}}
teams:
  bc-team: [uav-1, uav-2]
constraints:
"""
FIRST_LINE = HEAD.count("\n") + 1

BAD = [
    pytest.param(
        "  - at_most: {count: 1, in: R_CS, vehicles: [uav-1, uav-3]}",
        "constraints[0].at_most.vehicles[1]",
        "uav-3 is not a vehicle of the fleet; did you mean uav-2?",
        id="unknown-vehicle",
    ),
    pytest.param(
        '  - guarantee: "G !(uav-1.R_CS & uav1.R_CS)"',
        "constraints[0].guarantee",
        "'uav1.R_CS' in team guarantee guarantee-1: uav1 is not a vehicle of the fleet; "
        "did you mean uav-1?",
        id="unknown-vehicle-in-formula",
    ),
    pytest.param(
        "  - at_most: {count: 1, in: R_CS, vehicles: [uav-1, ugv-1]}",
        "constraints[0].at_most.in",
        "R_CS is not a region of ugv-1's playbook ugv-patrol",
        id="region-not-in-playbook",
    ),
    pytest.param(
        "  - coverage: {team: bc-team, region: R_BC, while: TrackTargetBC, count: 3}",
        "constraints[0].coverage.count",
        "coverage needs 3 vehicles in R_BC, but team bc-team has 2",
        id="coverage-above-team-size",
    ),
    pytest.param(
        "  - at_most: {count: 2, in: R_CS, team: bc-team}",
        "constraints[0].at_most.count",
        "at most 2 of 2 vehicles in R_CS always holds",
        id="at-most-not-below-team-size",
    ),
    pytest.param(
        "  - at_most: {count: 1, in: R_CS, team: bc-team, colour: red}",
        "constraints[0].at_most.colour",
        "unknown key 'colour' in at_most",
        id="unknown-key",
    ),
    pytest.param(
        "  - {name: one, at_mots: {count: 1, in: R_CS, team: bc-team}}",
        "constraints[0].at_mots",
        "unknown key 'at_mots' in a team constraint; did you mean 'at_most'?",
        id="misspelt-kind",
    ),
    pytest.param(
        "  - coverage: {team: bc-team, region: R_BC, while: TrackTargetB}",
        "constraints[0].coverage.while",
        "has no play TrackTargetB; did you mean TrackTargetBC?",
        id="unknown-play",
    ),
]


def _fleet_file(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "bad-team.yaml"
    path.write_text(HEAD.format(isr=ISR, ugv=UGV) + body + "\n", encoding="utf-8")
    return path


@pytest.mark.parametrize(("body", "field", "message"), BAD)
def test_bad_constraint_exit_2_with_line(
    tmp_path: Path, body: str, field: str, message: str
) -> None:
    path = _fleet_file(tmp_path, body)
    done = _run(["team", "check", path.name], cwd=tmp_path)
    assert done.returncode == 2, (done.stdout, done.stderr)
    assert "Traceback" not in done.stderr
    first = done.stderr.splitlines()[0]
    assert first.startswith(f"{path.name}:{FIRST_LINE}:"), first
    assert f"[{field}]" in first and message in first, first
    assert "fix:" in done.stderr


def test_bad_constraints_are_reported_all_at_once(tmp_path: Path) -> None:
    bodies = [str(p.values[0]) for p in BAD if p.id != "misspelt-kind"]
    path = _fleet_file(tmp_path, "\n".join(bodies))
    done = _run(["team", "check", str(path)])
    assert done.returncode == 2
    lines = [line for line in done.stderr.splitlines() if ": error [" in line]
    assert [int(line.split(":")[1]) for line in lines] == [
        FIRST_LINE + k for k in range(len(bodies))
    ]
    assert done.stderr.rstrip().endswith(f"{len(bodies)} errors")


# --- the benchmark rows ------------------------------------------------------------------


def test_benchmark_team_rows() -> None:
    """benchmarks/team.py and the engine table's team rows build the products they say
    (n UAVs, n times the ISR playbook's variables); one worker cell reports a verified
    controller. No times are asserted (they go into benchmarks/README.md)."""
    from benchmarks import run, team

    rows = [r for r in run.FULL_ROWS if r.family == "team"]
    assert [r.size for r in rows] == ["2", "3", "4"]
    for row in rows:
        n = int(row.params["n"])
        spec = run.build_spec(row, "generated")
        assert (len(spec.inputs), len(spec.outputs)) == (7 * n, 6 * n)
        labels = {f.label for _, items in spec.parts() for f in items}
        assert {"team:one-at-cs", "team:bc-watched:reach"} <= labels
        free = team.isr_team_spec(n, constrained=False)
        assert not any(f.label.startswith("team:") for _, items in free.parts() for f in items)
    cell = team.worker(2, True)
    assert cell["status"] == "ok", cell
    assert cell["realizable"] and cell["verified"] and cell["goals"] == 9


def test_team_json_outputs() -> None:
    explained = _run(["team", "explain", str(IMPOSSIBLE), "--format", "json"])
    assert explained.returncode == 1
    data = json.loads(explained.stdout)
    assert data["realizable"] is False
    assert data["team"]["core_constraints"] == ["bc-watched-by-both"]
    assert "team-coverage-conflict" in [s["code"] for s in data["suggestions"]]
    simulated = _run(["team", "simulate", str(TEAM), "--steps", "30", "--seed", "2", *JSON])
    assert simulated.returncode == 0, simulated.stderr
    run = json.loads(simulated.stdout)
    assert len(run["steps"]) == 31
    assert {c["constraint"]: c["held"] for c in run["checks"]} == {
        "one-at-cs": True,
        "bc-watched": True,
        "refuel-to-full": True,
        "refuelling-ends": True,
    }
    for step in run["steps"]:
        assert [v["region"] for v in step["vehicles"].values()].count("R_CS") <= 1
