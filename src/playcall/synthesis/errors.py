"""Errors of the strategy layer (all :class:`playcall.errors.PlaycallError`)."""

from __future__ import annotations

from playcall.errors import PlaycallError

__all__ = ["InadmissibleInputs", "StateLimitExceeded", "StrategyError"]


class StrategyError(PlaycallError):
    """A strategy cannot move: a state outside the winning region, a malformed valuation,
    or (never for correct solutions) no move in the rings."""


class InadmissibleInputs(StrategyError):
    """The given inputs violate the environment assumptions (initial condition or
    safety) in the current state: the controller's guarantees no longer apply. (The
    reference strategy raises it; the executors report the same situation as the event
    :class:`playcall.runtime.executor.AssumptionBroken` and go on with a fallback.)"""


class StateLimitExceeded(PlaycallError):
    """Enumerating an explicit machine reached its ``max_states`` bound."""

    def __init__(self, max_states: int) -> None:
        super().__init__(
            f"the explicit controller has more than {max_states} states; raise max_states or "
            "step the symbolic strategy instead (SymbolicStrategy.initial/step)"
        )
        self.max_states = max_states
