# The ISR demonstration of section V of Apker, Johnson and Humphrey, "LTL Templates for
# Play-Calling Supervisory Control" (Tables 3-7, Fig. 1). See docs/playbook.md.
playbook: isr-demo
description: >
  An ISR mission for UAVs: search a building complex and track targets there, search a
  forest (area or perimeter) and bring the imagery back to the control station; refuel
  at the control station when fuel runs low.
vehicles: [uav-1, uav-2]

hub: R_o
start: R_o
adjacency: star   # the map (8): every region is adjacent to the general airspace R_o

# Polygons (km) are for drawing and simulation. R_o has none: it is all the airspace
# that is not another region. The other regions are drawn side by side, not touching, so
# `adjacency: geometry` derives the same star as (8).
regions:
  R_o: {description: general airspace}
  R_CS:
    description: the area around the UAV ground control station
    polygon: [[0, 0], [2, 0], [2, 2], [0, 2]]
  R_BC:
    description: a building complex near the ground control station
    polygon: [[4, 0], [7, 0], [7, 3], [4, 3]]
  R_F:
    description: a forest far away from the ground control station
    polygon: [[14, 6], [20, 6], [20, 12], [14, 12]]

# Behaviors are CMASI tasks. TrackTarget, DeliverData and Refuel have no CMASI task of
# their own; they loiter (over the target, over the station's data link, at the
# refuelling point).
behaviors:
  SearchArea: {task: AreaSearchTask, description: Fly a trajectory that covers a region}
  SearchPerimeter: {task: LineSearchTask, description: Fly a trajectory on the border of a region}
  TrackTarget:
    task: LoiterTask
    parameters: {LoiterType: Circular}
    description: Track a detected ground target
  DeliverData: {task: LoiterTask, description: Send or offload stored data}
  Refuel: {task: LoiterTask, description: Refuel the UAV}

sensors:
  Target: {kind: mission, description: The UAV has detected a ground target}
  # docs/semantics.md, fix 6: one sensor, DataOut, for both forest plays (Table 7 writes !S_Data).
  # holds_until (docs/semantics.md, fix 4): the storage stays full until the data is delivered.
  DataOut:
    kind: mission
    description: The UAV has no available data storage capacity
    holds_until: DeliverData
  # restored_by (docs/semantics.md, fix 4): refuelling brings the fuel back.
  Fuel: {kind: health, description: The UAV has sufficient fuel to continue, restored_by: Refuel}
  Sensor: {kind: health, description: The UAVs sensor is functioning}

plays:
  TrackTargetBC:        # Table 5
    description: Search for a ground target in R_BC and track it if it is found
    behavior_1: SearchArea
    region_1: R_BC
    mission_sensor: Target
    behavior_2: TrackTarget
    region_2: R_BC
    health: [Fuel, Sensor]
  SearchForest:         # Table 6
    description: Surveil R_F and return with the imagery
    behavior_1: SearchArea
    region_1: R_F
    mission_sensor: DataOut
    behavior_2: DeliverData
    region_2: R_CS
    health: [Fuel, Sensor]
  SearchForestPerimeter:   # Table 7
    description: Surveil the perimeter of R_F and return with the imagery
    behavior_1: SearchPerimeter
    region_1: R_F
    mission_sensor: DataOut
    behavior_2: DeliverData
    region_2: R_CS
    health: [Fuel, Sensor]

contingencies:          # Table 4
  - {name: refuel, health_false: [Fuel], health_true: [], behavior: Refuel, region: R_CS}

assumptions: []
guarantees: []

options:
  contingency: triggered      # docs/semantics.md, fix 3; `paper` is the printed (7)
  exclusive_behaviors: false  # docs/semantics.md, fix 5; the paper's form
  merge_behaviors: true       # docs/semantics.md, fix 2
