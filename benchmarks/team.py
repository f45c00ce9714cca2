"""Joint team synthesis: how the cost grows with the team size (docs/team.md).

``.venv/bin/python benchmarks/team.py [--sizes 2,3,4] [--repeat N] [--json [PATH]]
[--timeout S]`` prints one Markdown row per team size n: n UAVs of the ISR playbook
(``examples/isr/playbook.yaml``) under the constraints of ``examples/isr/team.yaml``:
at most one of the n in R_CS (``one-at-cs``), and while uav-1 and uav-2 run
TrackTargetBC, one of them is in R_BC (``bc-watched``). For comparison, the same n UAVs
without any constraint (``free``): the product alone, no coordination.

Each cell runs in a fresh worker process (peak memory is ``getrusage`` of that process,
as in ``run.py``) and does what ``playcall team check`` does: build the product, solve
it, build the symbolic controller and verify it with the independent symbolic verifier
(``playcall.pipeline.synthesize``, explicit machine off). Columns: the product's inputs
and outputs (bits), realizability, strategy (the controller's move relations) and
verification times, the controller's BDD nodes, the solver's peak of live BDD nodes, and
the peak resident memory. ``--repeat N``: medians of N runs, largest peak.

The second table (``--contract-sizes``, default 2,3,4,8; '' skips it) compares joint
synthesis with contracts mode (docs/team.md, "Contracts mode") on n UAVs sharing R_CS
(``one-at-cs`` only: contracts mode refuses coverage): the joint controller's time and
size (not run above 8 UAVs), and contracts mode's whole time (decomposition, discharge,
every vehicle synthesized and verified alone), its slowest vehicle, the discharge and
the composed guarantees' state bits and reachable states (:func:`contracts_worker`).

The engine table of ``run.py`` has the same specs as its ``team`` rows (playcall next to
omega); :func:`isr_team_spec` builds them.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

ISR = ROOT / "examples" / "isr" / "playbook.yaml"
RESULT_MARK = "@@team-result "
SIZES = (2, 3, 4)
CONTRACT_SIZES = (2, 3, 4, 8)


def isr_team_product(n: int, *, constrained: bool = True, shared_only: bool = False) -> Any:
    """The joint product of ``n`` ISR UAVs (``uav-1`` ... ``uav-n``), with the team
    constraints of ``examples/isr/team.yaml`` (``constrained``) or without any;
    ``shared_only``: only its shared station ``one-at-cs`` (what contracts mode
    decomposes; it refuses coverage)."""
    from playcall.playbook import load_playbook
    from playcall.team.model import AtMost, Coverage, TeamConstraint
    from playcall.team.product import build_product

    if n < 2:
        raise ValueError("a team has at least 2 vehicles")
    playbook = load_playbook(ISR)
    ids = tuple(f"uav-{k}" for k in range(1, n + 1))
    constraints: list[TeamConstraint] = (
        [
            AtMost("one-at-cs", 1, "R_CS", ids),
            Coverage("bc-watched", "R_BC", "TrackTargetBC", ids[:2], 1, "bc-team"),
        ]
        if constrained
        else []
    )
    if shared_only:
        constraints = constraints[:1]
    name = f"isr-team-{n}" if constrained else f"isr-free-{n}"
    if shared_only:
        name = f"isr-shared-{n}"
    return build_product([(v, playbook) for v in ids], constraints, name=name)


def isr_team_spec(n: int, *, constrained: bool = True) -> Any:
    """The GR1Spec of :func:`isr_team_product`."""
    return isr_team_product(n, constrained=constrained).spec


def _bits(spec: Any, owner: str) -> int:
    variables = spec.inputs if owner == "env" else spec.outputs
    return sum(
        1 if v.kind == "bool" else max(1, (v.domain_size - 1).bit_length()) for v in variables
    )


def worker(n: int, constrained: bool) -> dict[str, Any]:
    """One cell: build, synthesize and verify (never raises; problems go in ``status``)."""
    from benchmarks.engines import peak_rss_mb, warm_up

    out: dict[str, Any] = {"n": n, "constrained": constrained}
    try:
        from playcall.pipeline import synthesize

        warm_up("playcall")
        t0 = time.perf_counter()
        product = isr_team_product(n, constrained=constrained)
        out["build_s"] = time.perf_counter() - t0
        spec = product.spec
        out["in_bits"] = _bits(spec, "env")
        out["out_bits"] = _bits(spec, "sys")
        out["goals"] = len(spec.sys_liveness)
        result = synthesize(spec, vehicles=product.vehicles, explicit=False, verify=True)
        timings = dict(result.timings)
        out["realizable"] = result.realizable
        out["realizability_s"] = timings.get("realizability", 0.0)
        out["strategy_s"] = timings.get("strategy", 0.0)
        out["verify_s"] = timings.get("verify", 0.0)
        out["total_s"] = time.perf_counter() - t0
        if result.controller is not None:
            out["controller_nodes"] = result.controller.node_count
        stats = getattr(result.solution, "stats", None)
        if stats is not None:
            out["solver_peak_nodes"] = int(dict(stats.nodes).get("peak", 0))
        verified = result.verification
        out["verified"] = bool(verified is not None and verified.ok)
        out["status"] = "ok"
    except Exception as exc:  # reported in the table
        out["status"] = "error"
        out["note"] = f"{type(exc).__name__}: {exc}"
    out["peak_mb"] = peak_rss_mb()
    return out


def contracts_worker(n: int, joint_up_to: int = 8) -> dict[str, Any]:
    """One cell of the contracts table: n ISR UAVs sharing R_CS (``one-at-cs`` only),
    synthesized jointly (one controller, verified; only up to ``joint_up_to`` UAVs: the
    joint controller of 12 needs gigabytes) and in contracts mode (every vehicle alone,
    each verified, and the discharge). Never raises."""
    from benchmarks.engines import peak_rss_mb, warm_up

    out: dict[str, Any] = {"n": n, "vehicles": n}
    try:
        from playcall.pipeline import synthesize
        from playcall.team.contracts import decompose, synthesize_contracts

        warm_up("playcall")
        product = isr_team_product(n, shared_only=True)
        out["joint_bits"] = _bits(product.spec, "env") + _bits(product.spec, "sys")
        if n <= joint_up_to:
            t0 = time.perf_counter()
            joint = synthesize(product.spec, vehicles=product.vehicles, explicit=False, verify=True)
            out["joint_s"] = time.perf_counter() - t0
            out["joint_realizable"] = joint.realizable
            if joint.controller is not None:
                out["joint_nodes"] = joint.controller.node_count
        t0 = time.perf_counter()
        decomposition = decompose(product)
        result = synthesize_contracts(decomposition)
        out["contracts_s"] = time.perf_counter() - t0
        out["discharge_s"] = result.discharge.seconds
        out["vehicle_max_s"] = max(result.seconds.values())
        out["composed_bits"] = result.discharge.bits
        out["reachable"] = result.discharge.reachable
        out["obligations"] = len(result.discharge.obligations)
        out["realizable"] = result.realizable
        out["verified"] = all(
            getattr(r, "verification", None) is not None and r.verification.ok  # type: ignore[attr-defined]
            for r in result.results.values()
        )
        out["discharged"] = result.discharge.ok
        out["nodes_max"] = max(c.node_count for c in result.controllers().values())
        out["status"] = "ok"
    except Exception as exc:  # reported in the table
        out["status"] = "error"
        out["note"] = f"{type(exc).__name__}: {exc}"
    out["peak_mb"] = peak_rss_mb()
    return out


def run_contracts_cell(n: int, timeout: float) -> dict[str, Any]:
    command = [sys.executable, str(Path(__file__).resolve()), "--contracts-worker", str(n)]
    try:
        done = subprocess.run(
            command, capture_output=True, text=True, timeout=timeout, cwd=ROOT, check=False
        )
    except subprocess.TimeoutExpired:
        return {"n": n, "status": "timeout"}
    for line in reversed(done.stdout.splitlines()):
        if line.startswith(RESULT_MARK):
            result: dict[str, Any] = json.loads(line[len(RESULT_MARK) :])
            return result
    tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
    return {"n": n, "status": "error", "note": f"worker exit {done.returncode}: {tail}"}


CONTRACT_TIMES = ("joint_s", "contracts_s", "discharge_s", "vehicle_max_s")


def contracts_table(cells: list[dict[str, Any]]) -> list[str]:
    lines = [
        "| UAVs | joint bits | joint (s) | joint nodes | contracts (s) | slowest vehicle (s) "
        "| discharge (s) | composed bits | reachable | obligations | verified, discharged "
        "| largest vehicle nodes | peak MB |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|",
    ]
    for c in cells:
        if c.get("status") != "ok":
            lines.append(f"| {c['n']} | {c.get('status')}: {c.get('note', '')} |")
            continue
        verdict = f"{'yes' if c['verified'] else 'no'}, {'yes' if c['discharged'] else 'no'}"
        joint = _s(c["joint_s"]) if "joint_s" in c else "not run"
        lines.append(
            f"| {c['n']} | {c['joint_bits']} | {joint} | {c.get('joint_nodes', '')} "
            f"| {_s(c['contracts_s'])} | {_s(c['vehicle_max_s'])} | {_s(c['discharge_s'])} "
            f"| {c['composed_bits']} | {c['reachable']} | {c['obligations']} | {verdict} "
            f"| {c['nodes_max']} | {float(c['peak_mb']):.0f} |"
        )
    return lines


def run_cell(n: int, constrained: bool, timeout: float) -> dict[str, Any]:
    command = [sys.executable, str(Path(__file__).resolve()), "--worker", str(n)]
    if not constrained:
        command.append("--free")
    base: dict[str, Any] = {"n": n, "constrained": constrained}
    try:
        done = subprocess.run(
            command, capture_output=True, text=True, timeout=timeout, cwd=ROOT, check=False
        )
    except subprocess.TimeoutExpired:
        return {**base, "status": "timeout"}
    for line in reversed(done.stdout.splitlines()):
        if line.startswith(RESULT_MARK):
            result: dict[str, Any] = json.loads(line[len(RESULT_MARK) :])
            return result
    tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
    return {**base, "status": "error", "note": f"worker exit {done.returncode}: {tail}"}


TIMES = ("build_s", "realizability_s", "strategy_s", "verify_s", "total_s")


def aggregate(runs: list[dict[str, Any]]) -> dict[str, Any]:
    ok = [r for r in runs if r.get("status") == "ok"]
    if not ok:
        return runs[-1]
    out = dict(ok[-1])
    for key in TIMES:
        out[key] = statistics.median(float(r[key]) for r in ok)
    out["peak_mb"] = max(float(r["peak_mb"]) for r in ok)
    return out


def _aggregate_contracts(runs: list[dict[str, Any]]) -> dict[str, Any]:
    ok = [r for r in runs if r.get("status") == "ok"]
    if not ok:
        return runs[-1]
    out = dict(ok[-1])
    for key in CONTRACT_TIMES:
        if key in out:
            out[key] = statistics.median(float(r[key]) for r in ok)
    out["peak_mb"] = max(float(r["peak_mb"]) for r in ok)
    return out


def _s(value: Any) -> str:
    return "" if value is None else f"{float(value):.3f}"


def table(cells: list[dict[str, Any]]) -> list[str]:
    lines = [
        "| team | UAVs | in/out bits | goals | realizable, verified | realizability (s) "
        "| strategy (s) | verify (s) | total (s) | controller nodes | solver peak nodes "
        "| peak MB |",
        "|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for c in cells:
        label = "constrained" if c["constrained"] else "free"
        if c.get("status") != "ok":
            lines.append(f"| {label} | {c['n']} | {c.get('status')}: {c.get('note', '')} |")
            continue
        verdict = f"{'yes' if c['realizable'] else 'no'}, {'yes' if c['verified'] else 'no'}"
        lines.append(
            f"| {label} | {c['n']} | {c['in_bits']}/{c['out_bits']} | {c['goals']} | {verdict} "
            f"| {_s(c['realizability_s'])} | {_s(c['strategy_s'])} | {_s(c['verify_s'])} "
            f"| {_s(c['total_s'])} | {c.get('controller_nodes', '')} "
            f"| {c.get('solver_peak_nodes', '')} | {float(c['peak_mb']):.0f} |"
        )
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", default=",".join(map(str, SIZES)), help="team sizes")
    parser.add_argument("--repeat", type=int, default=1, help="runs per cell (medians)")
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds per cell")
    parser.add_argument("--json", nargs="?", const="-", default=None, help="write JSON")
    parser.add_argument("--worker", type=int, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--free", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument(
        "--contract-sizes",
        default=",".join(map(str, CONTRACT_SIZES)),
        help="team sizes of the joint-vs-contracts table ('' skips it)",
    )
    parser.add_argument("--contracts-worker", type=int, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker is not None:
        print(RESULT_MARK + json.dumps(worker(args.worker, not args.free)), flush=True)
        return 0
    if args.contracts_worker is not None:
        print(RESULT_MARK + json.dumps(contracts_worker(args.contracts_worker)), flush=True)
        return 0
    sizes = [int(s) for s in args.sizes.split(",") if s.strip()]
    cells = []
    for constrained in (True, False):
        for n in sizes:
            runs = [run_cell(n, constrained, args.timeout) for _ in range(max(1, args.repeat))]
            cells.append(aggregate(runs))
    print("## Joint team synthesis: n ISR UAVs (benchmarks/team.py)")
    print()
    for line in table(cells):
        print(line)
    contract_sizes = [int(s) for s in args.contract_sizes.split(",") if s.strip()]
    contract_cells = []
    for n in contract_sizes:
        runs = [run_contracts_cell(n, args.timeout) for _ in range(max(1, args.repeat))]
        contract_cells.append(_aggregate_contracts(runs))
    if contract_cells:
        print()
        print("## Joint vs contracts: n ISR UAVs sharing R_CS (benchmarks/team.py)")
        print()
        for line in contracts_table(contract_cells):
            print(line)
    if args.json is not None:
        text = json.dumps({"joint": cells, "contracts": contract_cells}, indent=1)
        if args.json == "-":
            print(text)
        else:
            Path(args.json).write_text(text + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
