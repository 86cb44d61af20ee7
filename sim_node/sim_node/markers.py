"""RViz/Foxglove markers of the simulated team (visualization_msgs/MarkerArray, frame world).

Namespaces: ``payload`` (one CUBE at the payload pose, sized by the attachment points'
bounding box), ``uavs`` (one SPHERE per UAV), ``cables`` (one LINE_LIST per cable from the
attachment point B_i to the anchor A_i, coloured by tension), ``ground`` (one CYLINDER per
ground end-effector).
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

import builtin_interfaces.msg as _builtin
import geometry_msgs.msg as _geo
import std_msgs.msg as _std
import visualization_msgs.msg as _viz
from builtin_interfaces.msg import Time
from cable_transport_ros.cdr import fast_class

from .conversions import rot_to_msg

# Built as light objects (cable_transport_ros.cdr; ``.to_msg()`` converts), published through
# FastPublisher: a MarkerArray of the generated classes took ~4 ms to build and 1.2 ms to
# serialize on the simulator's thread, 10 times a second. Constants: the generated classes.
Duration = fast_class(_builtin.Duration)
Point = fast_class(_geo.Point)
ColorRGBA = fast_class(_std.ColorRGBA)
Marker = fast_class(_viz.Marker)
MarkerArray = fast_class(_viz.MarkerArray)
MarkerMsg = _viz.Marker

Array = NDArray[np.float64]

GREY = (0.5, 0.5, 0.5, 0.8)
BLUE = (0.1, 0.3, 1.0, 1.0)
GREEN = (0.1, 0.9, 0.2, 1.0)
RED = (1.0, 0.1, 0.1, 1.0)
UAV_DIAMETER = 0.25   # [m]
MIN_BOX = 0.05        # [m] minimum payload box edge


def _mix(c0: tuple[float, ...], c1: tuple[float, ...], s: float) -> tuple[float, ...]:
    return tuple((1.0 - s) * a + s * b for a, b in zip(c0, c1))


def tension_color(t: float, taut: bool, t_min: float, t_max: float) -> tuple[float, ...]:
    """RGBA of a cable: grey when slack; else blue at t_min -> green mid-range -> red at
    t_max (piecewise linear in (t - t_min) / (t_max - t_min), clipped)."""
    if not taut:
        return GREY
    span = t_max - t_min
    s = 0.5 if span <= 0.0 else float(np.clip((t - t_min) / span, 0.0, 1.0))
    return _mix(BLUE, GREEN, 2.0 * s) if s < 0.5 else _mix(GREEN, RED, 2.0 * s - 1.0)


def _rgba(c: Sequence[float]) -> ColorRGBA:
    return ColorRGBA(r=float(c[0]), g=float(c[1]), b=float(c[2]), a=float(c[3]))


def _pt(p: Array) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def _marker(ns: str, idx: int, kind: int, stamp: Time, frame_id: str) -> Marker:
    mk = Marker()
    mk.header.stamp = stamp
    mk.header.frame_id = frame_id
    mk.ns = ns
    mk.id = idx
    mk.type = kind
    mk.action = MarkerMsg.ADD
    mk.pose.orientation.w = 1.0
    mk.lifetime = Duration(sec=0, nanosec=0)
    return mk


def payload_box_size(b_L: Array) -> Array:
    """Edge lengths (3,) [m] of the attachment points' bounding box in the load frame."""
    return np.maximum(b_L.max(axis=0) - b_L.min(axis=0), MIN_BOX)


def build_markers(team: Any, state: Any, tension: Array, taut: Sequence[bool], stamp: Time,
                  frame_id: str = 'world') -> MarkerArray:
    """Markers of payload, UAVs, cables (by tension [N]) and ground end-effectors."""
    out = MarkerArray()
    b_L = team.payload.attachments_L
    box = _marker('payload', 0, MarkerMsg.CUBE, stamp, frame_id)
    centre_L = 0.5 * (b_L.max(axis=0) + b_L.min(axis=0))
    box.pose.position = _pt(state.p_W + state.R_WL @ centre_L)
    box.pose.orientation = rot_to_msg(state.R_WL)
    size = payload_box_size(b_L)
    box.scale.x, box.scale.y, box.scale.z = (float(s) for s in size)
    box.color = _rgba((0.8, 0.6, 0.2, 0.9))
    out.markers.append(box)

    b_W = state.p_W + b_L @ state.R_WL.T
    for i in range(len(state.a_W)):
        uav = _marker('uavs', i, MarkerMsg.SPHERE, stamp, frame_id)
        uav.pose.position = _pt(state.a_W[i])
        uav.pose.orientation = rot_to_msg(state.R_WB[i])
        uav.scale.x = uav.scale.y = UAV_DIAMETER
        uav.scale.z = 0.3 * UAV_DIAMETER
        uav.color = _rgba((0.2, 0.2, 0.2, 1.0))
        out.markers.append(uav)

        cable = _marker('cables', i, MarkerMsg.LINE_LIST, stamp, frame_id)
        cable.scale.x = 0.01  # line width [m]
        cable.points = [_pt(b_W[i]), _pt(state.a_W[i])]
        cable.color = _rgba(tension_color(float(tension[i]), bool(taut[i]),
                                          float(team.bounds.t_min[i]), float(team.bounds.t_max[i])))
        out.markers.append(cable)

    for j, robot in enumerate(team.ground):
        ee = _marker('ground', j, MarkerMsg.CYLINDER, stamp, frame_id)
        ee.pose.position = _pt(state.p_W + state.R_WL @ robot.grasp_L)
        ee.pose.orientation = rot_to_msg(state.R_WL)
        ee.scale.x = ee.scale.y = 0.08
        ee.scale.z = 0.15
        ee.color = _rgba((0.3, 0.3, 0.9, 1.0))
        out.markers.append(ee)
    return out
