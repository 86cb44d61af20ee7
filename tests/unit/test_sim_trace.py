"""sim_node's timing trace (sim_node/sim_node/trace.py, CT_SIM_TRACE) and what
bench/trace_realtime.py makes of it: a missed tick is attributed to what preceded it."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from sim_node.trace import ENV, Trace

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / 'bench'))
from trace_realtime import analyse  # noqa: E402

T = 0.02  # [s] 50 Hz


def _fire(times, work, cpu=None):
    cpu = work if cpu is None else cpu
    return np.array([(t, k, w, c) for k, (t, w, c) in enumerate(zip(times, work, cpu))], dtype=float)


def test_trace_is_off_without_the_variable_and_round_trips(tmp_path, monkeypatch) -> None:
    monkeypatch.delenv(ENV, raising=False)
    assert Trace.from_env() is None
    monkeypatch.setenv(ENV, str(tmp_path / 't.npz'))
    tr = Trace.from_env()
    tr.start()
    tr.fired(1.0, 0)
    tr.command(1.005, 3, 0, 1)
    tr.published(1.001, 1)
    tr.physics(0.001)
    tr.write()
    z = np.load(tmp_path / 't.npz')
    assert z['fire'].shape == (1, 4) and z['cmd'].tolist() == [[1.005, 3.0, 0.0, 1.0]]
    assert z['pub'].tolist() == [[1.001, 1.0]] and z['phys'].tolist() == [0.001]


def test_analyse_attributes_missed_ticks() -> None:
    times = [k * T for k in range(10)]
    times[4:] = [t + 2 * T for t in times[4:]]   # one gap of 3 periods after tick 3 (2 missed)
    times[8:] = [t + T for t in times[8:]]       # one gap of 2 periods after tick 7 (1 missed)
    work = [0.002] * 10
    work[3] = 0.05                               # tick 3 ran over by 30 ms: overrun
    cpu = list(work)
    cpu[3] = 0.002                               # ...of which 2 ms on the CPU: preempted
    fire = _fire(times, work, cpu)
    cmd = np.array([(times[7] + 0.03, 0, 7, 8)], dtype=float)  # a command inside the 2nd gap
    pub = np.array([(t + 0.001, k + 1) for k, t in enumerate(times)], dtype=float)
    out = analyse(fire, cmd, pub, T, np.full(10, 0.001))
    assert out['missed_ticks'] == 3 and out['missed_events'] == 2
    assert out['causes'] == {'overrun': 1, 'commands': 1, 'wake-up': 0}
    first = out['missed'][0]
    assert first['work_prev_ms'] == 50.0 and first['work_prev_cpu_ms'] == 2.0
    assert out['commands_after_their_tick'] == 1
    # a clean trace: nothing missed, wall rtf 1
    clean = analyse(_fire([k * T for k in range(50)], [0.002] * 50), cmd[:0], pub[:0], T)
    assert clean['missed_ticks'] == 0 and abs(clean['rtf_wall'] - 1.0) < 1e-9
