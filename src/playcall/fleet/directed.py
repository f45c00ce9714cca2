"""Directed vehicles: a constrained team's vehicles answer with the joint controller.

A vehicle named by one of the fleet file's team ``constraints:`` (docs/team.md) does not
step its own controller once the mission runs: the team's coordinator
(:mod:`playcall.fleet.teamrun`) steps the joint controller for the whole team and sends
each vehicle its part, a signed :class:`~playcall.fleet.messages.Directive` (the values
of the vehicle's outputs, in its own names). :class:`DirectedStepper` is the vehicle's
side: a :class:`~playcall.sim.continuous.Stepper` whose steps apply the last directive
instead of the vehicle's controller (which still gives the vocabulary: plays, sensors,
outputs, and the initial step: the vehicle starts, and holds, in its controller's initial
state until the first directive arrives).

It steps when a directive arrives (``directive``) and when its inputs change (a call or
a sensor reading: ``inputs``, so that its state reports them to the coordinator at
once); never on arrival or to settle, which are the coordinator's business (it steps the
team when every vehicle has arrived).
"""

from __future__ import annotations

from collections.abc import Mapping

from playcall.controller.model import view_valuation
from playcall.controller.symbolic import AnyController
from playcall.fleet.messages import Directive, Rejected
from playcall.fleet.model import Fleet
from playcall.sim.continuous import Stepper, StepRecord

__all__ = ["DirectedStepper", "directed_vehicles"]


def directed_vehicles(fleet: Fleet) -> tuple[str, ...]:
    """The vehicles of ``fleet`` that one of its team constraints names, in fleet order:
    they run directed by the coordinator."""
    named = {v for c in fleet.constraints for v in c.vehicles}
    return tuple(v for v in fleet.vehicle_ids if v in named)


class DirectedStepper(Stepper):
    """A stepper that applies the coordinator's directives (see the module docstring)."""

    def __init__(self, controller: AnyController) -> None:
        super().__init__(controller)
        spec = controller.spec
        self.outputs = {v.name: v for v in spec.variables if v.owner == "sys"}
        self._directive: Directive | None = None
        self.applied: Directive | None = None

    def direct(self, directive: Directive) -> None:
        """Take ``directive`` at the next step; :class:`Rejected` ("malformed") when its
        values are not exactly this vehicle's outputs, each in its range."""
        given = dict(directive.values)
        if set(given) != set(self.outputs):
            missing = sorted(set(self.outputs) - set(given))
            extra = sorted(set(given) - set(self.outputs))
            raise Rejected(
                "malformed",
                f"directive outputs differ from the vehicle's (missing {missing}, unknown "
                f"{extra})",
            )
        for name, value in given.items():
            var = self.outputs[name]
            if not var.low <= value <= var.high:
                raise Rejected("malformed", f"directive output {name}={value} is out of range")
        self._directive = directive

    @property
    def waiting(self) -> bool:
        """Whether a directive has arrived that no step has applied yet."""
        return self._directive is not None

    def due(self, physical: str | None) -> str | None:
        del physical
        if self._directive is not None:
            return "directive"
        if self._stepped_inputs is None or self._inputs != self._stepped_inputs:
            return "inputs"
        return None

    def step(self, reason: str, *, time: float = 0.0, physical: str | None = None) -> StepRecord:
        del physical
        if self._directive is not None:
            self.applied, self._directive = self._directive, None
        last = self.last
        inputs = dict(self._inputs)
        if self.applied is None:  # no directive yet: hold the initial outputs
            outputs: Mapping[str, int] = {k: v for k, v in last.values if k in self.outputs}
            state = last.state
            events: tuple[tuple[str, str], ...] = ()
        else:
            outputs = dict(self.applied.values)
            state = self.applied.state
            events = tuple((e, f"team step {self.applied.step}: {e}") for e in self.applied.events)
        values = {**inputs, **outputs}
        view = view_valuation(self.controller.spec, values)
        self._stepped_inputs = dict(inputs)
        record = StepRecord(
            step=last.step + 1,
            time=round(time, 9),
            reason=reason,
            inputs=tuple(sorted(inputs.items())),
            state=state,
            values=tuple(sorted(values.items())),
            play=view.play,
            region=view.region,
            behaviors=view.behaviors,
            events=events,
        )
        self._last = record
        return record
