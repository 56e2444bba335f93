"""``cw_msgs/WindSample`` messages of a bag as arrays: a vectorised CDR decode.

Deserialising one message at a time through rosbags costs a Python call and an object per
sample.  A WindSample has a fixed layout apart from its ``header.frame_id`` string, and all the
samples of one anemometer carry the same frame_id, so its messages have one length and can be
decoded as the rows of one byte matrix (:func:`decode_wind_samples`).

The CDR layout (little-endian CDR, ``00 01 00 00`` encapsulation header; offsets after the
4-byte header, every primitive aligned to its size): ``int32 sec`` at 0, ``uint32 nanosec`` at 4,
``uint32`` string length ``L`` (with the terminating NUL) at 8, the ``L`` bytes at 12, then
``float32 speed, direction, gust`` from the next multiple of 4.  The values are what
``rosbags`` deserialises (float32 widened to float64, stamp ``sec + nanosec * 1e-9`` as
:func:`cw_ros.messages.stamp_seconds`); a test compares both on the shipped storm.
"""

import numpy as np

CDR_LE_HEADER = b"\x00\x01\x00\x00"   # CDR_LE, no options


def wind_sample_size(length):
    """Bytes of a little-endian WindSample whose frame_id takes ``length`` bytes (NUL included).

    The layout of the module notes: header, stamp, string length and string, padding to 4,
    three float32.
    """
    body = 12 + length
    return 4 + body + (-body) % 4 + 12


def decode_wind_samples(raws, frame_id):
    """Stamps, speeds, directions and gusts of WindSample CDR messages sent by ``frame_id``.

    Parameters
    ----------
    raws : sequence of bytes
        Serialised ``cw_msgs/WindSample`` messages.
    frame_id : str
        The ``header.frame_id`` every one of them must carry.

    Returns
    -------
    tuple of four float64 arrays, or None
        ``(t, speed, direction, gust)``; None when any message is not a little-endian WindSample
        of exactly that frame_id and length (the caller then deserialises one by one, which
        counts such a sample as the nodes do).
    """
    name = frame_id.encode()
    size = wind_sample_size(len(name) + 1)
    n = len(raws)
    if n == 0:
        return tuple(np.empty(0) for _ in range(4))
    if any(len(r) != size for r in raws):
        return None
    return decode_wind_rows(np.frombuffer(b"".join(raws), dtype=np.uint8).reshape(n, size),
                            frame_id)


def decode_wind_rows(rows, frame_id):
    """:func:`decode_wind_samples` of messages given as the rows of a uint8 matrix.

    ``rows`` has shape ``(n, size)``, one serialised message per row; None unless ``size`` is
    the WindSample size of ``frame_id`` and every row is such a WindSample of that frame_id.
    """
    name = frame_id.encode()
    length = len(name) + 1
    size = wind_sample_size(length)
    floats = size - 12
    n = rows.shape[0]
    if n == 0:
        return tuple(np.empty(0) for _ in range(4))
    if rows.ndim != 2 or rows.shape[1] != size:
        return None
    expected = np.frombuffer(CDR_LE_HEADER + b"\x00" * 8 + length.to_bytes(4, "little") + name
                             + b"\x00", dtype=np.uint8)
    head = rows[:, :16 + length]
    if not (np.array_equal(head[:, :4], np.broadcast_to(expected[:4], (n, 4)))
            and np.array_equal(head[:, 12:], np.broadcast_to(expected[12:],
                                                            (n, 4 + length)))):
        return None
    stamp = np.ascontiguousarray(rows[:, 4:12]).view("<i4").reshape(n, 2)
    sec = stamp[:, 0].astype(np.float64)
    nanosec = stamp[:, 1].view("<u4").astype(np.float64)
    values = np.ascontiguousarray(rows[:, floats:floats + 12]).view("<f4").reshape(n, 3)
    values = values.astype(np.float64)
    return (sec + nanosec * 1e-9, values[:, 0].copy(), values[:, 1].copy(), values[:, 2].copy())
