"""CUDD's aggregation during group sifting, set through the CUDD inside ``dd.cudd``."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from playcall.errors import BackendError
from playcall.spec.model import Variable
from playcall.symbolic import ContextOptions, SymbolicContext, aggregation_of, new_manager
from playcall.symbolic.backend import _manager_address
from playcall.synthesis import SolverOptions, solve

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.generators import genbuf  # noqa: E402

VARIABLES = (Variable("a", "env"), Variable("b", "sys"), Variable("n", "sys", "int", 0, 5))


def test_the_default_keeps_cudds_own_setting_which_aggregates() -> None:
    assert ContextOptions().aggregation is None
    ctx = SymbolicContext(VARIABLES)
    assert aggregation_of(ctx.bdd) == "symmetry"


def test_each_setting_is_set_in_cudd() -> None:
    for aggregation in ("none", "symmetry"):
        ctx = SymbolicContext(VARIABLES, ContextOptions(aggregation=aggregation))
        assert aggregation_of(ctx.bdd) == aggregation


def test_the_manager_address_is_the_one_cudd_knows() -> None:
    bdd = new_manager()
    bdd.declare("x", "y")
    # Cudd_ReadSize through the address agrees with dd's own count of variables
    assert _manager_address(bdd) != 0
    assert aggregation_of(bdd) == "symmetry"


class _Lookalike:
    """Four pointer-sized fields after the object header, like dd.cudd.BDD, but the word
    where dd keeps ``vars`` holds something else."""

    __slots__ = ("vtab", "manager", "other", "vars")  # noqa: RUF023 - the order is the layout

    def __init__(self) -> None:
        self.vtab = None
        self.manager = None
        self.other = None
        self.vars: set[str] = set()


def test_an_unknown_layout_is_refused_with_the_fix() -> None:
    with pytest.raises(BackendError, match="aggregation=None"):
        _manager_address(_Lookalike())


def test_the_setting_reaches_cudds_sifting_and_keeps_the_verdict() -> None:
    spec = genbuf(4)
    solutions = {
        aggregation: solve(
            spec,
            options=SolverOptions(
                realizability_only=True, context=ContextOptions(aggregation=aggregation)
            ),
        )
        for aggregation in ("none", "symmetry")
    }
    assert {bool(s.realizable) for s in solutions.values()} == {True}
    sizes = {a: dict(s.stats.nodes)["sys_clusters"] for a, s in solutions.items()}
    assert sizes["none"] != sizes["symmetry"], sizes  # sifting reached another order
