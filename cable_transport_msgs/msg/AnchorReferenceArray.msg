# Anchor references of every UAV for one tick (one delivery for all UAVs).

# stamp = simulation time; frame_id = world
std_msgs/Header header
# tick the references were computed for [-]
uint64 tick
# one entry per UAV, index = uav_id [m, m/s, m/s^2, N; world]
AnchorReference[] anchors
# stamp of the /payload/reference these references followed; 0 before the first one (see
# TaskSpaceCommand.reference_stamp)
builtin_interfaces/Time reference_stamp
