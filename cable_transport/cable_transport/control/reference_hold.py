"""How the controllers hold a payload reference that is late: extrapolated, then braked to rest.

One law for everyone who must agree on it: the controllers (``controller_node.common.
ReferenceTracker``), ``ct_report`` (the error against the reference as the controllers held it)
and teleop_node, which after a gap in its own references resumes from where the controllers
hold the reference instead of jumping to where its filter got (issue 14: a teleop node short of
CPU for 0.2 s made the controllers brake, then chase the jump: 7-8 mm). Pure numpy.
"""
from __future__ import annotations

import numpy as np

from cable_transport.control.task_space import PayloadReference
from cable_transport.geometry import so3_exp
from cable_transport.kinematics import brake_to_rest


def extrapolate_reference(ref: PayloadReference, dt: float) -> PayloadReference:
    """Second-order extrapolation of a reference by ``dt`` [s] (may be negative).

    Translation: p + v dt + a dt^2/2, v + a dt (exact for constant acceleration). Rotation
    (world-frame rates, Rdot = [omega]x R): R(dt) = exp([omega dt + omegadot dt^2/2]x) R,
    omega + omegadot dt (exact for constant omega; second-order accurate otherwise).
    Accelerations are held.
    """
    if dt == 0.0:
        return ref
    p = ref.p_W + ref.v_W * dt + 0.5 * ref.a_W * dt * dt
    v = ref.v_W + ref.a_W * dt
    R = so3_exp(ref.omega_W * dt + 0.5 * ref.omegadot_W * dt * dt) @ ref.R_WL
    w = ref.omega_W + ref.omegadot_W * dt
    return PayloadReference(p_W=p, R_WL=R, v_W=v, omega_W=w, a_W=np.array(ref.a_W, dtype=float),
                            omegadot_W=np.array(ref.omegadot_W, dtype=float))


# [m/s^2], [rad/s^2] deceleration of a stale reference to rest (the teleop filter's default
# a_max): a step to zero twist asked a moving payload for an infeasible wrench (fault suite:
# the teleop node killed during a 0.3 m/s transport left 2-5 cables taut and up to 2 m error)
STALE_BRAKE_LINEAR = 0.5
STALE_BRAKE_ANGULAR = 0.5


def braking_reference(ref: PayloadReference, tau: float, a_lin: float = STALE_BRAKE_LINEAR,
                      a_ang: float = STALE_BRAKE_ANGULAR) -> PayloadReference:
    """``ref`` (the reference where it went stale) ``tau`` [s] later, braked to rest at constant
    deceleration along its velocity and angular velocity (``a_lin`` [m/s^2], ``a_ang``
    [rad/s^2]), then held: the pose reached with zero twist and acceleration."""
    dp, v, a = brake_to_rest(ref.v_W, tau, a_lin)
    dth, w, dw = brake_to_rest(ref.omega_W, tau, a_ang)
    return PayloadReference(p_W=np.asarray(ref.p_W, dtype=float) + dp, R_WL=so3_exp(dth) @ ref.R_WL,
                            v_W=v, omega_W=w, a_W=a, omegadot_W=dw)


# [s, sim] how long a reference is extrapolated at its own rates before it is braked (5 periods
# of the 50 Hz teleop): the extrapolation holds the last velocity and acceleration, and a teleop
# node short of CPU (gaps of 0.2-0.3 s in the fault suite) or stopped at the tilt limit had the
# controllers fly on at full rate for the whole reference_timeout_s (0.5 s), past the limit and
# into slack cables. Braking from 0.1 s on costs 2.5 mm against a pilot who did hold 0.3 m/s
# through a 0.2 s gap.
REFERENCE_COAST_S = 0.1


def held_reference(ref: PayloadReference, age: float, timeout_s: float,
                   coast_s: float = REFERENCE_COAST_S) -> PayloadReference:
    """The reference the controllers use ``age`` [s] after ``ref``'s stamp: extrapolated (second
    order) for up to ``min(coast_s, timeout_s)``, then braked to rest and held
    (:func:`braking_reference`); ``timeout_s`` <= 0 (never stale): extrapolated for ever."""
    h = extrapolated_for_s(timeout_s, coast_s)
    if age <= h:
        return extrapolate_reference(ref, age)
    return braking_reference(extrapolate_reference(ref, h), age - h)


def extrapolated_for_s(timeout_s: float, coast: float = REFERENCE_COAST_S) -> float:
    """[s] how long after its stamp a reference is extrapolated before it is braked
    (``held_reference``): ``min(coast, timeout_s)``; infinite for ``timeout_s`` <= 0."""
    return float('inf') if timeout_s <= 0.0 else min(coast, timeout_s)
