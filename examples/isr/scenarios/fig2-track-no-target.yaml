title: "Fig. 2: TrackTargetBC, no target found, fuel sufficient"
playbook: ../playbook.yaml
steps: 12
events:
  - {at: 0, call: TrackTargetBC}
