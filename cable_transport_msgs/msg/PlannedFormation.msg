# The planned formation of paper 2 (Lippi & Marino 2018), eq. (34), at one time: the cable
# directions in the object frame are c^o_i = [-cos(theta_i) sin(phi), -sin(theta_i) sin(phi), cos(phi)].
# Published by plan_follower on sim time next to /payload/reference; anchor_reference in
# planned_formation mode extrapolates the latest one to each tick (second order).

# stamp = simulation time the sample is for
std_msgs/Header header
# simulator tick of the stamp (round(stamp * control_rate_hz)) [-]
uint64 tick
# formation angle phi [rad], its rate [rad/s] and acceleration [rad/s^2]
float64 phi
float64 phidot
float64 phiddot
# azimuth theta_i of each cable in the object frame [rad], index = uav_id
float64[] theta
