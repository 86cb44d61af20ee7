"""Where a node's parameter overrides come from, and which of them no node declares (issue 14).

rclpy drops an override of a parameter the node never declares: ``-p uv_id:=0`` on a
uav_controller starts it with ``uav_id`` at its default and says nothing. rclpy keeps the
overrides that apply to a node (``Node._parameter_overrides``) but not where each came from,
and that matters: a ``/**`` section of a ``--params-file`` is shared by every node that reads
the file (controllers.yaml sets the parameters of all controllers there), so a key of another
node in it is legitimate; a ``-p`` on the command line and a key in the node's own section are
meant for the node. This module re-reads the ROS arguments as rcl does (``-p [node:]name:=value``
and ``--params-file`` inside ``--ros-args ... [--]``; file sections by node name, ``*`` one
name token, ``**`` any number, nested namespaces) to say where each override came from, and
:func:`undeclared` applies the rules (README "Parameters"):

- a ``-p name:=value`` (rcl applies it to every node of the process) must be declared by a node
  of the process; ``-p node:name:=value`` and a key in a file section that names the node (its
  last name token is not a wildcard) must be declared by that node;
- a key of a wildcard section (``/**``, ``/*``, ``/ns/*``) must be declared by a node of the
  process or by some node of the project (``known``): anything else can only be a typo;
- an override whose origin is not in the arguments (a ``parameter_overrides`` of the node's
  constructor) must be declared by the node.

No rclpy here: the caller passes names (cable_transport_ros.config_errors does the rclpy part).
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Sequence

import yaml

# rcl flags that take one value (skipped with it); -p / --params-file are read
_VALUE_FLAGS = {'-r', '--remap', '-e', '--enclave', '--log-level', '--log-config-file',
                '--log-file-name'}
CLI, CLI_NODE, OWN, SHARED = 'cli', 'cli_node', 'own', 'shared'


@dataclass(frozen=True)
class Source:
    """One place that sets parameter ``name``: ``kind`` (CLI, CLI_NODE, OWN, SHARED), the node
    pattern it is for (``/**`` for a plain ``-p``) and where (``-p`` or the file)."""

    name: str
    kind: str
    pattern: str
    where: str


def ros_arguments(argv: Sequence[str]) -> list[str]:
    """The arguments inside ``--ros-args ... [--]`` sections (``argv`` program name first, as
    rclpy.init takes it)."""
    out: list[str] = []
    inside = False
    for a in list(argv)[1:]:
        if a == '--ros-args':
            inside = True
        elif a == '--' and inside:
            inside = False
        elif inside:
            out.append(a)
    return out


def _node_pattern(name: str) -> str:
    """A node name of a -p prefix or a file section, as rcl matches it: relative names are
    taken from the root (``uav_controller`` is ``/uav_controller``, not ``/uav0/uav_controller``)."""
    return '/' + '/'.join(t for t in name.split('/') if t)


def pattern_matches(pattern: str, fqn: str) -> bool:
    """rcl's node-name match: ``*`` is one name token, ``**`` zero or more."""
    pat = [t for t in pattern.split('/') if t]
    name = [t for t in fqn.split('/') if t]

    def match(i: int, j: int) -> bool:
        if i == len(pat):
            return j == len(name)
        if pat[i] == '**':
            return any(match(i + 1, k) for k in range(j, len(name) + 1))
        return j < len(name) and pat[i] in ('*', name[j]) and match(i + 1, j + 1)

    return match(0, 0)


def _flatten(params: Any, prefix: str = '') -> list[str]:
    if not isinstance(params, Mapping):
        return [prefix] if prefix else []
    out: list[str] = []
    for k, v in params.items():
        out += _flatten(v, f'{prefix}.{k}' if prefix else str(k))
    return out


def file_sections(doc: Any) -> list[tuple[str, list[str]]]:
    """(node pattern, parameter names) of every ``ros__parameters`` section of a parsed
    params file (namespaces may nest: ``/uav0: {uav_controller: {ros__parameters: ...}}``)."""
    out: list[tuple[str, list[str]]] = []

    def walk(d: Any, tokens: list[str]) -> None:
        if not isinstance(d, Mapping):
            return
        for k, v in d.items():
            if k == 'ros__parameters':
                out.append((_node_pattern('/'.join(tokens)), _flatten(v)))
            else:
                walk(v, [*tokens, str(k)])

    walk(doc, [])
    return out


def sources(argv: Sequence[str]) -> list[Source]:
    """Every parameter setting of the ROS arguments, in order. A file that cannot be read is
    skipped (rcl refused it already at init)."""
    args = ros_arguments(argv)
    out: list[Source] = []
    i = 0
    while i < len(args):
        a = args[i]
        if a in ('-p', '--param') and i + 1 < len(args):
            lhs = args[i + 1].partition(':=')[0]
            node, sep, name = lhs.rpartition(':')
            if sep:
                out.append(Source(name, CLI_NODE, _node_pattern(node), f'-p {lhs}'))
            else:
                out.append(Source(name, CLI, '/**', f'-p {name}'))
            i += 2
        elif a == '--params-file' and i + 1 < len(args):
            path = args[i + 1]
            try:
                doc = yaml.safe_load(Path(path).read_text())
            except (OSError, yaml.YAMLError):
                doc = None
            for pattern, names in file_sections(doc):
                last = pattern.rsplit('/', 1)[-1]
                kind = SHARED if last in ('*', '**') else OWN
                out += [Source(n, kind, pattern, f'{path} [{pattern}]') for n in names]
            i += 2
        elif a in _VALUE_FLAGS:
            i += 2
        else:
            i += 1
    return out


@dataclass(frozen=True)
class NodeParams:
    """What :func:`undeclared` needs of one node: its fully qualified name, the names of its
    overrides and of its declared parameters."""

    fqn: str
    overrides: frozenset[str]
    declared: frozenset[str]


def _suggest(name: str, candidates: Iterable[str]) -> str:
    close = difflib.get_close_matches(name, sorted(set(candidates)), n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ''


def undeclared(nodes: Sequence[NodeParams], argv: Optional[Sequence[str]],
               known: Iterable[str] = ()) -> list[tuple[str, str]]:
    """(parameter name, reason without the name) of every override that would be ignored against the rules of
    the module docstring; ``nodes`` are the nodes of one process, ``argv`` its ROS arguments
    (None: unknown, every undeclared override is an error), ``known`` every parameter name of
    the project's nodes (for wildcard sections)."""
    srcs = sources(argv) if argv is not None else []
    in_process = frozenset().union(*(n.declared for n in nodes)) if nodes else frozenset()
    known = frozenset(known) | in_process
    errors: list[tuple[str, str]] = []
    seen: set[tuple[str, str]] = set()
    for node in nodes:
        for name in sorted(node.overrides - node.declared):
            mine = [s for s in srcs if s.name == name and pattern_matches(s.pattern, node.fqn)]
            strict = [s for s in mine if s.kind in (OWN, CLI_NODE)]
            cli = [s for s in mine if s.kind == CLI]
            if strict:
                why, pool = f'{strict[0].where} is for {node.fqn}', node.declared
            elif cli and name not in in_process:
                why, pool = f'{cli[0].where} on the command line', in_process
            elif cli or (mine and name in known):
                continue  # another node of the process / of the project declares it
            elif mine:
                why, pool = f'{mine[0].where}: no node of the project declares it', known
            else:
                why, pool = f'an override of {node.fqn}', node.declared
            if (name, why) in seen:
                continue
            seen.add((name, why))
            target = node.fqn if pool is not in_process or len(nodes) == 1 else \
                f'any of the {len(nodes)} nodes of this process'
            errors.append((name, f'not a parameter of {target} ({why}; rclpy would ignore it)'
                                 f'{_suggest(name, pool)}'))
    return errors
