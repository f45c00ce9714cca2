title: "Fig. 3: TrackTargetBC, a target is found, fuel sufficient"
playbook: ../playbook.yaml
steps: 12
events:
  - {at: 0, call: TrackTargetBC}
  - {at: 5, set: {Target: true}}
