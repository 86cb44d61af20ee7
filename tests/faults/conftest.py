"""Fault-injection suite (issue 14): each fault through the real graph, separate processes.

``make faults`` (``CT_FAULTS=full``) runs every trial of every class and writes
``bench/results/faults.json`` (or ``CT_FAULTS_RESULTS``); the default ``make test`` runs one
short trial per class (``FULL`` False: fewer trials, a few seconds of sim time) so the suite
cannot rot. Either way the table (one row per fault) is printed at the end of the session.
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _suite  # noqa: E402


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "faults: fault-injection trials through the graph")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    here = Path(__file__).resolve().parent
    for it in items:
        if here in Path(str(it.path)).resolve().parents:
            it.add_marker(pytest.mark.faults)


def pytest_terminal_summary(terminalreporter, exitstatus: int, config: pytest.Config) -> None:  # noqa: ANN001
    if not _suite.RESULTS:
        return
    tr = terminalreporter
    tr.section(f"fault injection ({'full' if _suite.FULL else 'short subset'}), scenario B, lockstep")
    for line in _suite.format_table(_suite.RESULTS).splitlines():
        tr.write_line(line)
    if _suite.FULL:
        out = Path(os.environ.get("CT_FAULTS_RESULTS", "bench/results/faults.json"))
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(_suite.results_json(_suite.RESULTS), indent=1))
        tr.write_line(f"written: {out}")
