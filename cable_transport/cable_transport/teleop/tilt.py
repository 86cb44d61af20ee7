"""Tilt governor of the teleoperation filter, in closed form (issue 14, "infeasible pilot").

The filter (:mod:`cable_transport.teleop.filter`) keeps the reference's tilt (the angle between
its z axis ``R e3`` and the world's) within ``tilt_max``: at each grid point it accepts the
pilot's roll/pitch motion only if the jerk-limited stop from the next state (command 0) stays
within the limit, and brakes otherwise. This module answers "how far can that stop tilt the
reference?" in O(1) per grid point.

Why closed form: the first governor simulated the stop grid step by grid step on SO(3) at
every grid point near the limit (~100 steps of two trackers and a rotation at full stick:
28 ms per 10 ms grid step on the project's VM). teleop_node then fell behind sim time in
lockstep (5 timer ticks instead of 50 in a second), its references arrived up to 0.26 s late,
the controllers extrapolated them at full rate past the limit and the team lost cables at the
edge of the wrench-feasible window (tests/unit/test_teleop_tilt_governor.py has the figures).

The bound (derivation)
----------------------
Write ``z = R e3 = (h, z3)`` with ``h`` its horizontal part, ``|h| = sin(tilt)``. The world-frame
rates rotate it as ``z' = omega x z``; with the yaw rate left out (it turns ``h`` about the
vertical without changing ``|h|``; the governor ignores it, as it always did)
``h' = z3 (omega_y, -omega_x)``, and between grid points the filter's rotation
``exp([omega_mean dt]x)`` is a rotation about a fixed horizontal axis, the same law with a
piecewise-constant rate whose integral is the exact per-axis angle. While the tilt stays below
90 deg, ``0 < z3 <= lam``, so along the whole stop ``h`` stays in the box

    h_x in [h_x(0) - lam N_pitch, h_x(0) + lam P_pitch],
    h_y in [h_y(0) - lam P_roll,  h_y(0) + lam N_roll],

where ``P`` / ``N`` are the positive / negative areas of the axis' rate over its stop (the
angle it turns forward and backward). ``lam = cos(tilt_min)`` with ``tilt_min`` the smallest
tilt over the box (``|h|`` at the box point nearest the origin): z3 = cos(tilt) is at most
that. The largest tilt along the stop is at most ``asin`` of the box's farthest corner from the
origin. For a pure pitch from level it is ``sin(t0) + cos(t0) D`` against the exact
``sin(t0 + D)``: conservative by about ``D^2 sin(t0) / 2`` (< 1 mrad at 12 deg and full stick).

``P`` and ``N`` come from the continuous time-optimal stop (jerk -J to the peak deceleration,
constant at it, +J to zero: three phases, exact areas). The filter's stop runs on the grid
and may switch up to a grid step later than the continuous one, so each area that the
discrete stop can have is widened by one grid step of motion at the stop's peak speed plus
one step of the acceleration and jerk terms: ``h |v|_peak + A h^2 + J h^3``. The grid stop
exceeds the continuous areas by at most 0.76 of that margin over limits A in 0.1..5, J in
0.1..100, h in 0.001..0.05 (1.6 % of it for the defaults; tests/unit/test_teleop_tilt_governor.py
checks the areas step by step and the tilt against
:func:`cable_transport.teleop.filter.stop_tilt_simulated`). It is what the governor brakes
early (3.5 mrad at full stick); a pilot who keeps pushing then creeps up to the limit.
An area the discrete stop cannot have (no forward motion when ``v <= 0`` and the discrete
stopping velocity ``v + B(a) <= 0``: the tracker never crosses its command) gets no margin,
so a pilot held at the limit can always pitch back toward level.
"""

from __future__ import annotations

import math
from typing import Sequence, Tuple

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def tilt(R_WL: Array) -> float:
    """Angle [rad] between the body z axis R e3 and the world's e3."""
    return math.acos(min(1.0, max(-1.0, float(R_WL[2, 2]))))


def continuous_stop_areas(v: float, a: float, A: float, J: float) -> Tuple[float, float]:
    """(P, N) >= 0: the forward and backward displacement of the continuous time-optimal stop
    (command 0) from velocity v and acceleration a, |jerk| <= J, |acceleration| <= A."""
    vs = v + a * abs(a) / (2.0 * J)  # velocity reached by bringing a to zero at once
    s = 1.0 if vs >= 0.0 else -1.0   # work in the frame where the stop decelerates (vs >= 0)
    v, a = s * v, s * a
    ap = -math.sqrt(max(0.0, J * v + 0.5 * a * a))  # peak deceleration without a constant phase
    T2 = 0.0
    if ap < -A:
        ap = -A
        T2 = max(0.0, (v + a * a / (2.0 * J) - A * A / J) / A)
    T1 = max(0.0, (a - ap) / J)
    T3 = -ap / J
    # phase 1 (jerk -J): v(t) = v + a t - J t^2 / 2; its sign may change (v < 0 < a)
    cuts = [0.0, T1]
    disc = a * a + 2.0 * J * v
    if disc > 0.0:
        for r in ((a - math.sqrt(disc)) / J, (a + math.sqrt(disc)) / J):
            if 0.0 < r < T1:
                cuts.append(r)
    cuts.sort()

    def x1(t: float) -> float:
        return v * t + 0.5 * a * t * t - J * t ** 3 / 6.0

    P = N = 0.0
    for t0, t1 in zip(cuts, cuts[1:]):
        d = x1(t1) - x1(t0)
        if d >= 0.0:
            P += d
        else:
            N -= d
    v1 = v + a * T1 - 0.5 * J * T1 * T1
    v2 = v1 + ap * T2
    # phases 2 and 3 (constant ap, then jerk +J to zero): the velocity stays >= 0
    P += max(0.0, v1 * T2 + 0.5 * ap * T2 * T2) + max(0.0, v2 * T3 + 0.5 * ap * T3 * T3 + J * T3 ** 3 / 6.0)
    return (P, N) if s > 0.0 else (N, P)


def stop_areas(v: float, a: float, A: float, J: float, h: float) -> Tuple[float, float]:
    """Upper bounds (P, N) of the forward and backward displacement of the filter's discrete
    jerk-limited stop (grid step h) from (v, a): the continuous areas, each widened by the
    grid margin where the discrete stop can move that way (module doc)."""
    if v == 0.0 and a == 0.0:
        return 0.0, 0.0
    from cable_transport.teleop.filter import brake_gain  # the tracker's (filter imports this module)

    P, N = continuous_stop_areas(v, a, A, J)
    margin = h * (abs(v) + a * a / (2.0 * J)) + A * h * h + J * h ** 3
    vs = v + brake_gain(a, J, h)
    if v > 0.0 or vs > 0.0:
        P += margin
    if v < 0.0 or vs < 0.0:
        N += margin
    return P, N


def stop_tilt_bound(R: Array, v: Sequence[float], a: Sequence[float], A: Sequence[float],
                    J: Sequence[float], h: float) -> float:
    """Upper bound [rad] of the largest tilt along the filter's jerk-limited stop (command 0)
    of the roll and pitch rates ``(v, a)[3:5]`` from the orientation R (module doc)."""
    Pr, Nr = stop_areas(float(v[3]), float(a[3]), A[3], J[3], h)
    Pp, Np = stop_areas(float(v[4]), float(a[4]), A[4], J[4], h)
    hx, hy, z3 = float(R[0, 2]), float(R[1, 2]), float(R[2, 2])
    if z3 <= 0.0:  # beyond 90 deg: |d tilt / dt| <= |omega_xy| (no sign information)
        return tilt(R) + Pr + Nr + Pp + Np

    def nearest(lo: float, hi: float) -> float:
        return 0.0 if lo <= 0.0 <= hi else min(abs(lo), abs(hi))

    s_lo = math.hypot(nearest(hx - Np, hx + Pp), nearest(hy - Pr, hy + Nr))
    lam = math.sqrt(max(0.0, 1.0 - min(1.0, s_lo) ** 2))
    s_hi = math.hypot(max(abs(hx - lam * Np), abs(hx + lam * Pp)),
                      max(abs(hy - lam * Pr), abs(hy + lam * Nr)))
    return math.pi / 2 if s_hi >= 1.0 else math.asin(s_hi)
