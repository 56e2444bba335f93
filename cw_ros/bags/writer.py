"""Write rosbag2 bags and MCAP logs without a ROS graph, atomically.

- :class:`BagWriter`: a rosbag2 folder (``metadata.yaml`` + one ``.mcap``) written with
  ``rosbags`` into a hidden temporary folder beside the target and renamed into place when it
  is closed, so a reader never sees half a bag.  Closing after an exception still commits what
  was written (results up to an input error are kept, as the analysis needs).
- :class:`RotatingMcapLog`: plain ``.mcap`` files (ROS 2 profile, ``ros2msg`` schemas, CDR)
  that start a new file when the current one reaches a size limit; the file being written is
  named ``*.mcap.part`` and renamed when complete.  Both open in Foxglove and ``ros2 bag``.
"""

import collections
import datetime
import io
import logging
import os
import pathlib
import shutil
import tempfile

import numpy as np
from mcap.writer import CompressionType, Writer as McapWriter
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.storage_mcap import (PendingChunk, write_record, write_string,
                                          write_uint16, write_uint32, write_uint64)
from rosbags.rosbag2.writer import CompressionMode

from cw_ros.bags.types import to_rosbags, typestore

_log = logging.getLogger(__name__)
_ZERO = QosTime(sec=0, nsec=0)
_INFINITE = QosTime(sec=9223372036, nsec=854775807)
# an MCAP Message record before its data: opcode, length, channel, sequence, log and publish time
_RECORD_HEAD = 1 + 8 + 2 + 4 + 8 + 8


def qos(reliable=True, transient_local=False, depth=10):
    """A rosbags QoS profile for a topic's metadata (replay restores it)."""
    return Qos(QosHistory.KEEP_LAST, depth,
               QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
               _INFINITE, _INFINITE, QosLiveliness.AUTOMATIC, _INFINITE, False)


class BagWriter:
    """A rosbag2 bag (MCAP storage) written atomically; use as a context manager.

    The bag is written into a hidden folder ``.NAME.writing-PID-XXXX`` beside the target and
    renamed into place on :meth:`close`.  Such folders left by killed runs (their process is
    gone) are reported (``logging`` warning) and removed when the next writer of the same
    target opens.  With ``visible=True`` (``record``) the folder is ``NAME.part`` instead and
    is never removed by a later writer: a crash leaves it readable up to the last
    :meth:`flush` (``crosswind bags info NAME.part``), and ``crosswind bags recover NAME.part``
    finalises it.

    Parameters
    ----------
    path : str or Path
        The bag folder to create.
    overwrite : bool
        Replace an existing bag at ``path`` (only when the new one is complete).
    visible : bool
        Write into ``NAME.part`` (see above).
    """

    def __init__(self, path, overwrite=False, visible=False):
        self.path = pathlib.Path(path)
        if self.path.exists() and not overwrite:
            raise FileExistsError(f"{self.path}: exists (choose another output or overwrite)")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.removed_leftovers = remove_leftovers(self.path)
        if visible:
            self._tmp_parent = self.path.with_name(self.path.name + ".part")
            if self._tmp_parent.exists():
                raise FileExistsError(
                    f"{self._tmp_parent}: left by an earlier run; finalise it with "
                    f"`crosswind bags recover {self._tmp_parent}` or remove it")
            self._tmp_parent.mkdir()
        else:
            self._tmp_parent = pathlib.Path(tempfile.mkdtemp(
                prefix=f".{self.path.name}.writing-{os.getpid()}-", dir=self.path.parent))
        self._tmp = self._tmp_parent / self.path.name
        self._writer = Writer(self._tmp, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections = {}
        self.count = 0

    def flush(self):
        """Write the messages so far to the file as a complete chunk (a crash keeps them).

        Uses the pinned rosbags 0.11.9 MCAP storage's ``close_chunk`` (it writes the chunk and
        its Message Index), then flushes the file to the operating system.
        """
        storage = getattr(self._writer, "storage", None)
        if storage is None or not storage.chunk.msgs:
            return
        _close_chunk(storage)
        storage.bio.flush()

    def add_topic(self, topic, msgtype, topic_qos=None):
        """Declare a topic (optional: :meth:`write` declares on first use)."""
        if topic not in self._connections:
            profiles = [topic_qos] if topic_qos is not None else []
            self._connections[topic] = self._writer.add_connection(
                topic, msgtype, typestore=typestore(), offered_qos_profiles=profiles)
        return self._connections[topic]

    def write(self, topic, msgtype, log_time_ns, values):
        """Write one message given as a dict of fields (or a rosbags message) at ``log_time_ns``."""
        connection = self.add_topic(topic, msgtype)
        message = values if hasattr(values, "__msgtype__") else to_rosbags(msgtype, values)
        self._writer.write(connection, int(log_time_ns),
                           typestore().serialize_cdr(message, msgtype))
        self.count += 1

    def write_raw(self, topic, msgtype, log_time_ns, data):
        """Write one message that is already CDR-serialised (as received or recorded)."""
        connection = self.add_topic(topic, msgtype)
        self._writer.write(connection, int(log_time_ns), bytes(data))
        self.count += 1

    def write_rows(self, topic, msgtype, log_times_ns, rows, which=None):
        """Write many CDR-serialised messages of one topic at once, at ``log_times_ns``.

        ``rows`` is a sequence of uint8 matrices, one message per row (the matrices may differ
        in width: one per anemometer); message ``i`` is the next row of matrix ``which[i]``
        (None: the matrices one after another).  The file is byte for byte what as many
        :meth:`write_raw` calls write: the pinned rosbags 0.11.9 MCAP storage's Message records
        (opcode, length, channel, sequence 0, log and publish time, data), appended to its
        pending chunk and closed at the same place, after the record that takes the chunk past
        1 MiB; the chunk's, the storage's and the writer's index, times and counts updated as
        their ``write`` updates them (a test compares both bags).
        """
        connection = self.add_topic(topic, msgtype)
        rows = [np.asarray(r, dtype=np.uint8) for r in rows]
        if any(r.ndim != 2 for r in rows):
            raise ValueError(f"rows: must be matrices, got shapes {[r.shape for r in rows]}")
        times = np.asarray(log_times_ns, dtype=np.int64)
        if which is None:
            which = np.repeat(np.arange(len(rows)), [r.shape[0] for r in rows])
        which = np.asarray(which, dtype=np.int64)
        counts = np.bincount(which, minlength=len(rows)) if which.size else \
            np.zeros(len(rows), dtype=np.int64)
        if times.shape != which.shape or counts.size != len(rows) or \
                any(c != r.shape[0] for c, r in zip(counts, rows)):
            raise ValueError(f"rows: {[r.shape[0] for r in rows]} messages for "
                             f"{times.size} times and {counts.tolist()} by which")
        sizes = np.array([r.shape[1] for r in rows], dtype=np.int64)[which] if rows else \
            np.zeros(0, dtype=np.int64)
        if times.size and times.min() < 0:
            raise ValueError(f"log_times_ns: negative time {int(times.min())}")
        storage = getattr(self._writer, "storage", None)
        if self._writer.compression_mode == CompressionMode.MESSAGE or not hasattr(
                storage, "chunk"):
            taken = [iter(r) for r in rows]
            for t, k in zip(times.tolist(), which.tolist()):
                self.write_raw(topic, msgtype, t, next(taken[k]).tobytes())
            return
        records = _message_records(connection.id, times, rows, which, sizes)
        lengths = sizes + _RECORD_HEAD
        ends = np.cumsum(lengths)
        cid, limit, i, n = connection.id, 2**20, 0, times.size
        while i < n:
            chunk = storage.chunk
            start = chunk.bio.tell()
            base = int(ends[i - 1]) if i else 0
            # the first message after which the chunk holds more than 1 MiB closes it
            over = np.flatnonzero(start + ends[i:] - base > limit)
            j = i + int(over[0]) + 1 if over.size else n
            offsets = start + np.concatenate(([0], ends[i:j - 1] - base))
            ts = times[i:j].tolist()
            chunk.msgs[cid].extend(zip(ts, offsets.tolist()))
            lo, hi = min(ts), max(ts)
            chunk.message_start_time = min(lo, chunk.message_start_time)
            chunk.message_end_time = max(hi, chunk.message_end_time)
            storage.message_start_time = min(lo, storage.message_start_time)
            storage.message_end_time = max(hi, storage.message_end_time)
            storage.channel_stats[cid] += j - i
            chunk.bio.write(records[base:int(ends[j - 1])].tobytes())
            if chunk.bio.tell() > limit:
                _close_chunk(storage)
            i = j
        self._writer.counts[cid] += n
        if n:
            self._writer.min_timestamp = min(int(times.min()), self._writer.min_timestamp)
            self._writer.max_timestamp = max(int(times.max()), self._writer.max_timestamp)
        self.count += n

    def close(self):
        """Finish the bag and move it into place."""
        if self._writer is None:
            return
        storage = getattr(self._writer, "storage", None)
        if hasattr(storage, "chunk") and storage.chunk.bio.tell():
            _close_chunk(storage)
        self._writer.close()
        self._writer = None
        # rosbags names the storage file after the folder; keep that name at the target
        if self.path.exists():
            backup = self.path.with_name(f".{self.path.name}.old")
            os.replace(self.path, backup)
            os.replace(self._tmp, self.path)
            shutil.rmtree(backup, ignore_errors=True)
        else:
            os.replace(self._tmp, self.path)
        shutil.rmtree(self._tmp_parent, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _close_chunk(storage):
    """The pinned rosbags 0.11.9 MCAP storage's ``close_chunk``, its Message Index in one piece.

    Byte for byte what ``storage.close_chunk()`` writes (the Chunk record, a Message Index
    record per channel, the Chunk Index kept for the summary, a new pending chunk); rosbags
    writes each index entry with two Python calls, ~1 us per message of the chunk.
    """
    chunk = storage.chunk
    rec = io.BytesIO()
    write_uint64(rec, chunk.message_start_time)
    write_uint64(rec, chunk.message_end_time)
    write_uint64(rec, chunk.bio.tell())
    write_uint32(rec, 0)
    compressed = storage.compressor(chunk.bio.getvalue())
    write_string(rec, storage.compression)
    write_uint64(rec, len(compressed))
    rec.write(compressed)
    chunk_start = storage.bio.tell()
    write_record(storage.bio, 0x06, rec)
    chunk_end = storage.bio.tell()
    offsets = []
    for cid, msgs in chunk.msgs.items():
        offsets.append((cid, storage.bio.tell()))
        rec = io.BytesIO()
        write_uint16(rec, cid)
        write_uint32(rec, len(msgs) * 16)
        rec.write(np.array(msgs, dtype="<u8").reshape(-1, 2).tobytes())   # (log time, offset)
        write_record(storage.bio, 0x07, rec)
    rec = io.BytesIO()
    write_uint64(rec, chunk.message_start_time)
    write_uint64(rec, chunk.message_end_time)
    write_uint64(rec, chunk_start)
    write_uint64(rec, chunk_end - chunk_start)
    write_uint32(rec, len(offsets) * 10)
    for cid, offset in offsets:
        write_uint16(rec, cid)
        write_uint64(rec, offset)
    write_uint64(rec, storage.bio.tell() - chunk_end)
    write_string(rec, storage.compression)
    write_uint64(rec, len(compressed))
    write_uint64(rec, chunk.bio.tell())
    storage.chunks.append(rec)
    storage.chunk = PendingChunk(2**63 - 1, 0, io.BytesIO(), collections.defaultdict(list))


def _message_records(channel_id, times, rows, which, sizes):
    """The MCAP Message records of the messages (``write_rows``' arguments), one uint8 array."""
    n = times.size
    lengths = sizes + _RECORD_HEAD
    starts = np.concatenate(([0], np.cumsum(lengths)[:-1])) if n else np.zeros(0, np.int64)
    out = np.zeros(int(lengths.sum()), dtype=np.uint8)
    head = np.zeros((n, _RECORD_HEAD), dtype=np.uint8)
    head[:, 0] = 0x05
    head[:, 1:9] = (sizes + _RECORD_HEAD - 9).astype("<u8").view(np.uint8).reshape(n, 8)
    head[:, 9:11] = np.frombuffer(int(channel_id).to_bytes(2, "little"), dtype=np.uint8)
    stamp = times.astype("<u8").view(np.uint8).reshape(n, 8)
    head[:, 15:23] = stamp          # log time
    head[:, 23:31] = stamp          # publish time (rosbags writes the log time)
    out[starts[:, None] + np.arange(_RECORD_HEAD)] = head
    for k, r in enumerate(rows):
        m, width = r.shape
        if m:
            at = starts[which == k] + _RECORD_HEAD
            out[at[:, None] + np.arange(width)] = r
    return out


def remove_leftovers(path):
    """Remove the hidden writing folders of killed writers of ``path``; return them.

    A folder ``.NAME.writing-PID-XXXX`` whose process ``PID`` no longer runs is a leftover
    (a writer that is still running is left alone).  Each removal is logged.
    """
    path = pathlib.Path(path)
    removed = []
    for folder in path.parent.glob(f".{path.name}.writing-*"):
        pid = folder.name[len(f".{path.name}.writing-"):].split("-", 1)[0]
        if not pid.isdigit() or _alive(int(pid)):
            continue
        size = sum(f.stat().st_size for f in folder.rglob("*") if f.is_file())
        _log.warning("removing %s: left by a killed writer of %s (process %s, %d bytes)",
                     folder, path, pid, size)
        shutil.rmtree(folder, ignore_errors=True)
        removed.append(folder)
    return removed


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def mcap_schema(msgtype):
    """``(name, data)`` of the ``ros2msg`` schema of ``msgtype`` for an MCAP file."""
    text, _ = typestore().generate_msgdef(msgtype, ros_version=2)
    return msgtype, text.encode()


class _LogFile:
    """A file that only grows by whole flushes: a failed flush is cut off again.

    The MCAP writer writes into it as into any stream; :meth:`flush` writes what was buffered
    with ``os.write`` and, when that fails (disk full, I/O error), truncates the file back to
    its size after the last good flush, so the file on disk always ends after a complete chunk
    and never holds bytes of messages counted as lost.
    """

    def __init__(self, path):
        self.fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self.size = 0
        self._buffer = bytearray()

    def write(self, data):
        self._buffer += data
        return len(data)

    def tell(self):
        return self.size + len(self._buffer)

    def flush(self):
        view = memoryview(self._buffer)
        done = 0
        try:
            while done < len(view):
                done += os.write(self.fd, view[done:])
        except OSError:
            view.release()
            self._buffer.clear()
            try:
                os.ftruncate(self.fd, self.size)
            except OSError:
                pass
            raise
        view.release()
        self.size += done
        self._buffer.clear()

    def close(self):
        try:
            self.flush()
        finally:
            self.abandon()

    def abandon(self):
        """Close without writing what is buffered."""
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None


class RotatingMcapLog:
    """``.mcap`` log files that rotate at a size limit (ROS 2 profile, CDR messages).

    Writes are buffered into a chunk that is written out and flushed to the operating system
    when it reaches ``chunk_bytes`` or ``flush_period`` seconds of log time after its first
    message, so a crash loses at most that much; a killed writer leaves a ``*.mcap.part`` that
    the reader reads up to its last complete chunk (``crosswind bags recover`` finalises it).

    A failing disk never raises out of :meth:`write`: the messages whose bytes did not reach
    the file are counted in :attr:`lost` (exactly: a message counts as written only once the
    chunk holding it was flushed without error), the file is abandoned as ``.part`` and a new
    one is tried ``retry_period`` seconds (log time) later.  :attr:`failing` is True from a
    failure until the next successful flush, :attr:`last_error` says why.

    Parameters
    ----------
    folder : str or Path
        Folder of the log files (created; OSError when it cannot be).
    max_bytes : int
        A file is closed and a new one started once it has grown past this size.
    prefix : str
        File name prefix; files are ``{prefix}-{UTC start}-{n:04d}.mcap``.
    chunk_bytes, flush_period, retry_period : int, float, float
        See above (bytes, s, s).
    """

    def __init__(self, folder, max_bytes, prefix="log", chunk_bytes=256 * 1024,
                 flush_period=2.0, retry_period=10.0):
        self.folder = pathlib.Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.max_bytes = int(max_bytes)
        self.prefix = prefix
        self.chunk_bytes, self.flush_period = int(chunk_bytes), float(flush_period)
        self.retry_period = float(retry_period)
        self._started = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
        self._index = 0
        self._file = None
        self.files = []          # completed files
        self.abandoned = []      # .part files left behind by a failure
        self.written = 0         # messages flushed to a file
        self.lost = 0            # messages that never reached a file
        self.failing = False
        self.last_error = ""
        self._pending = 0        # messages in the chunk not yet flushed
        self._pending_bytes = 0
        self._chunk_start = None
        self._retry_at = None

    def _open(self):
        self._index += 1
        final = self.folder / f"{self.prefix}-{self._started}-{self._index:04d}.mcap"
        self._part = final.with_name(final.name + ".part")
        self._final = final
        self._file = _LogFile(self._part)
        # chunks are closed by flush() only (chunk_size never reached), so that every write
        # to the file happens where its failure can be counted; zstd keeps the files small
        self._writer = McapWriter(self._file, chunk_size=2**62,
                                  compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="cw_ros")
        self._channels = {}

    def write(self, topic, msgtype, log_time_ns, values):
        """Write one message (dict of fields or rosbags message) at ``log_time_ns``.

        Returns True when it was buffered; False when it is already known lost.
        """
        message = values if hasattr(values, "__msgtype__") else to_rosbags(msgtype, values)
        data = bytes(typestore().serialize_cdr(message, msgtype))
        now = log_time_ns * 1e-9
        if self._file is None:
            if self._retry_at is not None and now < self._retry_at:
                self.lost += 1
                return False
            try:
                self._open()
            except OSError as exc:
                self._fail(exc, now)
                self.lost += 1
                return False
        if topic not in self._channels:
            name, schema = mcap_schema(msgtype)
            schema_id = self._writer.register_schema(name=name, encoding="ros2msg", data=schema)
            self._channels[topic] = self._writer.register_channel(
                topic=topic, message_encoding="cdr", schema_id=schema_id)
        self._writer.add_message(channel_id=self._channels[topic], log_time=int(log_time_ns),
                                 publish_time=int(log_time_ns), data=data)
        self._pending += 1
        self._pending_bytes += len(data) + 40
        if self._chunk_start is None:
            self._chunk_start = now
        if (self._pending_bytes >= self.chunk_bytes
                or now - self._chunk_start >= self.flush_period):
            if self.flush(now) and self._file is not None and \
                    self._file.tell() >= self.max_bytes:
                self.rotate()
        return True

    def flush(self, now=None):
        """Write out the buffered chunk; return False (and count its messages lost) on failure."""
        if self._file is None or not self._pending:
            return self._file is not None
        try:
            self._writer.flush()
        except OSError as exc:
            self.lost += self._pending
            self._pending, self._pending_bytes, self._chunk_start = 0, 0, None
            self._fail(exc, now)
            return False
        self.written += self._pending
        self._pending, self._pending_bytes, self._chunk_start = 0, 0, None
        self.failing = False
        return True

    def _fail(self, exc, now):
        """Abandon the current file (it stays ``.part``) and retry a new one later."""
        self.failing = True
        self.last_error = f"{type(exc).__name__}: {exc}"
        self._retry_at = None if now is None else now + self.retry_period
        if self._file is not None:
            self._file.abandon()   # the file ends after its last good flush
            self._file = None
            if self._part.exists() and self._part.stat().st_size == 0:
                self._part.unlink(missing_ok=True)
            elif self._part.exists():
                self.abandoned.append(self._part)

    def rotate(self):
        """Close the current file (it gets its final name); the next write starts a new one.

        Never raises: on a failing disk the file stays ``.part`` (readable up to its last
        complete chunk) and the messages that were not flushed are counted in :attr:`lost`.
        """
        if self._file is None:
            return
        if not self.flush():
            return
        try:
            self._writer.finish()
            self._file.close()
        except OSError as exc:
            self._fail(exc, None)
            return
        self._file = None
        os.replace(self._part, self._final)
        self.files.append(self._final)

    close = rotate
