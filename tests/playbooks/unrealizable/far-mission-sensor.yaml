# Region 1 (A) and Region 2 (D) share no neighbour and nothing keeps Alarm from
# flipping: the environment raises it whenever the vehicle is about to reach A and
# clears it whenever the vehicle is about to reach D (docs/semantics.md, fix 4).
playbook: far-mission-sensor
vehicles: [v1]
hub: B
regions: {A: {}, B: {}, C: {}, D: {}}
adjacency: {A: [B], B: [A, C], C: [B, D], D: [C]}
start: B
behaviors:
  Search: {task: AreaSearchTask}
  Respond: {task: LoiterTask}
sensors:
  Alarm: {kind: mission}
plays:
  Patrol:
    behavior_1: Search
    region_1: A
    mission_sensor: Alarm
    behavior_2: Respond
    region_2: D
    health: []
