title: "Fig. 4: TrackTargetBC, a target is found, then fuel runs low"
playbook: ../playbook.yaml
steps: 22
events:
  - {at: 0, call: TrackTargetBC}
  - {at: 4, set: {Target: true}}
  - {at: 7, set: {Fuel: false}}
  - {at: 10, set: {Target: false}}
  - {at: 14, set: {Fuel: true}}
expect:
  - {at: 4, region: R_BC, behaviors: [TrackTarget]}
  - {at: 7, not_behaviors: [TrackTarget]}                     # stops when the fuel fails
  - {after: 7, by: 9, region: R_CS, behaviors: [Refuel]}      # by the shortest way
  - {after: 8, until: 13, always: {region: R_CS, only_behaviors: [Refuel]}}
  - {after: 14, by: 16, region: R_BC, behaviors: [SearchArea]}  # the target was lost
  - {always: {not_region: R_F}}
  - {never: fallback}
