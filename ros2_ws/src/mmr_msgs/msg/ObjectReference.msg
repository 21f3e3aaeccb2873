# Desired motion of the carried object and the desired internal force, from the coordinator.
# Topic: /object/reference (reliable, depth 10).

# stamp: time the reference holds for [s]; frame_id: the world frame ("world").
std_msgs/Header header
# Control period index [-].
uint64 step
# Desired pose of the object frame {O} in the world frame: position [m], orientation (unit
# quaternion, x y z w) [-].
geometry_msgs/Pose pose
# Desired object twist ^oV_d, expressed in the object frame {O} (VDC body-frame convention,
# thesis (4.1)): linear [m/s], angular [rad/s].
geometry_msgs/Twist twist
# Time derivative of the desired object twist in {O}: linear [m/s^2], angular [rad/s^2].
geometry_msgs/Accel accel
# Desired internal-force parameters lambda_Id (thesis (5.8)/(7.10)), [N] and [N.m];
# length 6(N-1) for N robots, empty for "no internal-force reference".
float64[] internal_force_desired
