"""ct_report's reference at the state times follows the controllers' ReferenceTracker: the
newest reference extrapolated while fresh, braked to rest once older than the run's
reference_timeout_s (a dead teleop node used to read as metres of tracking error)."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from cable_transport_tools.report import reference_at, reference_timeout_s


def _run(params=None):
    return SimpleNamespace(metadata={"params": params or {}}, ref_t=np.array([1.0]),
                           ref_p=np.array([[0.0, 0.0, 1.0]]), ref_q=np.array([[1.0, 0.0, 0.0, 0.0]]),
                           ref_v=np.array([[0.3, 0.0, 0.0, 0.0, 0.0, 0.0]]), ref_a=np.zeros((1, 6)))


def test_fresh_extrapolated_then_braked_to_rest_and_held():
    run = _run()
    assert reference_timeout_s(run) == pytest.approx(0.5)   # the parameter's default
    t = np.array([0.5, 1.2, 1.5, 1.7, 10.0])
    p, R, ok = reference_at(run, t)
    assert ok.tolist() == [False, True, True, True, True] and np.isnan(p[0]).all()
    assert p[1, 0] == pytest.approx(0.06) and p[2, 0] == pytest.approx(0.15)
    # 0.3 m/s braked at 0.5 m/s^2 from 1.5 s: 0.6 s and 0.09 m to rest
    assert p[3, 0] == pytest.approx(0.15 + 0.3 * 0.2 - 0.25 * 0.04)
    assert p[4, 0] == pytest.approx(0.15 + 0.09)              # held there, not 2.7 m on
    np.testing.assert_allclose(R[4], np.eye(3))


def test_the_runs_own_timeout_and_never():
    run = _run({"task_space_controller": {"reference_timeout_s": 0.2}})
    assert reference_timeout_s(run) == pytest.approx(0.2)
    p, _, _ = reference_at(run, np.array([10.0]))
    assert p[0, 0] == pytest.approx(0.06 + 0.09)
    p, _, _ = reference_at(run, np.array([10.0]), timeout_s=0.0)  # 0: extrapolated for ever
    assert p[0, 0] == pytest.approx(0.3 * 9.0)
