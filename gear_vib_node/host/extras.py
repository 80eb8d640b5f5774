"""The optional extras of the package (pyproject's optional-dependencies) and the one line
that names the command installing a missing one."""

from __future__ import annotations

PACKAGE = "gear_vib_node"

# top-level module -> the extra that installs it
EXTRAS = {
    "mcap": "mcap", "mcap_ros2": "mcap", "zstandard": "mcap", "lz4": "mcap",
    # the message definitions a recording carries come with the mcap extra; the node's
    # Python bindings with the ros extra
    "std_msgs": "mcap", "builtin_interfaces": "mcap", "diagnostic_msgs": "mcap",
    "rosgraph_msgs": "mcap",
    "rclpy": "ros", "rosidl_runtime_py": "ros", "rosidl_parser": "ros",
    "rcl_interfaces": "ros", "rpyutils": "ros",
    "matplotlib": "plot",
    "dask": "sweep", "distributed": "sweep",
    "foxglove": "foxglove",
    "pyarrow": "export", "h5py": "export",
}


def install_command(extra: str) -> str:
    """The command that installs ``extra``."""
    return f"pip install '{PACKAGE}[{extra}]'"


def missing_extra(exc: ModuleNotFoundError, what: str) -> str | None:
    """One line for a missing optional module (``what`` needs it), or None when the missing
    module is no extra's: then it is a fault, not a choice of install."""
    top = (exc.name or "").split(".")[0]
    extra = EXTRAS.get(top)
    if extra is None:
        return None
    return f"{what} needs {top}, which is not installed: {install_command(extra)}"
