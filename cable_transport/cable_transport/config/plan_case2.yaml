# Paper 2 (Lippi & Marino, ICRA 2018), Sec. IV-B: the second case study.
# gamma = (0.012, 0.008, 0.98): the zonotope volume term dominates.
name: case2
team: hetero_sec4.yaml
weights: [0.012, 0.008, 0.98]
volume: {kind: force_normalized}
T: 0.05                      # [s]
grid: [1217, 161]            # n_phi x n_phidot
phi: {min: 0.05, max_deg: 90, start: free, end: free}
phidot: {max: 2.0, start: 0.0, end: 0.0}
phiddot_max: null
# Sec. IV: lift [0,0,0.5] -> [0,0,1] (0-1.5 s), 5 m along x (1.5-11.5 s), descend to
# [5,0,0.5] (11.5-13 s); rotate by pi/6 about the world y axis during 4.5-7.5 s. The paper gives
# no time laws: quintic rest-to-rest on each segment.
trajectory:
  start: [0.0, 0.0, 0.5]
  duration: 13.0
  segments:
    - {t0: 0.0, t1: 1.5, to: [0.0, 0.0, 1.0]}
    - {t0: 1.5, t1: 11.5, to: [5.0, 0.0, 1.0]}
    - {t0: 11.5, t1: 13.0, to: [5.0, 0.0, 0.5]}
  rotations:
    - {t0: 4.5, t1: 7.5, axis: [0.0, 1.0, 0.0], angle_deg: 30.0}
