playbook: overlap
vehicles: [uav-1]
adjacency: geometry
regions:
  R_o: {}
  A: {polygon: [[0, 0], [2, 0], [2, 2], [0, 2]]}
  B: {polygon: [[1, 1], [3, 1], [3, 3], [1, 3]]}
behaviors:
  Look: {task: PointSearchTask}
plays:
  LookA: {behavior_1: Look, region_1: A, health: []}
# expect: overlapping-regions line 7 [regions.B.polygon]
