"""``cw_msgs/WindStatistics`` messages from arrays: a vectorised CDR encode.

A batch analysis writes one statistics message per snapshot; serialising each through
``rosbags`` costs a dict, a dataclass and a Python call per message, several times the rest
of the analysis.  A WindStatistics has a fixed layout apart from its two strings
(``header.frame_id``, the anemometer, and ``site_id``), so the messages of one anemometer
have one length and are the rows of one byte matrix (:func:`encode_wind_statistics`).

The CDR layout (little-endian CDR, ``00 01 00 00`` encapsulation header; offsets after the
header, every primitive aligned to its size, padding bytes zero as ``rosbags`` writes them):
``int32 sec`` at 0, ``uint32 nanosec`` at 4, the frame_id as ``uint32`` length ``L1`` (NUL
included) and its bytes at 8; from the next multiple of 4 the site_id the same way (``L2``);
then ``uint8 quality``; from the next multiple of 4 ``float32 window``, ``uint32
sample_count, rejected_count`` and the twelve float32 fields of
:data:`cw_ros.messages.STATISTICS_FIELDS` from ``mean_speed`` on.  A test compares the bytes
with ``rosbags``' serialisation of :func:`cw_ros.messages.statistics_fields`.
"""

import numpy as np

from cw_ros.bags.samples import CDR_LE_HEADER
from cw_ros.messages import stamp_parts

#: The float32 fields after the counts, in message order (``STATISTICS_FIELDS[4:]``).
FLOAT_FIELDS = ("mean_speed", "std_speed", "turbulence_intensity", "max_gust", "gust_factor",
                "mean_direction", "wind_angle", "weibull_shape", "weibull_scale", "gust_rate",
                "mean_gust_duration", "mean_gust_amplitude")
_UINT32_MAX = 2**32 - 1


def _align(n, k=4):
    return n + (-n) % k


def layout(frame_id, site_id):
    """``(prefix, quality_at, numbers_at, size)`` of a WindStatistics of these two strings.

    ``prefix``: the bytes from the encapsulation header through the site_id (the stamp left
    zero); offsets count from the start of the message, header included.
    """
    frame, site = frame_id.encode() + b"\x00", site_id.encode() + b"\x00"
    body = bytearray(8)
    body += len(frame).to_bytes(4, "little") + frame
    body += b"\x00" * ((-len(body)) % 4)
    body += len(site).to_bytes(4, "little") + site
    quality_at = len(body)
    numbers_at = _align(quality_at + 1)
    size = numbers_at + 4 + 8 + 4 * len(FLOAT_FIELDS)
    return CDR_LE_HEADER + bytes(body), 4 + quality_at, 4 + numbers_at, 4 + size


def encode_wind_statistics(site_id, frame_id, time, quality, window, sample_count,
                           rejected_count, floats):
    """The serialised WindStatistics of ``n`` snapshots of one anemometer: ``(n, size)`` bytes.

    Parameters
    ----------
    site_id, frame_id : str
        ``site_id`` and ``header.frame_id`` (the anemometer) of every message.
    time : array of float
        The moment each snapshot refers to (the header stamp), s.
    quality, sample_count, rejected_count : arrays of int
        The integer fields (counts clipped to uint32, as the message mapping does).
    window : float or array
        The averaging window, s.
    floats : array ``(n, 12)``
        The fields of :data:`FLOAT_FIELDS` in that order, float64 (rounded to float32 here:
        round to nearest, NaN kept, as ``struct.pack('<f')``).
    """
    time = np.asarray(time, dtype=float)
    n = time.size
    prefix, quality_at, numbers_at, size = layout(frame_id, site_id)
    rows = np.zeros((n, size), dtype=np.uint8)
    rows[:, :len(prefix)] = np.frombuffer(prefix, dtype=np.uint8)
    sec, nanosec = stamp_parts(time)
    if n and (sec.max() > np.iinfo(np.int32).max):
        raise ValueError(f"time: {float(time.max())!r} s does not fit a ROS 2 stamp (int32 sec)")
    rows[:, 4:8] = sec.astype("<i4").view(np.uint8).reshape(n, 4)
    rows[:, 8:12] = nanosec.astype("<u4").view(np.uint8).reshape(n, 4)
    rows[:, quality_at] = np.asarray(quality, dtype=np.int64).astype(np.uint8)
    numbers = np.empty((n, 3 + len(FLOAT_FIELDS)), dtype="<u4")
    numbers[:, 0] = np.broadcast_to(np.asarray(window, dtype=float), (n,)).astype(
        "<f4").view("<u4")
    for column, counts in ((1, sample_count), (2, rejected_count)):
        numbers[:, column] = np.minimum(np.asarray(counts, dtype=np.int64), _UINT32_MAX)
    floats = np.asarray(floats, dtype=float).reshape(n, len(FLOAT_FIELDS))
    numbers[:, 3:] = floats.astype("<f4").view("<u4")
    rows[:, numbers_at:] = numbers.view(np.uint8).reshape(n, 4 * numbers.shape[1])
    return rows
