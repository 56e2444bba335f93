"""Read rosbag2 bags (MCAP or SQLite 3) without a ROS graph, robust to damage.

``read_messages(path)`` accepts a rosbag2 directory (``metadata.yaml`` plus its files), a single
``.mcap`` file or a single ``.db3`` file, and yields :class:`BagMessage` in file order (for
bags recorded by rosbag2 or written by cw_ros that is log-time order).  MCAP files are scanned
record by record by :mod:`cw_ros.bags.mcap_scan` (CRCs where the file has them, the chunks'
Message Index and the CDR encoding where it has none), SQLite read with the standard library,
and messages deserialised by ``rosbags`` with the cw_msgs types of ``msg_defs/``.

Nothing is lost silently.  A damaged stretch of an MCAP file costs only the messages in it:
everything before and after it is yielded, and at the end :class:`BagDamaged` (a
:class:`BagError`) carries a :class:`ReadReport` with each damage's byte range and the messages
lost, and the count read against the MCAP Statistics record and the bag's ``metadata.yaml``.
A caller that catches it has every good message already and says the result is INCOMPLETE.
"""

import dataclasses
import pathlib
import sqlite3

import yaml
from rosbags.typesys import get_types_from_msg

from cw_ros.files import load_yaml, read_text
from cw_ros.bags.mcap_scan import McapScan, cdr_check
from cw_ros.bags.samples import CDR_LE_HEADER, wind_sample_size
from cw_ros.bags.types import typestore


class BagError(Exception):
    """A bag cannot be read (further); the message names the file and the position."""


@dataclasses.dataclass
class ReadReport:
    """What a read of a whole bag found: per-file reports and the metadata's count.

    ``lost`` is the number of messages known to be lost, None when some were lost but the
    bag does not say how many; ``complete`` is True only when nothing at all was lost.
    """

    files: list = dataclasses.field(default_factory=list)     # mcap_scan.FileReport
    read: int = 0
    metadata_count: object = None
    problems: list = dataclasses.field(default_factory=list)  # text of every loss
    unknown_loss: bool = False   # a loss the files cannot count (SQLite error, missing file)
    undecodable: int = 0         # intact messages that do not decode as their channel's type

    @property
    def damages(self):
        """Every :class:`~cw_ros.bags.mcap_scan.Damage` of every file."""
        return [d for f in self.files for d in getattr(f, "damages", [])]

    @property
    def lost(self):
        """Messages known lost; None when some were lost and how many is unknown."""
        counts = [f.lost for f in self.files]
        if self.unknown_loss or any(c is None for c in counts):
            known = None
        else:
            known = sum(counts) + self.undecodable
        if self.metadata_count is not None and self.metadata_count > self.read:
            return max(self.metadata_count - self.read, known or 0)
        return known

    @property
    def complete(self):
        """True when nothing at all was lost."""
        return not self.problems

    def summary(self):
        """One line: read, lost, the metadata's count and every problem."""
        lost = self.lost
        head = (f"{self.read} message(s) read, "
                + ("an unknown number" if lost is None else str(lost)) + " lost")
        if self.metadata_count is not None:
            head += f" (metadata.yaml: {self.metadata_count})"
        return head + ": " + "; ".join(self.problems)


class BagDamaged(BagError):
    """Some messages of a bag could not be read; ``report`` says which bytes and how many.

    Raised after every readable message has been yielded.
    """

    def __init__(self, report):
        self.report = report
        super().__init__(report.summary())


@dataclasses.dataclass(frozen=True)
class BagMessage:
    """One deserialised message: topic, type, log time (ns since the epoch) and the message."""

    topic: str
    msgtype: str
    log_time: int
    message: object


@dataclasses.dataclass(frozen=True)
class TopicInfo:
    """A topic of a bag: name, type, serialisation and the recorded QoS (rosbag2 metadata)."""

    name: str
    msgtype: str
    serialization_format: str = "cdr"
    offered_qos_profiles: object = None


def bag_files(path):
    """Return ``(storage, [files])`` of a bag directory or a single bag file."""
    path = pathlib.Path(path)
    inner = path / path.name.removesuffix(".part")
    if path.name.endswith(".part") and path.is_dir() and inner.is_dir():
        path = inner   # NAME.part/NAME/: a bag of `record` killed before it could close
    if path.is_dir():
        metadata = path / "metadata.yaml"
        if metadata.is_file():
            try:
                info = _metadata(metadata)["rosbag2_bagfile_information"]
                storage = info["storage_identifier"]
                files = [path / f for f in info["relative_file_paths"]]
            except (yaml.YAMLError, KeyError, TypeError, ValueError) as exc:
                raise BagError(f"{metadata}: not a rosbag2 metadata file ({exc})") from exc
        else:  # a folder of files without metadata, e.g. an interrupted recording
            files = (sorted([*path.glob("*.mcap"), *path.glob("*.mcap.part")])
                     or sorted(path.glob("*.db3")))
            storage = "mcap" if files and ".mcap" in files[0].name else "sqlite3"
        if not files:
            raise BagError(f"{path}: no .mcap or .db3 files in this folder")
        return storage, files
    if not path.exists():
        raise BagError(f"{path}: no such bag (a rosbag2 folder, .mcap or .db3 file)")
    if path.suffix == ".mcap" or path.name.endswith(".mcap.part"):   # .part: unfinished log
        return "mcap", [path]
    if path.suffix == ".db3":
        return "sqlite3", [path]
    raise BagError(f"{path}: not a bag (expected a rosbag2 folder, .mcap or .db3 file)")


def topics(path):
    """Return the :class:`TopicInfo` of every topic of the bag at ``path``."""
    path = pathlib.Path(path)
    found = {}
    metadata = path / "metadata.yaml" if path.is_dir() else None
    if metadata is not None and metadata.is_file():
        try:
            info = _metadata(metadata)["rosbag2_bagfile_information"]
        except (yaml.YAMLError, KeyError, TypeError, ValueError) as exc:
            raise BagError(f"{metadata}: not a rosbag2 metadata file ({exc})") from exc
        for entry in info.get("topics_with_message_count", []):
            meta = entry["topic_metadata"]
            found[meta["name"]] = TopicInfo(meta["name"], meta["type"],
                                            meta.get("serialization_format", "cdr"),
                                            meta.get("offered_qos_profiles"))
        return list(found.values())
    storage, files = bag_files(path)
    for file in files:
        if storage == "mcap":
            if not file.is_file() or file.stat().st_size == 0:
                raise BagError(f"{file}: missing or empty (0 bytes), not a bag")
            scan = _mcap_scan(file, typestore())
            if not scan.summary_channels():   # no usable summary: the chunks have them
                for _ in scan.messages():
                    pass
            for channel in scan.channels.values():
                found.setdefault(channel.topic, TopicInfo(
                    channel.topic, _msgtype(scan, channel), channel.message_encoding or "cdr",
                    channel.metadata.get("offered_qos_profiles")))
        else:
            with _sqlite(file) as db:
                for name, msgtype, fmt in db.execute(
                        "SELECT name, type, serialization_format FROM topics"):
                    found[name] = TopicInfo(name, msgtype, fmt, None)
    return list(found.values())


def read_messages(path, topics=None, deserialize=True, report=None):
    """Yield :class:`BagMessage` of the bag at ``path`` (optionally only ``topics``).

    With ``deserialize=False`` the ``message`` of each is its raw CDR bytes (replay publishes
    them unchanged).  Pass a :class:`ReadReport` as ``report`` to see what was read even when
    nothing was lost.

    Raises
    ------
    BagDamaged
        After the last readable message, when any message was lost (damage, truncation, a
        count short of the Statistics record or ``metadata.yaml``), with the byte ranges and
        counts in its ``report``.
    BagError
        Before any message, when ``path`` is not a bag (missing, empty, unreadable metadata).
    """
    wanted = None if topics is None else set(topics)
    report = ReadReport() if report is None else report
    storage, files = bag_files(path)
    report.metadata_count = _metadata_count(path)
    for file in files:
        if not file.is_file():
            report.problems.append(f"{file}: listed in the bag's metadata but missing")
            report.unknown_loss = True
            continue
        if file.stat().st_size == 0:
            raise BagError(f"{file}: empty file (0 bytes), not a bag")
        if storage == "mcap":
            yield from _read_mcap(file, wanted, deserialize, report)
        else:
            try:
                yield from _read_sqlite(file, wanted, deserialize, report)
            except BagError as exc:
                report.problems.append(str(exc))
                report.unknown_loss = True
    if report.metadata_count is not None and report.read < report.metadata_count:
        report.problems.append(f"read {report.read} of the {report.metadata_count} messages "
                               "that metadata.yaml counts")
    if report.problems:
        raise BagDamaged(report)


def _metadata(path):
    """A rosbag2 ``metadata.yaml``: at most 16 MiB, aliases refused (``cw_ros.files``)."""
    return load_yaml(read_text(path, max_bytes=16 << 20, what="bag metadata"))


def _metadata_count(path):
    path = pathlib.Path(path)
    metadata = path / "metadata.yaml"
    if not (path.is_dir() and metadata.is_file()):
        return None
    try:
        count = _metadata(metadata)["rosbag2_bagfile_information"]["message_count"]
    except (yaml.YAMLError, KeyError, TypeError, ValueError):
        return None
    return count if isinstance(count, int) and count >= 0 else None


def _mcap_scan(file, store, decoded=None):
    """A :class:`McapScan` of ``file`` that registers the types of its schemas in ``store``.

    With a dict as ``decoded``, the messages its CDR check decodes are kept there by their
    bytes, so that the caller does not decode them twice.
    """
    def on_channel(channel, schema):
        if schema is not None and schema.name not in store.types and schema.data:
            try:
                _register_from_schema(store, schema.name, schema.data.decode())
            except Exception:  # a garbled schema: its messages fail the decode check
                pass

    def decode(channel, data):
        msgtype = _msgtype(scan, channel)
        if decoded is None and msgtype == _WIND_SAMPLE and _wind_sample_decodes(data):
            return None    # only checked, not kept: the decode is known to succeed
        message = store.deserialize_cdr(bytes(data), msgtype)
        if decoded is not None:
            if len(decoded) > 10000:   # dropped by a damaged chunk, never asked for
                decoded.clear()
            decoded[(channel.id, bytes(data))] = message
        return message

    scan = McapScan(file, cdr_check(decode), on_channel)
    return scan


_WIND_SAMPLE = "cw_msgs/msg/WindSample"


def _wind_sample_decodes(data):
    """True when ``data`` is laid out as a little-endian ``cw_msgs/WindSample`` to the byte.

    Header ``00 01 00 00``, a frame_id of length ``L >= 1`` (NUL included) that is UTF-8 and
    NUL-terminated, padding to 4, three float32 and nothing after them
    (:mod:`cw_ros.bags.samples`).  Such a payload always deserialises (any 32 bits are a
    float32), so the damage check of a raw read can skip the decode; anything else (another
    encoding, a short or long payload) is decoded as before.  False never means "damaged".
    """
    if len(data) < 20 or bytes(data[:4]) != CDR_LE_HEADER:
        return False
    length = int.from_bytes(data[12:16], "little")
    if length < 1 or len(data) != wind_sample_size(length) or data[15 + length] != 0:
        return False
    try:
        bytes(data[16:15 + length]).decode("utf-8")
    except UnicodeDecodeError:
        return False
    return True


def _msgtype(scan, channel):
    schema = scan.schemas.get(channel.schema_id)
    return schema.name if schema is not None else ""


def _read_mcap(file, wanted, deserialize, report):
    store = typestore()
    decoded = {} if deserialize else None
    scan = _mcap_scan(file, store, decoded)
    report.files.append(scan.report)
    for channel, record in scan.messages():
        report.read += 1
        if wanted is not None and channel.topic not in wanted:
            if decoded:
                decoded.pop((channel.id, record.data), None)
            continue
        msgtype = _msgtype(scan, channel)
        if deserialize:
            message = decoded.pop((channel.id, record.data), None)
            try:
                if message is None:   # a chunk vouched for by its CRC: not decoded yet
                    message = store.deserialize_cdr(record.data, msgtype)
            except Exception as exc:  # verified by CRC yet not of its type: say so, go on
                report.read -= 1
                report.undecodable += 1
                report.problems.append(f"{file}: {channel.topic}: message at log time "
                                       f"{record.log_time} does not decode as {msgtype}: {exc}")
                continue
        else:
            message = bytes(record.data)
        yield BagMessage(channel.topic, msgtype, record.log_time, message)
    for damage in scan.report.damages:
        report.problems.append(f"{file}: {damage.describe()}")
    if scan.report.statistics_count is not None and \
            scan.report.read < scan.report.statistics_count and not scan.report.damages:
        report.problems.append(f"{file}: read {scan.report.read} of the "
                               f"{scan.report.statistics_count} messages of its Statistics")


def _read_sqlite(file, wanted, deserialize, report):
    store = typestore()
    count, last_time, row = 0, None, 0
    try:
        with _sqlite(file) as db:
            names = {tid: (name, msgtype) for tid, name, msgtype in
                     db.execute("SELECT id, name, type FROM topics")}
            cursor = db.execute("SELECT topic_id, timestamp, data FROM messages "
                                "ORDER BY timestamp, id")
            for row, (topic_id, timestamp, data) in enumerate(cursor, start=1):
                topic, msgtype = names[topic_id]
                report.read += 1
                if wanted is not None and topic not in wanted:
                    continue
                message = store.deserialize_cdr(data, msgtype) if deserialize else bytes(data)
                count += 1
                last_time = timestamp
                yield BagMessage(topic, msgtype, timestamp, message)
    except (sqlite3.DatabaseError, KeyError, ValueError, IndexError) as exc:
        raise BagError(_damage(file, f"row {row}", count, last_time, exc)) from exc


def _sqlite(file):
    return sqlite3.connect(f"file:{file}?mode=ro", uri=True)


def _register_from_schema(store, msgtype, text):
    """Register a type (and its dependencies) from an MCAP ``ros2msg`` schema."""
    parts = text.split("=" * 80 + "\n")
    definitions = get_types_from_msg(parts[0], msgtype)
    for part in parts[1:]:
        header, _, body = part.partition("\n")
        if header.startswith("MSG: "):
            name = header[5:].strip()
            if "/msg/" not in name:
                name = name.replace("/", "/msg/")
            if name not in store.types:
                definitions.update(get_types_from_msg(body, name))
    store.register({k: v for k, v in definitions.items() if k not in store.types})


def _damage(file, position, count, last_time, cause):
    last = "no message before it" if last_time is None else \
        f"after {count} good message(s), the last at log time {last_time * 1e-9:.3f} s"
    cause = str(cause) or type(cause).__name__
    return f"{file}: truncated or corrupt at {position} ({last}): {cause}"


def require_messages(path):
    """Raise :class:`BagError` unless the bag at ``path`` exists and holds a message.

    For callers that must not write outputs for nothing (``analyze``).
    """
    try:
        for _ in read_messages(path, deserialize=False):
            return
    except BagDamaged as exc:
        if exc.report.read:
            return
        raise BagError(f"{path}: no readable message: {exc}") from exc
    raise BagError(f"{path}: the bag holds no messages")
