"""The shipped Foxglove layout (docs/foxglove_layout.json): every panel of the layout tree is
configured, the 3-D panel shows /sim/markers, and every plotted path names a topic of the
graph and an array field its message type has (checked against the installed .msg texts, so a
renamed field fails here)."""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from cable_transport_tools.schemas import SEPARATOR, message_definition

pytestmark = pytest.mark.node

LAYOUT = Path(__file__).resolve().parents[2] / 'docs' / 'foxglove_layout.json'
TOPIC_TYPES = {  # README "Topics"
    '/task_space/command': 'cable_transport_msgs/msg/TaskSpaceCommand',
    '/tensions': 'cable_transport_msgs/msg/TensionVector',
    '/sim/state_true': 'cable_transport_msgs/msg/SystemState',
    '/sim/markers': 'visualization_msgs/msg/MarkerArray',
}
PATH = re.compile(r'^(?P<topic>/[\w/]+)\.(?P<field>\w+)\[(?P<i>\d+)\]$')


def _leaves(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    return _leaves(node['first']) + _leaves(node['second'])


def _root_fields(type_name: str) -> dict[str, str]:
    """field name -> type of the root message (the text before the first separator)."""
    root = message_definition(type_name).split(SEPARATOR)[0]
    out = {}
    for line in root.splitlines():
        line = line.split('#', 1)[0].strip()
        if line and '=' not in line:
            ftype, name = line.split()[:2]
            out[name] = ftype
    return out


def test_layout_panels_and_paths_exist() -> None:
    layout = json.loads(LAYOUT.read_text())
    panels = _leaves(layout['layout'])
    assert sorted(panels) == sorted(layout['configById'])
    three_d = [p for p in panels if p.startswith('3D!')]
    assert len(three_d) == 1
    assert layout['configById'][three_d[0]]['topics']['/sim/markers']['visible'] is True
    plotted = 0
    for pid in (p for p in panels if p.startswith('Plot!')):
        for series in layout['configById'][pid]['paths']:
            m = PATH.match(series['value'])
            assert m, series['value']
            fields = _root_fields(TOPIC_TYPES[m['topic']])
            assert fields.get(m['field'], '').startswith('float64['), (series['value'], fields)
            if fields[m['field']] == 'float64[6]':
                assert int(m['i']) < 6
            plotted += 1
    assert plotted == 6 + 16  # payload error (position, rotation) and 8 + 8 tensions
