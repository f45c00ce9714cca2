title: "Fig. 5: SearchForest, data delivery, then SearchForestPerimeter"
playbook: ../playbook.yaml
steps: 18
events:
  - {at: 0, call: SearchForest}
  - {at: 4, set: {DataOut: true}}
  - {at: 9, set: {DataOut: false}}
  - {at: 12, call: SearchForestPerimeter}
expect:
  - {at: 0, region: R_F, behaviors: [SearchArea]}
  - {after: 4, by: 6, region: R_CS, behaviors: [DeliverData]}   # storage full: deliver
  - {after: 9, by: 11, region: R_F, behaviors: [SearchArea]}    # storage free: back
  - {after: 12, always: {region: R_F, only_behaviors: [SearchPerimeter]}}
  - {never: fallback}
