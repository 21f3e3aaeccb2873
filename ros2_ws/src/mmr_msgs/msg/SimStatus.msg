# Status of the PyBullet simulation node. Topic: /sim/status (reliable, depth 10), about 10 Hz.

# stamp: sim time [s]; frame_id: unused.
std_msgs/Header header
# Stepping mode: "lockstep" or "realtime".
string mode
# Control periods simulated so far [-].
uint64 step
# Physics time step [s] and control period [s].
float64 physics_dt
float64 control_period
# Per robot (same order as robot_names): control periods for which no valid command arrived in
# time [-], commands clamped to a torque limit [-], commands rejected (NaN, wrong length,
# unknown joint) [-].
string[] robot_names
uint64[] missed_commands
uint64[] clamped_commands
uint64[] rejected_commands
# Largest distance between a grasp frame and its attachment point on the object, now and since
# start [m] (how far the rigid grasp constraints stretch).
float64 grasp_error
float64 grasp_error_max
# Per robot (robot_names order): the smallest normal force of the ground on any of its driven
# wheels, at the end of the last control period and the smallest since the first [N]. Zero is a
# wheel off the ground (no traction); NaN for a robot without driven wheels or before a step.
float64[] wheel_load
float64[] wheel_load_min
# Sim time advanced over wall time elapsed, over the last status period [-].
float64 real_time_factor
# realtime: control periods that started more than one control period after their deadline
# since start [-] (the schedule then restarts from that moment: the sim fell behind real time);
# always 0 in lockstep.
uint64 late_periods
# '' while running; else why every robot holds zero torque, from the control period it came in
# and for the rest of the run: 'emergency stop: <what triggered it>' (mmr_ros.estop: /estop,
# /sim/estop) or 'command authority: <why>' (a second command source).
string stopped
