"""Shared parts of the fault-injection suite: running scenario B with a fault, the figures of a
trial, and the result table (``{"faults": [{"name", "trials", "survived", "max_pos_err_m",
"recovery_s", "lockstep_timeouts", "data_lost_s", ...}]}``)."""
from __future__ import annotations

import math
import os
import platform
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

FULL = os.environ.get("CT_FAULTS") == "full"
HERE = Path(__file__).resolve().parent
INJECT = [sys.executable, str(HERE / "_inject.py")]
RECOVERY_BOUND_M = 5e-3  # [m] scenario B's tracking target: "recovered" = back under it for good

_DOMAIN = [int(os.environ.get("ROS_DOMAIN_ID", "30"))]
_DOMAIN_LOCK: list = [None]  # the lock file of the current run's domain (see tests/conftest.py)


def domain() -> int:
    """A fresh domain id per run (1..100), distinct from the session's and locked the way
    tests/conftest.py locks a session's, so that two suites running at once (make faults next
    to make test) never put two graphs on one domain."""
    from cable_transport_tools.multihost import claim_domain_id

    if _DOMAIN_LOCK[0] is not None:
        _DOMAIN_LOCK[0].close()
    _DOMAIN[0], _DOMAIN_LOCK[0] = claim_domain_id(_DOMAIN[0] + 41)
    return _DOMAIN[0]


def trials(full: int, short: int = 1) -> int:
    return full if FULL else short


@dataclass
class Trial:
    survived: bool
    max_pos_err_m: float | None = None
    recovery_s: float | None = None
    lockstep_timeouts: int = 0
    data_lost_s: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass
class Row:
    name: str
    trials: int
    survived: int
    max_pos_err_m: float | None
    recovery_s: float | None
    lockstep_timeouts: int
    data_lost_s: float | None
    details: dict[str, Any] = field(default_factory=dict)


RESULTS: list[Row] = []


def _worst(values: Sequence[float | None]) -> float | None:
    vals = [v for v in values if v is not None and math.isfinite(v)]
    return max(vals) if vals else None


def add_row(name: str, results: Sequence[Trial], **details: Any) -> Row:
    """One table row from a fault's trials (worst case of each figure)."""
    row = Row(name=name, trials=len(results), survived=sum(r.survived for r in results),
              max_pos_err_m=_worst([r.max_pos_err_m for r in results]),
              recovery_s=_worst([r.recovery_s for r in results]),
              lockstep_timeouts=max((r.lockstep_timeouts for r in results), default=0),
              data_lost_s=_worst([r.data_lost_s for r in results]),
              details={**details, "trials": [asdict(r) for r in results]})
    RESULTS.append(row)
    return row


def _fmt(v: float | None, scale: float = 1.0, unit: str = "") -> str:
    return "-" if v is None else f"{scale * v:.3g}{unit}"


def format_table(rows: Sequence[Row]) -> str:
    head = f"{'fault':44s} {'trials':>6s} {'survived':>8s} {'max err':>9s} {'recovery':>9s} {'timeouts':>8s} {'lost':>8s}"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r.name:44s} {r.trials:6d} {r.survived:8d} {_fmt(r.max_pos_err_m, 1e3, ' mm'):>9s} "
                     f"{_fmt(r.recovery_s, 1, ' s'):>9s} {r.lockstep_timeouts:8d} {_fmt(r.data_lost_s, 1, ' s'):>8s}")
    return "\n".join(lines)


def results_json(rows: Sequence[Row]) -> dict:
    load = os.getloadavg()
    return {"faults": [asdict(r) for r in rows],
            "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                        "load_average_at_end": [round(x, 2) for x in load]},
            "written": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "command": "make faults"}


def run_b(runs_dir: Path, duration_s: float, *, extra: Sequence[tuple[str, list[str]]] = (),
          monitor: Callable[[Any, float], None] | None = None, on_failure: str = "restart",
          scenario: str = "B_pilot", **kw: Any) -> tuple[dict | None, str]:
    """Scenario B (shortened) with the fault; (summary or None, status text). A run that ends
    in an error still leaves its partial summary (``latest.summary.json``)."""
    import json

    from cable_transport_tools.demo import run_scenario
    from cable_transport_tools.scenario import load_scenario

    try:
        s = run_scenario(load_scenario(scenario), runs_dir, duration_s=duration_s, domain_id=domain(),
                         figures=False, quiet=True, extra_processes=list(extra), monitor=monitor,
                         on_failure=on_failure, **kw)
        return s, s["status"]
    except RuntimeError as exc:
        latest = runs_dir / "latest.summary.json"
        s = json.loads(latest.read_text()) if latest.is_file() else None
        return s, str(exc)


def errors(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(t [s, sim], payload position error [m]) of a recording, as ct_report has it
    (cable_transport_tools.report.tracking_errors): the true payload position against the
    reference the task-space controller followed, held as the controllers hold it.

    ct_report extrapolated the newest reference for ever until it took the controllers' rule;
    while the teleop node is dead (a SIGKILL trial, several seconds before its restart
    publishes again) the controllers brake the stale reference to rest, and that figure grew
    with the outage (0.28 m/s x 8.8 s = 2.45 m in make faults) although the payload followed
    the braked reference within mm. And a teleop restart whose references the recorder missed
    read 222 mm: the followed reference is now taken from the task-space commands."""
    from cable_transport_tools.report import tracking_errors
    from cable_transport_tools.runlog import load_run

    t, e_p, _, _ = tracking_errors(load_run(path))
    return t, e_p


WARMUP_S = 1.0  # [s, sim] after the first reference, left out of the maximum (as ct_report does)


def max_error(t: np.ndarray, e_p: np.ndarray, warmup_s: float = WARMUP_S) -> float | None:
    """Largest error [m] from ``warmup_s`` after its first finite value (None if none)."""
    ok = np.isfinite(e_p)
    if not np.any(ok):
        return None
    sel = ok & (t >= t[ok][0] + warmup_s)
    return float(np.max(e_p[sel])) if np.any(sel) else None


def recovery_s(t: np.ndarray, e_p: np.ndarray, t_fault_end: float,
               bound: float = RECOVERY_BOUND_M) -> float | None:
    """Time after ``t_fault_end`` [s, sim] from which the error stays under ``bound``
    (0.0 if it never left it; None if it never came back)."""
    ok = np.isfinite(e_p)
    t, e = t[ok], e_p[ok]
    after = t >= t_fault_end
    if not np.any(after):
        return None
    above = np.nonzero(after & (e > bound))[0]
    if above.size == 0:
        return 0.0
    last = above[-1]
    if last == len(t) - 1:
        return None
    return float(t[last + 1] - t_fault_end)


def timeouts(summary: dict | None) -> int:
    if not summary:
        return 0
    return int(summary.get("sim_diagnostics", {}).get("lockstep_timeouts", 0) or 0)
