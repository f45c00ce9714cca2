# The ISR playbook with the typos a play designer makes.
playbook: isr-typos
vehicles: [uav-1]
hub: R_o
regions:
  R_o: {}
  R_CS: {}
  R_BC: {}
  R_F: {}
behaviors:
  SearchArea: {task: AreaSearchTask}
  TrackTarget: {task: LoiterTask}
  DeliverData: {task: LoiterTask}
  Refuel: {task: LoiterTask}
sensors:
  Target: {kind: mission}
  DataOut: {kind: mission, holds_until: DelivrData}
  Fuel: {kind: health}
  Sensor: {kind: health}
plays:
  TrackTargetBC:
    behavior_1: SearchArea
    region_1: R_B
    mission_sensor: Targte
    behavior_2: TrackTarget
    region_2: R_BC
    health: [Fuel, Sensors]
  SearchForest:
    behavior_1: SearchArea
    region_1: R_F
    mission_sensor: "!DataOut"
    behavior_2: DeliverData
    region2: R_CS
    health: [Fuel, Sensor]
contingencies:
  - {health_false: [Fuel], behaviour: Refuel, region: R_CS}
# expect: unknown-behavior line 17 [sensors.DataOut.holds_until]
# expect: unknown-region line 23 [plays.TrackTargetBC.region_1]
# expect: unknown-sensor line 24 [plays.TrackTargetBC.mission_sensor]
# expect: unknown-sensor line 27 [plays.TrackTargetBC.health[1]]
# expect: unknown-key line 33 [plays.SearchForest.region2]
# expect: unknown-key line 36 [contingencies[0].behaviour]
# expect: missing-key line 36 [contingencies[0].behavior]
