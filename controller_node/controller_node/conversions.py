"""Message <-> core conversions for the controller nodes (the only place that knows both).

Conventions (docs/CONVENTIONS.md): the core uses quaternions ``[w, x, y, z]`` and rotation
matrices; ROS messages use ``(x, y, z, w)``. The quaternion reordering happens only here
(:func:`quat_msg_to_wxyz`, :func:`wxyz_to_quat_msg`). ``BodyState.twist.angular`` is the
angular velocity in the WORLD frame for every body; the core's :class:`UavState` wants the
UAV's BODY-frame rate ``omega_B = R_WB^T omega_W`` (paper 1, eq. (21)): converted here.

Every function is pure (no rclpy import: messages are plain Python objects; decoded ones are
fast objects from cable_transport_ros.cdr, built ones too).
"""
from __future__ import annotations

import array
import math
import operator
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Optional, Sequence

import numpy as np
from cable_transport.control.task_space import PayloadReference, PayloadStateEstimate, TaskSpaceOutput
from cable_transport.control.uav import AnchorSetpoint, ThrustAttitude, UavState
from cable_transport.geometry import quat_to_rot, rot_to_quat
from cable_transport.control.reference_hold import (REFERENCE_COAST_S, STALE_BRAKE_ANGULAR,  # noqa: F401
                                                    STALE_BRAKE_LINEAR, braking_reference,
                                                    extrapolate_reference, held_reference)
from cable_transport.kinematics import cable_geometry
from cable_transport.model import Team
import builtin_interfaces.msg as _builtin
import cable_transport_msgs.msg as _ct
import geometry_msgs.msg as _geo
import std_msgs.msg as _std
from cable_transport_msgs.msg import SystemState
from cable_transport_ros.cdr import FastMessage, fast_class

# Messages are built as light objects of the same fields (cable_transport_ros.cdr.fast_class):
# about ten times cheaper than the generated classes; the nodes publish them through
# cable_transport_ros.fastio.FastPublisher (standard types on the wire). ``.to_msg()`` gives
# the generated message. Constants stay on the generated classes (e.g. _ct.UavCommand.ATTITUDE).
Time = fast_class(_builtin.Time)
Header = fast_class(_std.Header)
Point = fast_class(_geo.Point)
Quaternion = fast_class(_geo.Quaternion)
Vector3 = fast_class(_geo.Vector3)
Wrench = fast_class(_geo.Wrench)
AnchorReference = fast_class(_ct.AnchorReference)
AnchorReferenceArray = fast_class(_ct.AnchorReferenceArray)
BodyState = fast_class(_ct.BodyState)
PayloadReferenceMsg = fast_class(_ct.PayloadReference)
TaskSpaceCommand = fast_class(_ct.TaskSpaceCommand)
TensionVector = fast_class(_ct.TensionVector)
UavCommand = fast_class(_ct.UavCommand)

Array = np.ndarray
WORLD_FRAME = 'world'


# ---------------------------------------------------------------------------------------------
# scalars, vectors, quaternions, stamps
# ---------------------------------------------------------------------------------------------
def quat_msg_to_wxyz(q: Quaternion) -> Array:
    """ROS quaternion (x, y, z, w) -> core array [w, x, y, z] (4,)."""
    return np.array([q.w, q.x, q.y, q.z], dtype=float)


def wxyz_to_quat_msg(q: Sequence[float]) -> Quaternion:
    """Core quaternion [w, x, y, z] -> ROS geometry_msgs/Quaternion (x, y, z, w)."""
    return Quaternion(x=float(q[1]), y=float(q[2]), z=float(q[3]), w=float(q[0]))


def rot_from_quat_msg(q: Quaternion) -> Array:
    """R (3, 3) of a ROS quaternion (normalised by the core's quat_to_rot)."""
    return quat_to_rot(quat_msg_to_wxyz(q))


def quat_msg_from_rot(R: Array) -> Quaternion:
    """ROS quaternion of a rotation matrix R (3, 3) (w >= 0)."""
    return wxyz_to_quat_msg(rot_to_quat(np.asarray(R, dtype=float)))


def vec(v: Any) -> Array:
    """geometry_msgs Vector3/Point -> (3,) float array."""
    return np.array([v.x, v.y, v.z], dtype=float)


def vector3_msg(a: Sequence[float]) -> Vector3:
    return Vector3(x=float(a[0]), y=float(a[1]), z=float(a[2]))


def point_msg(a: Sequence[float]) -> Point:
    return Point(x=float(a[0]), y=float(a[1]), z=float(a[2]))


def stamp_to_s(stamp: Time) -> float:
    """builtin_interfaces/Time -> seconds [s] (float)."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def s_to_stamp(t: float) -> Time:
    """Seconds [s] (>= 0) -> builtin_interfaces/Time (nanoseconds rounded)."""
    ns = int(round(max(t, 0.0) * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def copy_header(src: Header) -> Header:
    """A new Header with the stamp and frame of ``src`` (derived messages copy the state's)."""
    return Header(stamp=Time(sec=src.stamp.sec, nanosec=src.stamp.nanosec),
                  frame_id=src.frame_id or WORLD_FRAME)


def float_list(a: Iterable[float]) -> list[float]:
    """Python floats for a float64[] field (arrays arrive as array('d'), are sent as lists)."""
    return [float(x) for x in a]


# ---------------------------------------------------------------------------------------------
# NaN / inf detection
# ---------------------------------------------------------------------------------------------
def _body_sum(b: BodyState) -> float:
    """Sum of the 19 floats of a BodyState (NaN/inf propagate): the hot path of SystemState."""
    p, q, tl, ta, al, aa = (b.pose.position, b.pose.orientation, b.twist.linear, b.twist.angular,
                            b.accel.linear, b.accel.angular)
    return (p.x + p.y + p.z + q.x + q.y + q.z + q.w + tl.x + tl.y + tl.z + ta.x + ta.y + ta.z
            + al.x + al.y + al.z + aa.x + aa.y + aa.z)


_SUMS: dict[type, Callable[[Any], float]] = {BodyState: _body_sum, _ct.BodyState: _body_sum}
_FLOAT_TYPES = ('double', 'float')


def _float_sum(cls: type) -> Callable[[Any], float]:
    """msg -> sum of every float in a message of type ``cls`` (NaN/inf propagate), built once
    per type from its field table (scalars via one attrgetter, float arrays/sequences with
    numpy, nested messages and sequences of messages recursively)."""
    fn = _SUMS.get(cls)
    if fn is not None:
        return fn
    proto = cls()
    scalars, arrays, nested, nested_seq = [], [], [], []
    for name, typ in cls.get_fields_and_field_types().items():
        base = typ.split('<', 1)[-1].split('[', 1)[0].rstrip('>')
        if '/' in base:
            (nested_seq if ('<' in typ or '[' in typ) else nested).append(name)
        elif base in _FLOAT_TYPES:
            (arrays if ('<' in typ or '[' in typ) else scalars).append(name)
    get = operator.attrgetter(*scalars) if scalars else None
    single = len(scalars) == 1
    subs = [(name, _float_sum(type(getattr(proto, name)))) for name in nested]

    def total(msg: Any) -> float:
        acc = 0.0
        if get is not None:
            acc += get(msg) if single else sum(get(msg))
        for name in arrays:
            values = getattr(msg, name)
            if len(values):
                acc += float(np.sum(values))
        for name, sub in subs:
            acc += sub(getattr(msg, name))
        for name in nested_seq:
            for item in getattr(msg, name):
                acc += _float_sum(type(item))(item)
        return acc

    _SUMS[cls] = total
    return total


def is_finite_msg(msg: Any) -> bool:
    """True when every floating-point value in ``msg`` (nested messages, fixed arrays,
    sequences) is finite. Integers, booleans and strings are not checked. (Sums are used on
    the hot path, so values so large that their sum overflows count as non-finite too.)"""
    if isinstance(msg, FastMessage) and msg.finite() is not None:
        return msg.finite()  # decoded: the codec checked every float
    if isinstance(msg, float):
        return math.isfinite(msg)
    if isinstance(msg, np.ndarray):
        return msg.dtype.kind != 'f' or bool(np.isfinite(msg).all())
    if isinstance(msg, array.array):
        return msg.typecode not in 'fd' or all(map(math.isfinite, msg))
    if isinstance(msg, (list, tuple)):
        return all(is_finite_msg(v) for v in msg)
    if hasattr(type(msg), 'get_fields_and_field_types'):
        return math.isfinite(_float_sum(type(msg))(msg))
    return True


# ---------------------------------------------------------------------------------------------
# SystemState -> core
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class BodyKinematics:
    """One rigid body from a BodyState: p_W (3,), R_WB (3, 3), v_W (3,), omega_W (3,) [world],
    acc_W (3,), omegadot_W (3,) (zero when unknown)."""

    p_W: Array
    R_WB: Array
    v_W: Array
    omega_W: Array
    acc_W: Array
    omegadot_W: Array


def body_from_msg(b: BodyState) -> BodyKinematics:
    return BodyKinematics(
        p_W=vec(b.pose.position), R_WB=rot_from_quat_msg(b.pose.orientation),
        v_W=vec(b.twist.linear), omega_W=vec(b.twist.angular),
        acc_W=vec(b.accel.linear), omegadot_W=vec(b.accel.angular))


def body_to_msg(p_W: Sequence[float], R_WB: Array, v_W: Sequence[float] = (0.0, 0.0, 0.0),
                omega_W: Sequence[float] = (0.0, 0.0, 0.0), acc_W: Sequence[float] = (0.0, 0.0, 0.0),
                omegadot_W: Sequence[float] = (0.0, 0.0, 0.0)) -> BodyState:
    """BodyState from core quantities (angular velocity in the WORLD frame)."""
    b = BodyState()
    b.pose.position = point_msg(p_W)
    b.pose.orientation = quat_msg_from_rot(R_WB)
    b.twist.linear, b.twist.angular = vector3_msg(v_W), vector3_msg(omega_W)
    b.accel.linear, b.accel.angular = vector3_msg(acc_W), vector3_msg(omegadot_W)
    return b


def payload_state_from_msg(msg: SystemState) -> PayloadStateEstimate:
    """Payload state (p_W, R_WL, v_W, omega_W [world]) of a SystemState."""
    b = body_from_msg(msg.payload)
    return PayloadStateEstimate(p_W=b.p_W, R_WL=b.R_WB, v_W=b.v_W, omega_W=b.omega_W)


def uav_state_from_body(b: BodyState) -> UavState:
    """Core UavState of one UAV: omega_B = R_WB^T omega_W (paper 1, eq. (21) body rate)."""
    k = body_from_msg(b)
    return UavState(a_W=k.p_W, v_W=k.v_W, R_WB=k.R_WB, omega_B=k.R_WB.T @ k.omega_W)


def uav_states_from_msg(msg: SystemState) -> list[UavState]:
    return [uav_state_from_body(b) for b in msg.uavs]


def uav_positions_W(msg: SystemState) -> Array:
    """Anchor (UAV) positions a_i (m, 3) [m, world]."""
    return np.array([[u.pose.position.x, u.pose.position.y, u.pose.position.z] for u in msg.uavs],
                    dtype=float).reshape(-1, 3)


@dataclass(frozen=True)
class CableGeometry:
    """Measured cable geometry: n_W (m, 3) unit directions B_i -> A_i, rho (m,) [m] distances,
    b_W (m, 3) attachment vectors R_WL ^L b_i [m, world]."""

    n_W: Array
    rho: Array
    b_W: Array


def measured_cable_geometry(team: Team, msg: SystemState) -> CableGeometry:
    """Cable directions from the measured payload pose and UAV positions (paper 1, eq. (1)).

    Raises ValueError if the message has not exactly ``team.m`` UAVs.
    """
    if len(msg.uavs) != team.m:
        raise ValueError(f'SystemState has {len(msg.uavs)} UAVs, team has {team.m}')
    p = body_from_msg(msg.payload)
    n_W, rho = cable_geometry(p.p_W, p.R_WB, team.payload.attachments_L, uav_positions_W(msg))
    return CableGeometry(n_W=np.asarray(n_W), rho=np.asarray(rho),
                         b_W=team.payload.attachments_L @ p.R_WB.T)


# ---------------------------------------------------------------------------------------------
# PayloadReference
# ---------------------------------------------------------------------------------------------
def payload_reference_from_msg(msg: PayloadReferenceMsg) -> PayloadReference:
    return _reference_from(msg.pose, msg.twist, msg.accel)


def payload_reference_to_msg(ref: PayloadReference, header: Header, tick: int) -> PayloadReferenceMsg:
    msg = PayloadReferenceMsg(header=header, tick=int(tick))
    _set_reference(msg.pose, msg.twist, msg.accel, ref)
    return msg


def _reference_from(pose: Any, twist: Any, accel: Any) -> PayloadReference:
    """A reference from its Pose, Twist and Accel messages (PayloadReference, TaskSpaceCommand)."""
    return PayloadReference(p_W=vec(pose.position), R_WL=rot_from_quat_msg(pose.orientation),
                            v_W=vec(twist.linear), omega_W=vec(twist.angular),
                            a_W=vec(accel.linear), omegadot_W=vec(accel.angular))


def _set_reference(pose: Any, twist: Any, accel: Any, ref: PayloadReference) -> None:
    """Write ``ref`` into Pose, Twist and Accel messages (the inverse of _reference_from)."""
    pose.position, pose.orientation = point_msg(ref.p_W), quat_msg_from_rot(ref.R_WL)
    twist.linear, twist.angular = vector3_msg(ref.v_W), vector3_msg(ref.omega_W)
    accel.linear, accel.angular = vector3_msg(ref.a_W), vector3_msg(ref.omegadot_W)


def hold_reference(ref: PayloadReference) -> PayloadReference:
    """The same pose with zero twist and acceleration (stale reference: hold the last pose)."""
    z = np.zeros(3)
    return PayloadReference(p_W=np.array(ref.p_W, dtype=float), R_WL=np.array(ref.R_WL, dtype=float),
                            v_W=z, omega_W=z.copy(), a_W=z.copy(), omegadot_W=z.copy())


def reference_at_state(state: PayloadStateEstimate) -> PayloadReference:
    """Reference = the given pose at rest (used before any reference arrived)."""
    z = np.zeros(3)
    return PayloadReference(p_W=np.array(state.p_W, dtype=float), R_WL=np.array(state.R_WL, dtype=float),
                            v_W=z, omega_W=z.copy(), a_W=z.copy(), omegadot_W=z.copy())


def reference_moving_with_state(state: PayloadStateEstimate) -> PayloadReference:
    """Reference = the given pose moving with the given twist (zero acceleration)."""
    z = np.zeros(3)
    return PayloadReference(p_W=np.array(state.p_W, dtype=float), R_WL=np.array(state.R_WL, dtype=float),
                            v_W=np.array(state.v_W, dtype=float), omega_W=np.array(state.omega_W, dtype=float),
                            a_W=z, omegadot_W=z.copy())


def reference_before_first(first: PayloadReference, dt: float, timeout_s: float) -> PayloadReference:
    """The reference of a node that has a state but no payload reference yet, ``dt`` [s] after
    its first state ``first`` (:func:`reference_moving_with_state`): treated like a reference
    stamped at that state, i.e. extrapolated for ``timeout_s`` [s] (the reference timeout; 0:
    none), then braked to rest (:func:`braking_reference`) and held.

    At a start from rest this is the first pose held, as before. A node restarted mid-motion
    (the fault suite's SIGKILL + restart of task space) got /sim/state 0.6 s of sim time before
    its first reference (its subscription matched the teleop's publisher that much later):
    holding the first pose at rest, it pulled the 0.3 m/s transport back toward that pose
    (0.1 m/s, 130 mm behind the pilot's reference, then 50 mm of error for 1 s once it came);
    moving with the measured twist meanwhile, the reference goes where the payload goes."""
    dt = max(0.0, float(dt))
    coast = min(dt, max(0.0, float(timeout_s)))
    return braking_reference(extrapolate_reference(first, coast), dt - coast)


# ---------------------------------------------------------------------------------------------
# TaskSpaceCommand
# ---------------------------------------------------------------------------------------------
def wrench_msg(w: Sequence[float]) -> Wrench:
    return Wrench(force=vector3_msg(w[0:3]), torque=vector3_msg(w[3:6]))


def wrench_from_msg(w: Wrench) -> Array:
    """[force_W (3), torque_W (3)] (6,)."""
    return np.concatenate([vec(w.force), vec(w.torque)])


def task_space_command_msg(out: TaskSpaceOutput, header: Header, tick: int, R_WL: Array,
                           n_W: Array, reference_stamp_s: float | None = None,
                           reference: PayloadReference | None = None) -> TaskSpaceCommand:
    """The wrench (23) with its errors, the measured geometry (R_WL, n_W (m, 3)) it used, the
    stamp [s] of the payload reference it followed (None: none yet, stamp 0) and that
    reference as held at the state's time."""
    cmd = TaskSpaceCommand(header=header, tick=int(tick), wrench=wrench_msg(out.wrench_W),
                           pose_error=np.asarray(out.pose_error, dtype=float).reshape(6),
                           twist_error=np.asarray(out.twist_error, dtype=float).reshape(6),
                           payload_orientation=quat_msg_from_rot(R_WL),
                           cable_direction=float_list(np.asarray(n_W).reshape(-1)),
                           reference_stamp=s_to_stamp(reference_stamp_s or 0.0))
    if reference is not None:
        _set_reference(cmd.reference_pose, cmd.reference_twist, cmd.reference_accel, reference)
    return cmd


def reference_of_task_space_command(msg: TaskSpaceCommand) -> PayloadReference:
    """The reference a task-space command followed (its reference_pose, _twist, _accel)."""
    return _reference_from(msg.reference_pose, msg.reference_twist, msg.reference_accel)


def geometry_from_task_space_command(team: Team, msg: TaskSpaceCommand) -> CableGeometry:
    """The measured geometry carried by a TaskSpaceCommand (rho is the team's cable length).

    Raises ValueError if ``cable_direction`` does not hold 3 m values.
    """
    if len(msg.cable_direction) != 3 * team.m:
        raise ValueError(f'cable_direction has {len(msg.cable_direction)} values, team needs {3 * team.m}')
    R = rot_from_quat_msg(msg.payload_orientation)
    return CableGeometry(n_W=np.array(msg.cable_direction, dtype=float).reshape(-1, 3),
                         rho=np.asarray(team.cable_lengths), b_W=team.payload.attachments_L @ R.T)


# ---------------------------------------------------------------------------------------------
# TensionVector
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Tensions:
    """Content of a TensionVector: t (m,), baseline (m,), t_min/t_max (m,) [N], status,
    residual, solver, solve_time_us, n_W (m, 3)."""

    t: Array
    baseline: Array
    t_min: Array
    t_max: Array
    status: int
    wrench_residual: float
    solver: str
    solve_time_us: float
    n_W: Array


def tension_vector_msg(tn: Tensions, header: Header, tick: int) -> TensionVector:
    return TensionVector(
        header=header, tick=int(tick), tension=float_list(tn.t), tension_baseline=float_list(tn.baseline),
        t_min=float_list(tn.t_min), t_max=float_list(tn.t_max), status=int(tn.status),
        wrench_residual=float(tn.wrench_residual), solver=str(tn.solver),
        solve_time_us=float(tn.solve_time_us), cable_direction=float_list(np.asarray(tn.n_W).reshape(-1)))


def tensions_from_msg(msg: TensionVector) -> Tensions:
    return Tensions(
        t=np.array(msg.tension, dtype=float), baseline=np.array(msg.tension_baseline, dtype=float),
        t_min=np.array(msg.t_min, dtype=float), t_max=np.array(msg.t_max, dtype=float),
        status=int(msg.status), wrench_residual=float(msg.wrench_residual), solver=msg.solver,
        solve_time_us=float(msg.solve_time_us),
        n_W=np.array(msg.cable_direction, dtype=float).reshape(-1, 3))


# ---------------------------------------------------------------------------------------------
# AnchorReference
# ---------------------------------------------------------------------------------------------
def anchor_reference_msg(uav_id: int, a_W: Sequence[float], v_W: Sequence[float], acc_W: Sequence[float],
                         n_W: Sequence[float], tension: float, status: int, header: Header,
                         tick: int, uav_state: Optional[BodyState] = None,
                         n_meas_W: Sequence[float] = (0.0, 0.0, 0.0),
                         tension_meas: float = 0.0) -> AnchorReference:
    """One UAV's setpoint; ``uav_state``/``n_meas_W``/``tension_meas`` are its measured state
    at the same tick (so the UAV controller needs no other message)."""
    return AnchorReference(header=header, tick=int(tick), uav_id=int(uav_id), position=point_msg(a_W),
                           velocity=vector3_msg(v_W), acceleration=vector3_msg(acc_W),
                           cable_direction=vector3_msg(n_W), tension=float(tension),
                           tension_status=int(status),
                           uav_state=uav_state if uav_state is not None else BodyState(),
                           cable_direction_measured=vector3_msg(n_meas_W),
                           tension_measured=float(tension_meas))


def anchor_setpoint_from_msg(msg: AnchorReference, yaw: float = 0.0) -> AnchorSetpoint:
    return AnchorSetpoint(a_W=vec(msg.position), v_W=vec(msg.velocity), acc_W=vec(msg.acceleration),
                          n_W=vec(msg.cable_direction), tension=float(msg.tension), yaw=float(yaw))


def anchor_setpoint_to_msg(uav_id: int, sp: AnchorSetpoint, status: int, header: Header,
                           tick: int) -> AnchorReference:
    return anchor_reference_msg(uav_id, sp.a_W, sp.v_W, sp.acc_W, sp.n_W, sp.tension, status, header, tick)


# ---------------------------------------------------------------------------------------------
# UavCommand
# ---------------------------------------------------------------------------------------------
def uav_command_attitude_msg(uav_id: int, cmd: ThrustAttitude, header: Header, tick: int) -> UavCommand:
    """ATTITUDE mode: thrust [N] + R_d (quaternion) + omega_d [rad/s, body]."""
    return UavCommand(header=header, tick=int(tick), uav_id=int(uav_id), mode=_ct.UavCommand.ATTITUDE,
                      thrust=float(cmd.thrust), attitude=quat_msg_from_rot(cmd.R_d),
                      angular_velocity=vector3_msg(cmd.omega_d_B), torque=vector3_msg((0.0, 0.0, 0.0)))


def uav_command_attitude_floats(uav_id: int, thrust: float, q_wxyz: Sequence[float], header: Header,
                                tick: int) -> UavCommand:
    """:func:`uav_command_attitude_msg` from floats: thrust [N], R_d as (w, x, y, z), omega_d = 0
    (what eq. (27) without jerk feed-forward gives)."""
    w, x, y, z = q_wxyz
    return UavCommand(header=header, tick=int(tick), uav_id=int(uav_id), mode=_ct.UavCommand.ATTITUDE,
                      thrust=float(thrust), attitude=Quaternion(x=x, y=y, z=z, w=w))


def uav_command_torque_msg(uav_id: int, cmd: ThrustAttitude, torque_B: Sequence[float], header: Header,
                           tick: int) -> UavCommand:
    """TORQUE mode: thrust [N] + body torque [N m]; R_d/omega_d are filled for the record."""
    msg = uav_command_attitude_msg(uav_id, cmd, header, tick)
    msg.mode = _ct.UavCommand.TORQUE
    msg.torque = vector3_msg(torque_B)
    return msg


@dataclass(frozen=True)
class UavCommandValues:
    """Content of a UavCommand: mode, thrust [N], R_d (3, 3), omega_d_B (3,), torque_B (3,)."""

    uav_id: int
    mode: int
    thrust: float
    R_d: Array
    omega_d_B: Array
    torque_B: Array


def uav_command_from_msg(msg: UavCommand) -> UavCommandValues:
    return UavCommandValues(uav_id=int(msg.uav_id), mode=int(msg.mode), thrust=float(msg.thrust),
                            R_d=rot_from_quat_msg(msg.attitude), omega_d_B=vec(msg.angular_velocity),
                            torque_B=vec(msg.torque))
