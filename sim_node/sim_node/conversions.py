"""Message <-> core conversions of the simulator node (the only place with ROS quaternions).

Core quaternions are ``[w, x, y, z]`` (docs/CONVENTIONS.md); ROS ``geometry_msgs/Quaternion``
is ``(x, y, z, w)``. The core keeps UAV angular velocity in the BODY frame (paper 1, eq. (21));
``BodyState.twist.angular`` is in the WORLD frame, so ``omega_W = R_WB omega_B`` here.

Command rows: one UAV's part of the core ``UavInputs`` as a :class:`UavRow` (mode, thrust [N],
R_d (3, 3), omega_d_B (3,) [rad/s, body], torque_B (3,) [N m, body]); :func:`stack_rows`
builds the ``UavInputs`` from m rows.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

import builtin_interfaces.msg as _builtin
import cable_transport_msgs.msg as _ct
import geometry_msgs.msg as _geo
from builtin_interfaces.msg import Time
from cable_transport.geometry import quat_to_rot, rot_to_quat, rots_to_quats
from cable_transport_msgs.msg import GroundCommand, UavCommand
import std_msgs.msg as _std
from cable_transport_ros.cdr import codec_for, fast_class
from cable_transport_ros.validate import FORCE_LIMIT_N, WORLD_FRAME

# The per-tick messages are built as light objects of the same fields (cable_transport_ros.cdr):
# about ten times cheaper than the generated classes; sim_node publishes them through
# cable_transport_ros.fastio.FastPublisher (standard types on the wire; ``.to_msg()`` converts).
BodyState = fast_class(_ct.BodyState)
SystemState = fast_class(_ct.SystemState)
UavCommandArray = fast_class(_ct.UavCommandArray)
FastUavCommand = fast_class(_ct.UavCommand)
Quaternion = fast_class(_geo.Quaternion)
Vector3 = fast_class(_geo.Vector3)
FastTime = fast_class(_builtin.Time)
Header = fast_class(_std.Header)
STATE_CODEC = codec_for(_ct.SystemState)

Array = NDArray[np.float64]

MODE_ATTITUDE = int(UavCommand.ATTITUDE)
MODE_TORQUE = int(UavCommand.TORQUE)
KNOWN_MODES = (MODE_ATTITUDE, MODE_TORQUE)

# Reasons a command is rejected (diagnostics key suffixes).
REJECT_NONFINITE = 'nonfinite'
REJECT_UNKNOWN_ID = 'unknown_id'
REJECT_UNKNOWN_MODE = 'unknown_mode'
REJECT_BAD_QUATERNION = 'bad_quaternion'
REJECT_TOPIC_MISMATCH = 'topic_mismatch'
REJECT_MALFORMED = 'malformed'  # bytes that do not decode as a UavCommand
REJECT_FRAME = 'frame'            # header.frame_id is not the world frame
REJECT_RANGE = 'range'            # thrust < 0 or beyond any vehicle's (validate.FORCE_LIMIT_N)
REJECT_TICK_STAMP = 'tick_stamp'  # the stamp is not the sim time of the command's tick
REJECT_FUTURE_TICK = 'future_tick'  # a tick the simulator has not published yet
REJECT_REASONS = (REJECT_NONFINITE, REJECT_UNKNOWN_ID, REJECT_UNKNOWN_MODE, REJECT_BAD_QUATERNION,
                  REJECT_TOPIC_MISMATCH, REJECT_MALFORMED, REJECT_FRAME, REJECT_RANGE,
                  REJECT_TICK_STAMP, REJECT_FUTURE_TICK)


# ------------------------------------------------------------------------------- quaternions
def quat_from_msg(q: Quaternion) -> Array:
    """ROS (x, y, z, w) -> core [w, x, y, z] (4,), not normalised."""
    return np.array([q.w, q.x, q.y, q.z], dtype=float)


def quat_to_msg(q_wxyz: Array) -> Quaternion:
    """Core [w, x, y, z] -> ROS (x, y, z, w)."""
    return Quaternion(x=float(q_wxyz[1]), y=float(q_wxyz[2]), z=float(q_wxyz[3]),
                      w=float(q_wxyz[0]))


def rot_to_msg(R: Array) -> Quaternion:
    """Rotation matrix (3, 3) -> ROS quaternion."""
    return quat_to_msg(rot_to_quat(np.asarray(R, dtype=float)))


def rot_from_msg(q: Quaternion) -> Array:
    """ROS quaternion -> rotation matrix (3, 3) (normalised)."""
    return quat_to_rot(quat_from_msg(q))


def vec_from_msg(v: Any) -> Array:
    """Point/Vector3 -> (3,)."""
    return np.array([v.x, v.y, v.z], dtype=float)


def _vec3(a: Array) -> Vector3:
    return Vector3(x=float(a[0]), y=float(a[1]), z=float(a[2]))


def stamp_from_seconds(t: float) -> Time:
    """Sim time [s] -> builtin_interfaces/Time (nanosecond-rounded)."""
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def fast_stamp_from_seconds(t: float) -> Any:
    """The same stamp as :func:`stamp_from_seconds`, as a light object (hot-path messages)."""
    st = stamp_from_seconds(t)
    return FastTime(sec=st.sec, nanosec=st.nanosec)


def seconds_from_stamp(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


# ------------------------------------------------------------------------------- state
def body_rows(p_W: Array, R_WB: Array, v_W: Array, omega_W: Array) -> Array:
    """BodyState rows (n, 19) in message field order (position, orientation x y z w, twist
    linear, angular [WORLD], accel = 0) of n bodies: p_W (n, 3), R_WB (n, 3, 3), v_W, omega_W
    (n, 3). One vectorised pass; the codec writes the rows without per-body objects."""
    n = len(p_W)
    rows = np.zeros((n, 19))
    q = rots_to_quats(R_WB)
    rows[:, 0:3] = p_W
    rows[:, 3:6] = q[:, 1:4]
    rows[:, 6] = q[:, 0]
    rows[:, 7:10] = v_W
    rows[:, 10:13] = omega_W
    return rows


def ground_body_rows(team: Any, state: Any) -> Array:
    """End-effector states (n_ground, 19) of the ground robots rigidly grasping the load
    (paper 2, eq. (1)): p_g = p + R_WL g_L, v_g = v + omega x (R_WL g_L), orientation R_WL."""
    if not team.ground:
        return np.zeros((0, 19))
    g_L = np.array([robot.grasp_L for robot in team.ground], dtype=float)
    r_W = g_L @ np.asarray(state.R_WL).T
    n = len(g_L)
    return body_rows(state.p_W + r_W, np.repeat(np.asarray(state.R_WL)[None], n, axis=0),
                     state.v_W + np.cross(state.omega_W, r_W), np.tile(state.omega_W, (n, 1)))


def _body_from_row(row: Array) -> BodyState:
    b = BodyState()
    (b.pose.position.x, b.pose.position.y, b.pose.position.z, b.pose.orientation.x,
     b.pose.orientation.y, b.pose.orientation.z, b.pose.orientation.w, b.twist.linear.x,
     b.twist.linear.y, b.twist.linear.z, b.twist.angular.x, b.twist.angular.y,
     b.twist.angular.z) = row[:13].tolist()
    return b


def system_state_bytes(team: Any, state: Any, tension: Array, taut: Sequence[bool],
                       residual: Array, tick: int, source: int, frame_id: str = 'world',
                       ground_wrench: Array | None = None) -> bytes:
    """Core SimState (+ cable tension [N] (m,), taut (m,), residual [m] (m,), grasp wrenches
    h_g (G, 6) [N, N m; world] of the last tick) -> the CDR bytes of a SystemState (the hot
    path of sim_node: no per-body message objects).

    ``header.stamp`` = ``state.t`` (sim time). UAV ``omega_B`` is rotated to the world frame.
    Tensions are clipped at 0 (a cable cannot push).
    """
    R_WB = np.asarray(state.R_WB, dtype=float).reshape(-1, 3, 3)
    omega_W = np.einsum('nij,nj->ni', R_WB, np.asarray(state.omega_B, dtype=float).reshape(-1, 3))
    # payload and UAVs in one pass: row 0 is the payload
    rows = body_rows(np.vstack([state.p_W, np.reshape(state.a_W, (-1, 3))]),
                     np.concatenate([np.asarray(state.R_WL, dtype=float)[None], R_WB]),
                     np.vstack([state.v_W, np.reshape(state.v_uav_W, (-1, 3))]),
                     np.vstack([state.omega_W, omega_W]))
    msg = SystemState(
        header=Header(stamp=fast_stamp_from_seconds(float(state.t)), frame_id=frame_id),
        tick=int(tick), source=int(source), payload=_body_from_row(rows[0]), uavs=rows[1:],
        ground=ground_body_rows(team, state),
        cable_tension=np.maximum(np.asarray(tension, dtype=float), 0.0),
        cable_taut=[bool(x) for x in taut], cable_residual=np.asarray(residual, dtype=float),
        ground_wrench=(np.zeros((len(team.ground), 6)) if ground_wrench is None
                       else np.asarray(ground_wrench, dtype=float).reshape(-1, 6)))
    return STATE_CODEC.encode(msg)


def system_state_msg(team: Any, state: Any, tension: Array, taut: Sequence[bool],
                     residual: Array, tick: int, source: int,
                     frame_id: str = 'world', ground_wrench: Array | None = None) -> SystemState:
    """:func:`system_state_bytes` decoded: the message sim_node publishes, as an object."""
    return STATE_CODEC.decode(system_state_bytes(team, state, tension, taut, residual, tick,
                                                 source, frame_id, ground_wrench))


def system_state_arrays(msg: SystemState) -> dict[str, Array]:
    """SystemState -> arrays (for tests and tools): p_W, R_WL, v_W, omega_W, a_W (m,3),
    R_WB (m,3,3), v_uav_W (m,3), omega_uav_W (m,3), tension, taut, residual (m,)."""
    return {
        'p_W': vec_from_msg(msg.payload.pose.position),
        'R_WL': rot_from_msg(msg.payload.pose.orientation),
        'v_W': vec_from_msg(msg.payload.twist.linear),
        'omega_W': vec_from_msg(msg.payload.twist.angular),
        'a_W': np.array([vec_from_msg(b.pose.position) for b in msg.uavs]).reshape(-1, 3),
        'R_WB': np.array([rot_from_msg(b.pose.orientation) for b in msg.uavs]).reshape(-1, 3, 3),
        'v_uav_W': np.array([vec_from_msg(b.twist.linear) for b in msg.uavs]).reshape(-1, 3),
        'omega_uav_W': np.array([vec_from_msg(b.twist.angular) for b in msg.uavs]).reshape(-1, 3),
        'tension': np.array(msg.cable_tension, dtype=float),
        'taut': np.array(msg.cable_taut, dtype=bool),
        'residual': np.array(msg.cable_residual, dtype=float),
    }


# ------------------------------------------------------------------------------- commands
@dataclass(frozen=True)
class UavRow:
    """One UAV's inputs: mode (0 attitude, 1 torque), thrust [N], R_d (3, 3),
    omega_d_B (3,) [rad/s, body], torque_B (3,) [N m, body]."""

    mode: int
    thrust: float
    R_d: Array
    omega_d_B: Array
    torque_B: Array


def command_is_valid(cmd: UavCommand, m: int, topic_id: int | None = None,
                     tick_now: int | None = None, period_s: float = 0.0) -> tuple[bool, str]:
    """(ok, reason): rejects NaN/inf anywhere, uav_id >= m, uav_id != ``topic_id`` (the i of
    the /uav{i}/command topic it came on, if given), unknown mode, zero quaternion, a frame
    other than the world's, thrust outside [0, FORCE_LIMIT_N], and (when given) a tick after
    ``tick_now`` (the newest published) or a stamp that is not the sim time of its tick
    (k * ``period_s``, within half a period). Every check runs before the command can count
    for its tick: a rejected message must not complete (or block) a lockstep join.

    ``reason`` is one of ``REJECT_REASONS`` ('' when ok). A rejected command must never
    reach the physics.
    """
    q = cmd.attitude
    values = (cmd.thrust, q.x, q.y, q.z, q.w, cmd.angular_velocity.x, cmd.angular_velocity.y,
              cmd.angular_velocity.z, cmd.torque.x, cmd.torque.y, cmd.torque.z)
    if not all(math.isfinite(v) for v in values):
        return False, REJECT_NONFINITE
    if cmd.uav_id >= m:
        return False, REJECT_UNKNOWN_ID
    if topic_id is not None and cmd.uav_id != topic_id:
        return False, REJECT_TOPIC_MISMATCH
    if cmd.mode not in KNOWN_MODES:
        return False, REJECT_UNKNOWN_MODE
    if cmd.mode == MODE_ATTITUDE and (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w) < 1e-12:
        return False, REJECT_BAD_QUATERNION
    if cmd.header.frame_id != WORLD_FRAME:
        return False, REJECT_FRAME
    if not 0.0 <= cmd.thrust <= FORCE_LIMIT_N:
        return False, REJECT_RANGE
    if tick_now is not None and cmd.tick > tick_now:
        return False, REJECT_FUTURE_TICK
    if period_s > 0.0:
        stamp = cmd.header.stamp.sec + 1e-9 * cmd.header.stamp.nanosec
        if abs(stamp / period_s - cmd.tick) > 0.5:
            return False, REJECT_TICK_STAMP
    return True, ''


def row_from_command(cmd: UavCommand) -> UavRow:
    """Validated UavCommand -> UavRow (attitude quaternion normalised; a TORQUE command's
    attitude is ignored and may be zero)."""
    q = cmd.attitude
    n2 = q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z
    R_d = _rot_of_quat(q.w, q.x, q.y, q.z, n2) if n2 > 1e-12 else np.eye(3)
    w, t = cmd.angular_velocity, cmd.torque
    return UavRow(mode=int(cmd.mode), thrust=float(cmd.thrust), R_d=R_d,
                  omega_d_B=np.array((w.x, w.y, w.z)), torque_B=np.array((t.x, t.y, t.z)))


def _rot_of_quat(w: float, x: float, y: float, z: float, n2: float) -> Array:
    """geometry.quat_to_rot on Python floats (one numpy call: the per-command hot path)."""
    s = 2.0 / n2
    return np.array([[1.0 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
                     [s * (x * y + z * w), 1.0 - s * (x * x + z * z), s * (y * z - x * w)],
                     [s * (x * z - y * w), s * (y * z + x * w), 1.0 - s * (x * x + y * y)]])


def command_from_row(row: UavRow, uav_id: int, tick: int, t: float) -> UavCommand:
    """UavRow -> UavCommand (for tests and scripted drivers)."""
    cmd = FastUavCommand()
    cmd.header.stamp = fast_stamp_from_seconds(t)
    cmd.header.frame_id = 'world'
    cmd.tick = int(tick)
    cmd.uav_id = int(uav_id)
    cmd.mode = int(row.mode)
    cmd.thrust = float(row.thrust)
    cmd.attitude = rot_to_msg(row.R_d)
    cmd.angular_velocity = _vec3(row.omega_d_B)
    cmd.torque = _vec3(row.torque_B)
    return cmd


def applied_commands_msg(rows: Sequence[UavRow], last: Sequence[UavCommand | None],
                         stale: Sequence[int], tick: int, t: float,
                         latency_s: float) -> UavCommandArray:
    """The commands applied for one tick (``/sim/applied_commands``): a UAV's last valid
    message while it is not stale, else its applied row (hover before the first command, the
    safe default once stale) written as a command; ``fresh`` = the message is for ``tick``."""
    out = UavCommandArray()
    out.header.stamp = fast_stamp_from_seconds(t)
    out.header.frame_id = 'world'
    out.tick = int(tick)
    out.commands = [last[i] if last[i] is not None and i not in stale
                    else command_from_row(r, i, tick, t) for i, r in enumerate(rows)]
    out.fresh = [last[i] is not None and i not in stale and int(last[i].tick) == int(tick)
                 for i in range(len(rows))]
    out.latency_s = float(latency_s)
    return out


def rows_from_inputs(inputs: Any) -> list[UavRow]:
    """Core UavInputs -> m rows."""
    return [UavRow(mode=int(inputs.mode[i]), thrust=float(inputs.thrust[i]),
                   R_d=np.array(inputs.R_d[i], dtype=float),
                   omega_d_B=np.array(inputs.omega_d_B[i], dtype=float),
                   torque_B=np.array(inputs.torque_B[i], dtype=float))
            for i in range(len(inputs.thrust))]


def stack_rows(rows: Sequence[UavRow]) -> Any:
    """m rows -> core ``sim.UavInputs``."""
    from cable_transport.sim import UavInputs

    return UavInputs(mode=np.array([r.mode for r in rows], dtype=int),
                     thrust=np.array([r.thrust for r in rows], dtype=float),
                     R_d=np.array([r.R_d for r in rows], dtype=float).reshape(-1, 3, 3),
                     omega_d_B=np.array([r.omega_d_B for r in rows], dtype=float).reshape(-1, 3),
                     torque_B=np.array([r.torque_B for r in rows], dtype=float).reshape(-1, 3))


def ground_wrench_from_command(cmd: GroundCommand, n_ground: int) -> tuple[Array | None, str]:
    """GroundCommand -> (wrench (6,) [N, N m; world] or None, reject reason)."""
    w = np.array([cmd.wrench.force.x, cmd.wrench.force.y, cmd.wrench.force.z,
                  cmd.wrench.torque.x, cmd.wrench.torque.y, cmd.wrench.torque.z], dtype=float)
    if not np.all(np.isfinite(w)):
        return None, REJECT_NONFINITE
    if cmd.robot_id >= n_ground:
        return None, REJECT_UNKNOWN_ID
    return w, ''
