"""The WindSample messages of an intact MCAP bag as arrays, without a Python call per message.

:class:`cw_ros.bags.mcap_scan.McapScan` walks every record, checks it and yields one message
object at a time: the right reader for a bag that may be damaged, and a Python call chain per
message.  :func:`read_wind_samples` reads a bag that is provably intact in bulk: the chunk's
Message Index records give every message's offset, channel and log time as one array
(``numpy.frombuffer``), the message headers are checked against them with array gathers, and
the payloads of one anemometer (one frame_id, one length) are decoded as the rows of a byte
matrix (:func:`cw_ros.bags.samples.decode_wind_rows`).

"Provably intact" is what the scanner would find without a single damage, problem or rejection,
checked as strictly as the scanner checks (MCAP specification, https://mcap.dev/spec):

- the file starts and ends with the magic, its footer points to a summary whose CRC (where
  set) holds and which lists the channels, schemas, a Statistics record and a Chunk Index;
- the data section holds only Header, Schema, Channel, Chunk, Message Index, Attachment,
  Metadata and Data End records (no message outside a chunk), every chunk followed by its
  Message Index records;
- every chunk decompresses to its stated size and passes its CRC where it has one; its
  records tile it exactly (a message at every indexed offset, with the index's channel and
  log time; only Schema and Channel records between them) and every message's channel is in
  the summary;
- a chunk without a CRC holds only messages of the wanted topics (whose payloads the decode
  checks to the byte, as the scanner's CDR check would); any other topic there (whose payload
  only a deserialiser could check) sends the bag to the scanner;
- the messages found equal the Statistics record's count and ``metadata.yaml``'s.

Anything else returns None, and the caller reads the bag with the scanner, which reports
exactly what is wrong.  Only ``cw_msgs/msg/WindSample`` topics of little-endian CDR are read.
"""

import struct
import zlib

import numpy as np

from cw_ros.bags.mcap_scan import (_OP_CHANNEL, _OP_CHUNK, _OP_DATA_END, _OP_MESSAGE,
                                   _OP_MESSAGE_INDEX, _OP_SCHEMA, MAGIC, McapScan,
                                   _decompress, _parse_chunk_header, _record_at)
from cw_ros.bags.samples import decode_wind_rows

WIND_SAMPLE = "cw_msgs/msg/WindSample"
_OP_HEADER, _OP_ATTACHMENT, _OP_METADATA = 0x01, 0x09, 0x0C   # the scanner skips the last two
_MESSAGE_HEAD = 9 + 2 + 4 + 8 + 8   # record header, channel, sequence, log and publish time


def read_wind_samples(files, topics, metadata_count=None):
    """The wanted WindSample messages of intact MCAP ``files`` as arrays, or None.

    Parameters
    ----------
    files : sequence of path
        The bag's MCAP files in order (``cw_ros.bags.reader.bag_files``).
    topics : dict
        Topic (with its leading ``/``; a channel's topic matches with or without it) -> the
        frame_id its samples must carry.
    metadata_count : int, optional
        The message count of ``metadata.yaml`` (None: none).

    Returns
    -------
    (order, columns) or None
        ``order``: the index (into ``list(topics)``) of each wanted message in file order;
        ``columns``: topic -> ``(log_times int64, t, speed, direction, gust)``.  None when the
        bag is not provably intact (module docstring), a wanted topic is not a WindSample or
        a payload is not the exact WindSample layout.
    """
    names = list(topics)
    codes, parts = [], {name: ([], []) for name in names}
    total = 0
    for file in files:
        found = _read_file(file, names, parts, codes)
        if found is None:
            return None
        total += found
    if metadata_count is not None and total != metadata_count:
        return None
    columns = {}
    for name in names:
        matrices, logs = parts[name]
        if matrices:
            rows = np.concatenate(matrices)
            log_times = np.concatenate(logs)
        else:
            rows, log_times = np.zeros((0, 0), dtype=np.uint8), np.zeros(0, dtype=np.int64)
        decoded = decode_wind_rows(rows, topics[name])
        if decoded is None:
            return None
        columns[name] = (log_times, *decoded)
    order = np.concatenate(codes) if codes else np.zeros(0, dtype=np.int64)
    return order, columns


def _read_file(path, names, parts, codes):
    """Add one file's wanted messages to ``parts`` and ``codes``; its message count, or None."""
    try:
        with open(path, "rb") as f:
            buf = f.read()
    except OSError:
        return None
    if len(buf) < 16 or buf[:8] != MAGIC or buf[-8:] != MAGIC:
        return None
    scan = McapScan(path, check_message=lambda channel, data: None)
    data_end, chunk_index = scan._read_summary(buf)
    report = scan.report
    if not chunk_index or not scan._summary_trusted or report.notes or \
            report.statistics_count is None:
        return None
    wanted = {}    # channel id -> index into names
    for channel in scan.channels.values():
        if "/" + channel.topic.lstrip("/") in names:
            schema = scan.schemas.get(channel.schema_id)
            if schema is None or schema.name != WIND_SAMPLE or \
                    channel.message_encoding != "cdr":
                return None
            wanted[channel.id] = names.index("/" + channel.topic.lstrip("/"))
    count = 0
    pos = 8
    while pos < data_end:
        record = _record_at(buf, pos, data_end)
        if record is None:
            return None
        if record.opcode == _OP_DATA_END:
            break
        if record.opcode == _OP_CHUNK:
            indexes, pos = _message_indexes(buf, record.end, data_end)
            if indexes is None:
                return None
            found = _chunk(scan, record, indexes, wanted, parts, codes, names)
            if found is None:
                return None
            count += found
            continue
        if record.opcode not in (_OP_HEADER, _OP_SCHEMA, _OP_CHANNEL, _OP_ATTACHMENT,
                                 _OP_METADATA):
            return None
        pos = record.end
    else:
        return None        # no Data End record
    if count != report.statistics_count:
        return None
    return count


def _message_indexes(buf, pos, limit):
    """``(channel ids, log times, offsets)`` of the Message Index records at ``pos``, end."""
    channels, logs, offsets = [], [], []
    while pos < limit and buf[pos] == _OP_MESSAGE_INDEX:
        record = _record_at(buf, pos, limit)
        if record is None or len(record.body) < 6:
            return None, pos
        channel_id, size = struct.unpack_from("<HI", record.body, 0)
        if size % 16 or 6 + size != len(record.body):
            return None, pos
        entries = np.frombuffer(record.body, dtype="<u8", count=size // 8, offset=6)
        logs.append(entries[0::2])
        offsets.append(entries[1::2])
        channels.append(np.full(size // 16, channel_id, dtype=np.int64))
        pos = record.end
    if not channels:
        return None, pos
    return (np.concatenate(channels), np.concatenate(logs).astype(np.int64),
            np.concatenate(offsets).astype(np.int64)), pos


def _chunk(scan, record, indexes, wanted, parts, codes, names):
    """One chunk's wanted messages into ``parts``/``codes``; the number of messages, or None."""
    header = _parse_chunk_header(record.body)
    if header is None:
        return None
    _, _, size, crc, compression, data = header
    try:
        raw = _decompress(compression, data, size)
    except Exception:
        return None
    if len(raw) != size or (crc and zlib.crc32(raw) != crc):
        return None
    channels, logs, offsets = indexes
    order = np.argsort(offsets, kind="stable")
    channels, logs, offsets = channels[order], logs[order], offsets[order]
    n = offsets.size
    if n == 0:
        return 0
    if np.any(np.diff(offsets) <= 0) or offsets[0] < 0 or offsets[-1] + _MESSAGE_HEAD > size:
        return None
    buf = np.frombuffer(raw, dtype=np.uint8)
    head = buf[offsets[:, None] + np.arange(_MESSAGE_HEAD)]
    if np.any(head[:, 0] != _OP_MESSAGE):
        return None
    length = np.ascontiguousarray(head[:, 1:9]).view("<u8")[:, 0].astype(np.int64)
    channel = np.ascontiguousarray(head[:, 9:11]).view("<u2")[:, 0].astype(np.int64)
    log_time = np.ascontiguousarray(head[:, 15:23]).view("<u8")[:, 0].astype(np.int64)
    ends = offsets + 9 + length
    if np.any(length < _MESSAGE_HEAD - 9) or np.any(channel != channels) or \
            np.any(log_time != logs) or ends[-1] > size:
        return None
    # the records tile the chunk: between messages (and around them) only Schema and Channel
    starts = np.concatenate(([0], ends))
    stops = np.concatenate((offsets, [size]))
    for gap in np.flatnonzero(starts != stops):
        if not _only_definitions(scan, raw, int(starts[gap]), int(stops[gap])):
            return None
    known = np.array([c in scan.channels for c in channel.tolist()]) if n < 64 else \
        np.isin(channel, np.fromiter(scan.channels, dtype=np.int64))
    if not known.all():
        return None
    mine = np.array([wanted.get(c, -1) for c in np.unique(channel).tolist()])
    lookup = dict(zip(np.unique(channel).tolist(), mine.tolist()))
    code = np.array([lookup[c] for c in channel.tolist()]) if n < 64 else \
        _map(channel, lookup)
    if not crc and np.any(code < 0):
        return None       # another topic's payloads unchecked: the scanner decides
    for k, name in enumerate(names):
        sel = np.flatnonzero(code == k)
        if sel.size == 0:
            continue
        data_len = length[sel] - (_MESSAGE_HEAD - 9)
        if np.any(data_len != data_len[0]):
            return None    # several payload sizes on one topic: not one frame_id
        start = offsets[sel] + _MESSAGE_HEAD
        rows = buf[start[:, None] + np.arange(int(data_len[0]))]
        parts[name][0].append(rows)
        parts[name][1].append(log_time[sel])
    codes.append(code[code >= 0])
    return n


def _map(channel, lookup):
    keys = np.array(sorted(lookup), dtype=np.int64)
    values = np.array([lookup[k] for k in keys.tolist()], dtype=np.int64)
    return values[np.searchsorted(keys, channel)]


def _only_definitions(scan, raw, start, stop):
    """``raw[start:stop]`` is Schema and Channel records only (messages need summary channels)."""
    pos = start
    while pos < stop:
        record = _record_at(raw, pos, stop)
        if record is None or record.opcode not in (_OP_SCHEMA, _OP_CHANNEL):
            return False
        pos = record.end
    return True
