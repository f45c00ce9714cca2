title: "The pass is watched soon after the call"
playbook: ../patrol-fixed.yaml
steps: 8
events:
  - {at: 0, call: WatchPass}
  - {at: 4, set: {Sighting: true}}
expect:
  # the ground station sits at the foot of the ridge: one hop to the ridge, one to the pass
  - {by: 1, region: Pass, behaviors: [Watch]}
  - {after: 4, by: 6, region: Base, behaviors: [Report]}
  - {never: fallback}
