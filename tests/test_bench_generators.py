"""The benchmark generators against the reference files, the omega bridge, the grid
playbook generator, and the runner end to end (``--quick``)."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.generators import (  # noqa: E402
    amba,
    arbiter,
    family_counts,
    genbuf,
    generate,
    grid_playbook_counts,
    grid_playbook_yaml,
)
from benchmarks.omega_bridge import solve_with_omega  # noqa: E402
from benchmarks.slugs_text import to_structuredslugs  # noqa: E402

from playcall.export.slugs_import import load_slugs, parse_structuredslugs  # noqa: E402
from playcall.ltl.ast import Iff, Next, Not, Or, Var  # noqa: E402
from playcall.spec.model import GR1Spec, SpecFormula, Variable  # noqa: E402

_REFERENCE_DIR = ROOT / "benchmarks" / "reference"
REFERENCE = _REFERENCE_DIR if _REFERENCE_DIR.is_dir() else None
needs_reference = pytest.mark.skipif(REFERENCE is None, reason="no reference benchmark files")
SHIPPED = {
    "arbiter": (2, 3, 4, 5, 6, 7, 8, 10, 12, 16, 20, 24, 32),
    "amba": tuple(range(1, 11)),
    "genbuf": (2, 3, 4, 5, 6, 7, 8, 10, 12, 16),
}


def formulas(spec: GR1Spec) -> dict[str, list[object]]:
    return {part: [f.formula for f in items] for part, items in spec.parts()}


# --- generated == reference ----------------------------------------------------------------


@needs_reference
@pytest.mark.parametrize("current_state", ["exact", "invariant"])
@pytest.mark.parametrize(
    ("family", "n"), [(f, n) for f, sizes in SHIPPED.items() for n in sizes], ids=str
)
def test_generated_equals_reference(family: str, n: int, current_state: str) -> None:
    assert REFERENCE is not None
    generated = generate(family, n, current_state=current_state)  # type: ignore[arg-type]
    reference = load_slugs(
        REFERENCE / f"{family}_{n}.structuredslugs",
        current_state=current_state,  # type: ignore[arg-type]
    )
    assert generated.variables == reference.variables
    assert formulas(generated) == formulas(reference)  # formula by formula, in file order


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 8, 9, 16, 33])
def test_documented_variable_counts(n: int) -> None:
    for family, make in (("arbiter", arbiter), ("amba", amba), ("genbuf", genbuf)):
        if family == "genbuf" and n < 2:
            continue
        spec = make(n)
        assert (len(spec.inputs), len(spec.outputs)) == family_counts(family, n)
    a = arbiter(n)
    assert len(a.sys_safety) == n * (n - 1) // 2 + n  # pairwise mutex + one rule per client
    assert len(a.env_liveness) == len(a.sys_liveness) == n


def test_family_argument_checks() -> None:
    with pytest.raises(ValueError, match="unknown family"):
        generate("tlsf", 2)
    with pytest.raises(ValueError):
        genbuf(1)
    with pytest.raises(ValueError):
        arbiter(0)


@needs_reference
@pytest.mark.parametrize(("family", "n"), [("arbiter", 8), ("genbuf", 5), ("amba", 3)])
def test_text_round_trip(family: str, n: int) -> None:
    assert REFERENCE is not None
    spec = generate(family, n)
    text = to_structuredslugs(spec)
    assert formulas(parse_structuredslugs(text)) == formulas(spec)
    if family != "amba":  # AMBA's reference groups some chains differently; same formulas
        reference = (REFERENCE / f"{family}_{n}.structuredslugs").read_text()
        strip = [line for line in reference.splitlines() if line.strip()]
        assert [line for line in text.splitlines() if line.strip()] == strip


def test_text_of_integers_and_enumerations() -> None:
    spec = GR1Spec(
        "t",
        (
            Variable("x", "env", "int", 1, 6),
            Variable("region", "sys", "enum", 0, 2, ("A", "B", "C")),
        ),
        sys_safety=(SpecFormula(Or((Not(Var("A")), Next(Var("B"))))),),
    )
    text = to_structuredslugs(spec)
    assert "x:1...6" in text and "region:0...2" in text
    assert "(!(region = 0) | region' = 1)" in text


# --- omega ---------------------------------------------------------------------------------

needs_omega = pytest.mark.skipif(
    importlib.util.find_spec("omega") is None, reason="omega is not installed"
)


@needs_omega
@needs_reference
@pytest.mark.parametrize(("family", "n"), [("arbiter", 2), ("arbiter", 5), ("genbuf", 2)])
def test_generated_and_reference_agree_in_realizability(family: str, n: int) -> None:
    assert REFERENCE is not None
    generated = solve_with_omega(generate(family, n))
    reference = solve_with_omega(load_slugs(REFERENCE / f"{family}_{n}.structuredslugs"))
    assert generated.realizable is reference.realizable is True
    assert generated.transducer_s is not None


@needs_omega
def test_amba_1_is_realizable() -> None:
    assert solve_with_omega(amba(1), transducer=False).realizable


@needs_omega
def test_omega_finds_unrealizable_specs() -> None:
    # the system must copy the input and see it true infinitely often: the environment
    # keeps it false
    spec = parse_structuredslugs(
        "[INPUT]\nr\n[OUTPUT]\ng\n[SYS_TRANS]\ng' <-> r'\n[SYS_LIVENESS]\ng\n"
    )
    result = solve_with_omega(spec)
    assert result.realizable is False and result.transducer_s is None
    # with the assumption that r holds infinitely often it becomes realizable
    spec2 = parse_structuredslugs(
        "[INPUT]\nr\n[OUTPUT]\ng\n[SYS_TRANS]\ng' <-> r'\n[ENV_LIVENESS]\nr\n[SYS_LIVENESS]\ng\n"
    )
    assert solve_with_omega(spec2).realizable


@needs_omega
def test_omega_integers_are_exact() -> None:
    # x counts up to 3 and must then stay: x' = x + 1 is false at the top (no wrap-around)
    text = "[OUTPUT]\nx:0...3\n[SYS_INIT]\nx = 0\n[SYS_TRANS]\nx' = x + 1\n[SYS_LIVENESS]\nx = 0\n"
    assert solve_with_omega(parse_structuredslugs(text)).realizable is False
    text2 = text.replace("x' = x + 1", "x' = x + 1 | x' = 0")
    assert solve_with_omega(parse_structuredslugs(text2)).realizable is True


@needs_omega
def test_omega_enumeration_and_invariants() -> None:
    spec = GR1Spec(
        "enum",
        (
            Variable("go", "env"),
            Variable("region", "sys", "enum", 0, 2, ("A", "B", "C")),
            Variable("busy", "sys"),
        ),
        sys_init=(SpecFormula(Var("A")),),
        # an invariant (no next): busy exactly when in C
        sys_safety=(SpecFormula(Iff(Var("busy"), Var("C"))),),
        sys_liveness=(SpecFormula(Var("busy")), SpecFormula(Var("A"))),
    )
    assert solve_with_omega(spec).realizable
    never = GR1Spec(
        "enum2",
        spec.variables,
        sys_init=spec.sys_init,
        sys_safety=(*spec.sys_safety, SpecFormula(Not(Var("C")))),
        sys_liveness=spec.sys_liveness,
    )
    assert solve_with_omega(never).realizable is False


# --- the grid playbook ---------------------------------------------------------------------


def test_grid_playbook_yaml_shape() -> None:
    yaml = pytest.importorskip("yaml")
    text = grid_playbook_yaml(4, 3, 6, seed=7)
    assert text == grid_playbook_yaml(4, 3, 6, seed=7)  # deterministic
    assert text != grid_playbook_yaml(4, 3, 6, seed=8)
    data = yaml.safe_load(text)
    assert data["playbook"] == "grid-4x3-6"
    assert data["hub"] == data["start"] == "R_0_0"
    assert len(data["regions"]) == 12
    adjacency = data["adjacency"]
    for region, near in adjacency.items():
        assert 2 <= len(near) <= 4
        for other in near:
            assert region in adjacency[other]  # symmetric
    assert sorted(adjacency["R_1_1"]) == ["R_0_1", "R_1_0", "R_1_2", "R_2_1"]
    plays = data["plays"]
    assert list(plays) == [f"P{k}" for k in range(1, 7)]
    behaviors = [p["behavior_1"] for p in plays.values()]
    behaviors += [p["behavior_2"] for p in plays.values() if "behavior_2" in p]
    assert len(behaviors) == len(set(behaviors))  # nothing merged
    for play in plays.values():
        assert play["region_1"] in data["regions"]
        assert play["health"] == ["Fuel", "Sensor"]
        if "mission_sensor" in play:
            assert play["region_2"] == play["region_1"]
            assert data["sensors"][play["mission_sensor"]] == {"kind": "mission"}
            assert play["behavior_2"] in data["behaviors"]
    counts = grid_playbook_counts(4, 3, 6, seed=7)
    assert counts["behaviors"] == len(data["behaviors"])
    assert counts["sensors"] == len(data["sensors"])
    assert counts["mission_plays"] == sum("mission_sensor" in p for p in plays.values())


def _compiler() -> tuple[object, object]:
    try:
        from playcall.playbook import parse_playbook
        from playcall.spec.compiler import compile_playbook
    except ImportError as exc:  # written concurrently by another engineer
        pytest.skip(f"playbook compiler not available: {exc}")
    return parse_playbook, compile_playbook


@needs_omega
@pytest.mark.parametrize(("width", "height", "plays", "seed"), [(3, 3, 3, 0), (4, 4, 6, 1)])
def test_grid_playbooks_compile_and_are_realizable(
    width: int, height: int, plays: int, seed: int
) -> None:
    parse_playbook, compile_playbook = _compiler()
    text = grid_playbook_yaml(width, height, plays, seed)
    spec = compile_playbook(parse_playbook(text, "<grid>"))  # type: ignore[operator]
    counts = grid_playbook_counts(width, height, plays, seed)
    assert len(spec.inputs) == counts["env_variables"]
    assert len(spec.outputs) == counts["sys_variables"]
    region = spec.variable("region")
    assert region.kind == "enum" and region.domain_size == counts["regions"]
    assert solve_with_omega(spec).realizable


# --- the runner ----------------------------------------------------------------------------


@needs_omega
def test_runner_quick_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "bench.json"
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "benchmarks" / "run.py"),
            "--quick",
            "--only",
            "arbiter:4,isr",
            "--timeout",
            "60",
            "--explicit-states",
            "200",
            "--json",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    table = done.stdout
    assert "| family | size | in/out | realizable |" in table
    assert "| arbiter | 4 | 4/4 | yes |" in table
    report = json.loads(out.read_text())
    rows = {(r["family"], r["size"]): r for r in report["rows"]}
    assert set(rows) == {("arbiter", "4"), ("isr", "demo")}
    cell = rows[("arbiter", "4")]["cells"]["omega"]
    assert cell["status"] == "ok" and cell["realizable"] is True
    assert cell["realizability_s"] > 0 and cell["strategy_s"] > 0 and cell["peak_mb"] > 10
    playcall = rows[("arbiter", "4")]["cells"]["playcall"]
    assert playcall["status"] in ("ok", "skipped")
    if playcall["status"] == "ok":
        assert playcall["realizable"] is True and playcall["explicit_states"] > 0
        isr = rows[("isr", "demo")]["cells"]["playcall"]
        assert isr["status"] != "ok" or isr["explicit_states"] == "> 200"
        assert "MISMATCH" not in table
    if ("isr", "demo") in rows:
        assert rows[("isr", "demo")]["cells"]["omega"]["status"] in ("ok", "skipped")


@needs_omega
def test_runner_timeout_and_options() -> None:
    from benchmarks import run

    assert [r.label for r in run.select_rows(True, "genbuf")] == ["genbuf 4"]
    picked = run.select_rows(True, "isr,arbiter:32,arbiter:4")
    assert [r.label for r in picked] == ["arbiter 4", "isr demo", "arbiter 32"]
    with pytest.raises(SystemExit):
        run.select_rows(True, "arbiter:5")
    full = [r.label for r in run.select_rows(False, None)]
    assert len(full) == len(run.FULL_ROWS)
    assert {"isr demo", "harbor demo", "grid 10x10/32"} <= set(full)  # the rows
    with pytest.raises(SystemExit):
        run.select_rows(True, "nope")
    request = {
        "family": "arbiter",
        "size": "32",
        "params": {"n": 32},
        "engine": "omega",
        "source": "generated",
    }
    assert run.run_cell(request, timeout=0.5)["status"] == "timeout"
    runs = [
        {"status": "ok", "realizability_s": 3.0, "peak_mb": 50.0, "realizable": True},
        {"status": "ok", "realizability_s": 1.0, "peak_mb": 70.0, "realizable": True},
        {"status": "ok", "realizability_s": 2.0, "peak_mb": 60.0, "realizable": True},
    ]
    merged = run.aggregate(runs)
    assert merged["realizability_s"] == 2.0 and merged["peak_mb"] == 70.0 and merged["runs"] == 3
    cell = run.worker({**request, "size": "2", "params": {"n": 2}})
    assert cell["status"] == "ok" and cell["realizable"] is True
    assert (cell["inputs"], cell["outputs"]) == (2, 2)
    skipped = run.worker({**request, "family": "isr", "params": {"path": "nowhere.yaml"}})
    assert skipped["status"] == "skipped" and "nowhere.yaml" in skipped["note"]


# --- the playcall engine, where it exists -----------------------------------------------------


def _playcall_solve() -> object:
    try:
        from playcall.synthesis import solve
    except ImportError as exc:  # the engine is written concurrently
        pytest.skip(f"playcall.synthesis.solve not available: {exc}")
    return solve


@needs_reference
@pytest.mark.parametrize(
    ("family", "n"), [("arbiter", 2), ("arbiter", 5), ("genbuf", 2), ("amba", 1)]
)
def test_playcall_agrees_with_the_reference(family: str, n: int) -> None:
    solve = _playcall_solve()
    assert REFERENCE is not None
    reference = load_slugs(REFERENCE / f"{family}_{n}.structuredslugs")
    for spec in (generate(family, n), reference, generate(family, n, current_state="invariant")):
        assert solve(spec, semantics="slugs").realizable is True  # type: ignore[operator]
