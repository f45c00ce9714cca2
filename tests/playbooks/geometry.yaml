# adjacency: geometry. A 2x2 grid (A B / C D) on a strip S, an island E with N 1e-9
# above it, and Inner enclosed by RingU and Cap. The hub O has no polygon: it is
# everything else. See tests/test_playbook_loader.py::test_geometry_adjacency.
playbook: geometry-demo
vehicles: [ugv-1]
hub: O
adjacency: geometry
regions:
  O: {description: everything else}
  A: {polygon: [[0, 0], [1, 0], [1, 1], [0, 1]]}
  B: {polygon: [[1, 0], [2, 0], [2, 1], [1, 1]]}
  C: {polygon: [[0, 1], [1, 1], [1, 2], [0, 2]]}
  D: {polygon: [[1, 1], [2, 1], [2, 2], [1, 2]]}
  S: {polygon: [[0, -1], [2, -1], [2, 0], [0, 0]]}
  E: {polygon: [[3, 0], [4, 0], [4, 1], [3, 1]]}
  N: {polygon: [[3, 1.000000001], [4, 1.000000001], [4, 2], [3, 2]]}
  RingU: {polygon: [[6, 0], [9, 0], [9, 2], [8, 2], [8, 1], [7, 1], [7, 2], [6, 2]]}
  Inner: {polygon: [[7, 1], [8, 1], [8, 2], [7, 2]]}
  Cap: {polygon: [[6, 2], [9, 2], [9, 3], [6, 3]]}
behaviors:
  Patrol: {task: AreaSearchTask}
plays:
  PatrolInner: {behavior_1: Patrol, region_1: Inner, health: []}
