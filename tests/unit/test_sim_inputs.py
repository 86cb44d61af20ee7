"""Input validation of the simulator core and the dt bound of the onboard attitude loop
(issue 16, findings 4 and 5). Both engines (numpy reference, numba kernel) side by side."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cable_transport import sim
from cable_transport.errors import ConfigError
from cable_transport.model import default_team
from cable_transport.sim import kernel
from cable_transport.sim.integrator import _NumpyEngine, _step_with
from cable_transport.sim.params import attitude_dt_max, attitude_growth, sim_params

ENGINES = ["off"] + (["on"] if kernel.AVAILABLE else [])
TEAM = default_team()
S0 = sim.initial_state(TEAM)
U0 = sim.hover_inputs(TEAM, S0)


def _with(u, field, k, value):
    a = np.array(getattr(u, field), dtype=float if field != "mode" else None, copy=True)
    a[k] = value
    return dataclasses.replace(u, **{field: a})


def _reflection():
    return np.diag([1.0, 1.0, -1.0])


BAD_INPUTS = {
    "nan thrust": (lambda: _with(U0, "thrust", 3, np.nan), "inputs.thrust[3]"),
    "inf thrust": (lambda: _with(U0, "thrust", 0, np.inf), "inputs.thrust[0]"),
    "nan torque": (lambda: _with(sim.UavInputs.torque_mode(U0.thrust, np.zeros((8, 3))), "torque_B", 2,
                                 [np.nan, 0, 0]), "inputs.torque_B[2]"),
    "nan rate": (lambda: _with(U0, "omega_d_B", 1, [0, np.nan, 0]), "inputs.omega_d_B[1]"),
    "R_d zero": (lambda: _with(U0, "R_d", 4, np.zeros((3, 3))), "inputs.R_d[4]"),
    "R_d 2I": (lambda: _with(U0, "R_d", 5, 2.0 * np.eye(3)), "inputs.R_d[5]"),
    "R_d reflection": (lambda: _with(U0, "R_d", 6, _reflection()), "inputs.R_d[6]"),
    "mode 7": (lambda: _with(U0, "mode", 2, 7), "inputs.mode[2]"),
    "mode 0.5": (lambda: dataclasses.replace(U0, mode=np.full(8, 0.5)), "inputs.mode"),
    "thrust shape": (lambda: dataclasses.replace(U0, thrust=np.ones(7)), "inputs.thrust"),
}

BAD_STATES = {
    "R_WL 2I": (lambda: dataclasses.replace(S0, R_WL=2.0 * np.eye(3)), "state.R_WL"),
    "R_WL reflection": (lambda: dataclasses.replace(S0, R_WL=_reflection()), "state.R_WL"),
    "R_WB zero": (lambda: dataclasses.replace(S0, R_WB=np.where(np.arange(8)[:, None, None] == 3, 0.0, S0.R_WB)),
                  "state.R_WB[3]"),
    "nan p_W": (lambda: dataclasses.replace(S0, p_W=np.array([0.0, np.nan, 1.0])), "state.p_W[1]"),
    "nan v_uav": (lambda: dataclasses.replace(S0, v_uav_W=np.where(np.arange(8)[:, None] == 2, np.nan, np.zeros((8, 3)))),
                  "state.v_uav_W[2]"),
    "taut not bool": (lambda: dataclasses.replace(S0, taut=np.ones(8)), "state.taut"),
    "negative tension": (lambda: dataclasses.replace(S0, tension=-np.ones(8)), "state.tension"),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_inputs_rejected_by_both_engines(case):
    """Finding 4: NaN thrust spread through the numpy state and read as 0 N by numba; NaN torque
    became -torque_max; R_d = 0 / 2 I and mode 7 were accepted."""
    make, field = BAD_INPUTS[case]
    for engine in ENGINES:
        cfg = sim.SimConfig(use_kernel=engine)
        with pytest.raises(sim.SimInputError) as err:
            sim.advance(TEAM, cfg, S0, make(), 5)
        assert err.value.field == field, (engine, str(err.value))
        assert isinstance(err.value, ValueError)


@pytest.mark.parametrize("case", sorted(BAD_STATES))
def test_bad_states_rejected_by_both_engines(case):
    make, field = BAD_STATES[case]
    for engine in ENGINES:
        with pytest.raises(sim.SimInputError) as err:
            sim.step(TEAM, sim.SimConfig(use_kernel=engine), make(), U0)
        assert err.value.field == field, (engine, str(err.value))


def test_ground_wrench_checked():
    from cable_transport.model import GroundRobot
    team = dataclasses.replace(TEAM, ground=(GroundRobot(inertia=np.full(6, 2.0), grasp_L=np.array([0.3, 0.0, 0.0])),))
    s = sim.initial_state(team)
    with pytest.raises(sim.SimInputError) as err:
        sim.step(team, sim.SimConfig(), s, sim.hover_inputs(team, s), np.full((1, 6), np.nan))
    assert err.value.field == "ground_wrench[0]"


def _extreme_inputs(rng, m):
    """Valid but extreme: thrust beyond both limits, torques beyond their limits, mixed modes,
    attitude setpoints anywhere on SO(3) (incl. near-pi errors), large rate setpoints."""
    from cable_transport.geometry import so3_exp
    mode = rng.integers(0, 2, m)
    R_d = np.array([so3_exp(rng.normal(size=3) * 2.0) for _ in range(m)])
    return sim.UavInputs(mode=mode, thrust=rng.uniform(-20.0, 80.0, m), R_d=R_d,
                         omega_d_B=rng.normal(size=(m, 3)) * 20.0,
                         torque_B=rng.normal(size=(m, 3)) * 5.0)


def test_engines_agree_on_extreme_valid_inputs():
    """Same answer on every accepted input: 200 steps of extreme commands, e = 0.5."""
    if len(ENGINES) < 2:
        pytest.skip("numba not available")
    rng = np.random.default_rng(11)
    out = {}
    for engine in ENGINES:
        cfg = sim.SimConfig(restitution=0.5, use_kernel=engine)
        r = np.random.default_rng(11)
        s = S0
        ev = [0, 0]
        for _ in range(20):
            s, info = sim.advance(TEAM, cfg, s, _extreme_inputs(r, TEAM.m), 10)
            ev[0] += info.taut_events
            ev[1] += info.slack_events
        out[engine] = (s, info, ev)
    (a, ia, ea), (b, ib, eb) = out["off"], out["on"]
    assert ea == eb and ea[0] > 0
    for f in ("p_W", "R_WL", "v_W", "omega_W", "a_W", "R_WB", "v_uav_W", "omega_B", "thrust_actual"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), atol=1e-7, err_msg=f)
    np.testing.assert_array_equal(a.taut, b.taut)
    np.testing.assert_allclose(ia.tension, ib.tension, atol=1e-6)
    del rng


# ---------------------------------------------------------------------------------------------
# dt bound (finding 5)
# ---------------------------------------------------------------------------------------------
def test_dt_bound_closed_form_and_growth_figures():
    """Sampled double integrator with u = -kp theta - kd w held over dt: stable iff
    dt < min(2/kd, 2 kd/kp) (Jury); the issue's figures: growth 1.56 at 0.03 s, 4.24 at 0.05."""
    kp, kd = 1600.0, 80.0
    assert attitude_dt_max([kp] * 3, [kd] * 3) == pytest.approx(0.025, abs=1e-15)
    assert attitude_growth(0.03, kp, kd) == pytest.approx(1.56, abs=0.005)
    assert attitude_growth(0.05, kp, kd) == pytest.approx(4.24, abs=0.005)
    assert attitude_growth(0.0249, kp, kd) < 1.0 < attitude_growth(0.0251, kp, kd)
    # the other Jury condition binds when kd is small: 2 kd / kp
    assert attitude_dt_max([1600.0], [20.0]) == pytest.approx(0.025, abs=1e-15)
    assert attitude_dt_max([6400.0], [20.0]) == pytest.approx(2 * 20 / 6400, abs=1e-15)
    # with a motor lag: found numerically, and the spectral radius crosses 1 there
    d = attitude_dt_max([kp], [kd], tau=0.01)
    assert attitude_growth(0.999 * d, kp, kd, 0.01) < 1.0 < attitude_growth(1.001 * d, kp, kd, 0.01)
    assert sim_params(TEAM).dt_max == pytest.approx(0.025, abs=1e-15)


def _attitude_error_run(dt, n_steps, use_check=True):
    """One UAV of the default team hovering with its attitude setpoint 0.05 rad off: |omega_B|
    [rad/s] of that UAV after each step."""
    from cable_transport.geometry import so3_exp
    cfg = sim.SimConfig(dt=dt, use_kernel="off")
    R_d = U0.R_d.copy()
    R_d[0] = R_d[0] @ so3_exp(np.array([0.05, 0.0, 0.0]))
    u = dataclasses.replace(U0, R_d=R_d)
    s = S0
    errs = []
    P = sim_params(TEAM)
    for _ in range(n_steps):
        if use_check:
            s, _ = sim.step(TEAM, cfg, s, u)
        else:  # below the public API: what would happen without the bound
            s, _ = _step_with(_NumpyEngine, P, TEAM, cfg, s, u, None)
        errs.append(np.linalg.norm(s.omega_B[0]))
    return np.array(errs)


def test_dt_bound_is_enforced_at_the_boundary():
    """Below the bound the onboard loop converges and the step runs; above it advance refuses
    (ConfigError naming dt), and the loop would diverge."""
    d = sim_params(TEAM).dt_max
    w = _attitude_error_run(0.96 * d, 80)
    assert w[-10:].max() < 0.01 * w[:5].max()
    with pytest.raises(ConfigError) as err:
        sim.step(TEAM, sim.SimConfig(dt=1.04 * d), S0, U0)
    assert err.value.field == "dt"
    with pytest.raises(ConfigError):
        sim.check_dt(TEAM, sim.SimConfig(dt=d))
    sim.check_dt(TEAM, sim.SimConfig(dt=0.999 * d))
    # growth 1.11 per step at 1.04 d: the rate alternates sign every step and grows until the
    # torque saturates (a +-1.3 rad/s chatter), where below the bound it decays
    w = _attitude_error_run(1.04 * d, 80, use_check=False)
    assert w[-10:].min() > 0.5 * w[:5].max() and w[-10:].min() > 1.0
