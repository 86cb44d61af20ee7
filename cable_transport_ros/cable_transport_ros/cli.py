"""``--help`` of the node executables, answered without starting ROS.

A node's ``main()`` asks :func:`help_requested` first; if the user typed ``-h``/``--help``
(before any ``--ros-args``) it prints :func:`format_help` (usage, what the node does, every
parameter with its default, constraint and whether it is read-only) and exits 0: no
``rclpy.init``, no DDS participant, nothing published, nothing waited for.
"""
from __future__ import annotations

import os
import sys
import textwrap
from dataclasses import dataclass
from typing import Any, Iterable, Optional, Sequence

HELP_FLAGS = ('-h', '--help')


@dataclass(frozen=True)
class ParamDoc:
    """One parameter as ``--help`` shows it."""

    name: str
    default: Any
    description: str
    read_only: bool = False
    constraint: str = ''   # "in [0, 1]", "one of a, b", "3 values"


def user_args(argv: Optional[Sequence[str]] = None) -> list[str]:
    """The arguments before ``--ros-args`` (``sys.argv[1:]`` when ``argv`` is None; a given
    ``argv`` is taken as rclpy takes it, program name first)."""
    args = list(sys.argv[1:] if argv is None else argv[1:])
    return args[:args.index('--ros-args')] if '--ros-args' in args else args


def help_requested(argv: Optional[Sequence[str]] = None) -> bool:
    return any(a in HELP_FLAGS for a in user_args(argv))


def _value_text(v: Any) -> str:
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, str):
        return repr(v) if v == '' or ' ' in v else v
    if isinstance(v, (list, tuple)):
        return '[' + ', '.join(_value_text(x) for x in v) + ']'
    if isinstance(v, float):
        return f'{v:g}'
    return str(v)


def format_help(prog: str, summary: str, params: Iterable[ParamDoc], example: str = '',
                notes: Sequence[str] = ()) -> str:
    """The full ``--help`` text of one executable."""
    lines = [f'usage: {prog} [-h] [--ros-args [-p NAME:=VALUE]... [--params-file FILE] '
             '[-r FROM:=TO]...]', '']
    lines += textwrap.wrap(' '.join(summary.split()), 92)
    lines += ['', 'Parameters (-p NAME:=VALUE, or a YAML file with --params-file; '
              'read-only ones only at start):']
    for p in params:
        flags = ', '.join(x for x in (p.constraint, 'read-only' if p.read_only else '') if x)
        head = f'  {p.name} = {_value_text(p.default)}' + (f'  ({flags})' if flags else '')
        lines.append(head)
        lines += textwrap.wrap(' '.join(p.description.split()), 88, initial_indent='      ',
                               subsequent_indent='      ')
    for n in notes:
        lines += [''] + textwrap.wrap(' '.join(n.split()), 92)
    if example:
        lines += ['', 'Example:', f'  {example}']
    return '\n'.join(lines)


def answer_help(prog: str, summary: str, params: Iterable[ParamDoc],
                argv: Optional[Sequence[str]] = None, example: str = '',
                notes: Sequence[str] = ()) -> bool:
    """Print the help and return True if it was asked for (the caller then exits 0)."""
    if not help_requested(argv):
        return False
    try:
        print(format_help(prog, summary, params, example, notes), flush=True)
    except BrokenPipeError:  # `... --help | head`: the reader left, that is fine
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return True


USE_SIM_TIME = ParamDoc('use_sim_time', False, "follow /clock (sim_node's simulation time) "
                        'instead of the wall clock; needed next to sim_node for anything '
                        'stamped or timed by this node')
