# teleop_node parameters (run: teleop_node --ros-args --params-file ros_ws/config/teleop.yaml
# -p use_sim_time:=true). Every parameter is declared in teleop_node/params.py.
teleop_node:
  ros__parameters:
    rate_hz: 100.0                 # reference rate [Hz] on the node clock (sim time)
    control_rate_hz: 100.0         # sim_node's control_rate_hz: PayloadReference.tick = round(stamp * it)
    frame_id: world
    initial_pose_from_state: true  # start at the payload pose of the first /sim/state
    initial_position: [0.0, 0.0, 0.0]   # used only if initial_pose_from_state is false [m]
    initial_rpy: [0.0, 0.0, 0.0]        # [rad]
    # per-axis limits x, y, z [m/s, m/s^2, m/s^3], roll, pitch, yaw [rad/s, rad/s^2, rad/s^3]
    v_max: [0.5, 0.5, 0.5, 0.35, 0.35, 0.5]
    a_max: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
    j_max: [2.0, 2.0, 2.0, 2.0, 2.0, 2.0]
    watchdog_timeout_s: 0.5        # no /joy or /teleop/cmd_vel for this long -> smooth stop
    grid_dt_s: 0.01                # fixed internal filter grid [s]; commands act within one grid step
    workspace_enabled: false       # keep the reference inside the box below
    # tilt limit of the reference: the default team is wrench-feasible (tensions in [0.5, 10] N)
    # up to about 13 deg with the cables rigid with the payload; beyond it cables go slack and
    # the fault suite's over-tilt pilot (60 deg asked) lost 3-6 cables for good. A pilot at
    # full stick (v_max 0.35 rad/s) is held within 0.1 mrad of it (braked in closed form,
    # cable_transport/teleop/tilt.py; make faults: < 1 mm, no slack). 0 = no limit.
    tilt_max_rad: 0.21             # [rad] = 12 deg
    workspace_min: [-5.0, -5.0, 0.2]
    workspace_max: [5.0, 5.0, 5.0]
    cmd_vel_frame: world           # frame of /teleop/cmd_vel: world | payload
    internal_motion_mode: 0        # 0 RIGID_WITH_PAYLOAD (eq. 30), 1 SHRINK_BLOOM (eq. 29), 2 FIXED_WORLD
    alpha: 0.0                     # initial shrink/bloom rate [rad/s]
    # Joy mapping (defaults: Xbox-like pad; table in cable_transport/teleop/mapping.py)
    joy.n_axes: 8
    joy.n_buttons: 11
    joy.deadband: 0.1
    joy.axis_tolerance: 0.01
    joy.v_scale: [0.5, 0.5, 0.5, 0.35, 0.35, 0.5]   # velocity at full stick
    joy.alpha_default: 0.1
    joy.alpha_step: 0.02
    joy.alpha_max: 0.5
