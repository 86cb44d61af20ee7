"""How a node executable reports a bad configuration: one line naming the parameter, field or
file, a non-zero exit code, no traceback (issue 14, class 7).

Bad configuration reaches a node three ways, and each has its own exception:
- the ROS arguments themselves: a ``--params-file`` that is missing or not YAML, a malformed
  ``-p`` / ``-r``: ``rclpy.init`` raises ``RCLError`` ("Couldn't parse params file: ...");
- a parameter of the wrong type or out of its descriptor's range: ``declare_parameter``
  raises ``InvalidParameterTypeException`` / ``InvalidParameterValueException`` (both
  ``ParameterException``; the message names the parameter);
- a value the node's own validation refuses, or a team file that is wrong: ``ConfigError``
  (a ``ValueError``) naming the field;
- an override of a parameter the node does not declare (``-p uv_id:=0``), which rclpy ignores:
  :func:`undeclared_overrides` after the node declared its parameters, then ``ConfigError``
  (rules in :mod:`cable_transport_ros.param_overrides`).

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

import importlib
import sys
from typing import Any, Iterable, Optional, Sequence

from .param_overrides import NodeParams, undeclared

EXIT_CONFIG = 2  # as argparse: a usage / configuration error
# modules whose parameter_names() together are every parameter a node of the project declares
# (a key under /** of a params file that none declares can only be a typo)
PARAMETER_NAME_PROVIDERS = ('sim_node.params', 'controller_node.params', 'teleop_node.params')
_INIT: list[tuple[Any, list[str]]] = []  # (context handle, argv) of the last init_or_report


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
    from rclpy.utilities import get_default_context

    try:
        rclpy.init(args=args, **kw)
    except RCLError as exc:
        report(prog, exc)
        return False
    ctx = kw.get('context') or get_default_context()
    _INIT[:] = [(ctx.handle, list(sys.argv if args is None else args))]
    return True


def ros_argv(context: Any) -> list[str]:
    """The argv rclpy.init took for ``context``: what :func:`init_or_report` saw, else
    ``sys.argv`` (what ``rclpy.init(args=None)`` takes, as in every console script)."""
    if _INIT and _INIT[0][0] is context.handle:
        return list(_INIT[0][1])
    return list(sys.argv)


def project_parameter_names() -> frozenset[str]:
    """Every parameter name some node of the project declares (PARAMETER_NAME_PROVIDERS; a
    package that is not installed contributes none, so its keys under /** are refused)."""
    names: set[str] = set()
    for mod in PARAMETER_NAME_PROVIDERS:
        try:
            provider = importlib.import_module(mod)
        except ImportError:
            continue
        names |= set(provider.parameter_names())
    return frozenset(names)


def undeclared_overrides(nodes: Sequence[Any], argv: Optional[Sequence[str]] = None,
                         known: Optional[Iterable[str]] = None) -> list[tuple[str, str]]:
    """(name, reason) of every override of ``nodes`` (the rclpy nodes of one process, their
    parameters declared) that no node declares, against the rules of
    :mod:`cable_transport_ros.param_overrides`; ``argv`` defaults to :func:`ros_argv` of the
    first node's context, ``known`` to :func:`project_parameter_names` (read only if needed)."""
    if not nodes:
        return []
    info = [NodeParams(n.get_fully_qualified_name(), frozenset(n._parameter_overrides),  # noqa: SLF001
                       frozenset(n.get_parameters_by_prefix(''))) for n in nodes]
    if all(i.overrides <= i.declared for i in info):
        return []
    argv = ros_argv(nodes[0].context) if argv is None else argv
    return undeclared(info, argv, project_parameter_names() if known is None else known)


def undeclared_message(errors: Sequence[tuple[str, str]]) -> tuple[str, str]:
    """(field, message) of a ConfigError for the result of :func:`undeclared_overrides`: the
    first parameter is the field, the others follow in the message."""
    name, reason = errors[0]
    rest = '; '.join(f'{n}: {r}' for n, r in errors[1:])
    return name, reason + (f'; also {rest}' if rest else '')
