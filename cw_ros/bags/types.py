"""The cw_msgs message types for rosbags, registered at run time from the ``.msg`` files.

There is exactly one definition of each message: ``msg_defs/cw_msgs/msg/*.msg``.  colcon builds
the rclpy types from it; this module parses the same files for ``rosbags`` so that bags can be
read and written without a ROS graph.  The RIHS01 type hashes of both agree (tested).

Where the files are looked for, first match wins:

1. the directory in the environment variable ``CW_MSGS_DIR``;
2. ``msg_defs/cw_msgs/msg`` beside the ``cw_ros`` package (a source checkout or a
   ``colcon build --symlink-install``);
3. ``share/cw_msgs/msg`` under each prefix of ``AMENT_PREFIX_PATH`` (where colcon installs the
   ``.msg`` files of ``cw_msgs``), then ``share/cw_ros/msg_defs/cw_msgs/msg``.
"""

import functools
import os
import pathlib

from rosbags.typesys import Stores, get_typestore, get_types_from_msg

#: ROS 2 distribution whose standard types (std_msgs, diagnostic_msgs, ...) the bags use.
STORE = Stores.ROS2_KILTED

CW_MSGS = ("WindSample", "WindStatistics", "VehicleWarning", "WindWarning", "VehicleForecast",
           "WarningForecast", "SurfaceBuildProgress", "SurfaceUpdate", "SurfaceBuildPoint",
           "SurfaceBuildHistory")


def msg_directory():
    """Return the directory holding the ``cw_msgs`` ``.msg`` files (see the module docstring)."""
    candidates = []
    if os.environ.get("CW_MSGS_DIR"):
        candidates.append(pathlib.Path(os.environ["CW_MSGS_DIR"]))
    package_dir = pathlib.Path(__file__).resolve().parents[1]
    candidates.append(package_dir.parent / "msg_defs" / "cw_msgs" / "msg")
    for prefix in filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
        candidates.append(pathlib.Path(prefix, "share", "cw_msgs", "msg"))
        candidates.append(pathlib.Path(prefix, "share", "cw_ros", "msg_defs", "cw_msgs", "msg"))
    for directory in candidates:
        if all((directory / f"{name}.msg").is_file() for name in CW_MSGS):
            return directory
    raise FileNotFoundError(
        "cw_msgs .msg files not found; looked in: " + ", ".join(map(str, candidates))
        + " (set CW_MSGS_DIR to the folder holding WindSample.msg)"
    )


@functools.lru_cache(maxsize=None)
def typestore():
    """Return a rosbags typestore with the ROS 2 standard types and the cw_msgs types."""
    store = get_typestore(STORE)
    directory = msg_directory()
    definitions = {}
    for name in CW_MSGS:
        text = (directory / f"{name}.msg").read_text()
        definitions.update(get_types_from_msg(text, f"cw_msgs/msg/{name}"))
    store.register(definitions)
    return store


def message_class(typename):
    """Return the rosbags dataclass of ``typename`` (e.g. ``"cw_msgs/msg/WindSample"``)."""
    return typestore().types[typename]


def to_rosbags(typename, values):
    """Build the rosbags dataclass of ``typename`` from a nested dict of its fields."""
    store = typestore()
    cls = store.types[typename]
    kwargs = {}
    for name, (kind, detail) in store.fielddefs[typename][1]:
        value = values[name]
        if kind.name == "NAME":
            value = to_rosbags(detail, value)
        elif kind.name == "SEQUENCE" and detail[0][0].name == "NAME":
            value = [to_rosbags(detail[0][1], v) for v in value]
        kwargs[name] = value
    return cls(**kwargs)
