"""Paper 2 in the controller nodes: the hetero load split of tension_distributor and the
ground-robot command of ground_controller, as small pure adapters (core:
:mod:`cable_transport.hetero.execute`; messages: GroundCommand)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from cable_transport.hetero.execute import allocate, hetero_team_from_team
from cable_transport.model import Team
from cable_transport.planning import allocation as al
from cable_transport_msgs.msg import GroundCommand
from cable_transport_ros.cdr import fast_class

from . import conversions as cv

Array = np.ndarray


@dataclass(frozen=True)
class HeteroTensions:
    """t (m,), the bound-free optimum t_free (m,) (the 'baseline'), h_g (G, 6) world, ok, residual [N]."""

    t: Array
    t_free: Array
    h_g: Array
    ok: bool
    residual: float


class HeteroAllocator:
    """The reduced QP (33) of paper 2 per tick, for a Team with ground robots."""

    def __init__(self, team: Team, weights: list[float]) -> None:
        if len(weights) != 2 or min(weights) < 0.0 or sum(weights) <= 0.0:
            raise ValueError('hetero_weights needs [gamma_1, gamma_2] >= 0, not both 0')
        self.team = team
        self.hteam = hetero_team_from_team(team)
        self.weights = al.Weights(float(weights[0]), float(weights[1]), 0.0)

    def split(self, R_WL: Array, n_W: Array, wrench_O: Array, t_min: Array | None = None,
              t_max: Array | None = None) -> HeteroTensions:
        """wrench_O (6,): [force; torque about O_L] (the task-space command) [world]; t_min/t_max
        (m,) [N]: the node's bounds (default: the team's)."""
        c_W = R_WL @ self.team.payload.com_L
        w = np.array(wrench_O, dtype=float)
        w[3:] -= np.cross(c_W, w[:3])  # about the centre of mass (paper 2's r vectors)
        s = allocate(self.hteam, self.weights, R_WL, n_W, w, t_min, t_max)
        return HeteroTensions(s.tensions, s.t_free, s.h_g, s.ok, s.residual)


def ground_command(robot_id: int, wrench: Array, header: Any, tick: int) -> Any:
    """A GroundCommand (light object): wrench (6,) [N, N m; world] for robot ``robot_id``."""
    msg = fast_class(GroundCommand)()
    msg.header = header
    msg.tick = int(tick)
    msg.robot_id = int(robot_id)
    f, tq = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z, tq.x, tq.y, tq.z = (float(x) for x in wrench)
    return msg


def ground_input(team: Team, robot_id: int, h_g: Array, accel_g: Array, twist_g: Array) -> Array:
    """u_g = h_g,d + M_g vdot_g + D_g v_g (eq. (1) inverted, the impedance's damping included):
    the end-effector then exerts h_g,d on the object while it follows it. accel_g, twist_g (6,):
    the end-effector's measured acceleration and twist [world]."""
    g = team.ground[robot_id]
    return np.asarray(h_g, dtype=float) + g.inertia @ np.asarray(accel_g, dtype=float) + g.damping * np.asarray(twist_g)


def wrench_of(msg: Any) -> Array:
    """GroundCommand.wrench -> (6,)."""
    return cv.wrench_from_msg(msg.wrench)
