playbook: demo
vehicles: [uav-1, uav-1]
hub: R_o
regions:
  R_o: {}
  R_BC: {polygon: [[0, 0], [1, 1], [0, 1], [1, 0]]}
  region: {}
behaviors:
  SearchArea: {task: AreaSerchTask}
  Refuel: LoiterTask
  R_BC: {task: LoiterTask}
sensors:
  Target: {kind: mision}
  Fuel: {kind: health, restored_by: Refual}
plays:
  TrackTargetBC:
    behavior_1: SearchArea
    region_1: R_B
    mission_sensor: "!Fuel"
    health: [Fuel, Target]
    colour: red
contingencies:
  - {health_false: [Fuel], health_true: [Fuel], behavior: Refuel, region: R_CS}
assumptions:
  - "G (Fuel -> X R_BC)"
  - "G (Fuel -> F Fuel)"
  - 'G (Fule | '
guarantees:
  - |
    G (Fuel ->
       X (R_BC & ))
options: {contingency: paperr, exclusive_behaviors: "no"}
# Many errors in one file: all are reported at once, sorted by position.
# expect: duplicate-vehicle line 2 [vehicles[1]]
# expect: invalid-polygon line 6 [regions.R_BC.polygon]
# expect: reserved-name line 7 [regions.region]
# expect: duplicate-name line 11 [behaviors.R_BC]
# expect: invalid-value line 13 [sensors.Target.kind]
# expect: unknown-behavior line 14 [sensors.Fuel.restored_by]
# expect: unknown-region line 18 [plays.TrackTargetBC.region_1]
# expect: wrong-sensor-kind line 19 [plays.TrackTargetBC.mission_sensor]
# expect: missing-behavior-2 line 19 [plays.TrackTargetBC.mission_sensor]
# expect: unknown-key line 21 [plays.TrackTargetBC.colour]
# expect: health-conflict line 23 [contingencies[0].health_true[0]]
# expect: unknown-region line 23 [contingencies[0].region]
# expect: formula-env-uses-system line 25 [assumptions[0]]
# expect: formula-not-gr1 line 26 [assumptions[1]]
# expect: formula-syntax line 27 [assumptions[2]]
# expect: formula-syntax line 31 [guarantees[0]]
# expect: invalid-value line 32 [options.contingency]
# expect: wrong-type line 32 [options.exclusive_behaviors]
