# Team of paper 2 (Lippi & Marino, ICRA 2018), Sec. IV: 3 UAVs on 1 m cables and 2 ground
# manipulators carrying a cylinder (diameter 0.9 m, height 0.05 m).
# r: the paper's r^o vectors, from the attach / contact point to the object's centre of mass,
# in the object frame: r^o_{a,i} = 0.3 [cos a_i, sin a_i, 0], a_i = -2 pi (i-1)/3;
# r^o_{g,i} = 0.45 [cos a_i, sin a_i, 0], a_i = pi (3-2i)/2.
object:
  mass: 5.0                      # [kg]
  inertia: [0.25, 0.25, 0.5]     # I^o_o [kg m^2], object frame
uav:                             # shared by the three UAVs
  mass: 1.0                      # [kg]
  inertia: [0.007, 0.007, 0.015] # I^{a,i}_{a,i} [kg m^2], body frame
  cable_length: 1.0              # l_i [m]
uavs:
  - {r: [0.3, 0.0, 0.0]}
  - {r: [-0.15, -0.259807621135332, 0.0]}
  - {r: [-0.15, 0.259807621135332, 0.0]}
ground_robots:                   # imposed inertia M_g = diag{I_3 kg, I_3 kg m^2}
  - {inertia: [1, 1, 1, 1, 1, 1], r: [0.0, 0.45, 0.0]}
  - {inertia: [1, 1, 1, 1, 1, 1], r: [0.0, -0.45, 0.0]}
tension_bounds: {t_min: 2.0, t_max: 60.0}   # [N]
gravity: 9.81                    # [m/s^2]
