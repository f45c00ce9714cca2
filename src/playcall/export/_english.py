"""LTLMoP's propositions of a spec and the structured-English sentences of its formulas
(see :mod:`playcall.export.ltlmop` for the grammar and its tense convention)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, TypeAlias

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.export.names import NameTable
from playcall.ltl.ast import And, ExactlyOne, Formula, Iff, Implies, Next, Not, Or, Var, atoms
from playcall.ltl.rewrite import expand_exactly_one
from playcall.spec.model import GR1Spec, Variable

__all__ = ["English", "Kind", "Lit", "Props"]

# substrings LTLMoP's sentence parser splits on (case-insensitive, not word-bounded)
_SPLITTERS = ("sensed", "activated", "stay", "finish")

Kind: TypeAlias = Literal["sensor", "region", "action", "custom"]


@dataclass(frozen=True, slots=True)
class Lit:
    name: str
    positive: bool
    primed: bool


def _lit(f: Formula) -> Lit | None:
    positive = True
    if isinstance(f, Not):
        positive, f = False, f.arg
    primed = False
    if isinstance(f, Next):
        primed, f = True, f.arg
    if isinstance(f, Var):
        return Lit(f.name, positive, primed)
    return None


def _conj_lits(f: Formula) -> list[Lit] | None:
    parts = f.args if isinstance(f, And) else (f,)
    out = [_lit(p) for p in parts]
    if any(x is None for x in out):
        return None
    return [x for x in out if x is not None]


def _dnf(f: Formula) -> list[list[Lit]] | None:
    parts = f.args if isinstance(f, Or) else (f,)
    out = [_conj_lits(p) for p in parts]
    if any(x is None for x in out):
        return None
    return [x for x in out if x is not None]


class Props:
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


_PHRASE: dict[tuple[str, bool, bool], str] = {}
for _kind, _verb in (("region", "in"), ("sensor", "sensing"), ("robot", "activating")):
    for _primed, _tense in ((True, "are"), (False, "were")):
        _PHRASE[(_kind, _primed, True)] = f"you {_tense} {_verb}"
        _PHRASE[(_kind, _primed, False)] = f"you {_tense} not {_verb}"


class English:
    def __init__(self, props: Props, names: NameTable) -> None:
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

    def _conjunction(self, lits: list[Lit], liveness: bool) -> str | None:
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
