"""playcall: correct-by-construction play-calling controllers for unmanned vehicles.

The public API, one entry point per pipeline stage (imported on first use, so that
``import playcall`` stays cheap and the BDD backend is loaded only when needed)::

    playbook = playcall.load_playbook("examples/isr/playbook.yaml")
    spec = playcall.compile_playbook(playbook)
    result = playcall.synthesize(spec)          # solve, symbolic controller, verification
    executor = playcall.make_executor(result.controller)   # runs it, no solver needed
    playcall.save_controller(result.controller, "isr.json")
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__version__ = "0.1.0.dev0"

_EXPORTS = {
    # errors
    "PlaycallError": "playcall.errors",
    "InputError": "playcall.errors",
    "UnrealizableError": "playcall.errors",
    "VacuousSpecification": "playcall.errors",
    "Diagnostic": "playcall.errors",
    "SourceLocation": "playcall.errors",
    # formulas
    "parse": "playcall.ltl",
    "to_ascii": "playcall.ltl",
    "to_unicode": "playcall.ltl",
    "to_latex": "playcall.ltl",
    # playbooks and specifications
    "Playbook": "playcall.playbook",
    "load_playbook": "playcall.playbook",
    "parse_playbook": "playcall.playbook",
    "GR1Spec": "playcall.spec.model",
    "compile_playbook": "playcall.spec.compiler",
    # synthesis
    "solve": "playcall.synthesis",
    "Solution": "playcall.synthesis",
    "SolverOptions": "playcall.synthesis",
    "load_spec": "playcall.pipeline",
    "synthesize": "playcall.pipeline",
    "controller_for": "playcall.pipeline",
    # controllers, verification, explanation
    "SymbolicController": "playcall.controller.symbolic",
    "Controller": "playcall.controller.model",
    "explicit_controller": "playcall.controller.extract",
    "load_controller": "playcall.controller.jsonio",
    "save_controller": "playcall.controller.jsonio",
    "verify_symbolic": "playcall.verify.symbolic",
    "verify_controller": "playcall.verify.checker",
    "explain": "playcall.verify.explain",
    "find_vacuity": "playcall.verify.vacuity",
    # running
    "Executor": "playcall.runtime.executor",
    "SymbolicExecutor": "playcall.runtime.symbolic",
    "make_executor": "playcall.runtime.symbolic",
    "simulate": "playcall.sim.discrete",
    "load_scenario": "playcall.sim.scenario",
    "export_spec": "playcall.export",
    "generate": "playcall.codegen",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'playcall' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
