# State of every body of the team, published once per simulation tick
# (one message for all bodies: few deliveries per tick).

# Source of the state values
uint8 TRUE=0      # ground truth from the simulator
uint8 MEASURED=1  # measured / estimated (noise, delays)

# stamp = simulation time; frame_id = world
std_msgs/Header header
# simulation tick index [-] (lockstep counter, starts at 0)
uint64 tick
# payload state (body frame L, origin O_L) [m, m/s, m/s^2; world]
BodyState payload
# one entry per UAV, index = uav_id [m, m/s, m/s^2; world]
BodyState[] uavs
# one entry per ground end-effector (ground robots grasping the load) [m, m/s, m/s^2; world]
BodyState[] ground
# cable tension per cable, index = cable/uav id [N] (>= 0)
float64[] cable_tension
# true if the cable is taut (length at its maximum) [-]
bool[] cable_taut
# cable length residual: distance(anchor, attachment) - cable length [m] (<= 0 when slack)
float64[] cable_residual
# TRUE or MEASURED
uint8 source
# one entry per ground end-effector: the wrench h_g it exerts on the payload at its grasp point,
# averaged over the last tick (paper 2, eq. (1)) [N, N m; world] (empty without ground robots)
geometry_msgs/Wrench[] ground_wrench
