"""The simulator's flat state vector: [p 3, R 9, v 3, w 3, a 3m, RB 9m, va 3m, wB 3m, thr m,
tq 3m] (payload position, rotation, velocity, angular velocity [world]; UAV positions,
rotations, velocities, body rates; actual thrusts and torques). Its own module so that
dynamics (the state derivative) and cables (the post-step contacts) both read it without
importing each other."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def state_size(m: int) -> int:
    return 18 + 22 * m


def unpack(y: Array, m: int) -> tuple[Array, ...]:
    """Views (p, R, v, w, a, RB, va, wB, thr, tq) into the flat state y."""
    o = 18
    a = y[o : o + 3 * m].reshape(m, 3); o += 3 * m
    RB = y[o : o + 9 * m].reshape(m, 3, 3); o += 9 * m
    va = y[o : o + 3 * m].reshape(m, 3); o += 3 * m
    wB = y[o : o + 3 * m].reshape(m, 3); o += 3 * m
    thr = y[o : o + m]; o += m
    tq = y[o : o + 3 * m].reshape(m, 3)
    return y[0:3], y[3:12].reshape(3, 3), y[12:15], y[15:18], a, RB, va, wB, thr, tq


def pack(p, R, v, w, a, RB, va, wB, thr, tq) -> Array:
    return np.concatenate(
        [np.ravel(x) for x in (p, R, v, w, a, RB, va, wB, thr, tq)]
    ).astype(float, copy=False)
