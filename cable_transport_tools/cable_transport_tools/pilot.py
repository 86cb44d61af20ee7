"""Fly it yourself (``ct_demo --pilot keyboard|joystick|script``): who gives the pilot's input.

- ``script``: the scenario's joy script, played by ``joy_player`` in the background (as before).
- ``keyboard``: ``teleop_keyboard`` in the foreground of ct_demo's own terminal, the graph in
  the background. The scenario's joy script is dropped, the run is real time unless ``--mode``
  says otherwise (a human reacts to the wall clock), and the pilot quitting (Ctrl-C or Ctrl-D in
  the keyboard screen) ends the run: the graph is stopped, the recording closed and reported.
- ``joystick``: the same with ``joy_reader`` (a gamepad under /dev/input; evdev or pygame).

The pilot process stays in ct_demo's process group (not in a session of its own like the graph's
nodes): only the terminal's foreground process group may read the terminal, and the keyboard
needs it. Its Joy messages are stamped with sim time (``use_sim_time``) like joy_player's, so a
flown session can be re-flown (``ct_demo --refly``).
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from dataclasses import dataclass
from typing import Mapping, Sequence

from cable_transport.errors import ConfigError

from .procs import executable, ros_args

PILOTS = ("script", "keyboard", "joystick")
PILOT_EXES = {"keyboard": "teleop_keyboard", "joystick": "joy_reader"}


def human(pilot: str) -> bool:
    """True for a pilot at the controls (keyboard, joystick): real time, no joy script."""
    if pilot not in PILOTS:
        raise ConfigError("pilot", f"must be one of {', '.join(PILOTS)}, got {pilot!r}")
    return pilot != "script"


def pilot_command(pilot: str, params: Mapping[str, Mapping[str, object]] | None = None
                  ) -> tuple[str, list[str]]:
    """(name, argv) of the foreground pilot process; ``params``: the scenario's per-executable
    parameters (``teleop_keyboard`` / ``joy_reader`` entries are passed on)."""
    if not human(pilot):
        raise ConfigError("pilot", "the script pilot is the scenario's joy_player, not a process here")
    exe = PILOT_EXES[pilot]
    p = {"use_sim_time": True, **(params or {}).get(exe, {})}
    return exe, [executable(exe), *ros_args(p)]


def check_terminal(pilot: str) -> None:
    """The keyboard pilot needs ct_demo's stdin to be a terminal: say so before anything starts."""
    if pilot == "keyboard" and not sys.stdin.isatty():
        raise ConfigError("pilot", "--pilot keyboard needs an interactive terminal on stdin "
                                   "(use --pilot script for scripted input)")


@dataclass
class Pilot:
    """The running foreground pilot process (terminal inherited)."""

    name: str
    popen: subprocess.Popen

    @classmethod
    def start(cls, name: str, argv: Sequence[str], env: Mapping[str, str]) -> "Pilot":
        # same process group as ct_demo: the terminal's foreground group (see module docstring)
        return cls(name, subprocess.Popen(list(argv), env=dict(env)))

    def poll(self) -> int | None:
        return self.popen.poll()

    def stop(self, timeout: float = 5.0) -> int:
        """SIGINT (both pilots restore the terminal and exit 0 on it), then SIGKILL."""
        if self.popen.poll() is None:
            try:
                os.kill(self.popen.pid, signal.SIGINT)
                self.popen.wait(timeout)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait(timeout)
            except ProcessLookupError:
                pass
        return self.popen.wait(timeout)
