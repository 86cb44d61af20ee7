"""Entry point ``sim_node = sim_node.sim_node:main``; the node is in node.py, the process
(signals, clean stop) in runner.py."""
import sys

from .node import SimNode
from .runner import main

__all__ = ['SimNode', 'main']

if __name__ == '__main__':
    sys.exit(main())
