# A guarantee keeps the vehicle out of the building complex, where the play must search.
playbook: guarantee-conflict
vehicles: [uav-1]
hub: R_o
regions: {R_o: {}, R_CS: {}, R_BC: {}}
adjacency: star
behaviors:
  SearchArea: {task: AreaSearchTask}
  Refuel: {task: LoiterTask}
sensors:
  Fuel: {kind: health}
plays:
  SearchBC: {behavior_1: SearchArea, region_1: R_BC, health: [Fuel]}
contingencies:
  - {name: refuel, health_false: [Fuel], behavior: Refuel, region: R_CS}
guarantees:
  - "G !R_BC"
