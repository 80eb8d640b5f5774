"""gear_vib_node: helical gear pair vibration (Mo et al. 2025, 7-DOF) for ROS 2 and MCAP."""

__version__ = "0.1.0"
