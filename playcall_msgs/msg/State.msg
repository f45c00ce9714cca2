# A vehicle's state: playcall's `state` message (docs/fleet.md, "Messages").
# Published on /<vehicle>/playcall/state on every change and at the fleet's state_rate.
Origin origin
string fleet
string vehicle         # the playcall vehicle ID (uav-1; the topic uses the ROS name uav_1)
string boot            # one per start of the vehicle's agent
int64 seq              # counts the vehicle's messages in this boot
int64 ts_ms            # the vehicle's wall clock, ms since the Unix epoch
string reason          # start, change, periodic
int64 step             # the controller's step
int64 fsa_state        # the controller state; -1 while the safe fallback runs
bool fallback          # the executor runs its safe fallback
string play            # the play being executed ("": none)
string region          # the controller's region output ("": none)
string[] behaviors     # the behaviors running
string[] sensor_names  # the sensors (controller inputs) and their values
bool[] sensor_values
string[] events        # the executor's events of the last step
string last_call       # the ID of the last accepted call ("": none)
string physical_region # the region the vehicle is in ("": unknown)
bool simulated         # the vehicle's body is simulated (then the next fields are set)
float64 sim_time       # simulated seconds
float64 x              # position in map units
float64 y
float64 fuel
float64 storage
string extra_json      # fields this type does not cover, as a JSON object ("{}": none)
