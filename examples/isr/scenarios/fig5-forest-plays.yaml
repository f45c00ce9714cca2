title: "Fig. 5: SearchForest, data delivery, then SearchForestPerimeter"
playbook: ../playbook.yaml
steps: 18
events:
  - {at: 0, call: SearchForest}
  - {at: 4, set: {DataOut: true}}
  - {at: 9, set: {DataOut: false}}
  - {at: 12, call: SearchForestPerimeter}
