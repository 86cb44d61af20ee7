"""The FastDDS XML profiles of the graph's processes (README, "Discovery of a restarted node").

A node restarted mid-run (the supervisor's restart, the fault suite's SIGKILL) is a new DDS
participant: the others learn of it from its participant announcements, then match its
endpoints. FastDDS sends 5 initial announcements 100 ms apart and afterwards one every 3 s.
On the 2-core VM under a graph's load the initial ones were often not taken in, and the
recorder or a subscriber then matched the new publisher only at a later announcement:
``bench/bench_rediscovery.py`` (12 busy participants, a 100 Hz publisher killed and restarted
16 times per configuration; ``bench/results/rediscovery.json``) found the recorder's first
message of a restarted publisher late in 10 of 16 restarts with the FastDDS defaults (median
0.44 s, up to 2.10 s; a plain subscriber 8 of 16, up to 1.95 s). With this profile, 10 initial
announcements 50 ms apart and then one every 0.5 s: 1 of 16 (0.19 s), the subscriber never;
with one every 1 s: 4 of 16 (up to 0.51 s), the subscriber 2 (0.61 s). The price, 15 idle
participants' CPU time together: 0.021 CPU-s per s with the defaults, 0.079 with this profile,
0.044 with the 1 s period; 0.06 CPU-s per s is 3 % of the 2-core VM.

``ct_demo`` (and every process it starts), the test suites and ``ct_play`` use this profile
unless ``FASTRTPS_DEFAULT_PROFILES_FILE`` or ``FASTDDS_DEFAULT_PROFILES_FILE`` names one of the
user's: that one is then used as it is. The static-peer profile of a multi-host deployment
(:data:`STATIC_PEERS_PROFILE`, the README's ``static_peers.xml``) carries the same
announcements.

ROS-free: this module only writes text files.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path
from typing import Mapping, MutableMapping

PROFILE_ENV_VARS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")

INITIAL_ANNOUNCEMENTS = 10             # participant announcements right after creation
INITIAL_ANNOUNCEMENT_PERIOD_NS = 50_000_000   # [ns] between them (FastDDS default 100 ms)
ANNOUNCEMENT_PERIOD_NS = 500_000_000   # [ns] afterwards (FastDDS default 3 s)

_FILE_PREFIX = "ct_fastdds_"


def _duration(tag: str, ns: int) -> str:
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    return f"<{tag}><sec>{sec}</sec><nanosec>{nanosec}</nanosec></{tag}>"


def discovery_config(announcement_period_ns: int = ANNOUNCEMENT_PERIOD_NS) -> str:
    """The participant's ``<discovery_config>``: its announcements."""
    return ("<discovery_config>\n"
            f"          <initialAnnouncements><count>{INITIAL_ANNOUNCEMENTS}</count>"
            f"{_duration('period', INITIAL_ANNOUNCEMENT_PERIOD_NS)}</initialAnnouncements>\n"
            f"          {_duration('leaseAnnouncement', announcement_period_ns)}\n"
            "        </discovery_config>")


def profiles_xml(*, writer_heartbeat_ns: int | None = None, static_peers: bool = False,
                 announcement_period_ns: int = ANNOUNCEMENT_PERIOD_NS) -> str:
    """A FastDDS profiles document: the default participant with :func:`discovery_config`;
    ``static_peers`` adds the multi-host static-peer transport (UDPv4 only, unicast
    metatraffic, 32 participants tried per peer address); ``writer_heartbeat_ns`` makes every
    data writer send its heartbeat that often (``ct_play``)."""
    transports = builtin_extra = rtps_extra = writer = ""
    if static_peers:
        transports = (
            "  <transport_descriptors>\n"
            "    <transport_descriptor>\n"
            "      <transport_id>ct_udp</transport_id>\n"
            "      <type>UDPv4</type>\n"
            "      <maxInitialPeersRange>32</maxInitialPeersRange>\n"
            "    </transport_descriptor>\n"
            "  </transport_descriptors>\n")
        builtin_extra = ("\n        <metatrafficUnicastLocatorList><locator><udpv4/></locator>"
                         "</metatrafficUnicastLocatorList>")
        rtps_extra = ("      <userTransports><transport_id>ct_udp</transport_id></userTransports>\n"
                      "      <useBuiltinTransports>false</useBuiltinTransports>\n")
    if writer_heartbeat_ns is not None:
        writer = ('  <data_writer profile_name="ct_writer" is_default_profile="true">\n'
                  f"    <times>{_duration('heartbeatPeriod', writer_heartbeat_ns)}</times>\n"
                  "  </data_writer>\n")
    name = "ct_static_peers" if static_peers else "ct_participant"
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            '<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">\n'
            f"{transports}"
            f'  <participant profile_name="{name}" is_default_profile="true">\n'
            "    <rtps>\n"
            "      <builtin>\n"
            f"        {discovery_config(announcement_period_ns)}{builtin_extra}\n"
            "      </builtin>\n"
            f"{rtps_extra}"
            "    </rtps>\n"
            "  </participant>\n"
            f"{writer}"
            "</profiles>\n")


STATIC_PEERS_PROFILE = profiles_xml(static_peers=True)


def profile_file(xml: str, directory: str | os.PathLike[str] | None = None) -> Path:
    """Path of a file holding ``xml``, named by its content (``ct_fastdds_<hash>.xml`` in
    ``directory``, default a directory of this user's in the temporary directory), written
    atomically if it is not there: any number of processes can ask for it at once, and the
    next run finds it."""
    digest = hashlib.sha256(xml.encode()).hexdigest()[:16]
    if directory is None:
        directory = Path(tempfile.gettempdir()) / f"cable_transport-{os.getuid()}"
        directory.mkdir(mode=0o700, exist_ok=True)
    path = Path(directory) / f"{_FILE_PREFIX}{digest}.xml"
    try:
        if path.read_text() == xml:
            return path
    except OSError:
        pass
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{_FILE_PREFIX}", suffix=".xml")
    with os.fdopen(fd, "w") as f:
        f.write(xml)
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)
    return path


def user_profile(env: Mapping[str, str]) -> str | None:
    """The profile file the user chose in ``env`` (None if unset or one of ours)."""
    for var in PROFILE_ENV_VARS:
        value = env.get(var)
        if value and not Path(value).name.startswith(_FILE_PREFIX):
            return value
    return None


def use_profile(env: MutableMapping[str, str], xml: str | None = None) -> str | None:
    """Point ``env``'s FastDDS at ``xml`` (default: :func:`profiles_xml`), unless the user
    chose a profile file there. Returns the file now named, or None if the user's is kept."""
    if user_profile(env) is not None:
        return None
    path = str(profile_file(profiles_xml() if xml is None else xml))
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = path
    env.pop("FASTDDS_DEFAULT_PROFILES_FILE", None)
    return path
