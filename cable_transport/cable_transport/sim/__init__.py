"""Multibody simulator of the cable-suspended payload (paper 1, Sec. VI; paper 2, eqs. (1), (21)).

Rigid payload, m quadrotors with onboard attitude loops and motor lag, massless inextensible
unilateral cables (tension LCP, inelastic slack-to-taut jerks, projection), ground
end-effectors rigidly grasping the payload. See docs/API_CONTRACT.md, section ``sim/``.
"""

from .integrator import (
    advance,
    constrain_velocities,
    hover_inputs,
    initial_state,
    momentum,
    static_tensions,
    step,
    total_energy,
)
from .checks import SimInputError, check_dt
from .params import attitude_dt_max
from .sensors import measure
from .state import SimConfig, SimState, StepInfo, UavInputs, sim_config_from_dict

__all__ = [
    "SimConfig", "sim_config_from_dict", "SimState", "UavInputs", "StepInfo",
    "initial_state", "hover_inputs", "constrain_velocities", "static_tensions", "step", "advance", "measure",
    "total_energy", "momentum", "SimInputError", "check_dt", "attitude_dt_max",
]
