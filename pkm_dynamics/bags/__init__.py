"""MCAP trajectory logs (rosbag2-compatible): write, read, make from trajectories, replay, plot.

- :mod:`.writer`: :class:`BagWriter`, the rosbag2 MCAP layout on ``mcap.writer.Writer``;
- :mod:`.schemas`: ``ros2msg`` schema texts with dependencies, type hashes, QoS YAML;
- :mod:`.reader`: :func:`read_bag` (also truncated files), input states and efforts as arrays;
- :mod:`.make`: ``make-bag`` (trajectory inputs + expected efforts from the Pinocchio reference);
- :mod:`.replay`: offline replay through the library with per-actuator errors;
- :mod:`.plot`: the effort/trajectory figure.

The node's recorder (parameter ``record_path``) is :mod:`pkm_dynamics.ros.recorder`.
"""

from pkm_dynamics.bags.errors import BagError

__all__ = ["BagError"]
