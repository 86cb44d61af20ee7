"""Lockstep start-up: how often does a run lose a tick to the lockstep timeout (issue 14)?

Runs ``--runs`` short lockstep runs of a scenario (default B_pilot, 2 s of sim time, every node
its own process, as ct_demo runs it) one after the other, each in its own ROS domain
(``--domain-base`` + run index), under whatever load the machine has, and reports per run:
the lockstep timeouts (the run summary's ``sim_diagnostics``), the ticks and UAVs sim_node's
log names for them ("tick K: no command from UAV i, ..."), and which per-tick topics of the
recording carry tick 0 (``--per-uav-topics`` records /uav*/anchor_reference and
/uav*/command too, so a link of the controller chain that lost tick 0 shows as its topic
without tick 0).

    nice -n 19 .venv/bin/python bench/bench_startup.py --runs 20 [--out FILE.json]

Issue 14, load 8-21 on the 2-core VM: before the fix 2 of 20 runs timed out at tick 0 (every
UAV; the recording had no /task_space/command of tick 0), and in an interleaved A/B (40 runs
of ``--runs 1``, even ones with PYTHONPATH on a copy of the old sim_node/startup.py and
cable_transport_tools/demo.py) old 2/20 (no /anchor_references of tick 0), new 0/20.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

TIMEOUT_LINE = re.compile(r"tick (\d+): no command from (.*?) within lockstep_timeout_s")


def tick0_topics(mcap: Path) -> dict[str, bool]:
    """Every recorded topic whose messages carry a ``tick``: whether one has tick 0."""
    from cable_transport_tools.mcap_io import read_messages

    seen: dict[str, bool] = {}
    for topic, _t, msg in read_messages(mcap):
        tick = getattr(msg, "tick", None)
        if tick is None:
            continue
        seen[topic] = seen.get(topic, False) or int(tick) == 0
    return seen


def one_run(scenario: str, seconds: float, domain: int, per_uav: bool, keep: Path | None = None) -> dict:
    from cable_transport_tools.demo import run_scenario
    from cable_transport_tools.scenario import load_scenario

    sc = load_scenario(scenario)
    with tempfile.TemporaryDirectory(prefix="bench-startup-") as d:
        t0 = time.monotonic()
        err = ""
        try:
            s = run_scenario(sc, Path(d), duration_s=seconds, mode="lockstep", figures=False,
                             quiet=True, domain_id=domain, record_per_uav_topics=per_uav)
        except RuntimeError as exc:  # a failed run is a finding too: keep going
            s, err = {}, str(exc)
        wall = time.monotonic() - t0
        logs = next(Path(d, "logs").iterdir())
        sim_log = (logs / "sim_node.log").read_text(errors="replace")
        mcaps = sorted(Path(d).glob("*.mcap"))
        topics = tick0_topics(mcaps[0]) if mcaps else {}
        if keep is not None and (err or TIMEOUT_LINE.search(sim_log)):
            shutil.copytree(logs, keep / f"{logs.name}-domain{domain}")
    diag = s.get("sim_diagnostics", {})
    return {
        "domain": domain, "error": err, "wall_s": round(wall, 1),
        "lockstep_timeouts": int(diag.get("lockstep_timeouts", 0) or 0),
        "timeout_lines": [{"tick": int(m.group(1)), "missing": m.group(2)}
                          for m in TIMEOUT_LINE.finditer(sim_log)],
        "without_tick0": sorted(t for t, has in topics.items() if not has),
        "startup_lines": [ln.split("]: ", 1)[-1] for ln in sim_log.splitlines()
                          if "tick 0" in ln or "startup" in ln.lower()],
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--scenario", default="B_pilot")
    ap.add_argument("--domain-base", type=int, default=150)
    ap.add_argument("--per-uav-topics", action="store_true")
    ap.add_argument("--out", type=Path)
    ap.add_argument("--keep-logs", type=Path, metavar="DIR", help="copy the logs of runs with a timeout here")
    a = ap.parse_args(argv)
    runs = []
    for k in range(a.runs):
        r = one_run(a.scenario, a.seconds, a.domain_base + k % 20, a.per_uav_topics, a.keep_logs)
        runs.append(r)
        print(json.dumps({k: v for k, v in r.items() if k != "startup_lines"}), flush=True)
    bad = [r for r in runs if r["lockstep_timeouts"] or r["error"]]
    tick0 = [r for r in runs if any(t["tick"] == 0 for t in r["timeout_lines"])]
    total = {"runs": len(runs), "runs_with_timeouts": len(bad), "runs_with_tick0_timeout": len(tick0),
             "lockstep_timeouts": sum(r["lockstep_timeouts"] for r in runs),
             "failed_runs": sum(1 for r in runs if r["error"])}
    print(json.dumps(total), flush=True)
    if a.out:
        a.out.write_text(json.dumps({"total": total, "runs": runs}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
