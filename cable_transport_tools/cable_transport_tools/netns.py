"""Separate hosts on one machine: Linux network namespaces joined by veth links to a bridge.

Used by ``tests/multihost`` and :mod:`cable_transport_tools.multihost` to run the graph as it
runs on real vehicles: a ground-station namespace and one namespace per vehicle, each with one
interface ``eth0`` whose peer is a port of a bridge in a separate "switch" namespace. Nothing
is added to the machine's own (root) namespace: every address, route and the bridge live in
namespaces created here, and :meth:`Topology.destroy` removes them all (also on an exception,
Ctrl-C or SIGTERM; names are unique per run and hold the creating pid, so
:func:`remove_stale` can clear what a killed run left behind).

Needs root and iproute2 (``ip``); :func:`unavailable_reason` says why not otherwise.
``tc netem`` is not used (the kernel here has none); a link is cut with ``ip link set down``.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import signal
import subprocess
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

from . import dds_profile

PREFIX = "ctmh"  # every namespace this module creates: ctmh-<pid>-<tag>-<host>
IFNAME = "eth0"  # the host side of each link, inside its namespace

# Static-peer discovery with multicast off (FastDDS XML profile). The rmw adds each
# ROS_STATIC_PEERS address to the initial peers; FastDDS then tries participant ids
# 0..maxInitialPeersRange-1 on it, 4 by default: the ground station runs 8 participants, so
# the range is raised. The unicast metatraffic locator keeps FastDDS from creating the default
# multicast one (what the rmw itself does for LOCALHOST), UDPv4 is the only transport. Its
# participant announcements are dds_profile's (a restarted node is found within 0.5 s).
STATIC_PEERS_PROFILE = dds_profile.STATIC_PEERS_PROFILE  # the README's static_peers.xml

DISCOVERY_MODES = ("multicast", "static_peers")


def _ip(*args: str, check: bool = True, timeout: float = 20.0) -> subprocess.CompletedProcess:
    return subprocess.run(["ip", *args], capture_output=True, text=True, timeout=timeout,
                          check=check)


def unavailable_reason() -> str | None:
    """Why network namespaces cannot be created here (None: they can)."""
    if shutil.which("ip") is None:
        return "no `ip` (iproute2) on PATH: cannot create network namespaces"
    if os.geteuid() != 0:
        return f"network namespaces need root (running as uid {os.geteuid()})"
    probe = f"{PREFIX}-{os.getpid()}-probe"
    try:
        r = _ip("netns", "add", probe, check=False)
        if r.returncode != 0:
            return f"`ip netns add` failed: {r.stderr.strip()}"
        r = _ip("-n", probe, "link", "add", "v0", "type", "veth", "peer", "name", "v1", check=False)
        if r.returncode != 0:
            return f"veth pairs cannot be created in a namespace: {r.stderr.strip()}"
    finally:
        _ip("netns", "del", probe, check=False)
    return None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def our_namespaces() -> list[str]:
    """Namespaces named by this module (any run)."""
    r = _ip("netns", "list", check=False)
    return [line.split()[0] for line in r.stdout.splitlines()
            if line.startswith(PREFIX + "-")]


def remove_stale() -> list[str]:
    """Remove the namespaces of runs whose creating process is gone; returns their names."""
    removed = []
    for ns in our_namespaces():
        parts = ns.split("-")
        if len(parts) >= 3 and parts[1].isdigit() and not _alive(int(parts[1])):
            _kill_namespace_pids(ns)
            _ip("netns", "del", ns, check=False)
            removed.append(ns)
    return removed


def _ns_pids(ns: str) -> list[int]:
    r = _ip("netns", "pids", ns, check=False)
    return [int(x) for x in r.stdout.split() if x.isdigit()]


def _kill_namespace_pids(ns: str, grace_s: float = 3.0) -> None:
    """Stop every process still inside ``ns`` (only processes this run started live there):
    SIGINT, then SIGKILL after ``grace_s``."""
    pids = _ns_pids(ns)
    for sig in (signal.SIGINT, signal.SIGKILL):
        for pid in pids:
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + grace_s
        while time.monotonic() < deadline:
            pids = [p for p in pids if _alive(p) and p in _ns_pids(ns)]
            if not pids:
                return
            time.sleep(0.1)


@dataclass(frozen=True)
class Host:
    """One emulated machine: its namespace, address on the bridge and switch port."""

    name: str       # "gs" or "uav<i>"
    ns: str         # network namespace
    addr: str       # IPv4 address of eth0 (inside ns)
    port: str       # its bridge port (interface name in the switch namespace)


class Topology:
    """A ground station and ``vehicles`` vehicle namespaces on one bridge.

    ``multicast=False`` clears the MULTICAST flag of every link and adds no multicast route,
    so only unicast (static peers) can discover anything. Use as a context manager; SIGTERM
    and SIGHUP are turned into KeyboardInterrupt while it is entered (main thread only), so
    ``finally`` blocks, and :meth:`destroy`, run on them as on Ctrl-C.
    """

    def __init__(self, vehicles: int, multicast: bool = True, tag: str | None = None) -> None:
        if not 0 <= vehicles <= 200:
            raise ValueError(f"vehicles must be in [0, 200], got {vehicles}")
        self.tag = tag or secrets.token_hex(2)
        self.base = f"{PREFIX}-{os.getpid()}-{self.tag}"
        self.multicast = multicast
        net = 16 + int(self.tag, 16) % 224 if all(c in "0123456789abcdef" for c in self.tag) else 16
        self.subnet = f"10.213.{net}"
        self.switch = f"{self.base}-sw"
        self.hosts: dict[str, Host] = {"gs": Host("gs", f"{self.base}-gs", f"{self.subnet}.1", "p-gs")}
        for i in range(vehicles):
            self.hosts[f"uav{i}"] = Host(f"uav{i}", f"{self.base}-uav{i}",
                                         f"{self.subnet}.{10 + i}", f"p-uav{i}")
        self.created: list[str] = []
        self.workdir = Path(tempfile.mkdtemp(prefix=f"{self.base}-"))
        self._old_handlers: dict[int, Any] = {}

    # ------------------------------------------------------------------ life cycle
    def __enter__(self) -> "Topology":
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGTERM, signal.SIGHUP):
                self._old_handlers[sig] = signal.signal(sig, _raise_interrupt)
        try:
            self.create()
        except BaseException:
            self.destroy()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.destroy()

    def create(self) -> None:
        remove_stale()
        self._add_ns(self.switch)
        _ip("-n", self.switch, "link", "add", "br0", "type", "bridge", "mcast_snooping", "0")
        _ip("-n", self.switch, "link", "set", "br0", "up")
        for h in self.hosts.values():
            self._add_ns(h.ns)
            _ip("-n", h.ns, "link", "set", "lo", "up")
            _ip("link", "add", IFNAME, "netns", h.ns, "type", "veth",
                "peer", "name", h.port, "netns", self.switch)
            _ip("-n", self.switch, "link", "set", h.port, "master", "br0")
            if not self.multicast:  # the bridge forwards no multicast to this port
                subprocess.run(["bridge", "-n", self.switch, "link", "set", "dev", h.port,
                                "mcast_flood", "off"], capture_output=True, text=True,
                               check=True, timeout=20)
            _ip("-n", self.switch, "link", "set", h.port, "up")
            _ip("-n", h.ns, "addr", "add", f"{h.addr}/24", "dev", IFNAME)
            if not self.multicast:
                _ip("-n", h.ns, "link", "set", IFNAME, "multicast", "off")
            _ip("-n", h.ns, "link", "set", IFNAME, "up")
            if self.multicast:
                _ip("-n", h.ns, "route", "add", "224.0.0.0/4", "dev", IFNAME)
        (self.workdir / "static_peers.xml").write_text(STATIC_PEERS_PROFILE)

    def _add_ns(self, ns: str) -> None:
        _ip("netns", "add", ns)
        self.created.append(ns)
        # IPv6 off: only the DDS traffic (IPv4) is then on the links
        subprocess.run(["ip", "netns", "exec", ns, "sysctl", "-q", "-w",
                        "net.ipv6.conf.all.disable_ipv6=1", "net.ipv6.conf.default.disable_ipv6=1"],
                       capture_output=True, check=False, timeout=20)

    def destroy(self) -> None:
        """Stop what still runs in the namespaces, delete them and the work directory."""
        old_int = None
        if threading.current_thread() is threading.main_thread():
            old_int = signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C waits
        try:
            for ns in reversed(self.created):
                _kill_namespace_pids(ns)
                _ip("netns", "del", ns, check=False)
            self.created.clear()
            shutil.rmtree(self.workdir, ignore_errors=True)
        finally:
            if old_int is not None:
                signal.signal(signal.SIGINT, old_int)
            for sig, h in self._old_handlers.items():
                signal.signal(sig, h)
            self._old_handlers.clear()

    # ------------------------------------------------------------------ use
    def vehicles(self) -> list[Host]:
        return [h for n, h in self.hosts.items() if n != "gs"]

    def exec_argv(self, host: str, argv: Sequence[str], env: Mapping[str, str] | None = None
                  ) -> list[str]:
        """argv that runs ``argv`` inside the namespace of ``host`` (``ip netns exec`` and
        ``env`` exec in turn: the started pid is the node's)."""
        pre = ["ip", "netns", "exec", self.hosts[host].ns]
        if env:  # a value None unsets the variable
            pre += ["env", *(a for k, v in env.items() if v is None for a in ("-u", k)),
                    *(f"{k}={v}" for k, v in env.items() if v is not None)]
        return [*pre, *argv]

    def dds_env(self, host: str, discovery: str) -> dict[str, str | None]:
        """DDS environment of a process on ``host``: UDPv4 only (no shared memory across the
        namespaces), discovery by multicast on the bridge (``ROS_AUTOMATIC_DISCOVERY_RANGE=
        SUBNET``) or by static peers with multicast off (the ground station lists itself and
        every vehicle, a vehicle lists the ground station). Never LOCALHOST: with it the rmw
        replaces the transports by shared memory + UDP, and shared memory crosses
        namespaces."""
        if discovery not in DISCOVERY_MODES:
            raise ValueError(f"discovery must be one of {DISCOVERY_MODES}, got {discovery!r}")
        env: dict[str, str | None] = {
            "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4", "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",
            "ROS_STATIC_PEERS": None, "FASTDDS_DEFAULT_PROFILES_FILE": None,
            "FASTRTPS_DEFAULT_PROFILES_FILE": str(dds_profile.profile_file(dds_profile.profiles_xml()))}
        if discovery == "static_peers":
            gs = self.hosts["gs"].addr
            peers = [h.addr for h in self.hosts.values()] if host == "gs" else [gs]
            env["ROS_STATIC_PEERS"] = ";".join(peers)
            env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(self.workdir / "static_peers.xml")
        return env

    def set_link(self, host: str, up: bool) -> None:
        """Bring the bridge port of ``host`` down (the link is cut) or up again."""
        _ip("-n", self.switch, "link", "set", self.hosts[host].port, "up" if up else "down")

    def counters(self) -> dict[str, dict[str, int]]:
        """Per host, its link's counters as seen from the bridge port: ``sent_bytes`` (by the
        host), ``received_bytes`` (by the host), packets, multicast packets sent."""
        r = _ip("-n", self.switch, "-s", "-j", "link", "show")
        by_port = {d["ifname"]: d.get("stats64", d.get("stats", {})) for d in json.loads(r.stdout)}
        out = {}
        for name, h in self.hosts.items():
            s = by_port.get(h.port, {})
            rx, tx = s.get("rx", {}), s.get("tx", {})
            out[name] = {"sent_bytes": int(rx.get("bytes", 0)),
                         "received_bytes": int(tx.get("bytes", 0)),
                         "sent_packets": int(rx.get("packets", 0)),
                         "received_packets": int(tx.get("packets", 0)),
                         "sent_multicast_packets": int(rx.get("multicast", 0))}
        return out


def counter_delta(before: Mapping[str, Mapping[str, int]], after: Mapping[str, Mapping[str, int]]
                  ) -> dict[str, dict[str, int]]:
    return {h: {k: int(after[h][k]) - int(before.get(h, {}).get(k, 0)) for k in after[h]}
            for h in after}


def _raise_interrupt(signum: int, frame: object) -> None:  # noqa: ARG001
    raise KeyboardInterrupt(f"signal {signum}")

