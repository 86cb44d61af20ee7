# Paper 2 (Lippi & Marino, ICRA 2018), Sec. IV-B through the node graph: 3 UAVs on cables and
# 2 ground manipulators carry the 5 kg cylinder along the lift / translate / rotate / descend
# task. ct_demo plans first (ct_plan's case2), then flies and drives the plan closed loop:
# plan_follower -> task-space controller -> tension distributor (hetero load split (33)) ->
# anchor_reference (planned formation (34)) -> uav_controller x 3, ground_controller x 2.
# The paper's plan leaves phiddot free and jumps phidot by up to 2 rad/s in one 50 ms step
# (40 m/s^2 at the UAVs): flown plans bound |phiddot| <= 1 rad/s^2 (J* +0.01 %, PAPER2_RESULTS).
name: hetero_case2
description: "paper 2 case 2: UAVs + ground robots, planned formation flown closed loop"
duration_s: 13.0
control_rate_hz: 100
mode: lockstep
num_uavs: 3
team_config: hetero_sec4_sim.yaml
plan:
  problem: case2
  grid: [609, 81]
  phiddot_max: 1.0
params:
  sim_node:
    clock_period_s: 0.02       # /clock at 50 Hz (plan_follower's timer)
    noise.position: 0.001      # [m] measurement noise as in paper 1's scenarios
    noise.velocity: 0.005      # [m/s]
    noise.attitude: 0.001745   # [rad] = 0.1 deg
    noise.rate: 0.01           # [rad/s]
    seed: 3
