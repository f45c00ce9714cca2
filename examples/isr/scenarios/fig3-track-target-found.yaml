title: "Fig. 3: TrackTargetBC, a target is found, fuel sufficient"
playbook: ../playbook.yaml
steps: 12
events:
  - {at: 0, call: TrackTargetBC}
  - {at: 5, set: {Target: true}}
expect:
  - {at: 4, region: R_BC, only_behaviors: [SearchArea]}       # no target yet
  - {at: 5, behaviors: [TrackTarget]}                         # from the step Target appears
  - {after: 5, always: {region: R_BC, only_behaviors: [TrackTarget]}}
  - {never: fallback}
