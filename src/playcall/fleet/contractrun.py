"""Contracts mode in the fleet: every vehicle runs its own contract controller, and the
operator's side only watches.

With ``--team contracts`` (or by default for a team above
:data:`~playcall.team.contracts.JOINT_MAX_STATE_BITS` joint state bits) the fleet
decomposes its team constraints into token contracts, discharges them and synthesizes
and verifies one contract controller per vehicle (:func:`contract_controllers`). Each
vehicle agent runs its own and passes the tokens to its ring neighbours over the bus
(:mod:`playcall.fleet.rings`); there is no coordinator and nothing is directed.

:class:`ContractsRuntime` is the operator-side station: from the vehicles' signed state
messages (their published tokens, the regions their bodies are in, their liveliness) it
keeps the same picture as the joint coordinator's (who holds each shared region, who
has its token and is on the way, what is reserved for a lost vehicle), publishes it on
``playcall/<fleet>/team/status`` and raises the alerts:

* ``team-lost``: a vehicle of a ring is lost; when it held a token, the region stays
  reserved for it (its successor takes no token from it, which the successor's agent
  logs as its own safe fallback);
* ``team-found``: it is back (the same run of it: a restarted vehicle is refused by its
  ring, :meth:`~playcall.fleet.rings.RingLink.rejoin_refusal`);
* ``team-broken``: more vehicles in a shared region than its constraint allows, or two
  holders of one token (never, in a sound decomposition; the alert is the runtime check);
* ``neighbour-restarted``: a vehicle reports that its predecessor restarted.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from playcall.controller.symbolic import AnyController
from playcall.fleet.bus import Bus
from playcall.fleet.missionlog import MissionLog
from playcall.fleet.model import Fleet
from playcall.fleet.operator import FleetMonitor, VehicleStatus
from playcall.fleet.rings import ring_section
from playcall.fleet.teamrun import TeamStation, team_product
from playcall.team.contracts import (
    ContractDecomposition,
    ContractError,
    choose_mode,
    decompose,
    synthesize_contracts,
)
from playcall.team.model import AtMost, Separation
from playcall.team.product import TeamError, TeamProduct

__all__ = ["ContractsRuntime", "contract_controllers", "fleet_team_mode"]


def fleet_team_mode(
    fleet: Fleet, requested: str | None
) -> tuple[str | None, str, TeamProduct | None]:
    """The team mode of ``fleet`` (None when it has no team constraints), why, and the
    team's product (built once here, for :func:`contract_controllers`): ``requested`` if
    given, else joint up to the joint-state-bits bound."""
    if not fleet.constraints:
        if requested is not None:
            raise TeamError(
                f"--team {requested}: fleet {fleet.name} ({fleet.source}) has no team "
                "constraints"
            )
        return None, "no team constraints", None
    product = team_product(fleet)
    mode, why = choose_mode(product, requested)
    return mode, why, product


def contract_controllers(
    fleet: Fleet, product: TeamProduct | None = None
) -> tuple[ContractDecomposition, dict[str, AnyController]]:
    """The fleet's contracts, discharged, and every constrained vehicle's contract
    controller, synthesized and verified. Raises :class:`ContractError` (exit 2) when
    the constraints cannot be decomposed, :class:`TeamError` when the discharge fails,
    :class:`~playcall.errors.UnrealizableError` when a vehicle's contract is
    unrealizable."""
    from playcall.errors import UnrealizableError

    product = product if product is not None else team_product(fleet)
    decomposition = decompose(product)
    synthesis = synthesize_contracts(decomposition)
    if not synthesis.discharge.ok:
        reasons = "; ".join(o.message() for o in synthesis.discharge.failures[:3])
        raise ContractError(
            f"the contracts of {product.name} ({fleet.source}) do not discharge each "
            f"other: {reasons}. Run `playcall team check {fleet.source} --mode contracts`, "
            "or use --team joint"
        )
    if not synthesis.realizable:
        raise UnrealizableError(
            f"the contract of {', '.join(synthesis.unrealizable)} in {fleet.source} is "
            f"unrealizable; run `playcall team explain {fleet.source} --mode contracts`, "
            "or use --team joint"
        )
    return decomposition, dict(synthesis.controllers())


@dataclass
class _Tracked:
    lost: bool = False
    held: tuple[str, ...] = ()  # the regions whose token it held when it was lost
    broken: frozenset[str] = frozenset()


class ContractsRuntime(TeamStation):
    """The operator-side picture of a team in contracts mode (see the module
    docstring); the same :class:`~playcall.fleet.teamrun.TeamView` as the joint
    coordinator, so the terminal, the console and ``status --serve`` show it alike."""

    mode = "contracts"

    def __init__(
        self,
        fleet: Fleet,
        bus: Bus,
        monitor: FleetMonitor,
        *,
        key: bytes,
        log: MissionLog | None = None,
        decomposition: ContractDecomposition | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        product = decomposition.product if decomposition is not None else team_product(fleet)
        super().__init__(
            fleet, bus, monitor, product, key=key, log=log, clock=clock, role="contracts"
        )
        self.decomposition = decomposition if decomposition is not None else decompose(product)
        self.rings = self.decomposition.rings
        self._tracked = {v: _Tracked() for v in self.vehicles}
        self._seen: set[str] = set()
        self._broken: set[str] = set()

    def _boot_record(self) -> None:
        self._record(
            "team-contracts",
            {
                "team": self.product.name,
                "fleet": self.fleet.name,
                "mode": "contracts",
                "vehicles": list(self.vehicles),
                "rings": [
                    {
                        "key": r.key,
                        "constraint": r.constraint.name,
                        "region": r.region,
                        "vehicles": list(r.vehicles),
                        "holder": r.holder,
                    }
                    for r in self.rings
                ],
                "hold_bound": self.decomposition.hold_bound,
                "constraints": [
                    {"name": c.name, "kind": c.kind, "summary": c.summary()}
                    for c in self.constraints
                ],
            },
        )

    # --- the picture ---------------------------------------------------------------------

    def _statuses(self) -> dict[str, VehicleStatus]:
        return {s.vehicle: s for s in self.monitor.snapshot() if s.vehicle in self.vehicles}

    @staticmethod
    def _physical(status: VehicleStatus) -> str | None:
        state = status.state or {}
        region = state.get("physical_region") or state.get("region")
        return str(region) if region is not None else None

    @staticmethod
    def _tokens(status: VehicleStatus) -> dict[str, int]:
        """The tokens the vehicle publishes, by ring key."""
        return {
            key: int(item.get("tok") == 1)
            for key, item in ring_section(status.state or {}).items()
        }

    def tick(self) -> None:
        with self._lock:
            statuses = self._statuses()
            for vid in self.vehicles:
                self._watch(vid, statuses[vid])
            self._check_tokens(statuses)

    def _watch(self, vid: str, status: VehicleStatus) -> None:
        track = self._tracked[vid]
        if status.state is not None:
            self._seen.add(vid)
        if not track.lost and status.alive is False and vid in self._seen:
            tokens = self._tokens(status)
            held = tuple(
                dict.fromkeys(r.region for r in self.rings if tokens.get(r.key) == 1)
            )
            track.lost, track.held = True, held
            relied = [c.name for c in self.constraints if vid in c.vehicles]
            if held:
                what = (
                    f"{vid} lost while holding the token of {', '.join(held)}: it may still "
                    f"be there, so {', '.join(held)} stay reserved for it (its successor "
                    "takes no token from it); the rest of the team runs on"
                )
            else:
                what = (
                    f"{vid} lost (holding no token): a token passed to it stays with it "
                    "until it is back; the rest of the team runs on"
                )
            self._record(
                "team-fallback",
                {
                    "event": "start",
                    "vehicle": vid,
                    "reserved": list(held),
                    "constraints": relied,
                    "description": what,
                },
                vehicle=vid,
            )
            self._alert("team-lost", "danger", vid, tuple(relied), what)
        elif track.lost and status.alive and status.state is not None:
            track.lost = False
            self._record(
                "team-fallback",
                {
                    "event": "end",
                    "vehicle": vid,
                    "released": list(track.held),
                    "description": f"{vid} is back: its ring neighbours take its tokens again",
                },
                vehicle=vid,
            )
            track.held = ()
            self._alert("team-found", "info", vid, (), f"{vid} is back in its token rings")
        for key, item in ring_section(status.state or {}).items():
            broken = item.get("broken")
            if isinstance(broken, str) and key not in track.broken:
                track.broken = track.broken | {key}
                self._alert("neighbour-restarted", "danger", vid, (), f"{vid}: {broken}")

    def _stale(self, vehicle: str, statuses: Mapping[str, VehicleStatus]) -> bool:
        """Whether the state heard from ``vehicle`` is older than what its successor has
        already taken from it (the states of two vehicles reach this station in no
        particular order: a pass can be seen taken before it is seen made)."""
        for ring in self.rings:
            if vehicle not in ring.vehicles:
                continue
            own = ring_section(statuses[vehicle].state or {}).get(ring.key, {})
            after = ring_section(statuses[ring.successor(vehicle)].state or {}).get(ring.key, {})
            made, taken = own.get("made"), after.get("taken")
            if isinstance(made, int) and isinstance(taken, int) and taken > made:
                return True
        return False

    def _check_tokens(self, statuses: Mapping[str, VehicleStatus]) -> None:
        for ring in self.rings:
            holders = [
                v
                for v in ring.vehicles
                if self._tokens(statuses[v]).get(ring.key) == 1 and not self._stale(v, statuses)
            ]
            key = f"token:{ring.key}"
            if len(holders) > 1 and key not in self._broken:
                self._broken.add(key)
                self._alert(
                    "team-broken",
                    "danger",
                    None,
                    (ring.constraint.name,),
                    f"{ring.constraint.name}: {', '.join(holders)} all publish the token of "
                    f"{ring.region}",
                )
            elif len(holders) <= 1:
                self._broken.discard(key)
        for c in self.constraints:
            if not isinstance(c, AtMost | Separation):
                continue
            regions = (c.region,) if isinstance(c, AtMost) else c.regions
            limit = c.count if isinstance(c, AtMost) else 1
            for region in regions:
                inside = [
                    v
                    for v in c.vehicles
                    if self._physical(statuses[v]) == region and not self._stale(v, statuses)
                ]
                key = f"region:{c.name}:{region}"
                if len(inside) > limit and key not in self._broken:
                    self._broken.add(key)
                    self._alert(
                        "team-broken",
                        "danger",
                        None,
                        (c.name,),
                        f"{c.name}: {', '.join(inside)} are in {region} (at most {limit})",
                    )
                elif len(inside) <= limit:
                    self._broken.discard(key)

    def status(self) -> dict[str, Any]:
        """The live picture (the joint coordinator's shape, ``mode: contracts``)."""
        with self._lock:
            statuses = self._statuses()
            lost = {v: list(t.held) for v, t in self._tracked.items() if t.lost}
            constraints: list[dict[str, Any]] = []
            for c in self.constraints:
                item: dict[str, Any] = {"name": c.name, "kind": c.kind, "summary": c.summary()}
                if isinstance(c, AtMost | Separation):
                    regions = (c.region,) if isinstance(c, AtMost) else c.regions
                    limit = c.count if isinstance(c, AtMost) else 1
                    item["regions"] = []
                    for region in regions:
                        rings = [r for r in self.rings if r.constraint is c and r.region == region]
                        token = [
                            v
                            for v in c.vehicles
                            if any(self._tokens(statuses[v]).get(r.key) == 1 for r in rings)
                        ]
                        holders = [
                            v
                            for v in c.vehicles
                            if v not in lost and self._physical(statuses[v]) == region
                        ]
                        reserved = [v for v in c.vehicles if region in lost.get(v, ())]
                        arriving = [
                            v for v in token if v not in holders and v not in reserved
                        ]
                        item["regions"].append(
                            {
                                "region": region,
                                "holders": holders,
                                "arriving": arriving,
                                "reserved": reserved,
                                "waiting": [],
                                "tokens": token,
                                "limit": limit,
                                "ok": len(holders) + len(reserved) <= limit,
                            }
                        )
                    if isinstance(c, AtMost):
                        item["count"] = c.count
                        item["region"] = c.region
                constraints.append(item)
            return {
                "team": self.product.name,
                "mode": "contracts",
                "vehicles": list(self.vehicles),
                "step": None,
                "state": None,
                "started": all(statuses[v].state is not None for v in self.vehicles),
                "joint_fallback": False,
                "fallback": bool(lost),
                "lost": lost,
                "holds": {},
                "constraints": constraints,
                "alerts": list(self._status.alerts),
                "version": self._status.version,
            }
