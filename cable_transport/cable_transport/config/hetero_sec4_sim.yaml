# The team of paper 2, Sec. IV (3 UAVs on 1 m cables, 2 ground manipulators, the 5 kg
# cylinder) in the simulator's schema (the paper-1 Team of cable_transport.model), for flying a
# ct_plan plan closed loop. hetero_sec4.yaml is the same team in paper 2's notation:
# attachments = -r^o_{a,i}, grasps = -r^o_{g,i} (the CoM is the load-frame origin); a test
# checks that both files describe one team. The initial formation is replaced by the plan's.
gravity: 9.81
payload:
  mass: 5.0                        # [kg]
  inertia: [0.25, 0.25, 0.5]       # [kg m^2] about the CoM, load axes
  com: [0.0, 0.0, 0.0]
  attachments:                     # [m]: 0.3 m from the centre, 120 deg apart
    - [-0.3, 0.0, 0.0]
    - [0.15, 0.259807621135332, 0.0]
    - [0.15, -0.259807621135332, 0.0]
uav:
  mass: 1.0                        # [kg]
  inertia: [0.007, 0.007, 0.015]   # [kg m^2], body frame
  thrust_min: 0.0                  # [N]
  thrust_max: 80.0                 # [N]: up to 60 N of cable tension plus the UAV's weight
  torque_max: [1.0, 1.0, 0.3]      # [N m]
cables:
  length: 1.0                      # [m]
ground_robots:                     # imposed inertia M_g = diag{I_3 kg, I_3 kg m^2}, no damping
  - {inertia: [1, 1, 1, 1, 1, 1], grasp: [0.0, -0.45, 0.0]}
  - {inertia: [1, 1, 1, 1, 1, 1], grasp: [0.0, 0.45, 0.0]}
tension_bounds: {t_min: 2.0, t_max: 60.0}   # [N]
gains:
  K1: [12.0, 12.0, 12.0, 12.0, 12.0, 12.0]  # [1/s] object task space (23)
  K2: [36.0, 36.0, 36.0, 36.0, 36.0, 36.0]  # [1/s^2]
  k1: [24.0, 24.0, 24.0]                    # [1/s] UAV outer loop (27)
  k2: [144.0, 144.0, 144.0]                 # [1/s^2]
  kp_att: [1600.0, 1600.0, 1600.0]          # [1/s^2] onboard attitude loop
  kd_att: [80.0, 80.0, 80.0]                # [1/s]
initial:
  position: [0.0, 0.0, 0.5]        # [m]: the Sec. IV start
  rpy_deg: [0.0, 0.0, 0.0]
  cable_directions: [[0, 0, 1], [0, 0, 1], [0, 0, 1]]
