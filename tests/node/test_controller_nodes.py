"""Controller nodes in-process (private rclpy Context, one SingleThreadedExecutor).

Each node is driven from a test node at the default team's hover configuration: payload at
team.initial, UAVs at the initial anchors, reference = the current pose at rest.
"""
from __future__ import annotations

import sys
from typing import Any, Callable, Iterator

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from cable_transport.control.tension import distribute_clarabel, distribute_pinv  # noqa: E402
from cable_transport.kinematics import wrench_matrix  # noqa: E402
from cable_transport.model import default_team  # noqa: E402
from cable_transport_msgs.msg import (AnchorReference, AnchorReferenceArray, InternalMotion, PayloadReference, SystemState, TaskSpaceCommand,  # noqa: E402
                                      TensionVector, UavCommand)
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from cable_transport_ros.cdr import fast_class  # noqa: E402
from cable_transport_ros.fastio import fast_publisher  # noqa: E402

from controller_node import conversions as cv  # noqa: E402
from controller_node.anchor_reference_node import AnchorReferenceNode  # noqa: E402
from controller_node.common import QOS_CONTROL, QOS_LATCHED, QOS_SENSOR, diagnostics_values  # noqa: E402
from controller_node.container import make_controller_nodes  # noqa: E402
from controller_node.task_space_node import TaskSpaceControllerNode  # noqa: E402
from controller_node.tension_node import TensionDistributorNode  # noqa: E402
from controller_node.uav_controller_node import UavControllerNode  # noqa: E402
from helpers import private_context, spin_until  # noqa: E402

pytestmark = pytest.mark.node

TEAM = default_team()
G = TEAM.gravity
HOVER_WRENCH = np.array([0.0, 0.0, TEAM.payload.mass * G, 0.0, 0.0, 0.0])
FAST = [Parameter('diagnostics_period_s', value=0.1)]


def _static_tensions() -> tuple[np.ndarray, np.ndarray]:
    b_W = TEAM.payload.attachments_L @ TEAM.initial.R_WL.T
    W = wrench_matrix(TEAM.initial.n_W, b_W)
    lo, hi = TEAM.bounds.t_min, TEAM.bounds.t_max
    return distribute_clarabel(W, HOVER_WRENCH, lo, hi).t, distribute_pinv(W, HOVER_WRENCH, lo, hi).t


T_STATIC, T_PINV = _static_tensions()


def _hover_attitude(i: int) -> np.ndarray:
    """Equilibrium attitude of UAV i: body z along m g e3 + n t (yaw 0)."""
    b3 = TEAM.uavs[i].mass * G * np.array([0.0, 0.0, 1.0]) + TEAM.initial.n_W[i] * T_STATIC[i]
    b3 /= np.linalg.norm(b3)
    b2 = np.cross(b3, [1.0, 0.0, 0.0])
    b2 /= np.linalg.norm(b2)
    return np.column_stack([np.cross(b2, b3), b2, b3])


def header(t: float) -> Header:
    return cv.Header(frame_id='world', stamp=cv.s_to_stamp(t))


def hover_state(tick: int, t: float) -> SystemState:
    msg = fast_class(SystemState)(header=header(t), tick=tick, source=SystemState.MEASURED)
    msg.payload = cv.body_to_msg(TEAM.initial.p_W, TEAM.initial.R_WL)
    msg.uavs = [cv.body_to_msg(a, _hover_attitude(i)) for i, a in enumerate(TEAM.initial_anchors_W())]
    msg.cable_tension = [float(x) for x in T_STATIC]
    msg.cable_taut = [True] * TEAM.m
    msg.cable_residual = [0.0] * TEAM.m
    return msg


def hover_reference(tick: int, t: float) -> PayloadReference:
    return cv.payload_reference_to_msg(cv.reference_at_state(cv.payload_state_from_msg(hover_state(0, t))),
                                       header(t), tick)


class Harness:
    """Test node + nodes under test on one executor; records every message it subscribes to."""

    def __init__(self, ctx: Any) -> None:
        self.ctx = ctx
        self.executor = SingleThreadedExecutor(context=ctx)
        self.node = rclpy.create_node('controller_test', context=ctx)
        self.executor.add_node(self.node)
        self.got: dict[str, list[Any]] = {}
        self._pubs: dict[str, Any] = {}

    def add(self, *nodes: Any) -> None:
        for n in nodes:
            self.executor.add_node(n)

    def listen(self, topic: str, cls: type, qos=QOS_CONTROL) -> list[Any]:
        box = self.got.setdefault(topic, [])
        self.node.create_subscription(cls, topic, box.append, qos)
        return box

    def pub(self, topic: str, cls: type, qos=QOS_CONTROL) -> Any:
        if topic not in self._pubs:
            self._pubs[topic] = fast_publisher(self.node, cls, topic, qos)  # fast or rclpy msgs
        return self._pubs[topic]

    def until(self, pred: Callable[[], bool], timeout: float = 10.0) -> bool:
        return spin_until(self.executor, pred, timeout)

    def connected(self, topics_out: list[str], topics_in: list[str], timeout: float = 10.0) -> None:
        """Wait until our publishers and subscriptions are matched (volatile QoS loses early messages)."""
        ok = self.until(lambda: all(self._pubs[t].get_subscription_count() > 0 for t in topics_out)
                        and all(self.node.count_publishers(t) > 0 for t in topics_in), timeout)
        assert ok, 'graph did not connect'
        self.until(lambda: False, 0.2)  # let the remote side see the match too (bounded spin, no sleep)

    def close(self) -> None:
        for n in list(self.executor.get_nodes()):
            self.executor.remove_node(n)
            n.destroy_node()
        self.executor.shutdown()


@pytest.fixture
def h() -> Iterator[Harness]:
    with private_context() as ctx:
        harness = Harness(ctx)
        try:
            yield harness
        finally:
            harness.close()


def last_diag(box: list[DiagnosticArray]) -> dict[str, str]:
    return diagnostics_values(box[-1]) if box else {}


# ------------------------------------------------------------------------------------------------
def test_task_space_hover_wrench_and_nan_rejection(h: Harness):
    node = TaskSpaceControllerNode(context=h.ctx, parameter_overrides=FAST)
    h.add(node)
    out = h.listen('/task_space/command', TaskSpaceCommand)
    diag = h.listen('/task_space_controller/diagnostics', DiagnosticArray, QOS_SENSOR)
    ps, pr = h.pub('/sim/state', SystemState), h.pub('/payload/reference', PayloadReference)
    h.connected(['/sim/state', '/payload/reference'], ['/task_space/command'])
    pr.publish(hover_reference(4, 0.99))  # one tick stale: extrapolated (at rest: unchanged)
    h.until(lambda: node._refs.ref is not None, 5.0)
    ps.publish(hover_state(5, 1.0))
    assert h.until(lambda: len(out) >= 1)
    cmd = out[0]
    assert cmd.tick == 5 and cv.stamp_to_s(cmd.header.stamp) == pytest.approx(1.0)
    assert np.allclose(cv.wrench_from_msg(cmd.wrench), HOVER_WRENCH, atol=1e-9)
    assert np.allclose(cmd.pose_error, 0.0, atol=1e-12)
    assert cv.stamp_to_s(cmd.reference_stamp) == pytest.approx(0.99)  # the reference it followed
    bad = hover_state(6, 1.01)
    bad.payload.twist.linear.x = float('nan')
    ps.publish(bad)
    assert h.until(lambda: last_diag(diag).get('rejected_nonfinite') == '1')
    ps.publish(hover_state(7, 1.02))
    assert h.until(lambda: len(out) >= 2)
    assert [c.tick for c in out] == [5, 7]  # nothing published for the NaN tick
    # bytes that are not a SystemState (truncated CDR) are rejected and counted, not decoded
    invalid_before = node.health.counters.rejected_invalid
    ps.publish(b'\x00\x01\x00\x00' + b'\x05' * 21)
    assert h.until(lambda: node.health.counters.rejected_invalid == invalid_before + 1)
    ps.publish(hover_state(8, 1.03))
    assert h.until(lambda: len(out) >= 3)
    assert [c.tick for c in out] == [5, 7, 8]


def test_task_space_stale_reference_holds_pose(h: Harness):
    node = TaskSpaceControllerNode(context=h.ctx, parameter_overrides=[Parameter('reference_timeout_s', value=0.1)])
    h.add(node)
    out = h.listen('/task_space/command', TaskSpaceCommand)
    ps, pr = h.pub('/sim/state', SystemState), h.pub('/payload/reference', PayloadReference)
    h.connected(['/sim/state', '/payload/reference'], ['/task_space/command'])
    ref = hover_reference(0, 1.0)
    ref.twist.linear.x = 1.0  # moving reference, then it stops arriving
    pr.publish(ref)
    h.until(lambda: node._refs.ref is not None, 5.0)
    ps.publish(hover_state(1, 1.05))  # fresh: extrapolated 5 cm ahead, velocity error 1 m/s
    ps.publish(hover_state(2, 2.0))   # stale since 1.1 s: braking at 0.5 m/s^2 from 1 m/s
    ps.publish(hover_state(3, 4.0))   # at rest since 3.1 s, 1 m past the stale point
    assert h.until(lambda: len(out) >= 3)
    assert out[0].pose_error[0] == pytest.approx(0.05) and out[0].twist_error[0] == pytest.approx(1.0)
    tau = 0.9  # s since it went stale (stamp + timeout)
    assert out[1].twist_error[0] == pytest.approx(1.0 - 0.5 * tau)
    assert out[1].pose_error[0] == pytest.approx(0.1 + tau - 0.25 * tau * tau)
    assert out[2].twist_error[0] == pytest.approx(0.0)
    assert out[2].pose_error[0] == pytest.approx(0.1 + 1.0)  # then held at rest
    assert node.health.counters.extra['reference_stale_ticks'] == 2


def test_tension_distributor_static_solution_and_infeasible(h: Harness):
    node = TensionDistributorNode(context=h.ctx, parameter_overrides=FAST)
    h.add(node)
    out = h.listen('/tensions', TensionVector)
    pw = h.pub('/task_space/command', TaskSpaceCommand)
    h.connected(['/task_space/command'], ['/tensions'])
    assert h.node.count_subscribers('/sim/state') == 0  # the geometry comes with the wrench

    def wrench_cmd(tick: int, w: np.ndarray) -> TaskSpaceCommand:
        return cv.TaskSpaceCommand(header=header(0.01 * tick), tick=tick, wrench=cv.wrench_msg(w),
                                payload_orientation=cv.quat_msg_from_rot(TEAM.initial.R_WL),
                                cable_direction=cv.float_list(TEAM.initial.n_W.reshape(-1)))

    pw.publish(wrench_cmd(3, HOVER_WRENCH))
    assert h.until(lambda: len(out) >= 1)
    tv = out[0]
    t = np.array(tv.tension)
    assert tv.tick == 3 and tv.status == TensionVector.OPTIMAL and tv.solver
    assert np.all(t >= TEAM.bounds.t_min - 1e-9) and np.all(t <= TEAM.bounds.t_max + 1e-9)
    assert np.allclose(t, T_STATIC, atol=1e-6)
    assert np.allclose(tv.tension_baseline, T_PINV, atol=1e-9)
    assert tv.wrench_residual < 1e-6 and tv.solve_time_us > 0.0
    assert np.allclose(np.array(tv.cable_direction).reshape(-1, 3), TEAM.initial.n_W, atol=1e-12)
    # run-time solver switch, then an infeasible wrench (far beyond 8 x 10 N): a status, no crash
    assert node.set_parameters([Parameter('solver', value='clarabel')])[0].successful
    assert not node.set_parameters([Parameter('solver', value='magic')])[0].successful
    pw.publish(wrench_cmd(4, 10 * HOVER_WRENCH))
    assert h.until(lambda: len(out) >= 2)
    assert out[1].status == TensionVector.INFEASIBLE_CLOSEST and out[1].solver.startswith('clarabel')
    assert np.all(np.array(out[1].tension) <= TEAM.bounds.t_max + 1e-6)
    # an old tick arriving late is dropped and counted
    pw.publish(wrench_cmd(2, HOVER_WRENCH))
    assert h.until(lambda: node.health.counters.dropped_stale_ticks == 1, 5.0)


def test_commands_name_the_reference_they_followed(h: Harness):
    """Before the first reference a controller holds the measured payload, then it follows the
    newest reference: the task-space command and the anchor-reference bundle say which (stamp 0:
    none yet). ct_regress needs it: in a run a reference can reach the recorder before a state
    and a controller after it (CI failed so: the first reference, one tick apart)."""
    ts = TaskSpaceControllerNode(context=h.ctx, parameter_overrides=FAST)
    ar = AnchorReferenceNode(context=h.ctx, parameter_overrides=FAST)
    h.add(ts)
    h.add(ar)
    cmds = h.listen('/task_space/command', TaskSpaceCommand)
    bundles = h.listen('/anchor_references', AnchorReferenceArray)
    ps, pt = h.pub('/sim/state', SystemState), h.pub('/tensions', TensionVector)
    pr = h.pub('/payload/reference', PayloadReference)
    h.connected(['/sim/state', '/tensions', '/payload/reference'], ['/task_space/command', '/anchor_references'])
    tn = cv.Tensions(t=T_STATIC, baseline=T_PINV, t_min=TEAM.bounds.t_min, t_max=TEAM.bounds.t_max, status=0,
                     wrench_residual=0.0, solver='fast', solve_time_us=1.0, n_W=TEAM.initial.n_W)
    for k in range(3):
        if k == 1:
            pr.publish(hover_reference(1, 0.005))
            assert h.until(lambda: ts._refs.ref is not None and ar._refs.ref is not None, 5.0)
        ps.publish(hover_state(k, 0.01 * k))
        pt.publish(cv.tension_vector_msg(tn, header(0.01 * k), k))
        assert h.until(lambda: len(cmds) > k and len(bundles) > k)
    want = [0.0, 0.005, 0.005]
    assert [cv.stamp_to_s(c.reference_stamp) for c in cmds] == pytest.approx(want)
    assert [cv.stamp_to_s(b.reference_stamp) for b in bundles] == pytest.approx(want)
    assert [b.tick for b in bundles] == [0, 1, 2]


def test_anchors_follow_the_task_space_controllers_reference_when_theirs_differs(h: Harness):
    """Issue 14: after a teleop restart the anchor-reference node matched the new publisher
    0.4 s after the task-space controller: its anchors followed the old, braked reference
    while the wrench followed the new one, then jumped 2.4 cm (slack cables, 150 mm). The
    task-space command carries the reference it followed; when it is not the node's own, the
    node redoes the tick with it (counted)."""
    from cable_transport.control.task_space import TaskSpaceOutput

    node = AnchorReferenceNode(context=h.ctx, parameter_overrides=FAST)
    h.add(node)
    bundles = h.listen('/anchor_references', AnchorReferenceArray)
    ps, pt = h.pub('/sim/state', SystemState), h.pub('/tensions', TensionVector)
    pc = h.pub('/task_space/command', TaskSpaceCommand)
    h.connected(['/sim/state', '/tensions', '/task_space/command'], ['/anchor_references'])
    tn = cv.Tensions(t=T_STATIC, baseline=T_PINV, t_min=TEAM.bounds.t_min, t_max=TEAM.bounds.t_max, status=0,
                     wrench_residual=0.0, solver='fast', solve_time_us=1.0, n_W=TEAM.initial.n_W)
    moving = cv.reference_at_state(cv.payload_state_from_msg(hover_state(0, 0.0)))
    moving = type(moving)(p_W=moving.p_W, R_WL=moving.R_WL, v_W=np.array([0.3, 0.0, 0.0]),
                          omega_W=np.zeros(3), a_W=np.zeros(3), omegadot_W=np.zeros(3))
    out = TaskSpaceOutput(wrench_W=HOVER_WRENCH, pose_error=np.zeros(6), twist_error=np.zeros(6))
    for k in range(3):
        ps.publish(hover_state(k, 0.01 * k))
        if k:   # tick 0: no command, the node's own (the measured payload at rest)
            pc.publish(cv.task_space_command_msg(out, header(0.01 * k), k, TEAM.initial.R_WL, TEAM.initial.n_W,
                                                 0.005 if k == 1 else None, moving if k == 1 else None))
            assert h.until(lambda: k in node._commands or len(bundles) > k, 5.0)
        pt.publish(cv.tension_vector_msg(tn, header(0.01 * k), k))
        assert h.until(lambda: len(bundles) > k)
    v = [cv.vec(b.anchors[0].velocity) for b in bundles]
    assert np.allclose(v[0], 0.0) and np.allclose(v[1], [0.3, 0.0, 0.0], atol=1e-9)
    assert [cv.stamp_to_s(b.reference_stamp) for b in bundles] == pytest.approx([0.0, 0.005, 0.0])
    # tick 2: the command followed none yet (stamp 0), the node neither: the same, not redone
    assert node.health.counters.extra['reference_from_task_space'] == 1


def test_anchor_reference_at_current_anchors(h: Harness):
    node = AnchorReferenceNode(context=h.ctx, parameter_overrides=FAST)
    h.add(node)
    boxes = [h.listen(f'/uav{i}/anchor_reference', AnchorReference) for i in range(TEAM.m)]
    ps, pt = h.pub('/sim/state', SystemState), h.pub('/tensions', TensionVector)
    pr = h.pub('/payload/reference', PayloadReference)
    h.connected(['/sim/state', '/tensions', '/payload/reference'], ['/uav0/anchor_reference'])
    ps.publish(hover_state(0, 0.0))
    assert h.until(lambda: node.formation is not None)
    pr.publish(hover_reference(0, 0.0))
    h.until(lambda: node._refs.ref is not None, 5.0)
    tn = cv.Tensions(t=T_STATIC, baseline=T_PINV, t_min=TEAM.bounds.t_min, t_max=TEAM.bounds.t_max, status=0,
                     wrench_residual=0.0, solver='fast', solve_time_us=1.0, n_W=TEAM.initial.n_W)
    for k in (0, 1):  # tensions k are joined with state k (tick 0's state is already in)
        if k:
            ps.publish(hover_state(k, 0.01 * k))
        pt.publish(cv.tension_vector_msg(tn, header(0.01 * k), k))
    assert h.until(lambda: all(len(b) >= 2 for b in boxes))
    anchors = TEAM.initial_anchors_W()
    for i, b in enumerate(boxes):
        for msg in b[:2]:
            assert msg.uav_id == i and msg.tension == pytest.approx(T_STATIC[i])
            assert np.allclose(cv.vec(msg.position), anchors[i], atol=1e-12)
            assert np.allclose(cv.vec(msg.velocity), 0.0) and np.allclose(cv.vec(msg.acceleration), 0.0)
            assert np.allclose(cv.vec(msg.cable_direction), TEAM.initial.n_W[i], atol=1e-12)
            # the UAV's measured state of the same tick travels with its setpoint
            assert np.allclose(cv.vec(msg.uav_state.pose.position), anchors[i], atol=1e-9)
            assert np.allclose(cv.vec(msg.cable_direction_measured), TEAM.initial.n_W[i], atol=1e-9)
        assert [m.tick for m in b[:2]] == [0, 1]
    # shrink mode at run time: the formation moves toward e3 over the next tick
    assert node.set_parameters([Parameter('internal_motion_mode', value='shrink_bloom'),
                                Parameter('alpha', value=0.5)])[0].successful
    pt.publish(cv.tension_vector_msg(tn, header(0.1), 2))
    ps.publish(hover_state(2, 0.1))  # state after tensions: the join waits for both
    assert h.until(lambda: len(boxes[0]) >= 3)
    assert boxes[0][2].cable_direction.z > TEAM.initial.n_W[0, 2]
    assert np.linalg.norm(cv.vec(boxes[0][2].velocity)) > 0.0
    # the latched /internal_motion topic overrides; an unknown mode is rejected
    pim = h.pub('/internal_motion', InternalMotion, QOS_LATCHED)
    pim.publish(fast_class(InternalMotion)(header=header(0.1), mode=7, alpha=0.0))
    assert h.until(lambda: node.health.counters.rejected_invalid == 1)
    pim.publish(fast_class(InternalMotion)(header=header(0.1), mode=InternalMotion.FIXED_WORLD, alpha=0.0))
    assert h.until(lambda: node.mode == InternalMotion.FIXED_WORLD)
    # an alpha beyond the parameter's range is refused whole: its mode must not take over either
    # (the fault suite's alpha = 1e9 with mode 0 reset the pilot's selection every tick)
    pim.publish(fast_class(InternalMotion)(header=header(0.1), mode=InternalMotion.RIGID_WITH_PAYLOAD, alpha=1e9))
    assert h.until(lambda: node.health.counters.rejected_invalid == 2)
    assert node.mode == InternalMotion.FIXED_WORLD and node.alpha_cmd == 0.0


def _anchor_ref(i: int, tick: int, t: float) -> AnchorReference:
    return cv.anchor_reference_msg(i, TEAM.initial_anchors_W()[i], np.zeros(3), np.zeros(3), TEAM.initial.n_W[i],
                                   T_STATIC[i], 0, header(t), tick, hover_state(tick, t).uavs[i],
                                   TEAM.initial.n_W[i], T_STATIC[i])


def test_uav_controller_state_from_setpoint(h: Harness):
    i = 5
    node = UavControllerNode(context=h.ctx, parameter_overrides=FAST + [Parameter('uav_id', value=i)])
    h.add(node)
    out = h.listen(f'/uav{i}/command', UavCommand)
    pa = h.pub(f'/uav{i}/anchor_reference', AnchorReference)
    h.connected([f'/uav{i}/anchor_reference'], [f'/uav{i}/command'])
    assert h.node.count_subscribers('/sim/state') == 0  # one message per tick
    pa.publish(_anchor_ref(i, 0, 0.0))
    assert h.until(lambda: len(out) >= 1)
    expected = np.linalg.norm(TEAM.uavs[i].mass * G * np.array([0, 0, 1.0]) + TEAM.initial.n_W[i] * T_STATIC[i])
    assert out[0].tick == 0 and out[0].thrust == pytest.approx(expected, rel=1e-9)
    bad = _anchor_ref(i, 1, 0.01)
    bad.uav_state.pose.position.z = float('inf')
    pa.publish(bad)
    pa.publish(_anchor_ref(i, 2, 0.02))
    assert h.until(lambda: len(out) >= 2)
    assert [c.tick for c in out] == [0, 2] and node.health.counters.rejected_nonfinite == 1
    # off hover (random state, attitude, setpoint, tension): the node's float path gives what
    # the core's position_control (27) gives for the same converted inputs
    from cable_transport.control.uav import position_control
    from cable_transport.geometry import rot_to_quat, so3_exp

    rng = np.random.default_rng(7)
    refs = []
    for k in range(3, 9):
        ref = _anchor_ref(i, k, 0.01 * k)
        ref.uav_state = cv.body_to_msg(rng.normal(size=3), so3_exp(rng.normal(size=3)), rng.normal(size=3),
                                       rng.normal(size=3))
        ref.position, ref.velocity = cv.point_msg(rng.normal(size=3)), cv.vector3_msg(rng.normal(size=3))
        ref.acceleration = cv.vector3_msg(rng.normal(size=3))
        n = rng.normal(size=3)
        ref.cable_direction, ref.tension = cv.vector3_msg(n / np.linalg.norm(n)), float(rng.uniform(0.5, 10))
        refs.append(ref)
        pa.publish(ref)
    assert h.until(lambda: len(out) >= 2 + len(refs))
    for ref, cmd in zip(refs, out[2:]):
        want = position_control(TEAM.uavs[i], TEAM.gains, cv.uav_state_from_body(ref.uav_state),
                                cv.anchor_setpoint_from_msg(ref), G)
        q = cmd.attitude
        assert cmd.tick == ref.tick and cmd.mode == UavCommand.ATTITUDE
        assert cmd.thrust == pytest.approx(want.thrust, rel=1e-12, abs=1e-12)
        assert np.allclose([q.w, q.x, q.y, q.z], rot_to_quat(want.R_d), atol=1e-12)
        assert cv.vec(cmd.angular_velocity).tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize('mode', ['attitude', 'torque'])
def test_uav_controller_hover_thrust_and_stale_hover(h: Harness, mode: str):
    i = 3
    node = UavControllerNode(context=h.ctx, namespace='uav3', parameter_overrides=FAST + [
        Parameter('uav_id', value=i), Parameter('vehicle_mode', value=mode),
        Parameter('state_source', value='system_state')])
    h.add(node)
    out = h.listen(f'/uav{i}/command', UavCommand)
    diag = h.listen('/uav3/uav_controller/diagnostics', DiagnosticArray, QOS_SENSOR)
    ps, pa = h.pub('/sim/state', SystemState), h.pub(f'/uav{i}/anchor_reference', AnchorReference)
    h.connected(['/sim/state', f'/uav{i}/anchor_reference'], [f'/uav{i}/command'])
    ps.publish(hover_state(0, 0.0))
    pa.publish(_anchor_ref(i, 0, 0.0))
    assert h.until(lambda: len(out) >= 1)
    c = out[0]
    expected = np.linalg.norm(TEAM.uavs[i].mass * G * np.array([0, 0, 1.0]) + TEAM.initial.n_W[i] * T_STATIC[i])
    assert c.tick == 0 and c.uav_id == i and c.thrust == pytest.approx(expected, rel=1e-9)
    assert c.mode == (UavCommand.ATTITUDE if mode == 'attitude' else UavCommand.TORQUE)
    R_d = cv.rot_from_quat_msg(c.attitude)
    f_dir = (TEAM.uavs[i].mass * G * np.array([0, 0, 1.0]) + TEAM.initial.n_W[i] * T_STATIC[i]) / expected
    assert np.allclose(R_d[:, 2], f_dir, atol=1e-9)
    if mode == 'torque':  # at the equilibrium attitude at rest: no torque
        assert np.allclose(cv.vec(c.torque), 0.0, atol=1e-9)
    # NaN setpoint: rejected, counted, nothing published
    bad = _anchor_ref(i, 1, 0.01)
    bad.tension = float('nan')
    pa.publish(bad)
    assert h.until(lambda: last_diag(diag).get('rejected_nonfinite') == '1')
    # no setpoint for > setpoint_timeout_s of sim time: hover in place for the state's tick
    ps.publish(hover_state(30, 0.3))
    assert h.until(lambda: len(out) >= 2)
    assert out[1].tick == 30 and out[1].thrust == pytest.approx(expected, rel=1e-9)
    assert node.health.counters.extra['hover_ticks'] == 1
    pa.publish(_anchor_ref(i, 30, 0.3))  # late setpoint for a served tick: ignored
    ps.publish(hover_state(31, 0.31))
    pa.publish(_anchor_ref(i, 31, 0.31))
    assert h.until(lambda: len(out) >= 3)
    assert [m.tick for m in out] == [0, 30, 31]


def test_container_publishes_all_commands_for_one_tick(h: Harness):
    nodes = make_controller_nodes(context=h.ctx)
    assert len(nodes) == 3 + TEAM.m
    # one naming everywhere (README, Docker, ct_demo, the container): /uav{i}/uav_controller
    assert [n.get_fully_qualified_name() for n in nodes[3:]] == [f'/uav{i}/uav_controller' for i in range(TEAM.m)]
    h.add(*nodes)
    boxes = [h.listen(f'/uav{i}/command', UavCommand) for i in range(TEAM.m)]
    ps, pr = h.pub('/sim/state', SystemState), h.pub('/payload/reference', PayloadReference)
    h.connected(['/sim/state', '/payload/reference'], [f'/uav{i}/command' for i in range(TEAM.m)])
    # internal topics must be matched too before the first tick
    assert h.until(lambda: all(h.node.count_subscribers(t) >= s for t, s in
                               (('/task_space/command', 1), ('/tensions', 1), ('/sim/state', 2))))
    pr.publish(hover_reference(0, 0.0))
    h.until(lambda: nodes[0]._refs.ref is not None, 5.0)
    ps.publish(hover_state(0, 0.0))
    assert h.until(lambda: all(len(b) >= 1 for b in boxes), 15.0)
    for i, b in enumerate(boxes):
        assert b[0].tick == 0 and b[0].uav_id == i
        expected = np.linalg.norm(TEAM.uavs[i].mass * G * np.array([0, 0, 1.0]) + TEAM.initial.n_W[i] * T_STATIC[i])
        assert b[0].thrust == pytest.approx(expected, rel=1e-6)


# ------------------------------------------------------------------------------------------------
def test_tick_join_fires_once_per_complete_tick_and_counts_drops():
    from controller_node.common import TickJoin

    fired: list[tuple[int, dict]] = []
    j = TickJoin(('a', 'b'), lambda k, msgs: fired.append((k, dict(msgs))), max_pending=3)
    assert not j.add('a', 1, 'a1')
    assert not j.add('a', 1, 'a1bis')      # latest per input and tick is kept
    assert j.add('b', 1, 'b1')
    assert fired == [(1, {'a': 'a1bis', 'b': 'b1'})]
    assert not j.add('b', 1, 'late')       # done tick: stale
    assert j.stale == 1
    j.add('a', 2, 'a2')                    # tick 2 never completes ...
    j.add('b', 3, 'b3')
    assert j.add('a', 3, 'a3')             # ... and is dropped when 3 completes
    assert j.dropped == 1 and fired[-1][0] == 3
    for k in (10, 11, 12, 13):            # more than max_pending incomplete: oldest dropped
        j.add('a', k, k)
    assert j.dropped == 2 and j.get('a', 10) is None and j.get('a', 13) == 13
    j.mark_done(13)                        # a fallback served 13 (drops 11, 12)
    assert j.dropped == 4 and not j.add('b', 13, 'x')
    j.add('a', 0, 'a0')                    # tick counter restarted
    assert j.resets == 1 and j.add('b', 0, 'b0') and fired[-1][0] == 0


def test_container_process_exits_cleanly_on_sigint_and_sigterm(ros_process):
    import signal

    from helpers import REPO_ROOT

    cfg = str(REPO_ROOT / 'ros_ws' / 'config' / 'controllers.yaml')
    for sig in (signal.SIGINT, signal.SIGTERM):
        p = ros_process([sys.executable, '-m', 'controller_node.container', '--ros-args', '--params-file', cfg])
        with private_context() as ctx:  # wait until its nodes are in the graph (no sleeps)
            probe = rclpy.create_node('probe', context=ctx)
            ok = spin_until(probe, lambda: '/uav7/uav_controller' in
                            ['/'.join(x).replace('//', '/') for x in
                             ((ns, n) for n, ns in probe.get_node_names_and_namespaces())], 30.0)
            probe.destroy_node()
        assert ok, p.describe()
        p.popen.send_signal(sig)
        assert p.wait(timeout=15) == 0, p.describe()
        assert 'Traceback' not in p.stderr(), p.describe()


def test_reference_with_a_zero_quaternion_is_rejected_and_the_last_good_one_kept(h: Harness):
    """Issue 13: a second publisher put zero-quaternion references on /payload/reference; the
    controller took them as its latest reference (R = nan) and published nothing until a good
    one came. Now both reference consumers reject them (counted as invalid) and keep the last
    accepted reference."""
    node = TaskSpaceControllerNode(context=h.ctx, parameter_overrides=FAST)
    anchor = AnchorReferenceNode(context=h.ctx, parameter_overrides=FAST)
    h.add(node, anchor)
    out = h.listen('/task_space/command', TaskSpaceCommand)
    ps, pr = h.pub('/sim/state', SystemState), h.pub('/payload/reference', PayloadReference)
    h.connected(['/sim/state', '/payload/reference'], ['/task_space/command'])
    pr.publish(hover_reference(0, 0.0))
    assert h.until(lambda: node._refs.ref is not None and anchor._refs.ref is not None, 5.0)
    bad = hover_reference(1, 0.01)
    bad.pose.orientation.w = 0.0
    bad.pose.position.x = 1.0   # a metre away: would show in the wrench if it were used
    pr.publish(bad)
    assert h.until(lambda: node.health.counters.rejected_invalid == 1
                   and anchor.health.counters.rejected_invalid == 1, 5.0)
    ps.publish(hover_state(1, 0.01))
    assert h.until(lambda: len(out) >= 1)
    assert np.allclose(cv.wrench_from_msg(out[0].wrench), HOVER_WRENCH, atol=1e-6)


def test_outer_loop_gains_follow_the_rate_and_latency_budget(h: Harness):
    """Issue 15: with a latency budget the UAV and task-space gains are scaled where the
    sampled, delayed loop would damp less than 0.7 (control.rate_gains); a runtime change of the
    gains is scaled alike; no budget (lockstep) or no known rate leaves them as given."""
    from cable_transport.control.rate_gains import gains_for_rate
    from cable_transport.model import default_team

    g = default_team().gains
    want = gains_for_rate(g, 50.0, 0.03)
    uav = UavControllerNode(context=h.ctx, parameter_overrides=FAST + [
        Parameter('uav_id', value=2), Parameter('control_rate_hz', value=50.0),
        Parameter('latency_budget_s', value=0.03)])
    ts = TaskSpaceControllerNode(context=h.ctx, parameter_overrides=FAST + [
        Parameter('control_rate_hz', value=50.0), Parameter('latency_budget_s', value=0.03)])
    plain = UavControllerNode(context=h.ctx, namespace='uav1', parameter_overrides=FAST + [
        Parameter('uav_id', value=1), Parameter('control_rate_hz', value=50.0)])
    try:
        np.testing.assert_allclose(uav._gains.k1, want.k1)
        np.testing.assert_allclose(uav._gains.k2, want.k2)
        assert uav._k12[0] == pytest.approx(list(want.k1))
        np.testing.assert_allclose(ts._gains.K1, want.K1)
        assert np.all(ts._gains.K1 < g.K1)
        np.testing.assert_allclose(plain._gains.k1, g.k1)  # lockstep: as given
        # a new k1/k2 at run time is scaled the same way
        assert uav.set_parameters([Parameter('k1', value=[20.0] * 3), Parameter('k2', value=[100.0] * 3)])[0].successful
        from dataclasses import replace as _replace
        again = gains_for_rate(_replace(g, k1=np.full(3, 20.0), k2=np.full(3, 100.0)), 50.0, 0.03)
        np.testing.assert_allclose(uav._gains.k1, again.k1)
        assert list(uav.get_parameter('k1').value) == [20.0] * 3  # the parameter keeps what was given
    finally:
        for n in (uav, ts, plain):
            n.destroy_node()
