"""Paper 2's nodes in-process: tension_distributor in hetero mode, ground_controller, and
anchor_reference with the planned formation, on the Sec. IV team (3 UAVs, 2 ground robots)."""
from __future__ import annotations

import json

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from cable_transport.hetero.execute import (PlanFollower, allocate, hetero_team_from_team,  # noqa: E402
                                            planned_anchors)
from cable_transport.model import load_team  # noqa: E402
from cable_transport.planning.allocation import Weights  # noqa: E402
from cable_transport.planning.planner import plan  # noqa: E402
from cable_transport.planning.problem import CONFIG_DIR, load_problem  # noqa: E402
from cable_transport_msgs.msg import (AnchorReference, GroundCommand, SystemState, TaskSpaceCommand,  # noqa: E402
                                      TensionVector)
from cable_transport_ros.cdr import fast_class  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from cable_transport_tools.plan import plan_json  # noqa: E402
from controller_node import conversions as cv  # noqa: E402
from controller_node.anchor_reference_node import AnchorReferenceNode  # noqa: E402
from controller_node.ground_controller_node import GroundControllerNode  # noqa: E402
from controller_node.tension_node import TensionDistributorNode  # noqa: E402
from test_controller_nodes import Harness, header, h  # noqa: E402,F401

pytestmark = pytest.mark.node

TEAM_FILE = str(CONFIG_DIR / 'hetero_sec4_sim.yaml')
TEAM = load_team(TEAM_FILE)
HOVER = np.array([0.0, 0.0, TEAM.payload.mass * TEAM.gravity, 0.0, 0.0, 0.0])
P = [Parameter('team_config', value=TEAM_FILE), Parameter('diagnostics_period_s', value=0.1)]


def _state(tick: int, t: float, n_W: np.ndarray) -> SystemState:
    msg = fast_class(SystemState)(header=header(t), tick=tick, source=SystemState.MEASURED)
    msg.payload = cv.body_to_msg(TEAM.initial.p_W, TEAM.initial.R_WL)
    b_W = TEAM.payload.attachments_L @ TEAM.initial.R_WL.T
    msg.uavs = [cv.body_to_msg(TEAM.initial.p_W + b_W[i] + n_W[i], np.eye(3)) for i in range(TEAM.m)]
    msg.ground = [cv.body_to_msg(TEAM.initial.p_W + TEAM.initial.R_WL @ g.grasp_L, TEAM.initial.R_WL)
                  for g in TEAM.ground]
    msg.cable_tension = [10.0] * TEAM.m
    msg.cable_taut = [True] * TEAM.m
    msg.cable_residual = [0.0] * TEAM.m
    return msg


def test_distributor_hetero_mode_publishes_the_split(h: Harness):
    node = TensionDistributorNode(context=h.ctx, parameter_overrides=P + [
        Parameter('allocation', value='hetero'), Parameter('hetero_weights', value=[0.9, 0.1])])
    h.add(node)
    out = h.listen('/tensions', TensionVector)
    g0, g1 = h.listen('/ground0/wrench_setpoint', GroundCommand), h.listen('/ground1/wrench_setpoint', GroundCommand)
    pw = h.pub('/task_space/command', TaskSpaceCommand)
    h.connected(['/task_space/command'], ['/tensions', '/ground0/wrench_setpoint'])
    n = TEAM.initial.n_W
    w = HOVER + np.array([1.5, -0.5, 0.0, 0.1, 0.2, 0.0])
    pw.publish(cv.TaskSpaceCommand(header=header(0.07), tick=7, wrench=cv.wrench_msg(w),
                                   payload_orientation=cv.quat_msg_from_rot(TEAM.initial.R_WL),
                                   cable_direction=cv.float_list(n.reshape(-1))))
    assert h.until(lambda: out and g0 and g1)
    ref = allocate(hetero_team_from_team(TEAM), Weights(0.9, 0.1, 0.0), TEAM.initial.R_WL, n, w)
    assert out[0].tick == 7 and out[0].status == TensionVector.OPTIMAL and out[0].solver == 'hetero'
    assert np.allclose(out[0].tension, ref.tensions, atol=1e-9)
    for j, g in enumerate((g0, g1)):
        assert g[0].tick == 7 and g[0].robot_id == j
        assert np.allclose(cv.wrench_from_msg(g[0].wrench), ref.h_g[j], atol=1e-9)
    # the object wrench is balanced by cables + ground robots (paper 2, constraint 1) of (31))
    assert out[0].wrench_residual < 1e-9


def test_ground_controller_commands_the_wrench_plus_its_inertia(h: Harness):
    node = GroundControllerNode(context=h.ctx, parameter_overrides=P + [Parameter('robot_id', value=1)],
                                namespace='/ground1')
    h.add(node)
    out = h.listen('/ground1/command', GroundCommand)
    ps, pg = h.pub('/sim/state', SystemState), h.pub('/ground1/wrench_setpoint', GroundCommand)
    h.connected(['/sim/state', '/ground1/wrench_setpoint'], ['/ground1/command'])
    n = TEAM.initial.n_W
    ps.publish(_state(0, 0.0, n))  # no setpoint yet: the robot yields (h_g,d = 0)
    assert h.until(lambda: len(out) >= 1)
    assert out[0].tick == 0 and np.allclose(cv.wrench_from_msg(out[0].wrench), 0.0)
    hd = np.array([1.0, -2.0, 20.0, 0.3, 0.0, -0.1])
    sp = fast_class(GroundCommand)(header=header(0.01), tick=1, robot_id=1)
    sp.wrench = cv.wrench_msg(hd)
    pg.publish(sp)
    ps.publish(_state(1, 0.01, n))
    assert h.until(lambda: len(out) >= 2)
    # at rest (no reference yet: hold the measured pose): u_g = h_g,d
    assert out[1].tick == 1 and np.allclose(cv.wrench_from_msg(out[1].wrench), hd, atol=1e-12)
    bad = fast_class(GroundCommand)(header=header(0.02), tick=2, robot_id=0)
    pg.publish(bad)  # a setpoint for another robot is rejected
    assert h.until(lambda: node.health.counters.rejected_invalid >= 1)


def test_anchor_reference_planned_formation_from_the_plan(h: Harness, tmp_path):
    prob = load_problem('case1').with_grid(77, 11)
    doc = plan_json(prob, plan(prob))
    path = tmp_path / 'case1.plan.json'
    path.write_text(json.dumps(doc))
    f = PlanFollower(doc)
    node = AnchorReferenceNode(context=h.ctx, parameter_overrides=P + [
        Parameter('formation_source', value='planned'), Parameter('plan_file', value=str(path))])
    h.add(node)
    out = h.listen('/uav2/anchor_reference', AnchorReference)
    ps, pt = h.pub('/sim/state', SystemState), h.pub('/tensions', TensionVector)
    h.connected(['/sim/state', '/tensions'], ['/uav2/anchor_reference'])
    t = 0.0
    ps.publish(_state(0, t, TEAM.initial.n_W))
    tv = fast_class(TensionVector)(header=header(t), tick=0, tension=[10.0] * 3, tension_baseline=[10.0] * 3,
                                   t_min=[2.0] * 3, t_max=[60.0] * 3, cable_direction=cv.float_list(
                                       TEAM.initial.n_W.reshape(-1)))
    pt.publish(tv)
    assert h.until(lambda: len(out) >= 1)
    a, _, _, n, _ = planned_anchors(TEAM, f.theta, cv.reference_at_state(cv.payload_state_from_msg(_state(0, t, TEAM.initial.n_W))),
                                    f.formation(t))
    assert np.allclose([out[0].position.x, out[0].position.y, out[0].position.z], a[2], atol=1e-9)
    assert np.allclose([out[0].cable_direction.x, out[0].cable_direction.y, out[0].cable_direction.z], n[2], atol=1e-12)
