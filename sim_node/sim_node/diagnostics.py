"""DiagnosticArray of the simulator (tick, sim time, rtf, lockstep timeouts, rejected
commands by reason, stale UAVs on their safe default, cable slack events)."""
from __future__ import annotations

import time
from typing import Any, Mapping, Sequence

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from cable_transport_ros.publishers import publisher_check

from . import conversions as conv

STATUS_NAME = 'sim_node: simulator'
HARDWARE_ID = 'cable_transport_sim'


def build_diagnostics(stamp: Time, values: Mapping[str, object], stale: Sequence[int],
                      final: bool = False, crowded: Sequence[str] = ()) -> DiagnosticArray:
    """One status; ERROR while a command topic has more than one publisher (``crowded``),
    WARN while any UAV runs on its safe default, else OK."""
    status = DiagnosticStatus(name=STATUS_NAME, hardware_id=HARDWARE_ID)
    if crowded:
        status.level = DiagnosticStatus.ERROR
        status.message = 'more than one publisher on ' + ', '.join(crowded)
    elif stale:
        status.level = DiagnosticStatus.WARN
        status.message = 'UAVs on safe default: ' + ','.join(str(i) for i in stale)
    else:
        status.level = DiagnosticStatus.OK
        status.message = 'final' if final else 'running'
    kv = dict(values)
    kv['stale_uavs'] = ','.join(str(i) for i in stale)
    kv['final'] = final
    status.values = [KeyValue(key=k, value=str(v)) for k, v in kv.items()]
    out = DiagnosticArray()
    out.header.stamp = stamp
    out.status = [status]
    return out


def sim_values(*, tick: int, t: float, mode: str, rtf: float, gate: Any, rt: Any, table: Any,
               rejected: Mapping[str, int], slack_events: int, taut_events: int) -> dict:
    """Key/values of the simulator status (gate: LockstepGate, rt: RealtimeStats,
    table: CommandTable of sim_node.lockstep)."""
    values: dict[str, object] = {
        'tick': tick, 'sim_time_s': f'{t:.6f}', 'rtf': f'{rtf:.3f}', 'mode': mode,
        'lockstep_timeouts': gate.timeouts, 'lockstep_missing_commands': gate.missing_total,
        'realtime_overruns': rt.overruns, 'realtime_missed_ticks': rt.missed_ticks,
        'stale_events': table.stale_events, 'slack_events': slack_events,
        'taut_events': taut_events}
    values.update({f'rejected_{r}': n for r, n in rejected.items()})
    values['rejected_total'] = sum(rejected.values())
    return values


class RtfMeter:
    """Real-time factor = sim time advanced / wall time passed between two marks."""

    def __init__(self) -> None:
        self._mark: tuple[float, float] | None = None
        self.rtf = 0.0

    def mark(self, wall: float, t_sim: float) -> float:
        """Record (wall [s], sim [s]); the RTF since the previous mark (kept if no time passed)."""
        if self._mark is not None and wall > self._mark[0] and t_sim > self._mark[1]:
            self.rtf = (t_sim - self._mark[1]) / (wall - self._mark[0])
        if self._mark is None or t_sim > self._mark[1]:
            self._mark = (wall, t_sim)
        return self.rtf


def diagnostics_values(msg: DiagnosticArray) -> dict[str, str]:
    """KeyValues of the simulator status as a dict (for tests and tools)."""
    for status in msg.status:
        if status.name == STATUS_NAME:
            return {kv.key: kv.value for kv in status.values}
    return {}


def publish_sim_diagnostics(node: Any, final: bool = False) -> None:
    """Publish /sim/diagnostics of a SimNode (once per sim second and at the end)."""
    values = sim_values(tick=node.tick, t=node.state.t, mode=node.c.mode,
                        rtf=node.rtf.mark(time.monotonic(), node.state.t), gate=node.gate,
                        rt=node.rt, table=node.table, rejected=node.rejected,
                        slack_events=node.phys.slack_events, taut_events=node.phys.taut_events)
    values['thrust_loss_uav'] = node.c.thrust_loss_uav  # the fault, for the run report
    values['thrust_loss_window_s'] = ','.join(f'{x:g}' for x in node.c.thrust_loss_window_s)
    values['stopped_by'] = node.stopped_by
    # a second publisher on a command topic cannot be told apart (no DDS Security in the
    # PyPI wheels: README "Security"); it is an ERROR and counted while it lasts
    crowded, doubled = publisher_check(node, node.startup_check.command_topics)
    values['doubled_publishers'] = ', '.join(doubled)  # a restarted controller's ghost, mostly
    node.extra_publishers += int(bool(crowded))
    values['extra_publishers'] = node.extra_publishers
    node.pubs.diag.publish(build_diagnostics(conv.stamp_from_seconds(node.state.t), values,
                                             node.table.stale(), final, crowded))
