"""Round trips through the slugs formats.

Forward: spec → ``.structuredslugs`` / ``.slugsin`` text → the importer → a spec with the
same realizability *and the same winning region*. The two winning regions live in two
CUDD managers with different variable orders; the re-imported one is copied into the
original's manager (``dd.cudd.copy_bdd``) after renaming its bits to the original's bit
names, and the two BDDs are compared there (exact equality of functions, no sampling):

* structuredslugs keeps variable names; an enum variable comes back as an integer of the
  same range, which the engine encodes with the same bits ``region@k``;
* slugsin names the bits of ``x`` as slugs does (``x@0.low.high``, ``x@1``, ...), holding
  the same offset ``x - low`` as the engine's ``x@0``, ``x@1``, ...; they are renamed so.

The regions are compared on the game's states, i.e. within the variables' ranges: a bit
pattern outside a range (offset 3 of a 3-value variable) is not a state; both games exclude
it from every initial state and every move, but the engine's integer encoding and slugs'
bits may classify such a pattern differently (``x < 5`` holds for the engine's pattern 3).

Cases: the ISR example, the six unrealizable playbooks, random small playbooks and random
GR(1) specs with integers, negative ranges, arithmetic and enums (tests/support/randspec).

Reverse: each small reference benchmark ``.structuredslugs`` → import → export → import
gives the same variables and formula-identical parts.
"""

from __future__ import annotations

import functools
import itertools
import random
from collections.abc import Callable
from pathlib import Path

import dd.cudd as cudd
import pytest

from playcall.errors import InputError
from playcall.export import (
    load_slugs,
    parse_slugsin,
    parse_structuredslugs,
    to_slugsin,
    to_structuredslugs,
    unescape_name,
)
from playcall.export.slugsin import bit_names
from playcall.pipeline import load_spec
from playcall.playbook import parse_playbook
from playcall.spec.compiler import compile_playbook
from playcall.spec.model import GR1Spec
from playcall.synthesis import Solution, solve

from .support.randspec import random_spec

ROOT = Path(__file__).resolve().parent.parent
ISR = ROOT / "examples" / "isr" / "playbook.yaml"
UNREALIZABLE = sorted((ROOT / "tests" / "playbooks" / "unrealizable").glob("*.yaml"))
REFERENCE = ROOT / "benchmarks" / "reference"
SMALL_REFERENCES = [
    REFERENCE / f"{name}.structuredslugs"
    for name in (
        "arbiter_2",
        "arbiter_3",
        "arbiter_4",
        "arbiter_5",
        "arbiter_8",
        "genbuf_2",
        "genbuf_3",
        "genbuf_4",
        "amba_1",
        "amba_2",
    )
]

Export = Callable[[GR1Spec], str]
Import = Callable[[str], GR1Spec]


def structuredslugs_rename(spec: GR1Spec) -> dict[str, str]:
    return {}


def slugsin_rename(spec: GR1Spec) -> dict[str, str]:
    rename: dict[str, str] = {}
    for var in spec.variables:
        if var.kind == "bool":
            continue
        for k, bit in enumerate(bit_names(var)):
            rename[bit] = f"{var.name}@{k}"
    return rename


def test_escaped_names_round_trip() -> None:
    """Keywords of slugs as variable names (an integer ``next``, a boolean ``X``)."""
    from playcall.ltl.ast import Compare, IntConst, IntVar, Next, Or, Var
    from playcall.spec.model import SpecFormula, Variable

    spec = GR1Spec(
        "escapes",
        (Variable("X", "env"), Variable("next", "sys", "int", 0, 2), Variable("G", "sys")),
        sys_safety=(
            SpecFormula(Or((Var("X"), Compare("=", IntVar("next", True), IntConst(2))))),
            SpecFormula(Compare("<=", IntVar("next", True), IntVar("next"))),
        ),
        sys_liveness=(SpecFormula(Or((Var("G"), Next(Var("X"))))),),
    )
    text = to_structuredslugs(spec)
    assert "pc_X" in text and "pc_next:0...2" in text and "pc_G" in text
    for fmt in FORMATS:
        assert_same_game(spec, fmt)


FORMATS: dict[str, tuple[Export, Import, Callable[[GR1Spec], dict[str, str]]]] = {
    "structuredslugs": (to_structuredslugs, parse_structuredslugs, structuredslugs_rename),
    "slugsin": (to_slugsin, parse_slugsin, slugsin_rename),
}


def transfer(source: Solution, target: Solution, rename: dict[str, str]) -> object:
    """``source.winning`` as a BDD of ``target``'s manager, bits renamed."""
    src = source.context.bdd
    node = source.winning
    if rename:
        for new in rename.values():
            if new not in src.vars:
                src.declare(new)
        node = src.let({old: src.var(new) for old, new in rename.items()}, node)
    return cudd.copy_bdd(node, target.context.bdd)


def assert_same_game(spec: GR1Spec, fmt: str) -> GR1Spec:
    export, parse, renaming = FORMATS[fmt]
    text = export(spec)
    back = parse(text)
    # names come back as written; unescaping gives the originals
    original = {v.name for v in spec.variables}
    if fmt == "structuredslugs":
        assert {unescape_name(v.name) for v in back.variables} == original
    first = solve(spec)
    second = solve(back)
    assert first.realizable == second.realizable, text
    # written name → original name (unescaped) → the engine's bit name
    bits = renaming(spec)
    rename = {}
    for var in back.variables:
        original = unescape_name(var.name)
        if var.kind == "bool":
            pairs = [(var.name, bits.get(original, original))]
        else:  # an integer of structuredslugs: the engine's bits x@k
            width = (var.domain_size - 1).bit_length()
            pairs = [(f"{var.name}@{k}", f"{original}@{k}") for k in range(width)]
        rename.update((old, new) for old, new in pairs if old != new)
    states = first.context.ranges([v.name for v in spec.variables])
    assert transfer(second, first, rename) & states == first.winning & states, text
    return back


# --- playbooks --------------------------------------------------------------------------


@functools.cache
def isr_spec() -> GR1Spec:
    return load_spec(ISR).spec


@pytest.mark.parametrize("fmt", FORMATS)
def test_isr_round_trip(fmt: str) -> None:
    back = assert_same_game(isr_spec(), fmt)
    assert solve(back).realizable


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("path", UNREALIZABLE, ids=lambda p: p.stem)
def test_unrealizable_playbooks_round_trip(path: Path, fmt: str) -> None:
    spec = load_spec(path).spec
    assert not solve(spec).realizable
    assert_same_game(spec, fmt)


def test_there_are_six_unrealizable_playbooks() -> None:
    assert len(UNREALIZABLE) == 6


def random_playbook_yaml(seed: int) -> str:
    """A small random playbook: 2-4 regions on a star or a random symmetric map, 1-3 plays, mission
    and health sensors (with shorthands), maybe a contingency, user formulas and
    exclusive behaviors."""
    rng = random.Random(seed)
    regions = [f"R{k}" for k in range(rng.randint(2, 4))]
    behaviors = [f"B{k}" for k in range(rng.randint(1, 3))]
    missions = [f"M{k}" for k in range(rng.randint(0, 2))]
    healths = [f"H{k}" for k in range(rng.randint(0, 2))]
    plays = [f"P{k}" for k in range(rng.randint(1, 3))]
    lines = [f"playbook: random-{seed}", "vehicles: [v1]", f"hub: {regions[0]}"]
    lines.append("regions: {" + ", ".join(f"{r}: {{}}" for r in regions) + "}")
    if rng.random() < 0.5:
        lines.append("adjacency: star")
    else:
        edges = {frozenset(e) for e in itertools.pairwise(regions) if rng.random() < 0.9}
        edges |= {frozenset(rng.sample(regions, 2)) for _ in range(rng.randint(0, 2))}
        lines.append("adjacency:")
        for r in regions:
            near = [o for o in regions if o != r and frozenset((r, o)) in edges]
            lines.append(f"  {r}: [{', '.join(near)}]")
    if rng.random() < 0.3:
        lines.append(f"start: {rng.choice(regions)}")
    lines.append("behaviors:")
    for b in behaviors:
        lines.append(f"  {b}: {{task: LoiterTask}}")
    if missions or healths:
        lines.append("sensors:")
        for m in missions:
            extra = f", holds_until: {rng.choice(behaviors)}" if rng.random() < 0.4 else ""
            lines.append(f"  {m}: {{kind: mission{extra}}}")
        for h in healths:
            extra = f", restored_by: {rng.choice(behaviors)}" if rng.random() < 0.3 else ""
            lines.append(f"  {h}: {{kind: health{extra}}}")
    lines.append("plays:")
    for p in plays:
        parts = [f"behavior_1: {rng.choice(behaviors)}", f"region_1: {rng.choice(regions)}"]
        if missions and rng.random() < 0.6:
            parts.append(f"mission_sensor: {rng.choice(missions)}")
            parts.append(f"behavior_2: {rng.choice(behaviors)}")
            parts.append(f"region_2: {rng.choice(regions)}")
        health = rng.sample(healths, rng.randint(0, len(healths)))
        parts.append(f"health: [{', '.join(health)}]")
        lines.append(f"  {p}: {{{', '.join(parts)}}}")
    if healths and rng.random() < 0.6:
        lines.append("contingencies:")
        lines.append(
            f"  - {{health_false: [{healths[0]}], behavior: {rng.choice(behaviors)}, "
            f"region: {regions[0]}}}"
        )
    if rng.random() < 0.3:
        lines.append("guarantees:")
        lines.append(f'  - "G ({regions[-1]} -> X !{regions[-1]})"')
    if missions and rng.random() < 0.3:
        lines.append("assumptions:")
        lines.append(f'  - "G F !{missions[0]}"')
    if rng.random() < 0.3:
        lines.append("options: {exclusive_behaviors: true}")
    return "\n".join(lines) + "\n"


@functools.cache
def random_playbook_specs() -> tuple[GR1Spec, ...]:
    specs: list[GR1Spec] = []
    for seed in range(40):
        try:
            playbook = parse_playbook(random_playbook_yaml(seed), f"<random-{seed}>")
        except InputError:
            continue
        specs.append(compile_playbook(playbook))
    return tuple(specs)


def test_random_playbooks_are_varied() -> None:
    specs = random_playbook_specs()
    assert len(specs) >= 30
    realizable = [solve(s).realizable for s in specs]
    assert any(realizable) and not all(realizable)
    assert any(any(v.name == "behavior" for v in s.variables) for s in specs)


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("index", range(30))
def test_random_playbooks_round_trip(index: int, fmt: str) -> None:
    assert_same_game(random_playbook_specs()[index], fmt)


# --- random GR(1) specs with integers ------------------------------------------------------


@functools.cache
def random_specs() -> tuple[GR1Spec, ...]:
    return tuple(random_spec(seed) for seed in range(40))


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("seed", range(40))
def test_random_specs_round_trip(seed: int, fmt: str) -> None:
    spec = random_specs()[seed]
    assert_same_game(spec, fmt)


def test_random_specs_cover_integers_and_arithmetic() -> None:
    text = "".join(to_structuredslugs(s) for s in random_specs())
    assert ":-1..." in text  # negative ranges
    assert " + " in text or " - " in text  # arithmetic
    assert any(v.kind == "enum" for s in random_specs() for v in s.variables)


# --- reverse: reference files ---------------------------------------------------------------


def parts(spec: GR1Spec) -> dict[str, list[object]]:
    return {part: [f.formula for f in items] for part, items in spec.parts()}


@pytest.mark.parametrize("path", SMALL_REFERENCES, ids=lambda p: p.stem)
def test_reference_files_round_trip_formula_by_formula(path: Path) -> None:
    first = load_slugs(path)
    second = parse_structuredslugs(to_structuredslugs(first))
    assert second.variables == first.variables
    assert parts(second) == parts(first)
    third = parse_structuredslugs(to_structuredslugs(second))
    assert parts(third) == parts(first)


@pytest.mark.parametrize("path", SMALL_REFERENCES[:6], ids=lambda p: p.stem)
def test_reference_files_through_slugsin(path: Path) -> None:
    first = load_slugs(path)
    back = parse_slugsin(to_slugsin(first))
    assert [v.name for v in back.variables] == [v.name for v in first.variables]
    a, b = solve(first), solve(back)
    assert a.realizable and b.realizable
    assert transfer(b, a, {}) == a.winning


@pytest.mark.parametrize("path", SMALL_REFERENCES[:4], ids=lambda p: p.stem)
def test_reference_files_read_as_invariants_keep_their_game(path: Path) -> None:
    """With ``current_state="invariant"`` the importer makes GR1Spec invariants; the
    exporter writes them as next-state TRANS lines plus INIT lines, which mean the same."""
    spec = load_slugs(path, current_state="invariant")
    back = parse_structuredslugs(to_structuredslugs(spec))
    a, b = solve(spec), solve(back)
    assert a.realizable == b.realizable
    assert transfer(b, a, {}) == a.winning
