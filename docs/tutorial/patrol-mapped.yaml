# The tutorial's patrol with a map to scale and a vehicle model: `playcall derive` computes
# where its Fuel sensor must turn false so that the refuel contingency still reaches Base.
playbook: tutorial-patrol-mapped
vehicles: [uav-7]
hub: Air
regions:
  Air:   {polygon: [[0, 0], [60, 0], [60, 20], [0, 20]], description: open airspace}
  Base:  {polygon: [[1, 1], [5, 1], [5, 5], [1, 5]], description: the ground station}
  Ridge: {polygon: [[25, 8], [35, 8], [35, 12], [25, 12]], description: a ridge to watch}
  Pass:  {polygon: [[50, 14], [58, 14], [58, 19], [50, 19]], description: a mountain pass}
adjacency: star
start: Base
behaviors:
  Watch:   {task: LoiterTask, description: Watch the region}
  Report:  {task: LoiterTask, description: Send the report to the station}
  Refuel:  {task: LoiterTask}
sensors:
  Sighting: {kind: mission, description: Something was seen, holds_until: Report}
  Fuel:     {kind: health}
plays:
  WatchPass:
    behavior_1: Watch
    region_1: Pass
    mission_sensor: Sighting
    behavior_2: Report
    region_2: Base
    health: [Fuel]
contingencies:
  - {name: refuel, health_false: [Fuel], behavior: Refuel, region: Base}
vehicle:
  speed: 3.0            # map units per second
  fuel_capacity: 60     # fuel units
  fuel_burn: 0.4        # per second in transit
  burn: {Watch: 0.6}    # watching burns more
  refuel_rate: 10
  margin: 0.15          # routes may be 15 % longer than the polygons' shortest
