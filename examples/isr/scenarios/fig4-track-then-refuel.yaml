title: "Fig. 4: TrackTargetBC, a target is found, then fuel runs low"
playbook: ../playbook.yaml
steps: 22
events:
  - {at: 0, call: TrackTargetBC}
  - {at: 4, set: {Target: true}}
  - {at: 7, set: {Fuel: false}}
  - {at: 10, set: {Target: false}}
  - {at: 14, set: {Fuel: true}}
