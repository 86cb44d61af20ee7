"""ct_report's thrust-loss recovery figure (issue 16) on error series of known shape."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from cable_transport_tools.report import RECOVERY_BOUND_M, _thrust_loss_text, thrust_loss_recovery


def _run(uav="0", window="4,4.2"):
    return SimpleNamespace(sim_diagnostics={"thrust_loss_uav": uav, "thrust_loss_window_s": window})


T = np.round(np.arange(0.0, 8.0, 0.01), 10)


def test_recovery_is_the_time_from_restore_until_the_error_stays_under_the_bound():
    e = np.full(T.shape, 1e-3)
    e[(T >= 4.0) & (T < 4.9)] = 0.02          # the fault, felt until 4.9 s
    e[np.isclose(T, 4.5)] = 1e-3              # a dip under the bound does not count
    ok = np.ones(T.shape, dtype=bool)
    r = thrust_loss_recovery(_run(), T, e, ok)
    assert r["uav"] == 0 and r["window_s"] == [4.0, 4.2] and r["bound_m"] == RECOVERY_BOUND_M
    assert r["recovery_s"] == pytest.approx(0.7, abs=1e-9)   # first sample under for good: 4.9 s
    assert r["max_err_m"] == pytest.approx(0.02) and r["settled_err_m"] == pytest.approx(1e-3)
    assert "0.70 s after the restore" in _thrust_loss_text(r)


def test_not_recovered_no_fault_and_nan_samples():
    ok = np.ones(T.shape, dtype=bool)
    e = np.where(T >= 4.0, 0.02, 1e-3)        # never back
    r = thrust_loss_recovery(_run(), T, e, ok)
    assert r["recovery_s"] is None and "NOT back under" in _thrust_loss_text(r)
    assert thrust_loss_recovery(_run(uav="-1"), T, e, ok) is None
    assert thrust_loss_recovery(SimpleNamespace(sim_diagnostics={}), T, e, ok) is None
    e = np.full(T.shape, 1e-3)
    e[::7] = np.nan                           # samples without a reference: left out, never NaN
    r = thrust_loss_recovery(_run(), T, e, ok)
    assert r["recovery_s"] == 0.0 and np.isfinite(r["max_err_m"]) and np.isfinite(r["settled_err_m"])
