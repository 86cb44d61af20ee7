"""Which messages a consumer accepts: one definition for the controller nodes and the run tools.

The controllers reject (and count) a payload reference that has a non-finite field or an
orientation that is not a unit quaternion; ``ct_report`` computes its figures from the same
accepted messages, so a report never averages in what the controllers threw away.

Pure Python (no rclpy): works on generated messages, the light ``cable_transport_ros.cdr``
messages and the objects ``mcap-ros2-support`` decodes from a recording.
"""
from __future__ import annotations

import math
from typing import Any, Iterable, Optional

# |‖q‖ - 1| above this: not a rotation (a zero or garbage quaternion); float32 publishers
# and rounding stay far below it.
QUATERNION_NORM_TOLERANCE = 1e-3


# A payload reference beyond these is not a pilot's (10 km from the origin, 1 km/s or rad/s,
# 1e4 m/s^2 or rad/s^2): rejected as 'range' like any garbage.
POSITION_LIMIT_M = 1e4
RATE_LIMIT = 1e3
ACCEL_LIMIT = 1e4


def quaternion_problem(x: float, y: float, z: float, w: float) -> Optional[str]:
    """Why (x, y, z, w) is not a usable orientation (None if it is one)."""
    values = (x, y, z, w)
    if not all(math.isfinite(v) for v in values):
        return 'nonfinite'
    norm = math.sqrt(sum(v * v for v in values))
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        return 'quaternion'
    return None


def _finite(values: Iterable[float]) -> bool:
    return all(math.isfinite(float(v)) for v in values)


def _vec(v: Any) -> tuple[float, float, float]:
    return (v.x, v.y, v.z)


def reference_problem(msg: Any, rate_hz: float = 0.0) -> Optional[str]:
    """Why a ``cable_transport_msgs/PayloadReference`` is rejected: ``'nonfinite'`` (a NaN or
    inf anywhere), ``'quaternion'`` (orientation not of unit norm), a header problem
    (:func:`header_problem`: not the world frame; with ``rate_hz`` > 0, a stamp that is not the
    simulator time of its tick), ``'range'`` (beyond POSITION_LIMIT_M, RATE_LIMIT or
    ACCEL_LIMIT), or None (accepted)."""
    p, q = msg.pose.position, msg.pose.orientation
    if not _finite((*_vec(p), *_vec(msg.twist.linear), *_vec(msg.twist.angular),
                    *_vec(msg.accel.linear), *_vec(msg.accel.angular))):
        return 'nonfinite'
    problem = quaternion_problem(q.x, q.y, q.z, q.w) or header_problem(msg.header, msg.tick, rate_hz)
    if problem is None and (math.sqrt(p.x * p.x + p.y * p.y + p.z * p.z) > POSITION_LIMIT_M
                            or _beyond((*_vec(msg.twist.linear), *_vec(msg.twist.angular)), RATE_LIMIT)
                            or _beyond((*_vec(msg.accel.linear), *_vec(msg.accel.angular)), ACCEL_LIMIT)):
        # finite but absurd: the task-space wrench it asks for is garbage the distributor
        # would refuse, and the tick would go unanswered
        return 'range'
    return problem


def _beyond(values: Iterable[float], limit: float) -> bool:
    return any(abs(v) > limit for v in values)


# --------------------------------------------------------------------------------------------
# the graph's tick-carrying messages (issue 14: a rejected message costs nothing but a counter)
# --------------------------------------------------------------------------------------------
WORLD_FRAME = 'world'
# [N] no cable, thrust or task-space force of a transport team comes near this: a larger value
# is garbage, not a demand (a distributor would clip it to its bounds and pass it on)
FORCE_LIMIT_N = 1e4
# |‖n‖ - 1| above this: not a cable direction (a zero or garbage vector)
UNIT_VECTOR_TOLERANCE = 1e-3
TENSION_STATUSES = range(5)   # TensionVector OPTIMAL .. BOUNDS_VIOLATED
STATE_SOURCES = (0, 1)        # SystemState TRUE, MEASURED


def stamp_seconds(header: Any) -> float:
    return float(header.stamp.sec) + 1e-9 * float(header.stamp.nanosec)


def header_problem(header: Any, tick: int, rate_hz: float) -> Optional[str]:
    """``'frame'`` unless ``frame_id`` is the world frame; ``'tick_stamp'`` when ``rate_hz`` > 0
    and the stamp is not the simulator time of ``tick`` (t_k = k / rate_hz, within half a
    period): a stamp far in the past or future, or a tick that does not belong to it."""
    if header.frame_id != WORLD_FRAME:
        return 'frame'
    if rate_hz > 0.0 and abs(stamp_seconds(header) * rate_hz - float(tick)) > 0.5:
        return 'tick_stamp'
    return None


def _body_problem(b: Any) -> Optional[str]:
    q = b.pose.orientation
    return quaternion_problem(q.x, q.y, q.z, q.w)


def _unit_vectors_problem(flat: Any, count: int) -> Optional[str]:
    vals = list(flat)
    if len(vals) != 3 * count:
        return 'size'
    for i in range(0, len(vals), 3):
        x, y, z = vals[i], vals[i + 1], vals[i + 2]
        if abs(math.sqrt(x * x + y * y + z * z) - 1.0) > UNIT_VECTOR_TOLERANCE:
            return 'direction'
    return None


def _forces_problem(values: Iterable[float], lo: float = 0.0) -> Optional[str]:
    for v in values:
        if not lo <= v <= FORCE_LIMIT_N:
            return 'range'
    return None


def state_problem(msg: Any, m: int, rate_hz: float = 0.0) -> Optional[str]:
    """Why a (finite) ``SystemState`` is rejected: ``'size'`` (not m UAVs, cable arrays not of
    m values), ``'enum'`` (unknown source), a header problem, ``'quaternion'`` (payload, UAV or
    ground body), ``'range'`` (cable tension < 0 or > FORCE_LIMIT_N); None if accepted."""
    if len(msg.uavs) != m or len(msg.cable_tension) != m or len(msg.cable_taut) != m:
        return 'size'
    if msg.source not in STATE_SOURCES:
        return 'enum'
    problem = header_problem(msg.header, msg.tick, rate_hz)
    if problem is None:
        for b in (msg.payload, *msg.uavs, *msg.ground):
            problem = problem or _body_problem(b)
    return problem or _forces_problem(msg.cable_tension)


def task_space_problem(msg: Any, m: int, rate_hz: float = 0.0) -> Optional[str]:
    """Why a (finite) ``TaskSpaceCommand`` is rejected: a header problem, ``'quaternion'``
    (payload orientation), ``'size'`` / ``'direction'`` (not m unit cable directions),
    ``'range'`` (a force component beyond FORCE_LIMIT_N); None if accepted."""
    q = msg.payload_orientation
    f = msg.wrench.force
    return (header_problem(msg.header, msg.tick, rate_hz) or quaternion_problem(q.x, q.y, q.z, q.w)
            or _unit_vectors_problem(msg.cable_direction, m)
            or _forces_problem((abs(f.x), abs(f.y), abs(f.z))))


def tensions_problem(msg: Any, m: int, rate_hz: float = 0.0, directions: bool = True) -> Optional[str]:
    """Why a (finite) ``TensionVector`` is rejected: ``'size'``, ``'enum'`` (status), a header
    problem, ``'direction'`` (unless ``directions`` is False: a report needs none),
    ``'range'`` (a tension outside [0, FORCE_LIMIT_N] or outside the message's own
    [t_min, t_max] when status is OPTIMAL); None if accepted."""
    if len(msg.tension) != m or len(msg.t_min) not in (0, m) or len(msg.t_max) not in (0, m):
        return 'size'
    if msg.status not in TENSION_STATUSES:
        return 'enum'
    problem = (header_problem(msg.header, msg.tick, rate_hz)
               or (_unit_vectors_problem(msg.cable_direction, m) if directions else None)
               or _forces_problem(msg.tension))
    if problem is None and msg.status == 0 and len(msg.t_min) == m and len(msg.t_max) == m:
        if any(not lo - 1e-6 <= t <= hi + 1e-6 for t, lo, hi in zip(msg.tension, msg.t_min, msg.t_max)):
            return 'range'
    return problem


def anchor_problem(msg: Any, uav_id: int, rate_hz: float = 0.0) -> Optional[str]:
    """Why a (finite) ``AnchorReference`` for UAV ``uav_id`` is rejected: ``'id'``, ``'enum'``
    (tension status), a header problem, ``'direction'`` (desired cable direction not a unit
    vector), ``'quaternion'`` (the UAV state's), ``'range'`` (tension); None if accepted."""
    if msg.uav_id != uav_id:
        return 'id'
    if msg.tension_status not in TENSION_STATUSES:
        return 'enum'
    n = msg.cable_direction
    return (header_problem(msg.header, msg.tick, rate_hz) or _unit_vectors_problem((n.x, n.y, n.z), 1)
            or _body_problem(msg.uav_state) or _forces_problem((msg.tension,)))
