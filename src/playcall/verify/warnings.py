"""Warnings for realizable but suspicious playbooks, read off the verified controller.

* ``play-never-performed``: no reachable state of the controller performs the play
  (its command true and one of its behaviors on) — the assumptions never let it be
  called, or the vehicle can never satisfy its conditions.
* ``vacuous-assumptions``: the environment has no admissible initial input, or from some
  reachable state no admissible next input at all. Such assumptions make a controller
  trivially correct (the environment cannot move), which is almost never what the play
  designer meant. (A specification that is vacuous as a whole, where the vehicle wins
  without its goals, is an error of its own: :mod:`playcall.verify.vacuity`; these
  warnings remain for the states it leaves, and under ``--allow-vacuous``.)

Regions unreachable from the start are reported by the playbook validator
(``unreachable-region``).

:func:`suspicious` reads an explicit machine; :func:`suspicious_symbolic` a symbolic
controller, over the states reachable with any of its moves (the explicit machine takes
one of them, so a play no move performs is never performed; the converse can miss a play
that only the chosen moves avoid).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from playcall.controller.model import Controller
from playcall.errors import Diagnostic, SourceLocation
from playcall.playbook.model import Playbook

if TYPE_CHECKING:
    from playcall.controller.symbolic import AnyController, SymbolicController
    from playcall.symbolic.backend import Node


def warnings_for(controller: AnyController, playbook: Playbook | None) -> tuple[Diagnostic, ...]:
    """The warnings of a controller of either kind (its explicit machine when it has one)."""
    from playcall.controller.symbolic import SymbolicController

    if isinstance(controller, SymbolicController):
        if controller.explicit is not None:
            return suspicious(controller.explicit, playbook)
        return suspicious_symbolic(controller, playbook)
    return suspicious(controller, playbook)


def _proposition(controller: SymbolicController, name: str) -> Node:
    ctx = controller.context
    spec = controller.spec
    if ctx.has_variable(name) and spec.variable(name).kind == "bool":
        return ctx.var(ctx.encoding(name).bits[0])
    found = spec.enum_value(name)
    if found is None:
        return ctx.false
    var, index = found
    return ctx.value_cube(var.name, index)


def suspicious_symbolic(
    controller: SymbolicController, playbook: Playbook | None
) -> tuple[Diagnostic, ...]:
    """:func:`suspicious` for a symbolic controller (see the module docstring)."""
    ctx = controller.context
    out: list[Diagnostic] = []
    where = SourceLocation(controller.spec.source or controller.name)
    if controller.initial == ctx.false:
        out.append(
            Diagnostic(
                where,
                "the environment has no admissible initial input: the assumptions are "
                "unsatisfiable, so every guarantee holds trivially",
                "check the assumptions' initial conditions and the sensors' initial values",
                "vacuous-assumptions",
            )
        )
        return tuple(out)
    if playbook is None:  # the warnings speak to play designers
        return tuple(out)
    previous = ctx.set_dynamic_reordering(False)
    try:
        moves = ctx.disj(controller.moves)
        reached = controller.initial
        while True:
            image = ctx.unprime(ctx.and_exists(reached, moves, ctx.current_bits))
            grown = reached | image
            if grown == reached:
                break
            reached = grown
        env = controller.env_safety
        next_bits = (*ctx.env_next_bits, *ctx.sys_next_bits)
        stuck = reached & ~ctx.exist(next_bits, env)
        if stuck != ctx.false:
            names = [v.name for v in controller.spec.variables]
            count = ctx.count(stuck, names)
            out.append(
                Diagnostic(
                    where,
                    f"in {count} state(s) the controller's moves can reach, the environment "
                    "has no admissible next input: the assumptions stop the world, so the "
                    "controller is trivially correct from there",
                    "weaken the assumptions (G formulas) so that some next input is always "
                    "allowed",
                    "vacuous-assumptions",
                )
            )
        for play in playbook.plays:
            called = reached & _proposition(controller, play.command)
            behaviors = sorted({b for b in (play.behavior_1, play.behavior_2) if b})
            performing = ctx.disj(_proposition(controller, b) for b in behaviors)
            if called == ctx.false:
                message = f"play {play.command} can never be called: the assumptions forbid it"
            elif called & performing == ctx.false:
                message = (
                    f"play {play.command} can never be performed: no reachable state runs "
                    f"{' or '.join(behaviors)} while it is called"
                )
            else:
                continue
            out.append(
                Diagnostic(
                    play.where(""),
                    message,
                    "check the play's regions, health sensors and the assumptions that "
                    "mention it",
                    "play-never-performed",
                )
            )
    finally:
        ctx.set_dynamic_reordering(previous)
    return tuple(out)


def suspicious(controller: Controller, playbook: Playbook | None) -> tuple[Diagnostic, ...]:
    out: list[Diagnostic] = []
    where = SourceLocation(controller.spec.source or controller.name)
    if not controller.initial:
        out.append(
            Diagnostic(
                where,
                "the environment has no admissible initial input: the assumptions are "
                "unsatisfiable, so every guarantee holds trivially",
                "check the assumptions' initial conditions and the sensors' initial values",
                "vacuous-assumptions",
            )
        )
    dead = [s.id for s in controller.states if not controller.successors[s.id]]
    if dead:
        out.append(
            Diagnostic(
                where,
                f"in {len(dead)} reachable state(s) (e.g. state {dead[0]}) the environment has "
                "no admissible next input: the assumptions stop the world, so the controller "
                "is trivially correct from there",
                "weaken the assumptions (G formulas) so that some next input is always allowed",
                "vacuous-assumptions",
            )
        )
    if playbook is None:
        return tuple(out)
    views = [controller.view(s.id) for s in controller.states]
    for play in playbook.plays:
        behaviors = {b for b in (play.behavior_1, play.behavior_2) if b}
        called = [v for v in views if v.play == play.command]
        if not called:
            message = f"play {play.command} can never be called: the assumptions forbid it"
        elif not any(behaviors & set(v.behaviors) for v in called):
            message = (
                f"play {play.command} can never be performed: no reachable state runs "
                f"{' or '.join(sorted(behaviors))} while it is called"
            )
        else:
            continue
        out.append(
            Diagnostic(
                play.where(""),
                message,
                "check the play's regions, health sensors and the assumptions that mention it",
                "play-never-performed",
            )
        )
    return tuple(out)
