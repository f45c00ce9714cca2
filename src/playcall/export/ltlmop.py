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
from dataclasses import dataclass
from typing import Literal, TypeAlias

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.export._lower import (
    Item,
    check_slugs_rules,
    classify,
    enum_value_terms,
    evaluate_partial,
    expand_compares,
    expand_exactly_one,
    is_enum_tautology,
    literal_assignment,
    make_next,
    push_next,
)
from playcall.export._render import Dialect, render
from playcall.export.names import NameScheme, NameTable, header_lines, words
from playcall.ltl.ast import (
    And,
    ExactlyOne,
    Formula,
    Iff,
    Implies,
    Next,
    Not,
    Or,
    Var,
    atoms,
)
from playcall.ltl.printers import Style
from playcall.playbook.model import Playbook
from playcall.spec.model import GR1Spec, Variable

__all__ = ["KEYWORDS", "SCHEME", "to_ltlmop"]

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
# substrings LTLMoP's sentence parser splits on (case-insensitive, not word-bounded)
_SPLITTERS = ("sensed", "activated", "stay", "finish")
LTLMOP_STYLE = Style(
    true="TRUE",
    false="FALSE",
    not_="!",
    next_="next",
    always="[]",
    eventually="<>",
    and_=" & ",
    or_=" | ",
    implies=" -> ",
    iff=" <-> ",
    one="",
    eq=" = ",
    ne=" != ",
    lt=" < ",
    le=" <= ",
    gt=" > ",
    ge=" >= ",
)
Kind: TypeAlias = Literal["sensor", "region", "action", "custom"]


@dataclass(frozen=True, slots=True)
class _Lit:
    name: str
    positive: bool
    primed: bool


def _lit(f: Formula) -> _Lit | None:
    positive = True
    if isinstance(f, Not):
        positive, f = False, f.arg
    primed = False
    if isinstance(f, Next):
        primed, f = True, f.arg
    if isinstance(f, Var):
        return _Lit(f.name, positive, primed)
    return None


def _conj_lits(f: Formula) -> list[_Lit] | None:
    parts = f.args if isinstance(f, And) else (f,)
    out = [_lit(p) for p in parts]
    if any(x is None for x in out):
        return None
    return [x for x in out if x is not None]


def _dnf(f: Formula) -> list[list[_Lit]] | None:
    parts = f.args if isinstance(f, Or) else (f,)
    out = [_conj_lits(p) for p in parts]
    if any(x is None for x in out):
        return None
    return [x for x in out if x is not None]


class _Props:
    """LTLMoP's propositions of a spec."""

    def __init__(self, spec: GR1Spec) -> None:
        self.spec = spec
        self.kind: dict[str, Kind] = {}
        self.sensors: list[str] = []
        self.actions: list[str] = []
        self.customs: list[str] = []
        self.regions: list[str] = []
        self.region_var: Variable | None = None
        self.domains: list[tuple[Variable, Formula]] = []
        problems: list[Diagnostic] = []
        enums = [v for v in spec.variables if v.kind == "enum" and v.owner == "sys"]
        region = next((v for v in enums if v.role == "region"), None)
        if region is None and enums and all(v.role == "other" for v in spec.variables):
            region = next((v for v in enums if v.name == "region"), None)
        self.region_var = region
        for var in spec.variables:
            if var.kind == "int":
                problems.append(
                    Diagnostic(
                        SourceLocation(spec.source or spec.name, field=var.name),
                        f"LTLMoP has only boolean propositions; {var.name} is an integer",
                        "export to slugs, Spectra or TLSF instead",
                        "export-unsupported",
                    )
                )
                continue
            props = (var.name,) if var.kind == "bool" else var.values
            if var is region:
                kind: Kind = "region"
                self.regions.extend(props)
            elif var.owner == "env":
                kind = "sensor"
                self.sensors.extend(props)
            elif var.role == "behavior":
                kind = "action"
                self.actions.extend(props)
            else:
                kind = "custom"
                self.customs.extend(props)
            for p in props:
                self.kind[p] = kind
            if var.kind == "enum" and var is not region:
                dom = expand_exactly_one(ExactlyOne(tuple(Var(v) for v in var.values)))
                self.domains.append((var, dom))
        if problems:
            raise InputError(problems)

    @property
    def robot(self) -> list[str]:
        return [*self.actions, *self.customs]

    def side(self, name: str) -> Literal["env", "sys"]:
        return "env" if self.kind[name] == "sensor" else "sys"

    def literal(self, var: Variable, primed: bool, value: int) -> Formula:
        if var.kind == "bool":
            atom = push_next(Var(var.name), primed)
            return atom if value else Not(atom)
        return push_next(Var(var.values[value]), primed)


_PHRASE: dict[tuple[str, bool, bool], str] = {}
for _kind, _verb in (("region", "in"), ("sensor", "sensing"), ("robot", "activating")):
    for _primed, _tense in ((True, "are"), (False, "were")):
        _PHRASE[(_kind, _primed, True)] = f"you {_tense} {_verb}"
        _PHRASE[(_kind, _primed, False)] = f"you {_tense} not {_verb}"


class _English:
    def __init__(self, props: _Props, names: NameTable) -> None:
        self.props = props
        self.names = names

    def _k(self, name: str) -> str:
        kind = self.props.kind[name]
        return "robot" if kind in ("action", "custom") else kind

    def ok_names(self, f: Formula) -> bool:
        for name, _ in atoms(f):
            if name not in self.props.kind:
                return False
            low = self.names(name).lower()
            if any(s in low for s in _SPLITTERS):
                return False
        return True

    # -- conditions ------------------------------------------------------------------

    def condition(self, f: Formula, liveness: bool) -> str | None:
        dnf = _dnf(f)
        if dnf is None:
            return None
        texts = [self._conjunction(c, liveness) for c in dnf]
        if any(t is None for t in texts):
            return None
        return " or ".join(t for t in texts if t is not None)

    def _conjunction(self, lits: list[_Lit], liveness: bool) -> str | None:
        if liveness and any(x.primed for x in lits):
            return None
        groups: list[str] = []
        for primed in (False, True):
            group = [x for x in lits if x.primed == primed]
            if not group:
                continue
            tense = True if liveness else primed
            positives = sorted(
                (x for x in group if x.positive), key=lambda x: self._k(x.name) != "region"
            )
            if positives:
                first = positives[0]
                body = " and ".join(self.names(x.name) for x in positives)
                groups.append(f"{_PHRASE[(self._k(first.name), tense, True)]} {body}")
            for x in group:
                if not x.positive:
                    phrase = _PHRASE[(self._k(x.name), tense, False)]
                    groups.append(f"{phrase} {self.names(x.name)}")
        return " and ".join(groups)

    # -- requirements ----------------------------------------------------------------

    def words(self, f: Formula, primed: bool, top: bool = True) -> str | None:
        """A boolean formula over literals of one tense, in and/or/not words."""
        if isinstance(f, Next):
            return self.names(f.arg.name) if primed and isinstance(f.arg, Var) else None
        if isinstance(f, Var):
            return None if primed else self.names(f.name)
        if isinstance(f, Not):
            inner = self.words(f.arg, primed, False)
            return None if inner is None else f"not {inner}"
        if isinstance(f, And | Or):
            parts = [self.words(a, primed, False) for a in f.args]
            if any(p is None for p in parts):
                return None
            text = (" and " if isinstance(f, And) else " or ").join(p for p in parts if p)
            return text if top else f"({text})"
        return None

    def _sides(self, f: Formula) -> set[str]:
        return {self.props.side(n) for n, _ in atoms(f)}

    # -- sentences -------------------------------------------------------------------

    def env_init(self, f: Formula) -> str | None:
        lits = _conj_lits(f)
        if lits is not None and all(self.props.kind.get(x.name) == "sensor" for x in lits):
            named = {x.name for x in lits}
            if all(not x.positive for x in lits) and named == set(self.props.sensors):
                return "Env starts with false"
        if self._sides(f) != {"env"}:
            return None
        text = self.words(f, False)
        return None if text is None else f"Env starts with {text}"

    def sys_init(self, f: Formula) -> str | None:
        lits = _conj_lits(f)
        if lits is None:
            if self._sides(f) == {"sys"} and not any(
                self.props.kind[n] == "region" for n, _ in atoms(f)
            ):
                text = self.words(f, False)
                return None if text is None else f"Robot starts with {text}"
            return None
        regions = [x for x in lits if self.props.kind.get(x.name) == "region"]
        robot = [x for x in lits if self.props.kind.get(x.name) in ("action", "custom")]
        if len(regions) + len(robot) != len(lits):
            return None
        where = [x for x in regions if x.positive]
        if len(where) > 1 or (not where and regions):
            return None
        text = "Robot starts"
        if where:
            text += f" in {self.names(where[0].name)}"
        if robot:
            if all(not x.positive for x in robot) and {x.name for x in robot} == set(
                self.props.robot
            ):
                text += " with false"
            else:
                parts = [
                    self.names(x.name) if x.positive else f"not {self.names(x.name)}" for x in robot
                ]
                text += " with " + " and ".join(parts)
        return text if (where or robot) else None

    def safety(self, f: Formula, owner: str) -> str | None:
        """A transition formula (next operators on variables)."""
        if isinstance(f, Iff):
            head = _lit(f.left)
            if (
                head is not None
                and head.positive
                and head.primed
                and self.props.side(head.name) == owner
            ):
                cond = self.condition(f.right, False)
                if cond is not None:
                    return f"{self._do(head.name, owner)} if and only if {cond}"
        if isinstance(f, Implies):
            cond = self.condition(f.left, False)
            req = self._requirement(f.right, owner)
            if cond is not None and req is not None:
                return f"If {cond} then {req}"
        req = self._requirement(f, owner)
        return None if req is None else req[0].upper() + req[1:]

    def _do(self, name: str, owner: str) -> str:
        return f"{'Do' if owner == 'sys' else 'Sense'} {self.names(name)}"

    def _requirement(self, f: Formula, owner: str) -> str | None:
        if self._sides(f) != {owner}:
            return None
        head = _lit(f)
        if (
            head is not None
            and head.primed
            and head.positive
            and owner == "sys"
            and self.props.kind[head.name] != "region"
        ):
            return f"do {self.names(head.name)}"
        text = self.words(f, True)
        return None if text is None else f"always {text}"

    def liveness(self, f: Formula, owner: str) -> str | None:
        if isinstance(f, Implies):
            cond = self.condition(f.left, True)
            goal = self._goal(f.right, owner)
            if cond is not None and goal is not None:
                return f"If {cond} then {goal}"
        goal = self._goal(f, owner)
        return None if goal is None else goal[0].upper() + goal[1:]

    def _goal(self, f: Formula, owner: str) -> str | None:
        text = self.words(f, False)
        if text is None or self._sides(f) != {owner}:
            return None
        kinds = {self.props.kind[n] for n, _ in atoms(f)}
        if kinds == {"region"}:
            return f"visit {text}"
        if kinds <= {"action", "custom"}:
            return f"infinitely often do {text}"
        if kinds == {"sensor"}:
            return f"infinitely often sense {text}"
        return f"infinitely often {text}"


def _lower(spec: GR1Spec, props: _Props, f: Formula) -> Formula:
    f = expand_exactly_one(f)
    f = enum_value_terms(spec, f)
    f = push_next(f)
    return expand_compares(spec, f, props.literal)


def _ltl(f: Formula, d: Dialect, kind: str) -> str:
    text = render(f, d)
    if kind == "liveness":
        return f"[]<>({text})"
    if kind == "init":
        return text
    return f"[]({text})"


@dataclass
class _Out:
    lines: list[str]
    fallback: int = 0


def to_ltlmop(spec: GR1Spec, *, playbook: Playbook | None = None, header: bool = True) -> str:
    """The spec as an LTLMoP ``.spec`` file (``playbook``, if given, adds descriptions
    and region hints). Raises :class:`~playcall.errors.InputError` for specs LTLMoP
    cannot express (integer variables)."""
    items = classify(spec, "LTLMoP")
    check_slugs_rules(spec, items, "LTLMoP")
    props = _Props(spec)
    names = NameTable(SCHEME, spec.source or spec.name)
    names.add_all([*props.sensors, *props.regions, *props.actions, *props.customs])
    eng = _English(props, names)
    d = Dialect(LTLMOP_STYLE, names, lambda n: f"next({n})")
    init_values = literal_assignment(spec, [i.body for i in items if i.kind == "init"])

    groups: dict[str, _Out] = {
        key: _Out([]) for key in ("init", "env", "map", "sys", "env_live", "sys_live")
    }

    def group_of(item: Item) -> str:
        if item.kind == "init":
            return "init"
        if item.kind == "liveness":
            return "env_live" if item.owner == "env" else "sys_live"
        if item.owner == "env":
            return "env"
        kinds = {p.kind for p in item.source.provenance}
        return "map" if kinds == {"map"} else "sys"

    def emit(
        out: _Out, item: Item | None, sentence: str | None, f: Formula, kind: str, note: str = ""
    ) -> None:
        label = item.label if item is not None else ""
        if header and (label or note):
            detail = _detail(item) if item is not None else ""
            out.lines.append(f"# {label}{note}{detail}".rstrip())
        if sentence is not None:
            out.lines.append(sentence)
            return
        out.fallback += 1
        out.lines.append("# LTL (no structured-English form):")
        out.lines.append(_ltl(f, d, kind))

    for item in items:
        out = groups[group_of(item)]
        if is_enum_tautology(spec, item.body) and props.region_var is not None:
            found = spec.enum_value(_first_name(item.body))
            if found is not None and found[0] is props.region_var:
                if header:
                    out.lines.append(
                        f"# {item.label}: exactly one region at a time, which LTLMoP's "
                        "region encoding guarantees"
                    )
                continue
        body = _lower(spec, props, item.body)
        english = eng.ok_names(body)
        if item.kind == "init":
            sentence = None
            if english:
                sentence = eng.env_init(body) if item.owner == "env" else eng.sys_init(body)
            emit(out, item, sentence, body, "init")
        elif item.kind == "liveness":
            sentence = eng.liveness(body, item.owner) if english else None
            emit(out, item, sentence, body, "liveness")
        elif item.kind == "pre_state":
            emit(out, item, None, body, "safety", " (pre-state constraint)")
        else:
            step = _lower(spec, props, make_next(item.body)) if item.kind == "invariant" else body
            sentence = eng.safety(step, item.owner) if english else None
            emit(out, item, sentence, step, "safety")
            if item.kind == "invariant":
                implied = evaluate_partial(spec, item.body, init_values)
                if implied is True:
                    if header:
                        out.lines.append("#   (its initial copy holds by the initial conditions)")
                else:
                    init_sentence = None
                    if english:
                        init_sentence = (
                            eng.env_init(body) if item.owner == "env" else eng.sys_init(body)
                        )
                    emit(
                        groups["init"],
                        item,
                        init_sentence,
                        body,
                        "init",
                        " (invariant, initial state)",
                    )
    for var, dom in props.domains:
        owner = var.owner
        out = groups["env" if owner == "env" else "sys"]
        note = f"# range of {var.name}: exactly one value" if header else ""
        if note:
            out.lines.append(note)
        out.fallback += 2
        out.lines.append("# LTL (no structured-English form):")
        out.lines.append(render(dom, d))
        out.lines.append("# LTL (no structured-English form):")
        out.lines.append(f"[]({render(push_next(Next(dom)), d)})")

    fallback = sum(o.fallback for o in groups.values())
    lines: list[str] = []
    if header:
        lines.extend(header_lines(spec, "LTLMoP specification", "#", names))
        if fallback:
            lines.append(
                f"# {fallback} line(s) are LTL (marked below), which LTLMoP's structured-English "
                "parser does not read; add them by hand or export to slugs"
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
    hints = _region_hints(props, names, playbook, region_file) if header else []
    if hints:
        lines.extend(hints)
        lines.append("")
    titles = {
        "init": "Initial conditions",
        "env": "Assumptions about the environment",
        "map": "The regions map",
        "sys": "Robot safety",
        "env_live": "Environment liveness",
        "sys_live": "Robot goals",
    }
    for key, out in groups.items():
        if not out.lines:
            continue
        lines.append(f"# {titles[key]}")
        lines.extend(out.lines)
        lines.append("")
    return "\n".join(lines).rstrip("\n") + "\n"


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
    props: _Props, names: NameTable, playbook: Playbook | None, region_file: str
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
