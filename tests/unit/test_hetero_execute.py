"""Executing a paper-2 plan: the follower, the planned-formation anchors, the online split (equal to
the planner's), and the plan flown closed loop in the core simulator with measurement noise."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from cable_transport.errors import ConfigError
from cable_transport.hetero.closed_loop import run, team_at_plan_start
from cable_transport.hetero.execute import PlanFollower, allocate, hetero_team_from_team, planned_anchors
from cable_transport.hetero.team import sec4_team
from cable_transport.model import load_team
from cable_transport.planning.allocation import Weights
from cable_transport.planning.planner import plan
from cable_transport.planning.problem import CASES, problem_from_dict
from cable_transport.sim.state import SimConfig
from cable_transport_tools.plan import plan_json

SIM_TEAM = Path(CASES["case1"]).parent / "hetero_sec4_sim.yaml"
NOISE = dict(sigma_position=0.001, sigma_velocity=0.005, sigma_attitude=0.001745, sigma_rate=0.01)


def _plan(case: str, grid=(609, 81), phiddot_max: float | None = 1.0):
    """A plan the UAVs can fly: |phiddot| <= 1 rad/s^2 (the paper's plans have no bound and
    jump phidot by up to 2 rad/s in one 50 ms step: 40 m/s^2 at the UAVs; J rises by 0.01 %)."""
    d = yaml.safe_load(CASES[case].read_text())
    d.update(grid=list(grid), phiddot_max=phiddot_max)
    prob = problem_from_dict(d, CASES[case].parent)
    r = plan(prob)
    return prob, r, plan_json(prob, r)


@pytest.fixture(scope="module")
def case1():
    return _plan("case1")


def test_the_two_team_files_describe_one_team():
    a, b = hetero_team_from_team(load_team(SIM_TEAM)), sec4_team()
    assert a.obj.mass == b.obj.mass and np.allclose(a.obj.inertia_o, b.obj.inertia_o)
    assert np.allclose(a.r_a_o, b.r_a_o) and np.allclose(a.r_g_o, b.r_g_o)
    assert np.allclose(a.cable_lengths, b.cable_lengths)
    assert np.allclose(a.bounds.t_min, b.bounds.t_min) and np.allclose(a.bounds.t_max, b.bounds.t_max)
    for ua, ub in zip(a.uavs, b.uavs):
        assert ua.mass == ub.mass and np.allclose(ua.inertia_B, ub.inertia_B)
    for ga, gb in zip(a.ground, b.ground):
        assert np.allclose(ga.inertia, gb.inertia)


def test_follower_passes_through_the_plan(case1):
    prob, r, doc = case1
    f = PlanFollower(doc)
    phis = np.array([f.formation(t).phi for t in r.t])
    assert np.allclose(phis, r.phi, atol=1e-12)
    # derivatives of the C2 spline are consistent; phidot is 0 at both ends (rest to rest)
    ts = np.linspace(0.3, 12.7, 500)
    h = 1e-5
    for t in ts[::25]:
        fs = f.formation(t)
        assert fs.phidot == pytest.approx((f.formation(t + h).phi - f.formation(t - h).phi) / (2 * h), abs=1e-6)
        assert fs.phiddot == pytest.approx((f.formation(t + h).phidot - f.formation(t - h).phidot) / (2 * h), abs=1e-4)
    assert f.formation(0.0).phidot == 0.0 and f.formation(13.0).phidot == 0.0
    ref = f.reference(7.5)
    s = prob.trajectory.sample(np.array([7.5]))
    assert np.allclose(ref.p_W, s["p"][0]) and np.allclose(ref.R_WL, s["R"][0])


def test_follower_rejects_bad_plans(case1):
    _, _, doc = case1
    for key in ("phi", "trajectory"):
        bad = {k: v for k, v in doc.items() if k != key}
        with pytest.raises(ConfigError, match=key):
            PlanFollower(bad)
    with pytest.raises(ConfigError, match="status"):
        PlanFollower({**doc, "status": "infeasible"})
    with pytest.raises(ConfigError, match="plan.phi"):
        PlanFollower({**doc, "phi": [float("nan")] * len(doc["phi"])})


def test_planned_anchors_are_a_consistent_trajectory(case1):
    """adot and addot of planned_anchors are the time derivatives of a (central differences)."""
    _, _, doc = case1
    f = PlanFollower(doc)
    team = team_at_plan_start(load_team(SIM_TEAM), f)
    h = 1e-4
    for t in (1.025, 5.325, 6.125, 7.425):  # mid-way between the spline knots (phi''' jumps there)
        a = lambda s: planned_anchors(team, f.theta, f.reference(s), f.formation(s))  # noqa: E731
        a0, ad, add, n, _ = a(t)
        assert np.allclose(ad, (a(t + h)[0] - a(t - h)[0]) / (2 * h), atol=1e-6)
        assert np.allclose(add, (a(t + h)[1] - a(t - h)[1]) / (2 * h), atol=1e-4)
        # the cables leave the object at the planned angle phi from its z axis (34)
        assert np.allclose(n @ f.reference(t).R_WL[:, 2], np.cos(f.formation(t).phi))


def test_online_split_equals_the_planner_split(case1):
    """At the plan's samples (reference pose, planned formation, inverse-dynamics wrench) the
    online allocation returns the planner's tensions and ground wrenches."""
    prob, r, doc = case1
    f = PlanFollower(doc)
    team = team_at_plan_start(load_team(SIM_TEAM), f)
    ht = hetero_team_from_team(team)
    for k in (0, 40, 100, 130, 200, 250):
        ref = f.reference(r.t[k])
        n = planned_anchors(team, f.theta, ref, f.formation(r.t[k]))[3]
        split = allocate(ht, Weights(*doc["weights"]), ref.R_WL, n, r.h_od[k])
        assert split.ok and split.residual < 1e-9
        assert np.allclose(split.tensions, r.tensions[k], atol=1e-8)
        assert np.allclose(split.h_g.ravel(), r.h_g[k], atol=1e-8)
    bad = allocate(ht, Weights(0.9, 0.1, 0.0), np.eye(3), np.full((3, 3), np.nan), np.zeros(6))
    assert not bad.ok and np.all(np.isfinite(bad.tensions))


@pytest.mark.parametrize("case", ["case1", "case2"])
def test_plan_flown_closed_loop_with_noise(case):
    """The whole 13 s task, noise as in paper 1's scenarios, 100 Hz control, 1 kHz physics."""
    _, r, doc = _plan(case)
    rec = run(load_team(SIM_TEAM), PlanFollower(doc), Weights(*doc["weights"]), SimConfig(dt=1e-3, **NOISE))
    assert rec.pos_err.max() < 5e-3  # measured 0.8 mm (case 1)
    assert np.degrees(rec.rot_err.max()) < 0.5  # measured 0.08 deg
    assert np.abs(rec.phi_exec - rec.phi_plan).max() < 0.01  # measured 0.005 rad
    assert rec.tensions.min() >= 2.0 - 0.5 and rec.tensions.max() <= 60.0  # true tensions, with noise
    plan_share = r.h_oa[:, 2] / r.h_od[:, 2]
    assert np.nanmean(rec.uav_share) == pytest.approx(np.mean(plan_share), abs=0.02)
