"""The graph's FastDDS profiles (cable_transport_tools.dds_profile): what they say, which file
a process gets, and that the user's own profile is never replaced."""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from cable_transport_tools import dds_profile, netns

NS = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
REPO = Path(__file__).resolve().parents[2]


def _parse(xml: str) -> ET.Element:
    assert xml.startswith('<?xml version="1.0" encoding="UTF-8"?>\n')
    return ET.fromstring(xml.encode())


def _ns(el: ET.Element, path: str) -> int:
    """A <sec>/<nanosec> duration under ``path`` in [ns]."""
    node = el.find(path, NS)
    assert node is not None, path
    return int(node.find("f:sec", NS).text) * 10**9 + int(node.find("f:nanosec", NS).text)


@pytest.mark.parametrize("kwargs", [{}, {"static_peers": True}, {"writer_heartbeat_ns": 5_000_000},
                                    {"static_peers": True, "writer_heartbeat_ns": 1_500_000_000}])
def test_every_profile_announces_as_documented(kwargs: dict) -> None:
    root = _parse(dds_profile.profiles_xml(**kwargs))
    participants = root.findall("f:participant", NS)
    assert len(participants) == 1 and participants[0].get("is_default_profile") == "true"
    disc = participants[0].find("f:rtps/f:builtin/f:discovery_config", NS)
    assert int(disc.find("f:initialAnnouncements/f:count", NS).text) == 10
    assert _ns(disc, "f:initialAnnouncements/f:period") == 50_000_000
    assert _ns(disc, "f:leaseAnnouncement") == 500_000_000
    writers = root.findall("f:data_writer", NS)
    if "writer_heartbeat_ns" in kwargs:
        assert len(writers) == 1
        assert _ns(writers[0], "f:times/f:heartbeatPeriod") == kwargs["writer_heartbeat_ns"]
    else:
        assert not writers
    static = root.find("f:transport_descriptors", NS) is not None
    assert static == bool(kwargs.get("static_peers"))
    rtps = participants[0].find("f:rtps", NS)
    assert (rtps.find("f:useBuiltinTransports", NS) is not None) == static
    if static:
        desc = root.find("f:transport_descriptors/f:transport_descriptor", NS)
        assert desc.find("f:type", NS).text == "UDPv4"
        assert int(desc.find("f:maxInitialPeersRange", NS).text) == 32
        assert rtps.find("f:builtin/f:metatrafficUnicastLocatorList/f:locator/f:udpv4", NS) is not None


def test_static_peers_profile_is_the_readme_text() -> None:
    assert netns.STATIC_PEERS_PROFILE == dds_profile.STATIC_PEERS_PROFILE
    readme = (REPO / "README.md").read_text()
    blocks = re.findall(r"```xml\n(.*?)```", readme, flags=re.S)
    assert dds_profile.STATIC_PEERS_PROFILE in blocks


def test_profile_file_is_named_by_content_and_rewritten_if_changed(tmp_path: Path) -> None:
    a = dds_profile.profile_file("<a/>\n", tmp_path)
    assert a.read_text() == "<a/>\n" and a.name.startswith("ct_fastdds_")
    assert dds_profile.profile_file("<a/>\n", tmp_path) == a
    b = dds_profile.profile_file("<b/>\n", tmp_path)
    assert b != a and b.read_text() == "<b/>\n"
    a.write_text("damaged")
    assert dds_profile.profile_file("<a/>\n", tmp_path) == a and a.read_text() == "<a/>\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([a.name, b.name])  # no temporaries left


def test_use_profile_sets_ours_and_keeps_the_users() -> None:
    env: dict[str, str] = {}
    path = dds_profile.use_profile(env)
    assert path == env["FASTRTPS_DEFAULT_PROFILES_FILE"]
    assert Path(path).read_text() == dds_profile.profiles_xml()
    # ours is replaced by another of ours (ct_play's heartbeat variant under ct_demo's env)
    xml = dds_profile.profiles_xml(writer_heartbeat_ns=5_000_000)
    env["FASTDDS_DEFAULT_PROFILES_FILE"] = path
    other = dds_profile.use_profile(env, xml)
    assert other != path and Path(other).read_text() == xml
    assert "FASTDDS_DEFAULT_PROFILES_FILE" not in env
    # the user's file, in either variable, is left as it is
    for var in dds_profile.PROFILE_ENV_VARS:
        user = {var: "/etc/my_fastdds.xml"}
        assert dds_profile.use_profile(user) is None
        assert user == {var: "/etc/my_fastdds.xml"}
        assert dds_profile.user_profile(user) == "/etc/my_fastdds.xml"
    assert dds_profile.user_profile({"FASTRTPS_DEFAULT_PROFILES_FILE": ""}) is None
