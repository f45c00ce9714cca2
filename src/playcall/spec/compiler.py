"""The compiler Playbook → GR1Spec.

It applies the templates of :mod:`playcall.spec.templates` to every part of a playbook
and assembles the six parts of the GR(1) specification

    (θe ∧ □ρe ∧ ⋀□◇Je) → (θs ∧ □ρs ∧ ⋀□◇Js)

Variables: one boolean per command (environment), per mission and health sensor
(environment) and per behavior (system); the regions are ONE enumeration variable
``region`` (system), so "exactly one region" holds by construction. With the option
``exclusive_behaviors`` the behaviors are one enumeration ``behavior`` whose first value
is the idle behavior (docs/semantics.md, fix 5).

Deliberate deviations from the printed paper, numbered as in docs/semantics.md (which
gives each one's reason and the way back to the paper's form):

1. exactly-one region instead of a ⊻ chain;
2. all biconditionals of one behavior merged into □(B ↔ (X ∨ Y ∨ …)) (the literal form
   stays available with ``options: {merge_behaviors: false}``);
3. contingency safety triggered by the failed sensors (``contingency: paper`` restores
   the printed form);
4. sensor shorthands and user assumptions;
5. exclusive behaviors as an option (``exclusive_behaviors: true``);
   (6 concerns the shipped example, not the compiler)
7. contingency priorities: a contingency's (7) applies only while no contingency of
   higher ``priority:`` is triggered (no priority: the paper's form);
8. sensor filters: ``confirm: k`` on a play and ``hold: k`` on a health sensor, each a
   small counter variable of the system (none: the paper's form, and the specification
   is exactly the one without them).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.ltl.ast import (
    Always,
    And,
    Eventually,
    Formula,
    Iff,
    Implies,
    Next,
    Var,
    conj,
    disj,
    neg,
    temporal_depth,
)
from playcall.playbook.model import Playbook, UserFormula, confirm_counter
from playcall.spec import templates
from playcall.spec.model import GR1Spec, Provenance, SpecFormula, Variable

REGION_VARIABLE = "region"
BEHAVIOR_VARIABLE = "behavior"


def compile_playbook(playbook: Playbook) -> GR1Spec:
    """Translate a validated playbook into its GR(1) specification."""
    opts = playbook.options
    commands = [p.command for p in playbook.plays]
    missions = [s.name for s in playbook.mission_sensors]
    healths = [s.name for s in playbook.health_sensors]
    behaviors = [b.name for b in playbook.behaviors]
    regions = list(playbook.region_names)

    variables: list[Variable] = []
    for play in playbook.plays:
        variables.append(
            Variable(play.command, "env", role="command", description=play.description)
        )
    for sensor in playbook.sensors:
        variables.append(
            Variable(sensor.name, "env", role=sensor.kind, description=sensor.description)
        )
    variables.append(
        Variable(
            REGION_VARIABLE,
            "sys",
            "enum",
            0,
            len(regions) - 1,
            tuple(regions),
            role="region",
            description="the region the vehicle is in",
        )
    )
    if opts.exclusive_behaviors:
        values = (opts.idle_behavior, *behaviors)
        variables.append(
            Variable(
                BEHAVIOR_VARIABLE,
                "sys",
                "enum",
                0,
                len(values) - 1,
                values,
                role="behavior",
                description="the one behavior the vehicle performs",
            )
        )
    else:
        for behavior in playbook.behaviors:
            variables.append(
                Variable(behavior.name, "sys", role="behavior", description=behavior.description)
            )
    confirms = playbook.confirm_counters()
    holds = playbook.hold_counters()
    for literal, counter, high in confirms:
        variables.append(
            Variable(
                counter,
                "sys",
                "int",
                0,
                high,
                description=f"steps {literal} has read true in a row (confirm, at most {high})",
            )
        )
    for sensor_name, counter, high in holds:
        variables.append(
            Variable(
                counter,
                "sys",
                "int",
                0,
                high,
                description=f"steps {sensor_name} has read true in a row (hold, at most {high})",
            )
        )
    health_views = {name: templates.counted(counter, k) for name, counter, k in holds}

    env_init: list[SpecFormula] = []
    env_safety: list[SpecFormula] = []
    env_liveness: list[SpecFormula] = []
    sys_init: list[SpecFormula] = []
    sys_safety: list[SpecFormula] = []
    sys_liveness: list[SpecFormula] = []

    # (1)/(8) the regions map
    template_map = "(8)" if playbook.adjacency_mode == "star" else "(1)"
    map_prov = {
        r.name: Provenance(
            "map",
            r.name,
            template_map,
            playbook.where("adjacency"),
            f"{r.name} moves only to itself or a neighbour",
        )
        for r in playbook.regions
    }
    exactly_one = Provenance(
        "map",
        "regions",
        template_map,
        playbook.where("regions"),
        "exactly one region at a time (fix: the paper's ⊻ chain is parity)",
    )
    sys_safety.extend(templates.regions_map(playbook.adjacency, map_prov, exactly_one))

    # (2)–(4) plays
    behavior_rules: list[SpecFormula] = []
    for play in playbook.plays:
        prov = Provenance(
            "play",
            play.command,
            "",
            play.where(""),
            f"play {play.command}",
        )
        if play.mission_sensor is not None and play.behavior_2 is not None:
            prov = _with_template(prov, "(4)")
            confirmed = None
            if (play.confirm or 1) >= 2:
                counter = confirm_counter(play.mission_sensor)
                confirmed = templates.counted(counter, play.confirm or 1)
            safety, liveness = templates.play_with_mission_sensor(
                play.command,
                play.behavior_1,
                play.region_1,
                templates.Literal(play.mission_sensor.sensor, play.mission_sensor.positive),
                play.behavior_2,
                play.region_2,
                play.health,
                prov,
                confirmed=confirmed,
                health_views=health_views,
            )
        elif play.region_1 is not None:
            prov = _with_template(prov, "(3)")
            safety, liveness = templates.play_with_region(
                play.command,
                play.behavior_1,
                play.region_1,
                play.health,
                prov,
                health_views=health_views,
            )
        else:
            prov = _with_template(prov, "(2)")
            safety, liveness = templates.play_with_region(
                play.command, play.behavior_1, None, play.health, prov, health_views=health_views
            )
        behavior_rules.extend(safety)
        sys_liveness.append(liveness)

    # (7) contingencies, masked by those of higher priority (docs/semantics.md, fix 7)
    for cont in playbook.contingencies:
        masks = playbook.masking(cont)
        detail = f"{cont.label}: {cont.behavior} when {', '.join(cont.health_false) or '-'} failed"
        if masks:
            detail += ", unless " + " or ".join(
                f"{m.label} (priority {m.priority}) is triggered" for m in masks
            )
        prov = Provenance("contingency", cont.label, "(7)", cont.where(""), detail)
        safety_c, liveness_c = templates.contingency(
            cont.label,
            cont.health_false,
            cont.health_true,
            cont.behavior,
            cont.region,
            prov,
            triggered=opts.contingency == "triggered",
            masked_by=[(m.health_false, m.health_true) for m in masks],
            health_views=health_views,
        )
        behavior_rules.append(safety_c)
        sys_liveness.append(liveness_c)

    if opts.merge_behaviors:
        sys_safety.extend(_merge_behavior_rules(behavior_rules, behaviors))
    else:
        sys_safety.extend(behavior_rules)

    # (5) one play at a time
    mutex_prov = {
        p.command: Provenance(
            "mutex", p.command, "(5)", p.where(""), "one play is called at a time"
        )
        for p in playbook.plays
    }
    env_safety.extend(templates.one_play_at_a_time(commands, mutex_prov))

    # (6) initial conditions
    init_prov = Provenance(
        "initial",
        playbook.start,
        "(6)",
        playbook.where("start"),
        f"no play called, mission sensors false, health true, no behavior, in {playbook.start}",
    )
    init_behaviors = behaviors
    env0, sys0 = templates.initial_conditions(
        commands, missions, healths, init_behaviors, regions, playbook.start, init_prov
    )
    env_init.append(env0)
    sys_init.append(sys0)

    # the counters of confirm: and hold: (docs/semantics.md, fix 8)
    for literal, counter, high in confirms:
        users = [
            p
            for p in playbook.plays
            if p.mission_sensor == literal and (p.confirm or 1) >= 2
        ]
        prov = Provenance(
            "confirm",
            str(literal),
            "",
            users[0].where("confirm"),
            f"{counter} counts the steps {literal} has read true in a row (up to {high}); "
            + ", ".join(f"{p.command} switches at {p.confirm}" for p in users),
        )
        counter_init, counter_safety = templates.confirmation_counter(
            templates.Literal(literal.sensor, literal.positive), counter, high, prov
        )
        sys_init.append(counter_init)
        sys_safety.extend(counter_safety)
    for sensor_name, counter, high in holds:
        prov = Provenance(
            "hold",
            sensor_name,
            "",
            playbook.sensor(sensor_name).where("hold"),
            f"{sensor_name} counts as healthy only after {high} true readings in a row "
            f"({counter})",
        )
        counter_init, counter_safety = templates.confirmation_counter(
            templates.Literal(sensor_name), counter, high, prov, held=True
        )
        sys_init.append(counter_init)
        sys_safety.extend(counter_safety)

    # sensor shorthands (docs/semantics.md, fix 4)
    for sensor in playbook.sensors:
        if sensor.holds_until:
            prov = Provenance(
                "sensor",
                sensor.name,
                "",
                sensor.where("holds_until"),
                f"{sensor.name} stays true until {sensor.holds_until} is performed",
            )
            body = Implies(
                conj([Var(sensor.name), neg(Var(sensor.holds_until))]), Next(Var(sensor.name))
            )
            confirmed = _confirmed_reading(playbook, sensor.name)
            if confirmed is not None:
                # fix 8: every play confirms the sensor, so only a confirmed reading must
                # persist; a flicker before confirmation breaks no assumption
                prov = Provenance(
                    prov.kind,
                    prov.name,
                    prov.template,
                    prov.location,
                    f"{sensor.name}, once confirmed, stays true until {sensor.holds_until} is "
                    "performed",
                )
                body = Implies(
                    conj([confirmed, neg(Var(sensor.holds_until))]), Next(Var(sensor.name))
                )
            env_safety.append(SpecFormula(body, (prov,), f"sensor:{sensor.name}:holds_until"))
        if sensor.restored_by:
            prov = Provenance(
                "sensor",
                sensor.name,
                "",
                sensor.where("restored_by"),
                f"performing {sensor.restored_by} eventually restores {sensor.name}",
            )
            body = Implies(Var(sensor.restored_by), Var(sensor.name))
            env_liveness.append(SpecFormula(body, (prov,), f"sensor:{sensor.name}:restored_by"))

    # user formulas
    for index, user in enumerate(playbook.assumptions, start=1):
        _add_user_formula(user, "assumption", index, env_init, env_safety, env_liveness)
    for index, user in enumerate(playbook.guarantees, start=1):
        _add_user_formula(user, "guarantee", index, sys_init, sys_safety, sys_liveness)

    options = (
        ("contingency", opts.contingency),
        ("exclusive_behaviors", str(opts.exclusive_behaviors).lower()),
        ("merge_behaviors", str(opts.merge_behaviors).lower()),
    )
    return GR1Spec(
        name=playbook.name,
        variables=tuple(variables),
        env_init=tuple(env_init),
        env_safety=tuple(env_safety),
        env_liveness=tuple(env_liveness),
        sys_init=tuple(sys_init),
        sys_safety=tuple(sys_safety),
        sys_liveness=tuple(sys_liveness),
        options=options,
        source=playbook.source,
    )


def _confirmed_reading(playbook: Playbook, sensor: str) -> Formula | None:
    """``c >= k`` when every play that reads the mission sensor ``sensor`` confirms it
    positively (``confirm: k``, k the smallest of them), else None (docs/semantics.md,
    fix 8: ``holds_until`` then constrains only confirmed readings)."""
    users = [
        p
        for p in playbook.plays
        if p.mission_sensor is not None and p.mission_sensor.sensor == sensor
    ]
    if not users or not all(
        p.mission_sensor is not None and p.mission_sensor.positive and (p.confirm or 1) >= 2
        for p in users
    ):
        return None
    literal = users[0].mission_sensor
    assert literal is not None
    return templates.counted(confirm_counter(literal), min(p.confirm or 1 for p in users))


def _with_template(prov: Provenance, template: str) -> Provenance:
    return Provenance(prov.kind, prov.name, template, prov.location, prov.detail)


def _merge_behavior_rules(rules: Iterable[SpecFormula], behaviors: list[str]) -> list[SpecFormula]:
    """Merge every □(B ↔ Xk) over one behavior B into □(B ↔ (X1 ∨ X2 ∨ …)).

    docs/semantics.md, fix 2: □(B ↔ X) ∧ □(B ↔ Y) forces X ≡ Y, which makes the paper's own demo
    (SearchArea in two plays) unrealizable. The merged formula keeps the provenance of
    every play and contingency that contributed.
    """
    grouped: dict[str, list[SpecFormula]] = defaultdict(list)
    for rule in rules:
        assert isinstance(rule.formula, Iff) and isinstance(rule.formula.left, Var)
        grouped[rule.formula.left.name].append(rule)
    merged: list[SpecFormula] = []
    for behavior in behaviors:
        uses = grouped.get(behavior)
        if not uses:
            continue
        conditions: list[Formula] = []
        provenance: list[Provenance] = []
        for rule in uses:
            assert isinstance(rule.formula, Iff)
            conditions.append(rule.formula.right)
            provenance.extend(rule.provenance)
        body = Iff(Var(behavior), disj(conditions))
        merged.append(SpecFormula(body, tuple(provenance), f"behavior:{behavior}"))
    return merged


def split_user_formula(formula: Formula) -> list[tuple[str, Formula]]:
    """Classify a GR(1) user formula into ``("init"|"safety"|"liveness", body)`` parts.

    A top-level conjunction is split; ``G F φ`` is liveness, ``G φ`` safety (φ may use X),
    anything without temporal operators an initial condition. The playbook validator has
    already rejected formulas outside this shape.
    """
    if isinstance(formula, And):
        out: list[tuple[str, Formula]] = []
        for arg in formula.args:
            out.extend(split_user_formula(arg))
        return out
    if isinstance(formula, Always):
        inner = formula.arg
        if isinstance(inner, Eventually):
            return [("liveness", inner.arg)]
        if isinstance(inner, And) and any(temporal_depth(a) for a in inner.args):
            return split_user_formula(And(tuple(Always(a) for a in inner.args)))
        return [("safety", inner)]
    return [("init", formula)]


def _add_user_formula(
    user: UserFormula,
    kind: str,
    index: int,
    init: list[SpecFormula],
    safety: list[SpecFormula],
    liveness: list[SpecFormula],
) -> None:
    prov = Provenance(kind, str(index), "", user.where(""), user.text)
    for part, body in split_user_formula(user.formula):
        if temporal_depth(body) > 0:
            loc = user.where("") or SourceLocation("<playbook>")
            raise InputError(
                [
                    Diagnostic(
                        loc,
                        f"{kind} {index} is not a GR(1) formula: {user.text}",
                        "write it as a state formula, G (φ with X), or G F (φ)",
                        "formula-not-gr1",
                    )
                ]
            )
        target = {"init": init, "safety": safety, "liveness": liveness}[part]
        target.append(SpecFormula(body, (prov,), f"{kind}:{index}:{part}"))


def paper_literal(playbook: Playbook) -> GR1Spec:
    """The specification with fixes 2 and 3 of docs/semantics.md undone (for comparing
    with the paper): separate biconditionals per play and the printed contingency form."""
    from dataclasses import replace

    literal = replace(
        playbook,
        options=replace(playbook.options, merge_behaviors=False, contingency="paper"),
    )
    return compile_playbook(literal)


__all__ = ["BEHAVIOR_VARIABLE", "REGION_VARIABLE", "compile_playbook", "paper_literal"]
