"""Differential tests: playcall's engine against an explicit brute-force solver and
against omega on hundreds of seeded random specs (real BDDs on both sides)."""

from __future__ import annotations

import pytest

from playcall.symbolic import ContextOptions
from playcall.synthesis import Solution, SolverOptions, counterstrategy, solve

from .support.brute import ExplicitResult, brute_force
from .support.omega_bridge import omega_realizable
from .support.randspec import random_spec

N_SPECS = 520


def _winning(sol: Solution, brute: ExplicitResult) -> frozenset[tuple[int, ...]]:
    ctx = sol.context
    names = [v.name for v in sol.spec.variables]
    return frozenset(
        tuple(d[n] for n in names) for d in ctx.iter_valuations(sol.winning, names)
    )


def test_verdicts_agree_with_brute_force_and_omega() -> None:
    realizable = {"slugs": 0, "robotics": 0}
    differ = {"slugs-only": 0, "robotics-only": 0}
    for seed in range(N_SPECS):
        spec = random_spec(seed)
        brute = brute_force(spec)
        slugs = solve(spec)
        robotics = solve(spec, semantics="robotics")
        assert slugs.realizable == brute.realizable_slugs, seed
        assert robotics.realizable == brute.realizable_robotics, seed
        assert _winning(slugs, brute) == brute.winning, seed
        assert _winning(robotics, brute) == brute.winning, seed
        assert omega_realizable(spec) == slugs.realizable, seed
        realizable["slugs"] += slugs.realizable
        realizable["robotics"] += robotics.realizable
        differ["slugs-only"] += slugs.realizable and not robotics.realizable
        differ["robotics-only"] += robotics.realizable and not slugs.realizable
    # the generator is balanced enough for the comparison to mean something
    assert 0.25 * N_SPECS < realizable["slugs"] < 0.75 * N_SPECS
    assert 0.25 * N_SPECS < realizable["robotics"] < 0.9 * N_SPECS
    assert differ["slugs-only"] >= 5 and differ["robotics-only"] >= 50


def test_liveness_over_next_values_agrees_with_brute_force() -> None:
    for seed in range(1000, 1160):
        spec = random_spec(seed, liveness_next=True)
        brute = brute_force(spec)
        sol = solve(spec)
        assert sol.stats.form == ("combined" if sol.game.liveness_has_next else "separate")
        assert sol.realizable == brute.realizable_slugs, seed
        assert solve(spec, semantics="robotics").realizable == brute.realizable_robotics
        assert _winning(sol, brute) == brute.winning, seed


@pytest.mark.parametrize(
    "options",
    [
        SolverOptions(form="combined"),
        SolverOptions(recycle=False),
        SolverOptions(cluster_nodes=0),
        SolverOptions(cluster_nodes=10),
        SolverOptions(context=ContextOptions(reordering="off")),
        SolverOptions(context=ContextOptions(reordering="sift", group_primed=False)),
        SolverOptions(context=ContextOptions(reordering="dynamic")),
        SolverOptions(context=ContextOptions(variable_order="outputs_first")),
        SolverOptions(context=ContextOptions(variable_order="spec", reordering="compile")),
    ],
    ids=["combined", "no-recycle", "no-clusters", "tiny-clusters", "no-reorder", "sift",
         "dynamic", "outputs-first", "spec-compile"],
)
def test_options_do_not_change_the_winning_region(options: SolverOptions) -> None:
    for seed in range(2000, 2080):
        spec = random_spec(seed)
        reference = solve(spec)
        other = solve(spec, options=options)
        assert other.realizable == reference.realizable, seed
        names = [v.name for v in spec.variables]
        assert list(other.context.iter_valuations(other.winning, names)) == list(
            reference.context.iter_valuations(reference.winning, names)
        ), seed


def test_realizability_only_exits_early_with_the_same_verdict() -> None:
    exits = 0
    for seed in range(3000, 3150):
        spec = random_spec(seed)
        for semantics in ("slugs", "robotics"):
            full = solve(spec, semantics=semantics)
            quick = solve(
                spec,
                semantics=semantics,
                options=SolverOptions(realizability_only=True),
            )
            assert quick.realizable == full.realizable, seed
            assert quick.rings is None
            exits += quick.stats.early_exit
            assert not quick.stats.early_exit or not quick.realizable
    assert exits > 0


def test_environment_region_is_the_complement_of_the_winning_region() -> None:
    for seed in range(4000, 4120):
        spec = random_spec(seed, liveness_next=seed % 3 == 0)
        sol = solve(spec)
        cs = counterstrategy(sol)
        ctx = sol.context
        names = [v.name for v in spec.variables]
        in_range = ctx.ranges(names)
        assert (cs.env_winning & in_range) == (~sol.winning & in_range), seed
        assert cs.unrealizable == (not sol.realizable)
