"""Scenarios pass sim_node's fault parameters (issue 16: C_thrust_loss) and reject bad windows."""
from __future__ import annotations

import pytest
import yaml

from cable_transport.errors import ConfigError
from cable_transport_tools.scenario import load_scenario, node_commands


def test_c_thrust_loss_passes_the_fault_to_sim_node():
    sc = load_scenario("C_thrust_loss")
    argv = dict(node_commands(sc, composed=True))["sim_node"]
    assert "thrust_loss_uav:=0" in argv and "thrust_loss_window_s:=[4.0,4.2]" in argv
    assert sc.duration_s > 4.2


@pytest.mark.parametrize("sim, field", [
    ({"thrust_loss_uav": 0}, "thrust_loss_window_s"),
    ({"thrust_loss_uav": 0, "thrust_loss_window_s": [4.2, 4.0]}, "thrust_loss_window_s"),
    ({"thrust_loss_uav": 0, "thrust_loss_window_s": [20.0, 20.2]}, "thrust_loss_window_s"),
    ({"thrust_loss_uav": 0, "thrust_loss_window_s": "4.0, 4.2"}, "thrust_loss_window_s"),
    ({"disturbance_force": [0.0, 5.0, 0.0]}, "disturbance_window_s"),
])
def test_bad_fault_windows_name_the_field(tmp_path, sim, field):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"name": "bad", "duration_s": 10.0, "control_rate_hz": 100,
                                    "params": {"sim_node": sim}}))
    with pytest.raises(ConfigError, match=f"scenario.params.sim_node.{field}"):
        load_scenario(str(path))


@pytest.mark.parametrize("change, field", [
    ({"duration_s": "abc"}, "duration_s"),
    ({"control_rate_hz": "abc"}, "control_rate_hz"),
    ({"name": ""}, "name"),
    ({"name": "a/b"}, "name"),
    ({"num_uavs": 0}, "num_uavs"),
    ({"num_uavs": 2.5}, "num_uavs"),
    ({"num_uavs": "x"}, "num_uavs"),
    ({"joy_script": "no_such_script.yaml"}, "joy_script"),
    ({"joy_script": 5}, "joy_script"),
    ({"team_config": "no_such_team.yaml"}, "team_config"),
    ({"params": {"no_such_node": {"x": 1}}}, "params.no_such_node"),
])
def test_bad_scenario_fields_name_the_field(tmp_path, change, field):
    from cable_transport_tools.scenario import config_dir

    doc = {"name": "ok", "duration_s": 10.0, "control_rate_hz": 100, "joy_script": "pilot_session.yaml", **change}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match=f"^scenario.{field}"):
        load_scenario(str(path), config_dir())


def test_packaged_scenarios_load():
    from cable_transport_tools.scenario import list_scenarios

    for name in list_scenarios():
        assert load_scenario(name).name == name
