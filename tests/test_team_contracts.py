"""Contracts mode (docs/team.md, "Contracts mode"): every vehicle synthesized alone
against token contracts about its neighbours' outputs (one step late), each verified by
the independent verifier; the discharge proves that the guarantees imply the assumptions
the others rely on and the team constraints; the separately synthesized controllers,
composed, keep the constraints on seeded random runs (and the same vehicles without
contracts do not); a weakened guarantee is rejected by the discharge, naming the
vehicles and the formula; mode selection and refusals exit 2 from the real command."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import pytest

from playcall.fleet.loader import load_fleet
from playcall.team.contracts import (
    JOINT_MAX_STATE_BITS,
    ContractDecomposition,
    ContractError,
    ContractSynthesis,
    choose_mode,
    decompose,
    discharge,
    joint_state_bits,
    simulate_contracts,
    synthesize_contracts,
)
from playcall.team.coordinator import check_run
from playcall.team.model import AtMost
from playcall.team.product import TeamError, build_product, product_of_fleet
from playcall.verify.symbolic import verify_symbolic

ROOT = Path(__file__).resolve().parent.parent
TEAM = ROOT / "examples" / "isr" / "team.yaml"
ISR = ROOT / "examples" / "isr" / "playbook.yaml"
PLAYCALL = Path(sys.executable).with_name("playcall")
SEEDS = (0, 1, 2, 3, 4, 5)
STEPS = 80
UAVS = ("uav-1", "uav-2", "uav-3")


def _fleet(path: Path, n: int, constraints: str) -> Path:
    """A fleet of n ISR UAVs (the ISR playbook, its `vehicles:` list made n long)."""
    playbook = path.with_name(f"isr-{n}.yaml")
    ids = ", ".join(f"uav-{k}" for k in range(1, n + 1))
    text = ISR.read_text(encoding="utf-8")
    assert "vehicles: [uav-1, uav-2, uav-3]" in text
    playbook.write_text(text.replace("vehicles: [uav-1, uav-2, uav-3]", f"vehicles: [{ids}]"))
    vehicles = "\n".join(
        f"  uav-{k}: {{playbook: {playbook.name}, start: [{2 + k}, 6]}}" for k in range(1, n + 1)
    )
    path.write_text(
        f"fleet: isr-contracts-{n}\n"
        'key: "isr-demo-key-change-me-0123456789abcdef"\n'
        f"vehicles:\n{vehicles}\n"
        "teams:\n  bc-team: [uav-1, uav-2]\n"
        f"constraints:\n{constraints}",
        encoding="utf-8",
    )
    return path


# the shipped team's shared station (examples/isr/team.yaml) without its coverage, which
# contracts mode refuses; and separation over the building complex
SHARED = "  - name: one-at-cs\n    at_most: {count: 1, in: R_CS}\n"
APART = "  - name: bc-apart\n    separation: {team: bc-team, not_same_region: [R_BC]}\n"
LOCAL = (
    "  - name: leave-the-station\n"
    '    guarantee: "G (uav-3.R_CS & uav-3.Fuel & !uav-3.DataOut -> X uav-3.R_o) & G F uav-1.R_o"\n'
    "  - name: fuel-returns\n"
    '    assumption: "G F uav-1.Fuel & G F uav-2.Fuel"\n'
)


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    base = tmp_path_factory.mktemp("contracts")
    return {
        "shared": _fleet(base / "shared.yaml", 3, SHARED),
        "mixed": _fleet(base / "mixed.yaml", 3, SHARED + APART + LOCAL),
        "large": _fleet(base / "large.yaml", 9, SHARED),
        "large-coverage": _fleet(
            base / "large-coverage.yaml",
            9,
            SHARED + "  - coverage: {team: bc-team, region: R_BC, while: TrackTargetBC}\n",
        ),
        "relating": _fleet(
            base / "relating.yaml", 3, '  - guarantee: "G !(uav-1.R_F & uav-2.R_F)"\n'
        ),
    }


@pytest.fixture(scope="module")
def shared(files: dict[str, Path]) -> ContractSynthesis:
    decomposition = decompose(product_of_fleet(load_fleet(files["shared"])))
    return synthesize_contracts(decomposition)


@pytest.fixture(scope="module")
def mixed(files: dict[str, Path]) -> ContractSynthesis:
    decomposition = decompose(product_of_fleet(load_fleet(files["mixed"])))
    return synthesize_contracts(decomposition)


def _run(cli: Sequence[str], cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(PLAYCALL), *cli], capture_output=True, text=True, cwd=cwd, timeout=120, check=False
    )


# --- synthesis, verification, discharge ------------------------------------------------


def test_each_vehicle_is_synthesized_alone_and_verified(shared: ContractSynthesis) -> None:
    decomposition = shared.decomposition
    assert decomposition.vehicles == UAVS
    (ring,) = decomposition.rings
    assert (ring.region, ring.vehicles, ring.holder) == ("R_CS", UAVS, "uav-1")
    assert shared.realizable and shared.ok
    controllers = shared.controllers()
    assert set(controllers) == set(UAVS)
    # independent BDD managers, one per vehicle
    managers = {id(c.context.bdd) for c in controllers.values()}
    assert len(managers) == 3
    for vehicle, controller in controllers.items():
        contract = decomposition.contract(vehicle)
        assert controller.spec == contract.spec
        # each spec is the vehicle's playbook plus its contract, nothing of the others'
        names = {v.name for v in contract.spec.variables}
        pred = ring.predecessor(vehicle)
        assert {"region", "one-at-cs.tok", "one-at-cs.held", f"{pred}.one-at-cs.tok"} <= names
        assert not any(n.startswith("uav-") and not n.startswith(pred) for n in names)
        labels = {f.label for _, items in contract.spec.parts() for f in items}
        assert {
            "contract:one-at-cs:enter",
            "contract:one-at-cs:release",
            "contract:one-at-cs:pred-passes",
        } <= labels
        # the pipeline's verification and the verifier once more, on its own
        result = shared.results[vehicle]
        assert result.verification is not None and result.verification.ok  # type: ignore[attr-defined]
        assert verify_symbolic(controller).ok


def test_the_discharge_proves_every_obligation(shared: ContractSynthesis) -> None:
    proof = shared.discharge
    assert proof.ok, [o.message() for o in proof.failures]
    kinds = [(o.kind, o.vehicle, o.neighbour) for o in proof.obligations]
    # every vehicle's assumptions about its predecessor in the ring, and the constraint
    for vehicle, pred in (("uav-1", "uav-3"), ("uav-2", "uav-1"), ("uav-3", "uav-2")):
        assert ("init", vehicle, pred) in kinds
        assert kinds.count(("liveness", vehicle, pred)) == 2
    constraint = [o for o in proof.obligations if o.kind == "constraint"]
    assert [o.constraint for o in constraint] == ["one-at-cs"]
    passes = next(
        o for o in proof.obligations if o.vehicle == "uav-2" and o.label.endswith("pred-passes")
    )
    assert passes.renamed == "□◇(¬uav-1.one-at-cs.tok)"
    assert proof.reachable > 0 and proof.bits == 18


def test_composed_runs_keep_the_shared_station(shared: ContractSynthesis) -> None:
    visits = 0
    for seed in SEEDS:
        result = simulate_contracts(
            shared.decomposition, shared.controllers(), steps=STEPS, seed=seed
        )
        assert not result.fallbacks
        checks = check_run(result.run)  # type: ignore[arg-type]
        assert all(c.held for c in checks), [(c.constraint.name, c.violations) for c in checks]
        steps = result.run.steps  # type: ignore[attr-defined]
        assert len(steps) == STEPS + 1
        for step, tokens in zip(steps, result.tokens, strict=True):
            at_cs = step.in_region("R_CS")
            assert len(at_cs) <= 1, (seed, step.step)
            assert len(tokens["one-at-cs"]) <= 1
            assert set(at_cs) <= set(tokens["one-at-cs"])
            visits += len(at_cs)
        # the token goes round: bounded holding, and each pass taken at once
        assert result.passes["one-at-cs"] >= STEPS // (3 * 3)
    assert visits > 0  # the station is used, so the check is not empty


def test_without_contracts_the_same_runs_share_the_station(shared: ContractSynthesis) -> None:
    """Negative control: the same playbooks synthesized alone without the contracts,
    composed and driven alike, put two UAVs in R_CS (so the checks above can fail)."""
    product = shared.decomposition.product
    free = decompose(build_product([(m.vehicle, m.playbook) for m in product.members], []))
    controllers = synthesize_contracts(free).controllers()
    broken = 0
    for seed in SEEDS:
        result = simulate_contracts(free, controllers, steps=STEPS, seed=seed)
        (check,) = check_run(result.run, product.constraints)  # type: ignore[arg-type]
        broken += len(check.violations)
    assert broken > 0


def test_separation_and_local_formulas(mixed: ContractSynthesis) -> None:
    decomposition = mixed.decomposition
    assert [r.key for r in decomposition.rings] == ["one-at-cs", "bc-apart:R_BC"]
    assert mixed.ok, [o.message() for o in mixed.discharge.failures]
    assert [o.constraint for o in mixed.discharge.obligations if o.kind == "constraint"] == [
        "one-at-cs",
        "bc-apart",
    ]
    # a team formula goes, piece by piece, to the vehicle it speaks of
    assert decomposition.contract("uav-3").local == ("leave-the-station",)
    assert decomposition.contract("uav-1").local == ("leave-the-station", "fuel-returns")
    uav3 = decomposition.contract("uav-3").spec
    assert any(f.label.startswith("team:leave-the-station") for f in uav3.sys_safety)
    for seed in SEEDS[:3]:
        result = simulate_contracts(decomposition, mixed.controllers(), steps=STEPS, seed=seed)
        assert not result.fallbacks
        checks = check_run(result.run)  # type: ignore[arg-type]
        assert all(c.held for c in checks), [(c.constraint.name, c.violations) for c in checks]


# --- a broken decomposition ------------------------------------------------------------


def _weakened(
    decomposition: ContractDecomposition, vehicle: str, what: str
) -> ContractDecomposition:
    spec = decomposition.contract(vehicle).spec
    kept = tuple(f for f in spec.sys_safety if f.label != f"contract:one-at-cs:{what}")
    assert len(kept) == len(spec.sys_safety) - 1
    return decomposition.with_spec(vehicle, dataclasses.replace(spec, sys_safety=kept))


def test_a_weakened_guarantee_is_rejected(shared: ContractSynthesis) -> None:
    """uav-1 without its bounded release: its own spec is still realizable and its
    controller verified (nothing local is wrong), but uav-2's assumption that uav-1
    passes the token on is not discharged."""
    broken = _weakened(shared.decomposition, "uav-1", "release")
    alone = synthesize_contracts(broken)
    assert alone.results["uav-1"].realizable  # type: ignore[attr-defined]
    assert alone.results["uav-1"].verification.ok  # type: ignore[attr-defined]
    proof = alone.discharge
    assert not proof.ok and not alone.ok
    failed = {(o.vehicle, o.neighbour, o.renamed) for o in proof.failures}
    assert ("uav-2", "uav-1", "□◇(¬uav-1.one-at-cs.tok)") in failed
    message = next(o.message() for o in proof.failures if o.vehicle == "uav-2")
    assert "uav-2 assumes" in message and "the guarantees of uav-1 do not imply it" in message
    assert "□◇(¬uav-1.one-at-cs.tok)" in message
    assert "uav-1.one-at-cs.tok=1" in message  # a reachable state where it holds on


def test_a_token_that_can_be_created_breaks_the_constraint(shared: ContractSynthesis) -> None:
    proof = discharge(_weakened(shared.decomposition, "uav-3", "acquire"))
    (failure,) = [o for o in proof.failures if o.kind == "constraint"]
    assert failure.constraint == "one-at-cs"
    assert "team constraint one-at-cs is not implied" in failure.message()
    assert "uav-3.one-at-cs.tok=1" in failure.message()


# --- modes and refusals ----------------------------------------------------------------


def test_mode_selection(files: dict[str, Path]) -> None:
    small = product_of_fleet(load_fleet(files["shared"]))
    large = product_of_fleet(load_fleet(files["large"]))
    assert joint_state_bits(small) == 3 * 14 <= JOINT_MAX_STATE_BITS < joint_state_bits(large)
    assert choose_mode(small, None)[0] == "joint"
    assert choose_mode(large, None)[0] == "contracts"
    assert choose_mode(large, "joint") == ("joint", "asked")
    joint = _run(["team", "check", str(files["shared"])])
    assert joint.returncode == 0, joint.stderr
    assert "joint controller of uav-1, uav-2, uav-3" in joint.stdout
    contracts = _run(["team", "check", str(files["large"])])
    assert contracts.returncode == 0, contracts.stdout + contracts.stderr
    assert "REALIZABLE and discharged, contracts of uav-1" in contracts.stdout
    assert "126 joint state bits > 120" in contracts.stdout
    assert "uav-9 -> uav-1" in contracts.stdout


def test_contracts_commands(files: dict[str, Path]) -> None:
    checked = _run(["team", "check", str(files["shared"]), "--mode", "contracts"])
    assert checked.returncode == 0, checked.stdout + checked.stderr
    out = checked.stdout
    assert "REALIZABLE and discharged" in out and "every obligation holds" in out
    assert out.count("yes         ") >= 3  # realizable, for each vehicle
    simulated = _run(
        ["team", "simulate", str(files["shared"]), "--mode", "contracts", "--steps", "40"]
    )
    assert simulated.returncode == 0, simulated.stderr
    assert "one-at-cs: held at every step" in simulated.stdout
    as_json = _run(
        ["team", "simulate", str(files["shared"]), "--mode", "contracts", "--format", "json"]
    )
    assert as_json.returncode == 0, as_json.stderr
    data = json.loads(as_json.stdout)
    assert data["mode"] == "contracts" and data["fallbacks"] == []
    assert {c["constraint"]: c["held"] for c in data["checks"]} == {"one-at-cs": True}
    spec = _run(["team", "spec", str(files["shared"]), "--mode", "contracts"])
    assert spec.returncode == 0 and spec.stdout.count("# uav-") == 3
    assert "uav-1.one-at-cs.tok" in spec.stdout


def test_contracts_refusals_exit_2(files: dict[str, Path]) -> None:
    coverage = _run(["team", "check", str(TEAM), "--mode", "contracts"])
    assert coverage.returncode == 2
    assert "coverage bc-watched" in coverage.stderr and "team.yaml:28:5" in coverage.stderr
    assert "use --mode joint" in coverage.stderr and "Traceback" not in coverage.stderr
    default = _run(["team", "check", str(files["large-coverage"])])
    assert default.returncode == 2
    assert "contracts mode is the default" in default.stderr
    assert "`--mode joint` forces joint synthesis" in default.stderr
    relating = _run(["team", "simulate", str(files["relating"]), "--mode", "contracts"])
    assert relating.returncode == 2
    assert "relates uav-1, uav-2" in relating.stderr and "--mode joint" in relating.stderr
    explain = _run(["team", "explain", str(files["shared"]), "--mode", "contracts"])
    assert explain.returncode == 2 and "--mode joint" in explain.stderr
    bogus = _run(["team", "check", str(files["shared"]), "--mode", "both"])
    assert bogus.returncode == 2 and "'both' is not one of 'joint', 'contracts'" in bogus.stderr


def test_library_refusals(files: dict[str, Path]) -> None:
    product = product_of_fleet(load_fleet(TEAM))
    with pytest.raises(ContractError, match=r"coverage bc-watched .* use --mode joint"):
        decompose(product)
    members = [(v, product.member(v).playbook) for v in UAVS]
    with pytest.raises(TeamError, match="hold bound"):
        decompose(build_product(members, [AtMost("cs", 1, "R_CS", UAVS)]), hold_bound=0)


def test_benchmark_contracts_rows() -> None:
    """benchmarks/team.py's contracts cell: every vehicle verified and the contracts
    discharged, next to joint synthesis of the same constraint. No times asserted."""
    from benchmarks import team

    cell = team.contracts_worker(2)
    assert cell["status"] == "ok", cell
    assert cell["realizable"] and cell["verified"] and cell["discharged"]
    assert cell["vehicles"] == 2 and cell["joint_realizable"]
