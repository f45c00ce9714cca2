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

* ``overlapping-contingencies``: two contingencies can fire together (a reachable state
  has both triggers true, neither masked by a higher priority) and demand different
  regions or behaviors. Without a priority between them each one's liveness obliges the
  vehicle to serve it in turn, so with both sensors failed it shuttles between the two
  (docs/semantics.md, fix 7; the fix is ``priority:``).

Regions unreachable from the start are reported by the playbook validator
(``unreachable-region``).

:func:`suspicious` reads an explicit machine; :func:`suspicious_symbolic` a symbolic
controller, over the states reachable with any of its moves (the explicit machine takes
one of them, so a play no move performs is never performed; the converse can miss a play
that only the chosen moves avoid).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from playcall.controller.model import Controller
from playcall.errors import Diagnostic, SourceLocation, plural
from playcall.playbook.model import (
    Contingency,
    Playbook,
    conflicting_demands,
    may_fire_together,
)

if TYPE_CHECKING:
    from playcall.controller.symbolic import AnyController, SymbolicController
    from playcall.symbolic.backend import Node


def _warning(location: SourceLocation, message: str, fix: str, code: str) -> Diagnostic:
    return Diagnostic(location, message, fix, code, severity="warning")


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
            _warning(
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
                _warning(
                    where,
                    f"in {plural(count, 'state')} the controller's moves can reach, the "
                    "environment has no admissible next input: the assumptions stop the world, "
                    "so the controller is trivially correct from there",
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
                _warning(
                    play.where(""),
                    message,
                    "check the play's regions, health sensors and the assumptions that "
                    "mention it",
                    "play-never-performed",
                )
            )

        def active(cont: Contingency) -> Node:
            """The states where ``cont``'s template (7) applies: triggered, not masked."""

            def trigger(c: Contingency) -> Node:
                failed = [~_proposition(controller, h) for h in c.health_false]
                return ctx.conj([*failed, *(_proposition(controller, h) for h in c.health_true)])

            masked = ctx.disj(trigger(m) for m in playbook.masking(cont))
            return trigger(cont) & ~masked

        out.extend(_overlaps(playbook, lambda a, b: reached & active(a) & active(b) != ctx.false))
    finally:
        ctx.set_dynamic_reordering(previous)
    return tuple(out)


def _overlaps(
    playbook: Playbook, together: Callable[[Contingency, Contingency], bool]
) -> list[Diagnostic]:
    """``overlapping-contingencies`` for every pair with conflicting demands that
    ``together`` (a reachable state where both apply) says can fire at once."""
    out: list[Diagnostic] = []
    conts = playbook.contingencies
    for i, first in enumerate(conts):
        for second in conts[i + 1 :]:
            conflict = conflicting_demands(first, second)
            if conflict is None or not may_fire_together(first, second):
                continue
            if not together(first, second):
                continue
            failed = sorted(set(first.health_false) | set(second.health_false))
            healthy = sorted(set(first.health_true) | set(second.health_true))
            state = f"{' and '.join(failed)} failed" if failed else ""
            if healthy:
                state += (", " if state else "") + f"{' and '.join(healthy)} true"
            if first.priority is None and second.priority is None:
                fix = (
                    "give the one that should win a higher priority, e.g. priority: 2 on "
                    f"{first.title} and priority: 1 on {second.title} (the higher priority "
                    "wins; see docs/playbook.md, Contingencies)"
                )
            else:
                ranked, unranked = (first, second) if second.priority is None else (second, first)
                fix = (
                    f"give {unranked.title} a priority too: priority: {ranked.priority - 1} "
                    f"if {ranked.title} (priority {ranked.priority}) should win, "
                    f"{ranked.priority + 1} if it should not (a contingency without priority "
                    "is never masked)"
                    if ranked.priority is not None
                    else ""
                )
            if first.region and second.region and first.region != second.region:
                effect = (
                    "the vehicle serves each in turn, shuttling between "
                    f"{first.region} and {second.region} while both stay triggered"
                )
            else:  # (with exclusive behaviors such a playbook is unrealizable)
                effect = f"the vehicle runs {first.behavior} and {second.behavior} at once"
            out.append(
                _warning(
                    second.where(""),
                    f"{first.title} ({first.trigger_text} → {first.demand_text}) and "
                    f"{second.title} ({second.trigger_text} → {second.demand_text}) can fire "
                    f"together (a reachable state has {state}), and they demand {conflict}: "
                    f"with no priority between them {effect}",
                    fix,
                    "overlapping-contingencies",
                )
            )
    return out


def suspicious(controller: Controller, playbook: Playbook | None) -> tuple[Diagnostic, ...]:
    out: list[Diagnostic] = []
    where = SourceLocation(controller.spec.source or controller.name)
    if not controller.initial:
        out.append(
            _warning(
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
            _warning(
                where,
                f"in {plural(len(dead), 'reachable state')} (e.g. state {dead[0]}) the "
                "environment has no admissible next input: the assumptions stop the world, so "
                "the controller is trivially correct from there",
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
            _warning(
                play.where(""),
                message,
                "check the play's regions, health sensors and the assumptions that mention it",
                "play-never-performed",
            )
        )
    sensor_values = [dict(v.sensors) for v in views]

    def triggered(c: Contingency, sensors: dict[str, bool]) -> bool:
        return not any(sensors.get(h, True) for h in c.health_false) and all(
            sensors.get(h, False) for h in c.health_true
        )

    def active(c: Contingency, sensors: dict[str, bool]) -> bool:
        return triggered(c, sensors) and not any(
            triggered(m, sensors) for m in playbook.masking(c)
        )

    out.extend(
        _overlaps(
            playbook,
            lambda a, b: any(active(a, v) and active(b, v) for v in sensor_values),
        )
    )
    return tuple(out)
