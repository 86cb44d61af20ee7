"""controller_node's ReferenceTracker: a late reference is extrapolated for up to
REFERENCE_COAST_S and braked after (it used to fly on at the last rates for the whole
reference_timeout_s); stale is counted only past the timeout; older references are refused."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip('rclpy')

from cable_transport.control.task_space import PayloadReference  # noqa: E402
from controller_node.common import ReferenceTracker  # noqa: E402
from controller_node.conversions import REFERENCE_COAST_S  # noqa: E402


def _ref(v=0.3, a=0.5):
    z = np.zeros(3)
    return PayloadReference(p_W=np.zeros(3), R_WL=np.eye(3), v_W=np.array([v, 0, 0]), omega_W=z,
                            a_W=np.array([a, 0, 0]), omegadot_W=z)


def test_coast_then_brake_and_stale_after_the_timeout():
    tr = ReferenceTracker(0.5)
    assert tr.at(0.0, 'first') == ('first', True)
    assert tr.update(_ref(), 1.0)
    c = REFERENCE_COAST_S
    r, stale = tr.at(1.0 + c)
    assert not stale and r.p_W[0] == pytest.approx(0.3 * c + 0.25 * c * c)  # 2nd order
    r, stale = tr.at(1.3)
    v_c = 0.3 + 0.5 * c
    assert not stale and r.v_W[0] < v_c          # braking, not accelerating on
    assert r.p_W[0] < 0.3 * 0.3 + 0.25 * 0.09     # short of the extrapolation
    r, stale = tr.at(1.6)
    assert stale and tr.stale_now
    r, _ = tr.at(100.0)
    assert r.v_W[0] == 0.0 and np.isfinite(r.p_W).all()
    assert not tr.update(_ref(), 0.9)            # older than the one in use: refused
    assert tr.update(_ref(v=0.0, a=0.0), 2.0)
    r, stale = tr.at(2.01)
    assert not stale and r.p_W[0] == 0.0


def test_timeout_zero_extrapolates_for_ever():
    tr = ReferenceTracker(0.0)
    tr.update(_ref(a=0.0), 0.0)
    r, stale = tr.at(10.0)
    assert not stale and r.p_W[0] == pytest.approx(3.0)
