# Controller node parameters (docs/GRAPH_CONTRACT.md "Parameters"; README "Controller nodes").
# One file for both deployments:
#   task_space_controller --ros-args --params-file ros_ws/config/controllers.yaml   (one each)
#   uav_controller --ros-args -r __node:=uav_controller_3 -p uav_id:=3 --params-file ...
#   controller_container --ros-args --params-file ros_ws/config/controllers.yaml  (all, one process)
# Everything sits under /** on purpose: a node-specific section would take precedence over
# command-line `-p name:=value` overrides (which rcl treats as /**), and rcl has no partial
# wildcards (uav_controller*). Parameter names are unique to one node type, except
# reference_timeout_s (task_space_controller, anchor_reference) and state_timeout_s (shared).
# Gains and tension bounds default to the team's (team_config); uncomment to override.
/**:
  ros__parameters:
    team_config: ""              # "" = packaged default team; read-only; give the same file to every node
    diagnostics_period_s: 1.0    # [s] ~/diagnostics period (read-only)
    state_timeout_s: 1.0         # [s, wall] no /sim/state for this long -> WARN, timeouts += 1 (0 = off)
    # latency_budget_s: 0.0      # [s, wall] (uav_controller, task_space_controller) commands may arrive this late:
    #                            # outer-loop gains scaled for control_rate_hz and it (ct_demo: 0.03 in real time)
    # --- uav_controller (every uav_controller_<i>) ---
    vehicle_mode: attitude       # attitude (thrust + R_d + omega_d, onboard loop (28)) | torque ((28) here)
    setpoint_timeout_s: 0.1      # [s, sim] anchor reference older -> hover in place at the current position
    # k1: [24.0, 24.0, 24.0]     # eq. (27) velocity gains [1/s]
    # k2: [144.0, 144.0, 144.0]     # eq. (27) position gains [1/s^2]
    # kp_att: [1600.0, 1600.0, 1600.0]  # eq. (28) [1/s^2] (torque mode)
    # kd_att: [80.0, 80.0, 80.0]     # eq. (28) [1/s] (torque mode)
    # --- task_space_controller ---
    reference_timeout_s: 0.5     # [s, sim] (also anchor_reference) older reference -> hold its pose, zero twist (0 = never)
    publish_wrench_stamped: false # true: also ~/wrench (geometry_msgs/WrenchStamped) for RViz/Foxglove (one more message per tick)
    # K1: [12.0, 12.0, 12.0, 12.0, 12.0, 12.0]         # eq. (23) [1/s], [x y z rx ry rz]
    # K2: [36.0, 36.0, 36.0, 36.0, 36.0, 36.0]   # eq. (23) [1/s^2]
    # --- tension_distributor ---
    solver: fast                 # fast (warm-started active set) | clarabel (reference QP) | pinv (lambda = 0)
    # t_min: [0.5]               # [N] eq. (25), 1 value (all cables) or m values
    # t_max: [10.0]              # [N]
    # --- anchor_reference ---
    internal_motion_mode: rigid_with_payload   # rigid_with_payload (30) | shrink_bloom (29) | fixed_world
    alpha: 0.0                   # [rad/s] eq. (29) rate, > 0 shrinks; /internal_motion overrides at run time
    initial_formation: measured  # measured (first /sim/state) | team (team.initial), read-only
