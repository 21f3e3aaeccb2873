# State of the carried object. Topic: /object/state (best effort, depth 5).
# Published by the sim (ground truth) or the hw node (from the robots' forward kinematics).

# stamp: measurement time [s]; frame_id: the world frame ("world").
std_msgs/Header header
# Where the state comes from: "sim_truth" or "forward_kinematics".
string source
# Pose of the object frame {O} in the world frame: position [m], orientation (unit quaternion).
geometry_msgs/Pose pose
# Object twist ^oV expressed in {O} (body frame): linear [m/s], angular [rad/s].
geometry_msgs/Twist twist
