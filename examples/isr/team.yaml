# Three UAVs of the ISR playbook with guarantees across them (docs/team.md):
#   - one charging station: at most one UAV in R_CS at any time;
#   - the building complex stays watched: while bc-team runs TrackTargetBC, one of its
#     UAVs is in R_BC (once one is there, one stays until the play ends).
#
#   playcall team check examples/isr/team.yaml        # joint synthesis, verified
#   playcall team explain tests/teams/impossible-coverage.yaml
#   playcall team simulate examples/isr/team.yaml --steps 40 --seed 1
fleet: isr-team
description: three UAVs of the ISR demonstration sharing one charging station

# A demo key for loopback experiments only: in the field use `key_file:` or `key_env:`.
key: "isr-demo-key-change-me-0123456789abcdef"

vehicles:
  uav-1: {playbook: playbook.yaml, start: [5, 6]}
  uav-2: {playbook: playbook.yaml, start: [5, 8]}
  uav-3: {playbook: playbook.yaml, start: [11, 6]}

teams:
  bc-team: [uav-1, uav-2]
  all: [uav-1, uav-2, uav-3]

constraints:
  - name: one-at-cs
    at_most: {count: 1, in: R_CS}               # every vehicle of the fleet
    description: the ground control station refuels one UAV at a time
  - name: bc-watched
    coverage: {team: bc-team, region: R_BC, while: TrackTargetBC}
    description: one UAV of bc-team stays over the building complex while it tracks

world:
  seed: 7
  targets:
    - {name: truck, at: [8, 2]}           # in the building complex R_BC

script:
  - {at: 2, call: TrackTargetBC, team: bc-team}
  - {at: 4, call: SearchForest, vehicle: uav-3}
