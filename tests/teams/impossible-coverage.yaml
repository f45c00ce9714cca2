# An impossible team constraint (docs/team.md): bc-team has two UAVs and coverage keeps
# both of them in R_BC while the team tracks, but a UAV whose fuel fails must leave to
# refuel in R_CS (the playbook's refuel contingency). The coverage would need a third
# UAV. `playcall team explain` names the constraint in the core.
fleet: isr-impossible
key: "isr-demo-key-change-me-0123456789abcdef"

vehicles:
  uav-1: {playbook: ../../examples/isr/playbook.yaml, start: [5, 6]}
  uav-2: {playbook: ../../examples/isr/playbook.yaml, start: [5, 8]}

teams:
  bc-team: [uav-1, uav-2]

constraints:
  - name: bc-watched-by-both
    coverage: {team: bc-team, region: R_BC, while: TrackTargetBC, count: 2}
