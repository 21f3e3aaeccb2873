# Internal signals of one robot's controller, every control period.
# Topic: /mmr<i>/controller_state (best effort, depth 10).

# stamp: time of the state the law used [s]; frame_id: unused.
std_msgs/Header header
# Control period index [-].
uint64 step
# Law in use: vdc | vdc_lyapunov | backstepping | sliding_mode | computed_torque | ...
string law
# Grasp position error p_d - p of frame {T_ic} in the world frame [m].
float64[3] position_error
# Grasp orientation error (axis-angle vector of R_d R^T) in the world frame [rad].
float64[3] orientation_error
# The law's own error signals (e.g. V^r - V per body, sliding surfaces s, backstepping errors);
# their meaning and units are named one per entry in signal_names. signal_names (and
# theta_names below) are filled in the first message and then once every 200 messages (1 s at
# 200 Hz), empty otherwise: the layout does not change during a run.
float64[] signals
string[] signal_names
# Contact-wrench error ^{T_ic}F^r - ^{T_ic}F at the grasp, in {T_ic}: force [N], torque [N.m].
float64[6] wrench_error
# Adapted parameter estimates theta_hat, flattened; theta_names names each entry as
# "<body>/<parameter>" (e.g. "link_2/m", "wheel_right/actuator_inertia") with its unit.
float64[] theta_hat
string[] theta_names
# Wall time spent in the law this period [s].
float64 compute_time
# Control periods whose computation exceeded the period, since start [-].
uint64 deadline_misses
# Inputs refused since start (non-finite, wrong length or names, stamped ahead of the clock);
# a refused period holds the last command, 5 in a row stop the controller [-].
uint64 rejected_inputs
