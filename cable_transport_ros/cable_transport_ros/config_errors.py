"""How a node executable reports a bad configuration: one line naming the parameter, field or
file, a non-zero exit code, no traceback (issue 14, class 7).

Bad configuration reaches a node three ways, and each has its own exception:
- the ROS arguments themselves: a ``--params-file`` that is missing or not YAML, a malformed
  ``-p`` / ``-r``: ``rclpy.init`` raises ``RCLError`` ("Couldn't parse params file: ...");
- a parameter of the wrong type or out of its descriptor's range: ``declare_parameter``
  raises ``InvalidParameterTypeException`` / ``InvalidParameterValueException`` (both
  ``ParameterException``; the message names the parameter);
- a value the node's own validation refuses, or a team file that is wrong: ``ConfigError``
  (a ``ValueError``) naming the field.

``main()``::

    if not init_or_report(prog, args):
        return EXIT_CONFIG
    try:
        node = factory()
    except CONFIG_ERRORS as exc:
        report(prog, exc)
        return EXIT_CONFIG
"""
from __future__ import annotations

import sys
from typing import Any, Optional

EXIT_CONFIG = 2  # as argparse: a usage / configuration error


def config_errors() -> tuple[type[BaseException], ...]:
    """The exception types that mean "the configuration is bad" (not a bug of the node)."""
    from rclpy.exceptions import NameValidationException, ParameterException

    return (ValueError, ParameterException, NameValidationException, FileNotFoundError)


def report(prog: str, exc: BaseException) -> None:
    print(f'{prog}: configuration error: {exc}', file=sys.stderr, flush=True)


def init_or_report(prog: str, args: Optional[list[str]] = None, **kw: Any) -> bool:
    """``rclpy.init(args=args, **kw)``; False (the reason on stderr, naming the argument or
    file) if the ROS arguments are bad."""
    import rclpy
    from rclpy._rclpy_pybind11 import RCLError

    try:
        rclpy.init(args=args, **kw)
    except RCLError as exc:
        report(prog, exc)
        return False
    return True
