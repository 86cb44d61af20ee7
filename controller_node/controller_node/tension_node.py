"""tension_distributor: /task_space/command k -> /tensions k.

Paper 1, eqs. (24)-(26) (core: cable_transport.control.tension). W = J_R^T (rows
``team.task_axes``) from the MEASURED payload orientation and cable directions that the
task-space command carries (the geometry its wrench was computed at; one delivery per tick
instead of joining a second, large state message). ``solver`` selects the
published distribution (fast | clarabel | pinv); the pinv baseline (lambda = 0 in (26)) is
always computed too and published in ``tension_baseline``. Infeasibility or a solver failure
is a status in the message (INFEASIBLE_CLOSEST, DEGENERATE, FAILED; BOUNDS_VIOLATED with
``solver:=pinv``), never a crash.
``allocation:=hetero`` (paper 2, a team with ground robots): the load split (33) between the
cables and the ground robots for the same wrench (:mod:`.hetero`); ``/tensions`` carries the
cable tensions (``tension_baseline``: the same QP without the tension bounds) and
``/ground{j}/wrench_setpoint`` (GroundCommand, tick k) the grasp wrench h_g,d of robot j.
Stale behaviour: a command older than the last one served (tick order) is dropped and counted
(``dropped_stale_ticks``); no command for ``state_timeout_s`` (wall) -> WARN + timeout count.
"""
from __future__ import annotations

import time
from typing import Any, Optional

import numpy as np
from cable_transport.control.tension import (TensionResult, TensionStatus, distribute_clarabel,
                                             distribute_fast)
from cable_transport.control.tick import pinv_baseline  # Cholesky fast path, lstsq fallback
from cable_transport.kinematics import attachment_vectors_W, wrench_matrix
from cable_transport_msgs.msg import GroundCommand, TaskSpaceCommand, TensionVector
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.node import Node

from cable_transport_ros.fastio import fast_publisher, fast_subscription
from cable_transport_ros.qos import control_subscription_qos
from cable_transport_ros.validate import task_space_problem

from . import conversions as cv
from .hetero import HeteroAllocator, ground_command
from .params import SOLVERS, tension_specs
from .common import (QOS_CONTROL, TOPIC_TASK_SPACE, TOPIC_TENSIONS, NodeHealth,
                     ParamSpec, WallWatchdog, declare_params, diagnostics_spec, load_team_param,
                     node_help, on_set_validator, run_node, topic_ground_setpoint)



class TensionDistributorNode(Node):
    """Tension distribution (24)-(26) as a node (see module docstring)."""

    def __init__(self, node_name: str = 'tension_distributor', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.team = load_team_param(self)
        m = self.team.m
        self._specs = tension_specs(self.team)
        p = declare_params(self, self._specs + [diagnostics_spec()])
        self._solver = p['solver']
        self._rate = float(p['control_rate_hz'])
        self._t_min, self._t_max = self._bounds(p['t_min'], p['t_max'])
        self._warm: Optional[tuple[int, ...]] = None
        self._last_status = TensionStatus.OPTIMAL
        self._state_wd = WallWatchdog(p['state_timeout_s'])
        self.health = NodeHealth(self, p['diagnostics_period_s'], status_fn=self._status)
        self.health.counters.extra.update({'status_not_optimal': 0, 'last_solve_time_us': 0.0})
        self.health.checks.append(self._check_state_timeout)
        self.health.watch_publishers(TOPIC_TASK_SPACE)
        self._last_tick: Optional[int] = None
        self.add_on_set_parameters_callback(on_set_validator(self._specs, self._apply))
        self._hetero = (HeteroAllocator(self.team, list(p['hetero_weights'])) if p['allocation'] == 'hetero'
                        else None)
        self._warm_up()  # before the publisher exists: run_scenario waits for it
        self._pub = fast_publisher(self, TensionVector, TOPIC_TENSIONS, QOS_CONTROL)
        self._ground_pubs = ([fast_publisher(self, GroundCommand, topic_ground_setpoint(j), QOS_CONTROL)
                              for j in range(len(self.team.ground))] if self._hetero else [])
        sub_qos = control_subscription_qos(self)
        fast_subscription(self, TaskSpaceCommand, TOPIC_TASK_SPACE, self._on_wrench, sub_qos,
                          self.health.reject_undecodable)
        self._m = m

    # -- parameters -----------------------------------------------------------------------------
    def _bounds(self, lo: list[float], hi: list[float]) -> tuple[np.ndarray, np.ndarray]:
        m = self.team.m
        arrs = []
        for name, v in (('t_min', lo), ('t_max', hi)):
            a = np.array(v, dtype=float)
            if a.shape == (1,):
                a = np.full(m, a[0])
            if a.shape != (m,):
                raise ValueError(f'{name} needs 1 or {m} values, got {a.size}')
            arrs.append(a)
        if np.any(arrs[0] > arrs[1]):
            raise ValueError('t_min must be <= t_max')
        return arrs[0], arrs[1]

    def _apply(self, changed: dict[str, Any]) -> None:
        if 't_min' in changed or 't_max' in changed:
            self._t_min, self._t_max = self._bounds(changed.get('t_min', list(self._t_min)),
                                                    changed.get('t_max', list(self._t_max)))
        if 'solver' in changed:
            self._solver = changed['solver']
            self._warm = None
        if 'state_timeout_s' in changed:
            self._state_wd.timeout_s = changed['state_timeout_s']

    # -- inputs ---------------------------------------------------------------------------------
    def _on_wrench(self, msg: TaskSpaceCommand) -> None:
        self.health.counters.received += 1
        if not cv.is_finite_msg(msg):
            self.health.reject('nonfinite', TOPIC_TASK_SPACE)
            return
        problem = task_space_problem(msg, self._m, self._rate)
        if problem is not None:  # before the tick bookkeeping: the valid command of the tick still counts
            self.health.reject('invalid', f'{TOPIC_TASK_SPACE} ({problem})')
            return
        self._state_wd.feed()
        restarted = msg.tick == 0 or (self._last_tick is not None and self._last_tick - msg.tick > 16)
        if self._last_tick is not None and msg.tick <= self._last_tick and not restarted:
            self.health.counters.dropped_stale_ticks += 1
            return
        self._last_tick = int(msg.tick)
        self._on_tick(msg)

    # -- the tick -------------------------------------------------------------------------------
    def _warm_up(self) -> None:
        """Solve once at the initial pose, with the payload's weight (results discarded): loads
        the numba kernels from their cache or, in a fresh clone, compiles them, which took
        6.3 s inside the first tick and cost 12 lockstep timeouts."""
        team, axes = self.team, list(self.team.task_axes)
        if self._hetero is not None:
            self._hetero.split(team.initial.R_WL, team.initial.n_W,
                               np.array([0.0, 0.0, team.payload.mass * team.gravity, 0.0, 0.0, 0.0]))
            return
        b_W = attachment_vectors_W(team.initial.R_WL, team.payload.attachments_L)
        W = np.asarray(wrench_matrix(team.initial.n_W, b_W))[axes, :]
        f = np.zeros(6)
        f[2] = team.payload.mass * team.gravity
        self._solve(W, f[axes])
        pinv_baseline(W, f[axes], self._t_min, self._t_max)
        self._warm = None

    def _solve(self, W: np.ndarray, f: np.ndarray) -> TensionResult:
        if self._solver == 'fast':
            res = distribute_fast(W, f, self._t_min, self._t_max, warm=self._warm)
            self._warm = res.active_set
            return res
        if self._solver == 'clarabel':
            return distribute_clarabel(W, f, self._t_min, self._t_max)
        return pinv_baseline(W, f, self._t_min, self._t_max)

    def _on_tick_hetero(self, cmd: TaskSpaceCommand) -> None:
        geo = cv.geometry_from_task_space_command(self.team, cmd)
        R = cv.rot_from_quat_msg(cmd.payload_orientation)
        t0 = time.perf_counter()
        sp = self._hetero.split(R, geo.n_W, cv.wrench_from_msg(cmd.wrench), self._t_min, self._t_max)
        solve_us = 1e6 * (time.perf_counter() - t0)
        self._last_status = TensionStatus.OPTIMAL if sp.ok else TensionStatus.FAILED
        if not sp.ok:
            self.health.counters.extra['status_not_optimal'] += 1
            self.health.log_throttled('status', 'hetero load split failed: tension midpoints published')
        self.health.counters.extra['last_solve_time_us'] = round(solve_us, 1)
        tn = cv.Tensions(t=sp.t, baseline=sp.t_free, t_min=self._t_min, t_max=self._t_max,
                         status=int(self._last_status), wrench_residual=sp.residual, solver='hetero',
                         solve_time_us=solve_us, n_W=geo.n_W)
        out = cv.tension_vector_msg(tn, cv.copy_header(cmd.header), cmd.tick)
        if not cv.is_finite_msg(out):
            self.health.reject('invalid', 'computed tensions (non-finite geometry)')
            return
        self._pub.publish(out)
        for j, pub in enumerate(self._ground_pubs):
            pub.publish(ground_command(j, sp.h_g[j], cv.copy_header(cmd.header), cmd.tick))
        self.health.counters.published += 1

    def _on_tick(self, cmd: TaskSpaceCommand) -> None:
        if self._hetero is not None:
            self._on_tick_hetero(cmd)
            return
        geo = cv.geometry_from_task_space_command(self.team, cmd)
        axes = list(self.team.task_axes)
        f_d = cv.wrench_from_msg(cmd.wrench)[axes]
        W = np.asarray(wrench_matrix(geo.n_W, geo.b_W))[axes, :]
        t0 = time.perf_counter()
        res = self._solve(W, f_d)
        solve_us = 1e6 * (time.perf_counter() - t0)
        base = res if self._solver == 'pinv' else pinv_baseline(W, f_d, self._t_min, self._t_max)
        self._last_status = TensionStatus(res.status)
        if res.status != TensionStatus.OPTIMAL:
            self.health.counters.extra['status_not_optimal'] += 1
            self.health.log_throttled('status', f'tension distribution status {self._last_status.name} '
                                      f'(residual {res.wrench_residual:.3g})')
        self.health.counters.extra['last_solve_time_us'] = round(solve_us, 1)
        tn = cv.Tensions(t=res.t, baseline=base.t, t_min=self._t_min, t_max=self._t_max, status=int(res.status),
                         wrench_residual=res.wrench_residual, solver=res.solver, solve_time_us=solve_us,
                         n_W=geo.n_W)
        out = cv.tension_vector_msg(tn, cv.copy_header(cmd.header), cmd.tick)
        if not cv.is_finite_msg(out):  # e.g. a UAV at its attachment point: no direction
            self.health.reject('invalid', 'computed tensions (non-finite geometry)')
            return
        self._pub.publish(out)
        self.health.counters.published += 1

    # -- health ---------------------------------------------------------------------------------
    def _check_state_timeout(self) -> None:
        if self._state_wd.check():
            self.health.counters.timeouts += 1

    def _status(self) -> tuple[int, str]:
        if self._state_wd.timed_out:
            return DiagnosticStatus.WARN, f'no {TOPIC_TASK_SPACE}'
        if self._last_status != TensionStatus.OPTIMAL:
            return DiagnosticStatus.WARN, f'last distribution {self._last_status.name}'
        return DiagnosticStatus.OK, 'ok'


def main(args: Optional[list[str]] = None) -> int:
    if node_help('tension_distributor', __doc__, tension_specs, args):
        return 0
    return run_node(TensionDistributorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
