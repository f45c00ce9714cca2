# Which mission-log record a message is (playcall replay --mcap / --rosbag2).
# On live topics: seq is -1 and the other fields are empty.
string source          # who wrote the record: a vehicle ID, or operator:<id>
string boot            # one per start of the writer
int64 seq              # 0, 1, 2 ... per (source, boot); -1: not a log record
int64 ts_ms            # the writer's wall clock, ms since the Unix epoch
string kind            # the record's kind: state, call, call-sent, reset, transition
string vehicle         # the vehicle concerned ("": none)
bool has_step          # whether the record has an executor step
int64 step
bool has_sim_time      # whether the record has a simulated time
float64 sim_time
