"""Python code generation: one dependency-free module per controller (docs/codegen.md).

The module needs only the standard library (``bisect``, ``itertools``); its tables are
tuples. It has the C code's API and semantics: a :class:`Machine` with ``init(inputs)``
and ``step(inputs)``, each returning ``(code, outputs)`` with the result flags of the C
code, and reproduces :class:`playcall.runtime.executor.Executor` step for step (the
symbolic mode from a symbolic controller: :class:`playcall.runtime.symbolic.SymbolicExecutor`,
``state`` 0 under the controller).
"""

from __future__ import annotations

import pprint
from dataclasses import dataclass
from string import Template

from playcall import __version__
from playcall.codegen.bdd import BddTable
from playcall.codegen.exprs import safety_expression
from playcall.codegen.nodes import BitField, NodeTable
from playcall.codegen.plan import Plan
from playcall.codegen.symbolic import SymbolicTable
from playcall.codegen.target import Program

_RUNTIME = '''

class InputError(ValueError):
    """Unknown, missing or out-of-domain inputs (nothing changed)."""


_INPUT_SET = frozenset(INPUTS)


def _read(inputs, base):
    unknown = set(inputs) - _INPUT_SET
    if unknown:
        raise InputError("unknown input(s) " + ", ".join(sorted(unknown)))
    given = list(base)
    try:
        for name, pos, low, high in _INPUT_FIELDS:
            value = int(inputs[name])
            if not low <= value <= high:
                raise InputError(f"input {name}={value} is outside {low}..{high}")
            given[pos] = value
    except KeyError as missing:
        raise InputError(
            "missing input(s) " + ", ".join(sorted(_INPUT_SET - set(inputs)))
        ) from missing
    return given

'''

_RUNTIME_TABLES = """

def _initial(key):
    k = bisect_left(INIT_KEYS, key)
    if k < len(INIT_KEYS) and INIT_KEYS[k] == key:
        return INIT_STATES[k]
    return -1


def _resync(cur, key):
    k = bisect_left(RESYNC_KEYS, key)
    best = -1
    best_changes = 0
    while k < len(RESYNC_KEYS) and RESYNC_KEYS[k] == key:
        ident = RESYNC_STATES[k]
        k += 1
        nxt = STATE_VALUES[ident]
        if not _sys_safe(cur, nxt):
            continue
        changes = sum(1 for pos in _OUTPUT_POS if nxt[pos] != cur[pos])
        if best < 0 or changes < best_changes:
            best = ident
            best_changes = changes
    return best

"""

_RUNTIME_FALLBACK = '''

def _candidates(cur, held):
    orders = [
        [cur[pos]] + [k for k in range(low, high + 1) if k != cur[pos]]
        for pos, low, high in _REGIONS
    ]
    domains = [range(low, high + 1) for _, low, high in _WIDE]
    for regions in product(*orders):
        base = list(held)
        for (pos, _, _), value in zip(_REGIONS, regions):
            base[pos] = value
        for count in range(len(_BOOL_POS) + 1):
            for on in combinations(_BOOL_POS, count):
                for pos in _BOOL_POS:
                    base[pos] = 0
                for pos in on:
                    base[pos] = 1
                for combo in product(*domains):
                    candidate = list(base)
                    for (pos, _, _), value in zip(_WIDE, combo):
                        candidate[pos] = value
                    yield candidate


def _choose(cur, given):
    """The safe fallback valuation, and whether it is unsafe (hold, behaviors off)."""
    held = list(given)
    for pos in _KEEP_POS:
        held[pos] = cur[pos]
    for pos in _ZERO_POS:
        held[pos] = 0
    for candidate in islice(_candidates(cur, held), FALLBACK_CANDIDATES):
        if _sys_safe(cur, candidate):
            return candidate, False
    return held, True

'''

_TABLE_SPARSE = """

def _successor(machine, given, key):
    keys = SUCC_KEYS[machine.state]
    k = bisect_left(keys, key)
    if k < len(keys) and keys[k] == key:
        return SUCC_STATES[machine.state][k]
    return -1
"""

_TABLE_DENSE = """

def _successor(machine, given, key):
    return SUCC[machine.state][key]
"""

_BDD = """

def _bdd_eval(root, bits):
    u = root
    for _ in range(BDD_BITS + 1):
        if u <= 1:
            break
        u = BDD_HIGH[u] if bits[BDD_VAR[u]] else BDD_LOW[u]
    return u


def _successor(machine, given, key):
    bits = [0] * max(BDD_BITS, 1)
    values = machine.values
    for pos, offset, width, low in _BDD_CURRENT:
        code = values[pos] - low
        for b in range(width):
            bits[offset + b] = (code >> b) & 1
    offset, width = _BDD_GOAL
    for b in range(width):
        bits[offset + b] = (machine.goal >> b) & 1
    for pos, offset, width, low in _BDD_NEXT:
        code = given[pos] - low
        for b in range(width):
            bits[offset + b] = (code >> b) & 1
    if not _bdd_eval(BDD_DEFINED, bits):
        return -1
    nxt = list(given)
    for pos, low, roots in _BDD_OUTPUTS:
        code = 0
        for b, root in enumerate(roots):
            code |= _bdd_eval(root, bits) << b
        nxt[pos] = low + code
    goal = 0
    for b, root in enumerate(BDD_GOAL_ROOTS):
        goal |= _bdd_eval(root, bits) << b
    vkey = 0
    for pos, low, size in _VARIABLE_FIELDS:
        vkey = vkey * size + (nxt[pos] - low)
    vkey = vkey * BDD_GOAL_COUNT + goal
    k = bisect_left(VKEYS, vkey)
    if k < len(VKEYS) and VKEYS[k] == vkey:
        return VKEY_STATES[k]
    return -1
"""


_SYMBOLIC = """

def _bdd_eval(root, bits, var=BDD_VAR, low=BDD_LOW, high=BDD_HIGH):
    # at most BDD_BITS nodes: every node reads a later bit than its parent
    u = root
    while u > 1:
        u = high[u] if bits[var[u]] else low[u]
    return u


def _bdd_bits(cur, goal, given):
    \"\"\"The bit vector of (current valuation, goal counter, next inputs).\"\"\"
    bits = [((cur[pos] - low) >> b) & 1 for pos, low, b in _BITS_CURRENT]
    bits += [(goal >> b) & 1 for b in _BITS_GOAL]
    bits += [((given[pos] - low) >> b) & 1 for pos, low, b in _BITS_NEXT]
    return bits or [0]


def _decode(roots, bits):
    code = 0
    for b, root in enumerate(roots):
        code |= _bdd_eval(root, bits) << b
    return code


def _bdd_next(bits, given):
    \"\"\"(next valuation, next goal counter), or None if no move is allowed.\"\"\"
    if not _bdd_eval(BDD_DEFINED, bits):
        return None
    nxt = list(given)
    for pos, low, roots in _BDD_OUTPUTS:
        nxt[pos] = low + _decode(roots, bits)
    return nxt, _decode(BDD_GOAL_ROOTS, bits)


def _initial(given):
    bits = _bdd_bits(given, 0, given)
    if not _bdd_eval(BDD_INIT_DEFINED, bits):
        return None
    values = list(given)
    for pos, low, roots in _BDD_INIT_OUTPUTS:
        values[pos] = low + _decode(roots, bits)
    return values, _decode(BDD_INIT_GOAL_ROOTS, bits)


def _resync(cur, given):
    \"\"\"Re-enter from cur if it is in the winning region: the step for the first goal
    counter that has a move satisfying the system safety formulas from cur.\"\"\"
    if not _bdd_eval(BDD_WINNING, _bdd_bits(cur, 0, given)):
        return None
    for goal in range(BDD_GOAL_COUNT):
        found = _bdd_next(_bdd_bits(cur, goal, given), given)
        if found is not None and _sys_safe(cur, found[0]):
            return found
    return None
"""

_MACHINE = Template('''

class Machine:
    """$doc"""

    __slots__ = ("goal", "state", "step_count", "values", "violated")

    def __init__(self):
        self.state = -1
        self.goal = -1
        self.values = None
        self.violated = ()
        self.step_count = 0

    def outputs(self):
        values = self.values
        return {name: values[pos] for name, pos in _OUTPUT_NAMES}

    def valuation(self):
        return dict(zip(VARIABLES, self.values))

$enter        self.violated = ()

    def init(self, inputs):
        """Enter the initial state for these inputs: ``(OK, outputs)``, or
        ``(ASSUMPTION_VIOLATION | FALLBACK, outputs)`` if they break the initial
        condition (every output at the lowest value of its domain)."""
        given = _read(inputs, _INIT_BASE)
        self.step_count = 0
$initial            return OK, self.outputs()
        self.state = -1
        self.goal = -1
        self.values = given
        self.violated = ()
        return ASSUMPTION_VIOLATION | FALLBACK, self.outputs()

    def step(self, inputs):
        """One Mealy step: ``(code, outputs)``; code is OK, RESYNCHRONIZED, or FALLBACK
        with ASSUMPTION_VIOLATION and UNSAFE_FALLBACK as they apply."""
        cur = self.values
        if cur is None:
            raise RuntimeError("call init() before step()")
        given = _read(inputs, cur)
$key        self.step_count += 1
        code = FALLBACK
        if self.state >= 0:
$successor                return OK, self.outputs()
            code |= ASSUMPTION_VIOLATION
            self.violated = _violations(cur, given)
        else:
            self.violated = _violations(cur, given)
            if self.violated:
                code |= ASSUMPTION_VIOLATION
            else:
$resync                    return RESYNCHRONIZED, self.outputs()
        chosen, unsafe = _choose(cur, given)
        if unsafe:
            code |= UNSAFE_FALLBACK
        self.state = -1
        self.goal = -1
        self.values = chosen
        return code, self.outputs()
''')


@dataclass(frozen=True, slots=True)
class _Flavor:
    """What the two modes' Machine classes differ in: how a state is entered and found
    (an explicit state id, or the symbolic mode's (valuation, goal) pair)."""

    doc: str
    enter: str
    found: tuple[str, str]  # the variables holding what init and step looked up
    missing: str  # the test of a failed lookup
    initial: str
    successor: str
    resync: str
    key: bool  # compute the input key

    def machine(self) -> str:
        def lookup(var: str, call: str, indent: int) -> str:
            pad = " " * indent
            return (
                f"{pad}{var} = {call}\n{pad}if {var} {self.missing}:\n{pad}    self._enter({var})\n"
            )

        return _MACHINE.substitute(
            doc=self.doc,
            enter=self.enter,
            initial=lookup(self.found[0], self.initial, 8),
            key="        key = _input_key(given)\n" if self.key else "",
            successor=lookup(self.found[1], self.successor, 12),
            resync=lookup(self.found[1], self.resync, 16),
        )


_EXPLICIT = _Flavor(
    doc=(
        "One running controller. ``state`` is the controller state id (-1 in fallback),\n"
        "    ``goal`` its goal counter (-1 in fallback), ``values`` the current full valuation\n"
        "    (a list in VARIABLES order), ``violated`` the labels of the environment safety\n"
        "    assumptions the last step broke."
    ),
    enter="""    def _enter(self, ident):
        self.state = ident
        self.goal = STATE_GOALS[ident]
        self.values = list(STATE_VALUES[ident])
""",
    found=("ident", "nxt"),
    missing=">= 0",
    initial="_initial(_input_key(given))",
    successor="_successor(self, given, key)",
    resync="_resync(cur, key)",
    key=True,
)

_SYMBOLIC_FLAVOR = _Flavor(
    doc=(
        "One running controller. ``state`` is 0 under the controller and -1 in fallback "
        "(the\n    symbolic mode has no state ids), ``goal`` the goal counter (-1 in fallback),\n"
        "    ``values`` the current full valuation (a list in VARIABLES order), ``violated`` "
        "the\n    labels of the environment safety assumptions the last step broke."
    ),
    enter="""    def _enter(self, found):
        self.values, self.goal = found
        self.state = 0
""",
    found=("found", "found"),
    missing="is not None",
    initial="_initial(given)",
    successor="_bdd_next(_bdd_bits(cur, self.goal, given), given)",
    resync="_resync(cur, given)",
    key=False,
)


def _const(name: str, value: object) -> str:
    text = pprint.pformat(value, width=99, compact=True)
    return f"{name} = {text}\n"


class PythonTarget:
    """The Python target (:class:`~playcall.codegen.target.Target`): one dependency-free
    module ``{prefix}.py``."""

    name = "python"

    def render(self, program: Program) -> dict[str, str]:
        return {f"{program.prefix}.py": _module(program.plan, program.table)}


PYTHON = PythonTarget()


def _module(plan: Plan, bdd: BddTable | SymbolicTable | None) -> str:
    """The module's source text."""
    spec = plan.spec
    if isinstance(bdd, SymbolicTable):
        mode = "bdd mode, from the symbolic controller"
        size = (
            f"Symbolic controller: {bdd.goal_count} goals, {bdd.node_count} BDD nodes over "
            f"{bdd.bit_count} bits."
        )
    else:
        mode = f"{plan.mode} mode"
        size = f"{plan.state_count} states, {plan.transition_count} transitions."
    out: list[str] = [
        f'"""Generated by playcall {__version__} from the controller {plan.name!r} ({mode}).\n\n',
        f'{size} Do not edit; see docs/codegen.md.\n"""\n\n',
        "# ruff: noqa\n# mypy: ignore-errors\n",
        "from bisect import bisect_left\nfrom itertools import combinations, islice, product\n\n",
        "OK = 0\nASSUMPTION_VIOLATION = 1\nFALLBACK = 2\nUNSAFE_FALLBACK = 4\n"
        "RESYNCHRONIZED = 8\n\n",
        _const("NAME", plan.name),
        _const("MODE", plan.mode),
        _const("SYMBOLIC", plan.is_symbolic),
        _const("FALLBACK_CANDIDATES", plan.candidates),
        _const("VARIABLES", tuple(v.name for v in plan.variables)),
        _const("INPUTS", tuple(v.name for v in plan.inputs)),
        _const("OUTPUTS", tuple(v.name for v in plan.outputs)),
        _const("DOMAINS", tuple((v.low, v.high) for v in plan.variables)),
        _const("ENUMS", {v.name: v.var.values for v in plan.variables if v.var.kind == "enum"}),
        _const("ENV_SAFETY_LABELS", tuple(f.label for f in spec.env_safety)),
        _const(
            "DEFAULT_INPUTS",
            {v.name: x for v, x in zip(plan.inputs, plan.default_inputs, strict=True)},
        ),
        "\n",
        _const("_INPUT_FIELDS", tuple((v.name, v.position, v.low, v.high) for v in plan.inputs)),
        _const("_OUTPUT_NAMES", tuple((v.name, v.position) for v in plan.outputs)),
        _const("_OUTPUT_POS", tuple(v.position for v in plan.outputs)),
        _const(
            "_INIT_BASE",
            tuple(v.low if v.var.owner == "sys" else 0 for v in plan.variables),
        ),
        _const("_REGIONS", tuple((v.position, v.low, v.high) for v in plan.regions)),
        _const("_BOOL_POS", tuple(v.position for v in plan.bool_others)),
        _const("_WIDE", tuple((v.position, v.low, v.high) for v in plan.wide_others)),
        _const(
            "_KEEP_POS", tuple(v.position for v in plan.outputs if plan.held_value(v) == "keep")
        ),
        _const(
            "_ZERO_POS", tuple(v.position for v in plan.outputs if plan.held_value(v) == "zero")
        ),
        "\n",
    ]
    if isinstance(bdd, SymbolicTable):
        out += _symbolic_tables(plan, bdd)
    else:
        out += [
            _const("STATE_VALUES", plan.state_values),
            _const("STATE_GOALS", plan.state_goals),
            _const("INIT_KEYS", tuple(k for k, _ in plan.initial)),
            _const("INIT_STATES", tuple(s for _, s in plan.initial)),
            _const("RESYNC_KEYS", tuple(k for k, _ in plan.resync)),
            _const("RESYNC_STATES", tuple(s for _, s in plan.resync)),
        ]
    if isinstance(bdd, SymbolicTable):
        pass  # the symbolic tables above
    elif plan.mode == "table" and plan.dense:
        rows = []
        for succ in plan.successors:
            row = [-1] * plan.input_space
            for key, t in succ:
                row[key] = t
            rows.append(tuple(row))
        out.append(_const("SUCC", tuple(rows)))
    elif plan.mode == "table":
        out.append(_const("SUCC_KEYS", tuple(tuple(k for k, _ in s) for s in plan.successors)))
        out.append(_const("SUCC_STATES", tuple(tuple(t for _, t in s) for s in plan.successors)))
    else:
        assert isinstance(bdd, BddTable)
        out += [
            *_node_table(bdd),
            _const(
                "_BDD_CURRENT", tuple((f.position, f.offset, f.width, f.low) for f in bdd.current)
            ),
            _const("_BDD_GOAL", (bdd.goal.offset, bdd.goal.width)),
            _const(
                "_BDD_NEXT", tuple((f.position, f.offset, f.width, f.low) for f in bdd.next_inputs)
            ),
            _roots("_BDD_OUTPUTS", plan, bdd.outputs),
            _const("_VARIABLE_FIELDS", tuple((v.position, v.low, v.size) for v in plan.variables)),
            _const("VKEYS", tuple(k for k, _ in bdd.value_keys)),
            _const("VKEY_STATES", tuple(s for _, s in bdd.value_keys)),
        ]
    # input key, safety
    key_text = "0"
    for v in plan.inputs:
        term = f"g[{v.position}]" + (f" - ({v.low})" if v.low else "")
        key_text = f"({key_text}) * {v.size} + {term}" if key_text != "0" else term
    out.append(f"\n\ndef _input_key(g):\n    return {key_text}\n")
    checks = []
    for k, f in enumerate(spec.env_safety):
        expr = safety_expression(f.formula, spec, "python")
        out.append(f"\n\ndef _env_{k}(c, n):  # {f.label}\n    return {expr}\n")
        checks.append((k, f.label))
    out.append(
        "\n\ndef _violations(c, n):\n    return tuple(label for check, label in "
        "_ENV_CHECKS if not check(c, n))\n"
    )
    out.append(
        "\n\n_ENV_CHECKS = (" + "".join(f"(_env_{k}, {label!r}), " for k, label in checks) + ")\n"
    )
    sys_exprs = [safety_expression(f.formula, spec, "python") for f in spec.sys_safety]
    body = "\n        and ".join(sys_exprs) if sys_exprs else "True"
    out.append(f"\n\ndef _sys_safe(c, n):\n    return (\n        {body}\n    )\n")
    if isinstance(bdd, SymbolicTable):
        out += [_SYMBOLIC, _RUNTIME, _RUNTIME_FALLBACK, _SYMBOLIC_FLAVOR.machine()]
        return "".join(out)
    if plan.mode == "table":
        out.append(_TABLE_DENSE if plan.dense else _TABLE_SPARSE)
    else:
        out.append(_BDD)
    out += [_RUNTIME, _RUNTIME_TABLES, _RUNTIME_FALLBACK, _EXPLICIT.machine()]
    return "".join(out)


def _node_table(table: NodeTable) -> list[str]:
    """The node table and the roots both builders export."""
    return [
        _const("BDD_BITS", table.bit_count),
        _const("BDD_VAR", table.var),
        _const("BDD_LOW", table.low),
        _const("BDD_HIGH", table.high),
        _const("BDD_DEFINED", table.defined),
        _const("BDD_GOAL_ROOTS", table.goal_roots),
        _const("BDD_GOAL_COUNT", table.goal_count),
    ]


def _roots(name: str, plan: Plan, roots: tuple[tuple[int, ...], ...]) -> str:
    """Per output (position, low, the roots of its bits)."""
    return _const(
        name,
        tuple((v.position, v.low, r) for v, r in zip(plan.outputs, roots, strict=True)),
    )


def _field_bits(fields: tuple[BitField, ...]) -> tuple[tuple[int, int, int], ...]:
    out: list[tuple[int, int, int]] = []
    for field in fields:
        out.extend((field.position, field.low, b) for b in range(field.width))
    return tuple(out)


def _symbolic_tables(plan: Plan, bdd: SymbolicTable) -> list[str]:
    offset = 0
    for field in (*bdd.current, bdd.goal, *bdd.next_inputs):  # the bits are contiguous
        assert field.offset == offset
        offset += field.width
    return [
        *_node_table(bdd),
        _const("BDD_WINNING", bdd.winning),
        _const("BDD_INIT_DEFINED", bdd.init_defined),
        _const("BDD_INIT_GOAL_ROOTS", bdd.init_goal_roots),
        # per bit of the vector, in order: (variable position, low, bit)
        _const("_BITS_CURRENT", _field_bits(bdd.current)),
        _const("_BITS_GOAL", tuple(range(bdd.goal.width))),
        _const("_BITS_NEXT", _field_bits(bdd.next_inputs)),
        _roots("_BDD_OUTPUTS", plan, bdd.outputs),
        _roots("_BDD_INIT_OUTPUTS", plan, bdd.init_outputs),
    ]
