"""Scalable GR(1) benchmark families, generated from the papers' definitions.

Each generator returns a :class:`~playcall.spec.model.GR1Spec` directly;
:func:`benchmarks.slugs_text.to_structuredslugs` prints it as ``.structuredslugs`` text
for comparison with the reference files in ``/work/shared/benchmarks`` (which come from
the RATSY generator published with the Spectra benchmark set).

* :func:`arbiter` — the simple n-client arbiter of Piterman, Pnueli and Sa'ar, "Synthesis
  of Reactive(1) Designs", VMCAI 2006 (section 5): requests ``r_i`` (inputs), grants
  ``g_i`` (outputs); a request stays until granted and a grant stays until the request is
  withdrawn; grants are mutually exclusive; every request is eventually served.
* :func:`amba` — the AMBA AHB arbiter with n masters of Bloem, Jobstmann, Piterman, Pnueli
  and Sa'ar, "Synthesis of Reactive(1) Designs", JCSS 78(3) 2012 (section 7.1):
  assumptions A1–A4 and guarantees G1–G11. The properties that are not GR(1) (A1, G2,
  G3, G10) are compiled into deterministic monitors with state bits ``stateA1_*``,
  ``stateG2``, ``stateG3_*``, ``stateG10_i``, as in the paper's construction.
* :func:`genbuf` — the generalized buffer with n senders and two receivers of the same
  paper (section 7.2): handshakes G1–G3 with the senders, the receivers' round robin G7
  (monitor ``stateG7_*``), the FIFO interface (ENQ, DEQ, FULL, EMPTY, the sender index
  ``SLC``) and G12 (monitor ``stateG12``: what is stored is eventually dequeued).

Formulas are built line by line in the order and shape of the reference files, so a
generated spec equals the imported reference formula by formula (the tests check it).
Transition lines over current values only become :func:`pre_state` constraints, as
:func:`playcall.export.slugs_import.parse_structuredslugs` imports them by default
(``current_state="exact"``); pass ``current_state="invariant"`` for the other encoding.

:func:`grid_playbook_yaml` writes a scaled playbook (a W×H grid of regions) for the
playcall pipeline itself.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence

from playcall.export.slugs_import import CurrentState, pre_state
from playcall.ltl.ast import (
    FALSE,
    Formula,
    Iff,
    Implies,
    Next,
    Not,
    Var,
    conj,
    disj,
    has_next,
    names,
)
from playcall.spec.model import GR1Spec, Part, Provenance, SpecFormula, Variable

__all__ = [
    "FAMILIES",
    "amba",
    "arbiter",
    "family_counts",
    "genbuf",
    "generate",
    "grid_playbook_counts",
    "grid_playbook_yaml",
]


# --- helpers ------------------------------------------------------------------------------


def _v(name: str) -> Formula:
    return Var(name)


def _x(name: str) -> Formula:
    return Next(Var(name))


def _nv(name: str) -> Formula:
    return Not(Var(name))


def _nx(name: str) -> Formula:
    return Not(Next(Var(name)))


def _and(*parts: Formula) -> Formula:
    return conj(parts)


def _or(*parts: Formula) -> Formula:
    return disj(parts)


def _bits(count: int) -> int:
    """Bits of a binary counter over ``count`` values (at least one bit)."""
    return max(1, math.ceil(math.log2(count))) if count > 1 else 1


def _value(prefix: str, width: int, value: int, primed: bool) -> Formula:
    """``prefix = value`` over bits ``prefix0 .. prefix{width-1}``, least significant first."""
    lits: list[Formula] = []
    for bit in range(width):
        atom: Formula = Var(f"{prefix}{bit}")
        if primed:
            atom = Next(atom)
        lits.append(atom if (value >> bit) & 1 else Not(atom))
    return conj(lits)


class _Builder:
    """Collects variables and formulas section by section, like a slugs file."""

    def __init__(self, name: str, family: str, current_state: CurrentState) -> None:
        self.name = name
        self.family = family
        self.current_state = current_state
        self.variables: list[Variable] = []
        self.parts: dict[Part, list[SpecFormula]] = {}

    def inputs(self, *names: str) -> None:
        self.variables.extend(Variable(n, "env") for n in names)

    def outputs(self, *names: str) -> None:
        self.variables.extend(Variable(n, "sys") for n in names)

    def add(self, part: Part, formula: Formula, what: str = "") -> None:
        if part in ("env_safety", "sys_safety") and not has_next(formula):
            # the importer's rule (slugs_import._store): exact, or an assumption over
            # current outputs, which has no invariant reading
            outputs = {v.name for v in self.variables if v.owner == "sys"}
            over_outputs = part == "env_safety" and bool(names(formula) & outputs)
            if self.current_state == "exact" or over_outputs:
                formula = pre_state(formula)
        items = self.parts.setdefault(part, [])
        prov = Provenance("benchmark", self.family, "", None, what)
        items.append(SpecFormula(formula, (prov,), f"{self.family}:{part}:{len(items) + 1}"))

    def spec(self, options: tuple[tuple[str, str], ...]) -> GR1Spec:
        return GR1Spec(
            name=self.name,
            variables=tuple(self.variables),
            env_init=tuple(self.parts.get("env_init", ())),
            env_safety=tuple(self.parts.get("env_safety", ())),
            env_liveness=tuple(self.parts.get("env_liveness", ())),
            sys_init=tuple(self.parts.get("sys_init", ())),
            sys_safety=tuple(self.parts.get("sys_safety", ())),
            sys_liveness=tuple(self.parts.get("sys_liveness", ())),
            options=(*options, ("current_state", self.current_state)),
            source=f"benchmarks.generators.{self.family}",
        )


# --- the simple arbiter (Piterman, Pnueli, Sa'ar 2006) -----------------------------------


def arbiter(n: int, *, current_state: CurrentState = "exact") -> GR1Spec:
    """The n-client arbiter. Variables: n inputs ``r1..rn``, n outputs ``g1..gn``.

    θe = ⋀ ¬ri, θs = ⋀ ¬gi;
    ρe = ⋀ (ri ≠ gi → ri' = ri);
    ρs = ⋀_{i<j} ¬(gi' ∧ gj') ∧ ⋀ (ri = gi → gi' = gi);
    Je = { ¬(ri ∧ gi) }, Js = { ri = gi }.
    """
    if n < 1:
        raise ValueError("the arbiter needs at least one client")
    b = _Builder(f"arbiter_{n}", "arbiter", current_state)
    clients = range(1, n + 1)
    b.inputs(*(f"r{i}" for i in clients))
    b.outputs(*(f"g{i}" for i in clients))
    for i in clients:
        b.add("env_init", _nv(f"r{i}"))
    for i in clients:
        b.add("sys_init", _nv(f"g{i}"))
    for i in clients:
        r, g = f"r{i}", f"g{i}"
        pending = _or(_and(_v(r), _nv(g)), _and(_nv(r), _v(g)))
        keep = _or(_and(_x(r), _v(r)), _and(_nx(r), _nv(r)))
        b.add("env_safety", Implies(pending, keep), f"request {i} is kept until served")
    for i in clients:
        for j in clients:
            if i < j:
                b.add("sys_safety", _or(_nx(f"g{i}"), _nx(f"g{j}")), f"mutex g{i} g{j}")
    for i in clients:
        r, g = f"r{i}", f"g{i}"
        settled = _or(_and(_v(r), _v(g)), _and(_nv(r), _nv(g)))
        keep = _or(_and(_v(g), _x(g)), _and(_nv(g), _nx(g)))
        b.add("sys_safety", Implies(settled, keep), f"grant {i} changes only on demand")
    for i in clients:
        b.add("env_liveness", Not(_and(_v(f"r{i}"), _v(f"g{i}"))), f"client {i} releases")
    for i in clients:
        r, g = f"r{i}", f"g{i}"
        b.add("sys_liveness", _or(_and(_v(r), _v(g)), _and(_nv(r), _nv(g))), f"serve {i}")
    return b.spec((("family", "arbiter"), ("n", str(n))))


# --- AMBA AHB (Bloem et al. 2012, section 7.1) -------------------------------------------


def amba(n: int, *, current_state: CurrentState = "exact") -> GR1Spec:
    """The AMBA AHB arbiter with n masters.

    Inputs (2n + 3): HREADY, HBUSREQ_i, HLOCK_i, HBURST (two bits: SINGLE/INCR = 00,
    BURST4 = 10 in (hburst0, hburst1)). Outputs (2n + 10 + ⌈log2 n⌉): HMASTER (binary),
    HMASTLOCK, START, DECIDE, LOCKED, HGRANT_i, BUSREQ (= HBUSREQ[HMASTER]), and the
    monitor bits stateA1_0/1, stateG2, stateG3_0..2, stateG10_1..n-1.
    """
    if n < 1:
        raise ValueError("AMBA needs at least one master")
    width = _bits(n)
    masters = range(n)
    b = _Builder(f"amba_{n}", "amba", current_state)
    b.inputs("hready")
    for i in masters:
        b.inputs(f"hbusreq{i}", f"hlock{i}")
    b.inputs("hburst0", "hburst1")
    b.outputs(*(f"hmaster{k}" for k in range(width)))
    b.outputs("hmastlock", "start", "decide", "locked")
    b.outputs(*(f"hgrant{i}" for i in masters))
    b.outputs("busreq", "stateA1_0", "stateA1_1", "stateG2", "stateG3_0", "stateG3_1")
    b.outputs("stateG3_2", *(f"stateG10_{i}" for i in range(1, n)))

    def master(i: int, primed: bool = False) -> Formula:
        return _value("hmaster", width, i, primed)

    # A4 / G-init: initial conditions
    b.add("env_init", _nv("hready"))
    for i in masters:
        b.add("env_init", _nv(f"hbusreq{i}"))
        b.add("env_init", _nv(f"hlock{i}"))
    b.add("env_init", _nv("hburst0"))
    b.add("env_init", _nv("hburst1"))
    for k in range(width):
        b.add("sys_init", _nv(f"hmaster{k}"))
    b.add("sys_init", _nv("hmastlock"))
    b.add("sys_init", _v("start"))
    b.add("sys_init", _v("decide"))
    b.add("sys_init", _nv("locked"))
    b.add("sys_init", _v("hgrant0"))
    for i in range(1, n):
        b.add("sys_init", _nv(f"hgrant{i}"))
    for name in ("busreq", "stateA1_0", "stateA1_1", "stateG2"):
        b.add("sys_init", _nv(name))
    for name in ("stateG3_0", "stateG3_1", "stateG3_2"):
        b.add("sys_init", _nv(name))
    for i in range(1, n):
        b.add("sys_init", _nv(f"stateG10_{i}"))

    # A3: a master locks only the bus it requests
    for i in masters:
        b.add("env_safety", Implies(_v(f"hlock{i}"), _v(f"hbusreq{i}")), "A3")

    # BUSREQ = HBUSREQ[HMASTER]
    for i in masters:
        body = Implies(master(i), Iff(_nv(f"hbusreq{i}"), _nv("busreq")))
        b.add("sys_safety", body, "busreq = hbusreq[hmaster]")

    # A1 monitor: a locked INCR burst ends (HBUSREQ[HMASTER] eventually falls).
    # states: 0 = idle, 2 = in a locked INCR burst waiting for ¬busreq, 1 = just left it.
    def a1(state: int, primed: bool = False) -> Formula:
        hi = Next(Var("stateA1_1")) if primed else Var("stateA1_1")
        lo = Next(Var("stateA1_0")) if primed else Var("stateA1_0")
        return conj([hi if state & 2 else Not(hi), lo if state & 1 else Not(lo)])

    not_incr = _or(_nv("hmastlock"), _v("hburst0"), _v("hburst1"))
    incr = (_v("hmastlock"), _nv("hburst0"), _nv("hburst1"))
    b.add("sys_safety", Implies(_and(a1(0), not_incr), a1(0, True)), "A1 monitor")
    b.add("sys_safety", Implies(_and(a1(0), *incr), a1(2, True)), "A1 monitor")
    b.add("sys_safety", Implies(_and(a1(2), _v("busreq")), a1(2, True)), "A1 monitor")
    b.add(
        "sys_safety",
        Implies(_and(a1(2), _nv("busreq"), not_incr), a1(0, True)),
        "A1 monitor",
    )
    b.add(
        "sys_safety",
        Implies(_and(a1(2), _nv("busreq"), *incr), a1(1, True)),
        "A1 monitor",
    )
    b.add("sys_safety", Implies(_and(a1(1), _v("busreq")), a1(2, True)), "A1 monitor")
    b.add("sys_safety", Implies(_and(a1(1), *incr), a1(2, True)), "A1 monitor")
    b.add(
        "sys_safety",
        Implies(_and(a1(1), _nv("busreq"), not_incr), a1(0, True)),
        "A1 monitor",
    )

    # G1: a new access starts only when the slave is ready
    b.add("sys_safety", Implies(_nv("hready"), _nx("start")), "G1")

    # G2 monitor: a locked INCR burst is not interrupted while BUSREQ holds
    not_incr_start = _or(_nv("hmastlock"), _nv("start"), _v("hburst0"), _v("hburst1"))
    g2, g2x = _v("stateG2"), _x("stateG2")
    b.add("sys_safety", Implies(_and(Not(g2), not_incr_start), Not(g2x)), "G2")
    b.add(
        "sys_safety",
        Implies(_and(Not(g2), _v("hmastlock"), _v("start"), _nv("hburst0"), _nv("hburst1")), g2x),
        "G2",
    )
    b.add("sys_safety", Implies(_and(g2, _nv("start"), _v("busreq")), g2x), "G2")
    b.add("sys_safety", Implies(_and(g2, _v("start")), FALSE), "G2")
    b.add("sys_safety", Implies(_and(g2, _nv("start"), _nv("busreq")), Not(g2x)), "G2")

    # G3 monitor: a locked BURST4 lasts four HREADY cycles without a new START
    def g3(state: int, primed: bool = False) -> Formula:
        return _value("stateG3_", 3, state, primed)

    not_burst4 = _or(_nv("hmastlock"), _nv("start"), _or(_v("hburst0"), _nv("hburst1")))
    burst4 = (_v("hmastlock"), _v("start"), _nv("hburst0"), _v("hburst1"))
    b.add("sys_safety", Implies(_and(g3(0), not_burst4), g3(0, True)), "G3")
    b.add("sys_safety", Implies(_and(g3(0), *burst4, _nv("hready")), g3(1, True)), "G3")
    b.add("sys_safety", Implies(_and(g3(0), *burst4, _v("hready")), g3(2, True)), "G3")
    for state in (1, 2, 3, 4):
        b.add(
            "sys_safety",
            Implies(_and(g3(state), _nv("start"), _nv("hready")), g3(state, True)),
            "G3",
        )
        b.add(
            "sys_safety",
            Implies(_and(g3(state), _nv("start"), _v("hready")), g3((state + 1) % 5, True)),
            "G3",
        )
        b.add("sys_safety", Implies(_and(g3(state), _v("start")), FALSE), "G3")

    # G4, G5: the grant decides the next master and its lock when the slave is ready
    for i in masters:
        b.add("sys_safety", Implies(_v("hready"), Iff(_v(f"hgrant{i}"), master(i, True))), "G4")
    b.add("sys_safety", Implies(_v("hready"), Iff(_nv("locked"), _nx("hmastlock"))), "G5")
    # G6: master and lock change only at the start of an access
    for i in masters:
        b.add("sys_safety", Implies(_nx("start"), Iff(master(i), master(i, True))), "G6")
    b.add("sys_safety", Implies(_nx("start"), Iff(_v("hmastlock"), _x("hmastlock"))), "G6")
    # G7: the lock of a decision is the lock the granted master asked for
    for i in masters:
        b.add(
            "sys_safety",
            Implies(_and(_v("decide"), _v(f"hlock{i}"), _x(f"hgrant{i}")), _x("locked")),
            "G7",
        )
        b.add(
            "sys_safety",
            Implies(_and(_v("decide"), _nv(f"hlock{i}"), _x(f"hgrant{i}")), _nx("locked")),
            "G7",
        )
    # G8: grants and lock change only on a decision
    for i in masters:
        b.add("sys_safety", Implies(_nv("decide"), Iff(_nv(f"hgrant{i}"), _nx(f"hgrant{i}"))), "G8")
    b.add("sys_safety", Implies(_nv("decide"), Iff(_nv("locked"), _nx("locked"))), "G8")
    # G10 monitors: no grant to master i > 0 without a request
    for i in range(1, n):
        s, sx = _v(f"stateG10_{i}"), _x(f"stateG10_{i}")
        grant, req = _v(f"hgrant{i}"), _v(f"hbusreq{i}")
        b.add("sys_safety", Implies(_and(Not(s), _or(grant, req)), Not(sx)), "G10")
        b.add("sys_safety", Implies(_and(Not(s), Not(grant), Not(req)), sx), "G10")
        b.add("sys_safety", Implies(_and(s, Not(grant), Not(req)), sx), "G10")
        b.add("sys_safety", Implies(_and(s, grant, Not(req)), FALSE), "G10")
        b.add("sys_safety", Implies(_and(s, req), Not(sx)), "G10")
    # G11: with no request, a decision grants the default master 0
    idle = _and(_v("decide"), *(_nv(f"hbusreq{i}") for i in masters))
    b.add("sys_safety", Implies(idle, _x("hgrant0")), "G11")

    # A1 (via its monitor), A2
    b.add("env_liveness", _nv("stateA1_1"), "A1")
    b.add("env_liveness", _v("hready"), "A2")
    # G2, G3 (their monitors return to idle), G9 (every request is served)
    b.add("sys_liveness", Not(g2), "G2")
    b.add("sys_liveness", g3(0), "G3")
    for i in masters:
        b.add("sys_liveness", _or(master(i), _nv(f"hbusreq{i}")), "G9")
    return b.spec((("family", "amba"), ("n", str(n))))


# --- GenBuf (Bloem et al. 2012, section 7.2) ---------------------------------------------


def genbuf(n: int, *, current_state: CurrentState = "exact") -> GR1Spec:
    """GenBuf with n senders and two receivers.

    Inputs (n + 4): StoB_REQ_i, RtoB_ACK0/1, FULL, EMPTY. Outputs (n + 7 + ⌈log2 n⌉):
    BtoS_ACK_i, BtoR_REQ0/1, stateG7_0/1, ENQ, DEQ, stateG12, SLC (binary sender index).
    """
    if n < 2:
        raise ValueError("GenBuf needs at least two senders")
    width = _bits(n)
    senders = range(n)
    receivers = (0, 1)
    b = _Builder(f"genbuf_{n}", "genbuf", current_state)
    b.inputs(*(f"StoB_REQ{i}" for i in senders), "RtoB_ACK0", "RtoB_ACK1", "FULL", "EMPTY")
    b.outputs(*(f"BtoS_ACK{i}" for i in senders), "BtoR_REQ0", "BtoR_REQ1")
    b.outputs("stateG7_0", "stateG7_1", "ENQ", "DEQ", "stateG12")
    b.outputs(*(f"SLC{k}" for k in range(width)))

    for i in senders:
        b.add("env_init", _nv(f"StoB_REQ{i}"))
    for j in receivers:
        b.add("env_init", _nv(f"RtoB_ACK{j}"))
    b.add("env_init", _nv("FULL"))
    b.add("env_init", _v("EMPTY"))
    for i in senders:
        b.add("sys_init", _nv(f"BtoS_ACK{i}"))
    for j in receivers:
        b.add("sys_init", _nv(f"BtoR_REQ{j}"))
    b.add("sys_init", _nv("stateG7_0"))
    b.add("sys_init", _v("stateG7_1"))
    for name in ("ENQ", "DEQ", "stateG12"):
        b.add("sys_init", _nv(name))
    for k in range(width):
        b.add("sys_init", _nv(f"SLC{k}"))

    # sender side assumptions: a request is held until acknowledged, then withdrawn
    for i in senders:
        req, ack = f"StoB_REQ{i}", f"BtoS_ACK{i}"
        b.add("env_safety", Implies(_and(_v(req), _nv(ack)), _x(req)), "sender A1")
        b.add("env_safety", Implies(_v(ack), _nx(req)), "sender A2")
    # receiver side assumptions: no acknowledgement without request; held while requested
    for j in receivers:
        req, ack = f"BtoR_REQ{j}", f"RtoB_ACK{j}"
        b.add("env_safety", Implies(_nv(req), _nx(ack)), "receiver A1")
        b.add("env_safety", Implies(_and(_v(req), _v(ack)), _x(ack)), "receiver A2")
    # the FIFO's FULL / EMPTY flags
    b.add("env_safety", Implies(_and(_v("ENQ"), _nv("DEQ")), _nx("EMPTY")), "FIFO")
    b.add("env_safety", Implies(_and(_v("DEQ"), _nv("ENQ")), _nx("FULL")), "FIFO")
    b.add(
        "env_safety",
        Implies(
            Iff(_v("ENQ"), _v("DEQ")),
            _and(Iff(_v("FULL"), _x("FULL")), Iff(_v("EMPTY"), _x("EMPTY"))),
        ),
        "FIFO",
    )

    # G1-G3 sender handshakes, G4 one acknowledgement at a time
    for i in senders:
        req, ack = f"StoB_REQ{i}", f"BtoS_ACK{i}"
        b.add("sys_safety", Implies(_and(_nv(req), _x(req)), _nx(ack)), "G1")
        b.add("sys_safety", Implies(_and(_nv(ack), _nv(req)), _nx(ack)), "G2")
        b.add("sys_safety", Implies(_and(_v(ack), _v(req)), _x(ack)), "G3")
        for k in senders:
            if i < k:
                b.add("sys_safety", _or(_nv(ack), _nv(f"BtoS_ACK{k}")), "G4")
    # G5-G6 receiver handshakes, one request at a time
    b.add("sys_safety", Implies(_and(_v("BtoR_REQ0"), _nv("RtoB_ACK0")), _x("BtoR_REQ0")), "G5")
    b.add("sys_safety", _or(_nv("BtoR_REQ0"), _nv("BtoR_REQ1")), "G6")
    b.add("sys_safety", Implies(_v("RtoB_ACK0"), _nx("BtoR_REQ0")), "G6")
    b.add("sys_safety", Implies(_and(_v("BtoR_REQ1"), _nv("RtoB_ACK1")), _x("BtoR_REQ1")), "G5")
    b.add("sys_safety", Implies(_v("RtoB_ACK1"), _nx("BtoR_REQ1")), "G6")
    b.add("sys_safety", Implies(_and(_v("BtoR_REQ0"), _v("BtoR_REQ1")), FALSE), "G6")

    # G7 monitor: the receivers are served in round robin
    def g7(hi: bool | None, lo: bool | None, primed: bool = False) -> list[Formula]:
        out: list[Formula] = []
        for bit, want in (("stateG7_1", hi), ("stateG7_0", lo)):
            if want is None:
                continue
            atom: Formula = Next(Var(bit)) if primed else Var(bit)
            out.append(atom if want else Not(atom))
        return out

    r0, r1 = _v("BtoR_REQ0"), _v("BtoR_REQ1")
    rules: Sequence[tuple[list[Formula], Formula]] = (
        ([*g7(False, None), Not(r0), r1], conj(g7(True, False, True))),
        ([*g7(True, None), r0, Not(r1)], conj(g7(False, False, True))),
        ([*g7(False, None), Not(r0), Not(r1)], conj(g7(False, True, True))),
        ([*g7(True, None), Not(r0), Not(r1)], conj(g7(True, True, True))),
        ([*g7(False, False), r0, Not(r1)], conj(g7(False, False, True))),
        ([*g7(True, False), Not(r0), r1], conj(g7(True, False, True))),
        ([*g7(False, True), r0], FALSE),
        ([*g7(True, True), r1], FALSE),
    )
    for guard, then in rules:
        b.add("sys_safety", Implies(conj(guard), then), "G7")

    # G8-G9: a new acknowledgement enqueues, and SLC names its sender
    for i in senders:
        ack = f"BtoS_ACK{i}"
        rising = _and(_nv(ack), _x(ack))
        b.add("sys_safety", Implies(rising, _x("ENQ")), "G8")
        slc = _value("SLC", width, i, True)
        b.add("sys_safety", Implies(rising, slc) if i == 0 else Iff(rising, slc), "G9")
    no_rise = conj(_or(_v(f"BtoS_ACK{i}"), _nx(f"BtoS_ACK{i}")) for i in senders)
    b.add("sys_safety", Implies(no_rise, _nx("ENQ")), "G8")
    # G10: a falling receiver acknowledgement dequeues
    for j in receivers:
        b.add(
            "sys_safety",
            Implies(_and(_v(f"RtoB_ACK{j}"), _nx(f"RtoB_ACK{j}")), _x("DEQ")),
            "G10",
        )
    no_fall = conj(_or(_nv(f"RtoB_ACK{j}"), _x(f"RtoB_ACK{j}")) for j in receivers)
    b.add("sys_safety", Implies(no_fall, _nx("DEQ")), "G10")
    # G11: no overflow, no underflow
    b.add("sys_safety", Implies(_and(_v("FULL"), _nv("DEQ")), _nv("ENQ")), "G11")
    b.add("sys_safety", Implies(_v("EMPTY"), _nv("DEQ")), "G11")
    # G12 monitor: a non-empty buffer is eventually dequeued
    s, sx = _v("stateG12"), _x("stateG12")
    b.add("sys_safety", Implies(_and(Not(s), _v("EMPTY")), Not(sx)), "G12")
    b.add("sys_safety", Implies(_and(Not(s), _v("DEQ")), Not(sx)), "G12")
    b.add("sys_safety", Implies(_and(Not(s), _nv("EMPTY"), _nv("DEQ")), sx), "G12")
    b.add("sys_safety", Implies(_and(s, _nv("DEQ")), sx), "G12")
    b.add("sys_safety", Implies(_and(s, _v("DEQ")), Not(sx)), "G12")

    for j in receivers:
        b.add("env_liveness", Iff(_v(f"BtoR_REQ{j}"), _v(f"RtoB_ACK{j}")), "receiver A3")
    for i in senders:
        b.add("sys_liveness", Iff(_v(f"StoB_REQ{i}"), _v(f"BtoS_ACK{i}")), "G13")
    b.add("sys_liveness", Not(s), "G12")
    return b.spec((("family", "genbuf"), ("n", str(n))))


FAMILIES = {"arbiter": arbiter, "amba": amba, "genbuf": genbuf}


def generate(family: str, n: int, *, current_state: CurrentState = "exact") -> GR1Spec:
    """``generate("amba", 3)`` is ``amba(3)``."""
    try:
        make = FAMILIES[family]
    except KeyError:
        raise ValueError(f"unknown family {family!r}; known: {', '.join(FAMILIES)}") from None
    return make(n, current_state=current_state)


def family_counts(family: str, n: int) -> tuple[int, int]:
    """The documented ``(inputs, outputs)`` of a family member."""
    if family == "arbiter":
        return n, n
    if family == "amba":
        return 2 * n + 3, 2 * n + 10 + _bits(n)
    if family == "genbuf":
        return n + 4, n + 7 + _bits(n)
    raise ValueError(f"unknown family {family!r}")


# --- scaled playbooks: a grid of regions -------------------------------------------------


def _region(x: int, y: int) -> str:
    return f"R_{x}_{y}"


def grid_playbook_yaml(width: int, height: int, plays: int, seed: int = 0) -> str:
    """A playbook on a ``width`` × ``height`` grid of regions (4-neighbour adjacency,
    explicit), for scaling the playcall pipeline.

    * hub and start ``R_0_0``; one vehicle;
    * health sensors ``Fuel`` and ``Sensor``; contingencies: ``Refuel`` at the hub when
      Fuel fails, ``Recalibrate`` at the hub when Sensor fails;
    * ``plays`` plays ``P1 .. Pn``, each with its own behavior ``Search_k`` in a random
      region; every other play (chosen at random) also has a mission sensor ``Target_k``
      and a second behavior ``Track_k`` in the *same* region.

    Realizable by construction: the grid is connected, every play's behaviors are its own
    (nothing is merged), and a mission play's two behaviors share one region, so the play's
    goal (C ∧ H) → (B1 ∨ B2) is met in that region whatever the mission sensor does (no
    persistence assumption needed); the contingencies only fire when a health sensor has
    failed, when the plays' goals hold vacuously.
    """
    if width < 1 or height < 1 or plays < 1:
        raise ValueError("grid_playbook_yaml needs width, height and plays >= 1")
    rng = random.Random(seed)
    cells = [(x, y) for y in range(height) for x in range(width)]
    lines = [
        f"# Generated by benchmarks/generators.py: grid_playbook_yaml({width}, {height}, "
        f"{plays}, seed={seed})",
        f"playbook: grid-{width}x{height}-{plays}",
        "vehicles: [uav-1]",
        f"hub: {_region(0, 0)}",
        "regions:",
    ]
    lines.extend(f"  {_region(x, y)}: {{}}" for x, y in cells)
    lines.append("adjacency:")
    for x, y in cells:
        near = [
            _region(a, b)
            for a, b in ((x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1))
            if 0 <= a < width and 0 <= b < height
        ]
        lines.append(f"  {_region(x, y)}: [{', '.join(near)}]")
    lines.append(f"start: {_region(0, 0)}")

    table: list[tuple[str, str, str | None]] = []  # (region, behavior_1, mission index)
    for k in range(1, plays + 1):
        x, y = rng.choice(cells)
        mission = rng.random() < 0.5
        table.append((_region(x, y), f"Search_{k}", str(k) if mission else None))

    lines.append("behaviors:")
    for _, behavior, mission in table:
        lines.append(f"  {behavior}: {{task: AreaSearchTask}}")
        if mission is not None:
            lines.append(f"  Track_{mission}: {{task: LoiterTask}}")
    lines.append("  Refuel: {task: LoiterTask}")
    lines.append("  Recalibrate: {task: LoiterTask}")
    lines.append("sensors:")
    for _, _, mission in table:
        if mission is not None:
            lines.append(f"  Target_{mission}: {{kind: mission}}")
    lines.append("  Fuel: {kind: health}")
    lines.append("  Sensor: {kind: health}")
    lines.append("plays:")
    for k, (region, behavior, mission) in enumerate(table, start=1):
        fields = [f"behavior_1: {behavior}", f"region_1: {region}"]
        if mission is not None:
            fields += [
                f"mission_sensor: Target_{mission}",
                f"behavior_2: Track_{mission}",
                f"region_2: {region}",
            ]
        fields.append("health: [Fuel, Sensor]")
        lines.append(f"  P{k}: {{{', '.join(fields)}}}")
    lines.append("contingencies:")
    hub = _region(0, 0)
    lines.append(f"  - {{health_false: [Fuel], health_true: [], behavior: Refuel, region: {hub}}}")
    lines.append(
        f"  - {{health_false: [Sensor], health_true: [], behavior: Recalibrate, region: {hub}}}"
    )
    return "\n".join(lines) + "\n"


def grid_playbook_counts(width: int, height: int, plays: int, seed: int = 0) -> dict[str, int]:
    """What :func:`grid_playbook_yaml` declares: regions, plays, mission plays, behaviors,
    sensors, and the GR(1) variables the compiler makes of them (booleans per command,
    sensor and behavior, one region enumeration)."""
    text = grid_playbook_yaml(width, height, plays, seed)
    missions = text.count("mission_sensor:")
    behaviors = plays + missions + 2
    sensors = missions + 2
    return {
        "regions": width * height,
        "plays": plays,
        "mission_plays": missions,
        "behaviors": behaviors,
        "sensors": sensors,
        "env_variables": plays + sensors,
        "sys_variables": behaviors + 1,
        "region_bits": _bits(width * height),
    }
