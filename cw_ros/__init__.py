"""cw_ros: crosswind warnings for road and rail traffic from live anemometer data.

Layers (imports point downwards only; README "Where things live"):

- ``nodes``, ``commands``: rclpy adapters (the only place that imports rclpy or the cw_msgs
  types) and the ``crosswind`` command line;
- ``batch``: what runs over a bag without a ROS graph (analysis, exposure, CSV import);
- ``warning``, ``bags``, ``surfaces``: decision engine, bag I/O, failure-probability surfaces
  (``warning`` and ``bags`` never import each other);
- ``reliability``, ``vehicles``, ``aero``, ``wind``: numerics (numpy, scipy, numba), no ROS;
- ``messages``: the ROS-free mapping of the message fields, stamps and levels.

Equation numbers in docstrings refer to X. Zhang, *Crosswind stability of vehicles under
nonstationary wind excitation*, KIT 2015.
"""

__version__ = "0.1.0"
