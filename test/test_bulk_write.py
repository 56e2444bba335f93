"""The bulk writers of a batch analysis against the per-message ones they stand in for.

- :func:`cw_ros.bags.statistics_cdr.encode_wind_statistics` against ``rosbags``' serialisation
  of :func:`cw_ros.messages.statistics_fields`, byte for byte: stamps at the nanosecond carry,
  counts past uint32, NaN fields, strings of every length modulo 4;
- ``BagWriter.write_rows`` against as many ``write_raw`` calls: the same bag, byte for byte,
  across chunk boundaries, interleaved with other topics and with matrices of several widths.
"""

import math

import numpy as np
import pytest
from mcap.reader import make_reader

from cw_ros.bags.statistics_cdr import FLOAT_FIELDS, encode_wind_statistics
from cw_ros.bags.types import to_rosbags, typestore
from cw_ros.bags.writer import BagWriter, _close_chunk
from cw_ros.messages import STATISTICS_FIELDS, statistics_fields
from cw_ros.wind.statistics import WindSnapshot

STATS = "cw_msgs/msg/WindStatistics"


def test_float_fields_are_the_message_fields_after_the_counts():
    assert FLOAT_FIELDS == STATISTICS_FIELDS[4:]


@pytest.mark.parametrize("frame_id, site_id", [("m", "s"), ("pier4_mast", "demo_viaduct"),
                                               ("abc", "x" * 7), ("", ""), ("mast_01", "ab")])
def test_encoded_statistics_equal_rosbags_serialisation(frame_id, site_id):
    rng = np.random.default_rng(len(frame_id) * 7 + len(site_id))
    n = 60
    time = rng.uniform(0.0, 2.0e9, n)
    time[:4] = (1.9999999995, 12.9999999999, 0.0, -3.0)   # carry into sec; clipped at 0
    floats = rng.normal(0.0, 20.0, (n, len(FLOAT_FIELDS)))
    floats[rng.random(floats.shape) < 0.2] = math.nan
    quality = rng.integers(0, 3, n)
    counts = rng.integers(0, 2**33, n)                   # clipped to uint32 as the mapping does
    rejected = rng.integers(0, 5, n)
    rows = encode_wind_statistics(site_id, frame_id, time, quality, 600.0, counts, rejected,
                                  floats)
    for i in range(n):
        snapshot = WindSnapshot(int(quality[i]), 600.0, int(counts[i]), int(rejected[i]),
                                *floats[i].tolist(), stamp=float(time[i]))
        message = to_rosbags(STATS, statistics_fields(site_id, frame_id, snapshot, time[i]))
        assert rows[i].tobytes() == bytes(typestore().serialize_cdr(message, STATS)), i


def test_no_snapshots_encode_to_no_rows_and_write_nothing(tmp_path):
    # an anemometer that never crossed a statistics boundary in a quiet stretch
    rows = encode_wind_statistics("site", "mast", np.zeros(0), np.zeros(0, dtype=int), 600.0,
                                  np.zeros(0, dtype=int), np.zeros(0, dtype=int),
                                  np.zeros((0, len(FLOAT_FIELDS))))
    one = encode_wind_statistics("site", "mast", [5.0], [0], 600.0, [3], [0],
                                 np.zeros((1, len(FLOAT_FIELDS))))
    assert rows.shape == (0, one.shape[1])
    with BagWriter(tmp_path / "bag") as writer:
        writer.write_rows("/s", STATS, [7], [rows, one], [1])
        assert writer.count == 1


def _bags(tmp_path, matrices, which, times, others):
    """The same messages through write_raw one by one and through write_rows.

    ``others``: ``(position, (log time, data))``: a message of another topic written after
    the messages before ``position``.
    """
    paths = []
    for mode in ("raw", "rows"):
        path = tmp_path / mode / "bag"
        taken = [iter(m) for m in matrices]
        with BagWriter(path) as writer:
            cut = 0
            for at, (t, data) in others:
                if mode == "raw":
                    for t_i, k in zip(times[cut:at].tolist(), which[cut:at].tolist()):
                        writer.write_raw("/s", STATS, t_i, next(taken[k]).tobytes())
                else:
                    parts = [m[(which[:cut] == k).sum():(which[:at] == k).sum()]
                             for k, m in enumerate(matrices)]
                    writer.write_rows("/s", STATS, times[cut:at], parts, which[cut:at])
                writer.write_raw("/other", "cw_msgs/msg/WindSample", t, data)
                cut = at
        paths.append(path)
    return paths


def test_write_rows_writes_the_bag_write_raw_writes(tmp_path):
    rng = np.random.default_rng(4)
    n = 30_000                       # about 3.7 MB: three chunk boundaries of 1 MiB
    which = rng.integers(0, 3, n)
    matrices = [rng.integers(0, 256, (int((which == k).sum()), 100 + 13 * k), dtype=np.uint8)
                for k in range(3)]
    times = np.sort(rng.integers(0, 10**12, n))
    sample = b"\x00\x01\x00\x00" + bytes(24)
    others = [(at, (int(times[at - 1]), sample)) for at in (1, 7_000, 7_001, 18_000, n)]
    raw, rows = _bags(tmp_path, matrices, which, times, others)
    for name in ("bag.mcap", "metadata.yaml"):
        assert (raw / name).read_bytes() == (rows / name).read_bytes(), name
    # read back by the mcap library (random payloads: no CDR to deserialise)
    with open(rows / "bag.mcap", "rb") as f:
        got = [(m.log_time, m.data) for _, c, m in make_reader(f).iter_messages()
               if c.topic == "/s"]
    assert [t for t, _ in got] == times.tolist()
    assert [d for _, d in got[:5]] == [matrices[k][j].tobytes() for k, j in zip(
        which[:5], [int((which[:i] == which[i]).sum()) for i in range(5)])]


def test_write_rows_refuses_mismatched_arguments(tmp_path):
    with BagWriter(tmp_path / "bag") as writer:
        rows = np.zeros((3, 40), dtype=np.uint8)
        with pytest.raises(ValueError, match="rows"):
            writer.write_rows("/s", STATS, [1, 2], [rows])
        with pytest.raises(ValueError, match="rows"):
            writer.write_rows("/s", STATS, [1, 2, 3], [rows], which=[0, 0, 1])
        with pytest.raises(ValueError, match="negative"):
            writer.write_rows("/s", STATS, [-1, 2, 3], [rows])
        with pytest.raises(ValueError, match="matrices"):
            writer.write_rows("/s", STATS, [1], [np.zeros(40, dtype=np.uint8)])


def test_close_chunk_writes_what_rosbags_close_chunk_writes(tmp_path):
    # two channels in one chunk, closed by rosbags in one bag and by the writer in the other
    sample = b"\x00\x01\x00\x00" + bytes(24)
    paths = []
    for mode in ("rosbags", "ours"):
        rng = np.random.default_rng(9)
        path = tmp_path / mode / "bag"
        with BagWriter(path) as writer:
            for i in range(3000):
                data = rng.integers(0, 256, 60, dtype=np.uint8).tobytes() if i % 3 else sample
                writer.write_raw("/s" if i % 3 else "/other", STATS, 1000 * i + 7, data)
                if i in (1000, 2500):
                    storage = writer._writer.storage
                    storage.close_chunk() if mode == "rosbags" else _close_chunk(storage)
        paths.append(path)
    for name in ("bag.mcap", "metadata.yaml"):
        assert (paths[0] / name).read_bytes() == (paths[1] / name).read_bytes(), name
