"""Contracts mode: each vehicle synthesized alone, against assumptions about its
neighbours' published outputs, and the contracts discharged soundly (docs/team.md,
"Contracts mode").

The decomposition (:func:`decompose`)
-------------------------------------
Every vehicle keeps its own specification (its playbook compiled as in joint mode) and
gets, per shared region, a **token ring**. An ``at_most {count: k, in: R}`` over the
vehicles v_0 ... v_{n-1} has k rings (token m starts at v_m); a ``separation`` has one
ring (k = 1) per region of ``not_same_region``. In a ring every vehicle v has

* outputs ``RING.tok`` (v holds the token) and ``RING.held`` (for how many consecutive
  steps, 0 ... B, B = ``hold_bound``), which it publishes;
* an input ``PRED.RING.tok``: its predecessor's token *as published one step late*
  (at step t+1 the value PRED had at step t; at step 0 the value PRED starts with).

Its guarantees (``contract:RING:...`` labels, all of them formulas of the vehicle's own
specification, so the synthesized controller is verified against them):

* ``init``: v holds the token iff it is the ring's initial holder (``held`` = 1, else 0);
* ``enter``: ``R → ⋁ tok`` (an invariant over the region's rings): v is in R only while
  it holds a token of R;
* ``acquire``: ``◯tok → tok ∨ pass`` with ``pass = in ∧ ¬◯in`` (the predecessor's token
  fell): a token is never created;
* ``take``: ``¬tok ∧ pass → ◯tok``: a token passed on is never lost;
* ``count`` and ``release``: ``held`` counts the consecutive steps with the token and a
  holder with ``held = B`` lets it go (``¬◯tok``): an *unconditional* bounded release,
  a safety property that needs no assumption about anybody.

Its assumptions about the predecessor (``contract:RING:...`` in the environment's
parts): ``init`` (the input starts as PRED's published initial value) and the liveness
``□◇in`` and ``□◇¬in`` (PRED takes the token again and again and passes it on). No
safety assumption is made about a neighbour: the vehicle's safety guarantees hold for
any value of the inputs.

``coverage`` is refused (:class:`ContractError`): keeping a region covered needs a
hand-over between vehicles whose timing depends on the others' liveness, and this module
has no sound rule for it; joint mode does it. A team ``guarantee``/``assumption`` is
split into its GR(1) parts and a safety or initial part into its conjuncts; each piece
that speaks of one vehicle goes to that vehicle's specification (so the conjunction of
the vehicles' pieces is the formula), and a piece that relates several vehicles is
refused.

The discharge (:func:`discharge`)
---------------------------------
The rule is the composition theorem of Abadi and Lamport ("Conjoining specifications",
ACM TOPLAS 17(3), 1995) for safety, with a non-circular order for liveness:

1. every vehicle's controller, verified by the independent verifier, keeps its safety
   guarantees at every step for *every* input its environment safety admits (none of
   which is about a neighbour), so each guarantee holds at step t+1 whenever the
   vehicle's assumptions held up to step t+1; an assumption about a neighbour at step
   t+1 is about the neighbour's outputs at step t (the one-step delay), so each
   guarantee holds one step longer than the assumptions it relies on (Abadi–Lamport's
   ``E +▷ M``);
2. the **composition of the contract guarantees** (every vehicle's ``contract:`` safety
   and initial formulas, renamed into the team's names, with the wiring
   ``◯PRED.RING.tok-as-seen-by-v = PRED.RING.tok`` and the initial values) is a small
   transition system over the contract variables alone (tokens, counters, delayed
   copies and the regions); its reachable states are computed with BDDs in a manager
   of their own;
3. **safety**: every team constraint the rings stand for (the ``at_most``/``separation``
   invariants, compiled as in joint mode) and every safety assumption about a neighbour,
   renamed (``◯in`` becomes the neighbour's output of the same step), holds in every
   reachable state: an implication of BDDs;
4. **liveness**: every liveness assumption about a neighbour, renamed (``in`` becomes
   the neighbour's output: □◇ does not see a delay of one step), is inevitable from every
   reachable state: ``Reach ⊆ AF a`` on the composition of safety guarantees alone, with
   no fairness. So the liveness a vehicle relies on follows from the others' *safety*
   guarantees (the bounded release and the hand-over), never from their liveness
   guarantees: the circular liveness of a token ring is broken by the bound.

Each vehicle's liveness guarantees (its playbook's goals) then hold under its own
environment's assumptions, which are the team's environment's. :func:`simulate_contracts`
is the second line of evidence: the separately synthesized controllers, composed with the
one-step wiring, against a seeded random environment, with every team constraint checked
at every step by the explicit evaluator.

Why one module of this size: contract synthesis and the discharge check share the token-
ring encoding: the check must read exactly the contracts that synthesis made.
"""

from __future__ import annotations

import json
import random
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

from playcall.controller.symbolic import SymbolicController
from playcall.ltl.ast import (
    And,
    Compare,
    Const,
    Formula,
    Iff,
    Implies,
    IntConst,
    IntVar,
    Next,
    Not,
    Or,
    Var,
    conj,
    disj,
    names,
    neg,
)
from playcall.ltl.printers import to_unicode
from playcall.spec.bits import BitLayout
from playcall.spec.model import PARTS, GR1Spec, Part, Provenance, SpecFormula, Variable
from playcall.symbolic.backend import Node
from playcall.team.compile import compile_constraint
from playcall.team.model import (
    AtMost,
    Coverage,
    Separation,
    TeamConstraint,
    TeamFormula,
    qualify,
    split_qualified,
)
from playcall.team.names import map_names
from playcall.team.product import Member, TeamError, TeamProduct

__all__ = [
    "HOLD_BOUND",
    "JOINT_MAX_STATE_BITS",
    "Contract",
    "ContractDecomposition",
    "ContractError",
    "ContractRun",
    "ContractSynthesis",
    "Discharge",
    "Obligation",
    "Ring",
    "RingEnd",
    "Wire",
    "choose_mode",
    "decompose",
    "discharge",
    "joint_state_bits",
    "ring_ends",
    "simulate_contracts",
    "synthesize_contracts",
]

HOLD_BOUND = 2
"""B: a vehicle holds a token at most this many consecutive steps, then lets it go (the
unconditional bounded release the liveness argument rests on)."""

JOINT_MAX_STATE_BITS = 120
"""The default mode is joint while the product has at most this many state bits (inputs
and outputs; an ISR UAV has 14, so up to 8 UAVs), contracts above (docs/team.md: the
joint controller's move relations grow fast from 8 UAVs on)."""

CONTRACT = "contract"
"""The label prefix of the contract formulas (``contract:RING:WHAT``)."""


class ContractError(TeamError):
    """A team that contracts mode cannot decompose soundly (coverage, a formula relating
    several vehicles). Exit code 2; the message says to use ``--mode joint``."""


# --- the decomposition -----------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Ring:
    """One token for ``region`` among ``vehicles`` (in ring order), first held by
    ``holder``; ``key`` names its variables (``KEY.tok``, ``KEY.held``)."""

    key: str
    constraint: TeamConstraint
    region: str
    vehicles: tuple[str, ...]
    holder: str

    def predecessor(self, vehicle: str) -> str:
        index = self.vehicles.index(vehicle)
        return self.vehicles[index - 1]

    def successor(self, vehicle: str) -> str:
        index = self.vehicles.index(vehicle)
        return self.vehicles[(index + 1) % len(self.vehicles)]

    @property
    def token(self) -> str:
        """The output that holds the token (the vehicle's own name)."""
        return f"{self.key}.tok"

    @property
    def held(self) -> str:
        return f"{self.key}.held"

    def seen(self, vehicle: str) -> str:
        """``vehicle``'s input: its predecessor's token, published one step late."""
        return qualify(self.predecessor(vehicle), self.token)


@dataclass(frozen=True, slots=True)
class Wire:
    """``vehicle``'s input ``input`` is ``source``'s output ``output`` one step late,
    ``initial`` at step 0 (the value ``source`` starts with)."""

    vehicle: str
    input: str
    source: str
    output: str
    initial: int


@dataclass(frozen=True, slots=True)
class RingEnd:
    """One vehicle's end of a token ring, as its contract controller carries it (the
    spec option ``rings``): what a vehicle agent needs to take part in the ring over the
    bus (:mod:`playcall.fleet.rings`), with no decomposition at hand."""

    key: str
    constraint: str
    region: str
    vehicles: tuple[str, ...]
    holder: str
    vehicle: str

    @property
    def predecessor(self) -> str:
        return self.vehicles[self.vehicles.index(self.vehicle) - 1]

    @property
    def successor(self) -> str:
        return self.vehicles[(self.vehicles.index(self.vehicle) + 1) % len(self.vehicles)]

    @property
    def token(self) -> str:
        """The output: this vehicle holds the token (its predecessor's has the same name)."""
        return f"{self.key}.tok"

    @property
    def seen(self) -> str:
        """The input: the predecessor's token as published, one step late."""
        return qualify(self.predecessor, self.token)

    @property
    def initial(self) -> int:
        """The input's value before the predecessor is heard from (its initial token)."""
        return int(self.holder == self.predecessor)

    def to_json(self) -> dict[str, object]:
        return {
            "key": self.key,
            "constraint": self.constraint,
            "region": self.region,
            "vehicles": list(self.vehicles),
            "holder": self.holder,
        }


RINGS_OPTION = "rings"
"""The spec option of a contract specification that lists its vehicle's ring ends (JSON)."""


def ring_ends(spec: GR1Spec) -> tuple[RingEnd, ...]:
    """The ring ends a contract specification (or a controller's) carries; () for any
    other specification. Raises :class:`TeamError` when the option is malformed."""
    options = dict(spec.options)
    text = options.get(RINGS_OPTION)
    if text is None or options.get("team") != "contracts":
        return ()
    vehicle = options.get("vehicle", "")
    try:
        items = json.loads(text)
        ends = tuple(
            RingEnd(
                str(item["key"]),
                str(item["constraint"]),
                str(item["region"]),
                tuple(str(v) for v in item["vehicles"]),
                str(item["holder"]),
                vehicle,
            )
            for item in items
        )
    except (ValueError, KeyError, TypeError) as error:
        raise TeamError(
            f"the contract specification {spec.name!r} has a malformed {RINGS_OPTION!r} "
            f"option ({error}); synthesize its controller again"
        ) from None
    for end in ends:
        if vehicle not in end.vehicles or end.holder not in end.vehicles:
            raise TeamError(
                f"the contract specification {spec.name!r} names ring {end.key} of "
                f"{', '.join(end.vehicles)} for vehicle {vehicle!r}; synthesize it again"
            )
    return ends


@dataclass(frozen=True)
class Contract:
    """One vehicle's specification in contracts mode (its own names): its playbook's,
    plus its rings' inputs, outputs, assumptions and guarantees, plus the pieces of the
    team formulas that speak of it."""

    vehicle: str
    member: Member
    spec: GR1Spec
    rings: tuple[Ring, ...]
    wires: tuple[Wire, ...]
    local: tuple[str, ...] = ()  # team formulas (names) with a piece in this spec
    notes: tuple[tuple[str, str], ...] = ()  # contract formula label -> what it says

    def contract_formulas(
        self, owner: Literal["env", "sys"]
    ) -> tuple[tuple[Part, SpecFormula], ...]:
        """The ``contract:`` formulas of the spec, the environment's (assumptions about
        the neighbours) or the system's (guarantees)."""
        return tuple(
            (part, f)
            for part, items in self.spec.parts()
            if part.startswith(owner)
            for f in items
            if f.label.startswith(CONTRACT + ":")
        )

    @property
    def neighbours(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(w.source for w in self.wires))


@dataclass(frozen=True)
class ContractDecomposition:
    """A team's decomposition into one contract per vehicle. ``product`` is the joint
    product (built, never synthesized: it names the team's variables, so runs are
    checked with the same formulas as in joint mode)."""

    product: TeamProduct
    contracts: tuple[Contract, ...]
    rings: tuple[Ring, ...]
    hold_bound: int

    @property
    def vehicles(self) -> tuple[str, ...]:
        return tuple(c.vehicle for c in self.contracts)

    def contract(self, vehicle: str) -> Contract:
        for c in self.contracts:
            if c.vehicle == vehicle:
                return c
        raise TeamError(f"no contract for {vehicle!r}; the vehicles are {', '.join(self.vehicles)}")

    def with_spec(self, vehicle: str, spec: GR1Spec) -> ContractDecomposition:
        """The same decomposition with ``vehicle``'s specification replaced (to check
        a hand-written or weakened contract)."""
        contracts = tuple(
            replace(c, spec=spec) if c.vehicle == vehicle else c for c in self.contracts
        )
        return replace(self, contracts=contracts)


def joint_state_bits(product: TeamProduct) -> int:
    """The product's state bits (inputs and outputs)."""
    return BitLayout.of(product.spec).state_bits


def choose_mode(product: TeamProduct, requested: str | None) -> tuple[str, str]:
    """The mode to use and why: ``requested`` if given, else joint up to
    :data:`JOINT_MAX_STATE_BITS` state bits, contracts above."""
    if requested is not None:
        if requested not in ("joint", "contracts"):
            raise TeamError(f"unknown team mode {requested!r}; use joint or contracts")
        return requested, "asked"
    bits = joint_state_bits(product)
    if bits <= JOINT_MAX_STATE_BITS:
        return "joint", f"default: {bits} joint state bits <= {JOINT_MAX_STATE_BITS}"
    return "contracts", f"default: {bits} joint state bits > {JOINT_MAX_STATE_BITS}"


def _safe_key(text: str) -> str:
    return text.replace(".", "_")


def _rings(constraint: TeamConstraint) -> list[Ring]:
    if isinstance(constraint, AtMost):
        vehicles = constraint.vehicles
        if constraint.count == 0 or constraint.count >= len(vehicles):
            return []
        base = _safe_key(constraint.name)
        return [
            Ring(
                base if constraint.count == 1 else f"{base}#{m + 1}",
                constraint,
                constraint.region,
                vehicles,
                vehicles[m],
            )
            for m in range(constraint.count)
        ]
    if isinstance(constraint, Separation):
        base = _safe_key(constraint.name)
        return [
            Ring(
                f"{base}:{region}", constraint, region, constraint.vehicles, constraint.vehicles[0]
            )
            for region in constraint.regions
        ]
    return []


def _own_names(member: Member) -> dict[str, str]:
    """Qualified name -> the vehicle's own name."""
    return {q: own for own, q in member.names}


def _prov(constraint: TeamConstraint, vehicle: str, detail: str) -> tuple[Provenance, ...]:
    return (Provenance("team", constraint.name, "", constraint.location, f"{vehicle}: {detail}"),)


def _eq(name: str, value: int, *, primed: bool = False) -> Formula:
    return Compare("=", IntVar(name, primed), IntConst(value))


def _ring_parts(
    ring: Ring, vehicle: str, bound: int, notes: dict[str, str]
) -> list[tuple[Part, SpecFormula]]:
    tok, held, seen = Var(ring.token), ring.held, Var(ring.seen(vehicle))
    holder = ring.holder == vehicle
    pred = ring.predecessor(vehicle)
    label = f"{CONTRACT}:{ring.key}"
    c = ring.constraint

    summary = f"token contract for {ring.region}, held at most {bound} steps"

    def g(part: Part, what: str, body: Formula, detail: str) -> tuple[Part, SpecFormula]:
        # one detail for every formula of the contract (an unrealizable core names the
        # constraint once); what each formula says goes to ``notes``, by label
        notes[f"{label}:{what}"] = detail
        return part, SpecFormula(body, _prov(c, vehicle, summary), f"{label}:{what}")

    passed = conj([seen, neg(Next(seen))])
    out: list[tuple[Part, SpecFormula]] = [
        g(
            "env_init",
            "init",
            seen if ring.holder == pred else neg(seen),
            f"{pred}'s token of {ring.key} starts {'held' if ring.holder == pred else 'free'}",
        ),
        g(
            "env_liveness",
            "pred-takes",
            seen,
            f"{pred} takes the token of {ring.key} again and again",
        ),
        g("env_liveness", "pred-passes", neg(seen), f"{pred} passes the token of {ring.key} on"),
        g(
            "sys_init",
            "init",
            conj([tok if holder else neg(tok), _eq(held, 1 if holder else 0)]),
            f"{'holds' if holder else 'does not hold'} the token of {ring.key} at the start",
        ),
        g(
            "sys_safety",
            "acquire",
            Implies(Next(tok), disj([tok, passed])),
            f"takes the token of {ring.key} only when {pred} passes it",
        ),
        g(
            "sys_safety",
            "take",
            Implies(conj([neg(tok), passed]), Next(tok)),
            f"takes the token of {ring.key} when {pred} passes it",
        ),
        g(
            "sys_safety",
            "count",
            conj(
                [
                    Implies(neg(Next(tok)), _eq(held, 0, primed=True)),
                    Implies(conj([neg(tok), Next(tok)]), _eq(held, 1, primed=True)),
                    *(
                        Implies(conj([tok, Next(tok), _eq(held, k)]), _eq(held, k + 1, primed=True))
                        for k in range(1, bound)
                    ),
                ]
            ),
            f"counts the steps it holds the token of {ring.key}",
        ),
        g(
            "sys_safety",
            "release",
            Implies(conj([tok, _eq(held, bound)]), neg(Next(tok))),
            f"lets the token of {ring.key} go after {bound} steps",
        ),
    ]
    return out


def _enter_parts(
    rings: Sequence[Ring], vehicle: str, notes: dict[str, str]
) -> list[tuple[Part, SpecFormula]]:
    by_region: dict[tuple[str, str], list[Ring]] = {}
    for ring in rings:
        by_region.setdefault((ring.constraint.name, ring.region), []).append(ring)
    out: list[tuple[Part, SpecFormula]] = []
    for (_name, region), group in by_region.items():
        c = group[0].constraint
        body = Implies(Var(region), disj(Var(r.token) for r in group))
        key = group[0].key.split("#")[0]
        label = f"{CONTRACT}:{key}:enter"
        notes[label] = f"in {region} only with a token of {c.name}"
        out.append(
            (
                "sys_safety",
                SpecFormula(body, _prov(c, vehicle, f"token contract for {region}"), label),
            )
        )
    return out


def _vehicles_of(formula: Formula) -> set[str]:
    out: set[str] = set()
    for name in names(formula):
        split = split_qualified(name)
        if split is not None:
            out.add(split[0])
    return out


def _conjuncts(formula: Formula) -> list[Formula]:
    return list(formula.args) if isinstance(formula, And) else [formula]


def _split_formula(
    constraint: TeamFormula, vehicles: Sequence[str]
) -> dict[str, list[tuple[Part, SpecFormula]]]:
    out: dict[str, list[tuple[Part, SpecFormula]]] = {}
    for part, item in compile_constraint(constraint).formulas:
        pieces = [item.formula] if part.endswith("liveness") else _conjuncts(item.formula)
        for index, piece in enumerate(pieces):
            who = sorted(
                _vehicles_of(piece), key=lambda v: vehicles.index(v) if v in vehicles else 0
            )
            if not who:
                continue
            if len(who) > 1:
                kind = "liveness" if part.endswith("liveness") else "part"
                raise ContractError(
                    f"team {constraint.role} {constraint.name}"
                    f"{_where(constraint)} has a {kind} that relates {', '.join(who)}: "
                    f"{to_unicode(piece)}; contracts mode gives each vehicle the pieces of a "
                    "team formula that speak of it alone, and has no sound rule for one that "
                    "relates several vehicles; use --mode joint (or split the formula into "
                    "one conjunct per vehicle)"
                )
            label = item.label if len(pieces) == 1 else f"{item.label}:{index + 1}"
            out.setdefault(who[0], []).append((part, SpecFormula(piece, item.provenance, label)))
    return out


def _where(constraint: TeamConstraint) -> str:
    return f" ({constraint.location})" if constraint.location is not None else ""


def _refuse(constraint: Coverage) -> ContractError:
    return ContractError(
        f"coverage {constraint.name}{_where(constraint)} ({constraint.summary()}) cannot be "
        "decomposed into contracts: keeping a region covered needs a hand-over between "
        "vehicles whose timing rests on the others' liveness, and contracts mode has no "
        "sound rule for it; use --mode joint (one controller for the team; `playcall "
        "fleet` and `console`: --team joint)"
    )


def decompose(product: TeamProduct, *, hold_bound: int = HOLD_BOUND) -> ContractDecomposition:
    """One contract per vehicle of ``product`` (see the module docstring). Raises
    :class:`ContractError` for constraints contracts mode cannot decompose soundly."""
    if hold_bound < 1:
        raise TeamError(f"the hold bound must be at least 1, not {hold_bound}")
    for constraint in product.constraints:
        if isinstance(constraint, Coverage):
            raise _refuse(constraint)
    rings: list[Ring] = []
    extra: dict[str, list[tuple[Part, SpecFormula]]] = {v: [] for v in product.vehicles}
    local: dict[str, list[str]] = {v: [] for v in product.vehicles}
    for constraint in product.constraints:
        rings.extend(_rings(constraint))
        if isinstance(constraint, AtMost) and constraint.count == 0:
            for v in constraint.vehicles:
                extra[v].append(
                    (
                        "sys_safety",
                        SpecFormula(
                            neg(Var(constraint.region)),
                            _prov(constraint, v, f"never in {constraint.region}"),
                            f"{CONTRACT}:{_safe_key(constraint.name)}:never",
                        ),
                    )
                )
        elif isinstance(constraint, TeamFormula):
            for v, items in _split_formula(constraint, product.vehicles).items():
                member = product.member(v)
                back = _own_names(member)
                for part, item in items:
                    own = map_names(item.formula, back)
                    extra[v].append((part, SpecFormula(own, item.provenance, item.label)))
                local[v].append(constraint.name)
    contracts: list[Contract] = []
    for member in product.members:
        vid = member.vehicle
        mine = tuple(r for r in rings if vid in r.vehicles)
        parts: dict[Part, list[SpecFormula]] = {p: list(member.spec.part(p)) for p in PARTS}
        variables = list(member.spec.variables)
        wires: list[Wire] = []
        notes: dict[str, str] = {}
        for ring in mine:
            pred = ring.predecessor(vid)
            variables.append(
                Variable(
                    ring.seen(vid),
                    "env",
                    description=f"{pred}'s token of {ring.key}, one step late",
                )
            )
            variables.append(
                Variable(ring.token, "sys", description=f"holds the token of {ring.key}")
            )
            variables.append(
                Variable(
                    ring.held,
                    "sys",
                    "int",
                    0,
                    hold_bound,
                    description=f"steps with the token of {ring.key}",
                )
            )
            wires.append(Wire(vid, ring.seen(vid), pred, ring.token, int(ring.holder == pred)))
            for part, item in _ring_parts(ring, vid, hold_bound, notes):
                parts[part].append(item)
        for part, item in _enter_parts(mine, vid, notes):
            parts[part].append(item)
        for part, item in extra[vid]:
            parts[part].append(item)
        spec = GR1Spec(
            name=f"{member.spec.name}@{vid}",
            variables=tuple(variables),
            env_init=tuple(parts["env_init"]),
            env_safety=tuple(parts["env_safety"]),
            env_liveness=tuple(parts["env_liveness"]),
            sys_init=tuple(parts["sys_init"]),
            sys_safety=tuple(parts["sys_safety"]),
            sys_liveness=tuple(parts["sys_liveness"]),
            options=(
                *member.spec.options,
                ("team", "contracts"),
                ("vehicle", vid),
                (
                    RINGS_OPTION,
                    json.dumps(
                        [
                            RingEnd(
                                r.key, r.constraint.name, r.region, r.vehicles, r.holder, vid
                            ).to_json()
                            for r in mine
                        ]
                    ),
                ),
            ),
            source=member.spec.source,
        )
        contracts.append(
            Contract(vid, member, spec, mine, tuple(wires), tuple(local[vid]), tuple(notes.items()))
        )
    return ContractDecomposition(product, tuple(contracts), tuple(rings), hold_bound)


# --- the discharge ---------------------------------------------------------------------

ObligationKind = Literal["init", "safety", "liveness", "constraint"]


@dataclass(frozen=True, slots=True)
class Obligation:
    """One thing the discharge proves: an assumption ``vehicle`` makes about
    ``neighbour`` (``formula`` in the vehicle's names, ``renamed`` in the team's after
    the wiring), or a team ``constraint`` the rings stand for. ``witness``: a reachable
    state of the composed guarantees where it fails (contract variables only)."""

    kind: ObligationKind
    vehicle: str
    neighbour: str
    constraint: str
    label: str
    formula: str
    renamed: str
    held: bool
    rule: str
    witness: tuple[tuple[str, str], ...] = ()
    description: str = ""

    def message(self) -> str:
        """A sentence for a failed (or held) obligation."""
        state = ", ".join(f"{n}={v}" for n, v in self.witness)
        where = f" (e.g. in the reachable state {state})" if state else ""
        if self.kind == "constraint":
            if self.held:
                return (
                    f"team constraint {self.constraint}: {self.renamed} holds in every "
                    "reachable state"
                )
            return (
                f"team constraint {self.constraint} is not implied by the contracts of "
                f"{self.vehicle}: {self.renamed} fails{where}"
            )
        verb = {
            "init": "holds at the start",
            "safety": "holds in every reachable state",
            "liveness": "is inevitable again and again (AF from every reachable state)",
        }[self.kind]
        if self.held:
            return (
                f"{self.vehicle} assumes {self.formula} about {self.neighbour}: "
                f"{self.renamed} {verb}"
            )
        fails = {
            "init": "is false at the start",
            "safety": "is false in a reachable state",
            "liveness": "is not inevitable: a run of the composed guarantees avoids it forever",
        }[self.kind]
        about = f"{self.label}: {self.description}" if self.description else self.label
        return (
            f"{self.vehicle} assumes {self.formula} about {self.neighbour} ({about}), but "
            f"the guarantees of {self.neighbour} do not imply it: {self.renamed} {fails}{where}"
        )


@dataclass(frozen=True)
class Discharge:
    """The result of :func:`discharge`: every obligation, the size of the composed
    guarantees (``bits`` state bits, ``reachable`` states) and the time it took."""

    obligations: tuple[Obligation, ...]
    bits: int
    reachable: int
    seconds: float
    rule: str = (
        "Abadi-Lamport composition (one-step-late inputs) for safety; liveness from the "
        "composed safety guarantees alone (AF without fairness)"
    )

    @property
    def ok(self) -> bool:
        return all(o.held for o in self.obligations)

    @property
    def failures(self) -> tuple[Obligation, ...]:
        return tuple(o for o in self.obligations if not o.held)


def _qualified_names(spec: GR1Spec, vehicle: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for var in spec.variables:
        for value in var.values:
            out[value] = qualify(vehicle, value)
    for var in spec.variables:
        out[var.name] = qualify(vehicle, var.name)
    return out


def _variables_of(spec: GR1Spec, mentioned: set[str]) -> list[Variable]:
    out: list[Variable] = []
    for var in spec.variables:
        if var.name in mentioned or any(v in mentioned for v in var.values):
            out.append(var)
    return out


def _shift(formula: Formula, wires: Mapping[str, str], *, next_only: bool) -> Formula:
    """Replace each delayed copy by its source: ``◯copy`` by the source now (the wiring);
    with ``next_only=False`` also a current ``copy`` by the source (for □◇, where a delay
    of one step does not matter)."""

    def walk(node: Formula, under_next: bool) -> Formula:
        if isinstance(node, Var):
            source = wires.get(node.name)
            if source is None:
                return Next(node) if under_next else node
            if under_next:
                return Var(source)
            return node if next_only else Var(source)
        if isinstance(node, Next):
            return walk(node.arg, True)
        if isinstance(node, Not):
            return Not(walk(node.arg, under_next))
        if isinstance(node, And):
            return And(tuple(walk(a, under_next) for a in node.args))
        if isinstance(node, Or):
            return Or(tuple(walk(a, under_next) for a in node.args))
        if isinstance(node, Implies):
            return Implies(walk(node.left, under_next), walk(node.right, under_next))
        if isinstance(node, Iff):
            return Iff(walk(node.left, under_next), walk(node.right, under_next))
        if isinstance(node, Const):
            return node
        return Next(node) if under_next else node

    return walk(formula, False)


def discharge(decomposition: ContractDecomposition, *, max_iterations: int = 100_000) -> Discharge:
    """Prove that the vehicles' contract guarantees discharge the assumptions the others
    rely on, and imply the team constraints the rings stand for (see the module
    docstring for the rule), with BDDs in a manager of its own."""
    from playcall.spec.evaluate import has_next
    from playcall.symbolic.context import ContextOptions, SymbolicContext
    from playcall.symbolic.encode import FormulaEncoder

    t0 = time.perf_counter()
    variables: list[Variable] = []
    guarantees: list[tuple[Part, Formula]] = []
    assumptions: list[tuple[Contract, Part, SpecFormula, Formula]] = []
    wiring: list[tuple[str, str, int]] = []  # copy, source, initial (qualified)
    for contract in decomposition.contracts:
        sys_items = contract.contract_formulas("sys")
        env_items = contract.contract_formulas("env")
        mentioned: set[str] = set()
        for _part, item in (*sys_items, *env_items):
            mentioned |= names(item.formula)
        for wire in contract.wires:
            mentioned.add(wire.input)
        rename = _qualified_names(contract.spec, contract.vehicle)
        for var in _variables_of(contract.spec, mentioned):
            variables.append(
                Variable(
                    rename[var.name],
                    var.owner,
                    var.kind,
                    var.low,
                    var.high,
                    tuple(rename[v] for v in var.values),
                    var.role,
                )
            )
        for part, item in sys_items:
            guarantees.append((part, map_names(item.formula, rename)))
        for part, item in env_items:
            assumptions.append((contract, part, item, map_names(item.formula, rename)))
        for wire in contract.wires:
            wiring.append(
                (
                    qualify(contract.vehicle, wire.input),
                    qualify(wire.source, wire.output),
                    wire.initial,
                )
            )
    known = {v.name for v in variables}
    for copy, source, _initial in wiring:
        if source not in known:
            raise TeamError(
                f"the contracts wire {source} into {copy}, but no contract guarantees "
                f"anything of {source}"
            )
    # the declared order, vehicle by vehicle in the fleet's order (each vehicle's copy of its
    # predecessor's token next to that token), without reordering: rings stay narrow
    ctx = SymbolicContext(variables, ContextOptions(reordering="off", variable_order="spec"))
    enc = FormulaEncoder(ctx)
    everything = [v.name for v in variables]
    dom = ctx.ranges(everything)
    init = dom
    trans = dom & ctx.ranges(everything, next=True)
    for part, body in guarantees:
        if part == "sys_init":
            init = init & enc.encode(body)
        elif part == "sys_safety":
            if has_next(body):
                trans = trans & enc.encode(body)
            else:
                invariant = enc.encode(body)
                init = init & invariant
                trans = trans & invariant & enc.encode(body, next=True)
    for copy, source, initial in wiring:
        init = init & ctx.value_cube(copy, initial)
        trans = trans & ~ctx.xor(ctx.prime(enc.encode(Var(copy))), enc.encode(Var(source)))
    # reachable states of the composed guarantees
    reach = init
    frontier = init
    for _ in range(max_iterations):
        image = ctx.unprime(ctx.and_exists(frontier, trans, ctx.current_bits))
        frontier = image & ~reach
        if frontier == ctx.false:
            break
        reach = reach | frontier
    obligations: list[Obligation] = []
    rule_safety = "Abadi-Lamport: an assumption at step t+1 is about outputs at step t"
    rule_live = "non-circular: AF on the composed safety guarantees, no fairness"

    kinds = {v.name: v for v in variables}

    def witness(bad: Node) -> tuple[tuple[str, str], ...]:
        found = ctx.pick(bad, everything)
        if found is None:  # pragma: no cover - bad is not false
            return ()
        out: list[tuple[str, str]] = []
        for name, value in found.items():
            var = kinds[name]
            if var.kind == "enum":
                out.append((name, split_qualified(var.values[value])[1]))  # type: ignore[index]
            else:
                out.append((name, str(value)))
        return tuple(out)

    by_copy = {copy: source for copy, source, _ in wiring}
    owner = {
        qualify(c.vehicle, w.input): w.source for c in decomposition.contracts for w in c.wires
    }
    for contract, part, item, qualified in assumptions:
        copies = [n for n in names(qualified) if n in by_copy]
        neighbour = ", ".join(sorted({owner[c] for c in copies})) or "its environment"
        detail = dict(contract.notes).get(item.label, "")
        text = to_unicode(item.formula)
        if part == "env_init":
            # the copy starts as the value its source starts with (the wiring's initial
            # value): the source's initial guarantees must imply the assumption
            renamed = _shift(qualified, by_copy, next_only=False)
            bad = init & ~enc.encode(renamed)
            obligations.append(
                Obligation(
                    "init",
                    contract.vehicle,
                    neighbour,
                    _constraint_of(item),
                    item.label,
                    text,
                    to_unicode(renamed),
                    bad == ctx.false,
                    rule_safety,
                    witness(bad) if bad != ctx.false else (),
                    detail,
                )
            )
        elif part == "env_safety":
            renamed = _shift(qualified, by_copy, next_only=True)
            bad = reach & ~enc.encode(renamed)
            obligations.append(
                Obligation(
                    "safety",
                    contract.vehicle,
                    neighbour,
                    _constraint_of(item),
                    item.label,
                    f"□({text})",
                    f"□({to_unicode(renamed)})",
                    bad == ctx.false,
                    rule_safety,
                    witness(bad) if bad != ctx.false else (),
                    detail,
                )
            )
        else:
            renamed = _shift(qualified, by_copy, next_only=False)
            goal = enc.encode(renamed)
            z = goal
            for _ in range(max_iterations):
                stuck = ctx.and_exists(trans, ~ctx.prime(z), ctx.next_bits)
                wider = goal | (dom & ~stuck)
                if wider == z:
                    break
                z = wider
            bad = reach & ~z
            obligations.append(
                Obligation(
                    "liveness",
                    contract.vehicle,
                    neighbour,
                    _constraint_of(item),
                    item.label,
                    f"□◇({text})",
                    f"□◇({to_unicode(renamed)})",
                    bad == ctx.false,
                    rule_live,
                    witness(bad) if bad != ctx.false else (),
                    detail,
                )
            )
    for constraint in _ring_constraints(decomposition):
        vehicles = ", ".join(constraint.vehicles)
        for part, item in compile_constraint(constraint).formulas:
            if part != "sys_safety":
                continue
            bad = reach & ~enc.encode(item.formula)
            obligations.append(
                Obligation(
                    "constraint",
                    vehicles,
                    "",
                    constraint.name,
                    item.label,
                    to_unicode(item.formula),
                    f"□({to_unicode(item.formula)})",
                    bad == ctx.false,
                    rule_safety,
                    witness(bad) if bad != ctx.false else (),
                    constraint.summary(),
                )
            )
    bits = ctx.layout.state_bits
    reachable = ctx.count(reach, everything)
    return Discharge(tuple(obligations), bits, reachable, time.perf_counter() - t0)


def _constraint_of(item: SpecFormula) -> str:
    for prov in item.provenance:
        if prov.kind == "team":
            return prov.name
    return ""


def _ring_constraints(decomposition: ContractDecomposition) -> list[TeamConstraint]:
    out: list[TeamConstraint] = []
    for constraint in decomposition.product.constraints:
        if isinstance(constraint, Separation) or (
            isinstance(constraint, AtMost) and constraint.count < len(constraint.vehicles)
        ):
            out.append(constraint)
    return out


# --- synthesis of every vehicle --------------------------------------------------------


@dataclass(frozen=True)
class ContractSynthesis:
    """Every vehicle synthesized alone (``results``: the pipeline's
    :class:`~playcall.pipeline.Synthesis` per vehicle, each in its own BDD manager and
    verified by the independent verifier) and the discharge of the contracts."""

    decomposition: ContractDecomposition
    results: Mapping[str, object]
    discharge: Discharge
    seconds: Mapping[str, float] = field(default_factory=dict)

    @property
    def realizable(self) -> bool:
        return all(getattr(r, "realizable", False) for r in self.results.values())

    @property
    def unrealizable(self) -> tuple[str, ...]:
        return tuple(v for v, r in self.results.items() if not getattr(r, "realizable", False))

    @property
    def ok(self) -> bool:
        return self.realizable and self.discharge.ok

    def controllers(self) -> dict[str, SymbolicController]:
        out: dict[str, SymbolicController] = {}
        for vehicle, result in self.results.items():
            controller = getattr(result, "controller", None)
            if controller is not None:
                out[vehicle] = controller
        return out


def synthesize_contracts(
    decomposition: ContractDecomposition,
    *,
    semantics: str = "slugs",
    verify: bool = True,
) -> ContractSynthesis:
    """Discharge the contracts, then synthesize (and verify) every vehicle's spec alone
    with the engine of ``playcall check``."""
    from playcall.pipeline import synthesize

    proof = discharge(decomposition)
    results: dict[str, object] = {}
    seconds: dict[str, float] = {}
    for contract in decomposition.contracts:
        t0 = time.perf_counter()
        results[contract.vehicle] = synthesize(
            contract.spec,
            semantics=semantics,
            vehicles=(contract.vehicle,),
            explicit=False,
            verify=verify,
        )
        seconds[contract.vehicle] = time.perf_counter() - t0
    return ContractSynthesis(decomposition, results, proof, seconds)


# --- the composed run ------------------------------------------------------------------


@dataclass(frozen=True)
class ContractRun:
    """A run of the separately synthesized controllers composed with the one-step
    wiring: ``run`` in the team's names (what :func:`~playcall.team.coordinator.check_run`
    checks), ``tokens`` per step the holders of each ring, ``fallbacks`` the vehicles that
    fell back to their safe fallback and when (none in a sound decomposition)."""

    run: object  # playcall.team.coordinator.TeamRun
    tokens: tuple[Mapping[str, tuple[str, ...]], ...]
    fallbacks: tuple[tuple[int, str, str], ...] = ()
    passes: Mapping[str, int] = field(default_factory=dict)


def simulate_contracts(
    decomposition: ContractDecomposition,
    controllers: Mapping[str, SymbolicController],
    *,
    steps: int = 100,
    seed: int = 0,
    environment: object | None = None,
) -> ContractRun:
    """``steps`` steps of every vehicle's own controller, composed: each step the random
    environment of :func:`~playcall.team.coordinator.simulate_team` (seeded) draws every
    vehicle's calls and sensors within the team's environment assumptions, every vehicle
    gets its neighbours' published outputs of the previous step, and steps its own
    controller (its own executor, its own BDD manager)."""
    from playcall.runtime.symbolic import SymbolicExecutor
    from playcall.spec.evaluate import EnumTable, compile_safety
    from playcall.team.coordinator import RandomEnvironment, TeamRun, TeamStep, _draw

    env = environment if isinstance(environment, RandomEnvironment) else RandomEnvironment()
    product = decomposition.product
    rng = random.Random(seed)
    executors = {}
    for contract in decomposition.contracts:
        controller = controllers.get(contract.vehicle)
        if controller is None:
            raise TeamError(f"no controller for {contract.vehicle}")
        if tuple(v.name for v in controller.spec.variables) != tuple(
            v.name for v in contract.spec.variables
        ):
            raise TeamError(
                f"the controller {controller.name!r} is not {contract.vehicle}'s contract "
                "controller (its variables differ)"
            )
        executors[contract.vehicle] = SymbolicExecutor(controller)
    enums = EnumTable(product.spec)
    assumptions = [compile_safety(f.formula, enums) for f in product.spec.env_safety]
    physical = [v.name for v in product.spec.inputs]

    def own_inputs(contract: Contract, joint: Mapping[str, int]) -> dict[str, int]:
        return {
            v.name: int(joint[qualify(contract.vehicle, v.name)])
            for v in contract.member.spec.inputs
        }

    values: dict[str, dict[str, int]] = {}
    falls: list[tuple[int, str, str]] = []
    for contract in decomposition.contracts:
        executor = executors[contract.vehicle]
        given = executor.default_initial_inputs()
        for wire in contract.wires:
            given[wire.input] = wire.initial
        result = executor.reset(given)
        values[contract.vehicle] = dict(result.values)
        if result.in_fallback:
            falls.append((0, contract.vehicle, "; ".join(e.describe() for e in result.events)))
    out: list[TeamStep] = []
    tokens: list[dict[str, tuple[str, ...]]] = []
    passes: dict[str, int] = {r.key: 0 for r in decomposition.rings}

    def record(step: int, fallback: bool) -> None:
        joint = product.join(values)
        out.append(
            TeamStep(
                step, joint, product.split(joint), product.views(joint), None if fallback else 0
            )
        )
        tokens.append(
            {
                r.key: tuple(v for v in r.vehicles if values[v].get(r.token, 0))
                for r in decomposition.rings
            }
        )

    record(0, bool(falls))
    for t in range(1, steps + 1):
        current = product.join(values)
        inputs = {n: int(current[n]) for n in physical}
        chosen = inputs
        for _attempt in range(env.attempts):
            candidate = _draw(product, inputs, rng, env)
            following = dict(current)
            following.update(candidate)
            if all(check(current, following) for check in assumptions):
                chosen = candidate
                break
        previous = values
        values = {}
        fell = False
        for contract in decomposition.contracts:
            given = own_inputs(contract, chosen)
            for wire in contract.wires:
                given[wire.input] = int(previous[wire.source][wire.output])
            result = executors[contract.vehicle].step(given)
            values[contract.vehicle] = dict(result.values)
            if result.in_fallback:
                fell = True
                falls.append((t, contract.vehicle, "; ".join(e.describe() for e in result.events)))
        for ring in decomposition.rings:
            for v in ring.vehicles:
                if previous[v].get(ring.token, 0) and not values[v].get(ring.token, 0):
                    passes[ring.key] += 1
        record(t, fell)
    run = TeamRun(product, seed, tuple(out))
    return ContractRun(run, tuple(tokens), tuple(falls), passes)
