"""cw_msgs: the four interfaces have exactly the specified fields, cross a real DDS graph
between two processes unchanged, and the rosbags types built from msg_defs/ agree with the
rclpy types built by colcon (fields, types and RIHS01 hashes)."""

import json
import pathlib
import subprocess
import sys

import pytest

from cw_ros.bags.types import msg_directory, typestore

from ros_helpers.graph import RosPeer, assert_same, plain

HERE = pathlib.Path(__file__).parent
ROOT = HERE.parent

# The field lists of issue 2 (the interface specification), in order.  Bags recorded elsewhere
# must stay readable, so these may never change.
SPEC = {
    "WindSample": [
        ("header", "std_msgs/Header"), ("speed", "float"), ("direction", "float"),
        ("gust", "float"),
    ],
    "WindStatistics": [
        ("header", "std_msgs/Header"), ("site_id", "string"), ("quality", "uint8"),
        ("window", "float"), ("sample_count", "uint32"), ("rejected_count", "uint32"),
        ("mean_speed", "float"), ("std_speed", "float"), ("turbulence_intensity", "float"),
        ("max_gust", "float"), ("gust_factor", "float"), ("mean_direction", "float"),
        ("wind_angle", "float"), ("weibull_shape", "float"), ("weibull_scale", "float"),
        ("gust_rate", "float"), ("mean_gust_duration", "float"),
        ("mean_gust_amplitude", "float"),
    ],
    "VehicleWarning": [
        ("vehicle_class", "string"), ("level", "uint8"), ("failure_probability", "float"),
        ("failure_probability_upper", "float"), ("failure_rate", "float"),
        ("speed_limit", "float"), ("critical_wind_speed", "float"), ("reason", "string"),
    ],
    "WindWarning": [
        ("header", "std_msgs/Header"), ("site_id", "string"), ("level", "uint8"),
        ("fail_safe", "boolean"), ("policy", "string"), ("mean_speed", "float"),
        ("max_gust", "float"), ("wind_angle", "float"),
        ("vehicles", "sequence<cw_msgs/VehicleWarning>"),
    ],
    # issue 12, item 3: the forecast of the warning levels
    "VehicleForecast": [
        ("vehicle_class", "string"), ("level", "uint8"), ("rise_probability", "sequence<float>"),
        ("lift_time", "float"), ("lift_time_lower", "float"), ("lift_time_upper", "float"),
        ("lift_probability", "float"),
    ],
    "WarningForecast": [
        ("header", "std_msgs/Header"), ("site_id", "string"), ("policy", "string"),
        ("model", "string"), ("horizons", "sequence<float>"),
        ("vehicles", "sequence<cw_msgs/VehicleForecast>"),
    ],
}
CONSTANTS = {
    "WindStatistics": {"QUALITY_OK": 0, "QUALITY_DEGRADED": 1, "QUALITY_STALE": 2},
    "VehicleWarning": {"LEVEL_NONE": 0, "LEVEL_ADVISORY": 1, "LEVEL_RESTRICTED": 2,
                       "LEVEL_CLOSED": 3},
}

HEADER = {"stamp": {"sec": 1734000000, "nanosec": 123456789}, "frame_id": "anemometer_north"}
VEHICLE = {
    "vehicle_class": "truck", "level": 2, "failure_probability": 3.25e-3,
    "failure_probability_upper": 4.5e-3, "failure_rate": 1.3e-3, "speed_limit": 16.7,
    "critical_wind_speed": float("nan"), "reason": "P_G 3.3e-03 above 2.0e-03 (risk)",
}
FORECAST = {
    "vehicle_class": "van", "level": 2, "rise_probability": [0.125, 0.25, float("nan")],
    "lift_time": 2400.0, "lift_time_lower": 1860.0, "lift_time_upper": float("inf"),
    "lift_probability": 0.75,
}
# Every field set to a value other than its default; NaN where the interface allows it.
SAMPLES = {
    "WindSample": {"header": HEADER, "speed": 17.25, "direction": 4.71238898,
                   "gust": float("nan")},
    "WindStatistics": {
        "header": HEADER, "site_id": "viaduct", "quality": 1, "window": 600.0,
        "sample_count": 6000, "rejected_count": 7, "mean_speed": 15.5, "std_speed": 2.75,
        "turbulence_intensity": 0.177, "max_gust": 24.5, "gust_factor": 1.58,
        "mean_direction": 4.5, "wind_angle": -0.25, "weibull_shape": 2.1,
        "weibull_scale": 12.5, "gust_rate": 0.35, "mean_gust_duration": 1.43,
        "mean_gust_amplitude": 3.5,
    },
    "VehicleWarning": VEHICLE,
    "WindWarning": {
        "header": HEADER, "site_id": "viaduct", "level": 3, "fail_safe": True,
        "policy": "risk", "mean_speed": 21.5, "max_gust": 31.0, "wind_angle": 0.125,
        "vehicles": [VEHICLE, dict(VEHICLE, vehicle_class="car", level=0,
                                   speed_limit=float("nan"))],
    },
    "VehicleForecast": FORECAST,
    "WarningForecast": {
        "header": HEADER, "site_id": "viaduct", "policy": "risk", "model": "ARIMA(2,1,0)",
        "horizons": [600.0, 1800.0, 3600.0],
        "vehicles": [FORECAST, dict(FORECAST, vehicle_class="car", level=0,
                                    lift_time=float("nan"))],
    },
}


def _rosbags_type_name(fieldtype):
    """Spell a rosbags field type the way rclpy's get_fields_and_field_types() does."""
    from rosbags.typesys.base import Nodetype
    kind, detail = fieldtype
    if kind == Nodetype.BASE:
        base = detail[0]
        return {"float32": "float", "float64": "double", "bool": "boolean"}.get(base, base)
    if kind == Nodetype.NAME:
        return detail.replace("/msg/", "/")
    if kind == Nodetype.SEQUENCE:
        return f"sequence<{_rosbags_type_name(detail[0])}>"
    raise AssertionError(f"unexpected field type {fieldtype!r}")


def test_rclpy_types_have_exactly_the_specified_fields_in_order(ros_workspace):
    import cw_msgs.msg
    for name, fields in SPEC.items():
        cls = getattr(cw_msgs.msg, name)
        assert list(cls.get_fields_and_field_types().items()) == fields, name
        for constant, value in CONSTANTS.get(name, {}).items():
            assert getattr(cls, constant) == value, f"{name}.{constant}"


def test_rosbags_types_from_msg_defs_match_the_rclpy_types(ros_workspace):
    """Same fields and types, and the same RIHS01 hash as colcon's type description."""
    import cw_msgs.msg
    store = typestore()
    share = pathlib.Path(cw_msgs.__file__).absolute()  # not resolve(): symlink install
    for name, fields in SPEC.items():
        typename = f"cw_msgs/msg/{name}"
        rosbags_fields = [(f, _rosbags_type_name(t)) for f, t in store.fielddefs[typename][1]]
        assert rosbags_fields == fields, name
        constants = {c[0]: c[2] for c in store.fielddefs[typename][0]}
        assert constants == CONSTANTS.get(name, {}), name
        # colcon installs the type description next to the .msg file it was generated from
        prefix = next(p for p in share.parents if (p / "share" / "cw_msgs").is_dir())
        description = json.loads((prefix / "share/cw_msgs/msg" / f"{name}.json").read_text())
        colcon_hash = {h["type_name"]: h["hash_string"] for h in description["type_hashes"]}
        assert store.hash_rihs01(typename) == colcon_hash[typename], name


def test_rosbags_uses_the_msg_defs_files(ros_workspace):
    assert msg_directory().resolve() == (ROOT / "msg_defs/cw_msgs/msg").resolve()


def test_rosbags_hash_equals_the_hash_on_the_live_graph(ros_workspace):
    """The hash a real publisher announces over DDS equals the one rosbags computes."""
    import cw_msgs.msg
    store = typestore()
    with RosPeer("hash_probe") as peer:
        for name in SPEC:
            topic = f"/hash_probe/{name.lower()}"
            peer.node.create_publisher(getattr(cw_msgs.msg, name), topic, 1)
            infos = peer.node.get_publishers_info_by_topic(topic)
            assert len(infos) == 1
            assert str(infos[0].topic_type_hash) == store.hash_rihs01(f"cw_msgs/msg/{name}")


@pytest.mark.ros
@pytest.mark.parametrize("name", list(SPEC))
def test_message_crosses_processes_field_by_field(ros_workspace, name):
    import cw_msgs.msg
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    topic = f"/cross_process/{name.lower()}"
    values = SAMPLES[name]
    publisher = subprocess.Popen(
        [sys.executable, str(HERE / "ros_helpers/publish_json.py"), f"cw_msgs/msg/{name}",
         topic, json.dumps(values), "60"],
        env=ros_workspace, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    received = []
    try:
        with RosPeer("cross_process_listener") as peer:
            qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
            peer.node.create_subscription(getattr(cw_msgs.msg, name), topic,
                                          received.append, qos)
            assert peer.spin_until(lambda: received, timeout=30), (
                f"no {name} received from the other process; its stderr: "
                + (publisher.stderr.read() if publisher.poll() is not None else "(running)"))
    finally:
        publisher.kill()
        publisher.wait()
    assert_same(plain(received[0]), values, name)


def test_wire_field_lists_of_the_bottom_module_match_the_spec_and_the_snapshot():
    """``cw_ros.messages`` spells the fields without importing the layers above it: its lists
    must equal the interface specification and the snapshot and level types they map."""
    import dataclasses

    from cw_ros import messages
    from cw_ros.wind.statistics import WindSnapshot
    assert list(messages.STATISTICS_FIELDS) == [n for n, _ in SPEC["WindStatistics"]][2:]
    assert list(messages.STATISTICS_FIELDS) == [
        f.name for f in dataclasses.fields(WindSnapshot) if f.name != "stamp"]
    assert list(messages.VEHICLE_FIELDS) == [n for n, _ in SPEC["VehicleWarning"]]
    levels = {f"LEVEL_{n}": i for i, n in enumerate(messages.LEVEL_NAMES)}
    assert levels == CONSTANTS["VehicleWarning"]
    assert (messages.NONE, messages.ADVISORY, messages.RESTRICTED, messages.CLOSED) == (0, 1, 2, 3)


def test_statistics_handed_over_in_process_decide_on_the_wire_values(ros_workspace):
    """bringup hands wind_stats' message object to wind_warning without the DDS hop; rclpy's
    float32 setters keep the float64 given, so without rounding bringup would decide on other
    numbers than two processes and ``analyze``.  Both halves must give ``as_received``'s."""
    import dataclasses
    import math

    from cw_msgs.msg import WindStatistics
    from rclpy.serialization import deserialize_message, serialize_message

    from cw_ros.messages import as_received, snapshot_from_statistics, statistics_fields
    from cw_ros.nodes.common import fill_rclpy
    from cw_ros.wind.statistics import WindSnapshot
    snapshot = WindSnapshot(0, 600.0, 600, 2, 0.1, 1.3, 0.13, 17.123456789, 1.7, 4.1,
                            0.7, 2.1, 11.1, 0.3, 1.6, 2.2, 1000.25)
    msg = fill_rclpy(WindStatistics(), statistics_fields("s", "a", snapshot, 1000.25))
    assert msg.mean_speed == 0.1      # the setter did not round: the reason for this test
    local = snapshot_from_statistics(msg, WindSnapshot)
    wire = snapshot_from_statistics(deserialize_message(serialize_message(msg),
                                                        WindStatistics), WindSnapshot)
    batch = as_received(snapshot, 1000.25)
    for field in dataclasses.fields(WindSnapshot):
        a, b, c = (getattr(x, field.name) for x in (local, wire, batch))
        assert (a == b == c) or all(math.isnan(v) for v in (a, b, c)), field.name
