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


def reference_problem(msg: Any) -> Optional[str]:
    """Why a ``cable_transport_msgs/PayloadReference`` is rejected: ``'nonfinite'`` (a NaN or
    inf anywhere), ``'quaternion'`` (orientation not of unit norm), or None (accepted)."""
    p, q = msg.pose.position, msg.pose.orientation
    if not _finite((*_vec(p), *_vec(msg.twist.linear), *_vec(msg.twist.angular),
                    *_vec(msg.accel.linear), *_vec(msg.accel.angular))):
        return 'nonfinite'
    return quaternion_problem(q.x, q.y, q.z, q.w)
