"""controller_container: every controller node for m UAVs in ONE process and ONE executor.

Like ROS components: task_space_controller, tension_distributor, anchor_reference and m
uav_controllers (node ``/uav{i}/uav_controller`` with ``uav_id = i``; m = team size from the
``team_config`` parameter of the task-space node). Parameters come from the command line
(``--ros-args --params-file ros_ws/config/controllers.yaml``), which applies to every node of the
context by node name (``/**`` for all; partial wildcards such as ``uav_controller*`` are not
supported by rcl). ``team_config`` should be given under ``/**`` so every
node loads the same team.
"""
from __future__ import annotations

from typing import Any, Optional

from rclpy.node import Node
from rclpy.parameter import Parameter

from .anchor_reference_node import AnchorReferenceNode
from .common import node_help, run_node
from .params import container_specs
from .task_space_node import TaskSpaceControllerNode
from .tension_node import TensionDistributorNode
from .uav_controller_node import UavControllerNode


def make_controller_nodes(**kwargs: Any) -> list[Node]:
    """All controller nodes; ``kwargs`` (e.g. ``context=``) go to every node constructor.

    The number of UAV controllers is the team size of the task-space node's team.
    """
    overrides = list(kwargs.pop('parameter_overrides', []))
    task = TaskSpaceControllerNode(parameter_overrides=overrides, **kwargs)
    nodes: list[Node] = [task,
                         TensionDistributorNode(parameter_overrides=overrides, **kwargs),
                         AnchorReferenceNode(parameter_overrides=overrides, **kwargs)]
    for i in range(task.team.m):
        nodes.append(UavControllerNode(namespace=f'/uav{i}',  # /uav{i}/uav_controller
                                       parameter_overrides=overrides + [Parameter('uav_id', value=i)],
                                       **kwargs))
    return nodes


def main(args: Optional[list[str]] = None) -> int:
    if node_help('controller_container', __doc__, container_specs, args):
        return 0
    return run_node(make_controller_nodes, args)


if __name__ == '__main__':
    raise SystemExit(main())
