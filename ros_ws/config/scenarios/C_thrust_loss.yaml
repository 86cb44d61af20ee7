# Scenario C (issue 16): one UAV loses its thrust for 0.2 s in the middle of a transport, then
# gets it back. The pilot session of scenario B moves the payload along +x at 0.3 m/s from
# t = 3 s; UAV 0 (a near-vertical cable) produces 0 N on [4.0, 4.2) s (sim_node's
# thrust_loss_uav / thrust_loss_window_s; its onboard attitude loop keeps running). Its cable
# goes slack, the other seven carry the payload, the cable snaps taut again when the UAV climbs
# back, and the UAV controllers' slack-aware feed-forward and tilt limit (core control/uav.py,
# "Slack cables") bring the team back. The report (ct_report) shows the slack and taut events,
# the tensions, the payload error and the recovery: the time from the restore until the payload
# position error stays under 5 mm.
name: C_thrust_loss
description: "UAV 0 loses its thrust for 0.2 s mid-transport, then recovers (issue 16)"
duration_s: 10.0
control_rate_hz: 100
mode: lockstep
joy_script: pilot_session.yaml
params:
  teleop_node:
    rate_hz: 50.0
  joy_player:
    rate_hz: 50.0
  sim_node:
    clock_period_s: 0.02       # /clock at 50 Hz (only teleop/joy_player timers need it)
    noise.position: 0.001      # [m] measurement noise as in scenarios A and B
    noise.velocity: 0.005      # [m/s]
    noise.attitude: 0.001745   # [rad] = 0.1 deg
    noise.rate: 0.01           # [rad/s]
    seed: 3
    thrust_loss_uav: 0
    thrust_loss_window_s: [4.0, 4.2]   # [s, sim] cut, then restored
  tension_distributor:
    solver: fast
