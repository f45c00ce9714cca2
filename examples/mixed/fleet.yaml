# A mixed fleet: two UAVs of the ISR playbook and two UGVs with their own playbook
# (ugv.yaml), on the same ground and the same bus (docs/fleet.md).
#
#   playcall fleet examples/mixed/fleet.yaml --duration 60
#   playcall fleet examples/mixed/fleet.yaml --zenoh     # then, from another terminal:
#   playcall call PatrolRoad --vehicle ugv-2 --fleet examples/mixed/fleet.yaml
fleet: mixed
description: UAVs search from the air, UGVs patrol on the ground

key_env: PLAYCALL_FLEET_KEY      # export PLAYCALL_FLEET_KEY=$(python -c 'import secrets; print(secrets.token_hex(32))')

vehicles:
  uav-1: {playbook: ../isr/playbook.yaml, start: [5, 6]}
  uav-2: {playbook: ../isr/playbook.yaml, start: [6, 7]}
  ugv-1: {playbook: ugv.yaml, start: [2, 9], speed: 0.8}
  ugv-2: {playbook: ugv.yaml, start: [3, 10], speed: 0.8}

teams:
  air: [uav-1, uav-2]
  ground: [ugv-1, ugv-2]

world:
  speed: 2.0
  fuel_capacity: 100
  fuel_burn: 0.5          # the UGVs' Battery plays the part of the UAVs' Fuel
  refuel_rate: 20
  seed: 11
  targets:
    - {name: truck, at: [8, 2], sensor: Target}         # seen by the UAVs (building complex)
    - {name: intruder, at: [16, 9], sensor: Intruder}   # seen by the UGVs (compound)
  faults:
    - {at: 45, vehicle: ugv-1, fail: Battery}
  random_faults: {rate: 0.002, kinds: [Sensor, leak], leak_rate: 1.5, for: 20, seed: 5}
  roles:                  # which sensors and behaviors play which part (these are defaults)
    fuel: [Fuel, Battery]
    target: [Target, Intruder]
    refuel: [Refuel, Recharge]

script:
  - {at: 1, call: PatrolCompound, team: ground}
  - {at: 2, call: TrackTargetBC, vehicle: uav-1}
  - {at: 3, call: SearchForest, vehicle: uav-2}
  - {at: 30, call: PatrolRoad, vehicle: ugv-2}

zenoh:
  listen: [tcp/127.0.0.1:7448]
  connect: [tcp/127.0.0.1:7448]
