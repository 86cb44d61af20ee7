"""Validation of what callers hand to the simulator core (integrator.step / advance).

The core's API is public: a NaN thrust spread through the whole state in one step with the
numpy engine while the compiled one read it as 0 N (and a NaN torque as -torque_max), and
rotations such as 0, 2 I or reflections were accepted (issue 16). Every input is checked here,
before either engine runs, so both give the same answer on every input: a result, or a
:class:`SimInputError` that names the field (``inputs.thrust[3]``, ``state.R_WL``).

Cost: a few vectorised numpy reductions per call of advance (not per physics step); a state
produced by the simulator itself (its private read-only buffer) is not re-checked.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from .kernel_cables import njit
from .params import SimParams, sim_params
from .state import SimConfig, SimState, UavInputs

Array = NDArray[np.float64]

ROTATION_TOL = 1e-6  # max |R^T R - I| of a rotation given to the simulator
MODES = (0, 1)  # UavInputs.mode: 0 thrust + attitude setpoint, 1 thrust + body torque


class SimInputError(ConfigError):
    """An input or state given to the simulator is malformed (field named, e.g.
    ``inputs.R_d[2]``). A ConfigError, hence a ValueError."""


def _array(field: str, value, shape: tuple[int, ...]) -> Array:
    a = _shaped(field, value, shape)
    if not np.isfinite(a).all():
        name = field if a.ndim == 0 else f"{field}[{np.argwhere(~np.isfinite(a))[0][0]}]"
        raise SimInputError(name, "contains NaN or inf")
    return a


def _rotations(field: str, R: Array, which: NDArray[np.bool_] | None = None) -> None:
    """R (k,3,3): proper rotations to ROTATION_TOL (orthonormal, det = +1)."""
    if R.ndim == 2:
        R = R[None]
    E = np.abs(np.einsum("kji,kjl->kil", R, R) - np.eye(3)).max(axis=(1, 2))
    bad = E > ROTATION_TOL
    det = np.linalg.det(R)
    bad |= det < 0.0
    if which is not None:
        bad &= which
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        name = field if R.shape[0] == 1 and field.endswith("R_WL") else f"{field}[{k}]"
        raise SimInputError(name, f"not a rotation matrix (max |R^T R - I| = {E[k]:.3g}, "
                                  f"det = {det[k]:.3g})")


def check_dt(team_or_params, cfg: SimConfig) -> None:
    """Raise ConfigError("dt") unless cfg.dt is below the stability bound of the team's
    onboard attitude loop (params.attitude_dt_max: the sampled loop of paper 1, eq. (28),
    diverges above it). Accepts a Team or its SimParams; callers that build a SimConfig
    from a rate (sim_node) can call it at construction."""
    P = team_or_params if isinstance(team_or_params, SimParams) else sim_params(team_or_params)
    if not cfg.dt < P.dt_max:
        raise ConfigError("dt", f"{cfg.dt} s is not below {P.dt_max:.6g} s, the stability bound of "
                                "the onboard attitude loop for these gains (params.attitude_dt_max)")


@njit(cache=True)
def _scan_inputs(mode, thrust, R_d, wd, tq, tol):
    """First problem of the (shape-checked) inputs: (code, UAV index); code 0 = none,
    1 unknown mode, 2 thrust, 3 R_d not finite, 4 omega_d_B, 5 torque_B, 6 R_d of a mode-0
    UAV not a proper rotation. One pass, no temporaries (it runs on every advance call)."""
    m = thrust.shape[0]
    for i in range(m):
        if mode[i] != 0 and mode[i] != 1:
            return 1, i
        if not math.isfinite(thrust[i]):
            return 2, i
        for a in range(3):
            if not (math.isfinite(wd[i, a])):
                return 4, i
            if not (math.isfinite(tq[i, a])):
                return 5, i
            for b in range(3):
                if not math.isfinite(R_d[i, a, b]):
                    return 3, i
        if mode[i] == 0:
            R = R_d[i]
            for a in range(3):
                for b in range(3):
                    s = R[0, a] * R[0, b] + R[1, a] * R[1, b] + R[2, a] * R[2, b]
                    if abs(s - (1.0 if a == b else 0.0)) > tol:
                        return 6, i
            det = (R[0, 0] * (R[1, 1] * R[2, 2] - R[1, 2] * R[2, 1])
                   - R[0, 1] * (R[1, 0] * R[2, 2] - R[1, 2] * R[2, 0])
                   + R[0, 2] * (R[1, 0] * R[2, 1] - R[1, 1] * R[2, 0]))
            if det < 0.0:
                return 6, i
    return 0, -1


_FIELD_OF_CODE = {2: "inputs.thrust", 3: "inputs.R_d", 4: "inputs.omega_d_B", 5: "inputs.torque_B"}


def _shaped(field: str, value, shape: tuple[int, ...]) -> Array:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise SimInputError(field, f"not numeric: {value!r}") from None
    if a.shape != shape:
        raise SimInputError(field, f"expected shape {shape}, got {a.shape}")
    return a


def check_inputs(P: SimParams, inputs: UavInputs, ground_wrench) -> None:
    """Shapes, finiteness, known modes and, for mode-0 UAVs, proper rotation setpoints."""
    m = P.m
    mode = np.asarray(inputs.mode)
    if mode.shape != (m,):
        raise SimInputError("inputs.mode", f"expected shape ({m},), got {mode.shape}")
    if mode.dtype.kind not in "iu":
        if mode.dtype.kind != "f" or not np.all(np.isfinite(mode)) or np.any(mode != np.round(mode)):
            raise SimInputError("inputs.mode", f"must be integers in {MODES}, got {mode!r}")
    mode = mode.astype(np.int64, copy=False)
    arrays = (_shaped("inputs.thrust", inputs.thrust, (m,)), _shaped("inputs.R_d", inputs.R_d, (m, 3, 3)),
              _shaped("inputs.omega_d_B", inputs.omega_d_B, (m, 3)),
              _shaped("inputs.torque_B", inputs.torque_B, (m, 3)))
    code, k = _scan_inputs(mode, *arrays, ROTATION_TOL)
    if code == 1:
        raise SimInputError(f"inputs.mode[{k}]", f"unknown mode {mode[k].item()!r} (known: {MODES})")
    if code in _FIELD_OF_CODE:
        raise SimInputError(f"{_FIELD_OF_CODE[code]}[{k}]", "contains NaN or inf")
    if code == 6:
        _rotations("inputs.R_d", arrays[1], mode == 0)
    if ground_wrench is not None and P.G:
        _array("ground_wrench", ground_wrench, (P.G, 6))


def check_state(P: SimParams, state: SimState) -> None:
    """Shapes, finiteness and proper rotations of a state given by the caller."""
    m = P.m
    _array("state.t", state.t, ())
    _array("state.p_W", state.p_W, (3,))
    R = _array("state.R_WL", state.R_WL, (3, 3))
    _array("state.v_W", state.v_W, (3,))
    _array("state.omega_W", state.omega_W, (3,))
    _array("state.a_W", state.a_W, (m, 3))
    RB = _array("state.R_WB", state.R_WB, (m, 3, 3))
    _array("state.v_uav_W", state.v_uav_W, (m, 3))
    _array("state.omega_B", state.omega_B, (m, 3))
    _array("state.thrust_actual", state.thrust_actual, (m,))
    _array("state.torque_actual", state.torque_actual, (m, 3))
    taut = np.asarray(state.taut)
    if taut.shape != (m,) or taut.dtype.kind != "b":
        raise SimInputError("state.taut", f"expected {m} booleans, got {state.taut!r}")
    if state.tension is not None:
        t = _array("state.tension", state.tension, (m,))
        if np.any(t < 0.0):
            raise SimInputError("state.tension", "must be >= 0")
    _rotations("state.R_WL", R)
    _rotations("state.R_WB", RB)
    bW = P.b_L @ R.T
    d = np.linalg.norm(state.a_W - state.p_W - bW, axis=1)
    if np.any(d < 1e-9):
        k = int(np.flatnonzero(d < 1e-9)[0])
        raise SimInputError(f"state.a_W[{k}]", "UAV at its attachment point (cable direction undefined)")


__all__ = ["SimInputError", "check_dt", "check_inputs", "check_state", "ROTATION_TOL", "MODES"]
