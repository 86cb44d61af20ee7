"""joy_reader: real gamepad -> sensor_msgs/Joy on /joy, like ROS's joy (joy_linux) node.

Backends: ``evdev`` (Linux input devices; Debian python3-evdev, PyPI evdev-binary) or
``pygame`` (PyPI pygame), whichever is importable (parameter ``backend``: auto|evdev|pygame).
Without a library or without a device (e.g. no /dev/input on this machine) it prints what is
missing and exits 1: there is no fake fallback (use teleop_keyboard or joy_player instead).

Axes follow joy_linux: every axis is ``-(2 (v - min) / (max - min) - 1)``, so a stick pushed up
or left is +1 and an Xbox trigger rests at +1 and reads -1 fully pressed; the button order is the
xpad order A B X Y LB RB Back Start Guide LS RS (cable_transport.teleop.mapping's default map).
Published at ``rate_hz`` (last known values) and immediately on every change.
"""

from __future__ import annotations

import importlib
import os
import select
import sys
import time
from typing import List, Optional, Sequence

import rclpy
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import Joy

from teleop_node.qos import QOS_JOY
from teleop_node.stamping import stamp_now

# evdev codes in joy_linux/xpad order
EVDEV_AXES = ("ABS_X", "ABS_Y", "ABS_Z", "ABS_RX", "ABS_RY", "ABS_RZ", "ABS_HAT0X", "ABS_HAT0Y")
EVDEV_BUTTONS = ("BTN_SOUTH", "BTN_EAST", "BTN_NORTH", "BTN_WEST", "BTN_TL", "BTN_TR",
                 "BTN_SELECT", "BTN_START", "BTN_MODE", "BTN_THUMBL", "BTN_THUMBR")


class NoJoystick(RuntimeError):
    """No usable joystick library or device."""


def normalize(v: float, lo: float, hi: float) -> float:
    """Raw axis value in [lo, hi] -> joy_linux convention in [-1, 1] (sign flipped)."""
    if hi <= lo:
        return 0.0
    x = 2.0 * (float(v) - lo) / (hi - lo) - 1.0
    return -max(-1.0, min(1.0, x))


class EvdevSource:
    def __init__(self, device: str) -> None:
        try:
            self.evdev = importlib.import_module("evdev")
        except ImportError as exc:
            raise NoJoystick("python evdev is not installed (apt install python3-evdev, or "
                             "pip install evdev-binary)") from exc
        ecodes = self.evdev.ecodes
        self.axis_codes = [getattr(ecodes, n) for n in EVDEV_AXES]
        self.button_codes = [getattr(ecodes, n) for n in EVDEV_BUTTONS]
        if device:
            paths = [device]
        else:
            if not os.path.isdir("/dev/input"):
                raise NoJoystick("/dev/input does not exist: no input devices on this machine")
            paths = list(self.evdev.list_devices())
        self.dev = None
        for p in paths:
            try:
                d = self.evdev.InputDevice(p)
            except OSError as exc:
                if device:
                    raise NoJoystick(f"cannot open {p}: {exc}") from exc
                continue
            caps = d.capabilities()
            if ecodes.EV_ABS in caps and ecodes.BTN_SOUTH in caps.get(ecodes.EV_KEY, []):
                self.dev = d
                break
        if self.dev is None:
            raise NoJoystick(f"no gamepad among {paths or 'no devices'} (readable /dev/input/event*)")
        self.ranges = {}
        for code in self.axis_codes:
            try:
                info = self.dev.absinfo(code)
                self.ranges[code] = (info.min, info.max)
            except (OSError, KeyError):
                self.ranges[code] = None
        self.axes = [0.0] * len(self.axis_codes)
        for i, code in enumerate(self.axis_codes):  # triggers rest at +1
            if code in (ecodes.ABS_Z, ecodes.ABS_RZ) and self.ranges[code]:
                self.axes[i] = 1.0
        self.buttons = [0] * len(self.button_codes)
        self.name = f"{self.dev.path} ({self.dev.name})"

    def fileno(self) -> int:
        return self.dev.fd

    def poll(self) -> bool:
        """Read pending events; True if anything changed."""
        changed = False
        ecodes = self.evdev.ecodes
        try:
            events = list(self.dev.read())
        except BlockingIOError:
            return False
        for ev in events:
            if ev.type == ecodes.EV_ABS and ev.code in self.axis_codes:
                r = self.ranges[ev.code]
                if r:
                    self.axes[self.axis_codes.index(ev.code)] = normalize(ev.value, *r)
                    changed = True
            elif ev.type == ecodes.EV_KEY and ev.code in self.button_codes:
                self.buttons[self.button_codes.index(ev.code)] = 1 if ev.value else 0
                changed = True
        return changed


class PygameSource:
    def __init__(self, device: str) -> None:
        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        try:
            self.pg = importlib.import_module("pygame")
        except ImportError as exc:
            raise NoJoystick("pygame is not installed (pip install pygame)") from exc
        self.pg.init()
        self.pg.joystick.init()
        n = self.pg.joystick.get_count()
        idx = int(device) if device.isdigit() else 0
        if n == 0 or idx >= n:
            raise NoJoystick(f"pygame sees {n} joystick(s); index {idx} not available")
        self.js = self.pg.joystick.Joystick(idx)
        self.js.init()
        self.name = f"pygame joystick {idx} ({self.js.get_name()})"
        self.axes: List[float] = []
        self.buttons: List[int] = []
        self.poll()

    def fileno(self) -> Optional[int]:
        return None

    def poll(self) -> bool:
        self.pg.event.pump()
        axes = [-max(-1.0, min(1.0, self.js.get_axis(i))) for i in range(self.js.get_numaxes())]
        buttons = [int(self.js.get_button(i)) for i in range(self.js.get_numbuttons())]
        changed = axes != self.axes or buttons != self.buttons
        self.axes, self.buttons = axes, buttons
        return changed


def open_source(backend: str, device: str):
    errors: List[str] = []
    order: Sequence[str] = ("evdev", "pygame") if backend == "auto" else (backend,)
    for name in order:
        try:
            return EvdevSource(device) if name == "evdev" else PygameSource(device)
        except NoJoystick as exc:
            errors.append(f"{name}: {exc}")
    raise NoJoystick("; ".join(errors))


class JoyReader(Node):
    def __init__(self, *, context=None, parameter_overrides=None) -> None:
        super().__init__("joy_reader", context=context, parameter_overrides=parameter_overrides or [])
        self.declare_parameter("device", "", ParameterDescriptor(
            description="evdev path (/dev/input/eventN) or pygame index; empty = first gamepad",
            read_only=True))
        self.declare_parameter("backend", "auto", ParameterDescriptor(
            description="auto | evdev | pygame", read_only=True))
        self.declare_parameter("rate_hz", 50.0, ParameterDescriptor(
            description="Repeat rate of the last values [Hz]", read_only=True,
            floating_point_range=[FloatingPointRange(from_value=1.0, to_value=1000.0, step=0.0)]))
        backend = self.get_parameter("backend").value
        if backend not in ("auto", "evdev", "pygame"):
            raise NoJoystick(f"parameter backend must be auto|evdev|pygame, got {backend!r}")
        self.src = open_source(backend, self.get_parameter("device").value)
        self.period = 1.0 / self.get_parameter("rate_hz").value
        self.pub = self.create_publisher(Joy, "/joy", QOS_JOY)
        self.waiting_for_clock = False
        self.get_logger().info(f"reading {self.src.name}")

    def publish(self) -> bool:
        """Publish the device's values; False (nothing sent) while the sim clock has not
        started (see teleop_node.stamping)."""
        stamp = stamp_now(self)
        if stamp is None:
            if not self.waiting_for_clock:
                self.get_logger().info("waiting for the sim clock (/clock) before publishing /joy")
            self.waiting_for_clock = True
            return False
        self.waiting_for_clock = False
        msg = Joy()
        msg.header.stamp = stamp
        msg.header.frame_id = "joy"
        msg.axes = [float(a) for a in self.src.axes]
        msg.buttons = [int(b) for b in self.src.buttons]
        try:
            self.pub.publish(msg)
        except Exception:  # a signal shut the context down between the loop check and here
            if rclpy.ok(context=self.context):
                raise
        return True


def _wait(src, timeout: float) -> None:
    """Block until the device has input or timeout [s] passes (pygame: poll at ~200 Hz)."""
    fd = src.fileno()
    select.select([] if fd is None else [fd], [], [], min(timeout, 0.005) if fd is None else timeout)


def main(args=None) -> int:
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = JoyReader()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        next_pub = time.monotonic()
        while rclpy.ok():
            _wait(node.src, max(0.0, next_pub - time.monotonic()))
            changed = node.src.poll()
            now = time.monotonic()
            if changed or now >= next_pub:
                node.publish()
                next_pub = now + node.period
            try:
                executor.spin_once(timeout_sec=0.0)
            except Exception:  # context shut down by a signal between the check and here
                if rclpy.ok():
                    raise
    except NoJoystick as exc:
        print(f"joy_reader: no joystick: {exc}", file=sys.stderr)
        code = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
