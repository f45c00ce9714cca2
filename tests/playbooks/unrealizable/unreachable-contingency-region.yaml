# The refuelling depot is not connected to the rest of the map.
playbook: unreachable-contingency-region
vehicles: [v1]
hub: Base
regions: {Base: {}, Field: {}, Depot: {}}
adjacency: {Base: [Field], Field: [Base], Depot: []}
behaviors:
  Survey: {task: AreaSearchTask}
  Refuel: {task: LoiterTask}
sensors:
  Fuel: {kind: health}
plays:
  SurveyField: {behavior_1: Survey, region_1: Field, health: [Fuel]}
contingencies:
  - {name: refuel, health_false: [Fuel], behavior: Refuel, region: Depot}
