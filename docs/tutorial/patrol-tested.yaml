# The tutorial's playbook after its test: the ground station is at the foot of the ridge,
# so Base and Ridge are neighbours.
playbook: tutorial-patrol
vehicles: [uav-7]
hub: Air
regions:
  Air:   {description: open airspace}
  Base:  {description: the ground station}
  Ridge: {description: a ridge to watch}
  Pass:  {description: a mountain pass beyond the ridge}
adjacency: {Air: [Base, Ridge], Base: [Air, Ridge], Ridge: [Air, Pass, Base], Pass: [Ridge]}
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
