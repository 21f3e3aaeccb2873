# Joint torque command for one robot, published by its controller every control period.
# Topic: /mmr<i>/effort_command (reliable, depth 10).

# stamp: the (sim or wall) time of the state the command was computed from [s];
# frame_id: unused (joint space).
std_msgs/Header header
# Index of the control period this command answers; in lockstep the sim pairs it with its own
# step counter [-].
uint64 step
# Actuated joint names, same order as effort (e.g. wheel_right, wheel_left, joint_1..joint_4).
string[] name
# Joint torques [N.m]: for wheels the torque on the wheel axle, for arm joints on the joint axis.
float64[] effort
# Required joint rates [rad/s] the law computed this period (q̇_r of (4.18)), same order as
# name; empty when the law has none (computed torque, backstepping). A backend whose joints are
# speed-controlled tracks these instead of the torque: the lab's wheels, whose base boards run a
# PI loop on the wheel speed (docs/hw.md "Wheels").
float64[] velocity
