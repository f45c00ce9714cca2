title: "Fig. 2: TrackTargetBC, no target found, fuel sufficient"
playbook: ../playbook.yaml
steps: 12
events:
  - {at: 0, call: TrackTargetBC}
expect:
  - {at: 0, region: R_BC, behaviors: [SearchArea]}            # R_o -> R_BC in one move
  - {always: {region: R_BC, only_behaviors: [SearchArea]}}    # searching, never tracking
  - {never: fallback}
