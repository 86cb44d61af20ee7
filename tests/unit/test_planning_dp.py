"""Paper 2's dynamic programming (31)-(32) against brute-force enumeration, the planner's path
constraints, the case studies' regression values, and bad configuration."""

from __future__ import annotations

import copy
from itertools import product

import numpy as np
import pytest
import yaml

from cable_transport.errors import ConfigError
from cable_transport.planning import dp
from cable_transport.planning.planner import plan
from cable_transport.planning.problem import CASES, load_problem, problem_from_dict

T = 0.5
PHIDOT = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
PHI = np.arange(0.0, 3.01, 0.5)  # T * dphidot = 0.5 = h: the lattice is closed under (31)


def _brute(stage, bc, amax):
    """Every (phi_0, phidot_0..phidot_{K-1}) sequence on the lattice, exhaustively."""
    K = stage.shape[0]
    best = np.inf
    for i0, js in product(range(len(PHI)), product(range(len(PHIDOT)), repeat=K)):
        pd = PHIDOT[list(js)]
        if (bc.phi0 is not None and PHI[i0] != bc.phi0) or (bc.phidot0 is not None and pd[0] != bc.phidot0) \
                or (bc.phidotf is not None and pd[-1] != bc.phidotf):
            continue
        if amax is not None and np.any(np.abs(np.diff(pd)) / T > amax + 1e-9):
            continue
        idx = i0 + np.concatenate([[0], np.cumsum(np.round(T * pd / 0.5).astype(int))[:-1]])
        if idx.min() < 0 or idx.max() >= len(PHI) or (bc.phif is not None and PHI[idx[-1]] != bc.phif):
            continue
        best = min(best, float(np.sum(T * stage[np.arange(K), idx])))
    return best


@pytest.mark.parametrize("bc", [dp.Boundary(), dp.Boundary(phi0=1.0), dp.Boundary(phif=2.0),
                                dp.Boundary(phidot0=None, phidotf=None), dp.Boundary(phi0=0.5, phif=2.5)])
@pytest.mark.parametrize("amax", [None, 2.0, 4.0])
def test_dp_equals_brute_force_on_an_aligned_grid(bc, amax):
    rng = np.random.default_rng(7)
    stage = rng.uniform(0.0, 10.0, (5, len(PHI)))
    stage[2, 3] = np.inf  # an excluded state
    grid = dp.Grid(PHI, PHIDOT, T)
    assert grid.aligned
    res = dp.solve(stage, grid, bc, amax)
    ref = _brute(stage, bc, amax)
    assert res.ok == np.isfinite(ref)
    if res.ok:
        assert res.J == pytest.approx(ref, rel=1e-12)
        # the reported path is feasible and costs J
        idx = np.round((res.phi - PHI[0]) / 0.5).astype(int)
        assert res.J == pytest.approx(float(np.sum(T * stage[np.arange(5), idx])), rel=1e-12)
        assert np.allclose(res.phi[1:], res.phi[:-1] + T * res.phidot[:-1])
        if amax is not None:
            assert np.all(np.abs(np.diff(res.phidot)) / T <= amax + 1e-9)
        for v, want in ((res.phidot[0], bc.phidot0), (res.phidot[-1], bc.phidotf), (res.phi[0], bc.phi0), (res.phi[-1], bc.phif)):
            if want is not None:
                assert v == pytest.approx(want)


def test_dp_reports_infeasibility_as_a_status():
    stage = np.full((4, len(PHI)), np.inf)
    res = dp.solve(stage, dp.Grid(PHI, PHIDOT, T))
    assert not res.ok and res.J == np.inf
    with pytest.raises(ValueError, match="phidot0"):
        dp.solve(np.zeros((4, len(PHI))), dp.Grid(PHI, PHIDOT, T), dp.Boundary(phidot0=0.3))


def test_plan_path_obeys_the_constraints_of_31():
    prob = load_problem("case1").with_grid(153, 21)
    r = plan(prob)
    assert r.ok and not r.aligned
    assert np.allclose(r.phi[1:], r.phi[:-1] + prob.T * r.phidot[:-1], atol=1e-12)
    assert np.all((r.phi >= prob.phi_min - 1e-12) & (r.phi <= prob.phi_max + 1e-12))
    assert np.all(np.abs(r.phidot) <= prob.phidot_max + 1e-12)
    assert r.phidot[0] == 0.0 and r.phidot[-1] == 0.0
    assert np.all(r.tensions >= 2.0 - 1e-9) and np.all(r.tensions <= 60.0 + 1e-9)
    assert np.allclose(r.h_oa + r.h_og, r.h_od, atol=1e-8)  # constraint 1) of (31)
    assert r.J_path == pytest.approx(r.J, rel=1e-4)  # interpolated DP value vs exact path cost


# Regression values on a 153 x 21 grid (J [N^2 s], phi(0) [rad]); the grid-refinement study in
# docs/PAPER2_RESULTS.md shows these within 0.01 % of the 1217 x 161 values.
@pytest.mark.parametrize("case, J, phi0", [("case1", 2029.41796, 0.05), ("case2", 138.697591, 0.490231)])
def test_case_study_regression_values(case, J, phi0):
    r = plan(load_problem(case).with_grid(153, 21))
    assert r.J == pytest.approx(J, rel=1e-5)
    assert r.phi0 == pytest.approx(phi0, abs=1e-5)


def test_phiddot_bound_and_fixed_start():
    base = yaml.safe_load(CASES["case1"].read_text())
    d = copy.deepcopy(base)
    d.update(grid=[77, 21], phiddot_max=4.0, phi={"min": 0.05, "max_deg": 90, "start": 0.5})
    r = plan(problem_from_dict(d))
    assert r.ok
    assert r.phi0 == pytest.approx(0.5, abs=0.5 * (np.pi / 2 - 0.05) / 76)
    assert np.all(np.abs(np.diff(r.phidot)) / 0.05 <= 4.0 + 1e-9)


@pytest.mark.parametrize("patch, field", [
    ({"weights": [0.9, 0.1]}, "weights"),
    ({"weights": [0.0, 0.0, 1.0]}, "weights"),
    ({"weights": [0.9, -0.1, 0.0]}, "weights[1]"),
    ({"grid": [100, 20]}, "grid"),
    ({"T": 0}, "T"),
    ({"grid": [77, 11], "phiddot_max": 2.0}, "phiddot_max"),  # 2 * 0.05 < the phidot step 0.4
    ({"volume": {"kind": "cube"}}, "volume.kind"),
    ({"phi": {"min": 1.0, "max": 0.5}}, "phi.min"),
    ({"phi": {"min": 0.05, "max_deg": 90, "start": 2.0}}, "phi.start"),
    ({"phidot": {"max": 2.0, "start": 3.0}}, "phidot.start"),
    ({"formation": {"azimuth_deg": [0, 120]}}, "formation.azimuth_deg"),
    ({"colour": "red"}, "colour"),
    ({"team": "no_such_team.yaml"}, "no_such_team.yaml"),
    ({"trajectory": {"start": [0, 0], "duration": 13}}, "trajectory.start"),
    ({"trajectory": {"start": [0, 0, 0], "duration": 5, "segments": [{"t0": 0, "t1": 6, "to": [1, 0, 0]}]}},
     "trajectory.segments[0]"),
])
def test_bad_problem_names_the_field(patch, field):
    d = yaml.safe_load(CASES["case1"].read_text())
    d.update(patch)
    with pytest.raises(ConfigError) as e:
        problem_from_dict(d)
    assert field in str(e.value)


def test_team_without_ground_robots(tmp_path):
    """Three symmetric cables alone lift the object (equal tensions, zero ground wrench), but
    cannot also push it sideways: the 6-D object wrench has no 3-tension solution."""
    team = yaml.safe_load((CASES["case1"].parent / "hetero_sec4.yaml").read_text())
    del team["ground_robots"]
    (tmp_path / "team.yaml").write_text(yaml.safe_dump(team))
    d = yaml.safe_load(CASES["case1"].read_text())
    lift = {**d["trajectory"], "duration": 1.0, "segments": [{"t0": 0.0, "t1": 1.0, "to": [0.0, 0.0, 1.0]}],
            "rotations": []}
    d.update(team=str(tmp_path / "team.yaml"), grid=[9, 5], trajectory=lift)
    r = plan(problem_from_dict(d))
    assert r.ok
    assert np.allclose(r.tensions, r.tensions[:, :1], rtol=1e-6) and np.allclose(r.h_og, 0.0, atol=1e-6)
    d["trajectory"] = {**lift, "segments": [{"t0": 0.0, "t1": 1.0, "to": [1.0, 0.0, 0.5]}]}
    r = plan(problem_from_dict(d))
    assert r.status == "infeasible" and r.phi.size == 0 and r.phi0 is None and r.J == np.inf


def test_ground_input_bounds():
    """Loose bounds on u_g change nothing, tight ones raise J and hold |u_g| <= bound, too
    tight ones make the plan infeasible; UAV input bounds are refused with the reason."""
    d = yaml.safe_load(CASES["case1"].read_text())
    d.update(grid=[9, 5], trajectory={"start": [0, 0, 0.5], "duration": 1.0,
                                      "segments": [{"t0": 0.0, "t1": 1.0, "to": [0.3, 0.0, 0.8]}]})
    free = plan(problem_from_dict(d))
    d["input_bounds"] = {"ground": {"lo": [-1e3] * 6, "hi": [1e3] * 6}}
    loose = plan(problem_from_dict(d))
    assert loose.J == pytest.approx(free.J, rel=1e-7)
    d["input_bounds"] = {"ground": {"lo": [-4.0] * 6, "hi": [4.0] * 6}}
    prob = problem_from_dict(d)
    tight = plan(prob)
    assert tight.ok and tight.J > free.J
    s = prob.trajectory.sample(tight.t)  # u_g = M_g vdot_g + h_g, in the object (grasp) frame
    for j, g in enumerate(prob.team.ground):
        r = np.einsum("kij,j->ki", s["R"], g.r_g_o)
        acc = s["vdot"][:, :3] - np.cross(s["vdot"][:, 3:], r) - np.cross(s["v"][:, 3:], np.cross(s["v"][:, 3:], r))
        u = np.hstack([acc, s["vdot"][:, 3:]]) @ g.inertia.T + tight.h_g[:, 6 * j:6 * j + 6]
        u_o = np.hstack([np.einsum("kji,kj->ki", s["R"], u[:, :3]), np.einsum("kji,kj->ki", s["R"], u[:, 3:])])
        assert np.abs(u_o).max() <= 4.0 + 1e-6
    d["input_bounds"] = {"ground": {"lo": [-0.5] * 6, "hi": [0.5] * 6}}
    assert plan(problem_from_dict(d)).status == "infeasible"
    d["input_bounds"] = {"uav": {"lo": [0] * 6, "hi": [1] * 6}}
    with pytest.raises(ConfigError, match="input_bounds.uav"):
        problem_from_dict(d)
