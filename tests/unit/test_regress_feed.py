"""ct_regress's feed plan: every reference consumer gets, before state k, the references it
followed at tick k in the run (cable_transport_tools.regress.feed_plan)."""
from __future__ import annotations

from cable_transport_tools.regress import feed_plan

TS, AR = 'task_space_controller', 'anchor_reference'


def _inputs(order: str) -> list:
    """'s0 r20 s1 ...': states by tick, references by stamp [ms] (as ns), in log order."""
    out = []
    for item in order.split():
        if item[0] == 's':
            out.append(('state', f'state{item[1:]}'.encode(), int(item[1:])))
        elif item[0] == 'r':
            out.append(('/payload/reference', f'ref{item[1:]}'.encode(), int(item[1:]) * 1_000_000))
        else:
            out.append(('/internal_motion', b'im', None))
    return out


def _plan(order: str, followed: dict) -> tuple[list[str], int]:
    steps, not_recorded = feed_plan(_inputs(order), followed)
    return [f'{kind}:{data.decode()}' for kind, data, _ in steps], not_recorded


def _ms(by_tick: dict[int, int]) -> dict[int, int]:
    return {k: v * 1_000_000 for k, v in by_tick.items()}


def test_a_reference_the_recorder_got_before_a_state_waits_for_the_tick_that_followed_it() -> None:
    """CI's failure: the recorder got the first reference (stamp 20 ms) before state 2, the
    controllers after it (they followed it from tick 3). Fed in the recorder's order the
    replayed controllers followed it one tick early, 0.29 N off."""
    followed = {TS: _ms({0: 0, 1: 0, 2: 0, 3: 20}), AR: _ms({0: 0, 1: 0, 2: 0, 3: 20})}
    steps, nr = _plan('s0 s1 r20 s2 s3', followed)
    assert nr == 0
    assert steps == ['state:state0', 'state:state1', 'state:state2',
                     f'{TS}:ref20', f'{AR}:ref20', 'state:state3']


def test_consumers_that_followed_different_references_get_each_their_own() -> None:
    followed = {TS: _ms({0: 0, 1: 10, 2: 20}), AR: _ms({0: 0, 1: 0, 2: 20})}
    steps, _ = _plan('s0 r10 s1 r20 s2', followed)
    assert steps == ['state:state0', f'{TS}:ref10', 'state:state1',
                     f'{TS}:ref20', f'{AR}:ref10', f'{AR}:ref20', 'state:state2']


def test_a_reference_followed_before_the_recorder_had_it_is_sent_early() -> None:
    followed = {TS: _ms({0: 10, 1: 10}), AR: _ms({0: 10, 1: 10})}
    steps, _ = _plan('s0 r10 s1', followed)
    assert steps == [f'{TS}:ref10', f'{AR}:ref10', 'state:state0', 'state:state1']


def test_without_the_recorded_field_references_go_in_the_recorders_order() -> None:
    """Recordings made before reference_stamp existed (or a tick without that consumer's
    output): what the recorder had before the state. /internal_motion stays in log order."""
    steps, nr = _plan('s0 r10 m s1 r20 s2', {TS: {}, AR: _ms({0: 0})})
    assert nr == 0
    assert steps == ['state:state0', '/internal_motion:im', f'{TS}:ref10', f'{AR}:ref10', 'state:state1',
                     f'{TS}:ref20', f'{AR}:ref20', 'state:state2']


def test_a_followed_reference_missing_from_the_recording_is_counted() -> None:
    followed = {TS: _ms({0: 0, 1: 15}), AR: _ms({0: 0, 1: 10})}
    steps, nr = _plan('s0 r10 s1', followed)
    assert nr == 1   # the task-space controller followed 15 ms, which the recorder never got:
    assert steps == ['state:state0', f'{TS}:ref10', f'{AR}:ref10', 'state:state1']   # the nearest
