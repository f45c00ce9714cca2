"""The exporter contract (playcall.export.contract): every format is an Exporter object
that export_spec runs through one prologue (classification, the shared variable-use
rules) and one loop (lowering, the writer's sections), and the per-format functions are
that same run."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest

from playcall.errors import InputError
from playcall.export import (
    EXPORTERS,
    FORMATS,
    SUFFIXES,
    Exporter,
    export_spec,
    exporter,
    to_ltlmop,
    to_slugsin,
    to_spectra,
    to_structuredslugs,
    to_tlsf,
)
from playcall.export.contract import Entry, Job, Lowering, Printer
from playcall.export.names import NameScheme, NameTable
from playcall.ltl import parse, to_ascii
from playcall.ltl.rewrite import push_next
from playcall.pipeline import load_spec
from playcall.spec.model import GR1Spec, SpecFormula, Variable

ROOT = Path(__file__).resolve().parent.parent


class Listing:
    """A tiny format: one line per formula and per variable, in the order the run hands
    them over."""

    name = "listing"
    suffix = ".txt"
    target = "Listing"
    liveness_next_outputs = False
    scheme = NameScheme("Listing", re.compile(r"[a-z][a-z0-9]*"))

    def lowering(self, spec: GR1Spec) -> Lowering:
        return push_next

    def printer(self, spec: GR1Spec, names: NameTable) -> Printer:
        return to_ascii

    def sections(self, job: Job) -> _ListingSections:
        return _ListingSections(job)


class _ListingSections:
    def __init__(self, job: Job) -> None:
        self.job = job
        self.lines: list[str] = []
        job.names.add_all(v.name for v in job.spec.variables)

    def add(self, entry: Entry) -> None:
        step = "" if entry.step is None else f" / next: {self.job.render(entry.step)}"
        self.lines.append(
            f"{entry.part} {entry.kind} {entry.label}: {self.job.render(entry.body)}{step}"
        )

    def variable(self, var: Variable) -> None:
        self.lines.append(f"var {self.job.names(var.name)}")

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


def small_spec(**parts: tuple[SpecFormula, ...]) -> GR1Spec:
    return GR1Spec(
        name="small",
        variables=(Variable("req", "env"), Variable("grant", "sys")),
        **parts,  # type: ignore[arg-type]
    )


def sf(text: str, label: str) -> SpecFormula:
    return SpecFormula(parse(text), (), label)


def test_every_format_is_an_exporter_in_the_registry() -> None:
    assert tuple(EXPORTERS) == FORMATS
    for name, found in EXPORTERS.items():
        assert found.name == name and exporter(name) is found
        assert SUFFIXES[name] == found.suffix
    with pytest.raises(ValueError, match="choose one of structuredslugs"):
        exporter("smv")


def test_any_exporter_object_runs_through_the_one_loop() -> None:
    listing: Exporter = Listing()
    spec = small_spec(
        env_init=(sf("!req", "ei"),),
        sys_safety=(sf("G (X req -> X grant)", "ss0"), sf("grant -> req", "ss1")),
        sys_liveness=(sf("G F (grant)", "sl"),),
    )
    assert export_spec(spec, listing).splitlines() == [
        "env_init init ei: !req",
        "sys_safety transition ss0: X req -> X grant",  # the top-level G stripped
        "sys_safety invariant ss1: grant -> req / next: X grant -> X req",
        "sys_liveness liveness sl: grant",  # the G F stripped
        "var req",
        "var grant",
    ]


def test_the_shared_prologue_refuses_what_no_target_expresses() -> None:
    spec = small_spec(
        env_init=(sf("grant", "ei"),),  # an output in the environment's initial condition
        sys_liveness=(sf("G F (F grant)", "sl"),),  # a temporal operator inside a body
    )
    with pytest.raises(InputError) as caught:
        export_spec(spec, Listing())
    assert [d.code for d in caught.value.diagnostics] == ["export-not-gr1"]
    with pytest.raises(InputError) as caught:
        export_spec(dataclasses.replace(spec, sys_liveness=()), Listing())
    assert [d.code for d in caught.value.diagnostics] == ["export-env-uses-output"]
    assert "Listing cannot express ei" in caught.value.diagnostics[0].message


@pytest.mark.parametrize("fmt", ["slugsin", "spectra", "tlsf"])
def test_a_comparison_too_large_to_enumerate_is_a_diagnostic(fmt: str) -> None:
    """Targets without integer arithmetic enumerate a comparison's values; past the limit
    that is an InputError at the formula (it used to escape as an internal error)."""
    spec = GR1Spec(
        name="big",
        variables=(Variable("x", "sys", "int", 0, 300), Variable("y", "sys", "int", 0, 300)),
        sys_safety=(sf("x' <= y + 1", "step"),),
    )
    with pytest.raises(InputError) as caught:
        export_spec(spec, fmt)
    (diagnostic,) = caught.value.diagnostics
    assert diagnostic.code == "export-too-large"
    assert "cannot express step" in diagnostic.message and "90601" in diagnostic.message
    # slugs has integer arithmetic: nothing to enumerate
    assert "x' <= (y + 1)" in export_spec(spec, "structuredslugs")


def test_the_format_functions_are_export_spec() -> None:
    loaded = load_spec(ROOT / "examples" / "isr" / "playbook.yaml")
    spec, playbook = loaded.spec, loaded.playbook
    for header in (True, False):
        assert to_structuredslugs(spec, header=header) == export_spec(
            spec, "structuredslugs", header=header
        )
        assert to_slugsin(spec, header=header) == export_spec(spec, "slugsin", header=header)
        assert to_spectra(spec, header=header) == export_spec(spec, "spectra", header=header)
        for strict in (False, True):
            assert to_tlsf(spec, strict=strict, header=header) == export_spec(
                spec, "tlsf", strict=strict, header=header
            )
        assert to_ltlmop(spec, playbook=playbook, header=header) == export_spec(
            spec, "ltlmop", playbook=playbook, header=header
        )
    assert "SEMANTICS:   Mealy,Strict" in export_spec(spec, "tlsf", strict=True)
    # formats without a use for an option ignore it
    assert export_spec(spec, "spectra", strict=True) == export_spec(spec, "spectra")
