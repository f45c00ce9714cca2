# One step of a vehicle's controller: a `reset` or `transition` record of the mission log.
Origin origin
int64 step
float64 time           # simulated seconds
string reason          # reset, call, sensors, arrival, settle
string[] input_names   # the inputs the environment gave ...
int64[] input_values
int64 state            # the controller state reached; -1: the safe fallback
string[] value_names   # ... and the value of every variable after the step
int64[] value_values
string play            # "": no play
string region          # "": none
string[] behaviors
string[] event_kinds   # the executor's events, with their descriptions
string[] event_descriptions
string extra_json      # fields this type does not cover, as a JSON object ("{}": none)
