"""Warnings for realizable but suspicious playbooks, read off the verified controller.

* ``play-never-performed``: no reachable state of the controller performs the play
  (its command true and one of its behaviors on) — the assumptions never let it be
  called, or the vehicle can never satisfy its conditions.
* ``vacuous-assumptions``: the environment has no admissible initial input, or from some
  reachable state no admissible next input at all. Such assumptions make a controller
  trivially correct (the environment cannot move), which is almost never what the play
  designer meant.

Regions unreachable from the start are reported by the playbook validator
(``unreachable-region``).
"""

from __future__ import annotations

from playcall.controller.model import Controller
from playcall.errors import Diagnostic, SourceLocation
from playcall.playbook.model import Playbook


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
