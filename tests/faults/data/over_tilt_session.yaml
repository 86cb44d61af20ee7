# joy_player script of fault class 6 (tests/faults/test_infeasible.py): the pilot pitches the
# payload far beyond the team's wrench-feasible tilt window (about 13 deg for the default team,
# cables rigid with the payload), holds, and comes back. AMPLITUDE is replaced by the test:
# 0.35 (B's tilt rate, 0.12 rad/s: 35 deg asked in 5 s) or 1.0 (full stick, 0.35 rad/s).
n_axes: 8
n_buttons: 11
amplitudes: {tilt: AMPLITUDE}
default_buttons: [lb]
segments:
  - {label: "idle, select RIGID_WITH_PAYLOAD (eq. 30)", duration: 0.5, buttons: [a]}
  - {label: "idle", duration: 1.0}
  - {label: "pitch far beyond the feasible tilt window", duration: 5.0, buttons: [lb, rb], axes: {ly: tilt}}
  - {label: "hold", duration: 1.0}
  - {label: "pitch back", duration: 1.5, buttons: [lb, rb], axes: {ly: -tilt}}
  - {label: "settle", duration: 3.0}
