# A harbor patrol for an unmanned surface vessel (USV): five regions along a channel,
# five plays, four sensors and two contingencies, plus formulas of the designer's own.
# Sized like the playbooks play designers write by hand (9 input bits); used by the
# benchmarks and the tests as the "harbor" row.
playbook: harbor-patrol
vehicles: [usv-1, usv-2]
hub: Channel
start: Dock

regions:
  Dock:      {polygon: [[0, 0], [3, 0], [3, 3], [0, 3]], description: home dock with a charger}
  Channel:   {polygon: [[3, 0], [12, 0], [12, 3], [3, 3]], description: the main channel}
  BerthA:    {polygon: [[5, 3], [8, 3], [8, 6], [5, 6]], description: cargo berth A}
  BerthB:    {polygon: [[9, 3], [12, 3], [12, 6], [9, 6]], description: cargo berth B}
  OpenWater: {polygon: [[12, 0], [20, 0], [20, 8], [12, 8]], description: outside the breakwater}
adjacency:
  Dock: [Channel]
  Channel: [Dock, BerthA, BerthB, OpenWater]
  BerthA: [Channel]
  BerthB: [Channel, OpenWater]
  OpenWater: [Channel, BerthB]

behaviors:
  Patrol:    {task: LineSearchTask, description: Run the patrol line of a region}
  Inspect:   {task: AreaSearchTask, description: Sonar sweep of a berth's hull area}
  Escort:    {task: EscortTask, description: Escort a vessel through the channel}
  Intercept: {task: LoiterTask, description: Hold position next to an intruder}
  Relay:     {task: LoiterTask, description: Upload sonar data over the dock's link}
  Recharge:  {task: LoiterTask, description: Charge the batteries at the dock}
  Shelter:   {task: LoiterTask, description: Hold in a sheltered berth}

sensors:
  Contact:  {kind: mission, description: Radar contact with an unidentified vessel}
  DataFull: {kind: mission, holds_until: Relay, description: Sonar storage is full}
  Battery:  {kind: health, restored_by: Recharge, description: Battery above reserve}
  Weather:  {kind: health, description: Sea state within limits}

plays:
  PatrolOpen:
    {behavior_1: Patrol, region_1: OpenWater, mission_sensor: Contact,
     behavior_2: Intercept, region_2: OpenWater, health: [Battery, Weather]}
  InspectA:
    {behavior_1: Inspect, region_1: BerthA, mission_sensor: DataFull,
     behavior_2: Relay, region_2: Dock, health: [Battery]}
  InspectB:
    {behavior_1: Inspect, region_1: BerthB, mission_sensor: DataFull,
     behavior_2: Relay, region_2: Dock, health: [Battery]}
  EscortIn:
    {behavior_1: Escort, region_1: Channel, health: [Battery, Weather]}
  GuardBerths:
    {behavior_1: Patrol, region_1: BerthB, mission_sensor: Contact,
     behavior_2: Intercept, region_2: BerthA, health: [Battery]}

contingencies:
  - {name: low-battery, health_false: [Battery], health_true: [], behavior: Recharge, region: Dock}
  - {name: storm, health_false: [Weather], health_true: [Battery], behavior: Shelter, region: BerthA}

assumptions:
  - "G (Contact & !Intercept -> X Contact)"   # a contact stays until it is intercepted
  - "GF !Contact"                              # contacts do not last forever
guarantees:
  - "G (!Battery -> !X OpenWater)"             # never head out on a low battery
  - "G (Escort -> !Inspect)"
