"""Formation parametrisation of paper 2, eq. (34): the cable directions in the object frame
``c^o_{a,i}(phi) = [-cos(theta_i) sin(phi), -sin(theta_i) sin(phi), cos(phi)]``, one angle phi
for the whole team (phi = 0: every cable along the object's z axis), and their world-frame
derivatives for given phi, phidot, phiddot and object motion.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def directions_o(phi: Array, theta: Array) -> Array:
    """c^o_{a,i}(phi) of eq. (34): phi (P,) [rad], theta (N_a,) [rad] -> (P, N_a, 3)."""
    phi = np.atleast_1d(np.asarray(phi, dtype=float))[:, None]
    sp, cp = np.sin(phi), np.cos(phi)
    theta = np.asarray(theta, dtype=float)[None, :]
    return np.stack([-np.cos(theta) * sp, -np.sin(theta) * sp, np.broadcast_to(cp, (phi.shape[0], theta.shape[1]))], axis=-1)


def directions_o_dphi(phi: float, theta: Array) -> tuple[Array, Array]:
    """d c^o / d phi and d^2 c^o / d phi^2 of eq. (34), each (N_a, 3)."""
    sp, cp = np.sin(phi), np.cos(phi)
    d1 = np.stack([-np.cos(theta) * cp, -np.sin(theta) * cp, -sp * np.ones_like(theta)], axis=-1)
    d2 = -directions_o(phi, theta)[0]
    return d1, d2


def directions_world(phi: float, phidot: float, phiddot: float, theta: Array, R_o: Array,
                     omega_o: Array, omegadot_o: Array) -> tuple[Array, Array, Array]:
    """c_{a,i} = R_o c^o_{a,i}(phi) and its first two time derivatives (each (N_a, 3), world).

    ``d/dt (R x) = omega x (R x) + R xdot``, so
    ``cddot = omegadot x c + omega x (omega x c) + 2 omega x (R xdot) + R xddot`` with
    ``xdot = c^o' phidot``, ``xddot = c^o'' phidot^2 + c^o' phiddot``.
    """
    x = directions_o(phi, theta)[0]
    d1, d2 = directions_o_dphi(phi, theta)
    c = x @ R_o.T
    Rxd = (d1 * phidot) @ R_o.T
    Rxdd = (d2 * phidot ** 2 + d1 * phiddot) @ R_o.T
    cd = np.cross(omega_o, c) + Rxd
    cdd = np.cross(omegadot_o, c) + np.cross(omega_o, np.cross(omega_o, c)) + 2.0 * np.cross(omega_o, Rxd) + Rxdd
    return c, cd, cdd


def default_azimuths(r_a_o: Array) -> Array:
    """theta_i of eq. (34) from the attach points: the azimuth of r^o_{a,i}, so each cable leans
    away from the centre (the attach point is at -r^o_{a,i}). For Sec. IV this is
    theta_i = -2 pi (i-1)/3, as the paper states."""
    return np.arctan2(r_a_o[:, 1], r_a_o[:, 0])
