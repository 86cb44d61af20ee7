"""Re-fly a recorded pilot session (``ct_demo --refly RUN.mcap``).

The scenario of RUN.mcap runs again through the whole graph, with its joy script replaced by
the recorded ``/joy``: ``ct_play RUN.mcap --topics /joy --by-stamp`` publishes each Joy when
the new run's ``/clock`` reaches the sim time it was stamped with, so the pilot's inputs come
at the same sim times whatever the new run's pace. The new run is recorded and reported like
any other, and compared with the original: how far the TRUE payload trajectories are apart on
the ticks both have (``compare.trajectory_difference``). A lockstep re-run of unchanged code
flies the same path up to the measurement noise's effect on the controllers (same seed) and
the moment each Joy reached the teleop filter.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Optional

from .compare import trajectory_difference
from .mcap_io import RecordingError, check_recording, read_metadata
from .playlist import make_playlist
from .procs import executable
from .runlog import load_run
from .scenario import load_scenario


def refly(original: Path, runs_dir: Path, duration_s: Optional[float] = None,
          **run_kwargs: Any) -> dict:
    """Run the re-flight; returns the new run's summary with ``refly`` (original, difference).

    Raises:
        RecordingError: RUN.mcap is not a complete recording, has no /joy or names no scenario.
    """
    from .demo import run_scenario

    check_recording(original)
    make_playlist(original, topics=['/joy'])          # raises if there is no /joy
    run = read_metadata(original).get('run', {})
    name = run.get('scenario')
    if not name:
        raise RecordingError(f'{original}: its metadata names no scenario (not a ct_demo run)')
    sc = dataclasses.replace(load_scenario(str(name)), joy_script=None)
    duration = duration_s if duration_s is not None else float(run.get('duration_s') or sc.duration_s)
    play = [executable('ct_play'), str(original), '--topics', '/joy', '--by-stamp', '-q']
    summary = run_scenario(sc, runs_dir, duration_s=duration, mode=run.get('mode'),
                           extra_processes=[('ct_play', play)], **run_kwargs)
    diff = trajectory_difference(load_run(original), load_run(runs_dir / summary['file']))
    summary['refly'] = {'original': str(original), **diff}
    return summary


def describe(summary: dict) -> str:
    r = summary['refly']
    if not r['common_ticks']:
        return f"  re-flown {r['original']}: no common ticks to compare"
    return (f"  re-flown {r['original']}: payload (true) {1e3 * r['median_m']:.3f} mm apart "
            f"(median), {1e3 * r['max_m']:.3f} mm at most, {1e3 * r['final_m']:.3f} mm at the "
            f"end, over {r['common_ticks']} ticks")
