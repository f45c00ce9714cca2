"""playcall.team: guarantees across the vehicles of a fleet (docs/team.md).

A fleet file's ``constraints:`` (shared resources, coverage, separation, formulas over
``uav-1.R_CS``-style names) are read by the fleet loader (:mod:`playcall.team.constraints`)
into :mod:`playcall.team.model` values. In **joint** mode the team's playbooks and its
constraints become one product specification (:func:`build_product`,
:func:`product_of_fleet`), synthesized and verified as one controller
(:func:`synthesize_team`), explained in team terms when impossible (:func:`explain_team`),
and run on the operator side by a :class:`Coordinator` (:func:`simulate_team` against a
random environment). In **contracts** mode (:mod:`playcall.team.contracts`) every vehicle
is synthesized alone against token contracts about its neighbours' outputs, one step
late (:func:`decompose`, :func:`synthesize_contracts`), the contracts are discharged
soundly (:func:`discharge`) and the vehicles' controllers run composed
(:func:`simulate_contracts`).

Modules: ``model`` (the constraints), ``names`` (formulas over qualified names),
``constraints`` (reading and validating them), ``compile`` (constraints → GR(1) formulas),
``product`` (the joint specification), ``joint`` (synthesis and explanation),
``coordinator`` (running the joint controller), ``contracts`` (contracts mode);
``playcall team`` is :mod:`playcall.cli.team`. The names below are loaded on first use,
so the fleet model can import the constraint types without loading the synthesis stack.
"""

from __future__ import annotations

import importlib
from typing import Any

from playcall.team.model import (
    AtMost,
    Coverage,
    Separation,
    TeamConstraint,
    TeamFormula,
    qualify,
    split_qualified,
)

_LAZY = {
    "Coordinator": "coordinator",
    "RandomEnvironment": "coordinator",
    "TeamRun": "coordinator",
    "TeamStep": "coordinator",
    "simulate_team": "coordinator",
    "TeamError": "product",
    "TeamMode": "product",
    "TeamProduct": "product",
    "build_product": "product",
    "product_of_fleet": "product",
    "TeamExplanation": "joint",
    "TeamSynthesis": "joint",
    "explain_team": "joint",
    "synthesize_team": "joint",
    "ContractDecomposition": "contracts",
    "ContractError": "contracts",
    "ContractSynthesis": "contracts",
    "Discharge": "contracts",
    "choose_mode": "contracts",
    "decompose": "contracts",
    "discharge": "contracts",
    "simulate_contracts": "contracts",
    "synthesize_contracts": "contracts",
    "compile_constraint": "compile",
    "parse_team_formula": "names",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'playcall.team' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"playcall.team.{module}"), name)
    globals()[name] = value
    return value


__all__ = [
    "AtMost",
    "ContractDecomposition",
    "ContractError",
    "ContractSynthesis",
    "Coordinator",
    "Coverage",
    "Discharge",
    "RandomEnvironment",
    "Separation",
    "TeamConstraint",
    "TeamError",
    "TeamExplanation",
    "TeamFormula",
    "TeamMode",
    "TeamProduct",
    "TeamRun",
    "TeamStep",
    "TeamSynthesis",
    "build_product",
    "choose_mode",
    "compile_constraint",
    "decompose",
    "discharge",
    "explain_team",
    "parse_team_formula",
    "product_of_fleet",
    "qualify",
    "simulate_contracts",
    "simulate_team",
    "split_qualified",
    "synthesize_contracts",
    "synthesize_team",
]
