"""Controllable predecessors over a partitioned transition relation.

Mealy semantics (slugs): in every step the environment first chooses the next inputs x',
then the system, knowing them, chooses the next outputs y'. The system's controllable
predecessor of a target set T (a predicate over current values, T' its primed copy) is

    cpre(T) = ∀x'. ∃y'. (ρe → ρs ∧ T')
            = ∀x'. (∃y'. ¬ρe) ∨ ∃y'. (ρs ∧ T')

(the second line because ∃ distributes over ∨; it is ``∀x'. ρe → ∃y'. ρs ∧ T'`` when ρe
does not mention y', the usual case). The environment's is its dual,
``epre(T) = ¬cpre(¬T) = ∃x'. (∀y'. ρe) ∧ ∀y'. (ρs → T')``.

ρs is kept as a conjunction of *clusters* C_1 … C_m (system safety conjuncts conjoined up
to a node bound) and ∃y'. (C_1 ∧ … ∧ C_m ∧ T') is computed with early quantification
(Burch, Clarke and Long 1991; Ranjan et al., IWLS 1995):

    ∃E_m. (C_m ∧ … ∃E_2. (C_2 ∧ ∃E_1. (C_1 ∧ ∃E_0. T')))

with one ``and_exists`` (``Cudd_bddAndAbstract``) per cluster, where E_k holds the y' bits
no later cluster mentions (E_0: the bits no cluster mentions). Clusters are ordered
greedily so that as many y' bits as possible are quantified early. The outer ∀x' and the
environment's escape ∃y'. ¬ρe are one ``or_forall``. The rename T ↦ T' uses the
context's cached map.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from playcall.symbolic.backend import Node
from playcall.symbolic.game import SymbolicGame

__all__ = ["Cluster", "TransitionRelation"]


@dataclass(frozen=True, slots=True, eq=False)
class Cluster:
    """A conjunction of system safety conjuncts and the y' bits quantified after it."""

    node: Node
    quantify: frozenset[str]
    size: int
    members: int


class TransitionRelation:
    """ρe (monolithic) and ρs (clustered, with a quantification schedule); computes
    ``cpre``/``epre`` and counts calls and time."""

    def __init__(self, game: SymbolicGame, cluster_nodes: int = 2000) -> None:
        start = time.perf_counter()
        self.game = game
        ctx = self.ctx = game.context
        rho_e = game.env_transition
        self.env_transition = rho_e
        self.env_next_bits = ctx.env_next_bits
        self.sys_next_bits = ctx.sys_next_bits
        # ∃y'. ¬ρe: the environment escapes by violating its assumption.
        self.env_escape = ctx.exist(self.sys_next_bits, ~rho_e) if self.sys_next_bits else ~rho_e
        self.clusters, self.pre_quantify = self._plan(cluster_nodes)
        self.cpre_calls = 0
        self.cpre_seconds = 0.0
        self.build_seconds = time.perf_counter() - start

    # --- planning -------------------------------------------------------------

    def _plan(self, bound: int) -> tuple[tuple[Cluster, ...], frozenset[str]]:
        ctx = self.ctx
        ybits = frozenset(self.sys_next_bits)
        conjuncts = [c.node for c in self.game.sys_safety if c.node != ctx.true]
        if any(node == ctx.false for node in conjuncts):
            conjuncts = [ctx.false]
        # Group conjuncts with the same y' support, conjoin each group up to the bound.
        groups: dict[frozenset[str], list[Node]] = {}
        for node in conjuncts:
            groups.setdefault(frozenset(ctx.support(node)) & ybits, []).append(node)
        pieces: list[tuple[Node, frozenset[str], int]] = []  # (node, y' support, members)
        for support, nodes in groups.items():
            acc: Node | None = None
            members = 0
            for node in nodes:
                if acc is None:
                    acc, members = node, 1
                    continue
                merged = acc & node
                if bound > 0 and len(merged) <= bound:
                    acc, members = merged, members + 1
                else:
                    pieces.append((acc, support, members))
                    acc, members = node, 1
            if acc is not None:
                pieces.append((acc, support, members))
        # Conjuncts without y' bits first. Then greedily the piece that (1) lets the most
        # y' bits be quantified (no remaining piece mentions them), (2) mentions the most
        # bits already brought in by earlier pieces, (3) brings in the fewest new bits.
        free = [p for p in pieces if not p[1]]
        rest = [p for p in pieces if p[1]]
        ordered: list[tuple[Node, frozenset[str], int]] = list(free)
        counts: dict[str, int] = {}
        for _, support, _ in rest:
            for bit in support:
                counts[bit] = counts.get(bit, 0) + 1
        # Scores are kept incrementally: freed[k] = bits of k no other remaining piece
        # mentions, overlap[k] = bits of k already active.
        holders: dict[str, set[int]] = {}
        for k, (_, support, _) in enumerate(rest):
            for bit in support:
                holders.setdefault(bit, set()).add(k)
        freed = [sum(1 for b in p[1] if counts[b] == 1) for p in rest]
        overlap = [0] * len(rest)
        size = [len(p[1]) for p in rest]
        active: set[str] = set()
        remaining = set(range(len(rest)))
        while remaining:
            best = max(
                remaining,
                key=lambda k: (freed[k], overlap[k], overlap[k] - size[k], -k),
            )
            remaining.discard(best)
            for bit in rest[best][1]:
                counts[bit] -= 1
                holders[bit].discard(best)
                if counts[bit] == 1:
                    for other in holders[bit]:
                        freed[other] += 1
                if bit not in active:
                    active.add(bit)
                    for other in holders[bit]:
                        overlap[other] += 1
            ordered.append(rest[best])
        # Merge consecutive pieces while the result stays within the bound.
        merged_list: list[tuple[Node, frozenset[str], int]] = []
        for piece in ordered:
            if merged_list and bound > 0:
                last = merged_list[-1]
                candidate = last[0] & piece[0]
                if len(candidate) <= bound:
                    merged_list[-1] = (candidate, last[1] | piece[1], last[2] + piece[2])
                    continue
            merged_list.append(piece)
        # Quantification schedule.
        clusters: list[Cluster] = []
        later: list[frozenset[str]] = []
        union: frozenset[str] = frozenset()
        for _, support, _ in reversed(merged_list):
            later.append(union)
            union = union | support
        later.reverse()
        done: set[str] = set()
        for (node, support, members), after in zip(merged_list, later, strict=True):
            quantify = frozenset(b for b in support if b not in after and b not in done)
            done.update(quantify)
            clusters.append(Cluster(node, quantify, len(node), members))
        pre = ybits - union
        return tuple(clusters), frozenset(pre)

    # --- predecessors ------------------------------------------------------------

    def sys_image(self, target_next: Node) -> Node:
        """∃y'. ρs ∧ target_next, by the cluster schedule (over current and x')."""
        ctx = self.ctx
        t = target_next
        if self.pre_quantify:
            t = ctx.exist(self.pre_quantify, t)
        for cluster in self.clusters:
            if t == ctx.false:
                return t
            if cluster.quantify:
                t = ctx.and_exists(t, cluster.node, cluster.quantify)
            else:
                t = t & cluster.node
        return t

    def cpre_next(self, target_next: Node) -> Node:
        """cpre of a step target over current and next values:
        ``∀x'. (∃y'. ¬ρe) ∨ ∃y'. ρs ∧ target_next``."""
        start = time.perf_counter()
        t = self.sys_image(target_next)
        result = self.ctx.or_forall(self.env_escape, t, self.env_next_bits)
        self.cpre_calls += 1
        self.cpre_seconds += time.perf_counter() - start
        return result

    def cpre(self, target: Node) -> Node:
        """cpre(T) for a set T of states (current values)."""
        return self.cpre_next(self.ctx.prime(target))

    def epre_next(self, target_next: Node) -> Node:
        """The environment's predecessor of a step target: ``¬cpre_next(¬target)``."""
        return ~self.cpre_next(~target_next)

    def epre(self, target: Node) -> Node:
        return ~self.cpre(~target)

    @property
    def cluster_sizes(self) -> tuple[int, ...]:
        return tuple(c.size for c in self.clusters)
