# A ground vehicle's playbook for the mixed fleet (examples/mixed/fleet.yaml): a depot, a
# road to a gate and a compound to patrol, on the same ground as the ISR map of the UAVs
# (examples/isr/playbook.yaml). Adjacency comes from the polygons' shared boundaries.
playbook: ugv-patrol
description: patrol the compound and the road, intercept intruders, recharge at the depot
vehicles: [ugv-1, ugv-2]
hub: Field
adjacency: geometry
start: Depot

regions:
  Field:    {polygon: [[0, 0], [20, 0], [20, 12], [0, 12]], description: open ground (everything else)}
  Depot:    {polygon: [[1, 8], [4, 8], [4, 11], [1, 11]], description: garage with chargers}
  Road:     {polygon: [[4, 9], [12, 9], [12, 10], [4, 10]], description: track from the depot to the gate}
  Gate:     {polygon: [[12, 8], [14, 8], [14, 11], [12, 11]], description: the compound's gate}
  Compound: {polygon: [[14, 7], [19, 7], [19, 11], [14, 11]], description: fenced compound}

behaviors:
  Patrol:    {task: LineSearchTask, description: Drive along the region's border}
  Intercept: {task: LoiterTask, description: Stay with a detected intruder}
  Recharge:  {task: LoiterTask, description: Recharge the batteries}

sensors:
  Intruder: {kind: mission, description: The UGV sees an intruder}
  Battery:  {kind: health, restored_by: Recharge, description: The battery is charged enough}

plays:
  PatrolCompound:
    behavior_1: Patrol
    region_1: Compound
    mission_sensor: Intruder
    behavior_2: Intercept
    region_2: Compound
    health: [Battery]
    description: Patrol the compound and intercept any intruder found there
  PatrolRoad:
    behavior_1: Patrol
    region_1: Road
    health: [Battery]
    description: Patrol the road between the depot and the gate

contingencies:
  - {name: recharge, health_false: [Battery], behavior: Recharge, region: Depot}
