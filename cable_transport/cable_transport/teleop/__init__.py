"""Teleoperation core (pure, no ROS): jerk-limited reference filter and joystick mapping.

Paper 1, Sec. VI-B: the pilot's joystick velocity commands "are filtered to provide the signals
x_nu,d, xdot_d, xddot_d". See :mod:`cable_transport.teleop.filter` (its tilt governor's bound:
:mod:`cable_transport.teleop.tilt`) and :mod:`cable_transport.teleop.mapping`.
"""
