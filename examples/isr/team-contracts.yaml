# Three UAVs of the ISR playbook sharing one charging station, in contracts mode
# (docs/team.md, "Contracts mode in the fleet"): every UAV runs its own contract
# controller and passes the station's token to the next one over the bus; nobody
# directs them.
#
#   playcall team check examples/isr/team-contracts.yaml --mode contracts
#   playcall fleet examples/isr/team-contracts.yaml --team contracts --duration 10 --time-scale 5
#   playcall fleet examples/isr/team-contracts.yaml --team contracts --zenoh --duration 40
#
# (examples/isr/team.yaml adds a coverage constraint, which only joint mode keeps.)
fleet: isr-contracts
description: three ISR UAVs sharing one charging station, each with its own contract

# A demo key for loopback experiments only: in the field use `key_file:` or `key_env:`.
key: "isr-demo-key-change-me-0123456789abcdef"

vehicles:
  uav-1: {playbook: playbook.yaml, start: [5, 6]}
  uav-2: {playbook: playbook.yaml, start: [5, 8]}
  uav-3: {playbook: playbook.yaml, start: [11, 6]}

teams:
  bc-team: [uav-1, uav-2]

constraints:
  - name: one-at-cs
    at_most: {count: 1, in: R_CS}
    description: the ground control station refuels one UAV at a time

world:
  seed: 7
  targets:
    - {name: truck, at: [8, 2]}
  # both trackers run low on fuel at once: they refuel one after the other
  faults:
    - {at: 12, vehicle: uav-1, fail: Fuel}
    - {at: 12, vehicle: uav-2, fail: Fuel}

script:
  - {at: 2, call: TrackTargetBC, team: bc-team}
  - {at: 4, call: SearchForest, vehicle: uav-3}
