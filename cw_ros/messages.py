"""The ROS-free mapping of the ``cw_msgs`` fields: stamps, field lists, levels, wire rounding.

The bottom of the layers (``shared/notes/design.md``): it imports nothing of cw_ros, and
everything that both the decision side (``warning/``) and the bag side (``bags/``) or the nodes
need about the messages lives here, so those layers never import each other.

``statistics_fields`` and ``warning_fields`` spell out ``cw_msgs/WindStatistics`` and
``cw_msgs/WindWarning`` as nested dicts from the pure-Python snapshot and decision objects; the
nodes fill rclpy messages from them and the bag writers build rosbags messages from them, so
there is one mapping and both paths put the same numbers on the wire.  ``as_received`` and
``snapshot_from_statistics`` are the two halves of the way back: the batch analysis rounds a
snapshot as the wire does, the warning node rebuilds one from a received message, and both get
the same numbers.
"""

import dataclasses
import math
from types import SimpleNamespace

import numpy as np

#: Warning levels of ``cw_msgs/VehicleWarning`` (LEVEL_NONE .. LEVEL_CLOSED) and their names.
NONE, ADVISORY, RESTRICTED, CLOSED = 0, 1, 2, 3
LEVEL_NAMES = ("NONE", "ADVISORY", "RESTRICTED", "CLOSED")

#: ``cw_msgs/WindStatistics`` fields besides ``header`` and ``site_id``, in message order; the
#: fields of ``cw_ros.wind.statistics.WindSnapshot`` but its ``stamp`` (tested).
STATISTICS_FIELDS = ("quality", "window", "sample_count", "rejected_count", "mean_speed",
                     "std_speed", "turbulence_intensity", "max_gust", "gust_factor",
                     "mean_direction", "wind_angle", "weibull_shape", "weibull_scale",
                     "gust_rate", "mean_gust_duration", "mean_gust_amplitude")
_COUNTS = ("sample_count", "rejected_count")
_INTEGERS = ("quality",) + _COUNTS
VEHICLE_FIELDS = ("vehicle_class", "level", "failure_probability",
                  "failure_probability_upper", "failure_rate", "speed_limit",
                  "critical_wind_speed", "reason")
_UINT32_MAX = 2**32 - 1


def stamp_fields(seconds):
    """``builtin_interfaces/Time`` fields of ``seconds`` (clipped at 0)."""
    seconds = max(0.0, float(seconds))
    sec = int(math.floor(seconds))
    nanosec = int(round((seconds - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return {"sec": sec, "nanosec": nanosec}


def stamp_seconds(stamp):
    """Float seconds of a ``builtin_interfaces/Time`` (rclpy or rosbags)."""
    return stamp.sec + stamp.nanosec * 1e-9


def stamp_parts(seconds):
    """``stamp_fields`` over an array: ``(sec, nanosec)`` as int64 arrays.

    The same operations element by element (``np.rint`` rounds half to even as ``round``).
    """
    seconds = np.maximum(0.0, np.asarray(seconds, dtype=float))
    sec = np.floor(seconds)
    nanosec = np.rint((seconds - sec) * 1e9)
    carry = nanosec >= 1e9
    return (np.where(carry, sec + 1.0, sec).astype(np.int64),
            np.where(carry, nanosec - 1e9, nanosec).astype(np.int64))


def stamp_round_trip(seconds):
    """``stamp_seconds`` of ``stamp_fields`` over an array: the stamp a receiver reads back."""
    sec, nanosec = stamp_parts(seconds)
    return sec + nanosec * 1e-9


def header_fields(seconds, frame_id):
    """``std_msgs/Header`` fields."""
    return {"stamp": stamp_fields(seconds), "frame_id": str(frame_id)}


def sample_fields(t, anemometer_id, speed, direction=math.nan, gust=math.nan):
    """``cw_msgs/WindSample`` fields."""
    return {"header": header_fields(t, anemometer_id), "speed": float(speed),
            "direction": float(direction), "gust": float(gust)}


def statistics_fields(site_id, anemometer_id, snapshot, time):
    """``cw_msgs/WindStatistics`` fields of a ``WindSnapshot`` that refers to ``time``."""
    values = {"header": header_fields(time, anemometer_id), "site_id": str(site_id)}
    for field in STATISTICS_FIELDS:
        value = getattr(snapshot, field)
        if field == "quality":
            value = int(value)
        elif field in _COUNTS:
            value = int(min(value, _UINT32_MAX))
        else:
            value = float(value)
        values[field] = value
    return values


def warning_fields(site_id, decision, time):
    """``cw_msgs/WindWarning`` fields of an engine ``Decision`` at ``time``."""
    vehicles = []
    for vehicle in decision.vehicles:
        entry = {}
        for field in VEHICLE_FIELDS:
            value = getattr(vehicle, field)
            entry[field] = (str(value) if field in ("vehicle_class", "reason")
                            else int(value) if field == "level" else float(value))
        vehicles.append(entry)
    return {"header": header_fields(time, site_id), "site_id": str(site_id),
            "level": int(decision.level), "fail_safe": bool(decision.fail_safe),
            "policy": str(decision.policy), "mean_speed": float(decision.mean_speed),
            "max_gust": float(decision.max_gust), "wind_angle": float(decision.wind_angle),
            "vehicles": vehicles}


def as_received(snapshot, time):
    """The snapshot as the warning node receives it in a ``cw_msgs/WindStatistics`` message.

    Float fields rounded to float32 (the wire type), counts clipped to uint32, ``stamp`` set to
    the message's header stamp ``time`` (the moment the statistics refer to).  The batch
    analysis passes its snapshots through this so that it decides on the very same numbers as
    the live chain; the result is of the snapshot's own (dataclass) type.
    """
    values = {}
    for field in STATISTICS_FIELDS:
        value = getattr(snapshot, field)
        values[field] = (int(min(value, _UINT32_MAX)) if field in _INTEGERS
                         else float(np.float32(value)))
    # builtin_interfaces/Time: integer sec + integer nanosec, read back as the node reads it
    values["stamp"] = stamp_seconds(SimpleNamespace(**stamp_fields(time)))
    return dataclasses.replace(snapshot, **values)


def snapshot_from_statistics(msg, snapshot_type):
    """Rebuild a snapshot of ``snapshot_type`` from a received ``cw_msgs/WindStatistics``.

    The values are the float32 values that cross the wire, ``stamp`` the header stamp: the
    same object :func:`as_received` makes on the batch side.  Float fields are rounded to
    float32 here too: a message handed over in-process (``bringup``) never crossed the wire,
    and rclpy's float32 setters keep the float64 value they were given (for a received message
    the rounding changes nothing).
    """
    values = {field: (getattr(msg, field) if field in _INTEGERS
                      else float(np.float32(getattr(msg, field))))
              for field in STATISTICS_FIELDS}
    return snapshot_type(stamp=stamp_seconds(msg.header.stamp), **values)
