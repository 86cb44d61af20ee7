"""SO(3) and quaternion helpers used throughout the core.

Conventions (docs/CONVENTIONS.md): quaternions are ``[w, x, y, z]`` (scalar first, Hamilton,
unit norm); ``R_WB = quat_to_rot(q_WB)`` maps body-frame vectors to the world frame.
Roll-pitch-yaw angles ``nu = (phi, theta, psi)`` follow paper 1: ``R = Rz(psi) Ry(theta) Rx(phi)``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

E3: Array = np.array([0.0, 0.0, 1.0])


def skew(v: Array) -> Array:
    """Skew-symmetric matrix ``[v]x`` such that ``[v]x u = v x u``. v: (3,) -> (3, 3)."""
    return np.array(
        [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]], dtype=float
    )


def vee(S: Array) -> Array:
    """Inverse of :func:`skew` for the skew part of S: (3, 3) -> (3,)."""
    return 0.5 * np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]])


def so3_exp(phi: Array) -> Array:
    """Rotation matrix ``exp([phi]x)`` of a rotation vector phi (3,) [rad] (Rodrigues)."""
    angle = float(np.sqrt(phi @ phi))
    K = skew(phi)
    if angle < 1e-8:
        # second-order Taylor expansion, exact to machine precision for tiny angles
        return np.eye(3) + K + 0.5 * (K @ K)
    a = math.sin(angle) / angle
    b = (1.0 - math.cos(angle)) / (angle * angle)
    return np.eye(3) + a * K + b * (K @ K)


def so3_log(R: Array) -> Array:
    """Rotation vector phi (3,) [rad], |phi| <= pi, with ``so3_exp(phi) = R``.

    ``v = vee(R - R^T) / 2 = sin(angle) u`` and ``angle = atan2(|v|, (tr R - 1) / 2)`` (accurate
    at every angle, unlike acos near 0 and pi); near pi the axis comes from the symmetric part
    ``(R + R^T)/2 = cos(angle) I + (1 - cos(angle)) u u^T``.
    """
    v = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = math.sqrt(float(v @ v))
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    angle = math.atan2(s, c)
    if angle < 1e-6:
        return v * (1.0 + angle * angle / 6.0)
    if math.pi - angle < 1e-2:
        S = 0.5 * (R + R.T)
        uu = (S - c * np.eye(3)) / (1.0 - c)
        k = int(np.argmax(np.diag(uu)))
        u = uu[:, k] / math.sqrt(max(uu[k, k], 1e-300))
        u = u / np.linalg.norm(u)
        if v @ u < 0.0:  # fix the sign with the (small) skew part
            u = -u
        return angle * u
    return v * (angle / s)


def rot_error(R_d: Array, R: Array) -> Array:
    """Orientation error on SO(3) as a WORLD-frame rotation vector (3,) [rad].

    ``e = log(R_d R^T)``: the rotation that brings R onto R_d, expressed in the world frame,
    so that for a small error ``R_d ~ exp([e]x) R``. This replaces paper 1's difference of
    roll-pitch-yaw angles in eq. (23), which is not a distance on SO(3).
    """
    return so3_log(R_d @ R.T)


def quat_to_rot(q: Array) -> Array:
    """Rotation matrix (3, 3) of the unit quaternion q = [w, x, y, z] (normalised here)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def rot_to_quat(R: Array) -> Array:
    """Unit quaternion [w, x, y, z] (w >= 0) of a rotation matrix (Shepperd's method:
    :func:`rot_rows_to_quat`)."""
    return np.array(rot_rows_to_quat(*np.asarray(R, dtype=float).reshape(9).tolist()))


def rot_rows_to_quat(r00: float, r01: float, r02: float, r10: float, r11: float, r12: float,
                     r20: float, r21: float, r22: float) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z), w >= 0, of a rotation matrix given row by row as plain
    floats (Shepperd's method; :func:`rot_to_quat` takes the matrix), for a caller that has
    no matrix (a controller's hot path)."""
    tr = r00 + r11 + r22
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        w, x, y, z = 0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
    elif r00 > r11 and r00 > r22:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        w, x, y, z = (r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s
    elif r11 > r22:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        w, x, y, z = (r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s
    else:
        s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
        w, x, y, z = (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if w < 0.0:
        n = -n
    return w / n, x / n, y / n, z / n


def quat_z_axis(w: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """Third column of :func:`quat_to_rot` (the body z axis in the parent frame) on floats."""
    n2 = w * w + x * x + y * y + z * z
    return 2.0 * (x * z + y * w) / n2, 2.0 * (y * z - x * w) / n2, 1.0 - 2.0 * (x * x + y * y) / n2


def rots_to_quats(R: Array) -> Array:
    """:func:`rot_to_quat` of a stack of rotations R (n, 3, 3) -> (n, 4) [w, x, y, z], w >= 0,
    vectorised. Shepperd's method: row k of the symmetric matrix
    K = [[1+d0, a, b, c], [a, 1+d1, e, f], [b, e, 1+d2, g], [c, f, g, 1+d3]] (d0 = tr R,
    d1 = r00 - r11 - r22, ...; a = r21 - r12, b = r02 - r20, c = r10 - r01, e = r01 + r10,
    f = r02 + r20, g = r12 + r21) is 4 q_k q, taken for the largest diagonal entry."""
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    n = len(R)
    r00, r11, r22 = R[:, 0, 0], R[:, 1, 1], R[:, 2, 2]
    K = np.empty((n, 4, 4))
    K[:, 0, 0] = 1.0 + r00 + r11 + r22
    K[:, 1, 1] = 1.0 + r00 - r11 - r22
    K[:, 2, 2] = 1.0 - r00 + r11 - r22
    K[:, 3, 3] = 1.0 - r00 - r11 + r22
    K[:, 0, 1] = K[:, 1, 0] = R[:, 2, 1] - R[:, 1, 2]
    K[:, 0, 2] = K[:, 2, 0] = R[:, 0, 2] - R[:, 2, 0]
    K[:, 0, 3] = K[:, 3, 0] = R[:, 1, 0] - R[:, 0, 1]
    K[:, 1, 2] = K[:, 2, 1] = R[:, 0, 1] + R[:, 1, 0]
    K[:, 1, 3] = K[:, 3, 1] = R[:, 0, 2] + R[:, 2, 0]
    K[:, 2, 3] = K[:, 3, 2] = R[:, 1, 2] + R[:, 2, 1]
    k = np.argmax(np.diagonal(K, axis1=1, axis2=2), axis=1)
    q = K[np.arange(n), k]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 0] < 0.0] *= -1.0
    return q


def so3_exp_rows(phi: Array) -> Array:
    """:func:`so3_exp` of every row of phi (n, 3) [rad] -> (n, 3, 3), vectorised (the same
    second-order Taylor expansion below 1e-8 rad). Rodrigues with [phi]x^2 = phi phi^T - th^2 I:
    R = (1 - b th^2) I + a [phi]x + b phi phi^T, a = sin(th)/th, b = (1 - cos(th))/th^2."""
    phi = np.asarray(phi, dtype=float).reshape(-1, 3)
    th2 = np.einsum('ij,ij->i', phi, phi)
    th = np.sqrt(th2)
    small = th < 1e-8
    safe = np.where(small, 1.0, th)
    a = np.where(small, 1.0, np.sin(safe) / safe)
    b = np.where(small, 0.5, (1.0 - np.cos(safe)) / (safe * safe))
    R = b[:, None, None] * (phi[:, :, None] * phi[:, None, :])
    c = 1.0 - b * th2
    ax, ay, az = a * phi[:, 0], a * phi[:, 1], a * phi[:, 2]
    R[:, 0, 0] += c
    R[:, 1, 1] += c
    R[:, 2, 2] += c
    R[:, 0, 1] -= az
    R[:, 1, 0] += az
    R[:, 0, 2] += ay
    R[:, 2, 0] -= ay
    R[:, 1, 2] -= ax
    R[:, 2, 1] += ax
    return R


def rpy_to_rot(nu: Array) -> Array:
    """R = Rz(psi) Ry(theta) Rx(phi) for roll-pitch-yaw nu = (phi, theta, psi) [rad]."""
    phi, theta, psi = (float(a) for a in nu)
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array(
        [
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ]
    )


def rot_to_rpy(R: Array) -> Array:
    """Roll-pitch-yaw (3,) [rad] of R (inverse of :func:`rpy_to_rot`, theta in [-pi/2, pi/2])."""
    theta = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    phi = math.atan2(R[2, 1], R[2, 2])
    psi = math.atan2(R[1, 0], R[0, 0])
    return np.array([phi, theta, psi])


def orthonormalize(R: Array) -> Array:
    """Closest rotation matrix to R (polar decomposition via SVD), det = +1."""
    U, _, Vt = np.linalg.svd(R)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    return U @ D @ Vt
