# SearchArea is used by two plays; without merging, each play forces its own
# biconditional and the two conditions must be equal (docs/semantics.md, fix 2).
playbook: shared-behavior-unmerged
vehicles: [uav-1]
hub: R_o
regions: {R_o: {}, R_BC: {}, R_F: {}}
adjacency: star
behaviors:
  SearchArea: {task: AreaSearchTask}
sensors:
  Fuel: {kind: health}
plays:
  SearchBC: {behavior_1: SearchArea, region_1: R_BC, health: [Fuel]}
  SearchF: {behavior_1: SearchArea, region_1: R_F, health: [Fuel]}
options: {merge_behaviors: false}
