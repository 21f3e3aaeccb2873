# Status of the coordinator. Topic: /coordinator/status (reliable, depth 10), about 10 Hz.

# stamp: time [s]; frame_id: unused.
std_msgs/Header header
# Phase: "waiting" (for robots), "ready", "running", "finished", "stopped" or "error".
string phase
# Scenario name being run.
string scenario
# Robots expected by the scenario and those heard from (namespaces, e.g. "mmr1").
string[] robots_expected
string[] robots_seen
# Scenario time since start of the trajectory [s], and its planned duration [s].
float64 elapsed
float64 duration
# Human-readable error messages, empty when all is well.
string[] errors
