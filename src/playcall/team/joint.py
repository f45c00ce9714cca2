"""Joint synthesis: one controller for a whole team, and why a team cannot have one.

:func:`synthesize_team` hands the product specification (:mod:`playcall.team.product`)
to the same engine as a single vehicle's (:func:`playcall.pipeline.synthesize`: the GR(1)
fixpoint, the symbolic controller, the independent symbolic verifier), so the joint
controller is verified against every vehicle's assumptions and guarantees and every team
constraint at once. :func:`explain_team` runs :func:`playcall.verify.explain.explain` on
the product: its core names the vehicles' parts (``play uav-2.TrackTargetBC``,
``contingency uav-2.refuel``) and the team constraints (``team constraint bc-covered``,
with its fleet-file line), and adds suggestions for the patterns of team constraints.
"""

from __future__ import annotations

from dataclasses import dataclass

from playcall.controller.symbolic import SymbolicController
from playcall.pipeline import Progress, Synthesis, synthesize
from playcall.team.model import AtMost, Coverage, Separation, TeamConstraint
from playcall.team.product import TeamProduct
from playcall.verify.explain import Element, Explanation, Suggestion, explain

__all__ = ["TeamExplanation", "TeamSynthesis", "explain_team", "synthesize_team"]


@dataclass(frozen=True)
class TeamSynthesis:
    """The result of synthesizing a team's product: the pipeline's :class:`Synthesis`
    (timings, the verifier's result) and the product it was made from."""

    product: TeamProduct
    synthesis: Synthesis

    @property
    def realizable(self) -> bool:
        return self.synthesis.realizable

    @property
    def controller(self) -> SymbolicController | None:
        return self.synthesis.controller

    def sizes(self) -> dict[str, int]:
        """BDD sizes: the controller's nodes (all its BDDs, shared nodes once), its move
        relations', its winning region's, and the solver's peak of live nodes."""
        out: dict[str, int] = {}
        stats = getattr(self.synthesis.solution, "stats", None)
        if stats is not None:
            nodes = dict(stats.nodes)
            for key in ("peak", "winning"):
                if key in nodes:
                    out[f"solver {key}"] = int(nodes[key])
        controller = self.controller
        if controller is not None:
            out["controller"] = controller.node_count
            out["moves"] = controller.move_nodes
            out["winning region"] = len(controller.winning)
        return out


def synthesize_team(
    product: TeamProduct,
    *,
    semantics: str = "slugs",
    verify: bool = True,
    explicit: bool = False,
    allow_vacuous: bool = False,
    progress: Progress | None = None,
) -> TeamSynthesis:
    """Synthesize and verify the team's joint controller (``explicit=False`` by default:
    the joint machine is run symbolically, its states are never enumerated). Raises what
    :func:`~playcall.pipeline.synthesize` raises (a vacuous product, a controller that
    fails verification)."""
    result = synthesize(
        product.spec,
        semantics=semantics,
        vehicles=product.vehicles,
        explicit=explicit,
        verify=verify,
        allow_vacuous=allow_vacuous,
        progress=progress,
    )
    return TeamSynthesis(product, result)


@dataclass(frozen=True)
class TeamExplanation:
    """:func:`~playcall.verify.explain.explain` on the product, with suggestions in team
    terms (``suggestions``) besides the explanation's own."""

    product: TeamProduct
    explanation: Explanation
    suggestions: tuple[Suggestion, ...] = ()

    @property
    def realizable(self) -> bool:
        return self.explanation.realizable and self.explanation.vacuity is None

    @property
    def core(self) -> tuple[Element, ...]:
        return self.explanation.core

    def core_constraints(self) -> tuple[TeamConstraint, ...]:
        """The team constraints in the core."""
        names = {e.name for e in self.core if e.kind == "team"}
        return tuple(c for c in self.product.constraints if c.name in names)


def explain_team(product: TeamProduct, *, semantics: str = "slugs") -> TeamExplanation:
    """Why the team's product is unrealizable (a minimal core, a counter-play, team
    suggestions); for a realizable product the explanation is empty."""
    explanation = explain(product.spec, None, semantics=semantics)
    return TeamExplanation(product, explanation, _suggest(product, explanation.core))


def _vehicle_parts(
    core: tuple[Element, ...], vehicles: tuple[str, ...], kinds: set[str]
) -> list[Element]:
    out: list[Element] = []
    for element in core:
        if element.kind not in kinds:
            continue
        if any(element.name.startswith(v + ".") for v in vehicles):
            out.append(element)
    return out


def _suggest(product: TeamProduct, core: tuple[Element, ...]) -> tuple[Suggestion, ...]:
    out: list[Suggestion] = []
    in_core = {e.name for e in core if e.kind == "team"}
    for constraint in product.constraints:
        if constraint.name not in in_core:
            continue
        others = [e for e in core if not (e.kind == "team" and e.name == constraint.name)]
        against = "; ".join(e.description for e in others) or "the vehicles' own rules"
        if isinstance(constraint, Coverage):
            parts = _vehicle_parts(core, constraint.vehicles, {"contingency", "play"})
            size = len(constraint.vehicles)
            who = constraint.team or ", ".join(constraint.vehicles)
            if parts and constraint.count >= size:
                message = (
                    f"coverage {constraint.name} keeps all {size} of {who} in "
                    f"{constraint.region}, but {'; '.join(e.description for e in parts)} "
                    f"can send one of them away: nobody is free to leave"
                )
                fix = (
                    f"lower its count to {size - 1}, or add a vehicle to {who}, so that one "
                    "can leave while the others cover"
                )
            else:
                message = (
                    f"coverage {constraint.name} ({constraint.summary()}) cannot be kept "
                    f"together with: {against}"
                )
                fix = (
                    f"lower its count, add vehicles to {who}, or give the vehicles a way to "
                    f"stay in {constraint.region} (a contingency in it, a persistence "
                    "assumption)"
                )
            out.append(Suggestion(message, fix, constraint.location, "team-coverage-conflict"))
        elif isinstance(constraint, AtMost):
            out.append(
                Suggestion(
                    f"at_most {constraint.name} ({constraint.summary()}) cannot be kept "
                    f"together with: {against}",
                    f"raise its count above {constraint.count}, or let fewer vehicles need "
                    f"{constraint.region} at once (a persistence assumption on the sensor "
                    "that sends them there)",
                    constraint.location,
                    "team-at-most-conflict",
                )
            )
        elif isinstance(constraint, Separation):
            out.append(
                Suggestion(
                    f"separation {constraint.name} ({constraint.summary()}) cannot be kept "
                    f"together with: {against}",
                    "separate fewer vehicles or fewer regions, or call the plays that send "
                    "them there on one vehicle at a time",
                    constraint.location,
                    "team-separation-conflict",
                )
            )
        else:
            out.append(
                Suggestion(
                    f"team {constraint.kind} {constraint.name} conflicts with: {against}",
                    "weaken or remove it",
                    constraint.location,
                    "team-formula-conflict",
                )
            )
    return tuple(out)
