"""Message <-> core conversions of the teleop package (the only place with ROS (x, y, z, w)
quaternions; the core uses [w, x, y, z])."""

from __future__ import annotations

import math
from typing import Optional, Sequence, Tuple

import numpy as np
from builtin_interfaces.msg import Time
from cable_transport_msgs.msg import BodyState, InternalMotion, PayloadReference, SystemState
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Pose, Twist
from sensor_msgs.msg import Joy

from cable_transport.geometry import quat_to_rot, rot_to_quat
from cable_transport_ros.cdr import fast_class
from cable_transport_ros.validate import state_problem
from cable_transport.teleop.filter import FilterState

Array = np.ndarray


def quat_ros_to_core(x: float, y: float, z: float, w: float) -> Array:
    """ROS (x, y, z, w) -> core [w, x, y, z] (normalised). Raises ValueError if degenerate."""
    q = np.array([w, x, y, z], dtype=float)
    n = float(np.linalg.norm(q))
    if not math.isfinite(n) or n < 1e-9:
        raise ValueError(f"degenerate quaternion {q.tolist()}")
    return q / n


def pose_to_core(pose: Pose) -> Tuple[Array, Array]:
    """geometry_msgs/Pose -> (p_W (3,) [m], R_WL (3, 3)). Raises ValueError if not finite."""
    p = np.array([pose.position.x, pose.position.y, pose.position.z], dtype=float)
    if not np.all(np.isfinite(p)):
        raise ValueError(f"non-finite position {p.tolist()}")
    o = pose.orientation
    return p, quat_to_rot(quat_ros_to_core(o.x, o.y, o.z, o.w))


def body_state_pose(body: BodyState) -> Tuple[Array, Array]:
    """Pose of a cable_transport_msgs/BodyState -> (p_W, R_WL)."""
    return pose_to_core(body.pose)


def _body_values(b: BodyState) -> Tuple[float, ...]:
    p, q, v, w = b.pose.position, b.pose.orientation, b.twist.linear, b.twist.angular
    return (p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z, w.x, w.y, w.z)


def initial_state_problem(msg: SystemState, control_rate_hz: float) -> Optional[str]:
    """Why a /sim/state cannot give the initial reference pose (None if it can): the whole
    message is checked as the controllers check it (cable_transport_ros.validate.state_problem,
    with the team size it carries, at least one UAV), not only the payload pose: a malformed
    state whose payload pose is fine (wrong sizes, an unknown source, a stamp that is not its
    tick's, negative tensions, another frame: the fault injector's /sim/state variants) was
    taken as the initial reference."""
    values = [*_body_values(msg.payload), *msg.cable_tension]
    for b in (*msg.uavs, *msg.ground):
        values += _body_values(b)
    if not all(math.isfinite(float(x)) for x in values):
        return "nonfinite"
    if len(msg.uavs) < 1:
        return "size"
    return state_problem(msg, len(msg.uavs), control_rate_hz)


def core_to_pose(p_W: Array, R_WL: Array) -> Pose:
    q = rot_to_quat(np.asarray(R_WL, dtype=float))  # [w, x, y, z]
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in p_W)
    pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z = (
        float(v) for v in q)
    return pose


def joy_arrays(msg: Joy) -> Tuple[Sequence[float], Sequence[int]]:
    """(axes, buttons) of a sensor_msgs/Joy as plain Python lists."""
    return [float(a) for a in msg.axes], [int(b) for b in msg.buttons]


# [m/s, rad/s] a twist beyond this is garbage, not a pilot's (the filter would clip it to
# v_max and fly it): rejected like a non-finite one (cable_transport_ros.validate.RATE_LIMIT)
TWIST_LIMIT = 1e3


def twist_to_velocity(msg: Twist) -> Tuple[Optional[Array], Optional[str]]:
    """geometry_msgs/Twist -> ((6,) [m/s, rad/s], None) or (None, reason) if not finite or
    beyond TWIST_LIMIT."""
    v = np.array([msg.linear.x, msg.linear.y, msg.linear.z,
                  msg.angular.x, msg.angular.y, msg.angular.z], dtype=float)
    if not np.all(np.isfinite(v)):
        return None, f"non-finite twist {v.tolist()}"
    if np.any(np.abs(v) > TWIST_LIMIT):
        return None, f"twist beyond {TWIST_LIMIT:g} m/s or rad/s: {v.tolist()}"
    return v, None


def seconds_to_time(t: float) -> Time:
    sec = math.floor(t)
    nsec = int(round((t - sec) * 1e9))
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return Time(sec=int(sec), nanosec=nsec)


def sim_tick(t: float, control_rate_hz: float) -> int:
    """The simulator tick k whose time t_k = k / control_rate_hz is ``t`` [s] (nearest)."""
    return max(0, int(round(t * control_rate_hz)))


def reference_to_msg(state: FilterState, stamp: Time, frame_id: str,
                     tick: int | None = None) -> PayloadReference:
    """Filter state -> cable_transport_msgs/PayloadReference (twist and accel in world), as a
    light object of the same fields (cable_transport_ros.cdr; ``.to_msg()`` converts).
    ``tick``: the simulator tick it was computed for (default: the filter's own tick count)."""
    msg = fast_class(PayloadReference)()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.tick = int(state.tick if tick is None else tick)
    msg.pose = core_to_pose(state.p_W, state.R_WL)
    v, a = state.v, state.a
    msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z = (float(x) for x in v[:3])
    msg.twist.angular.x, msg.twist.angular.y, msg.twist.angular.z = (float(x) for x in v[3:])
    msg.accel.linear.x, msg.accel.linear.y, msg.accel.linear.z = (float(x) for x in a[:3])
    msg.accel.angular.x, msg.accel.angular.y, msg.accel.angular.z = (float(x) for x in a[3:])
    return msg


def internal_motion_to_msg(mode: int, alpha: float, stamp: Time, frame_id: str) -> InternalMotion:
    msg = InternalMotion()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.mode = int(mode)
    msg.alpha = float(alpha)
    return msg


def diagnostics_msg(stamp: Time, name: str, level: bytes, message: str,
                    values: Sequence[Tuple[str, object]]) -> DiagnosticArray:
    """One-status DiagnosticArray; level is DiagnosticStatus.OK/WARN/ERROR (a 1-byte bytes)."""
    arr = DiagnosticArray()
    arr.header.stamp = stamp
    st = DiagnosticStatus()
    st.level = level
    st.name = name
    st.message = message
    st.hardware_id = "teleop"
    st.values = [KeyValue(key=k, value=str(v)) for k, v in values]
    arr.status = [st]
    return arr
