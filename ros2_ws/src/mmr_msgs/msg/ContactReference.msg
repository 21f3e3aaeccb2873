# Per-robot reference at the grasp, from the coordinator to the controller of robot i.
# Topic: /mmr<i>/contact_reference (reliable, depth 10). Every vector is expressed in the
# grasp frame {T_ic} of robot i (thesis Ch. 4.3): linear part first, then angular.

# stamp: time the reference holds for [s]; frame_id: the grasp frame, e.g. "mmr1/grasp".
std_msgs/Header header
# Control period index [-].
uint64 step
# Desired pose of the grasp frame {T_ic} in the world frame: position [m], orientation
# (unit quaternion) [-].
geometry_msgs/Pose pose_desired
# Desired grasp twist V_ic^d (the object's desired twist carried to the grasp by ^oU_Tic),
# linear [m/s], angular [rad/s].
geometry_msgs/Twist twist_desired
# Time derivative of V_ic^d: linear [m/s^2], angular [rad/s^2].
geometry_msgs/Accel twist_desired_dot
# Required contact twist V_ic^r (thesis (4.16)-(4.17)): linear [m/s], angular [rad/s].
geometry_msgs/Twist twist_required
# Time derivative of V_ic^r: linear [m/s^2], angular [rad/s^2].
geometry_msgs/Accel twist_required_dot
# Required contact wrench ^{T_ic}F^r the robot must apply on the object (thesis (4.20)):
# force [N], torque [N.m].
geometry_msgs/Wrench wrench_required
