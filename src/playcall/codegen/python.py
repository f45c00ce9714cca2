"""Python code generation: one dependency-free module per controller (docs/codegen.md).

The module needs only the standard library (``bisect``, ``itertools``); its tables are
tuples. It has the C code's API and semantics: a :class:`Machine` with ``init(inputs)``
and ``step(inputs)``, each returning ``(code, outputs)`` with the result flags of the C
code, and reproduces :class:`playcall.runtime.executor.Executor` step for step.
"""

from __future__ import annotations

import pprint

from playcall import __version__
from playcall.codegen.bdd import BddTable
from playcall.codegen.exprs import safety_expression
from playcall.codegen.plan import Plan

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


class Machine:
    """One running controller. ``state`` is the controller state id (-1 in fallback),
    ``goal`` its goal counter (-1 in fallback), ``values`` the current full valuation
    (a list in VARIABLES order), ``violated`` the labels of the environment safety
    assumptions the last step broke."""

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

    def _enter(self, ident):
        self.state = ident
        self.goal = STATE_GOALS[ident]
        self.values = list(STATE_VALUES[ident])
        self.violated = ()

    def init(self, inputs):
        """Enter the initial state for these inputs: ``(OK, outputs)``, or
        ``(ASSUMPTION_VIOLATION | FALLBACK, outputs)`` if they break the initial
        condition (every output at the lowest value of its domain)."""
        given = _read(inputs, _INIT_BASE)
        self.step_count = 0
        ident = _initial(_input_key(given))
        if ident >= 0:
            self._enter(ident)
            return OK, self.outputs()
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
        key = _input_key(given)
        self.step_count += 1
        code = FALLBACK
        if self.state >= 0:
            nxt = _successor(self, given, key)
            if nxt >= 0:
                self._enter(nxt)
                return OK, self.outputs()
            code |= ASSUMPTION_VIOLATION
            self.violated = _violations(cur, given)
        else:
            self.violated = _violations(cur, given)
            if self.violated:
                code |= ASSUMPTION_VIOLATION
            else:
                nxt = _resync(cur, key)
                if nxt >= 0:
                    self._enter(nxt)
                    return RESYNCHRONIZED, self.outputs()
        chosen, unsafe = _choose(cur, given)
        if unsafe:
            code |= UNSAFE_FALLBACK
        self.state = -1
        self.goal = -1
        self.values = chosen
        return code, self.outputs()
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


def _const(name: str, value: object) -> str:
    text = pprint.pformat(value, width=99, compact=True)
    return f"{name} = {text}\n"


def render_python(plan: Plan, bdd: BddTable | None = None) -> str:
    """The module's source text."""
    controller = plan.controller
    spec = controller.spec
    out: list[str] = [
        f'"""Generated by playcall {__version__} from the controller {controller.name!r} '
        f"({plan.mode} mode).\n\n",
        f"{plan.state_count} states, {plan.transition_count} transitions. Do not edit; see "
        'docs/codegen.md.\n"""\n\n',
        "# ruff: noqa\n# mypy: ignore-errors\n",
        "from bisect import bisect_left\nfrom itertools import combinations, islice, product\n\n",
        "OK = 0\nASSUMPTION_VIOLATION = 1\nFALLBACK = 2\nUNSAFE_FALLBACK = 4\n"
        "RESYNCHRONIZED = 8\n\n",
        _const("NAME", controller.name),
        _const("MODE", plan.mode),
        _const("FALLBACK_CANDIDATES", plan.candidates),
        _const("VARIABLES", tuple(v.name for v in plan.variables)),
        _const("INPUTS", tuple(v.name for v in plan.inputs)),
        _const("OUTPUTS", tuple(v.name for v in plan.outputs)),
        _const("DOMAINS", tuple((v.low, v.high) for v in plan.variables)),
        _const("ENUMS", {v.name: v.var.values for v in plan.variables if v.var.kind == "enum"}),
        _const("ENV_SAFETY_LABELS", tuple(f.label for f in spec.env_safety)),
        _const(
            "DEFAULT_INPUTS",
            {v.name: plan.state_values[controller.initial[0]][v.position] for v in plan.inputs},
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
        _const("STATE_VALUES", plan.state_values),
        _const("STATE_GOALS", plan.state_goals),
        _const("INIT_KEYS", tuple(k for k, _ in plan.initial)),
        _const("INIT_STATES", tuple(s for _, s in plan.initial)),
        _const("RESYNC_KEYS", tuple(k for k, _ in plan.resync)),
        _const("RESYNC_STATES", tuple(s for _, s in plan.resync)),
    ]
    if plan.mode == "table" and plan.dense:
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
        assert bdd is not None
        out += [
            _const("BDD_BITS", bdd.bit_count),
            _const("BDD_VAR", bdd.var),
            _const("BDD_LOW", bdd.low),
            _const("BDD_HIGH", bdd.high),
            _const("BDD_DEFINED", bdd.defined),
            _const("BDD_GOAL_ROOTS", bdd.goal_roots),
            _const("BDD_GOAL_COUNT", bdd.goal_count),
            _const(
                "_BDD_CURRENT", tuple((f.position, f.offset, f.width, f.low) for f in bdd.current)
            ),
            _const("_BDD_GOAL", (bdd.goal.offset, bdd.goal.width)),
            _const(
                "_BDD_NEXT", tuple((f.position, f.offset, f.width, f.low) for f in bdd.next_inputs)
            ),
            _const(
                "_BDD_OUTPUTS",
                tuple(
                    (v.position, v.low, roots)
                    for v, roots in zip(plan.outputs, bdd.outputs, strict=True)
                ),
            ),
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
    if plan.mode == "table":
        out.append(_TABLE_DENSE if plan.dense else _TABLE_SPARSE)
    else:
        out.append(_BDD)
    out.append(_RUNTIME)
    return "".join(out)
