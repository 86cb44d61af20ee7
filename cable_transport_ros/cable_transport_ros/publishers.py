"""The publisher-count alarm of topics that must have one publisher (README "Faults": a second,
well-formed publisher cannot be told apart without DDS Security, but it can be seen).

A SIGKILLed node's endpoints stay in the graph until its participant's discovery lease runs
out (seconds), so a node restarted under the same name showed as a second publisher and
raised a false ERROR (fault suite, kill-and-restart trials). :func:`publisher_check` therefore
counts the distinct publishing nodes: two or more is ``crowded`` (ERROR, counted); one node
name behind two endpoints is ``doubled`` (a restart whose predecessor's lease has not run
out, or an impostor using the node's name: said, WARN, not counted).
"""
from __future__ import annotations

from typing import Any, Iterable


def publisher_check(node: Any, topics: Iterable[str]) -> tuple[list[str], list[str]]:
    """``(crowded, doubled)``: ``"TOPIC (N)"`` for topics published by N > 1 distinct nodes,
    and ``"TOPIC (NAME x K)"`` for topics whose one node name is behind K > 1 endpoints."""
    crowded, doubled = [], []
    for t in topics:
        if node.count_publishers(t) <= 1:  # the cheap call first: nearly always the answer
            continue
        names: dict[str, int] = {}
        for info in node.get_publishers_info_by_topic(t):
            ns = info.node_namespace.rstrip('/')
            key = f'{ns}/{info.node_name}'
            names[key] = names.get(key, 0) + 1
        if len(names) > 1:
            crowded.append(f'{t} ({len(names)})')
        elif names:
            (name, k), = names.items()
            if k > 1:
                doubled.append(f'{t} ({name} x {k})')
    return crowded, doubled
