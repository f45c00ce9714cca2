# A guarantee says the vehicle starts in R_BC, but the playbook starts it in R_o.
playbook: initial-conflict
vehicles: [uav-1]
hub: R_o
regions: {R_o: {}, R_BC: {}}
adjacency: star
start: R_o
behaviors:
  SearchArea: {task: AreaSearchTask}
sensors:
  Fuel: {kind: health}
plays:
  SearchBC: {behavior_1: SearchArea, region_1: R_BC, health: [Fuel]}
guarantees:
  - "R_BC"
