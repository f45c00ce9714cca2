# Three UAVs flying the ISR playbook of section V (docs/fleet.md).
#
#   playcall fleet examples/isr/fleet.yaml --duration 60           # all in this process
#   playcall fleet examples/isr/fleet.yaml --zenoh                 # one process per UAV
#   playcall call SearchForest --vehicle uav-3 --fleet examples/isr/fleet.yaml
#   playcall status --fleet examples/isr/fleet.yaml --watch
fleet: isr
description: three UAVs of the ISR demonstration on one machine

# The operator key authenticates every play call (HMAC-SHA256). This demo key is for
# loopback experiments only: in the field use `key_file:` or `key_env:` instead.
key: "isr-demo-key-change-me-0123456789abcdef"

vehicles:
  uav-1: {playbook: playbook.yaml, start: [5, 6]}
  uav-2: {playbook: playbook.yaml, start: [5, 8]}
  uav-3: {playbook: playbook.yaml, start: [11, 6]}

teams:
  bc-team: [uav-1, uav-2]
  all: [uav-1, uav-2, uav-3]

state_rate: 2          # state messages per second per vehicle (and one on every change)

world:
  dt: 0.1              # seconds per simulation step
  speed: 2.0           # map units per second
  fuel_capacity: 100
  fuel_burn: 0.5       # per second
  fuel_reserve: 0.2    # the Fuel sensor turns false below 20 % of the capacity
  refuel_rate: 25      # per second while refuelling in R_CS
  storage_fill: 0.05   # fraction of the storage per second while searching
  deliver_rate: 0.5    # fraction per second while delivering
  seed: 7
  targets:
    - {name: truck, at: [8, 2]}           # in the building complex R_BC
  faults:
    - {at: 40, vehicle: uav-2, fail: Fuel}   # uav-2 loses fuel: the refuel contingency

script:                # calls that `playcall fleet` makes by itself
  - {at: 2, call: TrackTargetBC, team: bc-team}
  - {at: 4, call: SearchForest, vehicle: uav-3}

zenoh:
  mode: peer
  listen: [tcp/127.0.0.1:7447]    # the operator (playcall fleet --zenoh) listens here
  connect: [tcp/127.0.0.1:7447]   # vehicles and tools connect here
  multicast_scouting: false
  gossip: false
  lease_ms: 1000                  # a dead or frozen vehicle is lost within a second

security:
  window_s: 30         # calls older or newer than this are refused (stale)

log:
  synchronous: NORMAL  # NORMAL: survives a crash of a process; FULL: also a power loss
