"""The measurement model (cable_transport.sim.sensors.measure): Gaussian noise of the configured
sigma on every measured field, a small random rotation of the configured sigma on every
attitude, nothing else changed, the same result for the same seed (fixed seeds)."""
from __future__ import annotations

import dataclasses

import numpy as np

from cable_transport.geometry import so3_log
from cable_transport.model import default_team
from cable_transport.sim.integrator import initial_state
from cable_transport.sim.sensors import measure
from cable_transport.sim.state import SimConfig

TEAM = default_team()
SIGMA = dict(sigma_position=1e-3, sigma_velocity=5e-3, sigma_attitude=np.deg2rad(0.1), sigma_rate=0.01)
VEC = {"p_W": "sigma_position", "a_W": "sigma_position", "v_W": "sigma_velocity",
       "v_uav_W": "sigma_velocity", "omega_W": "sigma_rate", "omega_B": "sigma_rate"}


def _state():
    s = initial_state(TEAM)
    rng = np.random.default_rng(1)  # non-zero velocities and rates, so "unchanged" means something
    return dataclasses.replace(s, v_W=rng.normal(size=3), omega_W=rng.normal(size=3),
                               v_uav_W=rng.normal(size=s.v_uav_W.shape), omega_B=rng.normal(size=s.omega_B.shape))


def test_noise_has_the_configured_sigma_per_field() -> None:
    s, cfg, rng = _state(), SimConfig(**SIGMA), np.random.default_rng(5)
    draws = [measure(s, cfg, rng) for _ in range(1500)]
    for field, sigma_name in VEC.items():
        err = np.array([np.asarray(getattr(d, field)) - getattr(s, field) for d in draws]).reshape(len(draws), -1)
        sigma = SIGMA[sigma_name]
        assert abs(err.mean()) < 4 * sigma / np.sqrt(err.size), field
        assert np.allclose(err.std(axis=0), sigma, rtol=0.12), field  # every component
        corr = np.corrcoef(err.T)  # components independent of each other
        assert np.max(np.abs(corr - np.eye(len(corr)))) < 0.15, field
    for field in ("R_WL", "R_WB"):
        R0 = np.asarray(getattr(s, field)).reshape(-1, 3, 3)
        eta = np.array([[so3_log(Ri @ R0i.T) for Ri, R0i in zip(np.asarray(getattr(d, field)).reshape(-1, 3, 3), R0)]
                        for d in draws]).reshape(len(draws), -1)
        assert np.allclose(eta.std(axis=0), SIGMA["sigma_attitude"], rtol=0.12), field
        for Ri in np.asarray(getattr(draws[0], field)).reshape(-1, 3, 3):
            assert np.allclose(Ri @ Ri.T, np.eye(3), atol=1e-12) and np.linalg.det(Ri) > 0
    d = draws[0]
    assert np.array_equal(d.tension, s.tension) and np.array_equal(d.taut, s.taut) and d.t == s.t
    # noise of two fields is independent (not the same draws reused)
    e1 = np.array([x.p_W - s.p_W for x in draws])[:, 0]
    e2 = np.array([x.v_W - s.v_W for x in draws])[:, 0]
    assert abs(np.corrcoef(e1, e2)[0, 1]) < 0.15


def test_zero_sigma_copies_and_seed_repeats() -> None:
    s = _state()
    exact = measure(s, SimConfig(), np.random.default_rng(0))
    for field in (*VEC, "R_WL", "R_WB"):
        a = np.asarray(getattr(exact, field))
        assert np.array_equal(a, getattr(s, field)) and a is not getattr(s, field), field
    cfg = SimConfig(**SIGMA)
    a, b = measure(s, cfg, np.random.default_rng(9)), measure(s, cfg, np.random.default_rng(9))
    for field in (*VEC, "R_WL", "R_WB"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    assert not np.array_equal(measure(s, cfg, np.random.default_rng(10)).p_W, a.p_W)
