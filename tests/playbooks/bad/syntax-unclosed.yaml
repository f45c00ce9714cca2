playbook: unclosed
vehicles: [uav-1]
hub: R_o
regions:
  R_o: {description: "general airspace}
  R_CS: {}
behaviors:
  Look: {task: PointSearchTask}
plays:
  LookCS: {behavior_1: Look, region_1: R_CS, health: []}
# expect: yaml-syntax line 5 []
