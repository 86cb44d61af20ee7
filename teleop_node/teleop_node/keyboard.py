"""teleop_keyboard: drive the payload from a terminal; publishes sensor_msgs/Joy on /joy.

The terminal is put in raw mode (termios/tty) and restored on exit, Ctrl-C, SIGTERM or an
exception. stdin must be a TTY (the program exits 1 with a message otherwise). Keys emulate the
default gamepad map of cable_transport.teleop.mapping (so teleop_node needs no special case):

    w/s  +x/-x (ly)      a/d  +y/-y (lx)      r/f  +z/-z (ry)      q/e  +yaw/-yaw (rx)
    i/k  +pitch/-pitch   j/l  -roll/+roll     (sent as RB held + left stick)
    space  toggle dead-man (LB)               t  toggle world/payload frame (Back)
    1  rigid with payload (A)   2  shrink (X)   3  bloom (Y)   4  stop shrink/bloom (B)
    5  fixed in world (Start)   +/-  |alpha| up/down (d-pad)
    h  toggle hold mode          x  zero all sticks         Ctrl-C or Ctrl-D  quit

Momentary mode (default): a key sets its stick to +-``level`` and the stick returns to 0
``hold_s`` after the last press (terminal auto-repeat keeps it up while the key is held).
Hold mode: each press adds +-``step`` to the stick, which stays until changed or zeroed.
Buttons are tapped: pressed for ``tap_s`` then released (teleop_node reacts to edges).
"""

from __future__ import annotations

import os
import select
import sys
import termios
import time
import tty
from dataclasses import dataclass, replace
from typing import Dict, List, Optional, Tuple

import rclpy
from rclpy.duration import Duration
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import Joy

from teleop_node.joy_script import AXIS_NAMES, BUTTON_NAMES, TRIGGER_REST
from teleop_node.qos import QOS_JOY
from teleop_node.stamping import stamp_now

N_AXES, N_BUTTONS = 8, 11
# key -> (axis, sign, rotation_mode)
STICK_KEYS: Dict[str, Tuple[int, float, bool]] = {
    "w": (AXIS_NAMES["ly"], 1.0, False), "s": (AXIS_NAMES["ly"], -1.0, False),
    "a": (AXIS_NAMES["lx"], 1.0, False), "d": (AXIS_NAMES["lx"], -1.0, False),
    "r": (AXIS_NAMES["ry"], 1.0, False), "f": (AXIS_NAMES["ry"], -1.0, False),
    "q": (AXIS_NAMES["rx"], 1.0, False), "e": (AXIS_NAMES["rx"], -1.0, False),
    "i": (AXIS_NAMES["ly"], 1.0, True), "k": (AXIS_NAMES["ly"], -1.0, True),
    "j": (AXIS_NAMES["lx"], 1.0, True), "l": (AXIS_NAMES["lx"], -1.0, True),
}
TAP_KEYS: Dict[str, int] = {"1": BUTTON_NAMES["a"], "2": BUTTON_NAMES["x"], "3": BUTTON_NAMES["y"],
                            "4": BUTTON_NAMES["b"], "5": BUTTON_NAMES["start"],
                            "t": BUTTON_NAMES["back"]}
DPAD_KEYS: Dict[str, float] = {"+": 1.0, "=": 1.0, "-": -1.0}
QUIT_KEYS = ("\x03", "\x04")  # Ctrl-C, Ctrl-D (raw mode: no SIGINT from the tty)


@dataclass(frozen=True)
class KeyState:
    """Pure state of the keyboard emulation (times are monotonic seconds)."""

    sticks: Tuple[float, ...] = (0.0,) * N_AXES
    stick_until: Tuple[float, ...] = (0.0,) * N_AXES
    rotation_until: float = 0.0
    rotation_latched: bool = False
    deadman: bool = False
    hold_mode: bool = False
    taps: Tuple[Tuple[int, float], ...] = ()  # (button, release time)
    dpad: float = 0.0
    dpad_until: float = 0.0
    quit: bool = False


def apply_key(s: KeyState, key: str, now: float, level: float, step: float, hold_s: float,
              tap_s: float) -> KeyState:
    """New state after one key press."""
    if key in QUIT_KEYS:
        return replace(s, quit=True)
    if key == " ":
        return replace(s, deadman=not s.deadman)
    if key == "h":
        return replace(s, hold_mode=not s.hold_mode, sticks=(0.0,) * N_AXES)
    if key == "x":
        return replace(s, sticks=(0.0,) * N_AXES, rotation_latched=False)
    if key in TAP_KEYS:
        return replace(s, taps=s.taps + ((TAP_KEYS[key], now + tap_s),))
    if key in DPAD_KEYS:
        return replace(s, dpad=DPAD_KEYS[key], dpad_until=now + tap_s)
    if key in STICK_KEYS:
        axis, sign, rot = STICK_KEYS[key]
        sticks, until = list(s.sticks), list(s.stick_until)
        if s.hold_mode:
            sticks[axis] = max(-1.0, min(1.0, sticks[axis] + sign * step))
            return replace(s, sticks=tuple(sticks), rotation_latched=rot)
        sticks[axis] = sign * level
        until[axis] = now + hold_s
        return replace(s, sticks=tuple(sticks), stick_until=tuple(until),
                       rotation_until=now + hold_s if rot else 0.0)
    return s


def joy_values(s: KeyState, now: float) -> Tuple[KeyState, List[float], List[int]]:
    """(state with expired taps/sticks cleared, axes, buttons) to publish at time now."""
    sticks = list(s.sticks)
    if not s.hold_mode:
        sticks = [v if now < u else 0.0 for v, u in zip(sticks, s.stick_until)]
    taps = tuple((b, t) for b, t in s.taps if now < t)
    s = replace(s, sticks=tuple(sticks), taps=taps)
    axes = [TRIGGER_REST.get(i, 0.0) for i in range(N_AXES)]
    for i, v in enumerate(sticks):
        if i not in TRIGGER_REST:
            axes[i] = v
    if now < s.dpad_until:
        axes[AXIS_NAMES["dpad_y"]] = s.dpad
    buttons = [0] * N_BUTTONS
    buttons[BUTTON_NAMES["lb"]] = int(s.deadman)
    rotation = s.rotation_latched if s.hold_mode else now < s.rotation_until
    buttons[BUTTON_NAMES["rb"]] = int(rotation)
    for b, _ in taps:
        buttons[b] = 1
    return s, axes, buttons


def screen(s: KeyState, axes: List[float], buttons: List[int], waiting_for_clock: bool = False) -> str:
    lines = [
        "cable_transport teleop_keyboard  (publishing sensor_msgs/Joy on /joy)",
        "  w/s +x/-x   a/d +y/-y   r/f +z/-z   q/e +yaw/-yaw   i/k pitch   j/l roll",
        "  space dead-man   t frame   1 rigid 2 shrink 3 bloom 4 stop 5 fixed-world   +/- alpha",
        "  h hold mode   x zero sticks   Ctrl-C/Ctrl-D quit",
        "",
        f"  dead-man: {'ON ' if s.deadman else 'off'}   mode: {'hold' if s.hold_mode else 'momentary'}"
        f"   rotation(RB): {'on' if buttons[BUTTON_NAMES['rb']] else 'off'}",
        "  axes: " + " ".join(f"{a:+.2f}" for a in axes),
        "  buttons: " + "".join(str(b) for b in buttons),
    ]
    if waiting_for_clock:
        lines.append("  waiting for the sim clock (/clock): nothing published yet")
    return "\x1b[H\x1b[2J" + "\r\n".join(lines) + "\r\n"


class KeyboardNode(Node):
    def __init__(self, *, context=None, parameter_overrides=None) -> None:
        super().__init__("teleop_keyboard", context=context,
                         parameter_overrides=parameter_overrides or [])

        def rng(lo: float, hi: float) -> List[FloatingPointRange]:
            return [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]
        for name, default, desc, r in (
                ("rate_hz", 50.0, "Joy publication rate [Hz, wall clock]", rng(1.0, 500.0)),
                ("level", 0.8, "Stick value of a momentary key press [-]", rng(0.0, 1.0)),
                ("step", 0.25, "Stick increment per press in hold mode [-]", rng(0.01, 1.0)),
                ("hold_s", 0.6, "Momentary stick returns to 0 this long after the last press [s]",
                 rng(0.05, 5.0)),
                ("tap_s", 0.15, "Duration of a button tap [s]", rng(0.02, 2.0))):
            self.declare_parameter(name, default, ParameterDescriptor(
                description=desc, floating_point_range=r, read_only=True))
        self.p = {n: float(self.get_parameter(n).value)
                  for n in ("rate_hz", "level", "step", "hold_s", "tap_s")}
        self.pub = self.create_publisher(Joy, "/joy", QOS_JOY)
        self.waiting_for_clock = False

    def publish(self, axes: List[float], buttons: List[int], *, always: bool = False) -> bool:
        """Publish one Joy; False (nothing sent) while the sim clock has not started, unless
        ``always`` (the safe last message)."""
        stamp = stamp_now(self)
        if stamp is None and not always:
            self.waiting_for_clock = True
            return False
        self.waiting_for_clock = False
        msg = Joy()
        msg.header.stamp = stamp if stamp is not None else self.get_clock().now().to_msg()
        msg.axes = axes
        msg.buttons = buttons
        try:
            self.pub.publish(msg)
        except Exception:  # a signal shut the context down between the loop check and here
            if rclpy.ok(context=self.context):
                raise
        return True


def _read_keys(fd: int, timeout: float) -> str:
    r, _, _ = select.select([fd], [], [], max(0.0, timeout))
    if not r:
        return ""
    data = os.read(fd, 64)
    if not data:
        raise EOFError("terminal closed")
    return data.decode(errors="ignore")


def _spin_once(executor: SingleThreadedExecutor, node: Node) -> bool:
    """Serve pending ROS work; False once a signal (rclpy's handler) shut the context down."""
    try:
        executor.spin_once(timeout_sec=0.0)
    except Exception:
        if rclpy.ok(context=node.context):
            raise
    return rclpy.ok(context=node.context)


def run(node: KeyboardNode, executor: SingleThreadedExecutor, fd: int, out) -> None:
    s = KeyState()
    period = 1.0 / node.p["rate_hz"]
    next_pub = time.monotonic()
    next_draw = 0.0
    while rclpy.ok(context=node.context) and not s.quit:
        now = time.monotonic()
        keys = _read_keys(fd, next_pub - now)
        now = time.monotonic()
        for k in keys:
            s = apply_key(s, k, now, node.p["level"], node.p["step"], node.p["hold_s"], node.p["tap_s"])
        if now >= next_pub:
            s, axes, buttons = joy_values(s, now)
            if not s.quit:
                node.publish(axes, buttons)
            next_pub = max(next_pub + period, now)
            if now >= next_draw:
                out.write(screen(s, axes, buttons, node.waiting_for_clock))
                out.flush()
                next_draw = now + 0.1
        if not _spin_once(executor, node):
            break
    # leave a safe last message: sticks neutral, dead-man released (if the context still runs;
    # after SIGINT/SIGTERM rclpy has shut it down and teleop_node's watchdog stops the payload)
    if rclpy.ok(context=node.context):
        _, axes, buttons = joy_values(KeyState(), time.monotonic())
        node.publish(axes, buttons, always=True)
        # the process exits next: make sure the subscribers have it (reliable QoS) first;
        # without this the safe message was lost now and then (flaky test, CI)
        node.pub.wait_for_all_acked(Duration(seconds=1.0))


def main(args=None) -> int:
    if not sys.stdin.isatty():
        print("teleop_keyboard: stdin is not a terminal; run it in an interactive terminal "
              "(for scripted input use joy_player)", file=sys.stderr)
        return 1
    fd = sys.stdin.fileno()
    saved: Optional[list] = termios.tcgetattr(fd)
    rclpy.init(args=args)
    node = None
    try:
        node = KeyboardNode()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        tty.setraw(fd)
        run(node, executor, fd, sys.stdout)
    except (KeyboardInterrupt, ExternalShutdownException, EOFError):
        pass
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)
        sys.stdout.write("\nteleop_keyboard: terminal restored\n")
        sys.stdout.flush()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
