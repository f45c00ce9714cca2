"""Scalable robotics-style GR(1) specs for performance measurements of the engine.

``grid_patrol(vehicles, width, height, threats)``: every vehicle is one region variable
(an enum over the grid cells) that moves to a 4-neighbour cell or stays; vehicles never
share a cell nor swap cells; each vehicle patrols two opposite corners; each threat sensor
closes a cell while it is raised, and the environment lowers every threat infinitely often
and raises at most one at a time.
"""

from __future__ import annotations

from playcall.ltl.ast import (
    Compare,
    Formula,
    Implies,
    IntVar,
    Next,
    Not,
    Var,
    conj,
    disj,
)
from playcall.spec.model import GR1Spec, SpecFormula, Variable


def _cell(x: int, y: int) -> str:
    return f"C{x}_{y}"


def grid_patrol(vehicles: int, width: int, height: int, threats: int = 0) -> GR1Spec:
    cells = [(x, y) for y in range(height) for x in range(width)]
    names = tuple(_cell(x, y) for x, y in cells)
    index = {c: k for k, c in enumerate(cells)}
    variables: list[Variable] = [Variable(f"threat{k}", "env") for k in range(threats)]
    for v in range(vehicles):
        values = tuple(f"v{v}_{n}" for n in names)
        variables.append(
            Variable(f"loc{v}", "sys", "enum", 0, len(values) - 1, values, role="region")
        )

    def at(v: int, cell: tuple[int, int]) -> Formula:
        return Var(f"v{v}_{_cell(*cell)}")

    sys_init: list[SpecFormula] = []
    sys_safety: list[SpecFormula] = []
    sys_liveness: list[SpecFormula] = []
    env_safety: list[SpecFormula] = []
    env_liveness: list[SpecFormula] = []
    corners = [(0, 0), (width - 1, height - 1), (width - 1, 0), (0, height - 1)]
    for v in range(vehicles):
        sys_init.append(SpecFormula(at(v, cells[min(v, len(cells) - 1)]), (), f"init{v}"))
        for x, y in cells:
            nbrs = [(x, y), (x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)]
            allowed = [c for c in nbrs if c in index]
            sys_safety.append(
                SpecFormula(
                    Implies(at(v, (x, y)), Next(disj(at(v, c) for c in allowed))),
                    (),
                    f"move{v}:{x},{y}",
                )
            )
        a, b = corners[v % 2 * 2], corners[v % 2 * 2 + 1]
        sys_liveness.append(SpecFormula(at(v, a), (), f"goal{v}a"))
        sys_liveness.append(SpecFormula(at(v, b), (), f"goal{v}b"))
    for v in range(vehicles):
        for w in range(v + 1, vehicles):
            lv, lw = IntVar(f"loc{v}"), IntVar(f"loc{w}")
            sys_safety.append(
                SpecFormula(
                    Next(Compare("!=", lv, lw)), (), f"apart{v},{w}"
                )
            )
            sys_safety.append(
                SpecFormula(
                    Not(conj([Compare("=", IntVar(f"loc{v}", True), lw),
                              Compare("=", IntVar(f"loc{w}", True), lv)])),
                    (),
                    f"noswap{v},{w}",
                )
            )
    for k in range(threats):
        cell = cells[(k * 5 + len(cells) // 2) % len(cells)]
        for v in range(vehicles):
            sys_safety.append(
                SpecFormula(
                    Implies(Next(Var(f"threat{k}")), Next(Not(at(v, cell)))),
                    (),
                    f"avoid{k},{v}",
                )
            )
        env_liveness.append(SpecFormula(Not(Var(f"threat{k}")), (), f"clear{k}"))
        for m in range(k + 1, threats):
            env_safety.append(
                SpecFormula(
                    Next(Not(conj([Var(f"threat{k}"), Var(f"threat{m}")]))), (), f"one{k},{m}"
                )
            )
    return GR1Spec(
        name=f"grid{vehicles}x{width}x{height}t{threats}",
        variables=tuple(variables),
        env_safety=tuple(env_safety),
        env_liveness=tuple(env_liveness),
        sys_init=tuple(sys_init),
        sys_safety=tuple(sys_safety),
        sys_liveness=tuple(sys_liveness),
    )
