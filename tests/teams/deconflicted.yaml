# Every kind of team constraint at once (docs/team.md): the shared station, coverage of
# the building complex, separation over it (the two trackers take turns, never both at
# once) and a free formula (never all three UAVs in the forest).
#
#   playcall team check tests/teams/deconflicted.yaml
fleet: isr-deconflicted
key: "isr-demo-key-change-me-0123456789abcdef"

vehicles:
  uav-1: {playbook: ../../examples/isr/playbook.yaml, start: [5, 6]}
  uav-2: {playbook: ../../examples/isr/playbook.yaml, start: [5, 8]}
  uav-3: {playbook: ../../examples/isr/playbook.yaml, start: [11, 6]}

teams:
  bc-team: [uav-1, uav-2]

constraints:
  - name: one-at-cs
    at_most: {count: 1, in: R_CS}
  - name: bc-watched
    coverage: {team: bc-team, region: R_BC, while: TrackTargetBC}
  - name: bc-apart
    separation: {team: bc-team, not_same_region: [R_BC]}
  - name: one-stays-out
    guarantee: "G !(uav-1.R_F & uav-2.R_F & uav-3.R_F)"
