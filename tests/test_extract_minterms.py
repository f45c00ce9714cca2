"""The bulk minterm enumeration of explicit extraction against CUDD's own enumeration
(dd's ``pick_iter``) on random BDDs: the packed path (at most 62 bits) and the wide one."""

from __future__ import annotations

import random

import dd.cudd as cudd
import pytest

from playcall.controller.extract import _node_array, _table_minterms
from playcall.symbolic.nodetable import dump_nodes


def _random_function(bdd: cudd.BDD, names: list[str], rng: random.Random) -> cudd.Function:
    u = bdd.false
    for _ in range(rng.randint(0, 6)):
        cube = bdd.true
        for name in rng.sample(names, rng.randint(0, min(6, len(names)))):
            cube &= bdd.var(name) if rng.random() < 0.5 else ~bdd.var(name)
        u |= cube
    return u


@pytest.mark.parametrize(("width", "used"), [(12, 12), (70, 10)])
def test_minterms_match_cudd(width: int, used: int) -> None:
    rng = random.Random(width)
    bdd = cudd.BDD()
    names = [f"x{i}" for i in range(width)]
    bdd.declare(*names)
    listed = names[:used]  # the bits the rows have; the function uses only these
    for _ in range(150):
        u = _random_function(bdd, listed, rng)
        bits = rng.sample(listed, len(listed))  # any column order
        table = dump_nodes(bdd, [u])
        rows = _table_minterms(table, _node_array(table), table.roots[0], bits)
        got = sorted(tuple(int(v) for v in row) for row in rows.tolist())
        expected = sorted(
            tuple(int(m[b]) for b in bits) for m in bdd.pick_iter(u, care_vars=set(bits))
        )
        assert got == expected


def test_a_function_over_an_unlisted_bit_is_refused() -> None:
    bdd = cudd.BDD()
    bdd.declare("a", "b")
    u = bdd.var("a") & bdd.var("b")
    table = dump_nodes(bdd, [u])
    with pytest.raises(ValueError, match="'b'"):
        _table_minterms(table, _node_array(table), table.roots[0], ["a"])
