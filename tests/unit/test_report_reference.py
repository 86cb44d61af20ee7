"""ct_report's reference at the state times follows the controllers (conversions.held_reference,
as ReferenceTracker): the newest reference extrapolated for up to REFERENCE_COAST_S (0.1 s),
then braked to rest and held (a dead teleop node used to read as metres of tracking error)."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from cable_transport_tools.report import reference_at, reference_timeout_s
from controller_node.conversions import REFERENCE_COAST_S, STALE_BRAKE_LINEAR


def _run(params=None):
    return SimpleNamespace(metadata={"params": params or {}}, ref_t=np.array([1.0]),
                           ref_p=np.array([[0.0, 0.0, 1.0]]), ref_q=np.array([[1.0, 0.0, 0.0, 0.0]]),
                           ref_v=np.array([[0.3, 0.0, 0.0, 0.0, 0.0, 0.0]]), ref_a=np.zeros((1, 6)))


def test_extrapolated_then_braked_to_rest_and_held():
    run = _run()
    assert reference_timeout_s(run) == pytest.approx(0.5)   # the parameter's default
    c, a = REFERENCE_COAST_S, STALE_BRAKE_LINEAR
    t = np.array([0.5, 1.0 + 0.5 * c, 1.0 + c, 1.0 + c + 0.2, 10.0])
    p, R, ok = reference_at(run, t)
    assert ok.tolist() == [False, True, True, True, True] and np.isnan(p[0]).all()
    assert p[1, 0] == pytest.approx(0.3 * 0.5 * c) and p[2, 0] == pytest.approx(0.3 * c)
    # 0.3 m/s braked at 0.5 m/s^2: 0.6 s and 0.09 m to rest
    assert p[3, 0] == pytest.approx(0.3 * c + 0.3 * 0.2 - 0.5 * a * 0.04)
    assert p[4, 0] == pytest.approx(0.3 * c + 0.3 ** 2 / (2 * a))  # held there, not 2.7 m on
    np.testing.assert_allclose(R[4], np.eye(3))


def test_the_runs_own_timeout_and_never():
    run = _run({"task_space_controller": {"reference_timeout_s": 0.05}})
    assert reference_timeout_s(run) == pytest.approx(0.05)
    p, _, _ = reference_at(run, np.array([10.0]))  # braked from the timeout, shorter than the coast
    assert p[0, 0] == pytest.approx(0.3 * 0.05 + 0.09)
    p, _, _ = reference_at(run, np.array([10.0]), timeout_s=0.0)  # 0: extrapolated for ever
    assert p[0, 0] == pytest.approx(0.3 * 9.0)
