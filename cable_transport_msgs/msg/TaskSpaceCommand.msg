# Output of the task-space controller (paper 1 eq. (23)) with its tracking errors.
# The same wrench is also published as geometry_msgs/WrenchStamped for visualization.

# stamp = simulation time; frame_id = world
std_msgs/Header header
# tick of the state the command was computed from [-]
uint64 tick
# desired payload wrench f_d: force [N, world], torque about the payload frame origin O_L [N m, world]
geometry_msgs/Wrench wrench
# pose error: position [m, world] (0:3), rotation vector [rad, world] (3:6)
float64[6] pose_error
# twist error: linear velocity [m/s, world] (0:3), angular velocity [rad/s, world] (3:6)
float64[6] twist_error
# measured geometry the wrench was computed at, so the tension distributor needs no state
# message of its own (few deliveries per tick):
# payload orientation R_WL [-, world]
geometry_msgs/Quaternion payload_orientation
# measured cable directions, 3m stacked unit vectors n_i from attachment to UAV [-, world]
float64[] cable_direction
# stamp of the /payload/reference the wrench followed (held to `header.stamp` as the
# controllers hold a late reference); 0 before the first one (the controller then holds the
# payload where it was measured). ct_regress feeds a replay exactly the references used.
builtin_interfaces/Time reference_stamp
# that reference itself, held to `header.stamp` as the controllers hold it: the
# anchor-reference node computes its anchors from it whenever its own newest reference is
# another one (a restarted teleop node's publisher matched late by one of them: anchors 2.4 cm
# off the wrench's reference, slack cables) [m, -, m/s, rad/s, m/s^2, rad/s^2; world]
geometry_msgs/Pose reference_pose
geometry_msgs/Twist reference_twist
geometry_msgs/Accel reference_accel
