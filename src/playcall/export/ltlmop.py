"""Export a :class:`GR1Spec` as an LTLMoP project specification (``.spec``).

LTLMoP (Kress-Gazit, Finucane, Raman et al., Cornell) compiles a specification in
*structured English* (its ``parseEnglishToLTL``) over sensor, action, custom and region
propositions. The file has LTLMoP's layout: a SETTINGS part (``Actions:``,
``CompileOptions:``, ``Customs:``, ``RegionFile:``, ``Sensors:``) and a SPECIFICATION part
with ``Spec:`` (the sentences).

Propositions: environment booleans (play commands, sensors) are *sensors*; system
booleans with the behavior role are *actions*, other system booleans *customs*; the
region enum variable's values are LTLMoP's *regions* (mutually exclusive by LTLMoP's
own encoding, so ``one(...)`` over them holds by construction and is only noted in a
comment). Other enum variables become one proposition per value (with their "exactly one"
domain constraint); integer variables cannot be exported.

Sentences (LTLMoP's grammar, with its tense convention: in a safety statement
"you are ..." / "do" / "always" mean next values and "you were ..." current ones; in a
liveness statement everything is current):

* ``Env starts with ...`` / ``Robot starts in R with ...`` (``false``: all false);
* a biconditional invariant ``□(B ↔ D)`` as ``Do B if and only if <D>``, e.g.
  ``Do SearchArea if and only if you are in R_BC and TrackTargetBC and Fuel and Sensor
  and you are not sensing Target or ...`` (LTLMoP reads the propositions after a phrase
  by tense only, and rejects ``not`` there: a negated condition gets its own phrase);
* ``□(P → Q)`` as ``If <P> then always <Q>`` (``then do B`` for one action), ``□Q`` as
  ``Always <Q>``; the map ``□(R → ◯R ∨ ◯R')`` as ``If you were in R then always R or R'``;
* ``□◇(P → Q)`` as ``If <P> then visit / infinitely often do / infinitely often sense /
  infinitely often <Q>``.

An invariant's initial copy is omitted (with a comment) when the initial conditions
already imply it, which is the case for every playbook-derived invariant; otherwise it is
an initial-condition sentence or an LTL line. Formulas with no English form are written as
LTL lines in LTLMoP's syntax (``[](...)``, ``[]<>(...)``, ``next(...)``, ``!  &  |  ->
<->``), preceded by a comment; LTLMoP's structured-English parser does not read those
lines, so the header says how many there are (none for the ISR playbook).

Names that are words of the structured-English grammar (``if``, ``then``, ``do``,
``visit``, ``and``, ``not``, ``next``, ``you``, ``robot``, ``starts``, ...), LTLMoP's region
bits (``bit0``, ...) or not identifiers are escaped (:mod:`.names`); a formula whose names
contain a phrase LTLMoP's parser would split on (``sensed``, ``activated``, ``stay``) is
written in LTL.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

from playcall.export._classify import Item
from playcall.export._english import English, Props
from playcall.export._lower import (
    bool_literal,
    evaluate_partial,
    expand_compares,
    is_enum_tautology,
    literal_assignment,
    lowering,
)
from playcall.export._render import Dialect, render
from playcall.export.contract import Entry, ExportOptions, Job, Lowering, Printer, export_with
from playcall.export.names import NameScheme, NameTable, header_lines, words
from playcall.ltl.ast import Formula, Next, Var, atoms
from playcall.ltl.printers import ASCII
from playcall.ltl.rewrite import push_next
from playcall.playbook.model import Playbook
from playcall.spec.model import GR1Spec, Variable

__all__ = ["KEYWORDS", "LTLMOP", "SCHEME", "Ltlmop", "to_ltlmop"]

KEYWORDS = words(
    """
    if then do always and or not implies iff next true false unless only you robot it the
    are were is was in not sensing sense sensed activating activate activated did visit go
    to infinitely often stay there group all any env environment starts start with at
    least once after each time set reset on toggled when finished finish have has had
    empty of beginning end e s boundary others
    """
)
SCHEME = NameScheme(
    "LTLMoP",
    re.compile(r"[A-Za-z_][A-Za-z0-9_]*"),
    KEYWORDS,
    case_insensitive=True,
    reserved_pattern=re.compile(r"s?bit[0-9]+", re.IGNORECASE),
)
LTLMOP_STYLE = replace(
    ASCII, true="TRUE", false="FALSE", next_="next", always="[]", eventually="<>", one=""
)


def _literal(var: Variable, primed: bool, value: int) -> Formula:
    if var.kind == "bool":
        return bool_literal(var.name, primed, value)
    return push_next(Var(var.values[value]), primed)


@dataclass
class _Out:
    lines: list[str]
    fallback: int = 0


_TITLES = {
    "init": "Initial conditions",
    "env": "Assumptions about the environment",
    "map": "The regions map",
    "sys": "Robot safety",
    "env_live": "Environment liveness",
    "sys_live": "Robot goals",
}


def _group_of(item: Item) -> str:
    if item.kind == "init":
        return "init"
    if item.kind == "liveness":
        return "env_live" if item.owner == "env" else "sys_live"
    if item.owner == "env":
        return "env"
    kinds = {p.kind for p in item.source.provenance}
    return "map" if kinds == {"map"} else "sys"


class Ltlmop:
    """The LTLMoP exporter (:class:`~playcall.export.contract.Exporter`)."""

    name = "ltlmop"
    suffix = ".spec"
    target = "LTLMoP"
    liveness_next_outputs = False
    scheme = SCHEME

    def lowering(self, spec: GR1Spec) -> Lowering:
        return lowering(spec, lambda f: expand_compares(spec, f, _literal), enum_propositions=False)

    def printer(self, spec: GR1Spec, names: NameTable) -> Printer:
        d = Dialect(LTLMOP_STYLE, names, lambda n: f"next({n})")
        return lambda f: render(f, d)

    def sections(self, job: Job) -> _Sections:
        return _Sections(job)


class _Sections:
    def __init__(self, job: Job) -> None:
        self.job = job
        self.header = job.options.header
        self.props = props = Props(job.spec)
        job.names.add_all([*props.sensors, *props.regions, *props.actions, *props.customs])
        self.eng = English(props, job.names)
        inits = [i.body for i in job.items if i.kind == "init"]
        self.init_values = literal_assignment(job.spec, inits)
        self.groups: dict[str, _Out] = {key: _Out([]) for key in _TITLES}
        self.domains = {var.name: dom for var, dom in props.domains}

    def _ltl(self, f: Formula, kind: str) -> str:
        text = self.job.render(f)
        if kind == "liveness":
            return f"[]<>({text})"
        if kind == "init":
            return text
        return f"[]({text})"

    def _emit(
        self, out: _Out, item: Item, sentence: str | None, f: Formula, kind: str, note: str = ""
    ) -> None:
        if self.header and (item.label or note):
            out.lines.append(f"# {item.label}{note}{_detail(item)}".rstrip())
        if sentence is not None:
            out.lines.append(sentence)
            return
        out.fallback += 1
        out.lines.append("# LTL (no structured-English form):")
        out.lines.append(self._ltl(f, kind))

    def _init_sentence(self, f: Formula, owner: str) -> str | None:
        return self.eng.env_init(f) if owner == "env" else self.eng.sys_init(f)

    def add(self, entry: Entry) -> None:
        spec, props, eng, item = self.job.spec, self.props, self.eng, entry.item
        out = self.groups[_group_of(item)]
        if is_enum_tautology(spec, item.body) and props.region_var is not None:
            found = spec.enum_value(_first_name(item.body))
            if found is not None and found[0] is props.region_var:
                if self.header:
                    out.lines.append(
                        f"# {item.label}: exactly one region at a time, which LTLMoP's "
                        "region encoding guarantees"
                    )
                return
        body = entry.body
        english = eng.ok_names(body)
        if item.kind == "init":
            sentence = self._init_sentence(body, item.owner) if english else None
            self._emit(out, item, sentence, body, "init")
        elif item.kind == "liveness":
            sentence = eng.liveness(body, item.owner) if english else None
            self._emit(out, item, sentence, body, "liveness")
        elif item.kind == "pre_state":
            self._emit(out, item, None, body, "safety", " (pre-state constraint)")
        else:
            step = entry.step if entry.step is not None else body
            sentence = eng.safety(step, item.owner) if english else None
            self._emit(out, item, sentence, step, "safety")
            if entry.step is None:
                return
            if evaluate_partial(spec, item.body, self.init_values) is True:
                if self.header:
                    out.lines.append("#   (its initial copy holds by the initial conditions)")
                return
            init_sentence = self._init_sentence(body, item.owner) if english else None
            self._emit(
                self.groups["init"],
                item,
                init_sentence,
                body,
                "init",
                " (invariant, initial state)",
            )

    def variable(self, var: Variable) -> None:
        dom = self.domains.get(var.name)
        if dom is None:
            return
        out = self.groups["env" if var.owner == "env" else "sys"]
        if self.header:
            out.lines.append(f"# range of {var.name}: exactly one value")
        out.fallback += 2
        out.lines.append("# LTL (no structured-English form):")
        out.lines.append(self.job.render(dom))
        out.lines.append("# LTL (no structured-English form):")
        out.lines.append(f"[]({self.job.render(push_next(Next(dom)))})")

    def text(self) -> str:
        spec, names, props, header = self.job.spec, self.job.names, self.props, self.header
        fallback = sum(o.fallback for o in self.groups.values())
        lines: list[str] = []
        if header:
            lines.extend(header_lines(spec, "LTLMoP specification", "#", names))
            if fallback:
                lines.append(
                    f"# {fallback} line(s) are LTL (marked below), which LTLMoP's "
                    "structured-English parser does not read; add them by hand or export to slugs"
                )
        lines.append("# This is a specification definition file for the LTLMoP toolkit.")
        lines.append("# Format details are described at the beginning of each section below.")
        lines.append("")
        lines.append("")
        lines.append("======== SETTINGS ========")
        lines.append("")
        lines.append(
            "Actions: # List of action propositions and their state (enabled = 1, disabled = 0)"
        )
        lines.extend(f"{names(a)}, 1" for a in props.actions)
        lines.append("")
        lines.append("CompileOptions:")
        lines.extend(
            [
                "convexify: False",
                "parser: structured",
                "fastslow: False",
                "decompose: False",
                "use_region_bit_encoding: True",
                "synthesizer: slugs",
            ]
        )
        lines.append("")
        lines.append("Customs: # List of custom propositions")
        lines.extend(names(c) for c in props.customs)
        lines.append("")
        lines.append("RegionFile: # Relative path of region description file")
        region_file = f"{names.scheme.escape(spec.name or 'spec')}.regions"
        lines.append(region_file)
        lines.append("")
        lines.append(
            "Sensors: # List of sensor propositions and their state (enabled = 1, disabled = 0)"
        )
        lines.extend(f"{names(s)}, 1" for s in props.sensors)
        lines.append("")
        lines.append("")
        lines.append("======== SPECIFICATION ========")
        lines.append("")
        lines.append("Spec: # Specification in structured English")
        playbook = self.job.options.playbook
        hints = _region_hints(props, names, playbook, region_file) if header else []
        if hints:
            lines.extend(hints)
            lines.append("")
        for key, out in self.groups.items():
            if not out.lines:
                continue
            lines.append(f"# {_TITLES[key]}")
            lines.extend(out.lines)
            lines.append("")
        return "\n".join(lines).rstrip("\n") + "\n"


LTLMOP = Ltlmop()


def to_ltlmop(spec: GR1Spec, *, playbook: Playbook | None = None, header: bool = True) -> str:
    """The spec as an LTLMoP ``.spec`` file (``playbook``, if given, adds descriptions
    and region hints). Raises :class:`~playcall.errors.InputError` for specs LTLMoP
    cannot express (integer variables)."""
    return export_with(LTLMOP, spec, ExportOptions(header=header, playbook=playbook))


def _first_name(f: Formula) -> str:
    for name, _ in sorted(atoms(f)):
        return name
    return ""


def _detail(item: Item) -> str:
    details: list[str] = []
    for prov in item.source.provenance:
        if prov.kind in ("play", "contingency", "assumption", "guarantee") and prov.detail:
            text = " ".join(prov.detail.split())
            if text and text not in details:
                details.append(text)
    return (": " + "; ".join(details)) if details else ""


def _region_hints(
    props: Props, names: NameTable, playbook: Playbook | None, region_file: str
) -> list[str]:
    """Comments describing the regions LTLMoP's region file must define."""
    if not props.regions:
        return []
    listed = ", ".join(names(r) for r in props.regions)
    out = [f"# Regions: {region_file} must define {listed}"]
    if playbook is not None:
        for region, neighbours in playbook.adjacency:
            near = ", ".join(names(n) for n in neighbours) or "-"
            out.append(f"#   {names(region)} adjacent to {near}")
        for r in playbook.regions:
            if r.polygon:
                pts = " ".join(f"({x:g},{y:g})" for x, y in r.polygon)
                out.append(f"#   {names(r.name)} polygon {pts}")
    return out
