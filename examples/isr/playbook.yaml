# The ISR mission of section V of Apker, Johnson and Humphrey, "LTL Templates for
# Play-Calling Supervisory Control": Tables 3-7, the star map (8), contingency Table 4.
#
# Deliberate deviations from the printed paper (numbered as in docs/semantics.md):
#  - fix 6: one sensor, DataOut, for both forest plays (Table 7 writes !S_Data);
#  - fixes 1-3, exactly-one region for (1)/(8), merged behavior biconditionals and the
#    triggered contingency (7), are on by default (2 and 3 are compiler options).
playbook: isr-demo
vehicles: [uav-1, uav-2, uav-3]
hub: R_o

# Star map: R_o is the general airspace around the other regions. In star mode polygons
# are for drawing and simulation only; the hub's area is its polygon minus the others.
regions:
  R_o:  {polygon: [[0, 0], [20, 0], [20, 12], [0, 12]], description: general airspace}
  R_CS: {polygon: [[1, 1], [4, 1], [4, 4], [1, 4]], description: UAV ground control station}
  R_BC: {polygon: [[6, 1], [10, 1], [10, 4], [6, 4]], description: building complex near the control station}
  R_F:  {polygon: [[13, 6], [19, 6], [19, 11], [13, 11]], description: forest far from the control station}
adjacency: star
start: R_o

behaviors:                       # Table 3
  SearchArea:      {task: AreaSearchTask, description: Fly a trajectory that covers a region}
  SearchPerimeter: {task: LineSearchTask, description: Fly a trajectory on the border of a region}
  TrackTarget:     {task: LoiterTask, description: Track a detected ground target}
  DeliverData:     {task: LoiterTask, description: Send or offload stored data}
  Refuel:          {task: LoiterTask, description: Refuel the UAV}

sensors:                         # Table 3
  Target:  {kind: mission, description: The UAV has detected a ground target}
  DataOut: {kind: mission, description: The UAV has no available data storage capacity}
  Fuel:    {kind: health, description: The UAV has sufficient fuel to continue}
  Sensor:  {kind: health, description: The UAV's sensor is functioning}

plays:
  TrackTargetBC:                 # Table 5
    behavior_1: SearchArea
    region_1: R_BC
    mission_sensor: Target
    behavior_2: TrackTarget
    region_2: R_BC
    health: [Fuel, Sensor]
    description: Search for a ground target in the building complex and track it if found
  SearchForest:                  # Table 6
    behavior_1: SearchArea
    region_1: R_F
    mission_sensor: DataOut
    behavior_2: DeliverData
    region_2: R_CS
    health: [Fuel, Sensor]
    description: Surveil the forest and return with the imagery
  SearchForestPerimeter:         # Table 7 (DataOut instead of !S_Data, see above)
    behavior_1: SearchPerimeter
    region_1: R_F
    mission_sensor: DataOut
    behavior_2: DeliverData
    region_2: R_CS
    health: [Fuel, Sensor]
    description: Surveil the forest's perimeter and return with the imagery

contingencies:                   # Table 4
  - {name: refuel, health_false: [Fuel], health_true: [], behavior: Refuel, region: R_CS}

# Storage stays full until the data has been delivered (a persistence assumption the
# paper leaves implicit; see docs/semantics.md, fix 4).
assumptions:
  - "G ((DataOut & !DeliverData) -> X DataOut)"
guarantees: []
