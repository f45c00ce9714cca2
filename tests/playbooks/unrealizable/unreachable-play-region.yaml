# The island has no neighbours: the play's region can never be reached.
playbook: unreachable-play-region
vehicles: [v1]
hub: Base
regions: {Base: {}, Field: {}, Island: {}}
adjacency: {Base: [Field], Field: [Base], Island: []}
behaviors:
  Survey: {task: AreaSearchTask}
  Watch: {task: LoiterTask}
sensors:
  Ok: {kind: health}
plays:
  WatchField: {behavior_1: Watch, region_1: Field, health: [Ok]}
  SurveyIsland: {behavior_1: Survey, region_1: Island, health: [Ok]}
