"""Contracts mode on the bus: a vehicle's token rings over its neighbours' state messages.

In contracts mode (docs/team.md, "Contracts mode") every vehicle runs its own contract
controller (:func:`playcall.team.contracts.decompose`), whose inputs include, per token
ring, ``PRED.RING.tok``: its predecessor's token *one step late*. In a simulation the
controllers step in lock-step and the wiring is exact. On the bus they step on their
own clocks, so :class:`RingLink` is what stands between the predecessor's state messages
and the controller's input, with three rules that keep the token argument of the
discharge true without a common clock:

1. **What a vehicle publishes.** Its state message carries, per ring, ``tok``: the
   controller's token output *or* its body still physically in the ring's region (a
   controller lets the token go when it commands another region; the body is in the
   region until it has flown out, and until then nobody else may have the token), and
   ``made``: how many times its published token fell (1 → 0), counted in this boot.
2. **What a vehicle reads.** A pass is a new ``made`` of the predecessor (not a sample of
   ``tok`` that may have missed a short hold). Each pass is consumed exactly once: the
   controller is shown its input at 1 and then at 0 in two of its own steps (the
   contract's ``pass = in ∧ ¬◯in``), and ``taken`` counts the passes consumed. Between
   passes the input follows the predecessor's published ``tok``, but it never falls
   without consuming a pass. A pass made before the vehicle was listening (the fleet
   starts its vehicles one after another) is therefore not lost.
3. **Whom a vehicle trusts.** The state messages are the agents' own, signed with the
   fleet key, checked for their fleet, sender and order (boot, seq). A predecessor whose
   liveliness token disappears is *lost*: its token stays where it was (a vehicle lost
   while holding R_CS may still be there, so nobody enters R_CS until it is back). A
   predecessor heard from under a new boot has restarted with its initial token, which
   may duplicate or lose one: that breaks the vehicle's assumption about it, and from
   then on no pass from it is taken (the ring's region stays closed to this vehicle).
   Either way the vehicle's controller runs on, and stays safe: its safety guarantees
   hold for every input; only its goals that need the region wait.

Mutual exclusion then holds on the bus for the same reason as in the composition: a
vehicle takes a token only on a pass its predecessor made, after the predecessor
published it (so after the predecessor's body was out of the region), and every pass is
taken at most once.

A vehicle must not restart into a running mission (its controller starts with the
initial token): :meth:`RingLink.rejoin_refusal` says so when a neighbour has heard from
an earlier boot of it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from playcall.fleet.messages import Rejected
from playcall.team.contracts import RingEnd

__all__ = ["RingLink", "RingState", "ring_section"]


@dataclass(slots=True)
class RingState:
    """What this vehicle knows of one ring: its predecessor's last published token and
    pass count, the passes consumed, the controller input, its own publication."""

    end: RingEnd
    seen: int
    heard_boot: str | None = None
    heard_seq: int = -1
    pred_tok: int = 0
    pred_made: int = 0
    taken: int = 0
    published: int = 0
    made: int = 0
    lost: bool = False
    left: bool = False  # its last state said it stops (a clean leave, not a loss)
    broken: str | None = None  # why passes from the predecessor are no longer taken

    def to_json(self) -> dict[str, Any]:
        return {
            "region": self.end.region,
            "constraint": self.end.constraint,
            "tok": self.published,
            "made": self.made,
            "taken": self.taken,
            "pred": self.end.predecessor,
            "heard": self.heard_boot,
            "input": self.seen,
            "lost": self.lost,
            "broken": self.broken,
        }


@dataclass
class RingLink:
    """One contracts-mode vehicle's rings (see the module docstring). Pure logic: the
    agent feeds it verified state messages and liveliness changes, and asks it for the
    controller's ring inputs and for the ring section of its own state."""

    vehicle: str
    ends: Sequence[RingEnd]
    rings: dict[str, RingState] = field(init=False)

    def __post_init__(self) -> None:
        self.rings = {
            e.key: RingState(e, e.initial, published=int(e.holder == self.vehicle))
            for e in self.ends
        }

    # --- the neighbours -------------------------------------------------------------

    @property
    def predecessors(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(e.predecessor for e in self.ends))

    @property
    def peers(self) -> tuple[str, ...]:
        """Every other vehicle of this vehicle's rings."""
        out: dict[str, None] = {}
        for e in self.ends:
            for v in e.vehicles:
                if v != self.vehicle:
                    out[v] = None
        return tuple(out)

    def receive(self, sender: str, state: Mapping[str, Any]) -> list[str]:
        """Take a predecessor's verified state message (its MAC, fleet and key checked by
        the agent). Returns the events worth logging (a restart seen). Raises
        :class:`~playcall.fleet.messages.Rejected` for a malformed ring section."""
        events: list[str] = []
        section = state.get("ring")
        boot, seq = str(state.get("boot")), int(state.get("seq", -1))
        for ring in self.rings.values():
            if ring.end.predecessor != sender:
                continue
            if ring.heard_boot == boot and seq <= ring.heard_seq:
                continue  # old or duplicate
            item = section.get(ring.end.key) if isinstance(section, dict) else None
            if not isinstance(item, dict):
                raise Rejected("malformed", f"the state of {sender} has no ring {ring.end.key!r}")
            tok, made = item.get("tok"), item.get("made")
            if tok not in (0, 1) or not isinstance(made, int) or isinstance(made, bool) or made < 0:
                raise Rejected("malformed", f"ring {ring.end.key!r} of {sender}: bad tok/made")
            restarted = ring.heard_boot is not None and ring.heard_boot != boot
            if restarted and ring.broken is None:
                ring.broken = (
                    f"{sender} restarted (boot {boot}, was {ring.heard_boot}): it starts "
                    f"with its initial token of {ring.end.key}, which may duplicate or lose "
                    f"one, so no pass from it is taken and {ring.end.region} stays closed to "
                    f"{self.vehicle}"
                )
                events.append(ring.broken)
            ring.heard_boot, ring.heard_seq = boot, seq
            if restarted:
                continue
            ring.pred_tok, ring.pred_made = int(tok), int(made)
            ring.lost = False
            ring.left = state.get("reason") == "stop"
        return events

    def lose(self, sender: str) -> list[RingState]:
        """The predecessor ``sender``'s liveliness token disappeared: the rings it feeds
        (its last published token stays as it was)."""
        out = []
        for ring in self.rings.values():
            if ring.end.predecessor == sender and not ring.lost:
                ring.lost = True
                out.append(ring)
        return out

    def find(self, sender: str) -> list[RingState]:
        """``sender`` is alive again: the rings it feeds that were lost."""
        out = []
        for ring in self.rings.values():
            if ring.end.predecessor == sender and ring.lost:
                ring.lost = False
                out.append(ring)
        return out

    # --- the controller's inputs ----------------------------------------------------

    def initial_inputs(self) -> dict[str, int]:
        return {ring.end.seen: ring.seen for ring in self.rings.values()}

    def advance(self) -> dict[str, int]:
        """The ring inputs for the controller's next step, one change per ring at most
        (the agent calls this only when its last input change has been stepped, so that
        the controller sees a pass as 1, then 0)."""
        out: dict[str, int] = {}
        for ring in self.rings.values():
            pending = ring.pred_made - ring.taken if ring.broken is None else 0
            if ring.seen == 1:
                if pending > 0:
                    ring.seen = 0
                    ring.taken += 1
            elif pending > 0 or (ring.pred_tok == 1 and ring.broken is None):
                ring.seen = 1
            out[ring.end.seen] = ring.seen
        return out

    # --- this vehicle's publication -------------------------------------------------

    def publish(self, values: Mapping[str, int], physical: str | None) -> bool:
        """Update the published tokens from the controller's outputs and the body's
        region; True if one changed."""
        changed = False
        for ring in self.rings.values():
            tok = int(bool(values.get(ring.end.token, 0)) or physical == ring.end.region)
            if tok != ring.published:
                if ring.published == 1:
                    ring.made += 1
                ring.published = tok
                changed = True
        return changed

    def section(self) -> dict[str, Any]:
        """The ring section of this vehicle's state message."""
        return {key: ring.to_json() for key, ring in self.rings.items()}

    # --- restarts ---------------------------------------------------------------------

    def rejoin_refusal(self, boot: str, states: Mapping[str, Mapping[str, Any]]) -> str | None:
        """Why this vehicle (boot ``boot``) must not start, given its ring peers' current
        states (those that answered), or None: a peer that has heard from another boot
        of it shows that the mission is running and that this is a restart."""
        for peer, state in states.items():
            section = ring_section(state)
            for key, item in section.items():
                if key not in self.rings or item.get("pred") != self.vehicle:
                    continue
                heard = item.get("heard")
                if heard is not None and heard != boot:
                    end = self.rings[key].end
                    return (
                        f"vehicle {self.vehicle} cannot rejoin the token ring of "
                        f"{end.region} ({end.constraint}) mid-mission: {peer} has heard from "
                        f"an earlier run of it (boot {heard}), and a restarted contract "
                        "controller starts with its initial token, which could duplicate "
                        "or lose one. Restart the whole fleet, or run the team in joint "
                        "mode (--team joint), where the coordinator takes a vehicle back"
                    )
        return None


def ring_section(state: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """The ring section of a vehicle's state message ({} when it has none or it is not
    a mapping of mappings)."""
    section = state.get("ring")
    if not isinstance(section, dict):
        return {}
    return {str(k): v for k, v in section.items() if isinstance(v, dict)}
