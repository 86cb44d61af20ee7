"""Multi-host tests: network namespaces on this machine as separate hosts.

Every test here is marked ``multihost`` and skipped, with the reason, where namespaces cannot
be created (not root, no ``ip``). Only the short ones run in the default ``make test``; the
measurement runs (marked ``multihost_full``) are deselected unless ``CT_MULTIHOST=1``
(``make multihost``), which also prints their table at the end and, with
``CT_MULTIHOST_RESULTS=<path>``, writes the figures there.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from cable_transport_tools.netns import unavailable_reason

FULL = os.environ.get("CT_MULTIHOST") == "1"
RESULTS: dict = {}  # filled by the full measurement fixture, printed at the end


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "multihost: runs nodes in network namespaces (needs root)")
    config.addinivalue_line("markers", "multihost_full: multi-host measurement runs "
                                       "(minutes; only with CT_MULTIHOST=1, make multihost)")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    here = Path(__file__).resolve().parent
    mine = [it for it in items if here in Path(str(it.path)).resolve().parents]
    reason = unavailable_reason() if mine else None
    keep, drop = [], []
    for it in items:
        if it in mine:
            it.add_marker(pytest.mark.multihost)
            if it.get_closest_marker("multihost_full") and not FULL:
                drop.append(it)
                continue
            if reason:
                it.add_marker(pytest.mark.skip(reason=reason))
        keep.append(it)
    if drop:
        config.hook.pytest_deselected(items=drop)
        items[:] = keep


@pytest.fixture(scope="session")
def multihost_results() -> dict:
    """The measurement's figures, for the table at the end of the session."""
    return RESULTS


def pytest_terminal_summary(terminalreporter, exitstatus: int, config: pytest.Config) -> None:  # noqa: ANN001
    if not RESULTS:
        return
    from cable_transport_tools.multihost import format_table

    tr = terminalreporter
    tr.section("multi-host: scenario B, lockstep unless named")
    for line in format_table(RESULTS).splitlines():
        tr.write_line(line)
    m = RESULTS.get("machine", {})
    tr.write_line(f"machine: {m.get('cpus')} cores shared with other developers' work; load "
                  f"average {m.get('load_avg_1min', 0):.2f} at the start, "
                  f"{m.get('load_avg_1min_end', 0):.2f} at the end")
    out = os.environ.get("CT_MULTIHOST_RESULTS")
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(json.dumps(RESULTS, indent=2, sort_keys=True, default=float) + "\n")
        tr.write_line(f"wrote {out}")
