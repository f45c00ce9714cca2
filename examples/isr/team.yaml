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
  # a refuel takes time: a UAV low on fuel at the station stays until its tank is full,
  # and the station does fill it (without these, "refuelled" would mean one visit)
  - name: refuel-to-full
    guarantee: "G ((uav-1.R_CS & !uav-1.Fuel -> X uav-1.R_CS) & (uav-2.R_CS & !uav-2.Fuel -> X uav-2.R_CS) & (uav-3.R_CS & !uav-3.Fuel -> X uav-3.R_CS))"
    description: a UAV refuelling at the station stays there until its tank is full
  - name: refuelling-ends
    assumption: "G F (!uav-1.Refuel | uav-1.Fuel) & G F (!uav-2.Refuel | uav-2.Fuel) & G F (!uav-3.Refuel | uav-3.Fuel)"
    description: the station fills a tank in finite time

world:
  seed: 7
  targets:
    - {name: truck, at: [8, 2]}           # in the building complex R_BC
  # the demo (docs/team.md): playcall fleet examples/isr/team.yaml --duration 40
  # both trackers run low on fuel at once; they refuel one after the other, and R_BC
  # stays watched
  faults:
    - {at: 12, vehicle: uav-1, fail: Fuel}
    - {at: 12, vehicle: uav-2, fail: Fuel}

script:
  - {at: 2, call: TrackTargetBC, team: bc-team}
  - {at: 4, call: SearchForest, vehicle: uav-3}
